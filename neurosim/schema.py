"""JSON Schema of the network file (``neurosim schema``), for editors: the top
level, groups with per-type parameters, links with per-type keys.

It accepts what :mod:`neurosim.spec` accepts for one file, no more: ``${name}``
wherever spec.py substitutes (every value under groups, links, scales, record
and placement), and a file with ``include:`` may leave out what its base gives
(a group redefined by ``{params: ...}`` only, a scale without ``repeat``).
"""
from __future__ import annotations

from .registry import GROUPS, RULES, TOPOLOGIES
from .spec import SCHEMA_VERSION, WEIGHT_INITS

_IDENT = r"[A-Za-z_][A-Za-z0-9_]*"
_REF = r"\$\{" + _IDENT + r"\}"
_NAME = {"type": "string", "pattern": f"^{_IDENT}$"}
# a whole-string reference takes the parameter's value with its type (spec._substitute)
_SUBST = {"type": "string", "pattern": f"^{_REF}$"}
# a string with a reference inside is interpolated: its result is a string
_TEMPLATE = {"type": "string", "pattern": _REF}
# group or group.output; with references a part may be built from params ("grid${k}.out")
_PART = rf"(?:[A-Za-z0-9_]|{_REF})+"
_ADDR = {"anyOf": [{"type": "string", "pattern": rf"^{_IDENT}(\.{_IDENT})?$"},
                   {"type": "string", "pattern": rf"^(?=.*{_REF}){_PART}(\.{_PART})?$"}]}
_DOC = {"type": "string"}


def _sub(schema: dict) -> dict:
    """``schema`` or a whole ``${name}`` (substituted before validation)."""
    return {"anyOf": [schema, _SUBST]}


def _value_schema(decl) -> dict:
    s = decl.json_schema()
    if "items" in s:  # a list's items are substituted one by one
        s["items"] = _sub(s["items"])
    # an interpolated string is a string: only a str parameter may take one
    return {"anyOf": [s, _TEMPLATE if decl.type is str else _SUBST]}


def _params_properties(decls) -> dict:
    return {k: _value_schema(d) for k, d in decls.items()}


def _variant(names: list[str], then: dict, *, default: bool = False) -> dict:
    """``then`` applies when ``type`` is one of ``names``; ``default``: also when
    ``type`` is absent (a link without type is a passthrough)."""
    cond: dict = {"properties": {"type": {"enum": names}}}
    if not default:
        cond["required"] = ["type"]
    return {"if": cond, "then": then}


def _group_schema() -> dict:
    variants = []
    for name, cls in GROUPS.items():
        params = {"type": "object", "additionalProperties": False,
                  "properties": _params_properties(cls.params)}
        # the type's declared outputs, for an editor's hover (`from: GROUP.OUTPUT`)
        outputs = "; ".join(f"{k} ({o.dtype}): {o.doc}" for k, o in cls.outputs.items())
        variants.append(_variant([name, *GROUPS.aliases_of(name)],
                                 {"properties": {"params": params}, "description": f"{name} — outputs: {outputs}"}))
    size = {"anyOf": [{"type": "integer", "minimum": 1},
                      {"type": "array", "items": _sub({"type": "integer", "minimum": 1}), "minItems": 1},
                      _SUBST]}
    return {
        "type": "object", "additionalProperties": False,
        "properties": {
            "type": {"enum": GROUPS.names(with_aliases=True)}, "size": size,
            "params": {"type": "object"}, "scale": {"type": "string"},
            "every": _sub({"type": "integer", "minimum": 1}), "doc": _DOC,
        },
        "allOf": variants,
    }


def _complete_group_schema() -> dict:
    """What a group needs when no included base can complete it: a type and the
    type's required parameters."""
    variants = []
    for name, cls in GROUPS.items():
        required = [k for k, d in cls.params.items() if d.required]
        if required:
            variants.append(_variant([name, *GROUPS.aliases_of(name)], {
                "required": ["params"], "properties": {"params": {"required": required}}}))
    return {"required": ["type"], "allOf": variants}


def _weights_schema() -> dict:
    variants = []
    for init, keys in WEIGHT_INITS.items():
        cond: dict = {"properties": {"init": {"const": init}}}
        if init != "constant":  # spec.py: a mapping without init is constant
            cond["required"] = ["init"]
        variants.append({"if": cond, "then": {"properties": {k: _sub({"type": "number"}) for k in keys}}})
    mapping = {"type": "object", "properties": {"init": {"enum": list(WEIGHT_INITS)}},
               "allOf": variants, "unevaluatedProperties": False}
    return {"anyOf": [{"type": "number"}, {"enum": list(WEIGHT_INITS)}, mapping, _SUBST]}


def _learning_schema() -> dict:
    rules = RULES.names(with_aliases=True)
    variants = [{"if": {"properties": {"rule": {"enum": [name, *RULES.aliases_of(name)]}}},
                 "then": {"properties": _params_properties(cls.params)}} for name, cls in RULES.items()]
    mapping = {"type": "object", "required": ["rule"],
               "properties": {"rule": _sub({"enum": rules}), "gate": _ADDR},
               "allOf": variants, "unevaluatedProperties": False}
    return {"anyOf": [{"enum": rules}, mapping, _SUBST]}


def _link_schema() -> dict:
    common = {
        "from": {"anyOf": [_ADDR, {"type": "array", "items": _ADDR, "minItems": 1}]}, "to": _ADDR,
        "type": {"enum": TOPOLOGIES.names(with_aliases=True)}, "role": {"type": "string"},
        "delay": _sub({"type": "integer", "minimum": 0}), "doc": _DOC,
        "weights": _weights_schema(), "learning": _learning_schema(),
    }
    variants = [_variant([name, *TOPOLOGIES.aliases_of(name)], {"properties": _params_properties(cls.params)},
                         default=name == "passthrough")
                for name, cls in TOPOLOGIES.items()]
    # unevaluated, not additional: the topology's keys are declared in the variants
    return {"type": "object", "required": ["from", "to"], "properties": common, "allOf": variants,
            "unevaluatedProperties": False}


def _record_schema() -> dict:
    every = {"type": ["object", "null"], "additionalProperties": False,
             "properties": {"every": _sub({"type": "integer", "minimum": 1})}}
    return {"anyOf": [{"type": "array", "items": _ADDR},
                      {"type": "object", "additionalProperties": every}]}


def json_schema() -> dict:
    scale = {"type": "object", "additionalProperties": False,
             "properties": {"repeat": _sub({"type": "integer", "minimum": 1}), "until": _ADDR, "doc": _DOC}}
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": "neurosim network", "type": "object", "additionalProperties": False,
        "properties": {
            "schema_version": {"const": SCHEMA_VERSION},
            "network": _NAME,
            "doc": _DOC,
            # a network parameter cannot refer to another (spec.py refuses ${...} here)
            "params": {"type": "object", "propertyNames": _NAME, "additionalProperties": {"not": _TEMPLATE}},
            "include": {"anyOf": [{"type": "string"}, {"type": "array", "items": {"type": "string"}}]},
            "groups": {"type": "object", "propertyNames": _NAME, "additionalProperties": _group_schema()},
            "links": {"type": ["array", "null"], "items": _link_schema()},
            "scales": {"type": "object", "propertyNames": _NAME, "additionalProperties": scale},
            "record": _record_schema(),
            "placement": {"type": "object", "propertyNames": _NAME, "additionalProperties": {
                "type": "array", "items": {"type": "string"}, "minItems": 1}},
        },
        # without include nothing completes the file: groups, their types and required
        # parameters, the scales' repeat must all be written here
        "if": {"required": ["include"]},
        "else": {"required": ["groups"], "properties": {
            "groups": {"minProperties": 1, "additionalProperties": {"$ref": "#/$defs/complete_group"}},
            "scales": {"additionalProperties": {"required": ["repeat"]}}}},
        "$defs": {"complete_group": _complete_group_schema()},
    }
