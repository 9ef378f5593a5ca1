"""JSON Schema of the network file (``neurosim schema``), for editors: the top
level, groups with per-type parameters, links with per-type keys."""
from __future__ import annotations

from .registry import GROUPS, RULES, TOPOLOGIES
from .spec import SCHEMA_VERSION, WEIGHT_INITS

_ADDR = {"type": "string", "pattern": r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)?$"}
_SUBST = {"type": "string", "pattern": r"^\$\{[A-Za-z_][A-Za-z0-9_]*\}$"}


def _params_schema(decls) -> dict:
    return {"type": "object", "additionalProperties": False,
            "properties": {k: {"anyOf": [d.json_schema(), _SUBST]} for k, d in decls.items()},
            "required": [k for k, d in decls.items() if d.required]}


def json_schema() -> dict:
    group_variants = []
    for name, cls in GROUPS.items():
        names = [name, *GROUPS.aliases_of(name)]
        group_variants.append({
            "if": {"properties": {"type": {"enum": names}}},
            "then": {"properties": {"params": _params_schema(cls.params)}},
        })
    size = {"anyOf": [{"type": "integer", "minimum": 1},
                      {"type": "array", "items": {"type": "integer", "minimum": 1}, "minItems": 1}, _SUBST]}
    group = {
        "type": "object", "additionalProperties": False, "required": ["type"],
        "properties": {
            "type": {"enum": GROUPS.names(with_aliases=True)}, "size": size,
            "params": {"type": "object"}, "scale": {"type": "string"},
            "every": {"type": "integer", "minimum": 1}, "doc": {"type": "string"},
        },
        "allOf": group_variants,
    }
    link_common = {
        "from": {"anyOf": [_ADDR, {"type": "array", "items": _ADDR}]}, "to": _ADDR,
        "type": {"enum": TOPOLOGIES.names(with_aliases=True)}, "role": {"type": "string"},
        "delay": {"type": "integer", "minimum": 0}, "doc": {"type": "string"},
        "weights": {"anyOf": [{"type": "number"}, {"enum": list(WEIGHT_INITS)},
                              {"type": "object", "properties": {"init": {"enum": list(WEIGHT_INITS)}}}]},
        "learning": {"anyOf": [{"enum": RULES.names(with_aliases=True)},
                               {"type": "object", "required": ["rule"],
                                "properties": {"rule": {"enum": RULES.names(with_aliases=True)},
                                               "gate": _ADDR}}]},
    }
    link_variants = []
    for name, cls in TOPOLOGIES.items():
        link_variants.append({
            "if": {"properties": {"type": {"const": name}}},
            "then": {"properties": {k: d.json_schema() for k, d in cls.params.items()}},
        })
    link = {"type": "object", "required": ["from", "to"], "properties": link_common, "allOf": link_variants}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "neurosim network", "type": "object", "additionalProperties": False,
        "properties": {
            "schema_version": {"const": SCHEMA_VERSION},
            "network": {"type": "string", "pattern": r"^[A-Za-z_][A-Za-z0-9_]*$"},
            "doc": {"type": "string"},
            "params": {"type": "object"},
            "include": {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]},
            "groups": {"type": "object", "additionalProperties": group},
            "links": {"type": "array", "items": link},
            "scales": {"type": "object", "additionalProperties": {
                "type": "object", "additionalProperties": False, "required": ["repeat"],
                "properties": {"repeat": {"type": "integer", "minimum": 1}, "until": _ADDR,
                               "doc": {"type": "string"}}}},
            "record": {"anyOf": [{"type": "array", "items": _ADDR}, {"type": "object"}]},
            "placement": {"type": "object", "additionalProperties": {"type": "array", "items": {"type": "string"}}},
        },
    }
