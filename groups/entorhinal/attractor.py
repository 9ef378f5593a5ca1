"""Kernels of the grid-cell continuous attractor (``../shared/papers/003_f315cfbc06222fac.txt``
section IV-B): ``move``, ``injectEnergy`` and ``runAttractorDynamics`` on an
(x, y, θ) torus of N_x × N_y × N_θ cells, flat index c = (i·N_y + j)·N_θ + l.

move(x′, y′, θ′): layer l represents the global orientation φ_l = (l + f_θ)·2π/N_θ;
its activity moves by (x′ cos φ_l − y′ sin φ_l, x′ sin φ_l + y′ cos φ_l) / cell size,
then every layer moves by θ′ / (2π/N_θ) layers; all shifts wrap around. Shifts
are by whole cells and whole layers, the sub-cell remainders carried (ours,
the paper is silent on fractional shifts):

    f_l ← f_l + Δ_l;  s_l = ⌊f_l + ½⌋;  f_l ← f_l − s_l        (x and y of every layer l)
    f_θ ← f_θ + θ′/(2π/N_θ);  s_θ = ⌊f_θ + ½⌋;  f_θ ← f_θ − s_θ  (one for all layers)
    a(i, j, l) → a(i + s_l,x, j + s_l,y, l + s_θ);  f_(l + s_θ) ← f_l (the remainders travel with their layer)

so a cell (i, j, l) stands for the position (i + f_l,x, j + f_l,y) cells and the
orientation (l + f_θ) layers, f ∈ [−½, ½): the activity pattern moves intact
and its decoded pose integrates the motion exactly like dead reckoning, on any
route. (The split of fractional shifts between the 8 neighbouring cells that
this replaces — RatSLAM's — diffused the packet, the 0.001 cut-off and the
inhibition trimmed the small shares the split made, so the packet lagged (2.3 %
on a straight line along x) and lost the turns below one layer, and a packet
split between two layers moved as two packets 20° apart, the decode following
the stronger: after 60 m, 8–14 m from dead reckoning on lines at 10°–77° to the
axes and 28–32 m on a circle and a curve; issue 19, tests/neocortex/
test_grid_path_integration.py.) The kernels of the dynamics see the cells on
their integer grid (the remainders, under a cell, are ignored there).

runAttractorDynamics():
    b = K_e ⊛ a                        (local excitation, σ_e = 0.001 cell: the identity)
    a = [b − λ · (K_i ⊛ b)]⁺           (inhibition, σ_i = (7, 7, 2.5) cells)
    a ← a / Σa;  a_c ← 0 where a_c < 0.001;  a ← a / Σa
    no a_c ≥ 0.001:  a ← δ_c*, c* = argmax_c a_c      (ours: the strongest cell is kept)
    a ≡ 0 (nothing positive):  a ← packet of mass 1 at the anchor (ours: re-seed)
K_e and K_i are Gaussians on the torus (wrapped distances) normalised to sum 1.
The paper gives the widths, not the gain of the inhibition: λ is ours (default 1).
Nor does it say what happens when the cut-off leaves no cell, which it does
when more energy than the packet's is injected over more than 1/cutoff
scattered cells (the minicolumns' eq. 3 on Nordland frames can: the decoded
pose was then NaN, issue 19). Our rule keeps the
strongest cell — the limit of the cut-off, and the single peak the paper's
dynamics aim at ("to form a stable single activation peak", section IV-B) —
and, when nothing is positive at all, re-seeds at the anchor: the last decoded
pose moved by the motion since (:class:`GridCellNetwork`).

Two paths give the same numbers (tested): a *sparse* one that works on the
list of cells with non-zero activity only (inhibition evaluated at the active
cells on the grid of their occupied coordinates — cells at zero stay at zero
after [·]⁺, so no other cell needs it), and a *dense* one used when the work
of the sparse path would exceed ``sparse_max`` multiply–adds (the activity
spread over several packets, or a wide injection). The dense path is either
``separable`` (default): the Gaussians are separable, so the 3-D circular
convolution is three 1-D ones — x and y through each axis' circulant
eigenbasis, keeping the frequencies whose eigenvalue is above 1e-9 of the
largest (29 of 100 for σ = 7 cells; the rest is below float32 rounding), θ as
a direct 18 × 18 circulant product — in numba on float32, on the sub-grid of
the occupied x rows × y columns (the default because it beats the FFT at the
paper's 100 × 100 × 18: ``python tools/bench.py mcn``, keys ``gcn_dense_*``
and ``gcn_full_torus_conv_*``; figures in README.md); or ``fft``: a float32
real FFT with the kernel spectrum precomputed.

Every kernel has a plain-numpy reference (``*_reference``) used by the tests.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim.kernels import dot_f32, fma


def _fft():
    # scipy.fft (float32 transforms) is imported on first use: it costs ~0.6 s of
    # start-up that networks without a dense grid-cell step should not pay
    import scipy.fft
    return scipy.fft


# ------------------------------------------------------------------ kernels
def wrapped_gaussian_table(n: int, sigma: float, radius: int | None = None) -> np.ndarray:
    """g[d] = exp(−dw²/2σ²), dw = min(d, n − d) (the wrapped distance), for
    d = 0..n−1; zero beyond ``radius`` cells when given. Not normalised."""
    d = np.arange(n)
    dw = np.minimum(d, n - d).astype(np.float64)
    g = np.exp(-0.5 * (dw / sigma) ** 2)
    if radius is not None:
        g[dw > radius] = 0.0
    return g


def excitation_radius(sigma: float) -> int:
    """Support radius of the excitatory Gaussian: values below 1e-12 of the peak
    are dropped (σ_e = 0.001 cell gives 0: the identity)."""
    return int(math.floor(sigma * math.sqrt(2.0 * math.log(1e12))))


class Kernels:
    """Separable tables of the two normalised Gaussians on an (N_x, N_y, N_θ)
    torus, their 3-D FFTs and separable spectral factors for the dense paths."""

    def __init__(self, shape, sigma_exc, sigma_inh):
        nx, ny, nt = shape
        self.shape = (nx, ny, nt)
        r = [min(excitation_radius(s), (n - 1) // 2) for s, n in zip(sigma_exc, shape)]
        self.exc_radius = np.array(r, np.int64)
        ex = [wrapped_gaussian_table(n, s, rr) for n, s, rr in zip(shape, sigma_exc, r)]
        inh = [wrapped_gaussian_table(n, s) for n, s in zip(shape, sigma_inh)]
        ze = np.prod([t.sum() for t in ex])
        zi = np.prod([t.sum() for t in inh])
        # the normalisation (sum 1 over the torus) is folded into the x table
        self.ex = (ex[0] / ze, ex[1], ex[2])
        self.inh = (inh[0] / zi, inh[1], inh[2])
        self.identity_exc = bool(np.all(self.exc_radius == 0))
        self._fft_inh = None
        self._fft_exc = None
        self._sep = {}

    def separable(self, which: str) -> "SeparableFactors":
        """Spectral factors of the inhibitory ('inh') or excitatory ('exc') kernel."""
        if which not in self._sep:
            self._sep[which] = SeparableFactors(self.inh if which == "inh" else self.ex)
        return self._sep[which]

    def dense(self, tables) -> np.ndarray:
        tx, ty, tt = tables
        return (tx[:, None, None] * ty[None, :, None] * tt[None, None, :])

    @property
    def fft_inh(self):
        if self._fft_inh is None:
            self._fft_inh = _fft().rfftn(self.dense(self.inh).astype(np.float32))
        return self._fft_inh

    @property
    def fft_exc(self):
        if self._fft_exc is None:
            self._fft_exc = _fft().rfftn(self.dense(self.ex).astype(np.float32))
        return self._fft_exc


#: eigenvalues of an axis' circulant below this share of the largest are
#: dropped by the separable dense path (float32 transforms round at ~1e-7)
SPECTRAL_TOL = 1e-9


def circulant_eigenbasis(table: np.ndarray, tol: float = SPECTRAL_TOL):
    """Real orthonormal eigenvectors U (n × r) and eigenvalues s (r) of the
    circulant matrix C[i, i′] = table[(i − i′) mod n] of an even table (a
    wrapped Gaussian): the Fourier cosines and sines, C = U diag(s) Uᵀ up to the
    eigenvalues dropped below ``tol`` × the largest (a Gaussian of σ cells keeps
    about 2 · 6.4 · n / (2πσ) + 1 of them: 29 of 100 for σ = 7)."""
    n = table.size
    i = np.arange(n)
    ks = np.arange(n // 2 + 1)
    lam = np.cos(2 * np.pi * np.outer(ks, i) / n) @ table
    keep = np.abs(lam) > tol * np.abs(lam).max()
    vecs, vals = [], []
    for k in ks[keep]:
        if k == 0 or 2 * k == n:
            vecs.append(np.cos(2 * np.pi * k * i / n) / math.sqrt(n))
            vals.append(lam[k])
        else:
            vecs.append(np.cos(2 * np.pi * k * i / n) * math.sqrt(2.0 / n))
            vecs.append(np.sin(2 * np.pi * k * i / n) * math.sqrt(2.0 / n))
            vals += [lam[k], lam[k]]
    return np.array(vecs).T, np.array(vals)


class SeparableFactors:
    """The 3-D circular convolution with a separable even kernel (tx, ty, tt) as
    three 1-D ones: x and y through the kernels' eigenbases (low rank: project
    onto the r kept frequencies, scale, back), θ as a direct N_θ × N_θ
    circulant product. float32, for :func:`separable_convolve`."""

    def __init__(self, tables):
        tx, ty, tt = tables
        ux, sx = circulant_eigenbasis(tx)
        uy, sy = circulant_eigenbasis(ty)
        nt = tt.size
        d = (np.arange(nt)[:, None] - np.arange(nt)[None, :]) % nt
        self.fwd_x = np.ascontiguousarray((ux * sx).T, np.float32)     # (r_x, N_x): scale folded in
        self.back_x = np.ascontiguousarray(ux, np.float32)             # (N_x, r_x)
        self.fwd_y = np.ascontiguousarray(uy.T, np.float32)            # (r_y, N_y)
        self.back_y = np.ascontiguousarray(uy * sy, np.float32)        # (N_y, r_y)
        self.circ_t = np.ascontiguousarray(tt[d], np.float32)          # (N_θ, N_θ)
        self.ranks = (ux.shape[1], uy.shape[1])


@njit(nogil=True, cache=True)
def _matmul_rows(a, b, out):
    """out (r, m) = a (r, n) @ b (n, m) in axpy form over the contiguous rows of
    b (long rows: the inner loop vectorises): out[p, k] = fma(a[p, i], b[i, k],
    out[p, k]) for i = 0 … n−1 in order — explicit fused multiply–adds
    (:func:`neurosim.kernels.fma`), no fastmath, so the bits do not depend on how
    LLVM compiled the caller."""
    m = b.shape[1]
    for p in range(a.shape[0]):
        o = out[p]
        for k in range(m):
            o[k] = 0.0
        for i in range(a.shape[1]):
            w = a[p, i]
            bi = b[i]
            for k in range(m):
                o[k] = fma(w, bi[k], o[k])


@njit(nogil=True, cache=True)
def separable_convolve(b, occ_x, n_ox, occ_y, n_oy, fwd_x, back_x, fwd_y, back_y, circ_t, work, out):
    """c = K ⊛ b (circular, 3-D, the separable kernel of :class:`SeparableFactors`,
    float32) on the occupied sub-grid: b (N_x, N_y, N_θ) is zero outside the x
    rows occ_x[:n_ox] and y columns occ_y[:n_oy], and c is computed on the
    same rows × columns only, written compact into out[:n_ox·n_oy·N_θ] as
    (n_ox, n_oy, N_θ). ``work``: float32 scratch of
    ≥ :func:`separable_work_size` values (nothing is allocated per call)."""
    nx, ny, nt = b.shape
    rx = fwd_x.shape[0]
    ry = fwd_y.shape[0]
    m = n_oy * nt
    s0 = n_ox * m
    s1 = s0 + rx * m
    s2 = s1 + rx * ry * nt
    s3 = s2 + rx * ry * nt
    bc = work[:s0].reshape(n_ox, m)                    # b on the sub-grid
    p1 = work[s0:s1].reshape(rx, n_oy, nt)             # x projected
    p2 = work[s1:s2].reshape(rx, ry, nt)               # x, y projected
    p3 = work[s2:s3].reshape(rx, ry, nt)               # … and θ convolved
    s4 = s3 + rx * m
    q = work[s3:s4].reshape(rx, n_oy, nt)              # y back
    # the factors restricted to the occupied rows and columns
    ax = work[s4:s4 + rx * n_ox].reshape(rx, n_ox)
    bx = work[s4 + rx * n_ox:s4 + 2 * rx * n_ox].reshape(n_ox, rx)
    s5 = s4 + 2 * rx * n_ox
    ay = work[s5:s5 + ry * n_oy].reshape(ry, n_oy)
    by = work[s5 + ry * n_oy:s5 + 2 * ry * n_oy].reshape(n_oy, ry)
    for r in range(n_ox):
        i = occ_x[r]
        for p in range(rx):
            ax[p, r] = fwd_x[p, i]
            bx[r, p] = back_x[i, p]
        for s in range(n_oy):
            j = occ_y[s]
            for l in range(nt):
                bc[r, s * nt + l] = b[i, j, l]
    for s in range(n_oy):
        j = occ_y[s]
        for qq in range(ry):
            ay[qq, s] = fwd_y[qq, j]
            by[s, qq] = back_y[j, qq]
    _matmul_rows(ax, bc, p1.reshape(rx, m))
    for p in range(rx):
        _matmul_rows(ay, p1[p], p2[p])
        for qq in range(ry):
            row = p2[p, qq]
            for l in range(nt):
                p3[p, qq, l] = dot_f32(circ_t[l], row)     # (SIMD, in an order fixed by the code)
        _matmul_rows(by, p3[p], q[p])
    _matmul_rows(bx, q.reshape(rx, m), out[:s0].reshape(n_ox, m))


def separable_work_size(shape) -> int:
    """Scratch floats :func:`separable_convolve` needs at most (ranks ≤ N)."""
    nx, ny, nt = shape
    return 5 * nx * ny * nt + 2 * (nx * nx + ny * ny)


@njit(nogil=True, cache=True)
def rectify_subgrid(b, c, occ_x, n_ox, occ_y, n_oy, lam, act, cells):
    """act = [b − λ·c]⁺ on the occupied sub-grid (c compact from
    :func:`separable_convolve`; b = 0 and so act = 0 elsewhere), positive cells
    listed in ascending order; returns (count, sum)."""
    nx, ny, nt = b.shape
    n = 0
    total = 0.0
    k = 0
    for r in range(n_ox):
        i = occ_x[r]
        for s in range(n_oy):
            j = occ_y[s]
            base = (i * ny + j) * nt
            for l in range(nt):
                a = b[i, j, l] - lam * c[k]
                k += 1
                if a > 0.0:
                    act[base + l] = a
                    cells[n] = base + l
                    n += 1
                    total += a
                else:
                    act[base + l] = 0.0
    return n, total


def separable_reference(b3, tables):
    """numpy float64 reference of :func:`separable_convolve` on the whole grid:
    three 1-D circular convolutions (direct circulant products, full kernels)."""
    out = np.asarray(b3, np.float64)
    for axis, t in enumerate(tables):
        n = t.size
        C = t[(np.arange(n)[:, None] - np.arange(n)[None, :]) % n]
        out = np.moveaxis(np.tensordot(C, out, axes=([1], [axis])), 0, axis)
    return out


@njit(nogil=True, cache=True)
def occupied_axes(touched, n_t, ny, nt, flag_x, flag_y, occ_x, occ_y):
    """Sorted x rows and y columns holding a touched cell; returns (n_x, n_y)."""
    flag_x[:] = False
    flag_y[:] = False
    for k in range(n_t):
        c = touched[k]
        ij = c // nt
        flag_x[ij // ny] = True
        flag_y[ij % ny] = True
    n_ox = 0
    for i in range(flag_x.shape[0]):
        if flag_x[i]:
            occ_x[n_ox] = i
            n_ox += 1
    n_oy = 0
    for j in range(flag_y.shape[0]):
        if flag_y[j]:
            occ_y[n_oy] = j
            n_oy += 1
    return n_ox, n_oy


def layer_shifts(x, y, theta, n_theta, cell_x, cell_y, phase=0.0):
    """Per-layer (Δi, Δj) in cells for a robot-frame translation (x′, y′) in m,
    layer l turned by its orientation φ_l = (l + phase)·2π/N_θ (``phase`` = f_θ,
    the carried sub-layer remainder), and the layer shift Δl for a rotation θ′ (rad)."""
    phi = (np.arange(n_theta) + phase) * (2.0 * np.pi / n_theta)
    dx = (x * np.cos(phi) - y * np.sin(phi)) / cell_x
    dy = (x * np.sin(phi) + y * np.cos(phi)) / cell_y
    return dx, dy, theta / (2.0 * np.pi / n_theta)


def carry(frac, shift):
    """Whole-cell part of ``frac + shift`` and the remainder in [−½, ½):
    returns (s, f) with s = ⌊frac + shift + ½⌋ (int64) and f = frac + shift − s."""
    f = np.asarray(frac, np.float64) + shift
    s = np.floor(f + 0.5)
    return s.astype(np.int64), f - s


@njit(nogil=True, cache=True)
def _touch(c, mark, touched, n):
    if not mark[c]:
        mark[c] = True
        touched[n] = c
        n += 1
    return n


@njit(nogil=True, cache=True)
def move_shift(act, idx, n_act, nx, ny, nt, si, sj, sl, buf, mark, touched, n_touched):
    """Move the active cells (idx[:n_act], values act[idx]) into ``buf`` by whole
    cells: (i, j, l) → (i + si[l], j + sj[l], l + sl), wrapped; act is zeroed
    where read. Returns the new count of touched cells (listed in ``touched``,
    flagged in ``mark``)."""
    unx, uny, unt = np.uint64(nx), np.uint64(ny), np.uint64(nt)
    for k in range(n_act):
        c = np.uint64(idx[k])             # uint64 cells: numba tests every signed index for wrap-around
        v = act[c]
        act[c] = 0.0
        if v == 0.0:
            continue
        l = c % unt
        ij = c // unt
        j = ij % uny
        i = ij // uny
        ci = np.uint64((np.int64(i) + si[l]) % nx)
        cj = np.uint64((np.int64(j) + sj[l]) % ny)
        cl = np.uint64((np.int64(l) + sl) % nt)
        cc = (ci * uny + cj) * unt + cl
        n_touched = _touch(cc, mark, touched, n_touched)
        buf[cc] += v
    return n_touched


def move_reference(a3, si, sj, sl):
    """Dense numpy reference of :func:`move_shift` on an (N_x, N_y, N_θ) array."""
    out = np.zeros_like(a3, dtype=np.float64)
    for l in range(a3.shape[2]):
        out[:, :, l] = np.roll(a3[:, :, l].astype(np.float64), (int(si[l]), int(sj[l])), (0, 1))
    return np.roll(out, int(sl), 2)


@njit(nogil=True, cache=True)
def inject_scan(energy, buf, mark, touched, n_touched):
    """buf += energy (dense, flat) over its non-zero entries, listing new cells."""
    for c in range(energy.shape[0]):
        e = energy[c]
        if e != 0.0:
            n_touched = _touch(c, mark, touched, n_touched)
            buf[c] += e
    return n_touched


@njit(nogil=True, cache=True)
def excite_scatter(buf, mark, touched, n_t, nx, ny, nt, ex, ey, et, rx, ry, rt, buf2, mark2, touched2):
    """b = K_e ⊛ buf over the touched cells (truncated separable kernel), into
    buf2; buf and mark are cleared. Returns the count of cells of buf2."""
    n2 = 0
    for k in range(n_t):
        c = touched[k]
        v = buf[c]
        buf[c] = 0.0
        mark[c] = False
        l = c % nt
        ij = c // nt
        j = ij % ny
        i = ij // ny
        for di in range(-rx, rx + 1):
            wi = ex[(di + nx) % nx]
            ci = (i + di) % nx
            for dj in range(-ry, ry + 1):
                wj = wi * ey[(dj + ny) % ny]
                cj = (j + dj) % ny
                for dk in range(-rt, rt + 1):
                    w = wj * et[(dk + nt) % nt]
                    if w == 0.0:
                        continue
                    cc = (ci * ny + cj) * nt + (l + dk) % nt
                    n2 = _touch(cc, mark2, touched2, n2)
                    buf2[cc] += v * w
    return n2


@njit(nogil=True, cache=True)
def _compress(coord, n, where, occ):
    """Occupied coordinates of one axis: occ[:m] sorted, where[v] = rank (−1 if free)."""
    for v in range(n):
        where[v] = -1
    for k in range(coord.shape[0]):
        where[coord[k]] = 0
    m = 0
    for v in range(n):
        if where[v] == 0:
            where[v] = m
            occ[m] = v
            m += 1
    return m


@njit(nogil=True, cache=True)
def compressed_cost(touched, n_t, nx, ny, nt, pos, wx, wy, wt, ox, oy, ot):
    """Decode the touched cells into pos and compress each axis; returns the
    multiply–adds of the separable convolution on the occupied grid."""
    for k in range(n_t):
        c = touched[k]
        ij = c // nt
        pos[k, 0] = ij // ny
        pos[k, 1] = ij % ny
        pos[k, 2] = c % nt
    mx = _compress(pos[:n_t, 0], nx, wx, ox)
    my = _compress(pos[:n_t, 1], ny, wy, oy)
    mt = _compress(pos[:n_t, 2], nt, wt, ot)
    return mx, my, mt


@njit(nogil=True, cache=True)
def inhibit_normalise_sparse(buf, mark, touched, n_t, nx, ny, nt, kx, ky, kt, lam, cutoff,
                             act, idx, pos, wx, wy, wt, ox, oy, ot, mx, my, mt, kept):
    """a = [b − λ K_i ⊛ b]⁺ at the touched cells, then normalise to 1, cut off
    below ``cutoff``, renormalise; writes act (dense) and idx, clears buf and mark;
    returns the number of active cells.

    K_i ⊛ b is exact but evaluated only on the grid of occupied coordinates
    (the product of the occupied x, y and θ values, from :func:`compressed_cost`):
    b is zero elsewhere and the result is only needed at the touched cells, so
    the separable convolution runs on an |X|×|Y|×|Θ| array — a few hundred
    cells for one packet instead of the whole torus."""
    B = np.zeros((mx, my, mt))
    for k in range(n_t):
        B[wx[pos[k, 0]], wy[pos[k, 1]], wt[pos[k, 2]]] = buf[touched[k]]
    T1 = np.zeros((mx, my, mt))
    for a in range(mx):
        for a2 in range(mx):
            d = ox[a] - ox[a2]
            if d < 0:
                d += nx
            w = kx[d]
            for b in range(my):
                for c in range(mt):
                    T1[a, b, c] += w * B[a2, b, c]
    T2 = np.zeros((mx, my, mt))
    for b in range(my):
        for b2 in range(my):
            d = oy[b] - oy[b2]
            if d < 0:
                d += ny
            w = ky[d]
            for a in range(mx):
                for c in range(mt):
                    T2[a, b, c] += w * T1[a, b2, c]
    total = 0.0
    for k in range(n_t):
        a = wx[pos[k, 0]]
        b = wy[pos[k, 1]]
        c = wt[pos[k, 2]]
        s = 0.0
        for c2 in range(mt):
            d = ot[c] - ot[c2]
            if d < 0:
                d += nt
            s += kt[d] * T2[a, b, c2]
        cell = touched[k]
        v = buf[cell] - lam * s
        buf[cell] = 0.0
        mark[cell] = False
        if v < 0.0:
            v = 0.0
        act[cell] = v
        total += v
    return _normalise_cut(act, touched, n_t, total, cutoff, idx, kept)


@njit(nogil=True, cache=True)
def _normalise_cut(act, cells, n, total, cutoff, idx, kept):
    """a ← a/Σa; a_c < cutoff → 0; a ← a/Σa over the listed cells; returns the
    active count (cells listed in idx).

    When no cell keeps the cut-off share but some activity is positive (it is
    spread over more than 1/cutoff cells), the strongest cell alone is kept, with
    activity 1 — the limit of the cut-off (the cells at or above the largest
    share are kept), where the paper's rule would leave the network empty — and
    ``kept[0]`` is incremented. Ties: the lowest cell index. Returns 0 only when
    no activity is positive."""
    if total <= 0.0:
        for k in range(n):
            act[cells[k]] = 0.0
        return 0
    inv = 1.0 / total
    total2 = 0.0
    n_act = 0
    best = -1
    best_v = 0.0
    for k in range(n):
        c = cells[k]
        a = act[c] * inv
        if a > best_v or (a == best_v and c < best):
            best_v = a
            best = c
        if a < cutoff:
            a = 0.0
        act[c] = a
        if a > 0.0:
            idx[n_act] = c
            n_act += 1
            total2 += a
    if total2 > 0.0:
        inv2 = 1.0 / total2
        for k in range(n_act):
            act[idx[k]] *= inv2
    elif best >= 0:
        act[best] = 1.0
        idx[0] = best
        n_act = 1
        kept[0] += 1
    return n_act


@njit(nogil=True, cache=True)
def gather_dense(buf, mark, touched, n_t, out):
    """out (float32, flat) = buf; buf and mark cleared at the touched cells."""
    out[:] = 0.0
    for k in range(n_t):
        c = touched[k]
        out[c] = buf[c]
        buf[c] = 0.0
        mark[c] = False


@njit(nogil=True, cache=True)
def rectify_dense(b, inh, lam, act, cells):
    """act = [b − λ·inh]⁺ over the whole torus (flat); lists the positive cells
    in ``cells``; returns (count, sum)."""
    n = 0
    total = 0.0
    for c in range(b.shape[0]):
        a = b[c] - lam * inh[c]
        if a > 0.0:
            act[c] = a
            cells[n] = c
            n += 1
            total += a
        else:
            act[c] = 0.0
    return n, total


def dynamics_reference(b3, kernels: Kernels, lam: float, cutoff: float) -> np.ndarray:
    """Dense float64 reference of the whole attractor step on an (N_x, N_y, N_θ)
    array (direct circular convolution through numpy's FFT)."""
    b3 = np.asarray(b3, np.float64)
    ke = kernels.dense(kernels.ex)
    ki = kernels.dense(kernels.inh)
    b = np.real(np.fft.ifftn(np.fft.fftn(b3) * np.fft.fftn(ke)))
    inh = np.real(np.fft.ifftn(np.fft.fftn(b) * np.fft.fftn(ki)))
    a = np.maximum(b - lam * inh, 0.0)
    if a.sum() <= 0:
        return np.zeros_like(a)
    a /= a.sum()
    if not (a >= cutoff).any():         # no cell keeps the cut-off share: the strongest alone
        out = np.zeros_like(a)
        out.flat[int(np.argmax(a))] = 1.0
        return out
    a[a < cutoff] = 0.0
    return a / a.sum()


@njit(nogil=True, cache=True)
def top_fraction(act, idx, n_act, k, order_buf):
    """Indices of the k most active of the active cells (k ≤ n_act), by a
    partial selection sort over n_act ≤ a few thousand values (ties: lower
    list position first)."""
    vals = np.empty(n_act)
    for m in range(n_act):
        vals[m] = act[idx[m]]
    order = np.argsort(-vals, kind="mergesort")
    for m in range(k):
        order_buf[m] = idx[order[m]]
    return k


@njit(nogil=True, cache=True)
def decode_pose(act, idx, n_act, nx, ny, nt, window, frac_x, frac_y, frac_t):
    """Sub-cell (i, j, l) of the strongest packet: the activity-weighted mean of
    the wrapped offsets of the active cells within ``window`` cells (x, y) and
    window/3 layers of the most active cell, each cell at its carried position
    (i + frac_x[l], j + frac_y[l], l + frac_t). Returns (-1, -1, -1) when empty."""
    out = np.full(3, -1.0)
    if n_act == 0:
        return out
    best = idx[0]
    for k in range(n_act):
        if act[idx[k]] > act[best]:
            best = idx[k]
    bl = best % nt
    bij = best // nt
    bj = bij % ny
    bi = bij // ny
    wl = max(1, window // 3)
    sx = 0.0
    sy = 0.0
    sl = 0.0
    sw = 0.0
    for k in range(n_act):
        c = idx[k]
        l = c % nt
        ij = c // nt
        j = ij % ny
        i = ij // ny
        oi = (i - bi + nx // 2) % nx - nx // 2
        oj = (j - bj + ny // 2) % ny - ny // 2
        ol = (l - bl + nt // 2) % nt - nt // 2
        if abs(oi) <= window and abs(oj) <= window and abs(ol) <= wl:
            w = act[c]
            sx += w * (oi + frac_x[l])
            sy += w * (oj + frac_y[l])
            sl += w * ol
            sw += w
    out[0] = (bi + sx / sw) % nx
    out[1] = (bj + sy / sw) % ny
    out[2] = (bl + sl / sw + frac_t) % nt
    return out


# -------------------------------------------------------------- the network
class GridCellNetwork:
    """The (x, y, θ) grid-cell attractor of the paper, with its three functions
    ``move``, ``inject_energy`` (``injectEnergy(e, m)``) and ``run_dynamics``
    (``runAttractorDynamics()``), plus ``step`` = move → inject → dynamics and
    the binary encoding ``code_indices`` (top t_GCN % of the active cells).

    State: the dense activity ``act`` (flat float32, N_x·N_y·N_θ), the list of
    its non-zero cells ``idx[:n_act]`` and the carried sub-cell remainders of
    the shifts (module docstring): ``frac_xy`` (N_θ, 2) cells of each layer,
    ``frac_theta`` (1,) layers. Cell (i, j, l) stands for the position
    (i, j) + frac_xy[l] and the orientation l + frac_theta; ``decode`` reads
    the packet there, so it integrates the motion like dead reckoning.

    The activity never vanishes (the paper is silent on it; our choice): when
    the cut-off would zero every cell (the activity spread over more than
    1/cutoff cells, e.g. by an injection of more energy than the packet's over
    thousands of scattered cells), the strongest cell is kept with activity 1
    (:func:`_normalise_cut`; counted in ``kept_strongest``); when nothing is
    positive at all (every cell inhibited: a flat activity, or λ·K_i(0) ≥ 1),
    one packet of mass 1 is re-seeded at the *anchor* — the last decoded pose
    (:meth:`decode`, or the ``reset`` cell) moved by the motion since, i.e. path
    integration of the last estimate, as the decoded pose would have moved
    (counted in ``reseeds``)."""

    def __init__(self, shape=(100, 100, 18), cell_size=(0.5, 0.5), sigma_exc=(0.001, 0.001, 0.001),
                 sigma_inh=(7.0, 7.0, 2.5), inhibition=1.0, cutoff=0.001, sparse_max=2_000_000,
                 dense_method="separable"):
        self.shape = tuple(int(s) for s in shape)
        self.n = int(np.prod(self.shape))
        self.cell_size = (float(cell_size[0]), float(cell_size[1]))
        self.k = Kernels(self.shape, sigma_exc, sigma_inh)
        self.lam = float(inhibition)
        self.cutoff = float(cutoff)
        self.sparse_max = int(sparse_max)
        n = self.n
        self.act = np.zeros(n, np.float64)
        self.idx = np.zeros(n, np.int64)
        self.n_act = 0
        # scratch (not state): accumulation buffers cleared after every use
        self._buf = np.zeros(n, np.float64)
        self._buf2 = np.zeros(n, np.float64)
        self._mark = np.zeros(n, np.bool_)
        self._mark2 = np.zeros(n, np.bool_)
        self._touched = np.zeros(n, np.int64)
        self._touched2 = np.zeros(n, np.int64)
        self._n_touched = 0
        self._pos = np.zeros((n, 3), np.int64)
        self._where = [np.zeros(m, np.int64) for m in self.shape]
        self._occ = [np.zeros(m, np.int64) for m in self.shape]
        #: work (multiply–adds) above which the dense path is cheaper
        self.sparse_max = int(sparse_max)
        self._dense_b = np.zeros(self.shape, np.float32)
        if dense_method not in ("separable", "fft"):
            raise ValueError(f"dense_method must be 'separable' or 'fft', got {dense_method!r}")
        #: the dense path: three 1-D convolutions in numba ('separable', measured
        #: faster at 100×100×18, tools/bench_mcn.py) or a float32 real FFT ('fft')
        self.dense_method = dense_method
        self._dense_out = np.zeros(self.n, np.float32)
        self._sep_work = np.zeros(separable_work_size(self.shape), np.float32)
        self._flag_x = np.zeros(self.shape[0], np.bool_)
        self._flag_y = np.zeros(self.shape[1], np.bool_)
        self._occ_x = np.zeros(self.shape[0], np.int64)
        self._occ_y = np.zeros(self.shape[1], np.int64)
        self._all_x = np.arange(self.shape[0], dtype=np.int64)
        self._all_y = np.arange(self.shape[1], dtype=np.int64)
        self.last_path = "sparse"
        self._kept = np.zeros(1, np.int64)
        #: carried sub-cell remainders of the shifts, in [−½, ½): x, y cells of each
        #: layer, and the layers of the orientation (one for all layers)
        self.frac_xy = np.zeros((self.shape[2], 2), np.float64)
        self.frac_theta = np.zeros(1, np.float64)
        #: (i, j, l) fractional cell of the last decoded pose moved by the motion since
        self.anchor = (0.0, 0.0, 0.0)
        #: times no activity was positive and a packet was re-seeded at the anchor
        self.reseeds = 0

    # ---------------------------------------------------------------- api
    @property
    def kept_strongest(self) -> int:
        """Times the cut-off would have zeroed every cell and the strongest was kept."""
        return int(self._kept[0])

    def reset(self, cell=(0.0, 0.0, 0.0)):
        """One packet of mass 1 at the (fractional) cell (i, j, l): the nearest
        cell, its remainder the carried sub-cell offset of every layer (the
        network is emptied first, so no other activity is displaced)."""
        self.anchor = tuple(float(c) % n for c, n in zip(cell, self.shape))
        self.act[self.idx[:self.n_act]] = 0.0
        self.n_act = 0
        cells = self._touched[:self._n_touched]      # anything moved or injected but not settled
        self._buf[cells] = 0.0
        self._mark[cells] = False
        self._n_touched = 0
        s, f = carry(np.asarray(cell, np.float64), 0.0)
        self.frac_xy[:, 0] = f[0]
        self.frac_xy[:, 1] = f[1]
        self.frac_theta[0] = f[2]
        i, j, l = (int(v) % n for v, n in zip(s, self.shape))
        c = (i * self.shape[1] + j) * self.shape[2] + l
        self.act[c] = 1.0
        self.idx[0] = c
        self.n_act = 1

    def _commit_buffer(self):
        """Move the touched buffer into the state without dynamics."""
        cells = self._touched[:self._n_touched]
        self.act[cells] = self._buf[cells]
        self._buf[cells] = 0.0
        self._mark[cells] = False
        nz = cells[self.act[cells] != 0]
        self.idx[:nz.size] = nz
        self.n_act = int(nz.size)
        self._n_touched = 0

    def move(self, x, y, theta):
        """Shift the activity by a robot-frame motion (x′, y′ m, θ′ rad) into the
        work buffer (call :meth:`run_dynamics` or :meth:`step` to settle): by whole
        cells and layers, the remainders carried (module docstring). A second move
        before the dynamics moves what the buffer holds (the first move's activity
        and any injected energy) as well."""
        if self._n_touched:
            self._commit_buffer()
        dxs, dys, dl = layer_shifts(x, y, theta, self.shape[2], *self.cell_size, phase=self.frac_theta[0])
        self._move_anchor(x, y, theta)
        si, self.frac_xy[:, 0] = carry(self.frac_xy[:, 0], dxs)
        sj, self.frac_xy[:, 1] = carry(self.frac_xy[:, 1], dys)
        sl, self.frac_theta[:] = carry(self.frac_theta, dl)
        sl = int(sl[0])
        self._n_touched = move_shift(self.act, self.idx, self.n_act, *self.shape, si, sj, sl,
                                     self._buf, self._mark, self._touched, self._n_touched)
        if sl % self.shape[2]:
            self.frac_xy[:] = np.roll(self.frac_xy, sl, axis=0)    # the remainders travel with their layer
        self.n_act = 0

    def _move_anchor(self, x, y, theta):
        """The anchor moves as a packet in its (fractional) layer would: by the
        robot-frame translation turned by that layer's orientation, then by the turn."""
        i, j, l = self.anchor
        nx, ny, nt = self.shape
        phi = l * 2.0 * math.pi / nt
        self.anchor = ((i + (x * math.cos(phi) - y * math.sin(phi)) / self.cell_size[0]) % nx,
                       (j + (x * math.sin(phi) + y * math.cos(phi)) / self.cell_size[1]) % ny,
                       (l + theta / (2.0 * math.pi / nt)) % nt)

    def _ensure_in_buffer(self):
        if self.n_act:      # state not yet moved into the buffer: a zero move does it
            self.move(0.0, 0.0, 0.0)

    def inject_energy(self, e, m):
        """injectEnergy(e, m): add energy e to the activity of cell m (flat index)."""
        self._ensure_in_buffer()
        m = int(m)
        if not self._mark[m]:
            self._mark[m] = True
            self._touched[self._n_touched] = m
            self._n_touched += 1
        self._buf[m] += e

    def inject_dense(self, energy):
        """E_m added to every cell m (a dense flat array, e.g. from eq. 3)."""
        self._ensure_in_buffer()
        self._n_touched = inject_scan(np.asarray(energy).reshape(-1), self._buf, self._mark,
                                      self._touched, self._n_touched)

    def run_dynamics(self):
        """runAttractorDynamics(): excitation, inhibition, normalisation, cut-off."""
        self._ensure_in_buffer()
        n_t = self._n_touched
        self._n_touched = 0
        if n_t == 0:
            self.n_act = 0
        else:
            self._settle(n_t)
        if self.n_act == 0:             # nothing positive: re-seed at the anchor (class docstring)
            self.reseeds += 1
            self.reset(self.anchor)

    def _settle(self, n_t):
        nx, ny, nt = self.shape
        k = self.k
        buf, mark, touched = self._buf, self._mark, self._touched
        if not k.identity_exc and n_t * int(np.prod(2 * k.exc_radius + 1)) <= self.sparse_max:
            rx, ry, rt = (int(r) for r in k.exc_radius)
            n_t = excite_scatter(buf, mark, touched, n_t, nx, ny, nt, *k.ex, rx, ry, rt,
                                 self._buf2, self._mark2, self._touched2)
            buf, mark, touched = self._buf2, self._mark2, self._touched2
        mx, my, mt = compressed_cost(touched, n_t, nx, ny, nt, self._pos, *self._where, *self._occ)
        if mx * my * mt * (mx + my + mt) <= self.sparse_max:
            self.last_path = "sparse"
            self.n_act = inhibit_normalise_sparse(buf, mark, touched, n_t, nx, ny, nt, *k.inh, self.lam,
                                                  self.cutoff, self.act, self.idx, self._pos,
                                                  *self._where, *self._occ, mx, my, mt, self._kept)
        else:
            self.last_path = "dense"
            self.n_act = self._dense(buf, mark, touched, n_t)

    def _dense(self, buf, mark, touched, n_t):
        if self.dense_method == "separable":
            return self._dense_separable(buf, mark, touched, n_t)
        k = self.k
        b3 = self._dense_b
        gather_dense(buf, mark, touched, n_t, b3.reshape(-1))
        if not k.identity_exc:
            f = _fft().rfftn(b3, overwrite_x=False, workers=1)
            f *= k.fft_exc
            b3[...] = _fft().irfftn(f, s=self.shape, overwrite_x=True, workers=1)
        f = _fft().rfftn(b3, workers=1)
        f *= k.fft_inh
        inh = _fft().irfftn(f, s=self.shape, overwrite_x=True, workers=1)
        n, total = rectify_dense(b3.reshape(-1), inh.reshape(-1), self.lam, self.act, self._touched2)
        return _normalise_cut(self.act, self._touched2, n, total, self.cutoff, self.idx, self._kept)

    def _dense_separable(self, buf, mark, touched, n_t):
        k = self.k
        nx, ny, nt = self.shape
        b3, out, work = self._dense_b, self._dense_out, self._sep_work
        n_ox, n_oy = occupied_axes(touched, n_t, ny, nt, self._flag_x, self._flag_y, self._occ_x, self._occ_y)
        gather_dense(buf, mark, touched, n_t, b3.reshape(-1))
        occ_x, occ_y = self._occ_x, self._occ_y
        if not k.identity_exc:
            f = k.separable("exc")
            separable_convolve(b3, self._all_x, nx, self._all_y, ny, f.fwd_x, f.back_x, f.fwd_y, f.back_y,
                               f.circ_t, work, out)
            b3.reshape(-1)[:] = out
            occ_x, occ_y, n_ox, n_oy = self._all_x, self._all_y, nx, ny
        f = k.separable("inh")
        separable_convolve(b3, occ_x, n_ox, occ_y, n_oy, f.fwd_x, f.back_x, f.fwd_y, f.back_y, f.circ_t,
                           work, out)
        n, total = rectify_subgrid(b3, out, occ_x, n_ox, occ_y, n_oy, self.lam, self.act, self._touched2)
        return _normalise_cut(self.act, self._touched2, n, total, self.cutoff, self.idx, self._kept)

    def step(self, motion=None, energy=None):
        """move (if ``motion`` = (x′, y′, θ′)) → inject (dense ``energy``) → dynamics."""
        if motion is not None:
            self.move(*motion)
        if energy is not None:
            self.inject_dense(energy)
        self.run_dynamics()

    # ----------------------------------------------------------- readouts
    def activity(self) -> np.ndarray:
        return self.act.reshape(self.shape)

    def code_indices(self, percent: float) -> np.ndarray:
        """Binary encoding (section V-A): the t_GCN % most active of the active
        cells (activation > 0), at least one when any cell is active."""
        if self.n_act == 0:
            return np.zeros(0, np.int64)
        k = max(1, int(math.ceil(percent / 100.0 * self.n_act)))
        out = np.empty(k, np.int64)
        top_fraction(self.act, self.idx, self.n_act, k, out)
        return out

    def decode(self, window: int = 8) -> np.ndarray:
        """(x m, y m, θ rad) of the strongest packet, wrapped in the network's frame;
        it becomes the anchor. An empty network (only before its first step, if its
        state was set so) reads the anchor: never NaN."""
        i, j, l = decode_pose(self.act, self.idx, self.n_act, *self.shape, window, self.frac_xy[:, 0],
                              self.frac_xy[:, 1], float(self.frac_theta[0]))
        if i < 0:
            i, j, l = self.anchor
        else:
            self.anchor = (float(i), float(j), float(l))
        return np.array([i * self.cell_size[0], j * self.cell_size[1], l * 2 * np.pi / self.shape[2]])

    def connection_bytes(self) -> int:
        return self.act.nbytes + self.idx.nbytes


__all__ = ["GridCellNetwork", "Kernels", "layer_shifts", "carry", "move_shift", "move_reference", "inject_scan",
           "excite_scatter", "inhibit_normalise_sparse", "rectify_dense", "gather_dense", "compressed_cost",
           "dynamics_reference", "top_fraction", "SeparableFactors", "circulant_eigenbasis", "separable_convolve",
           "occupied_axes", "rectify_subgrid", "separable_reference",
           "separable_work_size",
           "decode_pose", "wrapped_gaussian_table", "excitation_radius"]
