"""Drive a group without the runtime (for unit and contract tests).

``drive(Type, params, inputs)`` builds one group with fixed input arrays (each
fed through a real link of the role's first accepted type, or ``passthrough``),
steps it and returns it; the arrays in ``inputs`` may be changed between steps
(``h.feed(role, array)``)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from .errors import BuildError, SpecError
from .group import Group, InputInfo, Port
from .links import InputLink
from .network import group_rng
from .params import ParamValues, resolve_params
from .registry import GROUPS, RULES, TOPOLOGIES


@dataclass
class Harness:
    group: Group
    ports: dict[str, Port]
    sources: dict[str, list[np.ndarray]]
    links: dict[str, list[InputLink]]

    def feed(self, role: str, array: np.ndarray, i: int = 0) -> None:
        np.copyto(self.sources[role][i], array)

    def step(self, n: int = 1) -> "Harness":
        for _ in range(n):
            self.group.step()
            for ls in self.links.values():
                for link in ls:
                    if link.rule is not None and (not link.rule.uses_mask or self.group.learning_marked):
                        link.rule.apply(link, 1.0)
            if self.group.learning_marked:
                self.group.clear_learning()
            self.group.step_index += 1
        return self

    @property
    def out(self) -> dict[str, np.ndarray]:
        return self.group.out


def drive(cls, params: dict | None = None, inputs: dict[str, list[np.ndarray]] | None = None,
          size=None, seed: int = 0, links: dict[str, dict] | None = None, name: str = "g") -> Harness:
    """Build a group of type ``cls`` (class or registered name) fed by ``inputs``.

    ``links``: per role, ``{"type": "one_to_all", "learning": "one_shot", "weights": {...}}``
    to choose the link type and rule (default: the role's first accepted type, or
    passthrough, without learning)."""
    if isinstance(cls, str):
        cls = GROUPS.get(cls)
    p = resolve_params(cls.params, dict(params or {}), lambda k: f"{cls.type_name}.params.{k}" if k else cls.type_name)
    for rule in cls.constraints:   # the rules a network file is checked against
        problem = rule.violated(p)
        if problem is not None:
            raise SpecError(f"{cls.type_name}.params.{rule.names[0]}: {problem}")
    rng = group_rng(seed, name)
    if size is None:
        size = cls.default_size
    shape = None if size is None else ((size,) if isinstance(size, (int, np.integer)) else tuple(size))
    g = cls(name, p, shape, rng)
    # the caller's arrays are used as they are, so a test can change them between steps
    inputs = {r: [np.asarray(a) for a in arrs] for r, arrs in (inputs or {}).items()}
    links = links or {}
    infos = {role: [] for role in cls.roles}
    types = {}
    for role, arrays in inputs.items():
        decl = cls.roles[role]
        spec_l = links.get(role, {})
        ltype = spec_l.get("type") or (decl.topologies[0] if decl.topologies else "passthrough")
        types[role] = ltype
        for j, a in enumerate(arrays):
            infos[role].append(InputInfo(f"src_{role}_{j}", a.shape, a.dtype, ltype))
    ports = g.setup(infos)
    problem = cls.check_ports(ports)
    if problem:
        raise BuildError(f"{cls.type_name}: setup() disagrees with the type's declared outputs: {problem}")
    if g.shape is None:
        g.shape = (ports.get(cls.main_output) or next(iter(ports.values()))).shape
    g.out = {k: np.zeros(v.shape, v.dtype) for k, v in ports.items()}
    bound: dict[str, list[InputLink]] = {r: [] for r in cls.roles}
    for role, arrays in inputs.items():
        spec_l = links.get(role, {})
        topo_cls = TOPOLOGIES.get(types[role])
        tparams = resolve_params(topo_cls.params, dict(spec_l.get("params", {})), lambda k: f"links.{role}.{k}")
        for j, a in enumerate(arrays):
            weights = spec_l.get("weights", dict(topo_cls.default_weights))
            topo = topo_cls(tparams, a.shape, g.shape, weights, group_rng(seed, f"link:{role}:{j}"),
                            f"src_{role}_{j} → {name} ({role})", Path.cwd())
            src = SimpleNamespace(name=f"src_{role}_{j}", out={"out": a})
            lspec = SimpleNamespace(role=role, delay=0)
            link = InputLink(lspec, j, src, "out", g, topo, a)
            rule = spec_l.get("learning")
            if rule is not None:
                rcls = RULES.get(rule if isinstance(rule, str) else rule["rule"])
                rp = {} if isinstance(rule, str) else {k: v for k, v in rule.items() if k != "rule"}
                link.rule = rcls(ParamValues(resolve_params(rcls.params, rp, lambda k: k).as_dict(), rcls.params))
                g.prepare_learning()
            bound[role].append(link)
    g.inputs = {r: tuple(ls) for r, ls in bound.items()}
    g.init()
    return Harness(g, ports, inputs, bound)


def make_group(cls, params: dict | None = None, inputs: dict[str, list[np.ndarray]] | None = None,
               seed: int = 0, **kw) -> Group:
    """The group of :func:`drive`, built and bound, not yet stepped."""
    return drive(cls, params, inputs, seed=seed, **kw).group
