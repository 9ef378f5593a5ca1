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
excited box. The numpy reference :func:`attractor_reference` does the dense
circular convolution with FFTs.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Param, Port, register_group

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
def _conv_axis(src, dst, n0, n1, n2, w, axis, circ):
    """dst = src ⊛ w along ``axis`` of the local (n0, n1, n2) box; zero outside
    the box unless the axis is ``circ`` (whole axis, wraps)."""
    r = w.shape[0] // 2
    for a in range(n0):
        for b in range(n1):
            for c in range(n2):
                acc = 0.0
                for k in range(w.shape[0]):
                    o = k - r
                    if axis == 0:
                        i = a + o
                        if i < 0 or i >= n0:
                            if not circ:
                                continue
                            i %= n0
                        acc += w[k] * src[i, b, c]
                    elif axis == 1:
                        i = b + o
                        if i < 0 or i >= n1:
                            if not circ:
                                continue
                            i %= n1
                        acc += w[k] * src[a, i, c]
                    else:
                        i = c + o
                        if i < 0 or i >= n2:
                            if not circ:
                                continue
                            i %= n2
                        acc += w[k] * src[a, b, i]
                dst[a, b, c] = acc


@njit(nogil=True, cache=True)
def attractor_kernel(P, we, wi, global_inhib, b0, b1, b2):
    """One attractor update of the pose cells ``P`` (Dx, Dy, Dθ) in place:

        E = P ⊛ W_e;  P ← max(E − E ⊛ W_i − φ, 0);  P ← P / Σ P

    (OpenRatSLAM ``excite``, ``inhibit``, ``global_inhibit``, ``normalise``), with
    wrap-around, computed inside the packet's bounding box. ``b0, b1, b2`` are
    work arrays of P's shape. Returns the number of cells in the box."""
    dx, dy, dt = P.shape
    occx = np.zeros(dx, np.bool_)
    occy = np.zeros(dy, np.bool_)
    occt = np.zeros(dt, np.bool_)
    for i in range(dx):
        for j in range(dy):
            for k in range(dt):
                if P[i, j, k] != 0.0:
                    occx[i] = True
                    occy[j] = True
                    occt[k] = True
    halo = we.shape[0] // 2 + wi.shape[0] // 2
    sx, nx, cx = _extent(occx, halo)
    sy, ny, cy = _extent(occy, halo)
    st, nt, ct = _extent(occt, halo)
    if nx == 0:
        return 0
    # gather the box (local coordinates), P outside the packet is zero
    for a in range(nx):
        i = (sx + a) % dx
        for b in range(ny):
            j = (sy + b) % dy
            for c in range(nt):
                b0[a, b, c] = P[i, j, (st + c) % dt]
    # excitation E (separable) → b0
    _conv_axis(b0, b1, nx, ny, nt, we, 0, cx)
    _conv_axis(b1, b2, nx, ny, nt, we, 1, cy)
    _conv_axis(b2, b0, nx, ny, nt, we, 2, ct)
    # inhibition of the excited activity I → b1
    _conv_axis(b0, b2, nx, ny, nt, wi, 0, cx)
    _conv_axis(b2, b1, nx, ny, nt, wi, 1, cy)
    _conv_axis(b1, b2, nx, ny, nt, wi, 2, ct)
    total = 0.0
    for a in range(nx):
        for b in range(ny):
            for c in range(nt):
                v = b0[a, b, c] - b2[a, b, c] - global_inhib
                v = v if v > 0.0 else 0.0
                b0[a, b, c] = v
                total += v
    inv = 1.0 / total if total > 0.0 else 0.0
    # scatter back: the box holds every non-zero cell of P
    for a in range(nx):
        i = (sx + a) % dx
        for b in range(ny):
            j = (sy + b) % dy
            for c in range(nt):
                P[i, j, (st + c) % dt] = b0[a, b, c] * inv
    return nx * ny * nt


@njit(nogil=True, cache=True)
def path_integration_kernel(P, tmp, v_cells, w_cells):
    """Shift each θ layer by (v cos θ_k, v sin θ_k) cells (θ_k = 2πk/Dθ) and the
    θ axis by w cells, with wrap-around; fractional shifts split each cell's
    activity bilinearly over the 2×2 (x, y) and the 2 θ cells it lands between
    (OpenRatSLAM ``path_integration``, whose four weights are these bilinear
    ones for |v| ≤ 1; here any displacement). In place on ``P``; ``tmp`` work."""
    dx, dy, dt = P.shape
    # layers and θ columns holding activity (the packet is a small part of the grid)
    live = np.zeros(dt, np.bool_)
    for i in range(dx):
        for j in range(dy):
            for k in range(dt):
                if P[i, j, k] != 0.0:
                    live[k] = True
    wrap_x = np.empty(dx + 1, np.int64)
    wrap_y = np.empty(dy + 1, np.int64)
    if v_cells != 0.0:
        tmp[...] = 0.0
        for k in range(dt):
            if not live[k]:
                continue
            th = TWO_PI * k / dt
            ddx = v_cells * math.cos(th)
            ddy = v_cells * math.sin(th)
            fx0 = math.floor(ddx)
            fy0 = math.floor(ddy)
            fx = ddx - fx0
            fy = ddy - fy0
            ix = int(fx0) % dx
            iy = int(fy0) % dy
            for i in range(dx + 1):          # wrap tables: no modulo in the inner loop
                wrap_x[i] = (i + ix) % dx
            for j in range(dy + 1):
                wrap_y[j] = (j + iy) % dy
            w00 = (1.0 - fx) * (1.0 - fy)
            w10 = fx * (1.0 - fy)
            w01 = (1.0 - fx) * fy
            w11 = fx * fy
            for i in range(dx):
                i0 = wrap_x[i]
                i1 = wrap_x[i + 1]
                for j in range(dy):
                    a = P[i, j, k]
                    if a == 0.0:
                        continue
                    j0 = wrap_y[j]
                    j1 = wrap_y[j + 1]
                    tmp[i0, j0, k] += w00 * a
                    tmp[i1, j0, k] += w10 * a
                    tmp[i0, j1, k] += w01 * a
                    tmp[i1, j1, k] += w11 * a
        P[...] = tmp
    if w_cells != 0.0:
        f0 = math.floor(w_cells)
        f = w_cells - f0
        s = int(f0) % dt
        tmp[...] = 0.0
        for k in range(dt):
            if not live[k]:
                continue
            k0 = (k + s) % dt
            k1 = (k0 + 1) % dt
            for i in range(dx):
                for j in range(dy):
                    a = P[i, j, k]
                    tmp[i, j, k0] += (1.0 - f) * a
                    tmp[i, j, k1] += f * a
        P[...] = tmp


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
    xs = np.zeros(dx)
    ys = np.zeros(dy)
    ts = np.zeros(dt)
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
    state = ("cells", "vt_pose", "vt_decay", "n_vt", "current_vt", "best")
    main_output = "out"
    outputs_doc = {"out": "pose-cell activity P (x, y, θ), Σ = 1", "pose": "best pose (x̂, ŷ, θ̂) in cells",
                   "energy": "energy injected by the view cells this step", "box": "cells updated this step"}

    def setup(self, inputs):
        p = self.p
        for k in ("e_dim", "i_dim"):
            if p[k] % 2 == 0:
                raise BuildError(f"group '{self.name}' (ratslam.pose_cells): {k} = {p[k]} must be odd")
        dims = (p.dim_xy, p.dim_xy, p.dim_th)
        self.shape = dims
        self._we = gaussian_1d(p.e_dim, p.e_var)
        self._wi = gaussian_1d(p.i_dim, p.i_var)
        self._bufs = [np.zeros(dims, np.float64) for _ in range(3)]
        self.vt_pose = np.zeros((p.max_templates, 3), np.float64)
        self.vt_decay = np.zeros(p.max_templates, np.float64)
        self.n_vt = np.zeros((), np.int64)
        self.current_vt = np.full((), -1, np.int64)
        self.best = np.zeros(3, np.float64)
        return {"out": Port(dims, np.float64, self.outputs_doc["out"]),
                "pose": Port((3,), np.float32, self.outputs_doc["pose"]),
                "energy": Port((1,), np.float32, self.outputs_doc["energy"]),
                "box": Port((1,), np.int64, self.outputs_doc["box"])}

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
        box = attractor_kernel(self.cells, self._we, self._wi, p.global_inhib, b0, b1, b2)
        path_integration_kernel(self.cells, b0, v * p.dt / p.cell_size, w * p.dt * p.dim_th / (2 * math.pi))
        self.best[:] = find_best_kernel(self.cells, p.cells_to_avg)
        return box

    def step(self):
        energy = 0.0
        if self.has_input("template"):
            vt = int(np.asarray(self.x("template")).reshape(-1)[0])
            rel = float(np.asarray(self.x("rel_rad")).reshape(-1)[0]) if self.has_input("rel_rad") else 0.0
            if vt >= 0:
                energy = self.on_view_template(vt, rel)
        odo = np.asarray(self.x("odometry"), np.float64).reshape(-1)
        box = self.on_odo(float(odo[0]), float(odo[1]))
        self.out["pose"][:] = self.best
        self.out["energy"][0] = energy
        self.out["box"][0] = box

    @classmethod
    def example_inputs(cls, params, rng):
        return {"odometry": [np.array([0.3, 0.05], np.float32)], "template": [np.array([0], np.int64)]}

    @classmethod
    def example_size(cls):
        return None


__all__ = ["PoseCells", "attractor_kernel", "attractor_reference", "path_integration_kernel",
           "path_integration_reference", "find_best_kernel", "find_best_reference", "gaussian_1d", "gaussian_3d"]
