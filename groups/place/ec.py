"""EC-DG place cells: recognition of a learned what–where constellation."""
from __future__ import annotations

import numpy as np

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group

from .kernels import topk_mean_kernel


@register_group("place.ec_dg")
class PlaceCells(Group):
    """EC-DG place cells — mean of the most active triplets of each learned constellation.

        P_k(t) = (1 / W_k ρ_L) Σ_{m=1}^{W_k ρ_L} max^m_{i=1..N_PrPh} ( ω_ik^{PrPh−EC} · m_i(t) )
        W_k = Σ_i ω_ik,  ω_ik ∈ {0, 1}
        Δω_ik^{PrPh−EC} = H_1(m_i(t)) · R_k^{EC}(t)         (one-shot, binary)

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.3 (eq. 2, ρ_L = 1: the
    mean over the learned triplets) and sect. 6 (eq. 5: the mean of the W_k·ρ_L
    largest, robust to the occlusion of 1 − ρ_L of the constellation; Tab. 1 ρ_L =
    1 or 0.25). W_k·ρ_L is rounded up (at least one triplet).

    The weights are those of the ``in`` link from PrPh (``one_to_all``,
    ``weights: zeros``, ``learning: {rule: binary_one_shot, threshold: 0.999}`` —
    H_1: the triplets at 1, i.e. those learned or perfectly recognised in the
    current panorama). Once learned they never change; the group keeps, per cell,
    the list of its non-zero afferents (the pruning of unused links, sect. 3) and
    computes P_k over it (numba), not over the dense row.

    Recruitment (one-shot): when the ``learn`` signal is on (supervised, or the
    novelty of the previous step fed back through ``place.learn_signal``). The
    recruited cell has P = 1 at once. ``novel`` is 1 when the best cell is below
    the ``vigilance`` (or none is learned): feeding it back with delay 1 into the
    learn signal gives vigilance-driven recruitment (the landmarks of a place must
    be learned in the same panorama as its cell, so the decision taken at the end
    of one exploration triggers the learning of the next).

    Params: ``rho_l`` ρ_L; ``vigilance``.
    """

    params = {
        "rho_l": Param(1.0, float, low=0, high=1, open_low=True, runtime=True,
                       doc="ratio ρ_L of the most active learned triplets averaged (Tab. 1: 1 or 0.25)"),
        "vigilance": Param(0.0, float, low=0, high=1, runtime=True,
                           doc="novel = best place cell below this (or none learned)"),
    }
    roles = {
        "in": Input(required=True, topologies=("one_to_all",),
                    doc="PrPh triplet activities m_i; the link's binary weights are ω_ik"),
        "learn": Input(topologies=("modulation",), doc="> 0: recruit a place cell"),
        "vigilance": Input(topologies=("modulation",), doc="overrides the vigilance param"),
    }
    recruits = True
    default_size = 512
    outputs = {
        "out": Output("P_k, the activity of each place cell", np.float32),
        "winner": Output("most active place cell (−1: none)", np.int64),
        "best": Output("its activity", np.float32),
        "novel": Output("1 when the best place cell is below the vigilance (or none is learned)", np.float32),
        "recruited": Output("a cell was recruited at this step", np.bool_),
        "count": Output("learned place cells", np.float32),
        "size": Output("W_k, the triplets of each cell", np.float32),
    }

    def setup(self, inputs):
        n = self.n
        self._indptr = np.zeros(n + 1, np.int64)
        self._indices = np.zeros(1024, np.int64)
        self._synced = 0
        n_src = int(np.prod(inputs["in"][0].shape)) if inputs["in"][0].shape else 1
        self._scratch = np.zeros(n_src, np.float32)
        return {"out": Port(self.shape), "winner": Port((1,), np.int64), "best": Port((1,), np.float32),
                "novel": Port((1,), np.float32), "recruited": Port((1,), np.bool_),
                "count": Port((1,), np.float32), "size": Port(self.shape, np.float32)}

    def init(self):
        rule = self.inputs["in"][0].rule
        if rule is None or rule.type_name != "binary_one_shot":
            raise BuildError(f"group '{self.name}': the `in` link needs `learning: {{rule: binary_one_shot, "
                             f"threshold: 0.999}}` (and `weights: zeros`): the binary weights ω_ik = H_1(m_i)")

    def set_state(self, state):
        super().set_state(state)
        self._synced = 0                       # rebuild the afferent lists from the weights

    def _sync(self):
        """Append the afferent lists of the cells learned since the last step (the
        rule copied their weights in the previous learning phase)."""
        w = self.inputs["in"][0].w
        if self._synced == 0:
            self._indptr[0] = 0
        for k in range(self._synced, self.active):
            nz = np.flatnonzero(w[k] > 0.5)
            s = int(self._indptr[k])
            e = s + nz.size
            if e > self._indices.size:
                grown = np.zeros(max(e, 2 * self._indices.size), np.int64)
                grown[:s] = self._indices[:s]
                self._indices = grown
            self._indices[s:e] = nz
            self._indptr[k + 1] = e
            self.out["size"].reshape(-1)[k] = nz.size
        self._synced = self.active

    def step(self):
        self._sync()
        out = self.out["out"].reshape(-1)
        x = self.inputs["in"][0].x.reshape(-1)
        if x.dtype != np.float32:
            x = x.astype(np.float32)
        n = self.active
        topk_mean_kernel(self._indptr, self._indices, x, n, float(self.p.rho_l), self._scratch, out)
        winner = int(np.argmax(out[:n])) if n else -1
        best = float(out[winner]) if n else 0.0
        vig = self.modulation("vigilance", self.p.vigilance)
        self.out["novel"][0] = 1.0 if (n == 0 or best < vig) else 0.0
        self.out["recruited"][0] = False
        if self.modulation("learn", 0.0) > 0.0:
            k = self.recruit()
            if k >= 0:
                out[k] = 1.0
                winner, best = k, 1.0
                self.out["recruited"][0] = True
                self.out["novel"][0] = 0.0      # this panorama now has its cell
        self.out["winner"][0] = winner
        self.out["best"][0] = best
        self.out["count"][0] = self.active

    @classmethod
    def example_inputs(cls, params, rng):
        m = rng.random(24, dtype=np.float32)
        m[::3] = 1.0
        return {"in": [m], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"in": {"type": "one_to_all", "weights": {"init": "zeros"},
                       "learning": {"rule": "binary_one_shot", "threshold": 0.999}},
                "learn": {"type": "modulation"}}
