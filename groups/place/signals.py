"""The learn signal of a place-cell network: supervised schedule and/or novelty."""
from __future__ import annotations

import numpy as np

from neurosim import Group, Input, Output, Param, Port, register_group


@register_group("place.learn_signal")
class LearnSignal(Group):
    """Learn signal R(t) for Pr, PrPh and EC-DG (and PerAc): 1 when a place is learned.

        R(t) = 1  if t ∈ steps,  or (period and t ≥ phase and (t − phase) mod period = 0 and t < stop),
                  or novel(t) > 0.5          (the EC-DG novelty, fed back with delay 1)
        R(t) = 0  otherwise

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.3 and 4: the experiments
    learn places at chosen positions (supervised: 5 aligned places, Figs. 9, 11, 12;
    8 places around the goal, Fig. 14), or whenever no place cell reaches the
    vigilance. The learning of a location triggers the learning of all its
    landmarks: the same R(t) feeds Pr, PrPh and EC-DG.

    Params: ``steps`` (outer steps), ``period``, ``phase``, ``stop``.
    """

    params = {
        "steps": Param([], list, item=int, doc="outer steps at which a place is learned"),
        "period": Param(None, int, low=1, nullable=True, unit="steps", doc="also learn every `period` steps"),
        "phase": Param(0, int, low=0, unit="steps", doc="first step of the periodic learning"),
        "stop": Param(None, int, low=0, nullable=True, unit="steps", doc="no periodic learning from this step on"),
    }
    roles = {"novel": Input(topologies=("modulation",), doc="novelty of the place layer (link it with delay: 1)")}
    outputs = {"out": Output("R(t): 1 when a place is learned at this step, else 0", np.float32)}
    default_size = 1
    parallel_safe = False

    def setup(self, inputs):
        self._steps = frozenset(int(s) for s in self.p.steps)
        return {"out": Port((1,), np.float32)}

    def step(self):
        t = self.step_index
        p = self.p
        on = t in self._steps
        if not on and p.period is not None and t >= p.phase and (p.stop is None or t < p.stop):
            on = (t - p.phase) % p.period == 0
        if not on and self.has_input("novel"):
            on = self.modulation("novel", 0.0) > 0.5
        self.out["out"][0] = 1.0 if on else 0.0

    @classmethod
    def example_size(cls):
        return 1
