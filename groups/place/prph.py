"""PrPh: what–where merging (max of the tensor product with short-term memory),
in the compressed form of the paper's section 3 and as the full third-order
tensor (the reference the compressed form must equal)."""
from __future__ import annotations

import numpy as np

from neurosim import Group, Input, Output, Param, Port, SimulationError, register_group

from .kernels import (prph_link_kernel, prph_sparse_batch_kernel, prph_sparse_update_kernel,
                      stm_new_exploration)

_ROLES = {
    "landmarks": Input(required=True, ndim=(1, 2), dtype="float",
                       doc="Pr activities L (N_Pr,), or one row per focus point (P, N_Pr)"),
    "azimuth": Input(required=True, ndim=(1, 2), dtype="float", doc="Ph^θ activities θ (N_θ,) or (P, N_θ)"),
    "elevation": Input(ndim=(1, 2), dtype="float", doc="Ph^φ activities φ (N_φ,) or (P, N_φ); absent: φ ≡ 1"),
    "mask": Input(ndim=1, dtype="number", doc="batch: 1 for the valid focus points (P,); default all"),
    "learn": Input(topologies=("modulation",), doc="> 0: learn the triplet of the current view"),
    "valid": Input(topologies=("modulation",), doc="≤ 0: no focus point (no update, no learning)"),
}

_PARAMS = {
    "stm": Param(0, int, low=0, doc="δ of the extended STM (Tab. 1 'δ:STM'): 0 = reset at each "
                                    "panorama; δ ≥ 1 = a triplet is reset when not re-activated "
                                    "during δ explorations (sect. 5)"),
}


def _triplet_of(l, th, ph):
    """(a, b, c): the maximally active neuron of each input (H_1 of the paper, which
    supposes a single neuron at 1 in each group)."""
    a = int(np.argmax(l))
    b = int(np.argmax(th))
    c = int(np.argmax(ph)) if ph is not None else 0
    return a, b, c


@register_group("place.prph")
class WhatWhere(Group):
    """PrPh (compressed) — one neuron per learned landmark–azimuth–elevation triplet.

        m_j(t) = max( Σ_i A_ij(t) · Σ_i B_ij(t) · Σ_i C_ij(t),  [m_j(t − dt) − r_j(t)]⁺ )
        A_ij = ω_ij^{Pr−PrPh} L_i,  B_ij = ω_ij^{Phθ−PrPh} θ_i,  C_ij = ω_ij^{Phφ−PrPh} φ_i
        Δω_kj^{Pr−PrPh} = H_1(L_k(t)) · R_j^{PrPh}   (idem Ph^θ, Ph^φ)
        r_j = T(t)  (δ = 0: reset at the start of each panorama), or the extended STM
        r_j^δ(t) = [1 − H_1(Q_j^δ(t))]⁺,  Q_j^δ(t) = max([Q_j(t − dt) − T(t)]⁺, δ · H_0(m_j(t) − m_j(t − dt)))

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.2 (M(t), the max with STM),
    sect. 3 (the compressed tensor: the recruitment of a Pr neuron — or the perfect
    recognition of a landmark — recruits a PrPh neuron with a single unitary afferent
    from each of Pr, Ph^θ, Ph^φ; unused links pruned) and sect. 5 (r^δ).

    Each neuron's three unitary afferents are stored as indices (a_j, b_j, c_j) —
    the pruned connectivity — so m_j = L_{a_j} θ_{b_j} φ_{c_j}. While ``learn`` is on,
    each valid view creates the triplet (argmax L, argmax θ, argmax φ) (H_1 of the
    paper, which supposes one neuron at 1 per group: Pr's recruited neuron is at 1,
    and the Ph neuron nearest to the direction), or reuses it if it exists — so no
    two neurons code the same triplet and the group equals the full tensor
    ``place.prph_tensor`` restricted to its learned triplets. A learned triplet is
    maximally active: m_j = 1 (the value the EC-DG binary rule H_1(m_i) selects).

    Batch form: fed (P, ·) rows (``place.pr_batch``, ``place.ph`` on the batch of
    directions, the focus ``valid`` as ``mask``), the rows are explored in order
    within one outer step — the same activities as one point per inner iteration.

    The triplets are indexed by their landmark, and an update visits only those
    of the landmarks with L ≠ 0 (the W interpretations Pr keeps): the others have
    a null product, which never wins the max — the same m, at a cost that does not
    grow with the number of triplets.

    T(t) is the first iteration of an outer step (the start of the exploration of a
    new panorama). H_0(m(t) − m(t − dt)) is read as "the current product wins the
    max and is > 0" (a re-activation by the current view), which sets Q_j = δ; at
    each T, Q_j ← [Q_j − 1]⁺ and Q_j < 1 resets m_j: a triplet survives δ − 1
    panoramas without being seen again.

    Params: ``stm`` δ.
    """

    params = dict(_PARAMS)
    roles = dict(_ROLES)
    recruits = True
    default_size = 8192
    state = ("a", "b", "c", "m", "q")
    memory = ("the learned (landmark, azimuth, elevation) triplets and their short-term memory: the sparse form"
              " of the tensor PrPh ⊗")
    state_version = 2   # (1 also saved the step of the last exploration, now the engine's iteration)
    outputs = {
        "out": Output("m_j, triplet activities", np.float32),
        "count": Output("number of learned triplets", np.float32),
        "learned": Output("triplet learned or reused at this step (−1: none)", np.int64),
    }

    def setup(self, inputs):
        n = self.n
        self.a = np.zeros(n, np.int64)
        self.b = np.zeros(n, np.int64)
        self.c = np.zeros(n, np.int64)
        self.m = np.zeros(n, np.float32)
        self.q = np.zeros(n, np.float32)
        self._ones = np.ones(1, np.float32)
        shape = inputs["landmarks"][0].shape
        n_pr = int(shape[-1]) if shape else 1
        rows = int(shape[0]) if shape is not None and len(shape) == 2 else 1
        self._ones_rows = np.ones((rows, 1), np.float32)
        # the triplets indexed by landmark (derived from a; rebuilt after set_state)
        self._head = np.full(n_pr, -1, np.int64)
        self._next = np.full(n, -1, np.int64)
        self._linked = 0
        self._n_l = 0                          # 1 + the largest landmark with a triplet
        return {"out": Port(self.shape), "count": Port((1,), np.float32), "learned": Port((1,), np.int64)}

    def set_state(self, state):
        super().set_state(state)
        self._linked = 0

    def _link(self):
        """Index the triplets learned since the last call by their landmark."""
        n = self.active
        if n < self._linked or self._linked == 0:
            self._head[:] = -1
            self._linked = 0
            self._n_l = 0
        if n > self._linked:
            a = self.a[self._linked:n]
            if a.min() < 0 or a.max() >= self._head.size:
                raise SimulationError(f"group '{self.name}': triplet landmark index out of range "
                                      f"0…{self._head.size - 1}")
            prph_link_kernel(self.a, self._linked, n, self._head, self._next)
            self._n_l = max(self._n_l, int(a.max()) + 1)
            self._linked = n

    def _find(self, a, b, c) -> int:
        """The (lowest) neuron coding the triplet (a, b, c), −1 if none."""
        self._link()
        if a >= self._head.size:
            return -1
        hit = -1
        j = int(self._head[a])
        while j >= 0:
            if self.b[j] == b and self.c[j] == c and (hit < 0 or j < hit):
                hit = j
            j = int(self._next[j])
        return hit

    def step(self):
        delta = self.p.stm
        if self.iteration == 0:          # T(t): a new exploration (the first point of a panorama)
            stm_new_exploration(self.m, self.q, self.active, delta)
        self.out["learned"][0] = -1
        learn = self.modulation("learn", 0.0) > 0.0
        l = self.x("landmarks")
        th = self.x("azimuth")
        ph = self.x("elevation") if self.has_input("elevation") else None
        if l.ndim == 2:
            # batch: the focus points of the panorama in order, as the inner scale
            mask = self.x("mask").reshape(-1) if self.has_input("mask") else None
            if not learn:
                self._link()
                prph_sparse_batch_kernel(l, self._n_l, th, self._ones_rows if ph is None else ph,
                                         self._ones_rows[:, 0] if mask is None else mask, self._head, self._next,
                                         self.b, self.c, np.float32(delta), self.m, self.q)
            else:
                for i in range(l.shape[0]):
                    if mask is None or mask[i] > 0:
                        self._explore(l[i], th[i], None if ph is None else ph[i], learn)
        elif self.modulation("valid", 1.0) > 0.0:
            self._explore(l.reshape(-1), th.reshape(-1), None if ph is None else ph.reshape(-1), learn)
        self.out["out"].reshape(-1)[:] = self.m
        self.out["count"][0] = self.active

    def _explore(self, l, th, ph, learn):
        """One focus point: the max update of every learned triplet, then learning."""
        delta = self.p.stm
        self._link()
        prph_sparse_update_kernel(l, self._n_l, th, ph if ph is not None else self._ones, self._head, self._next,
                                  self.b, self.c, np.float32(delta), self.m, self.q)
        if learn and l.size and l.max() > 0.0:
            a, b, c = _triplet_of(l, th, ph)
            j = self._find(a, b, c)
            if j < 0:
                j = self.recruit()
            if j >= 0:
                self.a[j], self.b[j], self.c[j] = a, b, c
                self.m[j] = 1.0
                self.q[j] = delta
                self.out["learned"][0] = j

    @classmethod
    def example_inputs(cls, params, rng):
        l = np.zeros(8, np.float32)
        l[3] = 1.0
        return {"landmarks": [l], "azimuth": [rng.random(12, dtype=np.float32)],
                "elevation": [rng.random(5, dtype=np.float32)], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return 32


@register_group("place.prph_tensor")
class WhatWhereTensor(Group):
    """PrPh (full third-order tensor, reference form) — N_Pr × N_θ × N_φ neurons.

        M(t) = max( (L ⊗ θ ⊗ φ)(t), [M(t − dt) − r(t)]⁺ )

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.2 (the tensor of pi-sigma
    units) with the resets of sect. 5, exactly as ``place.prph`` (same T(t), same
    r^δ, same learning: while ``learn`` is on, the neuron (argmax L, argmax θ,
    argmax φ) is set to 1). It uses N_Pr·N_θ·N_φ neurons and computes all of them
    each iteration: it is the reference the compressed form is tested against
    (an EC-DG cell reading it learns the same triplets and gets the same P_k), not
    a model to run at scale. Its size is derived from its inputs.

    Params: ``stm`` δ.
    """

    params = dict(_PARAMS)
    roles = {  # one focus point per step (the reference form has no batch mode)
        "landmarks": Input(required=True, ndim=1, dtype="float", doc="Pr activities L (N_Pr,)"),
        "azimuth": Input(required=True, ndim=1, dtype="float", doc="Ph^θ activities θ (N_θ,)"),
        "elevation": Input(ndim=1, dtype="float", doc="Ph^φ activities φ (N_φ,); absent: φ ≡ 1"),
        "learn": _ROLES["learn"],
        "valid": _ROLES["valid"],
    }
    state = ("m", "q")
    memory = "the short-term memory of the full tensor (the reference form; no weights to learn)"
    state_version = 2   # (1 also saved the step of the last exploration, now the engine's iteration)
    outputs = {"out": Output("M, the tensor of triplet activities (N_Pr, N_θ, N_φ)", np.float32)}

    def setup(self, inputs):
        n_l = int(np.prod(inputs["landmarks"][0].shape))
        n_t = int(np.prod(inputs["azimuth"][0].shape))
        n_p = int(np.prod(inputs["elevation"][0].shape)) if inputs.get("elevation") else 1
        self.shape = (n_l, n_t, n_p)
        self.m = np.zeros(self.shape, np.float32)
        self.q = np.zeros(self.shape, np.float32)
        return {"out": Port(self.shape)}

    def step(self):
        delta = self.p.stm
        if self.iteration == 0:          # a new exploration
            stm_new_exploration(self.m.reshape(-1), self.q.reshape(-1), self.m.size, delta)
        if self.modulation("valid", 1.0) > 0.0:
            l = self.x("landmarks").reshape(-1)
            th = self.x("azimuth").reshape(-1)
            ph = self.x("elevation").reshape(-1) if self.has_input("elevation") else np.ones(1, np.float32)
            p = np.multiply.outer(np.multiply.outer(l, th), ph).astype(np.float32)
            win = (p > 0) & (p >= self.m)
            self.m[win] = p[win]
            self.q[win] = delta
            if self.modulation("learn", 0.0) > 0.0 and l.size and l.max() > 0.0:
                a, b, c = _triplet_of(l, th, ph if self.has_input("elevation") else None)
                self.m[a, b, c] = 1.0
                self.q[a, b, c] = delta
        self.out["out"][...] = self.m

    @classmethod
    def example_inputs(cls, params, rng):
        return WhatWhere.example_inputs(params, rng)

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return None
