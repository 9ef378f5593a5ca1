"""Describe: a YAML network file → a validated, frozen :class:`NetworkSpec`.

Nothing here allocates arrays or runs anything. Every error names ``file:line``,
the path of the field (``groups.pr.params.threshold``), what was expected and
what was found, and suggests the close match for a misspelt name.
"""
from __future__ import annotations

import copy
import hashlib
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import networkx as nx

from .errors import SpecError, did_you_mean
from .params import resolve_params
from .registry import GROUPS, RULES, TOPOLOGIES
from .yamlio import Mark, YDict, YList, load_yaml

SCHEMA_VERSION = 1
TOP_KEYS = ("schema_version", "network", "doc", "params", "include", "groups", "links",
            "scales", "record", "placement")
GROUP_KEYS = ("type", "size", "params", "scale", "every", "doc")
LINK_KEYS = ("from", "to", "type", "role", "weights", "learning", "delay", "name", "doc")
SCALE_KEYS = ("repeat", "until", "doc")
WEIGHT_INITS = {
    "zeros": {}, "constant": {"value": 1.0}, "uniform": {"low": 0.0, "high": 1.0},
    "normal": {"mean": 0.0, "std": 1.0},
}
_NAME = re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$")
_NAME_RULE = "that starts with a letter (or _) and holds only letters, digits and _"
_REF = re.compile(r"\$\{([^}]*)\}")


# --------------------------------------------------------------------- spec objects
@dataclass(frozen=True)
class GroupSpec:
    name: str
    type: str
    size: tuple[int, ...] | None
    params: dict
    scale: str | None
    every: int
    mark: Mark | None = field(default=None, compare=False)


@dataclass(frozen=True)
class LinkSpec:
    source: str            # group name
    output: str | None     # None: the source's main output
    target: str
    type: str
    role: str
    params: dict           # topology params
    weights: dict          # {"init": ..., ...}
    learning: dict | None  # {"rule": ..., "gate": "g.out" | None, **rule params}
    delay: int
    mark: Mark | None = field(default=None, compare=False)
    name: str | None = None   # for `record: [NAME.w]` and `watch`

    @property
    def label(self) -> str:
        src = self.source + (f".{self.output}" if self.output else "")
        return f"{src} → {self.target} ({self.role})"


@dataclass(frozen=True)
class ScaleSpec:
    name: str
    repeat: int
    until: tuple[str, str | None] | None
    mark: Mark | None = field(default=None, compare=False)


@dataclass(frozen=True)
class RecordSpec:
    """What to record: a group's output (``kind`` "output", ``output`` None for the
    main one), a declared state array of a group ("state", ``output`` its name), or
    the weights of link number ``link`` ("weights", ``group`` the link's name or
    ``links[N]``)."""

    group: str
    output: str | None
    every: int = 1
    mark: Mark | None = field(default=None, compare=False)
    kind: str = "output"
    link: int | None = None

    @property
    def key(self) -> str:
        if self.kind == "state":
            return f"{self.group}.state.{self.output}"
        if self.kind == "weights":
            return f"{self.group}.w"
        return self.group + (f".{self.output}" if self.output else "")


@dataclass(frozen=True)
class NetworkSpec:
    name: str
    doc: str
    source: str
    params: dict
    groups: dict[str, GroupSpec]
    links: tuple[LinkSpec, ...]
    scales: dict[str, ScaleSpec]
    record: tuple[RecordSpec, ...]
    placement: dict[str, tuple[str, ...]] | None
    files: tuple[str, ...] = ()

    def to_data(self) -> dict:
        """Plain data of the resolved network (for the manifest and the hash)."""
        return {
            "schema_version": SCHEMA_VERSION, "network": self.name, "params": self.params,
            "groups": {n: {"type": g.type, "size": list(g.size) if g.size else None,
                           "params": g.params, "scale": g.scale, "every": g.every}
                       for n, g in self.groups.items()},
            "links": [{"from": l.source + (f".{l.output}" if l.output else ""), "to": l.target,
                       "type": l.type, "role": l.role, "params": l.params, "weights": l.weights,
                       "learning": l.learning, "delay": l.delay, **({"name": l.name} if l.name else {})}
                      for l in self.links],
            "scales": {n: {"repeat": s.repeat, "until": ".".join(x for x in s.until if x) if s.until else None}
                       for n, s in self.scales.items()},
            "record": [r.key for r in self.record],
            "placement": {k: list(v) for k, v in self.placement.items()} if self.placement else None,
        }

    @property
    def hash(self) -> str:
        blob = json.dumps(self.to_data(), sort_keys=True, default=str).encode()
        return hashlib.sha256(blob).hexdigest()

    def delay0_graph(self) -> nx.DiGraph:
        g = nx.DiGraph()
        g.add_nodes_from(self.groups)
        for l in self.links:
            if l.delay == 0:
                g.add_edge(l.source, l.target)
        return g


# --------------------------------------------------------------------- loading
def load_spec(path: str | Path, overrides: dict[str, Any] | None = None, *,
              record: list[str] | None = None) -> NetworkSpec:
    """Load, merge includes, substitute ``${params}``, validate.

    ``overrides``: ``{"vigilance": 0.9, "groups.pr.params.threshold": 0.8}``
    (network params by name, anything else by dotted path)."""
    path = Path(path)
    doc = _load_with_includes(path, [])
    overrides = dict(overrides or {})
    _apply_path_overrides(doc, {k: v for k, v in overrides.items() if "." in k})
    net_overrides = {k: v for k, v in overrides.items() if "." not in k}
    return _validate(doc, path, net_overrides, record)


def _display(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def _load_with_includes(path: Path, chain: list[Path]) -> YDict:
    real = path.resolve()
    if real in chain:
        cycle = " → ".join(_display(p) for p in chain + [real])
        raise SpecError(f"{_display(chain[-1])}: include loop: {cycle}")
    doc = load_yaml(path, display=_display(path))
    if isinstance(doc, dict) and not doc and not chain:
        raise SpecError(f"{doc.mark}: the file is empty (a network file holds at least groups:, "
                        f"e.g. examples/tour.yaml)")
    if not isinstance(doc, dict):
        raise SpecError(f"{doc.mark}: a network file must be a mapping "
                        f"(network:, groups:, links:, ...), got a {type(doc).__name__}")
    for key in doc:
        if key not in TOP_KEYS:
            raise SpecError(f"{doc.mark_of(key)} {key}: unknown top-level key{did_you_mean(key, TOP_KEYS)} "
                            f"(expected one of: {', '.join(TOP_KEYS)})")
    version = doc.get("schema_version", SCHEMA_VERSION)
    if version != SCHEMA_VERSION:
        raise SpecError(f"{doc.mark_of('schema_version')} schema_version: expected {SCHEMA_VERSION}, "
                        f"got {version!r} (this neurosim reads schema version {SCHEMA_VERSION})")
    includes = doc.get("include", [])
    if isinstance(includes, str):
        includes = YList([includes], mark=doc.mark_of("include"))
        includes.marks = [doc.mark_of("include")]
    if not isinstance(includes, list):
        raise SpecError(f"{doc.mark_of('include')} include: expected a file name or a list of "
                        f"file names, got {includes!r}")
    merged = YDict(mark=doc.mark)
    for i, inc in enumerate(includes):
        where = includes.mark_of(i) if isinstance(includes, YList) else doc.mark_of("include")
        if not isinstance(inc, str):
            raise SpecError(f"{where} include[{i}]: expected a file name, got {inc!r}")
        inc_path = (path.parent / inc)
        if not inc_path.exists():
            raise SpecError(f"{where} include[{i}]: file '{inc}' not found (looked for {_display(inc_path)})")
        merged = _merge_docs(merged, _load_with_includes(inc_path, chain + [real]))
    merged = _merge_docs(merged, doc)
    merged.pop("include", None)
    files = list(merged.get("__files__", [])) + [_display(path)]
    merged["__files__"] = files
    return merged


def _merge_docs(base: YDict, top: YDict) -> YDict:
    """Merge an included document (``base``) under the including one (``top``):
    params, groups and scales are merged per key (a group redefined in ``top`` is
    deep-merged over the base's, so a variant changes one parameter in one line);
    links are concatenated; ``record`` is the union; the other keys are ``top``'s."""
    out = YDict(mark=top.mark or base.mark)
    out.marks = dict(base.marks)
    for k, v in base.items():
        out[k] = v
    for k, v in top.items():
        out.marks[k] = top.mark_of(k)
        if k in ("params", "groups", "scales") and isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        elif k == "links" and isinstance(v, list) and isinstance(out.get(k), list):
            lst = YList(list(out[k]) + list(v), mark=v.mark)
            lst.marks = list(getattr(out[k], "marks", [])) + list(getattr(v, "marks", []))
            out[k] = lst
        elif k == "record" and isinstance(v, list) and isinstance(out.get(k), list):
            lst = YList(list(out[k]), mark=v.mark)
            lst.marks = list(getattr(out[k], "marks", []))
            for i, item in enumerate(v):
                if item not in lst:
                    lst.append(item)
                    lst.marks.append(v.mark_of(i))
            out[k] = lst
        elif k == "__files__":
            out[k] = list(out.get(k, [])) + [f for f in v if f not in out.get(k, [])]
        else:
            out[k] = v
    return out


def _deep_merge(a: dict, b: dict) -> YDict:
    out = YDict(mark=getattr(b, "mark", None) or getattr(a, "mark", None))
    out.marks = dict(getattr(a, "marks", {}))
    out.update(a)
    for k, v in b.items():
        out.marks[k] = b.mark_of(k) if isinstance(b, YDict) else out.marks.get(k)
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = _deep_merge(out[k], v)
        else:
            out[k] = v
    return out


# Where --set may create a mapping the file leaves out: the positions where the
# format has a mapping of free keys ("*" any name, "#" any list index). A named
# entry (groups.NAME, scales.NAME) is never created, so a misspelt name fails.
_CREATABLE = (("params",), ("groups", "*", "params"),
              ("links", "#", "weights"), ("links", "#", "learning"))


def _fits(pattern: tuple[str, ...], parts: list[str]) -> bool:
    return len(pattern) == len(parts) and all(
        p == "*" or (p == "#" and k.isdigit()) or p == k for p, k in zip(pattern, parts))


def _creatable(parts: list[str]) -> bool:
    return any(_fits(p, parts) for p in _CREATABLE)


def _creatable_names(parent: list[str]) -> list[str]:
    """The fields --set may create under ``parent`` (for the did-you-mean of a misspelt one)."""
    return [p[-1] for p in _CREATABLE if p[-1] not in "*#" and _fits(p[:-1], parent)]


def _apply_path_overrides(doc: YDict, overrides: dict[str, Any]) -> None:
    for dotted, value in overrides.items():
        parts = dotted.split(".")
        node = doc
        for i in range(len(parts) - 1):
            node = _override_step(node, parts, i, dotted)
        if not isinstance(node, dict):
            raise SpecError(f"--set {dotted}: '{'.'.join(parts[:-1])}' is not a mapping")
        node[parts[-1]] = value  # a new key is checked by the validation like a written one


def _override_step(node, parts: list[str], i: int, dotted: str):
    """The child ``parts[i]`` of ``node``, created if the format has a mapping there."""
    part = parts[i]
    if isinstance(node, list) and part.isdigit() and int(part) < len(node):
        return node[int(part)]
    if isinstance(node, dict) and node.get(part) is None and _creatable(parts[:i + 1]):
        # placed at its parent's line, so a later error on a key in it still names file:line
        node[part] = YDict(mark=node.mark_of(part) if isinstance(node, YDict) else None)
        return node[part]
    if not isinstance(node, dict) or part not in node:
        keys = list(node) + _creatable_names(parts[:i]) if isinstance(node, dict) else []
        raise SpecError(f"--set {dotted}: no field '{'.'.join(parts[:i + 1])}' in the network"
                        f"{did_you_mean(part, keys)}")
    return node[part]


# --------------------------------------------------------------------- validation
class _Ctx:
    """Where we are while validating: the error prefix ``file:line path``."""

    def __init__(self, container, key, path: str, parent: "_Ctx | None" = None):
        self.container, self.key, self.path = container, key, path
        self.parent = parent

    def mark(self):
        c = self.container
        m = c.mark_of(self.key) if isinstance(c, (YDict, YList)) else None
        # a shorthand expanded here (`learning: one_shot` → {rule: one_shot}) has no
        # marks of its own: it was written where its parent was
        return m if m is not None or self.parent is None else self.parent.mark()

    def prefix(self) -> str:
        m = self.mark()
        return f"{m} {self.path}" if m else self.path

    def err(self, message: str) -> SpecError:
        return SpecError(f"{self.prefix()}: {message}")

    def where(self, node):
        """The ``where(key)`` callback of :func:`resolve_params` for the mapping ``node``."""
        return lambda k: (self.child(node, k) if k is not None else self).prefix()

    def child(self, container, key, name=None) -> "_Ctx":
        return _Ctx(container, key, f"{self.path}.{name if name is not None else key}", self)


def _validate(doc: YDict, path: Path, net_overrides: dict, record_override) -> NetworkSpec:
    root = _Ctx(doc, None, "")
    name = doc.get("network", path.stem)
    if not isinstance(name, str) or not _NAME.match(name):
        if "network" not in doc:   # the name was taken from the file's name: say so
            raise SpecError(f"{doc.mark} network: no `network:` name, and the file name {name!r} is not "
                            f"one (a name {_NAME_RULE}); add `network: NAME`")
        raise _Ctx(doc, "network", "network").err(f"expected a name {_NAME_RULE}, got {name!r}")
    text = doc.get("doc", "")
    if not isinstance(text, str):
        raise _Ctx(doc, "doc", "doc").err(f"expected a string, got {text!r}")

    params = doc.get("params", YDict())
    pctx = _Ctx(doc, "params", "params")
    if not isinstance(params, dict):
        raise pctx.err(f"expected a mapping of name: value, got {params!r}")
    params = dict(params)
    for k, v in params.items():
        if not isinstance(k, str) or not _NAME.match(k):
            raise pctx.child(doc["params"], k).err("a parameter name must be an identifier")
        if isinstance(v, str) and _REF.search(v):
            raise pctx.child(doc["params"], k).err("a network parameter cannot refer to another (${...})")
    for k, v in net_overrides.items():
        if k not in params:
            raise SpecError(f"--set {k}: unknown network parameter{did_you_mean(k, params)}"
                            f" (network parameters: {', '.join(sorted(params)) or 'none'};"
                            f" use a dotted path like groups.NAME.params.KEY for anything else)")
        old = params[k]
        if isinstance(old, (int, float)) and not isinstance(old, bool) and isinstance(v, (int, float)) \
                and not isinstance(v, bool):
            v = type(old)(v) if isinstance(old, float) or float(v).is_integer() else v
        params[k] = v

    for key in ("groups", "links", "scales", "record", "placement"):
        if key in doc:
            doc[key] = _substitute(doc[key], params, _Ctx(doc, key, key))

    scales = _validate_scales(doc, root)
    groups = _validate_groups(doc, scales)
    links = _validate_links(doc, groups)
    _check_roles(groups, links)
    _check_scales_until(scales, groups)
    _check_cycles(groups, links)
    rec = _validate_record(doc, groups, record_override, links)
    placement = _validate_placement(doc, groups)
    return NetworkSpec(name=name, doc=text, source=_display(path), params=params, groups=groups,
                       links=tuple(links), scales=scales, record=tuple(rec), placement=placement,
                       files=tuple(doc.get("__files__", ())))


def _substitute(node, params: dict, ctx: _Ctx):
    """Replace ``${name}`` in every string: a whole-string reference takes the
    parameter's value with its type; a reference inside a string is interpolated."""
    if isinstance(node, dict):
        out = YDict(mark=getattr(node, "mark", None))
        out.marks = dict(getattr(node, "marks", {}))
        for k, v in node.items():
            out[k] = _substitute(v, params, ctx.child(node, k))
        return out
    if isinstance(node, list):
        out = YList(mark=getattr(node, "mark", None))
        out.marks = list(getattr(node, "marks", []))
        for i, v in enumerate(node):
            out.append(_substitute(v, params, _Ctx(node, i, f"{ctx.path}[{i}]")))
        return out
    if isinstance(node, str) and "${" in node:
        refs = _REF.findall(node)
        if node.count("${") != len(refs):
            raise ctx.err(f"unterminated '${{' in {node!r}")
        for r in refs:
            if r not in params:
                raise ctx.err(f"unknown network parameter '${{{r}}}'{did_you_mean(r, params)}"
                              f" (defined: {', '.join(sorted(params)) or 'none'})")
        whole = _REF.fullmatch(node)
        if whole:
            return copy.deepcopy(params[whole.group(1)])
        return _REF.sub(lambda m: str(params[m.group(1)]), node)
    return node


def _mapping(node, ctx: _Ctx, what: str) -> dict:
    if node is None:
        return YDict(mark=ctx.mark())
    if not isinstance(node, dict):
        raise ctx.err(f"expected {what}, got {node!r}")
    return node


def _check_keys(node: dict, allowed, ctx: _Ctx, what: str):
    for k in node:
        if k not in allowed:
            raise ctx.child(node, k).err(f"unknown key in {what}{did_you_mean(k, allowed)} "
                                         f"(allowed: {', '.join(allowed)})")


def _positive_int(value, ctx: _Ctx, *, minimum=1) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
        raise ctx.err(f"expected an integer ≥ {minimum}, got {value!r}")
    return value


def _validate_scales(doc: YDict, root) -> dict[str, ScaleSpec]:
    ctx = _Ctx(doc, "scales", "scales")
    node = _mapping(doc.get("scales"), ctx, "a mapping of scale name: {repeat, until}")
    scales = {}
    for name, body in node.items():
        sctx = ctx.child(node, name)
        if not isinstance(name, str) or not _NAME.match(name):
            raise sctx.err("a scale name must be an identifier")
        body = _mapping(body, sctx, "a mapping {repeat: N, until: group.output}")
        _check_keys(body, SCALE_KEYS, sctx, "a scale")
        if "repeat" not in body:
            raise sctx.err("missing 'repeat' (the number of inner iterations per outer step, "
                           "or their maximum when 'until' is given)")
        repeat = _positive_int(body["repeat"], sctx.child(body, "repeat"))
        until = body.get("until")
        if until is not None:
            if not isinstance(until, str):
                raise sctx.child(body, "until").err(f"expected group.output, got {until!r}")
            g, _, o = until.partition(".")
            until = (g, o or None)
        scales[name] = ScaleSpec(name, repeat, until, node.mark_of(name))
    return scales


def _validate_groups(doc: YDict, scales) -> dict[str, GroupSpec]:
    ctx = _Ctx(doc, "groups", "groups")
    node = doc.get("groups")
    if node is None or (isinstance(node, dict) and not node):
        raise ctx.err("a network needs at least one group (groups: {name: {type: ...}})")
    node = _mapping(node, ctx, "a mapping of group name: {type, size, params}")
    groups = {}
    for name, body in node.items():
        gctx = ctx.child(node, name)
        if not isinstance(name, str) or not _NAME.match(name):
            raise gctx.err(f"expected a group name {_NAME_RULE}, got {name!r}")
        body = _mapping(body, gctx, "a mapping {type: ..., params: ...}")
        _check_keys(body, GROUP_KEYS, gctx, "a group")
        if "type" not in body:
            raise gctx.err("missing 'type' (see `neurosim list` for the group types)")
        tctx = gctx.child(body, "type")
        if not isinstance(body["type"], str):
            raise tctx.err(f"expected a group type name, got {body['type']!r}")
        cls = GROUPS.get(body["type"], where=tctx.prefix())
        size = body.get("size")
        if size is not None:
            sctx = gctx.child(body, "size")
            if isinstance(size, int) and not isinstance(size, bool):
                size = (_positive_int(size, sctx),)
            elif isinstance(size, list) and size:
                size = tuple(_positive_int(s, sctx) for s in size)
            else:
                raise sctx.err(f"expected a positive integer or a list of them (a shape), got {size!r}")
        pnode = _mapping(body.get("params"), gctx.child(body, "params"), "a mapping of parameters")
        pc = gctx.child(body, "params")
        resolved = resolve_params(cls.params, dict(pnode), pc.where(pnode))
        for rule in cls.constraints:
            problem = rule.violated(resolved)
            if problem is not None:
                first = next((k for k in rule.names if k in pnode), None)
                where = pc.child(pnode, first) if first is not None else pc.child(pnode, rule.names[0])
                raise where.err(f"{problem} ({cls.type_name})")
        scale = body.get("scale")
        if scale is not None and not isinstance(scale, str):
            raise gctx.child(body, "scale").err(f"expected the name of a scale, got {scale!r}")
        if scale is not None and scale not in scales:
            raise gctx.child(body, "scale").err(f"unknown scale '{scale}'{did_you_mean(scale, scales)}"
                                                f" (declare it under scales:)")
        every = body.get("every", 1)
        every = _positive_int(every, gctx.child(body, "every"))
        if scale is not None and every != 1:
            raise gctx.child(body, "every").err("a group in an inner scale cannot also have 'every'")
        groups[name] = GroupSpec(name, cls.type_name, size, resolved.as_dict(), scale, every,
                                 node.mark_of(name))
    return groups


def _split_address(addr, ctx: _Ctx, groups) -> tuple[str, str | None]:
    if not isinstance(addr, str):
        raise ctx.err(f"expected a group or group.output, got {addr!r}")
    g, _, o = addr.partition(".")
    if g not in groups:
        raise ctx.err(f"unknown group '{g}'{did_you_mean(g, groups)}")
    return g, (o or None)


def _validate_links(doc: YDict, groups) -> list[LinkSpec]:
    ctx = _Ctx(doc, "links", "links")
    node = doc.get("links", YList())
    if node is None:
        node = YList()
    if not isinstance(node, list):
        raise ctx.err(f"expected a list of links, got {node!r}")
    links = []
    names: dict[str, Any] = {}
    for i, body in enumerate(node):
        lctx = _Ctx(node, i, f"links[{i}]")
        body = _mapping(body, lctx, "a mapping {from: ..., to: ...}")
        for req in ("from", "to"):
            if req not in body:
                raise lctx.err(f"missing '{req}'")
        ltype = body.get("type", "passthrough")
        tctx = lctx.child(body, "type")
        if not isinstance(ltype, str):
            raise tctx.err(f"expected a link type name, got {ltype!r}")
        topo = TOPOLOGIES.get(ltype, where=tctx.prefix())
        allowed = LINK_KEYS + tuple(topo.params)
        _check_keys(body, allowed, lctx, f"a link of type {topo.type_name}")
        tparams = {k: body[k] for k in topo.params if k in body}
        tparams = resolve_params(topo.params, tparams, lctx.where(body)).as_dict()
        target, tout = _split_address(body["to"], lctx.child(body, "to"), groups)
        if tout is not None:
            raise lctx.child(body, "to").err(f"a link feeds a group (and a role), not an output: "
                                             f"write to: {target}, role: {tout}?")
        sources = body["from"] if isinstance(body["from"], list) else [body["from"]]
        cls = GROUPS.get(groups[target].type)
        role = body.get("role")
        rctx = lctx.child(body, "role")
        if role is None:
            if len(cls.roles) == 1:
                role = next(iter(cls.roles))
            elif "in" in cls.roles:
                role = "in"
            else:
                roles = ", ".join(cls.roles) or "none"
                raise lctx.err(f"missing 'role': group '{target}' ({cls.type_name}) has inputs {roles}")
        if not isinstance(role, str) or role not in cls.roles:
            roles = ", ".join(cls.roles) or "none"
            raise rctx.err(f"group '{target}' ({cls.type_name}) has no input role '{role}'"
                           f"{did_you_mean(role, cls.roles)} (roles: {roles})")
        spec_role = cls.roles[role]
        if spec_role.topologies is not None and topo.type_name not in spec_role.topologies:
            raise tctx.err(f"role '{role}' of {cls.type_name} accepts links of type "
                           f"{', '.join(spec_role.topologies)}, not '{topo.type_name}'")
        delay = body.get("delay", 0)
        delay = _positive_int(delay, lctx.child(body, "delay"), minimum=0)
        lname = body.get("name")
        if lname is not None:
            nctx = lctx.child(body, "name")
            if not isinstance(lname, str) or not _NAME.match(lname):
                raise nctx.err(f"a link name must be an identifier (a letter or _, then letters, digits, _), "
                               f"got {lname!r}")
            if lname in groups:
                raise nctx.err(f"'{lname}' is already a group name (a link's name must differ from every group's)")
            if lname in names:
                raise nctx.err(f"duplicate link name '{lname}' (first at {names[lname]})")
            if isinstance(body["from"], list):
                raise nctx.err("a named link has one source (a list in `from:` makes one link per source)")
            names[lname] = nctx.mark()
        weights = _validate_weights(body.get("weights"), lctx.child(body, "weights"), topo)
        learning = _validate_learning(body.get("learning"), lctx.child(body, "learning"), topo, groups)
        for j, src in enumerate(sources):
            sctx = lctx.child(body, "from") if len(sources) == 1 else _Ctx(body["from"], j, f"links[{i}].from[{j}]")
            g, o = _split_address(src, sctx, groups)
            links.append(LinkSpec(g, o, target, topo.type_name, role, tparams, weights, learning, delay,
                                  node.mark_of(i), lname))
    return links


def _validate_weights(w, ctx: _Ctx, topo) -> dict:
    if w is None:
        return dict(topo.default_weights)
    if isinstance(w, (int, float)) and not isinstance(w, bool):
        return {"init": "constant", "value": float(w)}
    if isinstance(w, str):
        w = {"init": w}
    if not isinstance(w, dict):
        raise ctx.err(f"expected a number, an init name or a mapping {{init: ..., ...}}, got {w!r}")
    init = w.get("init", "constant")
    if not isinstance(init, str) or init not in WEIGHT_INITS:
        raise ctx.err(f"unknown weight init '{init}'{did_you_mean(init, WEIGHT_INITS)} "
                      f"(one of: {', '.join(WEIGHT_INITS)})")
    out = {"init": init, **WEIGHT_INITS[init]}
    for k, v in w.items():
        if k == "init":
            continue
        if k not in WEIGHT_INITS[init]:
            raise ctx.child(w, k).err(f"unknown key for weights '{init}'"
                                      f"{did_you_mean(k, WEIGHT_INITS[init])} "
                                      f"(allowed: {', '.join(WEIGHT_INITS[init]) or 'none'})")
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            raise ctx.child(w, k).err(f"expected a number, got {v!r}")
        out[k] = float(v)
    if init == "normal" and out["std"] < 0:
        raise ctx.child(w, "std").err(f"expected a number ≥ 0, got {out['std']}")
    if init == "uniform" and out["low"] > out["high"]:
        raise ctx.err(f"uniform weights need low ≤ high, got low={out['low']}, high={out['high']}")
    return out


def _validate_learning(l, ctx: _Ctx, topo, groups) -> dict | None:
    if l is None:
        return None
    if isinstance(l, str):
        l = {"rule": l}
    if not isinstance(l, dict) or "rule" not in l:
        raise ctx.err(f"expected a rule name or a mapping {{rule: ..., gate: group.output, ...}}, got {l!r}")
    rctx = ctx.child(l, "rule")
    if not isinstance(l["rule"], str):
        raise rctx.err(f"expected a learning rule name, got {l['rule']!r}")
    rule = RULES.get(l["rule"], where=rctx.prefix())
    if not topo.learnable:
        raise ctx.err(f"links of type '{topo.type_name}' have no weights to learn")
    allowed = ("rule", "gate") + tuple(rule.params)
    _check_keys(l, allowed, ctx, f"learning rule {rule.type_name}")
    rparams = {k: l[k] for k in rule.params if k in l}
    rparams = resolve_params(rule.params, rparams, ctx.where(l)).as_dict()
    gate = l.get("gate")
    if gate is not None:
        g, o = _split_address(gate, ctx.child(l, "gate"), groups)
        gate = g + (f".{o}" if o else "")
    return {"rule": rule.type_name, "gate": gate, **rparams}


def _check_roles(groups, links):
    by_target: dict[str, dict[str, list[LinkSpec]]] = {}
    for l in links:
        by_target.setdefault(l.target, {}).setdefault(l.role, []).append(l)
    for name, g in groups.items():
        cls = GROUPS.get(g.type)
        fed = by_target.get(name, {})
        for role, decl in cls.roles.items():
            if decl.required and role not in fed:
                raise SpecError(f"{g.mark} groups.{name}: required input role '{role}' of "
                                f"{cls.type_name} is not fed by any link ({decl.doc or 'no doc'})")
            if not decl.multiple and len(fed.get(role, [])) > 1:
                ls = fed[role]
                raise SpecError(f"{ls[1].mark} links: role '{role}' of group '{name}' takes one link, "
                                f"but {len(ls)} feed it ({', '.join(l.label for l in ls)})")


def _check_scales_until(scales, groups):
    for s in scales.values():
        members = [n for n, g in groups.items() if g.scale == s.name]
        if not members:
            raise SpecError(f"{s.mark} scales.{s.name}: no group belongs to this scale "
                            f"(set `scale: {s.name}` on its groups)")
        if s.until is not None:
            g = s.until[0]
            if g not in groups:
                raise SpecError(f"{s.mark} scales.{s.name}.until: unknown group '{g}'{did_you_mean(g, groups)}")
            if groups[g].scale != s.name:
                raise SpecError(f"{s.mark} scales.{s.name}.until: group '{g}' is not in scale "
                                f"'{s.name}' (the loop can only be ended by one of its own groups)")


def _check_cycles(groups, links):
    g = nx.DiGraph()
    g.add_nodes_from(groups)
    first: dict[tuple[str, str], LinkSpec] = {}
    for l in links:
        if l.delay == 0:
            g.add_edge(l.source, l.target)
            first.setdefault((l.source, l.target), l)
    try:
        cycle = nx.find_cycle(g)
    except nx.NetworkXNoCycle:
        return
    names = [a for a, _ in cycle] + [cycle[0][0]]
    mark = first[cycle[-1]].mark
    raise SpecError(f"{mark} links: cycle of delay-0 links: {' → '.join(names)}; "
                    f"give one of these links `delay: 1` (feedback reads the previous step)")


_LINK_INDEX = re.compile(r"^links\[(\d+)\]$")


def _record_target(addr, ctx: _Ctx, groups, links) -> tuple:
    """(group or link label, output or state name, kind, link index) of a record address:
    ``G``, ``G.OUT``, ``G.state.NAME``, ``LINK.w`` (a link's ``name:``) or ``links[N].w``."""
    if not isinstance(addr, str):
        raise ctx.err(f"expected group[.output], group.state.NAME or LINK.w, got {addr!r}")
    head, _, rest = addr.partition(".")
    named = {l.name: i for i, l in enumerate(links) if l.name}
    m = _LINK_INDEX.match(head)
    if m or head in named:
        index = int(m.group(1)) if m else named[head]
        if index >= len(links):
            raise ctx.err(f"no link {head}: the network has {len(links)} link(s) (links[0] … links[{len(links) - 1}])")
        if rest != "w":
            raise ctx.err(f"a link records its weights: write {head}.w (got {addr!r})")
        return head, "w", "weights", index
    if head in groups and rest.startswith("state."):
        name = rest[len("state."):]
        cls = GROUPS.get(groups[head].type)
        if name not in cls.state:
            raise ctx.err(f"group '{head}' ({cls.type_name}) has no state array '{name}'"
                          f"{did_you_mean(name, cls.state)} (state: {', '.join(cls.state) or 'none'})")
        return head, name, "state", None
    if head not in groups:
        what = "group or link name" if named else "group"
        raise ctx.err(f"unknown {what} '{head}'{did_you_mean(head, [*groups, *named])}"
                      + (f" (named links: {', '.join(named)})" if named else ""))
    g, o = _split_address(addr, ctx, groups)
    return g, o, "output", None


def parse_address(address: str, spec: "NetworkSpec", where: str = "") -> RecordSpec:
    """A record/watch address (``G``, ``G.OUT``, ``G.state.NAME``, ``LINK.w``,
    ``links[N].w``) of ``spec``, checked; ``where`` prefixes an error."""
    g, o, kind, index = _record_target(address, _Ctx(None, None, where or address), spec.groups, spec.links)
    return RecordSpec(g, o, 1, None, kind, index)


def _validate_record(doc, groups, override, links=()) -> list[RecordSpec]:
    ctx = _Ctx(doc, "record", "record")
    node = doc.get("record", YList())
    items: list[tuple[Any, _Ctx]] = []
    if isinstance(node, list):
        items = [(v, _Ctx(node, i, f"record[{i}]")) for i, v in enumerate(node)]
    elif isinstance(node, dict):
        items = [({k: v}, ctx.child(node, k)) for k, v in node.items()]
    elif node is not None:
        raise ctx.err(f"expected a list of group[.output] or a mapping group[.output]: {{every: N}}, got {node!r}")
    for r in override or []:
        items.append((r, _Ctx(None, None, f"--record {r}")))
    out, seen = [], set()
    for v, c in items:
        every = 1
        if isinstance(v, dict):
            (addr, opts), = v.items()
            if opts is not None:
                if not isinstance(opts, dict) or set(opts) - {"every"}:
                    raise c.err(f"expected {{every: N}}, got {opts!r}")
                every = _positive_int(opts.get("every", 1), c)
        else:
            addr = v
        g, o, kind, index = _record_target(addr, c, groups, links)
        key = (g, o, kind)
        if key in seen:
            continue
        seen.add(key)
        out.append(RecordSpec(g, o, every, c.mark(), kind, index))
    return out


def _validate_placement(doc, groups):
    if "placement" not in doc or doc["placement"] is None:
        return None
    ctx = _Ctx(doc, "placement", "placement")
    node = _mapping(doc["placement"], ctx, "a mapping node: [groups...]")
    if not node:
        raise ctx.err("expected at least one node")
    placed: dict[str, str] = {}
    out = {}
    for node_name, members in node.items():
        nctx = ctx.child(node, node_name)
        if not isinstance(node_name, str) or not _NAME.match(node_name):
            raise nctx.err("a node name must be an identifier")
        if not isinstance(members, list) or not members:
            raise nctx.err(f"expected a non-empty list of group names, got {members!r}")
        for j, gname in enumerate(members):
            gctx = _Ctx(members, j, f"placement.{node_name}[{j}]")
            if not isinstance(gname, str) or gname not in groups:
                raise gctx.err(f"unknown group '{gname}'{did_you_mean(gname, groups)}")
            if gname in placed:
                raise gctx.err(f"group '{gname}' is already placed on node '{placed[gname]}' "
                               f"(each group runs on exactly one node)")
            placed[gname] = node_name
        out[node_name] = tuple(members)
    missing = [g for g in groups if g not in placed]
    if missing:
        raise ctx.err(f"groups not placed on any node: {', '.join(missing)} (every group is placed once)")
    return out
