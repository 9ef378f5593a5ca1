"""Numba kernels of the LPMP place-cell groups, each with its plain-numpy
reference (used by ``tests/place``).

Symbols of ``../shared/papers/000_561db3bc90fe481a.txt``: L_k (Pr), θ_i / φ_i
(Ph), m_k (PrPh), Q_k^δ (extended STM), P_k (EC-DG).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


#: Gaussian σ = ρπ / (2 √(2 ln 2)): the same half-height width ρπ/2 as the linear g^ρ.
GAUSS_FACTOR = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


# ----------------------------------------------------------------------------- Pr
@njit(nogil=True, cache=True, fastmath=True)
def prototype_distance_kernel(w, x, active, out):
    """out[k] = mean_j |w[k, j] − x[j]| for the ``active`` first prototypes, with
    a float32 accumulator so that the inner loop vectorises (the engine's
    float64 version is ~10× slower on 32×32 views; |error| < 1e-5 here)."""
    m = w.shape[1]
    inv = np.float32(1.0 / m)
    for k in range(active):
        s = np.float32(0.0)
        for j in range(m):
            s += abs(w[k, j] - x[j])
        out[k] = s * inv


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


@njit(nogil=True, cache=True, fastmath=True)
def batch_distance_kernel(w, views, valid, active, out):
    """out[p, k] = mean_j |w[k, j] − views[p, j]| for the valid views p and the
    ``active`` first prototypes, reading each prototype once for all the views
    (the panorama's views stay in cache: the scan of W is memory bound)."""
    m = w.shape[1]
    inv = np.float32(1.0 / m)
    n_views = views.shape[0]
    for k in range(active):
        for p in range(n_views):
            if valid[p] <= 0.0:
                continue
            s = np.float32(0.0)
            for j in range(m):
                s += abs(w[k, j] - views[p, j])
            out[p, k] = s * inv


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
        if kk >= w:
            acc = 0.0
            for r in range(s, e):
                acc += m[indices[r]]
            out[k] = acc / w
            continue
        for r in range(w):
            scratch[r] = m[indices[s + r]]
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
