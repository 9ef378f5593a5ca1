"""Numba kernels of the LPMP place-cell groups, each with its plain-numpy
reference (used by ``tests/place``).

Symbols of ``../shared/papers/000_561db3bc90fe481a.txt``: L_k (Pr), θ_i / φ_i
(Ph), m_k (PrPh), Q_k^δ (extended STM), P_k (EC-DG).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim.kernels import l1_sum4_f32, l1_sum_f32


#: Gaussian σ = ρπ / (2 √(2 ln 2)): the same half-height width ρπ/2 as the linear g^ρ.
GAUSS_FACTOR = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


# ----------------------------------------------------------------------------- Pr
@njit(nogil=True, cache=True, inline="always")
def l1_mean(a, b, inv):
    """mean_j |a_j − b_j| in float32 — the one reduction every Pr kernel uses:
    :func:`neurosim.kernels.l1_sum_f32` (SIMD in an order fixed by the code, not
    by fastmath), so that every caller gives the same value to the bit, compiled
    fresh or loaded from numba's cache."""
    return l1_sum_f32(a, b) * inv


@njit(nogil=True, cache=True)
def prototype_distance_kernel(w, x, active, out):
    """out[k] = mean_j |w[k, j] − x[j]| for the ``active`` first prototypes, in
    float32 partial sums so that the loop vectorises (:func:`l1_mean`; the
    engine's float64 version is sequential; |error| < 1e-5 here). One prototype
    at a time: the scan of W is one memory stream (four rows at once, sharing
    the loads of x, were slower once W is out of the caches)."""
    inv = np.float32(1.0 / w.shape[1])
    for k in range(active):
        out[k] = l1_mean(w[k], x, inv)


@njit(nogil=True, cache=True)
def recognition_kernel(dist, active, rt, keep, out):
    """L_k = f^RT(1 − d_k) = [1 − d_k − RT]⁺ / (1 − RT) for the ``active`` learned
    landmarks, then the soft competition: only the ``keep`` largest L_k stay (ties:
    lower index first), the others are set to 0. Returns the winner (−1 if none > 0)."""
    inv = 1.0 / (1.0 - rt) if rt < 1.0 else 0.0
    n = out.shape[0]
    for k in range(n):
        out[k] = 0.0
    for k in range(active):
        v = 1.0 - dist[k] - rt
        out[k] = v * inv if v > 0.0 else 0.0
    # Keep the `keep` best: find the keep-th largest value by repeated selection
    # (keep is small: the number of interpretations W).
    winner = -1
    best = 0.0
    for k in range(active):
        if out[k] > best:
            best = out[k]
            winner = k
    if keep >= active:
        return winner
    # The keep-th best in (value desc, index asc) order, by `keep` selection
    # passes (keep is the number of interpretations W: small).
    kept = 0
    thresh_val = np.inf
    thresh_idx = -1
    for _ in range(keep):
        bv = -1.0
        bi = -1
        for k in range(active):
            v = out[k]
            if v <= 0.0:
                continue
            after = v < thresh_val or (v == thresh_val and k > thresh_idx)
            if after and (v > bv or (v == bv and k < bi)):
                bv = v
                bi = k
        if bi < 0:
            break
        thresh_val = bv
        thresh_idx = bi
        kept += 1
    if kept < keep:
        return winner
    for k in range(active):
        v = out[k]
        if v < thresh_val or (v == thresh_val and k > thresh_idx):
            out[k] = 0.0
    return winner


@njit(nogil=True, cache=True)
def _valid_views(valid, rows):
    """The indices of the valid views (valid[p] > 0) into ``rows``, padded to a
    multiple of four with the last one; returns their number (before padding)."""
    n = 0
    for p in range(valid.shape[0]):
        if valid[p] > 0.0:
            rows[n] = p
            n += 1
    for i in range(n, (n + 3) // 4 * 4):
        rows[i] = rows[n - 1]
    return n


@njit(nogil=True, cache=True, inline="always")
def _distances_all_views(wk, k, views, rows, nv, inv, out):
    """out[p, k] = l1_mean(wk, views[p]) for the views rows[:nv] (padded to a
    multiple of four), four views per load of the prototype row: the same bits
    as :func:`l1_mean` one view at a time."""
    for g in range(0, nv, 4):
        p0 = rows[g]
        p1 = rows[g + 1]
        p2 = rows[g + 2]
        p3 = rows[g + 3]
        s0, s1, s2, s3 = l1_sum4_f32(wk, views[p0], views[p1], views[p2], views[p3])
        out[p0, k] = s0 * inv
        if g + 1 < nv:
            out[p1, k] = s1 * inv
        if g + 2 < nv:
            out[p2, k] = s2 * inv
        if g + 3 < nv:
            out[p3, k] = s3 * inv


@njit(nogil=True, cache=True)
def batch_distance_kernel(w, views, valid, active, out):
    """out[p, k] = mean_j |w[k, j] − views[p, j]| for the valid views p and the
    ``active`` first prototypes, reading each prototype once for all the views
    (the panorama's views stay in cache: the scan of W is memory bound), the
    views four at a time (:func:`neurosim.kernels.l1_sum4_f32`: the same bits
    as :func:`prototype_distance_kernel`)."""
    m = w.shape[1]
    inv = np.float32(1.0 / m)
    rows = np.empty(views.shape[0] + 3, np.int64)
    nv = _valid_views(valid, rows)
    if nv == 0:
        return
    for k in range(active):
        _distances_all_views(w[k], k, views, rows, nv, inv, out)


#: Blocks of the L1 lower bounds that prune the landmark scan
#: (:func:`pruned_distance_kernel`), (rows, columns) of a (Y, X) local view: fine
#: blocks of 4 × 2 pixels nested in coarse blocks of 8 × 4. Compact 2-D blocks
#: bound the distance far better than runs of a row (on 32 × 32 log-polar views
#: of the campus, the coarse bound alone rejects ~98 % of the landmarks that are
#: not among the 4 nearest, against ~60 % for runs of 128 pixels).
FINE_BLOCK = (4, 2)
COARSE_BLOCK = (8, 4)
#: The distance written for a landmark the pruned scan proved not to be among the
#: ``keep`` nearest (its L_k is 0 after the soft competition either way). Finite,
#: so that what is computed from it (1 − d − RT, the bounds' comparisons) stays finite.
PRUNED = np.float32(1e30)


def block_partition(shape) -> tuple[np.ndarray, np.ndarray, int, int]:
    """The partition of a view's pixels into fine blocks nested in coarse blocks:
    (fine block of each flat pixel (m,), coarse block of each fine block (n_f,),
    n_f, n_c). A (Y, X) view uses the 2-D blocks above (edge blocks may be
    smaller); any other shape, runs of 8 and 32 flat pixels. Any partition gives a
    valid lower bound."""
    shape = tuple(int(v) for v in shape)
    if len(shape) == 2:
        y, x = np.divmod(np.arange(shape[0] * shape[1]), shape[1])
        fh, fw = FINE_BLOCK
        ch, cw = COARSE_BLOCK
        nfx = -(-shape[1] // fw)
        fine = (y // fh) * nfx + x // fw
        fy, fx = np.divmod(np.arange(int(fine.max()) + 1), nfx)
        ncx = -(-shape[1] // cw)
        coarse = (fy * fh // ch) * ncx + (fx * fw) // cw
    else:
        m = int(np.prod(shape))
        fine = np.arange(m) // 8
        coarse = np.arange(int(fine.max()) + 1) // 4
    # renumber the coarse blocks densely (edge blocks)
    _, coarse = np.unique(coarse, return_inverse=True)
    return (fine.astype(np.int64), coarse.astype(np.int64).reshape(-1),
            int(fine.max()) + 1, int(coarse.max()) + 1)


@njit(nogil=True, cache=True)
def block_sums_kernel(x, start, stop, fine_of, coarse_of, fine, coarse):
    """Block sums of rows start…stop−1 of x (n, m): fine[k, b] = Σ_{j: fine_of[j] = b}
    x[k, j], coarse[k, c] = Σ_{b: coarse_of[b] = c} fine[k, b]."""
    m = x.shape[1]
    nf = fine.shape[1]
    nc = coarse.shape[1]
    for k in range(start, stop):
        for b in range(nf):
            fine[k, b] = 0.0
        for c in range(nc):
            coarse[k, c] = 0.0
        for j in range(m):                   # uint64 block indices: numba tests every signed index for wrap-around
            fine[k, np.uint64(fine_of[j])] += x[k, j]
        for b in range(nf):
            coarse[k, np.uint64(coarse_of[b])] += fine[k, b]


@njit(nogil=True, cache=True)
def _insert_top(top, keep, d):
    """Insert d into the ascending top[:keep] (dropping the largest)."""
    i = keep - 1
    if not d < top[i]:
        return
    while i > 0 and top[i - 1] > d:
        top[i] = top[i - 1]
        i -= 1
    top[i] = d


@njit(nogil=True, cache=True)
def pruned_distance_kernel(w, wfine, wcoarse, views, vfine, vcoarse, valid, active, keep, lbc, top, seeds,
                           out):
    """out[p, k] = mean_j |w_kj − views_pj| (exactly the value of
    :func:`prototype_distance_kernel`) for every learned landmark k < ``active``
    that can be among the ``keep`` nearest of the valid view p; ``PRUNED`` (1e30) for
    the others, which the soft competition of :func:`recognition_kernel` zeroes
    anyway (their L_k is below the keep-th best or at 0).

    Exact pruning by the triangle inequality on block sums: for any partition of
    the elements into blocks B, Σ_B |Σ_{j∈B} w_j − Σ_{j∈B} x_j| ≤ Σ_j |w_j − x_j|, so
    a block-sum lower bound above the keep-th smallest distance found so far
    proves that k is not kept. The bound is seeded with the landmarks of the
    smallest coarse bounds, then the prototypes are scanned in order (each row
    read once for all the views), testing the coarse bound, then the fine one,
    then computing the distance. A relative margin of 1e-4 keeps the float32
    rounding of the sums from pruning a landmark at the edge.
    ``lbc`` (P, ≥ active), ``top`` and ``seeds`` (P, ≥ keep; float32, int64) are scratch."""
    m = w.shape[1]
    inv = np.float32(1.0 / m)
    n_views = views.shape[0]
    if keep >= active:                        # every landmark is kept: all distances
        rows = np.empty(n_views + 3, np.int64)
        nv = _valid_views(valid, rows)
        if nv > 0:
            for k in range(active):
                _distances_all_views(w[k], k, views, rows, nv, inv, out)
        return
    # pass 1: the coarse lower bounds of every (view, landmark), four landmarks per load of the view's
    k4 = active // 4 * 4
    for k in range(0, k4, 4):
        for p in range(n_views):
            if valid[p] <= 0.0:
                continue
            s0, s1, s2, s3 = l1_sum4_f32(vcoarse[p], wcoarse[k], wcoarse[k + 1], wcoarse[k + 2], wcoarse[k + 3])
            lbc[p, k] = s0 * inv
            lbc[p, k + 1] = s1 * inv
            lbc[p, k + 2] = s2 * inv
            lbc[p, k + 3] = s3 * inv
    for k in range(k4, active):
        for p in range(n_views):
            if valid[p] > 0.0:
                lbc[p, k] = l1_sum_f32(vcoarse[p], wcoarse[k]) * inv
    # pass 2: seed each view's keep best with the landmarks of the smallest bounds
    for p in range(n_views):
        if valid[p] <= 0.0:
            continue
        for i in range(keep):
            top[p, i] = PRUNED
            seeds[p, i] = -1
        for k in range(active):
            out[p, k] = PRUNED
            v = lbc[p, k]
            if v < top[p, keep - 1]:          # insertion into the ascending seeds
                i = keep - 1
                while i > 0 and top[p, i - 1] > v:
                    top[p, i] = top[p, i - 1]
                    seeds[p, i] = seeds[p, i - 1]
                    i -= 1
                top[p, i] = v
                seeds[p, i] = k
        for i in range(keep):
            top[p, i] = PRUNED
        for i in range(keep):
            k = seeds[p, i]
            d = l1_mean(w[k], views[p], inv)
            out[p, k] = d
            _insert_top(top[p], keep, d)
    # pass 3: the scan, pruned by the coarse then the fine bound
    for k in range(active):
        for p in range(n_views):
            if valid[p] <= 0.0 or out[p, k] != PRUNED:
                continue
            lim = top[p, keep - 1] * np.float32(1.0001) + np.float32(1e-6)
            if lbc[p, k] > lim:
                continue
            if l1_sum_f32(wfine[k], vfine[p]) * inv > lim:
                continue
            d = l1_mean(w[k], views[p], inv)
            out[p, k] = d
            _insert_top(top[p], keep, d)


def recognition_reference(prototypes: np.ndarray, view: np.ndarray, rt: float, keep: int) -> np.ndarray:
    """numpy: L = f^RT(1 − mean_ij |w_ij,k − I_ij|), then only the ``keep`` best kept."""
    d = np.abs(prototypes.astype(np.float64) - view.reshape(1, -1).astype(np.float64)).mean(axis=1)
    l = np.maximum(1.0 - d - rt, 0.0) / (1.0 - rt)
    if keep < l.size:
        order = np.lexsort((np.arange(l.size), -l))      # value desc, index asc
        l[order[keep:]] = 0.0
    return l


# ----------------------------------------------------------------------------- Ph
@njit(nogil=True, cache=True)
def ring_kernel(pref, directions, period, wrap, rho, gaussian, out, peak):
    """out[p, i] = g^ρ(Δ_pi), Δ_pi = |pref_i − d_p| (wrapped over ``period`` when
    ``wrap``); peak[p] = the nearest neuron. ρ ≤ 0 stands for ρ = ∞ (g = 1)."""
    n = pref.shape[0]
    if rho > 0.0:
        span = rho * math.pi
        sigma = span * GAUSS_FACTOR
        inv2s2 = 1.0 / (2.0 * sigma * sigma)
    for p in range(directions.shape[0]):
        d = directions[p]
        best = np.inf
        bi = 0
        for i in range(n):
            delta = abs(pref[i] - d)
            if wrap:
                delta = delta % period
                if period - delta < delta:
                    delta = period - delta
            if delta < best:
                best = delta
                bi = i
            if rho <= 0.0:
                g = 1.0
            elif gaussian:
                g = math.exp(-delta * delta * inv2s2)
            else:
                g = 1.0 - delta / span
                if g < 0.0:
                    g = 0.0
            out[p, i] = g
        peak[p] = bi


def ring_activity(direction: float, n: int, rho: float | None, diffusion: str,
                  lo: float, hi: float, wrap: bool) -> np.ndarray:
    """θ_i = g^ρ(‖pref_i − θ‖) (vectorised numpy; the group calls this)."""
    pref = preferred_directions(n, lo, hi, wrap)
    delta = np.abs(pref - direction)
    if wrap:
        period = hi - lo
        delta = np.mod(delta, period)
        delta = np.minimum(delta, period - delta)
    return diffusion_profile(delta, rho, diffusion)


def preferred_directions(n: int, lo: float, hi: float, wrap: bool) -> np.ndarray:
    """Ring: lo + (hi − lo)·i/N (the paper's 2π i / N); segment: lo … hi inclusive."""
    i = np.arange(n, dtype=np.float64)
    if wrap or n == 1:
        return lo + (hi - lo) * i / n
    return lo + (hi - lo) * i / (n - 1)


def diffusion_profile(delta: np.ndarray, rho: float | None, diffusion: str) -> np.ndarray:
    """g^ρ(Δ) = [1 − Δ/(ρπ)]⁺ (linear) or exp(−Δ² / 2σ²), σ = ρπ·GAUSS_FACTOR;
    ρ = None or ∞: g = 1 (the direction is ignored, Tab. 1 ρ2 = ∞)."""
    if rho is None or not math.isfinite(rho):
        return np.ones_like(delta)
    if diffusion == "linear":
        return np.maximum(1.0 - delta / (rho * math.pi), 0.0)
    sigma = rho * math.pi * GAUSS_FACTOR
    return np.exp(-delta ** 2 / (2.0 * sigma ** 2))


# ----------------------------------------------------------------------------- PrPh
@njit(nogil=True, cache=True)
def stm_new_exploration(m, q, n, delta):
    """At T(t) = 1 (first focus point of a new panorama): δ = 0 → global reset
    r = T; δ ≥ 1 → Q_k ← [Q_k − 1]⁺ and r_k = 1 − H_1(Q_k) resets m_k."""
    for j in range(n):
        if delta == 0:
            m[j] = 0.0
        else:
            qj = q[j] - 1.0
            if qj < 0.0:
                qj = 0.0
            q[j] = qj
            if qj < 1.0:
                m[j] = 0.0


@njit(nogil=True, cache=True)
def prph_update_kernel(l, theta, phi, a, b, c, n, delta, m, q):
    """Compressed PrPh: m_j = max(L_{a_j} θ_{b_j} φ_{c_j}, m_j) for the n learned
    triplets (after the reset of :func:`stm_new_exploration`); a triplet whose
    product wins the max (and is > 0) is refreshed: Q_j = δ."""
    for j in range(n):
        p = l[a[j]] * theta[b[j]] * phi[c[j]]
        if p > 0.0 and p >= m[j]:
            m[j] = p
            q[j] = delta


@njit(nogil=True, cache=True)
def prph_link_kernel(a, start, stop, head, nxt):
    """Index the triplets start…stop−1 by their landmark: head[i] is the last
    triplet of landmark i (−1: none), nxt[j] the previous one of the same landmark."""
    for j in range(start, stop):
        i = a[j]
        nxt[j] = head[i]
        head[i] = j


@njit(nogil=True, cache=True)
def prph_sparse_update_kernel(l, n_l, theta, phi, head, nxt, b, c, delta, m, q):
    """:func:`prph_update_kernel` visiting only the triplets of the landmarks with
    L_i ≠ 0 (i < n_l, the landmarks that have triplets): a triplet whose landmark is
    silent has a null product and never wins the max, so the result is the same,
    at the cost of the W interpretations kept by Pr instead of all the triplets."""
    for i in range(n_l):
        li = l[i]
        if li == 0.0:
            continue
        j = head[i]
        while j >= 0:
            p = li * theta[b[j]] * phi[c[j]]
            if p > 0.0 and p >= m[j]:
                m[j] = p
                q[j] = delta
            j = nxt[j]


@njit(nogil=True, cache=True)
def prph_sparse_batch_kernel(ls, n_l, thetas, phis, mask, head, nxt, b, c, delta, m, q):
    """The rows p of a panorama (mask[p] > 0) explored in order by
    :func:`prph_sparse_update_kernel` (no learning)."""
    for r in range(ls.shape[0]):
        if mask[r] > 0.0:
            prph_sparse_update_kernel(ls[r], n_l, thetas[r], phis[r], head, nxt, b, c, delta, m, q)


def prph_reference(ls, thetas, phis, a, b, c, delta, m0=None, q0=None):
    """numpy: one panorama explored point by point (rows of ls/thetas/phis), from
    the memory (m0, q0) left by the previous panorama. Returns (m, q)."""
    n = len(a)
    m = np.zeros(n, np.float64) if m0 is None else m0.astype(np.float64).copy()
    q = np.zeros(n, np.float64) if q0 is None else q0.astype(np.float64).copy()
    if delta == 0:
        m[:] = 0.0
    else:
        q = np.maximum(q - 1.0, 0.0)
        m[q < 1.0] = 0.0
    for l, th, ph in zip(ls, thetas, phis):
        p = l[a] * th[b] * ph[c]
        win = (p > 0) & (p >= m)
        m[win] = p[win]
        q[win] = delta
    return m, q


# ----------------------------------------------------------------------------- EC-DG
@njit(nogil=True, cache=True)
def topk_mean_kernel(indptr, indices, m, active, rho_l, scratch, out):
    """P_k = (1 / K_k) Σ_{r=1..K_k} max^r_{i: ω_ik = 1} m_i with K_k = ⌈W_k ρ_L⌉
    (W_k = Σ_i ω_ik the triplets of PC k; ρ_L = 1 gives eq. 2, the plain mean).
    ``indices[indptr[k]:indptr[k+1]]`` are the i with ω_ik = 1 (binary weights)."""
    for k in range(active):
        s, e = indptr[k], indptr[k + 1]
        w = e - s
        if w == 0:
            out[k] = 0.0
            continue
        kk = int(math.ceil(w * rho_l - 1e-9))
        if kk < 1:
            kk = 1
        s0 = np.uint64(s)                    # uint64 gather: numba tests every signed index for wrap-around
        if kk >= w:
            acc = 0.0
            for r in range(w):
                acc += m[np.uint64(indices[s0 + np.uint64(r)])]
            out[k] = acc / w
            continue
        for r in range(w):
            scratch[r] = m[np.uint64(indices[s0 + np.uint64(r)])]
        part = np.sort(scratch[:w])
        acc = 0.0
        for r in range(w - kk, w):
            acc += part[r]
        out[k] = acc / kk


def topk_mean_reference(weights: np.ndarray, m: np.ndarray, rho_l: float) -> np.ndarray:
    """numpy: P_k from a dense binary weight matrix (n_cells, n_triplets)."""
    out = np.zeros(weights.shape[0])
    for k, row in enumerate(weights):
        idx = np.flatnonzero(row > 0.5)
        if idx.size == 0:
            continue
        kk = max(1, int(math.ceil(idx.size * rho_l - 1e-9)))
        vals = np.sort(m[idx].astype(np.float64))[::-1]
        out[k] = vals[:kk].mean()
    return out
