"""Learning rules: small reusable objects attached to links, applied in the
learning phase after the groups of a tick.

A rule reads the link's presynaptic activity ``x`` (at the link's delay), the
target group's learning mask (the neurons it recruited or selected this tick,
:meth:`Group.recruit` / :meth:`Group.mark_learning`) or its activity, and an
optional gate (a scalar group output named by ``gate:`` in the YAML), and
modifies the link's weights in place. The rule holds no per-link state.
"""
from __future__ import annotations

from typing import ClassVar

import numpy as np

from .errors import BuildError
from .params import Param, ParamValues
from .registry import register_rule


class Rule:
    type_name: ClassVar[str] = ""
    params: ClassVar[dict[str, Param]] = {}
    #: Weight layouts (see :attr:`Topology.layout`) the rule can modify.
    layouts: ClassVar[tuple[str, ...]] = ("dense", "diag")
    #: Which neurons of the target the rule acts on: those ``recruited`` this tick,
    #: those marked ``learning`` (recruited or selected, e.g. the winner), or
    #: ``all`` (activity-driven rules).
    acts_on: ClassVar[str] = "recruited"

    @property
    def uses_mask(self) -> bool:
        return self.acts_on != "all"

    def __init__(self, p: ParamValues):
        self.p = p

    def check(self, link) -> None:
        if link.topology.layout not in self.layouts:
            raise BuildError(f"link {link.label}: learning rule '{self.type_name}' cannot modify "
                             f"'{link.topology.type_name}' weights (it works on "
                             f"{', '.join(self.layouts)} weights)")

    def apply(self, link, gate: float) -> None:
        raise NotImplementedError


def _mask_rows(link, which: str):
    m = link.target.recruit_mask if which == "recruited" else link.target.learn_mask
    return None if m is None else np.flatnonzero(m)


@register_rule("one_shot")
class OneShot(Rule):
    """One-shot copy: w_kj ← x_j for each neuron k recruited this tick (gated: only
    when the gate is > 0)."""

    def apply(self, link, gate):
        if gate <= 0:
            return
        rows = _mask_rows(link, self.acts_on)
        if rows is None or rows.size == 0:
            return
        x = link.x.reshape(-1)
        w = link.topology.w
        if link.topology.layout == "dense":
            w[rows, :] = x[None, :]
        else:
            w[rows] = x[rows]


@register_rule("binary_one_shot")
class BinaryOneShot(Rule):
    """Binary one-shot copy: w_kj ← H(x_j − θ) for each recruited neuron k
    (H the Heaviside step; θ = ``threshold``)."""

    params = {"threshold": Param(0.0, float, doc="θ of the Heaviside H(x − θ)")}

    def apply(self, link, gate):
        if gate <= 0:
            return
        rows = _mask_rows(link, self.acts_on)
        if rows is None or rows.size == 0:
            return
        b = (link.x.reshape(-1) > self.p.threshold).astype(np.float32)
        w = link.topology.w
        if link.topology.layout == "dense":
            w[rows, :] = b[None, :]
        else:
            w[rows] = b[rows]


@register_rule("hebbian")
class Hebbian(Rule):
    """Hebbian: Δw_ij = ε · g · y_i · x_j (− λ w_ij), y the target's main output,
    g the gate (1 without gate)."""

    params = {
        "rate": Param(0.01, float, low=0, doc="learning rate ε"),
        "decay": Param(0.0, float, low=0, doc="weight decay λ"),
    }
    acts_on = "all"

    def apply(self, link, gate):
        if gate == 0:
            return
        y = link.target.out[link.target.main_output].reshape(-1)
        x = link.x.reshape(-1)
        w = link.topology.w
        eps = np.float32(self.p.rate * gate)
        if self.p.decay:
            w *= np.float32(1.0 - self.p.decay)
        if link.topology.layout == "dense":
            w += eps * np.outer(y, x)
        else:
            w += eps * y * x


@register_rule("leaky_prototype")
class LeakyPrototype(Rule):
    """Leaky prototype: Δw_k = ε · g · (x − w_k) for each neuron k the target marked
    (the winner), i.e. w_k moves towards the input by a fraction ε."""

    params = {"rate": Param(0.1, float, low=0, high=1, doc="learning rate ε")}
    acts_on = "learning"

    def apply(self, link, gate):
        if gate == 0:
            return
        rows = _mask_rows(link, self.acts_on)
        if rows is None or rows.size == 0:
            return
        x = link.x.reshape(-1)
        w = link.topology.w
        eps = np.float32(self.p.rate * gate)
        if link.topology.layout == "dense":
            w[rows] += eps * (x[None, :] - w[rows])
        else:
            w[rows] += eps * (x[rows] - w[rows])
