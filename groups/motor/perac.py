"""PerAc homing: place–action associations learned at the learned places."""
from __future__ import annotations

import math

import numpy as np

from neurosim import Group, Input, Output, Param, Port, register_group


@register_group("motor.perac")
class PlaceAction(Group):
    """PerAc place–action association and its read-out (homing).

        learning (one-shot, at the recruitment of place cell k):  a_k = (cos ψ*, sin ψ*)
        winner read-out:      ψ(t) = ∠ a_{k*},   k* = argmax_k P_k
        population read-out:  ψ(t) = ∠ Σ_k [P_k − τ·max_j P_j]⁺ a_k

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 7, Figs. 13–14 (the robot
    learns places around a goal and associates with each the movement that brings
    it back to the goal; the generated trajectories follow the attraction basin
    of the place fields), after Gaussier & Zrehen's PerAc architecture (the
    place-recognition pathway conditions the action pathway). ψ* is the
    ``direction`` input while the ``learn`` signal is on (e.g. the direction to
    the goal from ``motor.goal_direction``); the cell that learns is the
    ``winner`` input (EC-DG's winner: the recruited cell at a learning step).
    τ (``population_threshold``) keeps only the cells near the best one, since the
    LPMP place fields are wide and overlap: with τ = 0 the vector is the plain
    activity-weighted sum.

    Outputs: ``action`` (ψ rad, speed m/s) for ``io.robot`` with
    ``action_mode: heading`` (speed 0, i.e. stay, while nothing is learned or
    the vector vanishes — outputs stay finite);
    ``vector`` the population vector; ``place`` the winning cell.

    Params: ``readout``; ``population_threshold`` τ; ``speed`` [m/s].
    """

    params = {
        "readout": Param("winner", str, choices=("winner", "population"),
                         doc="the action of the most active place cell, or the activity-weighted vector"),
        "population_threshold": Param(0.5, float, low=0, high=1,
                                      doc="τ: cells below τ·max P do not vote (population read-out)"),
        "speed": Param(0.2, float, low=0, unit="m/s", doc="speed sent with the direction"),
    }
    roles = {
        "places": Input(required=True, ndim=1, dtype="float", doc="place-cell activities P_k"),
        "winner": Input(size=1, dtype="number", doc="the cell that learns (EC-DG winner); default argmax P"),
        "direction": Input(size=1, dtype="number", doc="ψ* to associate [rad] (direction to the goal)"),
        "learn": Input(topologies=("modulation",), doc="> 0: associate ψ* with the winning cell"),
    }
    outputs = {
        "action": Output("(ψ rad, speed m/s) for io.robot's action_mode heading; speed 0 (stay) while "
                         "nothing is learned or the vector vanishes", np.float64),
        "vector": Output("the population vector Σ_k [P_k − τ·max_j P_j]⁺ a_k (or a_k* of the winner)",
                         np.float64),
        "place": Output("the winning cell k* (−1: none)", np.int64),
    }
    state = ("actions", "learned")
    memory = "the action associated with each learned place (PerAc's sensory–motor conditioning)"

    def setup(self, inputs):
        n = int(np.prod(inputs["places"][0].shape))
        self.shape = (n,)
        self.actions = np.zeros((n, 2), np.float64)
        self.learned = np.zeros(n, np.float64)
        return {"action": Port((2,), np.float64), "vector": Port((2,), np.float64),
                "place": Port((1,), np.int64)}

    main_output = "action"

    def step(self):
        p = self.p
        pc = np.asarray(self.x("places"), np.float64).reshape(-1)
        if self.has_input("winner"):
            k = int(np.asarray(self.x("winner")).reshape(-1)[0])
        else:
            k = int(np.argmax(pc)) if pc.size else -1
        if self.modulation("learn", 0.0) > 0.0 and k >= 0 and self.has_input("direction"):
            psi = float(np.asarray(self.x("direction")).reshape(-1)[0])
            self.actions[k] = (math.cos(psi), math.sin(psi))
            self.learned[k] = 1.0
        act = pc * self.learned
        o = self.out
        o["place"][0] = -1
        o["vector"][:] = 0.0
        o["action"][:] = 0.0                      # nothing to do: speed 0 (stay)
        if not self.learned.any() or act.max() <= 0.0:
            return
        best = int(np.argmax(act))
        o["place"][0] = best
        if p.readout == "winner":
            v = self.actions[best]
        else:
            wts = np.maximum(act - p.population_threshold * act[best], 0.0)
            if p.population_threshold >= 1.0 or wts.sum() <= 0.0:
                wts = (act == act[best]).astype(np.float64)
            v = wts @ self.actions
        o["vector"][:] = v
        if np.hypot(v[0], v[1]) > 1e-12:
            o["action"][0] = math.atan2(v[1], v[0]) % (2 * math.pi)
            o["action"][1] = p.speed

    @classmethod
    def example_inputs(cls, params, rng):
        return {"places": [rng.random(8, dtype=np.float32)], "direction": [np.array([1.0])],
                "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return None


@register_group("motor.goal_direction")
class GoalDirection(Group):
    """Direction and distance from the robot to a goal (the teacher of PerAc learning).

        ψ* = atan2(y_g − y, x_g − x) mod 2π,   d = ‖(x_g, y_g) − (x, y)‖

    ``../shared/papers/000_561db3bc90fe481a.txt`` Fig. 13: at each learned place the
    robot associates the movement back to the goal. Params: ``goal`` [m]."""

    params = {"goal": Param([0.0, 0.0], list, item=float, length=2, unit="m", doc="goal position (x, y)")}
    roles = {"pose": Input(required=True, size=3, dtype="number", doc="robot pose (x m, y m, θ rad)")}
    outputs = {
        "direction": Output("ψ* to the goal [rad, [0, 2π)]", np.float64),
        "distance": Output("d to the goal [m]", np.float64),
    }
    main_output = "direction"
    parallel_safe = False

    def setup(self, inputs):
        self.shape = (1,)
        return {"direction": Port((1,), np.float64), "distance": Port((1,), np.float64)}

    def step(self):
        x, y = np.asarray(self.x("pose"), np.float64).reshape(-1)[:2]
        gx, gy = self.p.goal
        self.out["direction"][0] = math.atan2(gy - y, gx - x) % (2 * math.pi)
        self.out["distance"][0] = math.hypot(gx - x, gy - y)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"pose": [np.array([1.0, 2.0, 0.3])]}

    @classmethod
    def example_size(cls):
        return None
