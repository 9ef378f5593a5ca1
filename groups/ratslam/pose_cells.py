"""RatSLAM pose cells: a 3-D (x, y, θ) continuous attractor network with
wrap-around, path integration and energy injection from the local view cells
(PCNN–CANN paper ``../shared/papers/004_2e60a4223700f367.txt``, pose cells,
path integration and map generation sections, eq. 12).

Lineage: OpenRatSLAM (Ball et al., Autonomous Robots 34, 2013),
``PosecellNetwork`` (``excite``, ``inhibit``, ``global_inhibit``, ``normalise``,
``path_integration``, ``find_best``, ``on_view_template``, ``inject``) with its
St Lucia configuration (30×30×36 cells, 7³ excitation of variance 1, 5³
inhibition of variance 2, global inhibition 2·10⁻⁵, injection energy 0.15).

Speed: the attractor works only inside the bounding box of the activity packet
(per axis the shortest circular arc holding every non-zero cell, widened by the
excitation and inhibition radii), with separable 1-D convolutions (the 3-D
Gaussians are products of 1-D ones). This is exact: excitation spreads
activity at most r_e cells, and a cell whose excited activity is zero ends at
max(0 − inhibition − global, 0) = 0, so inhibition only matters inside the
excited box. Each 1-D pass is a run of contiguous SIMD loops (whole planes,
rows, or θ rows padded with zeros / wrapped cells); path integration and the
arg-max then touch only that box and where it moves (:func:`pose_step_kernel`),
with no allocation and no full-grid pass but the occupancy scan. Every cell
gets the same additions in the same order as in a per-cell full-grid loop (a
skipped term is an exact zero), so the results are bit for bit those of the
plain loops. The numpy references (:func:`attractor_reference` by FFT,
:func:`path_integration_reference` by ``np.roll``, :func:`find_best_reference`)
are what the tests compare with.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import Constraint, Group, Input, Output, Param, Port, register_group

TWO_PI = 2.0 * math.pi


def gaussian_1d(dim: int, var: float) -> np.ndarray:
    """1-D factor of OpenRatSLAM's ``norm2d`` weights exp(−d²/(2 var²)), normalised
    to sum 1 (the 3-D kernel, normalised, is the outer product of three of these)."""
    c = dim // 2
    d = np.arange(dim) - c
    w = np.exp(-(d * d) / (2.0 * var * var))
    return w / w.sum()


def gaussian_3d(dim: int, var: float) -> np.ndarray:
    """OpenRatSLAM's 3-D weights (``pose_cell_builder``): exp(−|d|²/(2 var²)) / Σ."""
    c = dim // 2
    d = np.arange(dim) - c
    dd = d[:, None, None] ** 2 + d[None, :, None] ** 2 + d[None, None, :] ** 2
    w = np.exp(-dd / (2.0 * var * var))
    return w / w.sum()


#: widest kernel radius the attractor handles (the θ rows of its box are padded by
#: the radius of the wider kernel each side)
PAD = 8


def work_buffer(dims) -> np.ndarray:
    """A work array for :func:`attractor_kernel` (the grid plus the θ pads)."""
    return np.zeros((dims[0], dims[1], dims[2] + 2 * PAD), np.float64)


# ----------------------------------------------------------------- kernels
@njit(nogil=True, cache=True)
def _extent(occ, halo):
    """Shortest circular arc [start, start + length) holding every True of
    ``occ``, widened by ``halo`` each side. Returns (start, length, circular):
    circular = the arc covers the whole axis (then start = 0, length = D)."""
    d = occ.shape[0]
    n_occ = 0
    for i in range(d):
        if occ[i]:
            n_occ += 1
    if n_occ == 0:
        return 0, 0, False
    # the longest circular run of empty cells is what the arc leaves out
    best_len = 0
    best_end = 0          # index just after the longest empty run
    run = 0
    for i in range(2 * d):
        if not occ[i % d]:
            run += 1
            if run > best_len and run <= d:
                best_len = run
                best_end = (i + 1) % d
        else:
            run = 0
    length = d - best_len
    start = best_end
    if length + 2 * halo >= d:
        return 0, d, True
    return (start - halo) % d, length + 2 * halo, False


@njit(nogil=True, cache=True)
def _occupancy(P, occx, occy, occt):
    """Per-axis flags of the cells holding activity (one pass over the grid)."""
    dx, dy, dt = P.shape
    occx[:] = False
    occy[:] = False
    occt[:] = False
    for i in range(dx):
        for j in range(dy):
            row = P[i, j]
            n_nz = 0
            for k in range(dt):                # a vectorised count; most rows are empty
                n_nz += row[k] != 0.0
            if n_nz:
                occx[i] = True
                occy[j] = True
                for k in range(dt):
                    if row[k] != 0.0:
                        occt[k] = True


@njit(nogil=True, cache=True)
def _arc(start, length, d, out):
    """The cells of the arc [start, start + length) mod d in ascending order (the
    order a full-grid loop visits them, so that sums come out the same); returns
    how many."""
    if length >= d:
        for i in range(d):
            out[i] = i
        return d
    n = 0
    end = start + length
    if end > d:                      # the wrapped part [0, end − d) comes first
        for i in range(end - d):
            out[n] = i
            n += 1
        for i in range(start, d):
            out[n] = i
            n += 1
    else:
        for i in range(start, end):
            out[n] = i
            n += 1
    return n


@njit(nogil=True, cache=True)
def _conv_axis0(src, dst, n0, plane, w, circ, lo, hi):
    """dst = src ⊛ w along axis 0 of a local box stored flat as (n0, plane):
    each tap adds a whole contiguous plane (SIMD). Taps are added in ascending
    order per cell, skipping those outside the box (zero) unless ``circ`` (the
    whole axis, wrapping) and those reading a plane outside [lo, hi), known to
    be zero — the same sums as a per-cell loop (a zero term adds exactly 0)."""
    r = w.shape[0] // 2
    for a in range(n0):
        d = dst[a * plane:(a + 1) * plane]
        for e in range(plane):
            d[e] = 0.0
        for k in range(w.shape[0]):
            i = a + k - r
            if i < 0 or i >= n0:
                if not circ:
                    continue
                i %= n0
            if i < lo or i >= hi:
                continue
            wk = w[k]
            sp = src[i * plane:(i + 1) * plane]
            for e in range(plane):
                d[e] += wk * sp[e]


@njit(nogil=True, cache=True)
def _conv_axis1(src, dst, n0, n1, row, w, circ, lo, hi):
    """dst = src ⊛ w along axis 1 of a flat (n0, n1, row) box: per x slice and
    tap, one contiguous run over the y rows whose source is inside the box and
    inside [lo, hi) (the rows that may be non-zero)."""
    r = w.shape[0] // 2
    plane = n1 * row
    for a in range(n0):
        base = a * plane
        d = dst[base:base + plane]
        for e in range(plane):
            d[e] = 0.0
        for k in range(w.shape[0]):
            o = k - r
            wk = w[k]
            if circ:
                for b in range(n1):
                    if (b + o) % n1 < lo or (b + o) % n1 >= hi:
                        continue
                    db = d[b * row:(b + 1) * row]
                    sb = src[base + ((b + o) % n1) * row:base + ((b + o) % n1 + 1) * row]
                    for c in range(row):
                        db[c] += wk * sb[c]
            else:
                b0 = -o if o < 0 else 0
                b1 = n1 - o if o > 0 else n1
                b0 = max(b0, lo - o)           # source rows b + o within [lo, hi)
                b1 = min(b1, hi - o)
                if b1 <= b0:
                    continue
                dd = d[b0 * row:b1 * row]
                ss = src[base + (b0 + o) * row:base + (b1 + o) * row]
                for e in range((b1 - b0) * row):
                    dd[e] += wk * ss[e]


@njit(nogil=True, cache=True)
def _conv_axis2(src, dst, n01, n2, pad, w, circ):
    """dst = src ⊛ w along the θ axis of a flat (n01 rows, n2 + 2·pad) box whose
    rows hold θ cells at [pad, pad + n2) (pad ≥ the kernel radius): the pads of ``src`` are first set to 0
    (or to the wrapped cells when ``circ``), so that each tap is one contiguous
    run over all the rows (SIMD); a tap reading a pad adds exactly 0 where the
    per-cell loop skips it. The pads of ``dst`` are left undefined."""
    r = w.shape[0] // 2
    row = n2 + 2 * pad
    for a in range(n01):
        base = a * row
        for p in range(pad):
            if circ:
                src[base + p] = src[base + pad + (p - pad) % n2]
                src[base + pad + n2 + p] = src[base + pad + p % n2]
            else:
                src[base + p] = 0.0
                src[base + pad + n2 + p] = 0.0
    total = n01 * row
    lo = pad
    hi = total - pad
    d = dst[lo:hi]
    for e in range(hi - lo):
        d[e] = 0.0
    for k in range(w.shape[0]):
        o = k - r
        wk = w[k]
        ss = src[lo + o:hi + o]
        for e in range(hi - lo):
            d[e] += wk * ss[e]


@njit(nogil=True, cache=True)
def _attract(P, we, wi, global_inhib, b0, b1, b2, box, occx, occy, occt):
    """The attractor update inside the packet's box (see :func:`attractor_kernel`);
    writes the box [sx, nx, sy, ny, sθ, nθ] into ``box``; returns its cells.
    ``occx, occy, occt``: bool work arrays (Dx), (Dy), (Dθ)."""
    dx, dy, dt = P.shape
    _occupancy(P, occx, occy, occt)
    halo = we.shape[0] // 2 + wi.shape[0] // 2
    sx, nx, cx = _extent(occx, halo)
    sy, ny, cy = _extent(occy, halo)
    st, nt, ct = _extent(occt, halo)
    box[0] = sx
    box[1] = nx
    box[2] = sy
    box[3] = ny
    box[4] = st
    box[5] = nt
    if nx == 0:
        return 0
    # gather the box (local coordinates, flat (nx, ny, pad + nθ + pad)), P outside the packet is zero
    f0 = b0.reshape(-1)
    f1 = b1.reshape(-1)
    f2 = b2.reshape(-1)
    pad = max(we.shape[0], wi.shape[0]) // 2
    row = nt + 2 * pad
    plane = ny * row
    for a in range(nx):
        i = (sx + a) % dx
        for b in range(ny):
            j = (sy + b) % dy
            base = a * plane + b * row + pad
            for c in range(nt):
                f0[base + c] = P[i, j, (st + c) % dt]
    # rows of the box that may be non-zero: P within [halo, n − halo), E within r_e more
    re_ = we.shape[0] // 2
    px0, px1 = (0, nx) if cx else (halo, nx - halo)
    py0, py1 = (0, ny) if cy else (halo, ny - halo)
    ex0, ex1 = (0, nx) if cx else (px0 - re_, px1 + re_)
    ey0, ey1 = (0, ny) if cy else (py0 - re_, py1 + re_)
    # excitation E (separable) → f0
    _conv_axis0(f0, f1, nx, plane, we, cx, px0, px1)
    _conv_axis1(f1, f2, nx, ny, row, we, cy, py0, py1)
    _conv_axis2(f2, f0, nx * ny, nt, pad, we, ct)
    # inhibition of the excited activity I → f2
    _conv_axis0(f0, f2, nx, plane, wi, cx, ex0, ex1)
    _conv_axis1(f2, f1, nx, ny, row, wi, cy, ey0, ey1)
    _conv_axis2(f1, f2, nx * ny, nt, pad, wi, ct)
    total = 0.0
    for a in range(nx):
        for b in range(ny):
            base = a * plane + b * row + pad
            for c in range(nt):
                v = f0[base + c] - f2[base + c] - global_inhib
                v = v if v > 0.0 else 0.0
                f0[base + c] = v
                total += v
    inv = 1.0 / total if total > 0.0 else 0.0
    # scatter back: the box holds every non-zero cell of P
    for a in range(nx):
        i = (sx + a) % dx
        for b in range(ny):
            j = (sy + b) % dy
            base = a * plane + b * row + pad
            for c in range(nt):
                P[i, j, (st + c) % dt] = f0[base + c] * inv
    return nx * ny * nt


@njit(nogil=True, cache=True)
def attractor_kernel(P, we, wi, global_inhib, b0, b1, b2):
    """One attractor update of the pose cells ``P`` (Dx, Dy, Dθ) in place:

        E = P ⊛ W_e;  P ← max(E − E ⊛ W_i − φ, 0);  P ← P / Σ P

    (OpenRatSLAM ``excite``, ``inhibit``, ``global_inhibit``, ``normalise``), with
    wrap-around, computed inside the packet's bounding box. ``b0, b1, b2`` are
    work arrays of :func:`work_buffer` (at least P's size plus the θ pads, any
    content). Returns the number of cells in the box."""
    dx, dy, dt = P.shape
    return _attract(P, we, wi, global_inhib, b0, b1, b2, np.zeros(6, np.int64), np.zeros(dx, np.bool_),
                    np.zeros(dy, np.bool_), np.zeros(dt, np.bool_))


@njit(nogil=True, cache=True)
def _integrate_box(P, tmp, v_cells, w_cells, box, ix_, iy_, it_, wrap):
    """Path integration of a ``P`` whose activity lies inside ``box`` (sx, nx, sy,
    ny, sθ, nθ), touching only the box and where it moves. ``tmp`` must be zero
    and is left zero; ``wrap`` int64 work (4, max(Dx, Dy, Dθ)). Cells are visited
    in ascending grid order (per θ layer for the x, y shift; per (x, y) row for
    the θ shift), so that every cell receives the same additions in the same
    order as in the full-grid loop (the cells skipped hold zero). Updates ``box``
    to hold the activity afterwards."""
    dx, dy, dt = P.shape
    sx, nx, sy, ny, st, nt = box[0], box[1], box[2], box[3], box[4], box[5]
    if nx == 0:
        return
    nth = _arc(st, nt, dt, it_)
    n_i = _arc(sx, nx, dx, ix_)
    n_j = _arc(sy, ny, dy, iy_)
    if v_cells != 0.0:
        lo_x = 1 << 30
        hi_x = -(1 << 30)
        lo_y = 1 << 30
        hi_y = -(1 << 30)
        for q in range(nth):
            k = it_[q]
            th = TWO_PI * k / dt
            ddx = v_cells * math.cos(th)
            ddy = v_cells * math.sin(th)
            fx0 = math.floor(ddx)
            fy0 = math.floor(ddy)
            fx = ddx - fx0
            fy = ddy - fy0
            ix = int(fx0) % dx
            iy = int(fy0) % dy
            lo_x = min(lo_x, int(fx0))
            hi_x = max(hi_x, int(fx0))
            lo_y = min(lo_y, int(fy0))
            hi_y = max(hi_y, int(fy0))
            w00 = (1.0 - fx) * (1.0 - fy)
            w10 = fx * (1.0 - fy)
            w01 = (1.0 - fx) * fy
            w11 = fx * fy
            for s in range(n_j):              # wrap tables: no modulo in the inner loop
                j0 = (iy_[s] + iy) % dy
                wrap[2, s] = j0
                wrap[3, s] = (j0 + 1) % dy
            for p in range(n_i):
                i = ix_[p]
                i0 = (i + ix) % dx
                i1 = (i0 + 1) % dx
                for s in range(n_j):
                    a = P[i, iy_[s], k]
                    if a == 0.0:
                        continue
                    j0 = wrap[2, s]
                    j1 = wrap[3, s]
                    tmp[i0, j0, k] += w00 * a
                    tmp[i1, j0, k] += w10 * a
                    tmp[i0, j1, k] += w01 * a
                    tmp[i1, j1, k] += w11 * a
        # the activity now lies in the box moved by [lo, hi + 1] cells
        for p in range(n_i):
            for s in range(n_j):
                for q in range(nth):
                    P[ix_[p], iy_[s], it_[q]] = 0.0
        sx = (sx + lo_x) % dx
        nx = min(nx + hi_x - lo_x + 1, dx)
        sy = (sy + lo_y) % dy
        ny = min(ny + hi_y - lo_y + 1, dy)
        n_i = _arc(sx, nx, dx, ix_)
        n_j = _arc(sy, ny, dy, iy_)
        for p in range(n_i):
            i = ix_[p]
            for s in range(n_j):
                j = iy_[s]
                for q in range(nth):
                    k = it_[q]
                    P[i, j, k] = tmp[i, j, k]
                    tmp[i, j, k] = 0.0
    if w_cells != 0.0:
        f0 = math.floor(w_cells)
        f = w_cells - f0
        sh = int(f0) % dt
        for q in range(nth):
            k0 = (it_[q] + sh) % dt
            wrap[0, q] = k0
            wrap[1, q] = (k0 + 1) % dt
        for p in range(n_i):
            i = ix_[p]
            for s in range(n_j):
                j = iy_[s]
                for q in range(nth):
                    a = P[i, j, it_[q]]
                    tmp[i, j, wrap[0, q]] += (1.0 - f) * a
                    tmp[i, j, wrap[1, q]] += f * a
                for q in range(nth):
                    P[i, j, it_[q]] = 0.0
        st = (st + sh) % dt
        nt = min(nt + 1, dt)
        nth = _arc(st, nt, dt, it_)
        for p in range(n_i):
            i = ix_[p]
            for s in range(n_j):
                j = iy_[s]
                for q in range(nth):
                    k = it_[q]
                    P[i, j, k] = tmp[i, j, k]
                    tmp[i, j, k] = 0.0
    box[0] = sx
    box[1] = nx
    box[2] = sy
    box[3] = ny
    box[4] = st
    box[5] = nt


@njit(nogil=True, cache=True)
def path_integration_kernel(P, tmp, v_cells, w_cells):
    """Shift each θ layer by (v cos θ_k, v sin θ_k) cells (θ_k = 2πk/Dθ) and the
    θ axis by w cells, with wrap-around; fractional shifts split each cell's
    activity bilinearly over the 2×2 (x, y) and the 2 θ cells it lands between
    (OpenRatSLAM ``path_integration``, whose four weights are these bilinear
    ones for |v| ≤ 1; here any displacement). In place on ``P``; ``tmp`` work
    array of P's shape (any content). Works inside the activity's bounding box
    (:func:`_integrate_box`)."""
    dx, dy, dt = P.shape
    occx = np.zeros(dx, np.bool_)
    occy = np.zeros(dy, np.bool_)
    occt = np.zeros(dt, np.bool_)
    _occupancy(P, occx, occy, occt)
    box = np.zeros(6, np.int64)
    box[0], box[1], _ = _extent(occx, 0)
    box[2], box[3], _ = _extent(occy, 0)
    box[4], box[5], _ = _extent(occt, 0)
    tmp[...] = 0.0
    _integrate_box(P, tmp, v_cells, w_cells, box, np.zeros(dx, np.int64), np.zeros(dy, np.int64),
                   np.zeros(dt, np.int64), np.zeros((4, max(dx, dy, dt)), np.int64))


@njit(nogil=True, cache=True)
def _best_in(P, avg, box, ix_, iy_, it_, pv):
    """:func:`find_best_kernel` with the arg-max searched in the box holding the
    activity (ascending grid order: the same first maximum)."""
    dx, dy, dt = P.shape
    n_i = _arc(box[0], box[1], dx, ix_)
    n_j = _arc(box[2], box[3], dy, iy_)
    n_k = _arc(box[4], box[5], dt, it_)
    mx = -1.0
    bi = 0
    bj = 0
    bk = 0
    for p in range(n_i):
        i = ix_[p]
        for s in range(n_j):
            j = iy_[s]
            for q in range(n_k):
                k = it_[q]
                if P[i, j, k] > mx:
                    mx = P[i, j, k]
                    bi = i
                    bj = j
                    bk = k
    if mx <= 0.0:                  # no activity: as the full search would
        return find_best_kernel(P, avg)
    pv[...] = 0.0
    return _population_vector_into(P, avg, bi, bj, bk, pv[0, :dx], pv[1, :dy], pv[2, :dt])


@njit(nogil=True, cache=True)
def pose_step_kernel(P, we, wi, global_inhib, b0, b1, b2, tmp, v_cells, w_cells, avg, box, ix_, iy_, it_,
                     occx, occy, occt, wrap, pv):
    """One pose-cell step after the view-cell injection (OpenRatSLAM ``on_odo``):
    :func:`attractor_kernel`, :func:`path_integration_kernel`, then
    :func:`find_best_kernel`, fused so that path integration and the arg-max touch
    only the packet's box (no full-grid pass but the occupancy scan, no
    allocation). ``tmp`` zero (left zero); ``ix_, iy_, it_`` int64 and ``occx,
    occy, occt`` bool work arrays (Dx), (Dy), (Dθ); ``box`` int64 (6,); ``wrap``
    int64 (4, max(Dx, Dy, Dθ)); ``pv`` float64 (3, max(Dx, Dy, Dθ)).
    Returns (cells in the attractor's box, x̂, ŷ, θ̂)."""
    cells = _attract(P, we, wi, global_inhib, b0, b1, b2, box, occx, occy, occt)
    if cells == 0:
        x, y, t = find_best_kernel(P, avg)
        return 0, x, y, t
    # the attractor wrote only inside its box: every non-zero cell is there
    _integrate_box(P, tmp, v_cells, w_cells, box, ix_, iy_, it_, wrap)
    x, y, t = _best_in(P, avg, box, ix_, iy_, it_, pv)
    return cells, x, y, t


@njit(nogil=True, cache=True)
def find_best_kernel(P, avg):
    """OpenRatSLAM ``find_best``: the most active cell, then per axis the sums of
    activity over the (2·avg + 1)³ cube around it (wrapped), decoded as a
    population vector with circular averaging: x̂ = D/(2π)·atan2(Σ s_i sin(2πi/D),
    Σ s_i cos(2πi/D)) mod D. Returns (x̂, ŷ, θ̂) in cells."""
    dx, dy, dt = P.shape
    mx = -1.0
    bi = 0
    bj = 0
    bk = 0
    for i in range(dx):
        for j in range(dy):
            for k in range(dt):
                if P[i, j, k] > mx:
                    mx = P[i, j, k]
                    bi = i
                    bj = j
                    bk = k
    return _population_vector(P, avg, bi, bj, bk)


@njit(nogil=True, cache=True)
def _population_vector(P, avg, bi, bj, bk):
    dx, dy, dt = P.shape
    return _population_vector_into(P, avg, bi, bj, bk, np.zeros(dx), np.zeros(dy), np.zeros(dt))


@njit(nogil=True, cache=True)
def _population_vector_into(P, avg, bi, bj, bk, xs, ys, ts):
    """Per-axis sums of the (2·avg + 1)³ cube around (bi, bj, bk) in the zeroed
    work arrays xs, ys, ts, decoded by circular means."""
    dx, dy, dt = P.shape
    for a in range(-avg, avg + 1):
        i = (bi + a) % dx
        for b in range(-avg, avg + 1):
            j = (bj + b) % dy
            for c in range(-avg, avg + 1):
                k = (bk + c) % dt
                v = P[i, j, k]
                xs[i] += v
                ys[j] += v
                ts[k] += v
    return _circ_mean(xs), _circ_mean(ys), _circ_mean(ts)


@njit(nogil=True, cache=True)
def _circ_mean(s):
    d = s.shape[0]
    sn = 0.0
    cs = 0.0
    for i in range(d):
        a = TWO_PI * i / d
        sn += s[i] * math.sin(a)
        cs += s[i] * math.cos(a)
    m = math.atan2(sn, cs) * d / TWO_PI
    if m < 0.0:
        m += d
    if m >= d:
        m -= d
    return m


# ------------------------------------------------------ numpy references
def attractor_reference(P, e_dim, e_var, i_dim, i_var, global_inhib):
    """Dense circular convolutions by FFT (the whole grid): E = P ⊛ W_e,
    P' = max(E − E ⊛ W_i − φ, 0) / Σ."""
    P = np.asarray(P, np.float64)

    def circ(x, w):
        k = np.zeros_like(x)
        r = w.shape[0] // 2
        idx = np.arange(w.shape[0]) - r
        k[np.ix_(idx % x.shape[0], idx % x.shape[1], idx % x.shape[2])] = w
        return np.real(np.fft.ifftn(np.fft.fftn(x) * np.fft.fftn(k)))

    E = circ(P, gaussian_3d(e_dim, e_var))
    Q = np.maximum(E - circ(E, gaussian_3d(i_dim, i_var)) - global_inhib, 0.0)
    Q[Q < 1e-15] = 0.0      # FFT round-off where the exact result is 0
    s = Q.sum()
    return Q / s if s > 0 else Q


def path_integration_reference(P, v_cells, w_cells):
    """Per-layer bilinear shift with np.roll, then the θ shift (numpy)."""
    P = np.asarray(P, np.float64).copy()
    dx, dy, dt = P.shape
    if v_cells != 0:
        out = np.zeros_like(P)
        for k in range(dt):
            th = TWO_PI * k / dt
            ddx, ddy = v_cells * math.cos(th), v_cells * math.sin(th)
            ix, iy = math.floor(ddx), math.floor(ddy)
            fx, fy = ddx - ix, ddy - iy
            layer = P[:, :, k]
            for ox, oy, w in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)),
                              (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
                out[:, :, k] += w * np.roll(layer, (ix + ox, iy + oy), axis=(0, 1))
        P = out
    if w_cells != 0:
        s = math.floor(w_cells)
        f = w_cells - s
        P = (1 - f) * np.roll(P, s, axis=2) + f * np.roll(P, s + 1, axis=2)
    return P


def find_best_reference(P, avg):
    P = np.asarray(P, np.float64)
    i, j, k = np.unravel_index(np.argmax(P), P.shape)
    dims = P.shape
    ii = (i + np.arange(-avg, avg + 1)) % dims[0]
    jj = (j + np.arange(-avg, avg + 1)) % dims[1]
    kk = (k + np.arange(-avg, avg + 1)) % dims[2]
    mask = np.zeros_like(P, bool)
    mask[np.ix_(ii, jj, kk)] = True
    Q = np.where(mask, P, 0.0)
    res = []
    for ax, d in enumerate(dims):
        s = Q.sum(axis=tuple(a for a in range(3) if a != ax))
        ang = TWO_PI * np.arange(d) / d
        res.append((math.atan2((s * np.sin(ang)).sum(), (s * np.cos(ang)).sum()) * d / TWO_PI) % d)
    return tuple(res)


# ------------------------------------------------------------------- group
@register_group("ratslam.pose_cells")
class PoseCells(Group):
    """RatSLAM pose cells: 3-D (x, y, θ) continuous attractor (OpenRatSLAM ``PosecellNetwork``).

    Per step, in OpenRatSLAM's order (view template, then odometry):

        view k active: k new → store its pose P^k = (x̂, ŷ, θ̂), decay_k = δ_a
                       else (k older than the last ``recent`` templates):
                       decay_k += δ_a if k was already active last step,
                       ΔP_{x'y'z'} = E_k = ε·(c − exp(ρ·decay_k))/c at P^k (θ corrected by the
                       view's heading offset), when E_k > 0                  (eq. 12)
                       decay_j ← max(decay_j − δ_r, δ_a) for every template j
        E = P ⊛ W_e (7³, var 1);  P ← max(E − E ⊛ W_i − φ, 0) (5³, var 2);  P ← P / Σ P
        path integration: each θ_k layer shifted by v·dt/s_c·(cos θ_k, sin θ_k) cells,
                          θ by ω·dt·Dθ/2π cells (fractional shifts, bilinear)
        (x̂, ŷ, θ̂) = population vector around the most active cell (circular means)

    ``../shared/papers/004_2e60a4223700f367.txt`` (pose cells, path integration,
    eq. 12: δ = ε, L_i the active view cell, act^i the one-shot association of
    view cell i with the pose at its creation). Weights W_e, W_i are
    exp(−|d|²/(2 var²)) normalised to sum 1 (OpenRatSLAM's ``norm2d``). Defaults:
    the OpenRatSLAM St Lucia configuration; ``c`` = 30 and ρ = 1.2 are its
    "original RatSLAM" injection constants. Activity starts as one unit at
    (⌊Dxy/2⌋, ⌊Dxy/2⌋, 0). Computed inside the packet's bounding box (exact; see
    the module docstring).
    """

    params = {
        "dim_xy": Param(30, int, low=1, doc="cells along x and y (pc_dim_xy)", unit="cells"),
        "dim_th": Param(36, int, low=1, doc="cells along θ (pc_dim_th)", unit="cells"),
        "e_dim": Param(7, int, low=1, doc="excitation kernel width (pc_w_e_dim, odd)", unit="cells"),
        "e_var": Param(1.0, float, low=0, open_low=True, doc="excitation variance (pc_w_e_var)", unit="cells"),
        "i_dim": Param(5, int, low=1, doc="inhibition kernel width (pc_w_i_dim, odd)", unit="cells"),
        "i_var": Param(2.0, float, low=0, open_low=True, doc="inhibition variance (pc_w_i_var)", unit="cells"),
        "global_inhib": Param(0.00002, float, low=0, doc="global inhibition φ (pc_global_inhib)"),
        "inject_energy": Param(0.15, float, low=0, doc="view-cell injection energy ε (pc_vt_inject_energy)"),
        "vt_active_decay": Param(1.0, float, low=0, doc="decay δ_a added while a template stays active "
                                                          "(vt_active_decay)"),
        "vt_restore": Param(0.05, float, low=0, doc="decay δ_r restored per step (pc_vt_restore)"),
        "decay_ceiling": Param(30.0, float, low=0, open_low=True,
                               doc="c in E = ε(c − exp(ρ·decay))/c (original RatSLAM constant)"),
        "decay_rate": Param(1.2, float, low=0, doc="ρ in E = ε(c − exp(ρ·decay))/c"),
        "recent": Param(10, int, low=0, doc="the last templates created inject no energy", unit="templates"),
        "cell_size": Param(1.0, float, low=0, open_low=True, doc="metres per x/y cell (pc_cell_x_size)",
                           unit="m"),
        "dt": Param(1.0, float, low=0, open_low=True, doc="time per step multiplying the odometry rates",
                    unit="s"),
        "cells_to_avg": Param(3, int, low=0, doc="half-width of the population-vector cube (pc_cells_to_avg)",
                              unit="cells"),
        "max_templates": Param(10000, int, low=1, doc="view templates whose poses can be stored"),
    }
    roles = {"odometry": Input(required=True, size=2, dtype="float",
                               doc="[v (m/s), ω (rad/s)] of the step (e.g. io.*.odometry, vision.scanline_odometry)"),
             "template": Input(required=False, size=1, dtype="number",
                               doc="active view template id (ratslam.view_cells.id; < 0: none)"),
             "rel_rad": Input(required=False, size=1, dtype="float",
                              doc="heading offset of the view match (ratslam.view_cells.rel_rad)")}
    constraints = tuple(rule for k in ("e_dim", "i_dim") for rule in (
        Constraint((k,), lambda p, k=k: p[k] % 2 == 1, f"{k} = {{{k}}} must be odd"),
        Constraint((k,), lambda p, k=k: p[k] // 2 <= PAD,
                   f"{k} = {{{k}}} is wider than {2 * PAD + 1} cells, the widest kernel the attractor handles")))
    state = ("cells", "vt_pose", "vt_decay", "n_vt", "current_vt", "best")
    memory = ("the attractor's activity and the pose associated with each view template (RatSLAM's local view →"
              " pose cell links)")
    main_output = "out"
    outputs = {
        "out": Output("pose-cell activity P (x, y, θ), Σ = 1", np.float64),
        "pose": Output("best pose (x̂, ŷ, θ̂) [cells]", np.float32),
        "energy": Output("energy injected by the view cells this step", np.float32),
        "box": Output("cells updated this step", np.int64),
    }

    def setup(self, inputs):
        p = self.p
        dims = (p.dim_xy, p.dim_xy, p.dim_th)
        self.shape = dims
        self._we = gaussian_1d(p.e_dim, p.e_var)
        self._wi = gaussian_1d(p.i_dim, p.i_var)
        self._bufs = [work_buffer(dims) for _ in range(3)]
        self._tmp = np.zeros(dims, np.float64)           # path-integration work, kept zero
        self._box = np.zeros(6, np.int64)
        self._idx = tuple(np.zeros(d, np.int64) for d in dims)
        self._occ = tuple(np.zeros(d, np.bool_) for d in dims)
        self._wrap = np.zeros((4, max(dims)), np.int64)
        self._pv = np.zeros((3, max(dims)), np.float64)
        self.vt_pose = np.zeros((p.max_templates, 3), np.float64)
        self.vt_decay = np.zeros(p.max_templates, np.float64)
        self.n_vt = np.zeros((), np.int64)
        self.current_vt = np.full((), -1, np.int64)
        self.best = np.zeros(3, np.float64)
        return {"out": Port(dims, np.float64), "pose": Port((3,), np.float32),
                "energy": Port((1,), np.float32), "box": Port((1,), np.int64)}

    def init(self):
        # the activity is the output array itself (saved as state too)
        self.cells = self.out["out"]
        c = self.p.dim_xy // 2
        self.cells[...] = 0.0
        self.cells[c, c, 0] = 1.0
        self.best[:] = (c, c, 0)
        self.out["pose"][:] = self.best

    # --------------------------------------------------------------- pieces
    def on_view_template(self, vt: int, rel_rad: float) -> float:
        """OpenRatSLAM ``on_view_template``: create or inject (eq. 12); returns the energy."""
        p = self.p
        n = int(self.n_vt)
        energy = 0.0
        if vt >= n:
            if vt < p.max_templates:
                # ids come in order from the view cells; a gap gets the current pose too
                self.vt_pose[n:vt + 1] = self.best
                self.vt_decay[n:vt + 1] = p.vt_active_decay
                self.n_vt[...] = vt + 1
        else:
            if vt < n - p.recent:
                if vt == int(self.current_vt):
                    self.vt_decay[vt] += p.vt_active_decay
                c = p.decay_ceiling
                energy = p.inject_energy * (c - math.exp(p.decay_rate * self.vt_decay[vt])) / c
                if energy > 0:
                    x, y, th = self.vt_pose[vt]
                    th = (th + rel_rad / (2 * math.pi) * p.dim_th) % p.dim_th
                    # nearest cell (OpenRatSLAM truncates with (int), a half-cell bias that
                    # also turns a population-vector 14.999… into 14)
                    self.cells[round(x) % p.dim_xy, round(y) % p.dim_xy, round(th) % p.dim_th] += energy
                else:
                    energy = 0.0
        m = int(self.n_vt)
        d = self.vt_decay[:m]
        d -= p.vt_restore
        np.maximum(d, p.vt_active_decay, out=d)
        self.current_vt[...] = vt
        return energy

    def on_odo(self, v: float, w: float) -> int:
        """OpenRatSLAM ``on_odo``: attractor dynamics, path integration, best pose."""
        p = self.p
        b0, b1, b2 = self._bufs
        box, x, y, t = pose_step_kernel(self.cells, self._we, self._wi, p.global_inhib, b0, b1, b2, self._tmp,
                                        v * p.dt / p.cell_size, w * p.dt * p.dim_th / (2 * math.pi),
                                        p.cells_to_avg, self._box, *self._idx, *self._occ, self._wrap,
                                        self._pv)
        self.best[0] = x
        self.best[1] = y
        self.best[2] = t
        return box

    def step(self):
        energy = 0.0
        if self.has_input("template"):
            vt = int(self.x("template").flat[0])
            rel = float(self.x("rel_rad").flat[0]) if self.has_input("rel_rad") else 0.0
            if vt >= 0:
                energy = self.on_view_template(vt, rel)
        odo = self.x("odometry").reshape(-1)
        box = self.on_odo(float(odo[0]), float(odo[1]))
        out = self.out
        out["pose"][:] = self.best
        out["energy"][0] = energy
        out["box"][0] = box

    @classmethod
    def example_inputs(cls, params, rng):
        return {"odometry": [np.array([0.3, 0.05], np.float32)], "template": [np.array([0], np.int64)]}

    @classmethod
    def example_size(cls):
        return None


__all__ = ["PoseCells", "pose_step_kernel", "attractor_kernel", "attractor_reference", "path_integration_kernel",
           "path_integration_reference", "find_best_kernel", "work_buffer", "find_best_reference", "gaussian_1d", "gaussian_3d"]
