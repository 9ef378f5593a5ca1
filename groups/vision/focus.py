"""Focus points of the LPMP visual system: the DoG of the gradient magnitude, its
local maxima, and the N most salient of them with an inhibition radius — the
points the system looks at, one per iteration of its inner time scale.

Azimuth convention (documented once, used by the tests): column x of the image
has the bearing β(x) relative to the robot, in radians, and the world azimuth of
a point is θ = (β(x) + ψ) mod 2π with ψ the ``compass`` heading. β comes from the
``azimuths`` input when it is linked (one value per column; if those are already
world azimuths, leave ``compass`` unlinked), otherwise β(x) = azimuth0 + fov·x/W:
by default column 0 looks straight ahead (β = 0) and β grows with the column
index, in the same rotational sense as the compass heading — so that when the
robot turns by Δ (ψ → ψ + Δ) and its panorama rolls by −Δ·W/fov columns, the
world azimuths of the landmarks stay the same. Elevation: φ(y) from the
``elevations`` input, else φ(y) = vfov·(horizon − (y + ½)/H), positive upwards.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group
from neurosim.kernels import fma

# ----------------------------------------------------------------------------- kernels (numba)


def gaussian_window(sigma: float, size: int) -> np.ndarray:
    """Normalised Gaussian of std ``sigma`` sampled on the window of ``size`` taps
    (an even size is rounded up to the next odd one), float32."""
    r = int(size) // 2
    k = np.arange(-r, r + 1, dtype=np.float64)
    g = np.exp(-0.5 * (k / sigma) ** 2)
    return (g / g.sum()).astype(np.float32)


@njit(nogil=True, cache=True, error_model="numpy")
def _dog_row_h(src, g1, g2, wrap, prow, a, b):
    """Horizontal pass of one row: a = g1 ∗ src, b = g2 ∗ src (rows wrapped or
    edge-replicated; ``prow``: (W + 2R,) padded copy). Both windows are symmetric,
    so each pair of taps shares one addition: a ← g1[R]·src, then
    a ← fma(g1[k], src_{j−R+k} + src_{j+R−k}, a) for k = 0 … R−1 (explicit fused
    multiply–adds, :func:`neurosim.kernels.fma`: no fastmath, the same bits in
    every caller)."""
    w = src.size
    n = g1.size
    r = n // 2
    mid = prow[r:r + w]
    for j in range(w):
        mid[j] = src[j]
    for k in range(r):
        prow[k] = src[(k - r) % w] if wrap else src[0]
        prow[r + w + k] = src[k % w] if wrap else src[w - 1]
    c1 = g1[r]
    c2 = g2[r]
    for j in range(w):
        a[j] = c1 * mid[j]
    for j in range(w):
        b[j] = c2 * mid[j]
    for k in range(r):
        lo = prow[k:k + w]
        hi = prow[n - 1 - k:n - 1 - k + w]
        c1 = g1[k]
        c2 = g2[k]
        for j in range(w):
            s = lo[j] + hi[j]
            a[j] = fma(c1, s, a[j])
            b[j] = fma(c2, s, b[j])


@njit(nogil=True, cache=True, error_model="numpy")
def _dog_row_h7(src, g1, g2, wrap, prow, a, b):
    """:func:`_dog_row_h` for 15-tap windows (R = 7, Tab. 1) with every tap in one
    sweep of the row (the same operations in the same order: bit-identical)."""
    w = src.size
    r = 7
    mid = prow[r:r + w]
    for j in range(w):
        mid[j] = src[j]
    for k in range(r):
        prow[k] = src[(k - r) % w] if wrap else src[0]
        prow[r + w + k] = src[k % w] if wrap else src[w - 1]
    c1 = g1[r]
    c2 = g2[r]
    lo0 = prow[0:0 + w]
    hi0 = prow[14:14 + w]
    p0 = g1[0]
    q0 = g2[0]
    lo1 = prow[1:1 + w]
    hi1 = prow[13:13 + w]
    p1 = g1[1]
    q1 = g2[1]
    lo2 = prow[2:2 + w]
    hi2 = prow[12:12 + w]
    p2 = g1[2]
    q2 = g2[2]
    lo3 = prow[3:3 + w]
    hi3 = prow[11:11 + w]
    p3 = g1[3]
    q3 = g2[3]
    lo4 = prow[4:4 + w]
    hi4 = prow[10:10 + w]
    p4 = g1[4]
    q4 = g2[4]
    lo5 = prow[5:5 + w]
    hi5 = prow[9:9 + w]
    p5 = g1[5]
    q5 = g2[5]
    lo6 = prow[6:6 + w]
    hi6 = prow[8:8 + w]
    p6 = g1[6]
    q6 = g2[6]
    for j in range(w):
        x = c1 * mid[j]
        y = c2 * mid[j]
        s = lo0[j] + hi0[j]
        x = fma(p0, s, x)
        y = fma(q0, s, y)
        s = lo1[j] + hi1[j]
        x = fma(p1, s, x)
        y = fma(q1, s, y)
        s = lo2[j] + hi2[j]
        x = fma(p2, s, x)
        y = fma(q2, s, y)
        s = lo3[j] + hi3[j]
        x = fma(p3, s, x)
        y = fma(q3, s, y)
        s = lo4[j] + hi4[j]
        x = fma(p4, s, x)
        y = fma(q4, s, y)
        s = lo5[j] + hi5[j]
        x = fma(p5, s, x)
        y = fma(q5, s, y)
        s = lo6[j] + hi6[j]
        x = fma(p6, s, x)
        y = fma(q6, s, y)
        a[j] = x
        b[j] = y


@njit(nogil=True, cache=True, error_model="numpy")
def _dog_row_v7(t1, t2, g1, g2, i, h, o):
    """Output row i of :func:`dog_kernel` for 15-tap windows (R = 7) in one sweep,
    accumulating in registers the same terms in the same order as the generic
    loop (two tap pairs of G_σ1, then of G_σ2, …): bit-identical."""
    r = 7
    n = 15
    w = o.size
    a = t1[i % n]
    b = t2[i % n]
    c1 = g1[r]
    c2 = g2[r]
    u0 = max(i - r + 0, 0) % n
    d0 = min(i + r - 0, h - 1) % n
    au0 = t1[u0]
    ad0 = t1[d0]
    bu0 = t2[u0]
    bd0 = t2[d0]
    p0 = g1[0]
    q0 = g2[0]
    u1 = max(i - r + 1, 0) % n
    d1 = min(i + r - 1, h - 1) % n
    au1 = t1[u1]
    ad1 = t1[d1]
    bu1 = t2[u1]
    bd1 = t2[d1]
    p1 = g1[1]
    q1 = g2[1]
    u2 = max(i - r + 2, 0) % n
    d2 = min(i + r - 2, h - 1) % n
    au2 = t1[u2]
    ad2 = t1[d2]
    bu2 = t2[u2]
    bd2 = t2[d2]
    p2 = g1[2]
    q2 = g2[2]
    u3 = max(i - r + 3, 0) % n
    d3 = min(i + r - 3, h - 1) % n
    au3 = t1[u3]
    ad3 = t1[d3]
    bu3 = t2[u3]
    bd3 = t2[d3]
    p3 = g1[3]
    q3 = g2[3]
    u4 = max(i - r + 4, 0) % n
    d4 = min(i + r - 4, h - 1) % n
    au4 = t1[u4]
    ad4 = t1[d4]
    bu4 = t2[u4]
    bd4 = t2[d4]
    p4 = g1[4]
    q4 = g2[4]
    u5 = max(i - r + 5, 0) % n
    d5 = min(i + r - 5, h - 1) % n
    au5 = t1[u5]
    ad5 = t1[d5]
    bu5 = t2[u5]
    bd5 = t2[d5]
    p5 = g1[5]
    q5 = g2[5]
    u6 = max(i - r + 6, 0) % n
    d6 = min(i + r - 6, h - 1) % n
    au6 = t1[u6]
    ad6 = t1[d6]
    bu6 = t2[u6]
    bd6 = t2[d6]
    p6 = g1[6]
    q6 = g2[6]
    for j in range(w):
        x = fma(c1, a[j], -(c2 * b[j]))
        x += fma(p0, au0[j] + ad0[j], p1 * (au1[j] + ad1[j]))
        x -= fma(q0, bu0[j] + bd0[j], q1 * (bu1[j] + bd1[j]))
        x += fma(p2, au2[j] + ad2[j], p3 * (au3[j] + ad3[j]))
        x -= fma(q2, bu2[j] + bd2[j], q3 * (bu3[j] + bd3[j]))
        x += fma(p4, au4[j] + ad4[j], p5 * (au5[j] + ad5[j]))
        x -= fma(q4, bu4[j] + bd4[j], q5 * (bu5[j] + bd5[j]))
        x += fma(p6, au6[j] + ad6[j], -(q6 * (bu6[j] + bd6[j])))
        o[j] = x


@njit(nogil=True, cache=True, error_model="numpy")
def dog_kernel(img, g1, g2, wrap, out, t1, t2, prow, i0, i1, fast=True):
    """out[i0:i1] = (G_σ1 ∗ img − G_σ2 ∗ img)[i0:i1] with the separable windows
    g1, g2 (same odd length 2R + 1); along x the rows wrap (``wrap``) or are
    edge-replicated, along y edge-replicated. Rows outside [i0, i1) are set to 0.

    Streaming: the horizontal results of image row y live in row y mod (2R + 1)
    of the ring buffers ``t1``, ``t2`` ((2R + 1, W)) and each row is filtered once,
    just before the first output row that needs it, so the working set stays in
    L2. ``prow``: (W + 2R,) scratch. 15-tap windows (Tab. 1) take one sweep per
    row and pass (:func:`_dog_row_h7`, :func:`_dog_row_v7`: every tap accumulated
    in registers, the same operations in the same order as the generic loops;
    ``fast=False`` keeps the generic loops: the tests' bit-exact reference)."""
    h, w = img.shape
    fast15 = fast and g1.size == 15
    n = g1.size
    r = n // 2
    for i in range(h):
        if i < i0 or i >= i1:
            o = out[i]
            for j in range(w):
                o[j] = 0.0
    done = max(i0 - r, 0) - 1               # last image row filtered horizontally
    for i in range(i0, i1):
        need = min(i + r, h - 1)
        while done < need:
            done += 1
            if fast15:
                _dog_row_h7(img[done], g1, g2, wrap, prow, t1[done % n], t2[done % n])
            else:
                _dog_row_h(img[done], g1, g2, wrap, prow, t1[done % n], t2[done % n])
        o = out[i]
        if fast15:
            _dog_row_v7(t1, t2, g1, g2, i, h, o)
            continue
        c1 = g1[r]
        c2 = g2[r]
        a = t1[i % n]
        b = t2[i % n]
        for j in range(w):
            o[j] = fma(c1, a[j], -(c2 * b[j]))
        # two pairs of rows per sweep of the output row (fewer read-modify-writes)
        k = 0
        while k + 1 < r:
            up = max(i - r + k, 0) % n
            dn = min(i + r - k, h - 1) % n
            up2 = max(i - r + k + 1, 0) % n
            dn2 = min(i + r - k - 1, h - 1) % n
            c1 = g1[k]
            c2 = g2[k]
            e1 = g1[k + 1]
            e2 = g2[k + 1]
            au = t1[up]
            ad = t1[dn]
            au2 = t1[up2]
            ad2 = t1[dn2]
            for j in range(w):
                o[j] += fma(c1, au[j] + ad[j], e1 * (au2[j] + ad2[j]))
            bu = t2[up]
            bd = t2[dn]
            bu2 = t2[up2]
            bd2 = t2[dn2]
            for j in range(w):
                o[j] -= fma(c2, bu[j] + bd[j], e2 * (bu2[j] + bd2[j]))
            k += 2
        if k < r:
            up = max(i - r + k, 0) % n
            dn = min(i + r - k, h - 1) % n
            c1 = g1[k]
            c2 = g2[k]
            au = t1[up]
            ad = t1[dn]
            bu = t2[up]
            bd = t2[dn]
            for j in range(w):
                o[j] += fma(c1, au[j] + ad[j], -(c2 * (bu[j] + bd[j])))


@njit(nogil=True, cache=True, error_model="numpy")
def _halo_row(src, wrap, dst):
    """dst[1:w+1] = src, one halo column each side (wrapped, or −inf: outside)."""
    w = src.size
    mid = dst[1:w + 1]
    for j in range(w):
        mid[j] = src[j]
    dst[0] = src[w - 1] if wrap else -np.inf
    dst[w + 1] = src[0] if wrap else -np.inf


@njit(nogil=True, cache=True, error_model="numpy")
def _max3(halo, out):
    """out[j] = max(halo[j], halo[j + 1], halo[j + 2]): a row's max over each 3-wide window."""
    w = out.size
    a = halo[0:w]
    b = halo[1:w + 1]
    c = halo[2:w + 2]
    for j in range(w):
        out[j] = max(max(a[j], b[j]), c[j])


@njit(nogil=True, cache=True, error_model="numpy")
def local_maxima_kernel(dog, threshold, border, wrap, halo, m3, mask, cand_y, cand_x, cand_v):
    """Local maxima of ``dog`` over the 8-neighbourhood: v > threshold, v > the
    neighbours before it in raster order (the whole row above and the left one)
    and v ≥ the others (the right one and the row below), so that a plateau gives
    a single point. Rows within ``border`` of the top/bottom are skipped, and
    columns within ``border`` of the sides unless ``wrap``; neighbours outside
    the image do not count.

    Scratch: ``halo`` (3, W + 2) rows with one halo column each side, ``m3``
    (3, W) their 3-wide maxima (the rows above and below enter only through
    them), ``mask`` uint8 of W bytes rounded up to a multiple of 8 (the tail
    stays 0); ``cand_*`` of length ≥ ⌈H/2⌉·⌈W/2⌉. Returns the number of
    candidates, written in raster order."""
    h, w = dog.shape
    words = mask.view(np.uint64)
    n = 0
    j0 = 0 if wrap else border
    j1 = w if wrap else w - border
    ninf = np.float32(-np.inf)
    hu = halo[0]
    hm = halo[1]
    hd = halo[2]
    mu = m3[0]
    mm = m3[1]
    md = m3[2]
    i_first = border
    if i_first < h - border:
        if i_first > 0:
            _halo_row(dog[i_first - 1], wrap, hu)
        else:
            hu[:] = ninf
        _halo_row(dog[i_first], wrap, hm)
        _max3(hu, mu)
        _max3(hm, mm)
    for i in range(border, h - border):
        if i > i_first:         # roll the three rows down by one
            tmp = hu
            hu = hm
            hm = hd
            hd = tmp
            tmp = mu
            mu = mm
            mm = md
            md = tmp
        if i < h - 1:
            _halo_row(dog[i + 1], wrap, hd)
        else:
            hd[:] = ninf
        _max3(hd, md)
        c = hm[1:w + 1]
        ml = hm[0:w]
        mr = hm[2:w + 2]
        for j in range(w):
            v = c[j]
            mask[j] = (v > threshold) & (v > mu[j]) & (v > ml[j]) & (v >= mr[j]) & (v >= md[j])
        # candidates are sparse: test the mask 8 bytes at a time and look closer only
        # at the non-zero words (a test per pixel mispredicts on every candidate)
        for q in range(words.size):
            if words[q] != 0:
                for j in range(8 * q, min(8 * q + 8, w)):
                    if mask[j] and j >= j0 and j < j1:
                        cand_y[n] = i
                        cand_x[n] = j
                        cand_v[n] = c[j]
                        n += 1
    return n


@njit(nogil=True, cache=True, error_model="numpy")
def _before(a, b, v):
    """Candidate a comes before b in saliency order (ties: raster order)."""
    va = v[np.uint64(a)]              # uint64: numba tests every signed index for wrap-around
    vb = v[np.uint64(b)]
    return va > vb or (va == vb and a < b)


@njit(nogil=True, cache=True, error_model="numpy")
def _sift_down(heap, start, n, v):
    i = start
    while True:
        l = 2 * i + 1
        if l >= n:
            return
        best = l
        r = l + 1
        if r < n and _before(heap[r], heap[l], v):
            best = r
        if _before(heap[best], heap[i], v):
            t = heap[i]
            heap[i] = heap[best]
            heap[best] = t
            i = best
        else:
            return


@njit(nogil=True, cache=True, error_model="numpy")
def select_kernel(cand_y, cand_x, cand_v, n_cand, n_points, radius, wrap, width,
                  heap, out_y, out_x, out_v):
    """Greedy selection in saliency order with inhibition of return: candidates are
    taken from the most salient down (the earliest in raster order on a tie) and
    kept if no kept point is closer than ``radius`` (horizontal distance around
    the panorama when ``wrap``), until ``n_points`` are kept. A binary heap gives
    the order without sorting every candidate. Returns the number kept."""
    r2 = radius * radius
    for c in range(n_cand):
        heap[c] = c
    for s in range(n_cand // 2 - 1, -1, -1):
        _sift_down(heap, s, n_cand, cand_v)
    n = n_cand
    m = 0
    while m < n_points and n > 0:
        c = heap[0]
        n -= 1
        heap[0] = heap[n]
        _sift_down(heap, 0, n, cand_v)
        cx = cand_x[c]
        cy = cand_y[c]
        ok = True
        for k in range(m):
            dx = abs(cx - out_x[k])
            if wrap and width - dx < dx:
                dx = width - dx
            dy = cy - out_y[k]
            if dx * dx + dy * dy < r2:
                ok = False
                break
        if ok:
            out_y[m] = cy
            out_x[m] = cx
            out_v[m] = cand_v[c]
            m += 1
    return m


# ----------------------------------------------------------------------------- numpy references


def dog_reference(img: np.ndarray, g1: np.ndarray, g2: np.ndarray, wrap: bool) -> np.ndarray:
    """DoG by direct 2-D separable convolution (float64)."""
    r = g1.size // 2
    x = np.pad(img.astype(np.float64), ((0, 0), (r, r)), mode="wrap" if wrap else "edge")
    w = img.shape[1]
    h1 = sum(float(g1[k]) * x[:, k:k + w] for k in range(g1.size))
    h2 = sum(float(g2[k]) * x[:, k:k + w] for k in range(g2.size))
    p1 = np.pad(h1, ((r, r), (0, 0)), mode="edge")
    p2 = np.pad(h2, ((r, r), (0, 0)), mode="edge")
    h = img.shape[0]
    v1 = sum(float(g1[k]) * p1[k:k + h] for k in range(g1.size))
    v2 = sum(float(g2[k]) * p2[k:k + h] for k in range(g2.size))
    return v1 - v2


def focus_points_reference(dog: np.ndarray, threshold: float, border: int, wrap: bool,
                           n_points: int, radius: float):
    """(y, x, saliency) of the selected points: vectorised local maxima, then a
    stable sort by saliency and the greedy inhibition scan."""
    h, w = dog.shape
    d = dog.astype(np.float64)
    pad = np.pad(d, 1, mode="constant", constant_values=-np.inf)
    if wrap:
        pad[1:-1, 0] = d[:, -1]
        pad[1:-1, -1] = d[:, 0]
    core = pad[1:-1, 1:-1]
    ok = core > threshold
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            if di == 0 and dj == 0:
                continue
            nb = pad[1 + di:1 + di + h, 1 + dj:1 + dj + w]
            before = di < 0 or (di == 0 and dj < 0)
            ok &= (core > nb) if before else (core >= nb)
    ok[:border] = False
    ok[h - border:] = False
    if not wrap and border > 0:
        ok[:, :border] = False
        ok[:, w - border:] = False
    ys, xs = np.nonzero(ok)
    vs = d[ys, xs]
    order = np.argsort(-vs, kind="stable")
    sel = []
    for c in order:
        y, x = ys[c], xs[c]
        good = True
        for (sy, sx) in sel:
            dx = abs(int(x) - sx)
            if wrap:
                dx = min(dx, w - dx)
            if dx * dx + (int(y) - sy) ** 2 < radius * radius:
                good = False
                break
        if good:
            sel.append((int(y), int(x)))
            if len(sel) == n_points:
                break
    y = np.array([s[0] for s in sel], np.int64)
    x = np.array([s[1] for s in sel], np.int64)
    return y, x, d[y, x] if len(sel) else np.zeros(0)


# ----------------------------------------------------------------------------- group


class DogMaximaWork:
    """The work arrays of :func:`dog_kernel` and :func:`local_maxima_kernel` for
    H×W images and windows of radius ``r`` (preallocated once per group)."""

    def __init__(self, h: int, w: int, r: int):
        self.t1 = np.zeros((2 * r + 1, w), np.float32)
        self.t2 = np.zeros((2 * r + 1, w), np.float32)
        self.prow = np.zeros(w + 2 * r, np.float32)
        # no two maxima are 8-neighbours, so there are at most ⌈H/2⌉·⌈W/2⌉
        cap = (h + 1) * (w + 1) // 4 + 4
        self.cy = np.zeros(cap, np.int64)
        self.cx = np.zeros(cap, np.int64)
        self.cv = np.zeros(cap, np.float32)
        self.halo = np.zeros((3, w + 2), np.float32)
        self.m3 = np.zeros((3, w), np.float32)
        self.mask = np.zeros(8 * ((w + 7) // 8), np.uint8)

    def dog(self, img, g1, g2, wrap, out, i0, i1) -> None:
        dog_kernel(img, g1, g2, wrap, out, self.t1, self.t2, self.prow, i0, i1)

    def maxima(self, dog, threshold, border, wrap) -> int:
        """Local maxima of ``dog`` into ``cy, cx, cv``; returns their count."""
        return local_maxima_kernel(dog, np.float32(threshold), border, wrap, self.halo, self.m3, self.mask,
                                   self.cy, self.cx, self.cv)


@register_group("vision.dog_focus_points")
class DogFocusPoints(Group):
    """Focus points: local maxima of the DoG of the gradient magnitude, the
    ``n_points`` most salient in saliency order, no two closer than the inhibition
    radius.

        D = (G_σ1 − G_σ2) ∗ |∇I|       (windows of ``size`` taps, each summing to 1)
        P = {p : D(p) local maximum (3×3), D(p) > threshold, border ≤ y_p < H − border}
        p_1 = argmax_P D,   p_{k+1} = argmax {p ∈ P : ‖p − p_j‖ ≥ r_inh ∀ j ≤ k} D,   k < N
        θ_k = (β(x_k) + ψ) mod 2π,   φ_k = φ(y_k)

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.1 (the gradient image
    convolved with a DoG; local maxima = robust focus points; azimuth from the
    compass) and Tab. 1 (σ1 = 3 px, σ2 = 4 px, size 15 px for the 1500×240
    panoramas; 1, 2, 5 for 750×120); ``../shared/papers/002_6d8cf0c345f63bc2.txt``
    sect. V-B.1 and Tab. II (N_PoI = 5, σ_DoG = 8 and 2 px, no two PoI closer than
    r_big/2 = 32 px). Whatever order σ1, σ2 are given in, the narrower Gaussian is
    the centre: D is positive on blobs of gradient (corners, curvature points).
    Horizontal distances wrap around a 360° panorama (``wrap``), so the points of a
    panorama rolled by k columns are the same points shifted by k.

    Inner time scale: the group explores one point per iteration. On the first
    ``step`` of an outer step it computes all points (batch outputs); each further
    ``step`` within the same outer step moves to the next point. ``done`` is 1 on
    the last valid point (or when there is none), so a scale ``until: focus.done``
    explores each point once. Missing points have coordinates (−1, −1), saliency 0
    and ``valid`` 0.

    Azimuth and elevation conventions: see the module docstring.

    Params: ``sigma1``, ``sigma2``, ``size`` [px]; ``n_points``; ``inhibition_radius``
    [px]; ``border`` [px]; ``threshold`` (minimum DoG value); ``wrap``; ``fov``,
    ``azimuth0``, ``vfov`` [deg], ``horizon`` (fraction of the height).
    """

    params = {
        "sigma1": Param(3.0, float, low=0, open_low=True, unit="px", doc="std of the first DoG Gaussian (Tab. 1)"),
        "sigma2": Param(4.0, float, low=0, open_low=True, unit="px", doc="std of the second DoG Gaussian (Tab. 1)"),
        "size": Param(15, int, low=1, unit="px", doc="DoG window (Tab. 1 'DoG size'; even → next odd)"),
        "n_points": Param(20, int, low=1, doc="number of focus points N (Tab. II: N_PoI = 5)"),
        "inhibition_radius": Param(20.0, float, low=0, unit="px",
                                   doc="no two points closer than this (r_big/2)"),
        "border": Param(20, int, low=0, unit="px",
                        doc="points closer than this to the top/bottom (and, without wrap, "
                            "left/right) edge are dropped"),
        "threshold": Param(0.0, float, doc="minimum DoG value of a focus point"),
        "wrap": Param(True, bool, doc="the image is a 360° panorama: columns wrap around"),
        "fov": Param(360.0, float, low=0, open_low=True, high=360, unit="deg",
                     doc="horizontal field of view when no `azimuths` input is linked"),
        "azimuth0": Param(0.0, float, unit="deg", doc="bearing of column 0 when no `azimuths` input is linked"),
        "vfov": Param(60.0, float, low=0, open_low=True, high=180, unit="deg",
                      doc="vertical field of view when no `elevations` input is linked"),
        "horizon": Param(0.5, float, low=0, high=1,
                         doc="height fraction (from the top) of elevation 0 when no `elevations` input"),
    }
    roles = {
        "image": Input(required=True, ndim=2, dtype="float", doc="gradient magnitude (H, W)"),
        "azimuths": Input(ndim=1, dtype="float", doc="bearing of each column (W,) [rad]"),
        "elevations": Input(ndim=1, dtype="float", doc="elevation of each row (H,) [rad]"),
        "compass": Input(size=1, dtype="float", doc="heading ψ [rad] added to the bearings"),
    }
    main_output = "point"

    outputs = {
        "point": Output("current focus point (x, y) [px]"),
        "saliency": Output("DoG value of the current point"),
        "azimuth": Output("world azimuth θ of the current point [rad, 0..2π)"),
        "elevation": Output("elevation φ of the current point [rad]"),
        "point_valid": Output("1 if the current point exists"),
        "done": Output("1 on the last point of this panorama (ends the inner scale)"),
        "points": Output("all points (x, y) in saliency order"),
        "saliencies": Output("their DoG values"),
        "point_azimuths": Output("their world azimuths [rad]"),
        "point_elevations": Output("their elevations [rad]"),
        "valid": Output("1 for the points found"),
        "count": Output("number of points found"),
        "dog": Output("the DoG saliency map (0 in the rows closer than border − 1 to the top/bottom: not computed)"),
    }

    def setup(self, inputs):
        h, w = inputs["image"][0].shape
        p = self.p
        for role, n in (("azimuths", w), ("elevations", h)):
            for info in inputs.get(role, []):
                if info.shape is not None and int(np.prod(info.shape)) != n:
                    raise BuildError(f"group '{self.name}': input '{role}' from '{info.source}' has "
                                     f"shape {info.shape}, expected ({n},) to match the image {h}×{w}")
        if 2 * p.border >= h:
            raise BuildError(f"group '{self.name}': border={p.border} px leaves no row of the "
                             f"{h}-row image (needs 2·border < {h})")
        if not p.wrap and 2 * p.border >= w:
            raise BuildError(f"group '{self.name}': border={p.border} px leaves no column of the "
                             f"{w}-column image (needs 2·border < {w}, or wrap: true)")
        s_lo, s_hi = sorted((p.sigma1, p.sigma2))
        self._g1 = gaussian_window(s_lo, p.size)
        self._g2 = gaussian_window(s_hi, p.size)
        r = self._g1.size // 2
        n = p.n_points
        self.shape = (n,)
        self._work = DogMaximaWork(h, w, r)
        self._heap = np.zeros(self._work.cy.size, np.int64)
        self._sy = np.zeros(n, np.int64)
        self._sx = np.zeros(n, np.int64)
        self._sv = np.zeros(n, np.float32)
        self._default_bearing = (math.radians(p.azimuth0)
                                 + math.radians(p.fov) * np.arange(w) / w).astype(np.float64)
        self._default_elevation = (math.radians(p.vfov)
                                   * (p.horizon - (np.arange(h) + 0.5) / h)).astype(np.float64)
        self._cursor = 0
        shapes = {"point": 2, "points": (n, 2), "saliencies": n, "point_azimuths": n, "point_elevations": n,
                  "valid": n, "dog": (h, w)}
        return {k: Port(shapes.get(k, 1), np.float32) for k in self.outputs}

    # ------------------------------------------------------------------ step
    def step(self):
        if self.iteration == 0:          # the first point of a panorama: find them all
            self._compute()
            self._cursor = 0
        else:
            self._cursor += 1
        o = self.out
        count = int(o["count"][0])
        k = self._cursor
        if k < count:
            o["point"][:] = o["points"][k]
            o["saliency"][0] = o["saliencies"][k]
            o["azimuth"][0] = o["point_azimuths"][k]
            o["elevation"][0] = o["point_elevations"][k]
            o["point_valid"][0] = 1.0
        else:
            o["point"][:] = -1.0
            o["saliency"][0] = 0.0
            o["azimuth"][0] = 0.0
            o["elevation"][0] = 0.0
            o["point_valid"][0] = 0.0
        o["done"][0] = 1.0 if k >= count - 1 else 0.0

    def _compute(self):
        p = self.p
        img = self.x("image")
        if img.dtype != np.float32 or not img.flags.c_contiguous:
            img = np.ascontiguousarray(img, dtype=np.float32)
        o = self.out
        # only the rows the maxima look at (border − 1 … H − border) are filtered
        h = img.shape[0]
        wk = self._work
        wk.dog(img, self._g1, self._g2, p.wrap, o["dog"], max(p.border - 1, 0), min(h - p.border + 1, h))
        nc = wk.maxima(o["dog"], p.threshold, p.border, p.wrap)
        m = select_kernel(wk.cy, wk.cx, wk.cv, nc, p.n_points, float(p.inhibition_radius),
                          p.wrap, img.shape[1], self._heap, self._sy, self._sx, self._sv)
        bearing = (np.asarray(self.x("azimuths"), np.float64).ravel() if self.has_input("azimuths")
                   else self._default_bearing)
        elevation = (np.asarray(self.x("elevations"), np.float64).ravel() if self.has_input("elevations")
                     else self._default_elevation)
        psi = float(np.asarray(self.x("compass")).ravel()[0]) if self.has_input("compass") else 0.0
        xs, ys = self._sx[:m], self._sy[:m]
        pts = o["points"]
        pts[:] = -1.0
        pts[:m, 0] = xs
        pts[:m, 1] = ys
        o["saliencies"][:] = 0.0
        o["saliencies"][:m] = self._sv[:m]
        o["point_azimuths"][:] = 0.0
        o["point_azimuths"][:m] = np.mod(bearing[xs] + psi, 2.0 * np.pi)
        o["point_elevations"][:] = 0.0
        o["point_elevations"][:m] = elevation[ys]
        o["valid"][:] = 0.0
        o["valid"][:m] = 1.0
        o["count"][0] = m

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((64, 128), dtype=np.float32)]}

    @classmethod
    def example_size(cls):
        return None
