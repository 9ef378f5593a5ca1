"""``neocortex.minicolumns``: the minicolumn network (MCN) of
``../shared/papers/003_f315cfbc06222fac.txt`` as a group (kernels in :mod:`.mcn`)."""
from __future__ import annotations

import numpy as np

from neurosim import BuildError, Constraint, Group, Input, Output, Param, Port, register_group

from .mcn import MinicolumnNetwork


@register_group("neocortex.minicolumns")
class Minicolumns(Group):
    """Minicolumn network (MCN) with predictive lateral (PLC) or sensory-input (PSIC) connections.

    o_j = |F_j ∩ I| / |F_j|; active iff o_j ≥ θ, the k_max best; < k_min active → k_min − #active
        new columns, F_j = random n_conn of the active input bits (one-shot)
    predicted: PLC — a connection from an active cell of t−1; PSIC (eq. 1) — p_ij = ∃m: I_GCN,m ∧ (I_GCN,m, c_ij) ∈ P
    active column: predicted cells → active + winners; none → burst: all cells active, one winner
        (the cell with the fewest forward predictions)
    PLC learning: winners(t−1) × winners(t);  PSIC learning (eq. 2): P ∪= {(I_GCN,m, w_ij): I_GCN,m ∧ w_ij ∧ b_j}
    energy (eq. 3): E_m = s · Σ_ij a_ij ∧ (I_GCN,m, c_ij) ∈ P   (connections younger than t_cooldown unused)

    ``../shared/papers/003_f315cfbc06222fac.txt`` sections III, V-B, V-C; paper's
    parameters k_max = 100, k_min = 50, 800 connections per minicolumn, 32 cells
    per minicolumn, θ = 0.55, s = 1e−4, t_cooldown = 5. Place descriptor: the
    winner cells (``winners``, indices c = 32·j + i padded with −1); compare two
    with :func:`groups.neocortex.mcn.overlap_score`.

    Choices: a column created from fewer active bits than n_conn connects to all
    of them; ties of "fewest forward predictions" go to the lowest cell index;
    with PSICs, "forward predictions" counts the PSICs a cell receives (it has
    no lateral ones); ``plc_learning: bursting`` restricts PLC learning to the
    winners of bursting columns (the paper's text: all winners). Connections
    live in arrays that grow by doubling (memory linear in what is learned);
    the feed-forward ones as masks over the union of the columns created in
    the same step, so that the overlap can drop most columns after reading a
    tenth of them, exactly (``layout``, see :mod:`groups.neocortex.mcn`);
    ``columns`` lists the active minicolumns, ``stats`` = [active columns,
    bursting, created, total columns, predicted cells, connections].
    """

    params = {
        "k_max": Param(100, int, low=1, doc="most active minicolumns per step k_max"),
        "k_min": Param(50, int, low=0, doc="fewest active minicolumns k_min (new ones are created below)"),
        "connections": Param(800, int, low=1, doc="feed-forward connections per new minicolumn"),
        "cells": Param(32, int, low=1, doc="cells per minicolumn"),
        "theta": Param(0.55, float, low=0, high=1, doc="activation threshold θ on the overlap o_j"),
        "prediction": Param("lateral", str, choices=("lateral", "sensory", "none"),
                            doc="predictive connections: PLCs, PSICs from the 'gcn' input, or none"),
        "plc_learning": Param("all", str, choices=("all", "bursting"),
                              doc="PLCs to all winners, or only to winners of bursting columns"),
        "energy_scale": Param(1e-4, float, low=0, doc="s of eq. 3 (energy per active cell and PSIC)"),
        "cooldown": Param(5, int, low=0, unit="steps", doc="t_cooldown: age before a PSIC injects energy"),
        "initial_columns": Param(1024, int, low=1, doc="initial capacity in minicolumns (grows by doubling)"),
        "layout": Param("grouped", str, choices=("grouped", "bitset"),
                        doc="feed-forward storage: masks over each creation group's union with the pruned "
                            "overlap, or one input-space bitset per column (same results)"),
        "threads": Param(1, int, low=1, doc="threads of the grouped overlap (numba prange over chunks of "
                                            "column groups; same results)"),
        "learn": Param(True, bool, runtime=True, doc="create columns and connections (false: inference only)"),
    }
    roles = {
        "in": Input(required=True, dtype="bool", doc="binary input I (e.g. vision.slsbh)"),
        "gcn": Input(dtype="bool", doc="binary GCN code I_GCN (entorhinal.grid_cells.code), with PSICs"),
    }
    constraints = (Constraint(("k_min", "k_max"), lambda p: p.k_min <= p.k_max,
                              "k_min ({k_min}) must not exceed k_max ({k_max})"),)
    outputs = {
        "winners": Output("winner cells c = cells·j + i (the place descriptor), padded with −1", np.int32),
        "n_winners": Output("winner cells this step", np.int64),
        "columns": Output("active minicolumns, padded with −1", np.int32),
        "stats": Output("[active columns, bursting, created, total columns, predicted cells, connections]",
                        np.int64),
        "energy": Output("E_m injected into the GCN (eq. 3), per GCN cell; with prediction 'sensory'",
                         np.float32, optional=True),
    }
    main_output = "winners"
    parallel_safe = True
    state = MinicolumnNetwork.STATE
    memory = ("the minicolumns' feed-forward and lateral connections: sparse and growing (no link type holds "
              "them)")
    growing = MinicolumnNetwork.GROWING

    def setup(self, inputs):
        p = self.p
        what = f"group '{self.name}' (neocortex.minicolumns)"
        n_in = int(np.prod(inputs["in"][0].shape))
        n_gcn = 0
        if p.prediction == "sensory":
            if not inputs.get("gcn"):
                raise BuildError(f"{what}: prediction 'sensory' needs a link to role 'gcn' "
                                 f"(e.g. from: gcn.code)")
            n_gcn = int(np.prod(inputs["gcn"][0].shape))
        elif inputs.get("gcn"):
            raise BuildError(f"{what}: role 'gcn' is only read with prediction 'sensory' "
                             f"(got prediction '{p.prediction}')")
        self.mcn = MinicolumnNetwork(n_in, p.k_max, p.k_min, p.connections, p.cells, p.theta, p.prediction,
                                     p.plc_learning, n_gcn, p.energy_scale, p.cooldown, p.initial_columns,
                                     p.layout, p.threads)
        w = p.k_max * p.cells
        self.shape = (w,)
        ports = {"winners": Port((w,), np.int32), "n_winners": Port((1,), np.int64),
                 "columns": Port((p.k_max,), np.int32), "stats": Port((6,), np.int64)}
        if n_gcn:
            ports["energy"] = Port((n_gcn,), np.float32)
        return ports

    def get_state(self):
        return self.mcn.get_state()

    def state_array(self, name):
        return self.mcn.state_array(name)

    def set_state(self, state):
        self.mcn.set_state(state)

    def init(self):
        self.out["winners"][:] = -1
        self.out["columns"][:] = -1

    def step(self):
        m = self.mcn
        code = None
        if self.p.prediction == "sensory":
            code = np.flatnonzero(self.x("gcn").reshape(-1))
        win = m.compute(self.x("in"), self.rng, code, learn=self.p.learn)
        out = self.out["winners"]
        out[:win.size] = win
        out[win.size:] = -1
        self.out["n_winners"][0] = win.size
        cols = self.out["columns"]
        cols[:m.n_active_cols] = m.cols[:m.n_active_cols]
        cols[m.n_active_cols:] = -1
        self.out["stats"][:] = (m.n_active_cols, m.n_burst, m.n_new, m.n_cols, m.n_pred, m.n_plc + m.n_ps)
        if "energy" in self.out:
            self.out["energy"][:] = m.energy

    @classmethod
    def example_params(cls, tmp_path):
        return {"k_max": 10, "k_min": 5, "connections": 32, "cells": 4}

    @classmethod
    def example_inputs(cls, params, rng):
        return {"in": [rng.random(256) < 0.25]}


def winner_sets(winners: np.ndarray, n_winners) -> list[np.ndarray]:
    """Rows of recorded ``winners`` (T, W) with their counts → list of index arrays."""
    return [np.asarray(w[:int(n)]) for w, n in zip(winners, np.asarray(n_winners).reshape(-1))]


__all__ = ["Minicolumns", "winner_sets"]
