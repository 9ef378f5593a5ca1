"""Group types used only by the engine's tests (registered under ``test.*``,
which the shared contract suite skips)."""
from __future__ import annotations

import numpy as np
from numba import njit

from neurosim import BuildError, EndOfData, Group, Input, Param, Port, register_group


@register_group("test.copy")
class Copy(Group):
    """y = x (a copy of its input)."""

    roles = {"in": Input(required=True)}

    def setup(self, inputs):
        self.shape = inputs["in"][0].shape or self.shape
        return {"out": Port(self.shape)}

    def step(self):
        self.out["out"][...] = self.x("in")


@register_group("test.raises")
class Raises(Group):
    """Raises RuntimeError at step ``at``."""

    params = {"at": Param(3, int, low=0)}
    roles = {"in": Input()}
    default_size = 4

    def step(self):
        if self.step_index == self.p.at:
            raise RuntimeError("boom")


@register_group("test.nan")
class MakesNaN(Group):
    """Writes NaN at step ``at``."""

    params = {"at": Param(2, int, low=0)}
    default_size = 4

    def step(self):
        self.out["out"][...] = np.nan if self.step_index == self.p.at else 1.0


@register_group("test.finite_source")
class FiniteSource(Group):
    """Emits 0, 1, …, length−1 then ends."""

    params = {"length": Param(7, int, low=1)}
    default_size = 1
    state = ("i",)

    def setup(self, inputs):
        self.i = 0
        return {"out": Port((1,))}

    def length(self):
        return self.p.length

    def step(self):
        if self.i >= self.p.length:
            raise EndOfData
        self.out["out"][0] = self.i
        self.i += 1


@njit(nogil=True, cache=True)
def _busy(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = np.sin(x[i] + out[i] * 1e-3 + r)


@register_group("test.busy")
class Busy(Group):
    """About ``reps``·n sines of numba work per step (for the thread tests)."""

    params = {"reps": Param(200, int, low=1)}
    roles = {"in": Input(required=True)}
    default_size = 1000

    def setup(self, inputs):
        return {"out": Port(self.shape)}

    def step(self):
        _busy(self.x("in").reshape(-1), self.out["out"].reshape(-1), self.p.reps)


@register_group("test.bool_source")
class BoolSource(Group):
    """A boolean output (for dtype checks)."""

    default_size = 4

    def setup(self, inputs):
        return {"out": Port(self.shape, np.bool_)}

    def step(self):
        pass


@register_group("test.refuses")
class Refuses(Group):
    """setup() refuses its parameter, naming itself the way group types do."""

    params = {"n": Param(3, int, doc="must be even")}

    def setup(self, inputs):
        if self.p.n % 2:
            raise BuildError(f"group '{self.name}' (test.refuses): n ({self.p.n}) must be even")
        return {"out": Port(self.shape)}

    def step(self):
        pass


@register_group("test.needs_float")
class NeedsFloat(Group):
    """Accepts float input only, 1-D."""

    roles = {"in": Input(required=True, dtype="float", ndim=1)}
    default_size = 4

    def step(self):
        pass
