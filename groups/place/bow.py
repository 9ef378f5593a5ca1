"""Bag-of-words place cells: the what group, the where group and the landmark
merging matrix of ``../shared/papers/001_396ed065013e9bba.txt`` section IV-D to
IV-F (Fig. 2, Fig. 4). The landmarks (word histograms and x/y centres) come from
``vision.sift_bow``; the place cells over the merging matrix are ``place.ec_dg``.

All landmarks of one image are processed in one step, in the order given (left
to right for ``vision.sift_bow``): the sequential exploration of the paper is the
loop over landmarks inside the kernels, so a landmark learned early in an image
can be recognised later in the same image.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Param, Port, register_group


# ------------------------------------------------------------------ what
@njit(nogil=True, cache=True)
def what_kernel(H, valid, W, n_active, vigilance, learn, act, winner, best, recruited):
    """Eqs. (1)-(2) over the landmarks of one image, in order.

    H (k, L) landmark histograms a_i; valid (k,) bool; W (N, L) weights W_ij
    (rows < n_active learned), updated in place. act (k, N) gets a_j of eq. (2)
    (recruited neuron: 1); winner (k,) int64 (−1: invalid or none), best (k,),
    recruited (k,) bool. Returns the new n_active."""
    k, L = H.shape
    cap = W.shape[0]
    act[:] = 0.0
    for l in range(k):
        winner[l] = -1
        best[l] = 0.0
        recruited[l] = False
        if not valid[l]:
            continue
        bj = -1
        bv = -1e30
        for j in range(n_active):
            s = 0.0
            for i in range(L):
                s += abs(W[j, i] - H[l, i])
            a = 1.0 - s / L                        # eq. (2)
            act[l, j] = a
            if a > bv:
                bv = a
                bj = j
        if (bj < 0 or bv < vigilance) and learn and n_active < cap:
            # eq. (1) one-shot: ΔW_ij = a_i · a_j with a_j = 1 for the recruited neuron
            for i in range(L):
                W[n_active, i] = H[l, i]
            act[l, n_active] = 1.0
            bj = n_active
            bv = 1.0
            recruited[l] = True
            n_active += 1
        winner[l] = bj
        best[l] = bv if bj >= 0 else 0.0
    return n_active


def what_reference(H, valid, W, n_active, vigilance, learn):
    """Plain-numpy reference of :func:`what_kernel` (returns copies)."""
    H = np.asarray(H, np.float64)
    W = np.array(W, np.float64)
    k, L = H.shape
    act = np.zeros((k, W.shape[0]))
    winner = np.full(k, -1, np.int64)
    best = np.zeros(k)
    rec = np.zeros(k, bool)
    for l in range(k):
        if not valid[l]:
            continue
        a = 1.0 - np.abs(W[:n_active] - H[l]).sum(axis=1) / L
        act[l, :n_active] = a
        j = int(np.argmax(a)) if n_active else -1
        v = a[j] if n_active else -np.inf
        if (j < 0 or v < vigilance) and learn and n_active < W.shape[0]:
            W[n_active] = H[l]
            act[l, n_active] = 1.0
            j, v = n_active, 1.0
            rec[l] = True
            n_active += 1
        winner[l] = j
        best[l] = v if j >= 0 else 0.0
    return act, winner, best, rec, W, n_active


@register_group("place.bow_what")
class BowWhat(Group):
    """What group of the bag-of-words place cells: landmark recognition with vigilance.

        a_j = 1 − ( Σ_{i=0}^{L_i} |W_ij − a_i| ) / L_i              (2)
        ΔW_ij = a_i · a_j,  a_j = 1 for the recruited neuron, else 0  (1)
        recruit when max_j a_j < vigilance (or nothing learned yet)

    ``../shared/papers/001_396ed065013e9bba.txt`` section IV-D (Fig. 4): a_i the
    landmark histogram (L_i bins = the vocabulary size), W_ij the one-shot copy
    of the histogram that recruited neuron j (eq. 1 from zero weights is a copy).
    The paper gives no vigilance value: 0.9 is calibrated on the synthetic grid9
    room with count histograms and 100 words (``scripts/bow_tests.py``).

    Inputs: ``histograms`` (k, L) one row per landmark, ``count`` (k,) its
    key-points (rows with count 0 are empty slots, ignored), ``learn`` (optional
    modulation: > 0 allows recruitment; absent = always, the paper's incremental
    learning). Outputs: ``out`` (k, N) a_j of every landmark (eq. 2; 1 on the
    recruited neuron), ``winner``/``best`` per landmark, ``recruited``, ``count``.
    The weights W are the group's state (one row per recruited neuron), not a
    link with a learning rule: the landmarks of one image are processed in order
    within the step and a landmark must be able to recognise the neuron that an
    earlier landmark of the same image recruited, which a rule applied in the
    engine's learning phase (after the step) cannot give.

    Params: ``vigilance``; size N = capacity of landmark neurons.
    """

    params = {
        "vigilance": Param(0.9, float, runtime=True,
                           doc="a landmark is recognised when max_j a_j ≥ vigilance, else learned"),
    }
    roles = {
        "histograms": Input(required=True, ndim=2, doc="landmark histograms a_i, (k, L)"),
        "count": Input(doc="key-points per landmark (k,); 0 = empty slot"),
        "learn": Input(topologies=("modulation",), doc="> 0 allows recruitment (absent: always)"),
    }
    state = ("W",)
    recruits = True
    default_size = 512
    outputs_doc = {"out": "a_j per landmark (k, N)", "winner": "recognised or recruited neuron (−1: none)",
                   "best": "its activity", "recruited": "landmark learned at this step",
                   "count": "learned landmark neurons"}

    def setup(self, inputs):
        k, L = inputs["histograms"][0].shape
        self.k, self.L = k, L
        self.W = np.zeros((self.n, L), np.float32)
        self._ones = np.ones(k, bool)
        return {"out": Port((k, self.n), np.float32), "winner": Port((k,), np.int64),
                "best": Port((k,), np.float32), "recruited": Port((k,), np.bool_),
                "count": Port((1,), np.float32)}

    def step(self):
        H = np.ascontiguousarray(self.x("histograms"), np.float32).reshape(self.k, self.L)
        valid = (self.x("count").reshape(-1) > 0) if self.has_input("count") else self._ones
        learn = self.modulation("learn", 1.0) > 0.0
        self.active = int(what_kernel(H, valid, self.W, self.active, float(self.p.vigilance), learn,
                                      self.out["out"], self.out["winner"], self.out["best"],
                                      self.out["recruited"]))
        self.out["count"][0] = self.active

    @classmethod
    def example_inputs(cls, params, rng):
        h = rng.integers(0, 4, (6, 20)).astype(np.float32)
        c = h.sum(axis=1)
        c[-1] = 0.0
        return {"histograms": [h], "count": [c]}

    @classmethod
    def example_size(cls):
        return 16


# ----------------------------------------------------------------- where
def preferred_directions(dim: int, x_total: float) -> np.ndarray:
    """μ_j = dist/2 + j·dist, dist = X_total / dim, j = 0 … dim−1 (eq. 4)."""
    dist = x_total / dim
    return (dist / 2.0 + dist * np.arange(dim)).astype(np.float64)


@njit(nogil=True, cache=True)
def where_kernel(alpha, valid, mu, sigma, x_total, wrap, winner_mode, out):
    """Eqs. (3)-(4) for each landmark azimuth alpha[l] (px) into out (k, dim).

    winner_mode False: a_j = exp(−(α − μ_j)² / 2σ²) (eq. 3 as printed).
    winner_mode True: the neuron j* closest to α is set to 1 and its neighbours to
    exp(−(μ_j − μ_j*)² / 2σ²) (the lateral diffusion of section IV-E).
    wrap: distances on the circle of X_total px (the 360° panorama)."""
    k = alpha.shape[0]
    dim = mu.shape[0]
    for l in range(k):
        if not valid[l]:
            for j in range(dim):
                out[l, j] = 0.0
            continue
        c = alpha[l]
        if winner_mode:
            bj = 0
            bd = 1e300
            for j in range(dim):
                d = abs(c - mu[j])
                if wrap:
                    d = d % x_total
                    d = min(d, x_total - d)
                if d < bd:
                    bd = d
                    bj = j
            c = mu[bj]
        for j in range(dim):
            d = c - mu[j]
            if wrap:
                d = abs(d) % x_total
                d = min(d, x_total - d)
            out[l, j] = np.exp(-d * d / (2.0 * sigma * sigma))


def where_reference(alpha, valid, dim, x_total, sigma, wrap=True, winner_mode=True):
    mu = preferred_directions(dim, x_total)
    a = np.asarray(alpha, np.float64)[:, None]
    if winner_mode:
        d = np.abs(a - mu[None, :])
        if wrap:
            d = np.minimum(d % x_total, x_total - d % x_total)
        a = mu[np.argmin(d, axis=1)][:, None]
    d = np.abs(a - mu[None, :])
    if wrap:
        d = np.minimum(d % x_total, x_total - d % x_total)
    out = np.exp(-d * d / (2 * sigma * sigma))
    out[~np.asarray(valid, bool)] = 0.0
    return out


@register_group("place.bow_where")
class BowWhere(Group):
    """Where group of the bag-of-words place cells: azimuth in pixels on preferred directions.

        a_j = exp( −(α − μ_j)² / 2σ² )                              (3)
        μ_j = dist/2 + j · dist,  dist = X_total / dim,  j = 0 … dim−1 (4)

    ``../shared/papers/001_396ed065013e9bba.txt`` section IV-E: α the landmark's
    x in the panorama (px from the north reference), dim neurons covering 360°.
    Eq. (4) is printed "k * dim, k (1, 2, 3 … dim)", which would put the centres
    outside the panorama; we read it as k·dist from k = 0 (centres at the middle
    of dim equal bins). ``profile: winner`` (default) follows the text after the
    equation: only the neuron closest to α keeps the maximum (1) and the lateral
    diffusion sets its neighbours to a Gaussian of their distance, σ px;
    ``profile: gaussian`` is eq. (3) as printed. Distances wrap around the
    panorama (``wrap``). The paper gives neither dim nor σ: 36 neurons (10°) and
    σ = one spacing are ours.

    Inputs: ``x`` (k,) azimuths in px; ``count`` (k,) optional, 0 = empty slot
    (row of zeros). Output (k, dim). Params: ``x_total`` (px), ``sigma`` (px),
    ``profile``, ``wrap``; size = dim.
    """

    params = {
        "x_total": Param(360.0, float, low=0, open_low=True, unit="px",
                         doc="X_total, pixels of the panorama over 360°"),
        "sigma": Param(10.0, float, low=0, open_low=True, unit="px", doc="σ of the profile / lateral diffusion"),
        "profile": Param("winner", str, choices=("winner", "gaussian"),
                         doc="winner: neuron closest to α at 1 + diffusion; gaussian: eq. (3) as printed"),
        "wrap": Param(True, bool, doc="circular distances (360° panorama)"),
    }
    roles = {
        "x": Input(required=True, doc="landmark azimuths α (k,) in px"),
        "count": Input(doc="key-points per landmark (k,); 0 = empty slot"),
    }
    default_size = 36

    def setup(self, inputs):
        self.k = int(np.prod(inputs["x"][0].shape))
        self._mu = preferred_directions(self.n, self.p.x_total)
        self._ones = np.ones(self.k, bool)
        return {"out": Port((self.k, self.n), np.float32)}

    def step(self):
        alpha = np.asarray(self.x("x"), np.float64).reshape(-1)
        valid = (self.x("count").reshape(-1) > 0) if self.has_input("count") else self._ones
        where_kernel(alpha, valid, self._mu, float(self.p.sigma), float(self.p.x_total), bool(self.p.wrap),
                     self.p.profile == "winner", self.out["out"])

    @classmethod
    def example_inputs(cls, params, rng):
        return {"x": [(rng.random(5) * 360).astype(np.float32)], "count": [np.array([3, 2, 5, 0, 1], np.float32)]}


# --------------------------------------------------------------- merging
@njit(nogil=True, cache=True)
def merge_kernel(what, where, M):
    """M[j*, d] = max(M[j*, d], what[l, j*] · where[l, d]), j* = argmax_j what[l, j],
    for each landmark l with a positive what activity (in place on M (N, dim))."""
    k, N = what.shape
    dim = where.shape[1]
    for l in range(k):
        bj = -1
        bv = 0.0
        for j in range(N):
            if what[l, j] > bv:
                bv = what[l, j]
                bj = j
        if bj < 0:
            continue
        for d in range(dim):
            v = bv * where[l, d]
            if v > M[bj, d]:
                M[bj, d] = v


def merge_reference(what, where, M=None):
    what = np.asarray(what, np.float64)
    where = np.asarray(where, np.float64)
    M = np.zeros((what.shape[1], where.shape[1])) if M is None else np.array(M, np.float64)
    for l in range(what.shape[0]):
        j = int(np.argmax(what[l]))
        if what[l, j] > 0:
            M[j] = np.maximum(M[j], what[l, j] * where[l])
    return M


@register_group("place.bow_merge")
class BowMerge(Group):
    """Landmark merging matrix: the what × where constellation of a panorama.

        M_jd = max_l ( a^what_{l j*} · a^where_{l d} ),  j* = argmax_j a^what_{l j}

    ``../shared/papers/001_396ed065013e9bba.txt`` section IV-F (Fig. 2): "the
    activity of the detected landmark in the what group and the activity of its
    position in the where group enable the activity of the corresponding neuron
    in the matrix"; the landmarks are processed one after the other and the
    matrix keeps them all (spatio-temporal integration); the place cells
    (``place.ec_dg``) then learn / recognise the constellation. Only the detected
    (most active) what neuron of each landmark enters the matrix; the merge is the
    product (a what-where conjunction) and the integration over landmarks a max.

    The matrix is cleared at each step (one panorama per step), or, when
    ``reset`` is linked, only at the steps where reset > 0 (to integrate the
    landmarks of several images, e.g. 12 snapshots of a panorama).
    Inputs: ``what`` (k, N), ``where`` (k, dim). Output (N, dim).
    """

    params = {}
    roles = {
        "what": Input(required=True, ndim=2, doc="what activities (k, N)"),
        "where": Input(required=True, ndim=2, doc="where activities (k, dim)"),
        "reset": Input(topologies=("modulation",), doc="> 0 clears the matrix (absent: every step)"),
    }

    def setup(self, inputs):
        k, n = inputs["what"][0].shape
        k2, dim = inputs["where"][0].shape
        if k != k2:
            raise BuildError(f"group '{self.name}' (place.bow_merge): what has {k} landmarks, where {k2}")
        self.shape = (n, dim)
        return {"out": Port((n, dim), np.float32)}

    def step(self):
        M = self.out["out"]
        if not self.has_input("reset") or self.modulation("reset", 0.0) > 0.0:
            M[:] = 0.0
        merge_kernel(np.ascontiguousarray(self.x("what"), np.float32),
                     np.ascontiguousarray(self.x("where"), np.float32), M)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"what": [rng.random((5, 8), dtype=np.float32)], "where": [rng.random((5, 12), dtype=np.float32)]}


__all__ = ["BowWhat", "BowWhere", "BowMerge", "what_kernel", "what_reference", "where_kernel",
           "where_reference", "preferred_directions", "merge_kernel", "merge_reference"]
