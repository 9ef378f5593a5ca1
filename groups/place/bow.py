"""Bag-of-words place cells: the landmark input (12 snapshots of a panorama, central
60 %, north reference), the what group, the where group and the landmark merging
matrix of ``../shared/papers/001_396ed065013e9bba.txt`` section IV-B to IV-F and
V-A (Fig. 2, Fig. 4, Fig. 5). The word histograms come from the SIFT bag of words
of ``vision.sift_bow``; the place cells over the merging matrix are ``place.ec_dg``.

All landmarks of one panorama are processed in one step, in the order given
(snapshot after snapshot, left to right in each): the sequential exploration of
the paper is the loop over landmarks inside the kernels, so a landmark learned
early in a panorama can be recognised later in the same panorama.

The what group's competition is strict by default (only the detected landmark,
the most active what neuron, enters the matrix: the paper); ``competition:
soft`` keeps the W most active neurons above a threshold, as LPMP's Pr
(``place.pr``, ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 4), against the
paper's stated weakness (recognition drops when the robot is displaced slightly
from a learned place, section V-B).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ..vision.sift_bow import SiftBagOfWords, assign_words, landmarks, sift_features
from neurosim import BuildError, Group, Input, Output, Param, Port, register_group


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


@njit(nogil=True, cache=True)
def compete_kernel(act, winner, keep, threshold, out):
    """The competition of the what group over a_j (k, N) into out (k, N).

    keep = 1 (strict, the paper): out[l, winner[l]] = a_{winner}, if > threshold.
    keep = W > 1 (soft): the W largest a_j > threshold of each landmark stay
    (ties: lower index first), the others are 0. Rows with winner −1 are 0."""
    k, n = act.shape
    out[:] = 0.0
    for l in range(k):
        w = winner[l]
        if w < 0:
            continue
        if keep == 1:
            if act[l, w] > threshold:
                out[l, w] = act[l, w]
            continue
        # repeated selection: the next best after (last value, last index)
        lv = np.inf
        li = -1
        for _ in range(keep):
            bv = threshold
            bi = -1
            for j in range(n):
                v = act[l, j]
                if v <= threshold:
                    continue
                after = v < lv or (v == lv and j > li)
                if after and (v > bv or (bi >= 0 and v == bv and j < bi)):
                    bv = v
                    bi = j
            if bi < 0:
                break
            out[l, bi] = bv
            lv = bv
            li = bi


def compete_reference(act, winner, keep, threshold):
    """Plain-numpy reference of :func:`compete_kernel`."""
    act = np.asarray(act, np.float64)
    out = np.zeros_like(act)
    for l in range(act.shape[0]):
        if winner[l] < 0:
            continue
        if keep == 1:
            if act[l, winner[l]] > threshold:
                out[l, winner[l]] = act[l, winner[l]]
            continue
        order = np.lexsort((np.arange(act.shape[1]), -act[l]))      # value desc, index asc
        sel = [j for j in order[:keep] if act[l, j] > threshold]
        out[l, sel] = act[l, sel]
    return out


@register_group("place.bow_what")
class BowWhat(Group):
    """What group of the bag-of-words place cells: landmark recognition with vigilance.

        a_j = 1 − ( Σ_{i=0}^{L_i} |W_ij − a_i| ) / L_i              (2)
        ΔW_ij = a_i · a_j,  a_j = 1 for the recruited neuron, else 0  (1)
        recruit when max_j a_j < vigilance (or nothing learned yet)
        strict competition: out_j = a_j for j = argmax_j a_j only (the detected landmark)
        soft competition:   out_j = a_j for the W largest a_j > threshold, else 0

    ``../shared/papers/001_396ed065013e9bba.txt`` section IV-D (Fig. 4): a_i the
    landmark histogram (L_i bins = the vocabulary size), W_ij the one-shot copy
    of the histogram that recruited neuron j (eq. 1 from zero weights is a copy).
    The paper gives no vigilance value: 0.9 is calibrated on the synthetic grid9
    room with count histograms and 100 words (``scripts/bow_places.py``).
    Strict competition (default) is the paper's: "the activity of the detected
    landmark in the what group" enters the merging matrix. ``competition: soft``
    keeps the ``interpretations`` W best above ``threshold``, as LPMP's Pr
    (``../shared/papers/000_561db3bc90fe481a.txt`` sect. 4, Tab. 1 "Nb. Int." = 4;
    the a_j values are not rescaled), so that a landmark seen slightly differently
    from a displaced position still feeds the neuron that learned it when another
    one wins (the paper's stated weakness, section V-B).

    Inputs: ``histograms`` (k, L) one row per landmark, ``count`` (k,) its
    key-points (rows with count 0 are empty slots, ignored), ``learn`` (optional
    modulation: > 0 allows recruitment; absent = always, the paper's incremental
    learning). Outputs: ``out`` (k, N) a_j after the competition (1 on the
    recruited neuron), ``activity`` (k, N) a_j of eq. (2) before it,
    ``winner``/``best`` per landmark, ``recruited``, ``count``.
    The weights W are the group's state (one row per recruited neuron), not a
    link with a learning rule: the landmarks of one image are processed in order
    within the step and a landmark must be able to recognise the neuron that an
    earlier landmark of the same image recruited, which a rule applied in the
    engine's learning phase (after the step) cannot give.

    Params: ``vigilance``; ``competition`` wta | soft; ``interpretations`` W;
    ``threshold``; size N = capacity of landmark neurons.
    """

    params = {
        "vigilance": Param(0.9, float, runtime=True,
                           doc="a landmark is recognised when max_j a_j ≥ vigilance, else learned"),
        "competition": Param("wta", str, choices=("wta", "soft"),
                             doc="wta: only the detected landmark (the paper); soft: the W best above threshold"),
        "interpretations": Param(4, int, low=1, doc="soft competition: number W of what neurons kept per landmark"),
        "threshold": Param(0.0, float, low=0, high=1, open_high=True, runtime=True,
                           doc="a_j ≤ threshold never enters the matrix (soft: also for the W best)"),
    }
    roles = {
        "histograms": Input(required=True, ndim=2, doc="landmark histograms a_i, (k, L)"),
        "count": Input(doc="key-points per landmark (k,); 0 = empty slot"),
        "learn": Input(topologies=("modulation",), doc="> 0 allows recruitment (absent: always)"),
    }
    state = ("W",)
    memory = "the landmark prototypes W (bag-of-words histograms), recruited one-shot"
    recruits = True
    default_size = 512
    outputs = {
        "out": Output("a_j after the competition (k, N); 1 on the recruited neuron", np.float32),
        "activity": Output("a_j of eq. (2) per landmark, before the competition (k, N)", np.float32),
        "winner": Output("recognised or recruited neuron of each landmark (−1: none)", np.int64),
        "best": Output("its activity", np.float32),
        "recruited": Output("landmark learned at this step", np.bool_),
        "count": Output("learned landmark neurons", np.float32),
    }

    def setup(self, inputs):
        k, L = inputs["histograms"][0].shape
        self.k, self.L = k, L
        self.W = np.zeros((self.n, L), np.float32)
        self._ones = np.ones(k, bool)
        return {"out": Port((k, self.n), np.float32), "activity": Port((k, self.n), np.float32),
                "winner": Port((k,), np.int64), "best": Port((k,), np.float32),
                "recruited": Port((k,), np.bool_), "count": Port((1,), np.float32)}

    def step(self):
        H = np.ascontiguousarray(self.x("histograms"), np.float32).reshape(self.k, self.L)
        valid = (self.x("count").reshape(-1) > 0) if self.has_input("count") else self._ones
        learn = self.modulation("learn", 1.0) > 0.0
        o = self.out
        self.active = int(what_kernel(H, valid, self.W, self.active, float(self.p.vigilance), learn,
                                      o["activity"], o["winner"], o["best"], o["recruited"]))
        keep = 1 if self.p.competition == "wta" else int(self.p.interpretations)
        compete_kernel(o["activity"], o["winner"], keep, float(self.p.threshold), o["out"])
        o["count"][0] = self.active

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
    σ = one spacing are ours (``networks/bow_places_diffusion.yaml``: three).
    With ``place.ec_dg`` learning the constellation's entries at 1 (binary
    one-shot, threshold 0.999), the printed profile leaves almost nothing to
    learn (a_j = 1 only when α falls exactly on μ_j): the winner profile is what
    gives each landmark one entry at 1.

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
    outputs = {"out": Output("a_j of each landmark on the dim preferred directions (k, dim)", np.float32)}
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
    """M[j, d] = max(M[j, d], what[l, j] · where[l, d]) for every landmark l and
    every what neuron j with what[l, j] > 0 (in place on M (N, dim)). The what
    group's competition decides which neurons are non-zero (strict: one)."""
    k, N = what.shape
    dim = where.shape[1]
    for l in range(k):
        for j in range(N):
            a = what[l, j]
            if a <= 0.0:
                continue
            for d in range(dim):
                v = a * where[l, d]
                if v > M[j, d]:
                    M[j, d] = v


def merge_reference(what, where, M=None):
    what = np.asarray(what, np.float64)
    where = np.asarray(where, np.float64)
    M = np.zeros((what.shape[1], where.shape[1])) if M is None else np.array(M, np.float64)
    for l in range(what.shape[0]):
        a = np.where(what[l] > 0, what[l], 0.0)
        M = np.maximum(M, a[:, None] * where[l][None, :])
    return M


@register_group("place.bow_merge")
class BowMerge(Group):
    """Landmark merging matrix: the what × where constellation of a panorama.

        M_jd = max_l ( a^what_{lj} · a^where_{ld} )   over the what neurons j the competition kept

    ``../shared/papers/001_396ed065013e9bba.txt`` section IV-F (Fig. 2): "the
    activity of the detected landmark in the what group and the activity of its
    position in the where group enable the activity of the corresponding neuron
    in the matrix"; the landmarks are processed one after the other and the
    matrix keeps them all (spatio-temporal integration); the place cells
    (``place.ec_dg``) then learn / recognise the constellation. The what neurons
    that enter are those the what group's competition left non-zero: with the
    paper's strict competition only the detected (most active) neuron of each
    landmark, with ``competition: soft`` its W best interpretations. The merge is
    the product (a what-where conjunction) and the integration over landmarks a max.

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
    outputs = {"out": Output("merging matrix M_jd (N, dim)", np.float32)}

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


# ------------------------------------------------------- landmark input
def snapshot_maps(pano_w: int, pano_h: int, snapshots: int, fov: float, size, elevation_range):
    """Where each pixel of the ``snapshots`` perspective images of a panorama
    samples it: (S, h, w) float64 panorama columns (0 = azimuth of column 0,
    clockwise, not wrapped) and rows, for a pinhole camera of horizontal field
    ``fov`` (deg) and ``size`` [w, h] px turned by 360/S degrees between images,
    image s centred on panorama column s·W/S. The panorama rows are uniform in
    elevation over ``elevation_range`` (io.panorama's equirectangular rows)."""
    w, h = int(size[0]), int(size[1])
    f = (w / 2.0) / np.tan(np.radians(fov) / 2.0)
    u = np.arange(w) + 0.5 - w / 2.0
    v = np.arange(h) + 0.5 - h / 2.0
    U, V = np.meshgrid(u, v)
    az = np.arctan2(U, f)                                  # clockwise from the image axis
    el = np.arctan2(-V, np.hypot(U, f))
    lo, hi = np.radians(elevation_range[0]), np.radians(elevation_range[1])
    rows = (hi - el) / (hi - lo) * pano_h - 0.5            # row i at hi − (i + ½)·range/H
    centres = np.arange(snapshots) * pano_w / snapshots
    cols = centres[:, None, None] + (az * pano_w / (2 * np.pi))[None]
    return cols, np.broadcast_to(rows, cols.shape).copy(), f


def snapshot_sampler(cols, rows, pano_w, pano_h):
    """Flat indices and weights of the bilinear sampling (wrapping in azimuth)."""
    c0 = np.floor(cols)
    r0 = np.floor(rows)
    fc = (cols - c0).astype(np.float32)
    fr = (rows - r0).astype(np.float32)
    c0 = c0.astype(np.int64)
    r0 = r0.astype(np.int64)
    c0, c1 = c0 % pano_w, (c0 + 1) % pano_w
    r0, r1 = np.clip(r0, 0, pano_h - 1), np.clip(r0 + 1, 0, pano_h - 1)
    idx = np.stack([r0 * pano_w + c0, r0 * pano_w + c1, r1 * pano_w + c0, r1 * pano_w + c1])
    wts = np.stack([(1 - fr) * (1 - fc), (1 - fr) * fc, fr * (1 - fc), fr * fc])
    return idx, wts


def snapshot_images(pano: np.ndarray, snapshots: int = 12, fov: float = 60.97, size=(240, 180),
                    elevation_range=(-30.0, 30.0)) -> np.ndarray:
    """The (S, h, w) float32 grey perspective snapshots of a panorama (H, W) or (H, W, 3)."""
    img = pano.mean(axis=2) if pano.ndim == 3 else pano
    H, W = img.shape
    cols, rows, _ = snapshot_maps(W, H, snapshots, fov, size, elevation_range)
    idx, wts = snapshot_sampler(cols, rows, W, H)
    flat = np.asarray(img, np.float32).reshape(-1)
    return (flat[idx] * wts).sum(axis=0)


def image_landmarks(xy, words, k, n_iter, seed, hist, x, y, count) -> None:
    """The landmarks of one image from its key-points ``xy`` (n, 2) and their words:
    ``vision.sift_bow.landmarks`` with the words given (k-means++ seeded by
    ``seed``, Lloyd on the positions, word histograms, left to right, empty last)."""
    landmarks(xy, None, None, k, n_iter, seed, hist, x, y, count, words=words)


@register_group("place.bow_landmarks")
class BowLandmarks(SiftBagOfWords):
    """Landmarks of a panorama from S overlapping snapshots (the robot turning on itself).

        I_s(u, v) = I_pano( s·X_total/S + X_total·atan(u/f)/2π ,  φ(v) ),  s = 0 … S−1
        f = (w/2) / tan(fov/2)                     (pinhole camera of horizontal field fov)
        landmarks of I_s: vision.sift_bow (SIFT words, k spatial clusters, histograms)
        kept when the centre u_c ∈ [(1−c)/2 · w, (1+c)/2 · w]   (the central c = 60 %)
        α = ( s·X_total/S + X_total·atan((u_c − w/2)/f)/2π ) mod X_total   (px from the north)

    ``../shared/papers/001_396ed065013e9bba.txt`` section V-A (Fig. 5): "twelve
    overlapping images were enough to complete one panoramic view", "each image is
    composed of ten landmarks, but as each image overlaps with the previous and
    next images, a filter is used in order to consider only the landmarks that
    are within the 60 % of the center of the image", landmark positions "with
    respect to a north" (an artificial landmark). Here the panorama is
    ``io.panorama`` with ``frame: world`` (column 0 looks at the world azimuth 0,
    the compass playing the paper's north mark) and the S images are cut from it
    by a pinhole reprojection (NAO's 60.97° horizontal field by default), image s
    looking at 360·s/S degrees clockwise from north; α is the landmark's x in the
    north-referenced panorama (X_total = its width), as the where group wants it.
    Sections IV-B/C (SIFT, vocabulary, spatial k-means, histograms) are
    ``vision.sift_bow``'s, with its params (``n_landmarks`` k per image: 10).

    Input ``image``: the panorama (H, W) or (H, W, 3), rows uniform in elevation
    over ``elevation_range`` (the camera's). Outputs, S·k rows, snapshot after
    snapshot, left to right: ``histograms``, ``x`` (α, px), ``y`` (px in the
    image), ``count`` (0 = empty or outside the central part), ``snapshot``,
    ``n_keypoints`` (all images).
    """

    params = {
        **SiftBagOfWords.params,
        "n_landmarks": Param(10, int, low=1, doc="spatial clusters (landmarks) per image (paper: ten)"),
        "snapshots": Param(12, int, low=1, doc="S, overlapping images per panorama (paper: twelve)"),
        "fov": Param(60.97, float, low=0, high=180, open_low=True, open_high=True, unit="deg",
                     doc="horizontal field of view of the camera (NAO: 60.97°)"),
        "image_size": Param([240, 180], list, item=int, length=2, unit="px", doc="[w, h] of each image"),
        "centre": Param(0.6, float, low=0, high=1, open_low=True,
                        doc="c, central fraction of the image width whose landmarks are kept (paper: 60 %)"),
        "elevation_range": Param([-30.0, 30.0], list, item=float, length=2, unit="deg",
                                 doc="elevations of the panorama's top and bottom rows (the camera's)"),
    }
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="number",
                            doc="north-referenced panorama (H, W) or (H, W, 3), float in [0, 1] or uint8")}
    main_output = "histograms"
    outputs = {
        "histograms": Output("word histogram of each landmark (S·k, n_words)", np.float32),
        "x": Output("azimuth α of each landmark's centre from the north [px of the panorama]", np.float32),
        "y": Output("y of each landmark's centre in its image [px]", np.float32),
        "count": Output("key-points of each landmark (0 = empty slot or outside the central part)", np.float32),
        "snapshot": Output("snapshot s (0 … S−1) of each landmark", np.int32),
        "n_keypoints": Output("SIFT key-points in the S images", np.int32),
    }

    def setup(self, inputs):
        super().setup(inputs)
        p = self.p
        lo, hi = p.elevation_range
        if not (-90.0 < lo < hi < 90.0):
            raise BuildError(f"group '{self.name}' (place.bow_landmarks): elevation_range must satisfy "
                             f"-90 < bottom < top < 90 degrees, got {[lo, hi]}")
        w, h = p.image_size
        if w < 8 or h < 8:
            raise BuildError(f"group '{self.name}' (place.bow_landmarks): image_size must be at least "
                             f"[8, 8] px, got {[w, h]}")
        shape = inputs["image"][0].shape
        H, W = int(shape[0]), int(shape[1])
        self._pano_w = W
        cols, rows, self._f = snapshot_maps(W, H, p.snapshots, p.fov, (w, h), (lo, hi))
        self._idx, self._wts = snapshot_sampler(cols, rows, W, H)
        self._images = np.zeros((p.snapshots, h, w), np.float32)
        self._grey = np.zeros((H, W), np.float32)
        k, n, S = p.n_landmarks, p.n_words, p.snapshots
        self._k = k
        # per-image scratch outputs of vision.sift_bow's landmarks()
        self._h = np.zeros((k, n), np.float32)
        self._x = np.zeros(k, np.float32)
        self._y = np.zeros(k, np.float32)
        self._c = np.zeros(k, np.float32)
        half = p.centre * w / 2.0
        self._u_lo, self._u_hi = w / 2.0 - half, w / 2.0 + half
        self.shape = (S * k, n)
        return {"histograms": Port((S * k, n), np.float32), "x": Port((S * k,), np.float32),
                "y": Port((S * k,), np.float32), "count": Port((S * k,), np.float32),
                "snapshot": Port((S * k,), np.int32), "n_keypoints": Port((1,), np.int32)}

    def images(self, pano: np.ndarray) -> np.ndarray:
        """The S snapshots of ``pano`` (into a buffer of the group; float32 (S, h, w))."""
        img = pano.mean(axis=2) if pano.ndim == 3 else pano
        if img.dtype == np.uint8:
            img = img.astype(np.float32) / 255.0
        np.copyto(self._grey, img, casting="unsafe")
        flat = self._grey.reshape(-1)
        np.sum(flat[self._idx] * self._wts, axis=0, out=self._images)
        return self._images

    def step(self):
        p, o = self.p, self.out
        k, W, S = self._k, self._pano_w, p.snapshots
        imgs = self.images(np.asarray(self.x("image")))
        feats = [sift_features(self._sift, imgs[s]) for s in range(S)]
        # the words of the S images in one product (one BLAS call instead of S)
        sizes = [xy.shape[0] for xy, _ in feats]
        words = assign_words(np.concatenate([d for _, d in feats]), self.vocabulary, self._vocab_sq)
        bounds = np.concatenate([[0], np.cumsum(sizes)])
        w = p.image_size[0]
        for s, (xy, _) in enumerate(feats):
            image_landmarks(xy, words[bounds[s]:bounds[s + 1]], k, p.spatial_iterations, p.seed,
                            self._h, self._x, self._y, self._c)
            keep = (self._c > 0) & (self._x >= self._u_lo) & (self._x <= self._u_hi)
            r = slice(s * k, (s + 1) * k)
            o["histograms"][r] = np.where(keep[:, None], self._h, 0.0)
            o["count"][r] = np.where(keep, self._c, 0.0)
            u = self._x.astype(np.float64) + 0.5 - w / 2.0
            alpha = (s * W / S + np.arctan2(u, self._f) * W / (2 * np.pi)) % W
            o["x"][r] = np.where(keep, alpha, 0.0)
            o["y"][r] = np.where(keep, self._y, 0.0)
            o["snapshot"][r] = s
        o["n_keypoints"][0] = int(bounds[-1])
        self._normalise_histograms()

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((60, 360), dtype=np.float32)]}

    @classmethod
    def example_params(cls, tmp_path):
        return {**SiftBagOfWords.example_params(tmp_path), "image_size": [64, 48], "snapshots": 4}


__all__ = ["BowLandmarks", "BowWhat", "BowWhere", "BowMerge", "what_kernel", "what_reference",
           "compete_kernel", "compete_reference", "snapshot_maps", "snapshot_sampler", "snapshot_images",
           "image_landmarks",
           "where_kernel", "where_reference", "preferred_directions", "merge_kernel", "merge_reference"]
