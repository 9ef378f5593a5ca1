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

from neurosim.kernels import fma, l1_sum_f32


# ----------------------------------------------------------------------------- front end
@njit(nogil=True, cache=True)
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
                j0 = np.uint64(v * kappa)    # uint64 columns: numba tests every signed index for wrap-around
                for t in range(kappa):
                    j = j0 + np.uint64(t)
                    for c in range(nc):
                        out[u, v, c] += row[j, c]
        for v in range(wk):
            for c in range(nc):
                out[u, v, c] *= inv


@njit(nogil=True, cache=True)
def rgb_block_grey_kernel(img, kappa, block, grey):
    """One pass over the RGB panorama: ``grey`` = BT.601 luma Y = 0.299 R + 0.587 G
    + 0.114 B at full resolution (H, W), and ``block`` (H/κ, W/κ, 3) the mean of
    R, G, B over each κ×κ block (remainder cropped). Equal to
    ``luminance_kernel`` + ``block_mean_kernel`` (one read of the image instead of two)."""
    h, w = grey.shape
    hk, wk, nc = block.shape
    inv = np.float32(1.0 / (kappa * kappa))
    for u in range(hk):
        for v in range(wk):
            for c in range(3):
                block[u, v, c] = 0.0
    for i in range(h):
        u = i // kappa
        row = img[i]
        g = grey[i]
        for j in range(w):
            g[j] = fma(np.float32(0.114), row[j, 2], fma(np.float32(0.587), row[j, 1], np.float32(0.299) * row[j, 0]))
        if u >= hk:
            continue
        b = block[u]
        for v in range(wk):
            j0 = v * kappa
            r0 = np.float32(0.0)
            r1 = np.float32(0.0)
            r2 = np.float32(0.0)
            for j in range(j0, j0 + kappa):
                r0 += row[j, 0]
                r1 += row[j, 1]
                r2 += row[j, 2]
            b[v, 0] += r0
            b[v, 1] += r1
            b[v, 2] += r2
    for u in range(hk):
        for v in range(wk):
            for c in range(3):
                block[u, v, c] *= inv


@njit(nogil=True, cache=True)
def _blur_row_wrap(src, g, pad, dst):
    """dst = g ∗ src along the row, columns wrapped (``pad``: (W + 2R,) scratch)."""
    w = src.shape[0]
    r = g.shape[0] // 2
    for j in range(w):
        pad[r + j] = src[j]
    for k in range(r):
        pad[k] = src[(k - r) % w]
        pad[r + w + k] = src[k % w]
    c0 = g[r]
    for j in range(w):
        dst[j] = c0 * pad[r + j]
    for k in range(1, r + 1):
        ck = g[r + k]
        lo = pad[r - k:r - k + w]
        hi = pad[r + k:r + k + w]
        for j in range(w):
            dst[j] = fma(ck, lo[j] + hi[j], dst[j])


@njit(nogil=True, cache=True)
def _blur_col(img, i, g, acc):
    """acc = (g ∗ img)[i, :] along the columns, rows edge-replicated."""
    h, w = img.shape
    r = g.shape[0] // 2
    c = img[i]
    c0 = g[r]
    for j in range(w):
        acc[j] = c0 * c[j]
    for k in range(1, r + 1):
        up = img[max(i - k, 0)]
        dn = img[min(i + k, h - 1)]
        ck = g[r + k]
        for j in range(w):
            acc[j] = fma(ck, up[j] + dn[j], acc[j])


@njit(nogil=True, cache=True)
def dog_decimated_kernel(img, gs, gh, out, half, half_v, lhalf, acc, row, pad, c0, c1, fx, i0, i1):
    """out[i0:i1] ≈ (G_σs ∗ img − G_σl ∗ img)[i0:i1] (columns wrapped, rows
    edge-replicated; other rows 0), the wide Gaussian at half resolution:

        H = 2×2 block means of img;  L = G_σh ∗ H  with σ_h = √(σ_l² − 1/4) / 2
        (the block mean's own variance 1/4 px²);  G_σl ∗ img ≈ bilinear upsampling of L,

    the narrow one at full resolution (``gs``, its own support). For σ_l = 8 px
    the error is ~1.2 % of max |D| on campus gradients (≤ 3 % on blurred noise) and
    the cost ~60 % of the full-resolution filter. ``half``, ``half_v`` (H/2, W/2), ``lhalf`` (H/2, W) scratch;
    ``acc``, ``row`` (W,); ``pad`` (W + 2·max(R),); ``c0``, ``c1``, ``fx`` (W,) the
    two half-resolution columns of each column and the weight of the second."""
    h, w = img.shape
    h2, w2 = half.shape
    for u in range(h2):
        a = img[2 * u]
        b = img[min(2 * u + 1, h - 1)]
        hu = half[u]
        for v in range(w2):
            hu[v] = np.float32(0.25) * (a[2 * v] + a[2 * v + 1] + b[2 * v] + b[2 * v + 1])
    u_lo = max(i0 // 2 - 1, 0)
    u_hi = min((i1 + 1) // 2 + 1, h2)
    for u in range(u_lo, u_hi):
        _blur_col(half, u, gh, half_v[u])
        _blur_row_wrap(half_v[u], gh, pad[:w2 + gh.shape[0]], row[:w2])
        lu = lhalf[u]                    # upsampled along the columns once per half-resolution row
        for j in range(w):               # uint64 columns: numba tests every signed index for wrap-around
            a0 = row[np.uint64(c0[j])]
            lu[j] = fma(fx[j], row[np.uint64(c1[j])] - a0, a0)
    for i in range(h):
        if i < i0 or i >= i1:
            o = out[i]
            for j in range(w):
                o[j] = 0.0
    for i in range(i0, i1):
        _blur_col(img, i, gs, acc)
        _blur_row_wrap(acc, gs, pad[:w + gs.shape[0]], row)
        y = 0.5 * i - 0.25
        u0 = int(math.floor(y))
        fy = np.float32(y - u0)
        ua = min(max(u0, 0), h2 - 1)
        ub = min(max(u0 + 1, 0), h2 - 1)
        la = lhalf[ua]
        lb = lhalf[ub]
        o = out[i]
        for j in range(w):
            o[j] = row[j] - fma(fy, lb[j] - la[j], la[j])


def decimated_columns(w: int):
    """For ``dog_decimated_kernel``: column j of the full image sits at
    x = j/2 − 1/4 of the half-resolution one; its two neighbours (wrapped) and the
    weight of the second."""
    x = 0.5 * np.arange(w) - 0.25
    c0 = np.floor(x).astype(np.int64)
    fx = (x - c0).astype(np.float32)
    w2 = w // 2
    return np.mod(c0, w2), np.mod(c0 + 1, w2), fx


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


@njit(nogil=True, cache=True)
def _mean_abs(w, x):
    return l1_sum_f32(x, w) / np.float32(x.shape[0])


@njit(nogil=True, cache=True, inline="always")
def _f_rt(s, rt):
    if rt <= 0.0:
        return s
    v = s - rt
    return v / (1.0 - rt) if v > 0.0 else 0.0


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


#: Widths of the blocks of the L1 lower bounds that prune the gist scan
#: (:func:`gist_topk_row`): Σ_j |w_j − d_j| ≥ Σ_t |Σ_{j∈t} w_j − Σ_{j∈t} d_j| for any
#: partition into blocks t; fine blocks of 8 components nested in coarse blocks of 32.
#: On campus allprof descriptors (770 components) the coarse bound leaves ~7 % of the
#: signatures, the fine one ~0.6 %, for the 7-th best distance.
GIST_BLOCK = 8
GIST_COARSE = 4                     # fine blocks per coarse block


@njit(nogil=True, cache=True)
def block_sums_kernel(x, b, out):
    """out[t] = Σ_{j = t·b}^{t·b + b − 1} x[j] (the last block may be shorter)."""
    n = x.shape[0]
    for t in range(out.shape[0]):
        s = np.float32(0.0)
        for j in range(t * b, min(t * b + b, n)):
            s += x[j]
        out[t] = s


@njit(nogil=True, cache=True)
def gist_bounds_kernel(x, b, c, fine, coarse):
    """The fine (width b) and coarse (c fine blocks) block sums of one descriptor."""
    block_sums_kernel(x, b, fine)
    block_sums_kernel(fine, c, coarse)


@njit(nogil=True, cache=True, inline="always")
def _l1_sum(a, b):
    """Σ_j |a_j − b_j| in float32: :func:`neurosim.kernels.l1_sum_f32` (SIMD in an
    order fixed by the code, the same bits in every caller)."""
    return l1_sum_f32(a, b)


@njit(nogil=True, cache=True)
def _insert_best(bd, bi, d, i):
    """Insert (d, i) in the ascending list (bd, bi) (ties: lower index first) if it
    beats the last entry; the list keeps its length."""
    k = bd.shape[0]
    if d > bd[k - 1] or (d == bd[k - 1] and i >= bi[k - 1] and bi[k - 1] >= 0):
        return
    q = k - 1
    while q > 0 and (d < bd[q - 1] or (d == bd[q - 1] and i < bi[q - 1])):
        bd[q] = bd[q - 1]
        bi[q] = bi[q - 1]
        q -= 1
    bd[q] = d
    bi[q] = i


@njit(nogil=True, cache=True)
def gist_topk_row(proto, pfine, pcoarse_t, active, x, xfine, xcoarse, k, lb, n_pre, bd, bi, sd, si, idx, val):
    """The k best gist signatures g_i = 1 − (1/N_GD) Σ_j |w_ij − d_j| (eq. 1) of one
    image, exactly (ties: lower index first), without computing every g_i: the
    coarse block lower bound LB_i ≤ Σ_j |w_ij − d_j| is computed for all (N_GD/32
    terms), the k smallest seed the list, then a signature is computed only if its
    coarse and then fine (N_GD/8 terms) bounds do not exceed the k-th best exact
    distance. ``lb[:n_pre]``: coarse bounds given (``lb`` is overwritten);
    ``bd``/``bi``, ``sd``/``si``: (≥ k,) scratch. Writes idx/val (−1 / 0 padded);
    returns the number of exact g_i computed."""
    for q in range(k):
        idx[q] = -1
        val[q] = 0.0
    if active <= 0:
        return 0
    inv = np.float32(1.0 / x.shape[0])
    kk = min(k, active)
    for q in range(k):
        bd[q] = np.inf                    # first: the kk smallest bounds (one pass, small sorted list)
        bi[q] = -1
    for i in range(active):
        if i < n_pre:
            v = lb[i]                     # computed beforehand (``gist_panorama_kernel``)
        else:
            v = np.float32(0.0)
            for t in range(xcoarse.shape[0]):
                v += abs(pcoarse_t[t, i] - xcoarse[t])
            lb[i] = v
        if v < bd[kk - 1] or bi[kk - 1] < 0:
            _insert_best(bd[:kk], bi[:kk], v, i)
    n_exact = 0
    for q in range(kk):                   # their exact distances seed the list
        sd[q] = _l1_sum(proto[bi[q]], x)
        si[q] = bi[q]
        n_exact += 1
    for q in range(k):
        bd[q] = np.inf
        bi[q] = -1
    for q in range(kk):
        _insert_best(bd[:kk], bi[:kk], sd[q], si[q])
    for q in range(kk):
        lb[bi[q]] = -1.0                  # done
    slack = np.float32(1.0001)
    for i in range(active):
        v = lb[i]
        if v < 0.0:
            continue
        thr = bd[kk - 1] * slack + np.float32(1e-4)
        if v > thr:
            continue
        if _l1_sum(pfine[i], xfine) > thr:
            continue
        n_exact += 1
        _insert_best(bd[:kk], bi[:kk], _l1_sum(proto[i], x), i)
    for q in range(kk):
        idx[q] = bi[q]
        val[q] = 1.0 - bd[q] * inv
    return n_exact


@njit(nogil=True, cache=True)
def gist_panorama_kernel(proto, pfine, pcoarse_t, active, cap, X, mask, learn, reuse, k, b, c, xfine, xcoarse,
                         lb, bd, bi, top, topv, counters):
    """Eqs. (1)–(2) for the images of one panorama: each valid image v gets its k = N_cxt
    best signatures (``gist_topk_row``); while ``learn``, the images are taken in
    order and each recruits a signature (w ← d^g, so g = 1: first of its list) unless
    its best g ≥ ``reuse``, seeing those recruited before it. ``counters`` =
    [g_i computed exactly, signatures recruited]. ``xfine`` / ``xcoarse`` (V, ·) the
    images' block sums, ``lb`` (V, ≥ N_G) scratch. Returns the new number of signatures."""
    counters[0] = 0
    counters[1] = 0
    nv = X.shape[0]
    a0 = active
    for r in range(nv):
        if mask[r] > 0.0:
            gist_bounds_kernel(X[r], b, c, xfine[r], xcoarse[r])
    for r in range(nv):                   # the coarse bounds of all signatures, vectorised over them
        lr = lb[r]
        for i in range(a0):
            lr[i] = 0.0
    for t in range(pcoarse_t.shape[0]):   # (coarse sums stored transposed: (blocks, N_G))
        row = pcoarse_t[t]
        for r in range(nv):
            if mask[r] > 0.0:
                xv = xcoarse[r, t]
                lr = lb[r]
                for i in range(a0):
                    lr[i] += abs(row[i] - xv)
    for r in range(nv):
        for q in range(k):
            top[r, q] = -1
            topv[r, q] = 0.0
        if mask[r] <= 0.0:
            continue
        x = X[r]
        counters[0] += gist_topk_row(proto, pfine, pcoarse_t, active, x, xfine[r], xcoarse[r], k, lb[r], a0,
                                     bd, bi, bd[k:], bi[k:], top[r], topv[r])
        if not learn:
            continue
        if active > 0 and top[r, 0] >= 0 and topv[r, 0] >= reuse:
            continue
        if active >= cap:
            continue
        new = active
        active += 1
        counters[1] += 1
        proto[new, :] = x
        pfine[new, :] = xfine[r]
        pcoarse_t[:, new] = xcoarse[r]
        for q in range(k - 1, 0, -1):
            top[r, q] = top[r, q - 1]
            topv[r, q] = topv[r, q - 1]
        top[r, 0] = new
        topv[r, 0] = 1.0
    return active


@njit(nogil=True, cache=True)
def mg_update_kernel(ww, top, topv, a, mask, rt, touched, flag, n_touched):
    """MG of eq. (5) for one panorama: MG[k, :] = max(MG[k, :], f^RT(g_k) · a(θ_v)) over
    the valid images v and their read signatures k (f^RT(g) = [g − RT]⁺/(1 − RT),
    RT = 0: g itself); a read value ≤ 0 after f^RT is dropped (top = −1).
    Returns the new number of touched rows."""
    for r in range(top.shape[0]):
        for q in range(top.shape[1]):
            if mask[r] <= 0.0:
                top[r, q] = -1
                topv[r, q] = 0.0
                continue
            if rt > 0.0:
                v = topv[r, q] - rt
                topv[r, q] = v / (1.0 - rt) if v > 0.0 else 0.0
            if topv[r, q] <= 0.0:
                top[r, q] = -1
            kq = top[r, q]
            if kq >= 0:
                n_touched = ww_update_kernel(ww, kq, topv[r, q], a[r], touched, flag, n_touched)
    return n_touched


@njit(nogil=True, cache=True)
def fanout_insert(fan_l, fan_w, fan_n, lnk_g, lnk_w, lnk_n, k, i, w):
    """The link gist k → landmark i (weight w = w_ik^G) enters k's list of at most F
    links (``fan_l``/``fan_w`` (N_G, F)); when the list is full, the weakest link is
    pruned (its weight set to 0 on the landmark's side too) if w is stronger, else
    the new link is (the landmark keeps w_ik^G = 0). F bounds the landmarks one read
    gist signature brings (constant cost). Returns True if the link was kept."""
    f = fan_l.shape[1]
    n = fan_n[k]
    if n < f:
        fan_l[k, n] = i
        fan_w[k, n] = w
        fan_n[k] = n + 1
        return True
    m = 0
    for e in range(1, f):
        if fan_w[k, e] < fan_w[k, m]:
            m = e
    if w > fan_w[k, m]:
        j = fan_l[k, m]
        for r in range(lnk_n[j]):
            if lnk_g[j, r] == k:
                lnk_w[j, r] = 0.0
        fan_l[k, m] = i
        fan_w[k, m] = w
        return True
    for r in range(lnk_n[i]):
        if lnk_g[i, r] == k:
            lnk_w[i, r] = 0.0
    return False


@njit(nogil=True, cache=True)
def landmarks_panorama_kernel(proto, active, cap, X, G, view, mask, n_ld, use_context, stack, top, topv,
                              fan_l, fan_w, fan_n, lnk_g, lnk_w, lnk_n, gval, stamp, stamp_id, rt, learn,
                              reuse, keep, a_all, ww, touched, flag, n_touched, x, cand_i, cand_l, cand_s,
                              res):
    """Eqs. (3)–(5) for all the points of interest of one panorama, in order.

    Per valid PoI r (descriptor X[r], concatenated with G[view[r]] when ``stack``):
    with context, only the landmarks in the lists of the N_cxt read gist signatures
    of its image are computed, l_i = [Σ_{k∈links_i} w_ik^G g_k] / |links_i| ×
    f^RT(1 − mean_j |w_ij^LD − d_j|); without, every learned landmark, l_i = f^RT(sim).
    While ``learn`` a PoI whose best similarity is below ``reuse`` recruits a landmark
    (w^LD ← d^l; w_ik^G = g_k for the read signatures, through ``fanout_insert``;
    activity Σ w² / |links|) which alone enters ML; otherwise its ``keep`` most active
    computed landmarks enter ML (eq. 5). ``res`` = [evaluated, recruited, stamp_id,
    n_touched]. Returns the new number of landmarks."""
    evaluated = 0
    recruited = 0
    inv = np.float32(1.0 / x.shape[0])
    for r in range(X.shape[0]):
        if mask[r] <= 0.0:
            continue
        for j in range(n_ld):
            x[j] = X[r, j]
        if stack:
            gv = G[view[r]]
            for j in range(gv.shape[0]):
                x[n_ld + j] = gv[j]
        stamp_id += 1
        n = 0
        if use_context:
            t = top[view[r]]
            tv = topv[view[r]]
            for q in range(t.shape[0]):
                if t[q] >= 0:
                    gval[t[q]] = tv[q]
            for q in range(t.shape[0]):
                kq = t[q]
                if kq < 0:
                    continue
                for e in range(fan_n[kq]):
                    i = fan_l[kq, e]
                    if stamp[i] == stamp_id:
                        continue
                    stamp[i] = stamp_id
                    s = 0.0
                    nl = lnk_n[i]
                    for rr in range(nl):
                        s += lnk_w[i, rr] * gval[lnk_g[i, rr]]
                    f = s / nl if nl > 0 else 0.0
                    sim = 1.0 - _l1_sum(proto[i], x) * inv
                    cand_i[n] = i
                    cand_l[n] = f * _f_rt(sim, rt)
                    cand_s[n] = sim
                    n += 1
            for q in range(t.shape[0]):
                if t[q] >= 0:
                    gval[t[q]] = 0.0
        else:
            for i in range(active):
                sim = 1.0 - _l1_sum(proto[i], x) * inv
                cand_i[n] = i
                cand_l[n] = _f_rt(sim, rt)
                cand_s[n] = sim
                n += 1
        evaluated += n
        best = -1.0
        bi = -1
        for c in range(n):
            if cand_s[c] > best:
                best = cand_s[c]
                bi = cand_i[c]
        if (not learn) or (bi >= 0 and best >= reuse) or active >= cap:
            n_touched = winners_ww_kernel(cand_i, cand_l, n, keep, ww, a_all[r], touched, flag, n_touched)
            continue
        new = active
        active += 1
        recruited += 1
        for j in range(x.shape[0]):
            proto[new, j] = x[j]
        act = 1.0
        if use_context:
            t = top[view[r]]
            tv = topv[view[r]]
            nl = 0
            for q in range(t.shape[0]):
                if t[q] >= 0:
                    lnk_g[new, nl] = t[q]
                    lnk_w[new, nl] = tv[q]
                    nl += 1
            lnk_n[new] = nl
            s = 0.0
            for q in range(nl):
                s += lnk_w[new, q] * lnk_w[new, q]
            act = s / nl if nl > 0 else 0.0
            for q in range(nl):
                fanout_insert(fan_l, fan_w, fan_n, lnk_g, lnk_w, lnk_n, lnk_g[new, q], new, lnk_w[new, q])
        n_touched = ww_update_kernel(ww, new, act, a_all[r], touched, flag, n_touched)
    res[0] = evaluated
    res[1] = recruited
    res[2] = stamp_id
    res[3] = n_touched
    return active


# ----------------------------------------------------------------------------- categories
@njit(nogil=True, cache=True)
def _select_smallest(a, n, kk):
    """Reorder a[:n] in place so that a[:kk] holds its kk smallest values (Hoare
    quickselect, median-of-three pivot)."""
    lo = 0
    hi = n - 1
    t = kk - 1
    while lo < hi:
        mid = (lo + hi) // 2
        x, y, z = a[lo], a[mid], a[hi]
        piv = max(min(x, y), min(max(x, y), z))
        i = lo
        j = hi
        while i <= j:
            while a[i] < piv:
                i += 1
            while a[j] > piv:
                j -= 1
            if i <= j:
                tmp = a[i]
                a[i] = a[j]
                a[j] = tmp
                i += 1
                j -= 1
        if t <= j:
            hi = j
        elif t >= i:
            lo = i
        else:
            break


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
        s0 = np.uint64(s)                  # uint64 gather: numba tests every signed index for wrap-around
        for r in range(w):
            q = s0 + np.uint64(r)
            scratch[r] = abs(pat_w[q] - m[np.uint64(pat_j[q])])
        kk = int(math.ceil(w * rho - 1e-9))
        if kk < 1:
            kk = 1
        acc = 0.0
        if kk >= w:
            for r in range(w):
                acc += scratch[r]
        else:
            _select_smallest(scratch, w, kk)          # in place: no allocation per cell
            for r in range(kk):
                acc += scratch[r]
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
