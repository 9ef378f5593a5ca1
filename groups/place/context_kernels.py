"""Numba kernels of the context-based place-cell groups (``groups/place/context.py``),
with plain-numpy references used by ``tests/place/test_context.py``.

Symbols of ``../shared/papers/002_6d8cf0c345f63bc2.txt``: g_k (gist signatures,
eq. 1), l_i (landmarks, eq. 3), a (azimuth cells), MG / ML (W-W maps, eq. 5),
c_i (contexts, eq. 6), p_i (places, eq. 7), ρ_M, N_cxt, N_A.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit


# ----------------------------------------------------------------------------- front end
@njit(nogil=True, cache=True, fastmath=True)
def block_mean_kernel(img, kappa, out):
    """out[u, v, c] = mean of img over the κ×κ block (u, v) (remainder cropped);
    ``img`` (H, W, C), ``out`` (H/κ, W/κ, C)."""
    hk, wk, nc = out.shape
    inv = np.float32(1.0 / (kappa * kappa))
    for u in range(hk):
        for v in range(wk):
            for c in range(nc):
                out[u, v, c] = 0.0
        for i in range(u * kappa, u * kappa + kappa):
            row = img[i]
            for v in range(wk):
                for j in range(v * kappa, v * kappa + kappa):
                    for c in range(nc):
                        out[u, v, c] += row[j, c]
        for v in range(wk):
            for c in range(nc):
                out[u, v, c] *= inv


@njit(nogil=True, cache=True)
def view_windows_kernel(prof, starts, nw, valid, minmax, out):
    """out[v, c·nw + t] = prof[c, (starts[v] + t) mod W] for the valid views,
    each channel's window min-max normalised to [0, 1] when ``minmax`` (flat
    windows give 0). ``prof`` (C, W) panorama column profiles."""
    nch, w = prof.shape
    for v in range(starts.shape[0]):
        if valid[v] <= 0.0:
            for r in range(out.shape[1]):
                out[v, r] = 0.0
            continue
        for c in range(nch):
            lo = np.inf
            hi = -np.inf
            for t in range(nw):
                x = prof[c, (starts[v] + t) % w]
                out[v, c * nw + t] = x
                if x < lo:
                    lo = x
                if x > hi:
                    hi = x
            if minmax:
                d = hi - lo
                if d <= 1e-6 * max(abs(hi), abs(lo)) or d <= 0.0:
                    for t in range(nw):
                        out[v, c * nw + t] = 0.0
                else:
                    inv = 1.0 / d
                    for t in range(nw):
                        out[v, c * nw + t] = (out[v, c * nw + t] - lo) * inv


@njit(nogil=True, cache=True)
def view_focus_kernel(cy, cx, cv, n_cand, centres, valid, half, n_poi, radius, width, pts, pvalid, pview):
    """Per view v (centre column ``centres[v]``, half-width ``half`` px): the
    ``n_poi`` most salient local maxima whose column lies in the view (wrapped
    distance < half), no two closer than ``radius`` (the view's own points only).
    Candidates are visited in decreasing saliency (``cv`` sorted beforehand)."""
    r2 = radius * radius
    for v in range(centres.shape[0]):
        base = v * n_poi
        for s in range(n_poi):
            pts[base + s, 0] = -1.0
            pts[base + s, 1] = -1.0
            pvalid[base + s] = 0.0
            pview[base + s] = v
        if valid[v] <= 0.0:
            continue
        c0 = centres[v]
        got = 0
        for e in range(n_cand):
            dx = abs(cx[e] - c0) % width
            if width - dx < dx:
                dx = width - dx
            if dx >= half:
                continue
            ok = True
            for s in range(got):
                ddx = abs(cx[e] - pts[base + s, 0]) % width
                if width - ddx < ddx:
                    ddx = width - ddx
                ddy = cy[e] - pts[base + s, 1]
                if ddx * ddx + ddy * ddy < r2:
                    ok = False
                    break
            if not ok:
                continue
            pts[base + got, 0] = cx[e]
            pts[base + got, 1] = cy[e]
            pvalid[base + got] = 1.0
            got += 1
            if got >= n_poi:
                break


def azimuth_cells(theta: np.ndarray, n_a: int, sigma: float) -> np.ndarray:
    """a_j(θ) = exp(−Δ(θ, 2πj/N_A)² / 2σ²), Δ the wrapped angular distance: the
    N_A azimuth cells of the W-W maps after the lateral diffusion σ_azim [rad].
    θ (P,) → (P, N_A) float32."""
    pref = 2.0 * np.pi * np.arange(n_a) / n_a
    d = np.abs(np.asarray(theta, np.float64).reshape(-1, 1) - pref[None, :]) % (2.0 * np.pi)
    d = np.minimum(d, 2.0 * np.pi - d)
    return np.exp(-d * d / (2.0 * sigma * sigma)).astype(np.float32)


# ----------------------------------------------------------------------------- signatures
@njit(nogil=True, cache=True)
def topk_rows_kernel(dist, active, valid, k, idx, val):
    """Per valid row r: the k largest g = 1 − dist[r, :active] (ties: lower index
    first) in idx[r], val[r] (−1 / 0 padded), by k selection passes (k = N_cxt small)."""
    for r in range(dist.shape[0]):
        for q in range(k):
            idx[r, q] = -1
            val[r, q] = 0.0
        if valid[r] <= 0.0:
            continue
        prev_v = np.inf
        prev_i = -1
        for q in range(min(k, active)):
            bv = -np.inf
            bi = -1
            for j in range(active):
                g = 1.0 - dist[r, j]
                after = g < prev_v or (g == prev_v and j > prev_i)
                if after and (g > bv or (g == bv and j < bi)):
                    bv = g
                    bi = j
            if bi < 0:
                break
            idx[r, q] = bi
            val[r, q] = bv
            prev_v = bv
            prev_i = bi


@njit(nogil=True, cache=True)
def ww_update_kernel(m, row, act, a, touched, flag, n_touched):
    """W-W map max update of eq. (5) for one signature: m[row, :] =
    max(m[row, :], act · a); rows touched this panorama are listed for the reset R."""
    if not flag[row]:
        flag[row] = True
        touched[n_touched] = row
        n_touched += 1
    for j in range(a.shape[0]):
        v = act * a[j]
        if v > m[row, j]:
            m[row, j] = v
    return n_touched


@njit(nogil=True, cache=True)
def ww_reset_kernel(m, touched, flag, n_touched):
    """R(t): the W-W map is cleared at the end of a panorama (only its touched rows)."""
    for t in range(n_touched):
        r = touched[t]
        flag[r] = False
        for j in range(m.shape[1]):
            m[r, j] = 0.0
    return 0


@njit(nogil=True, cache=True, fastmath=True)
def _mean_abs(w, x):
    s = np.float32(0.0)
    for j in range(x.shape[0]):
        s += abs(w[j] - x[j])
    return s / np.float32(x.shape[0])


@njit(nogil=True, cache=True, inline="always")
def _f_rt(s, rt):
    if rt <= 0.0:
        return s
    v = s - rt
    return v / (1.0 - rt) if v > 0.0 else 0.0


@njit(nogil=True, cache=True)
def landmarks_poi_kernel(proto, x, active, use_context, top_idx, top_val, head, ent_l, ent_next,
                         lnk_g, lnk_w, lnk_n, gval, stamp, stamp_id, rt, cand_i, cand_l, cand_s, counters):
    """One point of interest: the landmark activities of eq. (3).

    With context: only the landmarks linked to one of the N_cxt best gist
    signatures of the PoI's image (``top_idx``/``top_val``) are computed,

        l_i = [Σ_{k ∈ links_i} w_ik^G · g_k] / |links_i| × (1 − mean_j |w_ij^LD − d_j^l|),
        g_k = 0 unless k is one of the N_cxt read gist signatures,

    (the sum of the q-th maxima of w_ik^G g_k over q ≤ N_cxt, averaged over the
    links the landmark was learned with). Without: every learned landmark,
    l_i = 1 − mean_j |w_ij^LD − d_j^l|. With a recognition threshold RT > 0 the
    similarity s goes through f^RT(s) = [s − RT]⁺ / (1 − RT) first. The computed landmarks, their l and their
    similarity go to ``cand_i``, ``cand_l``, ``cand_s``; returns their number;
    ``counters[0]`` += landmarks evaluated."""
    n = 0
    if use_context:
        for q in range(top_idx.shape[0]):
            k = top_idx[q]
            if k >= 0:
                gval[k] = top_val[q]
        for q in range(top_idx.shape[0]):
            k = top_idx[q]
            if k < 0:
                continue
            e = head[k]
            while e >= 0:
                i = ent_l[e]
                e = ent_next[e]
                if stamp[i] == stamp_id:
                    continue
                stamp[i] = stamp_id
                s = 0.0
                nl = lnk_n[i]
                for r in range(nl):
                    s += lnk_w[i, r] * gval[lnk_g[i, r]]
                f = s / nl if nl > 0 else 0.0
                sim = 1.0 - _mean_abs(proto[i], x)
                cand_i[n] = i
                cand_l[n] = f * _f_rt(sim, rt)
                cand_s[n] = sim
                n += 1
        for q in range(top_idx.shape[0]):
            k = top_idx[q]
            if k >= 0:
                gval[k] = 0.0
    else:
        for i in range(active):
            sim = 1.0 - _mean_abs(proto[i], x)
            cand_i[n] = i
            cand_l[n] = _f_rt(sim, rt)
            cand_s[n] = sim
            n += 1
    counters[0] += n
    return n


@njit(nogil=True, cache=True)
def winners_ww_kernel(cand_i, cand_l, n, keep, ml, a, touched, flag, n_touched):
    """The ``keep`` most active computed landmarks of a PoI (ties: first computed)
    enter the W-W map: ML[i, :] = max(ML[i, :], l_i · a) (eq. 5). Returns the
    new number of touched rows."""
    if keep >= n:
        for c in range(n):
            if cand_l[c] > 0.0:
                n_touched = ww_update_kernel(ml, cand_i[c], cand_l[c], a, touched, flag, n_touched)
        return n_touched
    prev_v = np.inf
    prev_c = -1
    for _ in range(keep):
        bv = -np.inf
        bc = -1
        for c in range(n):
            v = cand_l[c]
            after = v < prev_v or (v == prev_v and c > prev_c)
            if after and v > bv and v > 0.0:
                bv = v
                bc = c
        if bc < 0:
            break
        n_touched = ww_update_kernel(ml, cand_i[bc], bv, a, touched, flag, n_touched)
        prev_v = bv
        prev_c = bc
    return n_touched


# ----------------------------------------------------------------------------- categories
@njit(nogil=True, cache=True)
def category_kernel(ptr, pat_j, pat_w, m, rho, cells, n_cells, scratch, out):
    """Eqs. (6)/(7) without the contextual term: for each cell i in ``cells``,

        s_i = 1 − (1 / K_i) Σ_{h=1}^{K_i} min^h_{j ∈ pattern_i} |w_ij − m_j|,   K_i = ⌈ρ_M W_i⌉

    over the W_i W-W couples the cell learned (its non-zero afferents), the K_i
    best-matching ones (``min^h`` the h-th smallest). Writes out[i] = s_i."""
    for c in range(n_cells):
        i = cells[c]
        s, e = ptr[i], ptr[i + 1]
        w = e - s
        if w <= 0:
            out[i] = 0.0
            continue
        for r in range(w):
            scratch[r] = abs(pat_w[s + r] - m[pat_j[s + r]])
        kk = int(math.ceil(w * rho - 1e-9))
        if kk < 1:
            kk = 1
        if kk >= w:
            acc = 0.0
            for r in range(w):
                acc += scratch[r]
        else:
            part = np.partition(scratch[:w], kk - 1)
            acc = 0.0
            for r in range(kk):
                acc += part[r]
        out[i] = 1.0 - acc / min(kk, w)


@njit(nogil=True, cache=True)
def context_candidates_kernel(top, head, ent_c, ent_next, stamp, stamp_id, cl_k, cl_n, intop, cells, factor):
    """The place cells linked to one of the N_cxt best contexts ``top`` (the others
    are not computed), and their contextual term of eq. (7) with the Heaviside:
    factor_i = |{k ∈ links_i : k read and c_k > 0}| / |links_i|. Returns their number."""
    for q in range(top.shape[0]):
        if top[q] >= 0:
            intop[top[q]] = True
    n = 0
    for q in range(top.shape[0]):
        k = top[q]
        if k < 0:
            continue
        e = head[k]
        while e >= 0:
            i = ent_c[e]
            e = ent_next[e]
            if stamp[i] == stamp_id:
                continue
            stamp[i] = stamp_id
            cnt = 0
            for r in range(cl_n[i]):
                if intop[cl_k[i, r]]:
                    cnt += 1
            cells[n] = i
            factor[n] = cnt / cl_n[i] if cl_n[i] > 0 else 0.0
            n += 1
    for q in range(top.shape[0]):
        if top[q] >= 0:
            intop[top[q]] = False
    return n


# ----------------------------------------------------------------------------- references
def signature_reference(w: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Eq. (1): g_i = 1 − (1/N_D) Σ_j |w_ij − d_j| (float64)."""
    return 1.0 - np.abs(np.asarray(w, np.float64) - np.asarray(d, np.float64)[None, :]).mean(axis=1)


def landmark_reference(w_ld, d_l, links, g_read):
    """Eq. (3) as implemented: ``links[i]`` = {k: w_ik^G}; ``g_read`` = {k: g_k} for
    the N_cxt read gist signatures (absent = 0)."""
    sim = signature_reference(w_ld, d_l)
    out = np.zeros(len(links))
    for i, li in enumerate(links):
        f = sum(wk * g_read.get(k, 0.0) for k, wk in li.items()) / len(li) if li else 0.0
        out[i] = f * sim[i]
    return out


def category_reference(pattern_w: np.ndarray, m: np.ndarray, rho: float) -> float:
    """Eqs. (6)/(7) (no contextual term) for one cell with dense learned pattern
    ``pattern_w`` (its non-zero entries are the couples it codes)."""
    j = np.flatnonzero(pattern_w)
    d = np.sort(np.abs(pattern_w[j] - m[j]))
    k = max(1, int(math.ceil(j.size * rho - 1e-9)))
    return float(1.0 - d[:k].mean())
