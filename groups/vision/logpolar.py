"""Log-polar local views around focus points (LPMP's landmarks) and the rhotheta
descriptor of the context paper.

Geometry: around a point (x0, y0), the ring r_small ≤ r < r_big is cut into Y
rings of equal log-radius ratio and X angular sectors:

    r_i = r_small · (r_big / r_small)^{i / Y},  i = 0 … Y,     θ_j = 2π j / X,  j = 0 … X

cell (i, j) averages the image over r_i ≤ r < r_{i+1}, θ_j ≤ θ < θ_{j+1}, with θ
counter-clockwise as seen on the screen (x right, y down: a sample at angle θ
sits at (x0 + r cos θ, y0 − r sin θ)). A view is an array (Y, X): rows = log
radius from the inside out, columns = angle; rotating the patch by 2π k/X
counter-clockwise rolls the view by k columns, and scaling it by the ring ratio
shifts it by one row (the invariances the papers use log-polar for).

Each cell is the area-weighted mean of bilinear samples spaced ``sample_step``
pixels apart in r and in arc length (at least one per cell), i.e. the image
averaged over the cell; the samples and their bilinear weights are folded once,
at build time, into a table of (pixel offset, weight) taps per cell, so a view
costs one gather per tap (~14 600 taps for 32×32 cells of radius 40; binning
each sample to its nearest pixel cuts a third of them, but triples the error
of the rotation ↔ θ-shift correspondence). Focus points are taken at their
nearest pixel.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import BuildError, Constraint, Group, Input, Output, Param, Port, register_group

# ----------------------------------------------------------------------------- sampling table


def log_polar_taps(r_small: float, r_big: float, n_theta: int, n_rho: int, step: float = 1.0):
    """The sampling table of a log-polar view, ring by ring.

    Returns ``(ring_ptr, dy, dx, weight)``: rows ``ring_ptr[i]:ring_ptr[i+1]`` of the
    (T, X) arrays are the taps of ring i, column j belonging to sector j; each tap
    is an integer pixel offset (dy, dx) from the centre and a weight, the weights
    of a cell summing to 1 (cells with fewer taps than their ring's widest are
    padded with zero-weight taps at offset (0, 0)). Keeping the sectors of a ring
    side by side lets the kernel accumulate the X cells of a ring in parallel."""
    q = (r_big / r_small) ** (1.0 / n_rho)
    dth = 2.0 * math.pi / n_theta
    ring_ptr = [0]
    dys: list[np.ndarray] = []
    dxs: list[np.ndarray] = []
    ws: list[np.ndarray] = []
    for i in range(n_rho):
        r0 = r_small * q ** i
        r1 = r0 * q
        nr = max(1, math.ceil((r1 - r0) / step))
        rs = r0 + (np.arange(nr) + 0.5) / nr * (r1 - r0)
        nt = max(1, math.ceil(0.5 * (r0 + r1) * dth / step))
        cells = []
        for j in range(n_theta):
            th = (j + (np.arange(nt) + 0.5) / nt) * dth
            rr, tt = np.meshgrid(rs, th, indexing="ij")
            sx = (rr * np.cos(tt)).ravel()
            sy = (-rr * np.sin(tt)).ravel()
            sw = rr.ravel() / rr.sum()             # polar area element r dr dθ
            fx = np.floor(sx)
            fy = np.floor(sy)
            ax = sx - fx
            ay = sy - fy
            ox = np.concatenate([fx, fx + 1, fx, fx + 1]).astype(np.int64)
            oy = np.concatenate([fy, fy, fy + 1, fy + 1]).astype(np.int64)
            ow = np.concatenate([sw * (1 - ax) * (1 - ay), sw * ax * (1 - ay),
                                 sw * (1 - ax) * ay, sw * ax * ay])
            # merge the taps that hit the same pixel
            key = (oy + 4096) * 8192 + (ox + 4096)
            uk, inv = np.unique(key, return_inverse=True)
            acc = np.zeros(uk.size)
            np.add.at(acc, inv, ow)
            keep = acc > 1e-12
            cells.append((uk[keep] // 8192 - 4096, uk[keep] % 8192 - 4096, acc[keep] / acc[keep].sum()))
        k = max(c[0].size for c in cells)
        dy = np.zeros((k, n_theta), np.int64)
        dx = np.zeros((k, n_theta), np.int64)
        wt = np.zeros((k, n_theta))
        for j, (cy, cx, cw) in enumerate(cells):
            dy[:cy.size, j] = cy
            dx[:cy.size, j] = cx
            wt[:cy.size, j] = cw
        dys.append(dy)
        dxs.append(dx)
        ws.append(wt)
        ring_ptr.append(ring_ptr[-1] + k)
    return (np.asarray(ring_ptr, np.int64), np.concatenate(dys), np.concatenate(dxs),
            np.concatenate(ws).astype(np.float32))


NORMALISATIONS = ("minmax", "max", "l2", "none")

# ----------------------------------------------------------------------------- kernels (numba)


@njit(nogil=True, cache=True, error_model="numpy")
def _normalise(v, mode):
    """mode 0 minmax → [0, 1]; 1 divide by the max; 2 unit L2 norm; 3 none. A
    constant (or all-zero) vector becomes all zeros (for minmax: constant to a
    relative 1e-6)."""
    n = v.size
    if mode == 3:
        return
    if mode == 0:
        lo = v[0]
        hi = v[0]
        for k in range(n):
            lo = min(lo, v[k])
            hi = max(hi, v[k])
        d = hi - lo
        # a view flat to float rounding is constant: stretching it would only
        # amplify the rounding noise
        flat = d <= np.float32(1e-6) * max(abs(hi), abs(lo))
        for k in range(n):
            v[k] = np.float32(0.0) if flat else (v[k] - lo) / d
    elif mode == 1:
        hi = v[0]
        for k in range(n):
            hi = max(hi, v[k])
        for k in range(n):
            v[k] = v[k] / hi if hi > 0 else np.float32(0.0)
    else:
        s = 0.0
        for k in range(n):
            s += v[k] * v[k]
        s = math.sqrt(s)
        for k in range(n):
            v[k] = v[k] / s if s > 0 else np.float32(0.0)


@njit(nogil=True, cache=True, error_model="numpy")
def log_polar_kernel(img, points, ring_ptr, off, weight, reach, wrap, mode, patch, acc, out):
    """out[p] = normalised log-polar view of ``img`` around ``points[p]`` = (x, y).

    The (2·reach + 1)² window around the point is first copied into ``patch``
    (rows clamped to the image, columns clamped or wrapped around the panorama),
    so that the taps — ``off`` = (dy + reach)·(2·reach + 1) + dx + reach — gather
    from a compact block in L1; the X cells of a ring accumulate side by side in
    ``acc`` (X,). ``out``: (P, Y·X) float32; a point with a negative coordinate
    gives zeros."""
    h, w = img.shape
    side = 2 * reach + 1
    flat = patch.ravel()
    n_rho = ring_ptr.size - 1
    n_theta = off.shape[1]
    n_cells = n_rho * n_theta
    for p in range(points.shape[0]):
        v = out[p]
        px = points[p, 0]
        py = points[p, 1]
        if px < 0 or py < 0:
            for c in range(n_cells):
                v[c] = 0.0
            continue
        x0 = int(math.floor(px + 0.5))
        y0 = int(math.floor(py + 0.5))
        if wrap:
            x0 %= w
        x0 = min(max(x0, 0), w - 1)
        y0 = min(max(y0, 0), h - 1)
        xa = x0 - reach
        inside_x = xa >= 0 and x0 + reach < w
        for a in range(side):
            src = img[min(max(y0 - reach + a, 0), h - 1)]
            dst = patch[a]
            if inside_x:
                seg = src[xa:xa + side]
                for b in range(side):
                    dst[b] = seg[b]
            else:
                for b in range(side):
                    xx = xa + b
                    if wrap:
                        xx %= w
                    else:
                        xx = min(max(xx, 0), w - 1)
                    dst[b] = src[xx]
        for i in range(n_rho):
            for j in range(n_theta):
                acc[j] = 0.0
            for k in range(ring_ptr[i], ring_ptr[i + 1]):
                for j in range(n_theta):
                    acc[j] += weight[k, j] * flat[off[k, j]]
            for j in range(n_theta):
                v[i * n_theta + j] = acc[j]
        _normalise(v, mode)


# ----------------------------------------------------------------------------- numpy reference


def log_polar_reference(img, points, r_small, r_big, n_theta, n_rho, step, wrap, normalise):
    """Views by explicit bilinear sampling at every sub-sample (no tap table),
    float64: (P, n_rho, n_theta)."""
    h, w = img.shape
    q = (r_big / r_small) ** (1.0 / n_rho)
    dth = 2.0 * math.pi / n_theta
    out = np.zeros((len(points), n_rho, n_theta))
    im = img.astype(np.float64)

    def pix(yy, xx):
        yy = np.clip(yy, 0, h - 1)
        xx = np.mod(xx, w) if wrap else np.clip(xx, 0, w - 1)
        return im[yy, xx]

    for p, (px, py) in enumerate(points):
        if px < 0 or py < 0:
            continue
        x0 = int(math.floor(px + 0.5)) % w if wrap else min(max(int(math.floor(px + 0.5)), 0), w - 1)
        y0 = min(max(int(math.floor(py + 0.5)), 0), h - 1)
        for i in range(n_rho):
            r0 = r_small * q ** i
            r1 = r0 * q
            nr = max(1, math.ceil((r1 - r0) / step))
            nt = max(1, math.ceil(0.5 * (r0 + r1) * dth / step))
            rs = r0 + (np.arange(nr) + 0.5) / nr * (r1 - r0)
            for j in range(n_theta):
                th = (j + (np.arange(nt) + 0.5) / nt) * dth
                rr, tt = np.meshgrid(rs, th, indexing="ij")
                sx = x0 + rr * np.cos(tt)
                sy = y0 - rr * np.sin(tt)
                fx = np.floor(sx).astype(int)
                fy = np.floor(sy).astype(int)
                ax = sx - fx
                ay = sy - fy
                val = ((1 - ax) * (1 - ay) * pix(fy, fx) + ax * (1 - ay) * pix(fy, fx + 1)
                       + (1 - ax) * ay * pix(fy + 1, fx) + ax * ay * pix(fy + 1, fx + 1))
                out[p, i, j] = np.sum(val * rr) / np.sum(rr)
        v = out[p].ravel()
        if normalise == "minmax":
            d = v.max() - v.min()
            flat = d <= 1e-6 * max(abs(v.max()), abs(v.min()))
            v = np.zeros_like(v) if flat else (v - v.min()) / d
        elif normalise == "max":
            v = v / v.max() if v.max() > 0 else np.zeros_like(v)
        elif normalise == "l2":
            n = np.linalg.norm(v)
            v = v / n if n > 0 else np.zeros_like(v)
        out[p] = v.reshape(n_rho, n_theta)
    return out


# ----------------------------------------------------------------------------- groups


def _size_param(default):
    return Param(default, list, item=int, length=2, low=1,
                 doc="[X, Y]: number of angular sectors X (view columns) and of rings Y (rows)")


class _LogPolarBase(Group):
    roles = {
        "image": Input(required=True, ndim=2, dtype="float",
                       doc="image the views are taken from (H, W): the gradient magnitude in LPMP"),
        "points": Input(required=True, ndim=(1, 2), dtype="number",
                        doc="focus point (x, y) as (2,), or a batch (N, 2); negative = no point"),
    }
    constraints = (Constraint(("r_small", "radius"), lambda p: p.r_small < p.radius,
                              "r_small={r_small} must be smaller than radius={radius}"),)
    flat = False

    def setup(self, inputs):
        p = self.p
        h, w = inputs["image"][0].shape
        pshape = inputs["points"][0].shape
        if pshape is None or not (tuple(pshape) == (2,) or (len(pshape) == 2 and pshape[1] == 2)):
            raise BuildError(f"group '{self.name}': input 'points' from '{inputs['points'][0].source}' "
                             f"has shape {pshape}, expected (2,) for one point or (N, 2) for a batch")
        n_theta, n_rho = p.size
        self._single = tuple(pshape) == (2,)
        n = 1 if self._single else int(pshape[0])
        self._taps = log_polar_taps(p.r_small, p.radius, n_theta, n_rho, p.sample_step)
        self._reach = int(max(np.abs(self._taps[1]).max(), np.abs(self._taps[2]).max()))
        side = 2 * self._reach + 1
        self._off = (self._taps[1] + self._reach) * side + (self._taps[2] + self._reach)
        self._patch = np.zeros((side, side), np.float32)
        self._acc = np.zeros(n_theta, np.float32)
        self._mode = NORMALISATIONS.index(p.normalise)
        self._wrap = bool(p.wrap)
        self._buf = np.zeros((n, n_rho * n_theta), np.float32)
        self._pts = np.zeros((n, 2), np.float32)
        view = (n_rho * n_theta,) if self.flat else (n_rho, n_theta)
        shape = view if self._single else (n, *view)
        self.shape = shape
        return {"out": Port(shape, np.float32)}

    def step(self):
        img = self.x("image")
        if img.dtype != np.float32 or not img.flags.c_contiguous:
            img = np.ascontiguousarray(img, dtype=np.float32)
        self._pts[...] = np.asarray(self.x("points"), np.float32).reshape(self._pts.shape)
        ring_ptr, _, _, wt = self._taps
        log_polar_kernel(img, self._pts, ring_ptr, self._off, wt, self._reach, self._wrap,
                         self._mode, self._patch, self._acc, self._buf)
        self.out["out"].reshape(self._buf.shape)[...] = self._buf

    @classmethod
    def example_inputs(cls, params, rng):
        h, w = 160, 320
        return {"image": [rng.random((h, w), dtype=np.float32)],
                "points": [np.array([[40.0, 80.0], [300.0, 70.0], [-1.0, -1.0]], np.float32)]}

    @classmethod
    def example_size(cls):
        return None


_COMMON = {
    "sample_step": Param(1.0, float, low=0, open_low=True, unit="px",
                         doc="spacing of the samples averaged into each cell"),
    "normalise": Param("minmax", str, choices=NORMALISATIONS,
                       doc="per view: minmax → [0, 1], max → divide by the max, l2 → unit norm, none"),
}


@register_group("vision.log_polar_views")
class LogPolarViews(_LogPolarBase):
    """Log-polar local views around the focus points (LPMP landmarks).

        I_ij = ⟨ image(x0 + r cos θ, y0 − r sin θ) ⟩ over r_i ≤ r < r_{i+1}, θ_j ≤ θ < θ_{j+1}
        r_i = r_small (R / r_small)^{i/Y},   θ_j = 2π j / X,   then normalised per view

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.1 (a log-polar transform
    of a small circular image centred on each focus point, robust to small
    rotations and scale changes; the X_l × Y_l view feeds Pr, L_k) and Tab. 1
    (X_l × Y_l = 32×32, radius 40 px for the 1500×240 panoramas; 16×16, 20 px for
    750×120). The paper does not give the inner radius; ``r_small`` defaults to
    Tab. II's ratio r_small/r_big = 10/64 of the radius. The default ``minmax``
    normalisation puts the view in [0, 1], the range of 1 − mean|w − I| in L_k.

    Input ``points``: one point (2,) → one view (Y, X) (inner time scale), or a
    batch (N, 2) → (N, Y, X). See the module docstring for the geometry.

    Params: ``radius`` R = r_big [px]; ``r_small`` [px]; ``size`` [X, Y];
    ``sample_step`` [px]; ``normalise``; ``wrap`` (columns wrap around).
    """

    params = {
        "radius": Param(40.0, float, low=0, open_low=True, unit="px",
                        doc="outer radius r_big of the view (Tab. 1 'Radius')"),
        "r_small": Param(6.25, float, low=0, open_low=True, unit="px", doc="inner radius r_small"),
        "size": _size_param([32, 32]),
        "wrap": Param(True, bool, doc="the image is a 360° panorama: columns wrap around"),
        **_COMMON,
    }
    outputs = {"out": Output("log-polar view I_ij (Y, X), or one per point (N, Y, X): rows = rings, "
                             "columns = angle", np.float32)}


@register_group("vision.rhotheta")
class RhoTheta(_LogPolarBase):
    """The *rhotheta* local descriptor of the context-based model: the log-polar
    view between two disks of radius r_small and r_big around each point of
    interest, as one vector of N_ρθ values.

        d^l = vec(I_ij),  I_ij as in vision.log_polar_views,  N_ρθ = X·Y

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.1 and Tab. II
    (r_small = 10 px, r_big = 64 px, N_ρθ = 54, on 440×240 fisheye views, not
    panoramas). The paper gives N_ρθ only: we split 54 as X = 18 sectors × Y = 3
    rings, the split closest to square cells (conformal log-polar wants
    X/Y ≈ 2π/ln(r_big/r_small) ≈ 3.4). Output: (N_ρθ,) for one point, (N, N_ρθ)
    for a batch, ordered ring by ring (index = i·X + j).

    Params: ``radius`` = r_big [px]; ``r_small`` [px]; ``size`` [X, Y];
    ``sample_step`` [px]; ``normalise``; ``wrap``.
    """

    flat = True
    params = {
        "radius": Param(64.0, float, low=0, open_low=True, unit="px", doc="outer radius r_big (Tab. II)"),
        "r_small": Param(10.0, float, low=0, open_low=True, unit="px", doc="inner radius r_small (Tab. II)"),
        "size": _size_param([18, 3]),
        "wrap": Param(False, bool, doc="columns wrap around (a 360° panorama); Tab. II uses camera views"),
        **_COMMON,
    }
    outputs = {"out": Output("rhotheta descriptor d^l (N_ρθ,), or one per point (N, N_ρθ), ring by ring "
                             "(index i·X + j)", np.float32)}
