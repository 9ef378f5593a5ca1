"""Image gradient: the Deriche recursive gradient of the LPMP front end, and a
Sobel fallback. Both give the two derivative images, the magnitude and the
orientation.

Conventions shared by both groups: image coordinates (x = column, to the right;
y = row, downwards); ``gx`` = ∂I/∂x, ``gy`` = ∂I/∂y (positive downwards);
``magnitude`` = √(gx² + gy²); ``orientation`` = atan2(gy, gx) in (−π, π]. With
``wrap`` (a 360° panorama) the columns wrap around: the gradient of a panorama
rolled by k columns is the rolled gradient. Rows never wrap (the top and bottom
of the image are extended by their edge value).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import Group, Input, Output, Param, Port, register_group

# ----------------------------------------------------------------------------- coefficients


def deriche_coefficients(alpha: float):
    """Recursive coefficients of Deriche's smoothing f and derivative h (eq. 8 of
    ``../shared/papers/002_6d8cf0c345f63bc2.txt``):

        h(n) = −c·n·e^{−α|n|},   c = (1 − e^{−α})² / e^{−α}
        f(n) = b·(α|n| + 1)·e^{−α|n|},   b = (1 − e^{−α})² / (1 + 2α e^{−α} − e^{−2α})

    (the paper prints h(x) = c·x·e^{α|x|}; the sign of the exponent is a typo and
    the minus sign orients h so that an increasing intensity gives a positive
    derivative). b makes Σ f = 1; c makes the response to a unit step peak at 1.

    Each filter is split into a causal part y⁺[n] = a0 x[n] + a1 x[n−1] + d1 y⁺[n−1]
    + d2 y⁺[n−2] and an anti-causal part y⁻[n] = b0 x[n+1] + b1 x[n+2] + d1 y⁻[n+1]
    + d2 y⁻[n+2], output y⁺ + y⁻, with the double pole q = e^{−α}: d1 = 2q, d2 = −q².

    Returns ``(smooth, deriv, d1, d2)`` with ``smooth``/``deriv`` = (a0, a1, b0, b1).
    """
    q = math.exp(-alpha)
    b = (1.0 - q) ** 2 / (1.0 + 2.0 * alpha * q - q * q)
    smooth = (b, b * q * (alpha - 1.0), b * q * (alpha + 1.0), -b * q * q)
    cq = (1.0 - q) ** 2          # c·q
    deriv = (0.0, -cq, cq, 0.0)
    return smooth, deriv, 2.0 * q, -q * q


def deriche_support(alpha: float, tol: float = 1e-9) -> int:
    """Length P after which the impulse responses (≤ (α n + 1)·n·e^{−α n}) have
    decayed below ``tol``: the warm-up of the recursive passes on a wrapped axis
    and the half-width of the FIR reference."""
    q = math.exp(-alpha)
    n = 1
    while (alpha * n + 1.0) * (n + 1.0) * q ** n > tol:
        n += 1
    return n


def deriche_fir(alpha: float, radius: int):
    """The closed-form kernels h and f of eq. (8) on n = −radius…radius (numpy
    reference of the recursive filter)."""
    q = math.exp(-alpha)
    n = np.arange(-radius, radius + 1, dtype=np.float64)
    c = (1.0 - q) ** 2 / q
    b = (1.0 - q) ** 2 / (1.0 + 2.0 * alpha * q - q * q)
    h = -c * n * np.exp(-alpha * np.abs(n))
    f = b * (alpha * np.abs(n) + 1.0) * np.exp(-alpha * np.abs(n))
    return h, f


# ----------------------------------------------------------------------------- numba kernels
#
# How the recursions are organised (measured on the 2-core EPYC of the project):
# both halves of f and h share the double pole q, so along one axis the causal
# state w⁺[n] = x[n] + d1 w⁺[n−1] + d2 w⁺[n−2] and the anti-causal state
# w⁻[n] = x[n] + d1 w⁻[n+1] + d2 w⁻[n+2] give both filters as short FIR
# combinations: f = a0 w⁺[n] + a1 w⁺[n−1] + b0 w⁻[n+1] + b1 w⁻[n+2] and
# h = −(1−q)² w⁺[n−1] + (1−q)² w⁻[n+1]. Hence gx = f_y(h_x I), gy = h_y(f_x I)
# take 2 horizontal + 4 vertical recursions instead of 8. Horizontal recursions
# run as 4 interleaved scalar chains (2 rows × 2 directions); vertical ones are
# vectorised across the row with 3 rolling state rows. Inner loops read shifted
# 1-D slices, never ``a[k + 1]``/``a[k + 2]`` of one array: LLVM then proves
# the accesses independent and vectorises (9× faster).


@njit(nogil=True, cache=True, error_model="numpy")
def _pad_row(img, r, pad, wrap, p):
    """p = row r of img with ``pad`` samples each side (wrapped or edge-replicated)."""
    w = img.shape[1]
    src = img[r]
    dst = p[pad:pad + w]
    for j in range(w):
        dst[j] = src[j]
    for k in range(pad):
        p[k] = src[(k - pad) % w] if wrap else src[0]
        p[pad + w + k] = src[k % w] if wrap else src[w - 1]


@njit(nogil=True, cache=True, error_model="numpy")
def _combine_row(f, b, pad, w, sa0, sa1, sb0, sb1, da1, db0, ur, vr):
    fn = f[pad + 2:pad + 2 + w]
    fm = f[pad + 1:pad + 1 + w]
    bp = b[pad + 1:pad + 1 + w]
    bq = b[pad + 2:pad + 2 + w]
    for n in range(w):
        ur[n] = sa0 * fn[n] + sa1 * fm[n] + sb0 * bp[n] + sb1 * bq[n]
    for n in range(w):
        vr[n] = da1 * fm[n] + db0 * bp[n]


@njit(nogil=True, cache=True, error_model="numpy")
def _horizontal_pass(img, d1, d2, smooth, deriv, wrap, pad, u, v, p0, p1, f0, f1, b0, b1):
    """u = f_x ∗ img and v = h_x ∗ img (rows), through the shared pole states.

    Row buffers (length W + 2·pad + 2): p* padded rows, f*[t + 2] the causal state
    at padded index t (f*[0], f*[1]: the steady state before the row), b*[t] the
    anti-causal state (b*[L], b*[L + 1]: the steady state after it). A clamped row
    starts exactly at the steady state of its edge value (pad = 0); a wrapped one
    warms up over ``pad`` samples taken modulo W."""
    h, w = img.shape
    fd1 = np.float32(d1)
    fd2 = np.float32(d2)
    fg = np.float32(1.0 / (1.0 - d1 - d2))
    sa0 = np.float32(smooth[0])
    sa1 = np.float32(smooth[1])
    sb0 = np.float32(smooth[2])
    sb1 = np.float32(smooth[3])
    da1 = np.float32(deriv[1])
    db0 = np.float32(deriv[2])
    n_pad = w + 2 * pad
    for r0 in range(0, h, 2):
        r1 = min(r0 + 1, h - 1)
        _pad_row(img, r0, pad, wrap, p0)
        _pad_row(img, r1, pad, wrap, p1)
        x1 = p0[0] * fg
        x2 = x1
        y1 = p1[0] * fg
        y2 = y1
        z1 = p0[n_pad - 1] * fg
        z2 = z1
        t1 = p1[n_pad - 1] * fg
        t2 = t1
        f0[0] = x2
        f0[1] = x1
        f1[0] = y2
        f1[1] = y1
        b0[n_pad + 1] = z2
        b0[n_pad] = z1
        b1[n_pad + 1] = t2
        b1[n_pad] = t1
        for t in range(n_pad):
            k = n_pad - 1 - t
            # four independent chains keep the FP units busy (one chain is latency-bound)
            e0 = (p0[t] + fd2 * x2) + fd1 * x1
            e1 = (p1[t] + fd2 * y2) + fd1 * y1
            e2 = (p0[k] + fd2 * z2) + fd1 * z1
            e3 = (p1[k] + fd2 * t2) + fd1 * t1
            x2 = x1
            x1 = e0
            y2 = y1
            y1 = e1
            z2 = z1
            z1 = e2
            t2 = t1
            t1 = e3
            f0[t + 2] = e0
            f1[t + 2] = e1
            b0[k] = e2
            b1[k] = e3
        _combine_row(f0, b0, pad, w, sa0, sa1, sb0, sb1, da1, db0, u[r0], v[r0])
        if r1 != r0:
            _combine_row(f1, b1, pad, w, sa0, sa1, sb0, sb1, da1, db0, u[r1], v[r1])


@njit(nogil=True, cache=True, error_model="numpy")
def _vertical_pass(u, rb, d1, d2, c0, c1, e0, e1, out, finish, gx, mag, ori, with_orientation):
    """out = (c0 + c1 z⁻¹)/D(z⁻¹) u + (e0 z + e1 z²)/D(z) u along the rows,
    D(z) = 1 − d1 z − d2 z², edges at the steady state; ``rb``: (3, W) rolling
    state rows. The anti-causal half runs first, bottom-up, writing ``out``; the
    causal half then adds to it top-down. With ``finish`` (``out`` is gy and
    ``gx`` is final), each finished row also gives its magnitude (and
    orientation) while it is still in L1."""
    h, w = u.shape
    fd1 = np.float32(d1)
    fd2 = np.float32(d2)
    fg = np.float32(1.0 / (1.0 - d1 - d2))
    fc0 = np.float32(c0)
    fc1 = np.float32(c1)
    fe0 = np.float32(e0)
    fe1 = np.float32(e1)
    ul = u[h - 1]
    s1 = rb[0]
    s2 = rb[1]
    s0 = rb[2]
    for j in range(w):
        s1[j] = ul[j] * fg
    for j in range(w):
        s2[j] = ul[j] * fg
    for i in range(h - 1, -1, -1):      # s[i] = u[i] + d1 s[i+1] + d2 s[i+2]
        o = out[i]
        for j in range(w):
            o[j] = fe0 * s1[j] + fe1 * s2[j]
        ui = u[i]
        for j in range(w):
            s0[j] = ui[j] + fd1 * s1[j] + fd2 * s2[j]
        tmp = s2
        s2 = s1
        s1 = s0
        s0 = tmp
    u0 = u[0]
    s1 = rb[0]
    s2 = rb[1]
    s0 = rb[2]
    for j in range(w):
        s1[j] = u0[j] * fg
    for j in range(w):
        s2[j] = u0[j] * fg
    for i in range(h):                  # s[i] = u[i] + d1 s[i−1] + d2 s[i−2]
        ui = u[i]
        for j in range(w):
            s0[j] = ui[j] + fd1 * s1[j] + fd2 * s2[j]
        o = out[i]
        for j in range(w):
            o[j] += fc0 * s0[j] + fc1 * s1[j]
        if finish:
            a = gx[i]
            m = mag[i]
            for j in range(w):
                m[j] = np.sqrt(a[j] * a[j] + o[j] * o[j])
            if with_orientation:
                t = ori[i]
                for j in range(w):
                    t[j] = _atan2(o[j], a[j])
        tmp = s2
        s2 = s1
        s1 = s0
        s0 = tmp


@njit(nogil=True, cache=True, inline="always", error_model="numpy")
def _atan2(y, x):
    """atan2(y, x) in (−π, π]: octant reduction to a = min/max ∈ [0, 1], then an
    odd degree-15 minimax polynomial of atan (max error 3.7e-8 rad, below float32
    resolution), by Estrin's scheme for a short dependency chain; selects, no
    branches on the data. libm's atan2 is a scalar call and numpy's float32
    arctan2 takes ~15 ms on a 1500×240 panorama; this form vectorises."""
    ax = np.abs(x)
    ay = np.abs(y)
    swap = ay > ax
    mx = ay if swap else ax
    mn = ax if swap else ay
    a = mn / (mx + np.float32(1e-30))
    s = a * a
    s2 = s * s
    s4 = s2 * s2
    p01 = np.float32(9.9999933558e-01) + np.float32(-3.3329860779e-01) * s
    p23 = np.float32(1.9946565568e-01) + np.float32(-1.3908629062e-01) * s
    p45 = np.float32(9.6421959381e-02) + np.float32(-5.5912306176e-02) * s
    p67 = np.float32(2.1862942626e-02) + np.float32(-4.0545627556e-03) * s
    r = ((p01 + s2 * p23) + s4 * (p45 + s2 * p67)) * a
    r = np.float32(1.5707963267948966) - r if swap else r
    r = np.float32(3.141592653589793) - r if x < 0 else r
    return -r if y < 0 else r


@njit(nogil=True, cache=True, error_model="numpy")
def _magnitude_orientation(gx, gy, mag, ori, with_orientation):
    h, w = gx.shape
    for i in range(h):
        a = gx[i]
        b = gy[i]
        m = mag[i]
        for j in range(w):
            m[j] = np.sqrt(a[j] * a[j] + b[j] * b[j])
        if with_orientation:
            o = ori[i]
            for j in range(w):
                o[j] = _atan2(b[j], a[j])


@njit(nogil=True, cache=True, error_model="numpy")
def deriche_gradient_kernel(img, smooth, deriv, d1, d2, wrap, pad, gx, gy, mag, ori,
                            u, rows, rolling, with_orientation):
    """gx = f_y ∗ h_x ∗ I and gy = h_y ∗ f_x ∗ I by Deriche's recursions, then
    magnitude and orientation.

    ``smooth``/``deriv`` = (a0, a1, b0, b1) from :func:`deriche_coefficients`;
    ``pad`` the warm-up of a wrapped row (0 when not wrapped). Scratch (float32):
    ``u`` (H, W); ``rows`` (6, W + 2·pad + 2); ``rolling`` (3, W). h_x ∗ I is
    parked in ``gy`` until gx is made from it (one image-sized scratch less: the
    front end's buffers then fit the L3 cache better)."""
    _horizontal_pass(img, d1, d2, smooth, deriv, wrap, pad, u, gy,
                     rows[0], rows[1], rows[2], rows[3], rows[4], rows[5])
    _vertical_pass(gy, rolling, d1, d2, smooth[0], smooth[1], smooth[2], smooth[3], gx,
                   False, gx, mag, ori, False)
    _vertical_pass(u, rolling, d1, d2, deriv[0], deriv[1], deriv[2], deriv[3], gy,
                   True, gx, mag, ori, with_orientation)


@njit(nogil=True, cache=True, error_model="numpy")
def sobel_gradient_kernel(img, wrap, gx, gy, mag, ori, s, d, with_orientation):
    """3×3 Sobel derivatives scaled by 1/8 (a unit ramp gives a derivative of 1),
    edge rows replicated, edge columns wrapped or replicated. Separable: per row,
    s = up + 2·mid + down and d = down − up (``s``, ``d``: (W + 2,) scratch with one
    halo column each side), then gx = (s[j+1] − s[j−1])/8, gy = (d[j−1] + 2d[j] + d[j+1])/8."""
    h, w = img.shape
    two = np.float32(2.0)
    eighth = np.float32(0.125)
    for i in range(h):
        up = img[max(i - 1, 0)]
        mid = img[i]
        dn = img[min(i + 1, h - 1)]
        sc = s[1:w + 1]
        dc = d[1:w + 1]
        for j in range(w):
            sc[j] = up[j] + two * mid[j] + dn[j]
        for j in range(w):
            dc[j] = dn[j] - up[j]
        s[0] = s[w] if wrap else s[1]
        s[w + 1] = s[1] if wrap else s[w]
        d[0] = d[w] if wrap else d[1]
        d[w + 1] = d[1] if wrap else d[w]
        sl = s[0:w]
        sr = s[2:w + 2]
        dl = d[0:w]
        dr = d[2:w + 2]
        ox = gx[i]
        oy = gy[i]
        for j in range(w):
            ox[j] = eighth * (sr[j] - sl[j])
        for j in range(w):
            oy[j] = eighth * (dl[j] + two * dc[j] + dr[j])
    _magnitude_orientation(gx, gy, mag, ori, with_orientation)


# ----------------------------------------------------------------------------- numpy references


def _convolve_axis(img: np.ndarray, kernel: np.ndarray, axis: int, wrap: bool) -> np.ndarray:
    """Direct convolution out[n] = Σ_k kernel[k] · img[n − (k − r)] along ``axis``."""
    r = (kernel.size - 1) // 2
    pad = [(0, 0), (0, 0)]
    pad[axis] = (r, r)
    x = np.pad(img.astype(np.float64), pad, mode="wrap" if wrap else "edge")
    n = img.shape[axis]
    out = np.zeros(img.shape, np.float64)
    for k in range(kernel.size):
        off = 2 * r - k                 # x[n − (k − r)] sits at padded index n + 2r − k
        sl = [slice(None), slice(None)]
        sl[axis] = slice(off, off + n)
        out += kernel[k] * x[tuple(sl)]
    return out


def deriche_gradient_reference(img: np.ndarray, alpha: float, wrap: bool):
    """(gx, gy, magnitude, orientation) by direct convolution with the closed-form
    kernels of eq. (8), truncated where they fall below 1e-9."""
    radius = deriche_support(alpha)
    h, f = deriche_fir(alpha, radius)
    gx = _convolve_axis(_convolve_axis(img, f, 0, False), h, 1, wrap)
    gy = _convolve_axis(_convolve_axis(img, f, 1, wrap), h, 0, False)
    return gx, gy, np.hypot(gx, gy), np.arctan2(gy, gx)


def sobel_gradient_reference(img: np.ndarray, wrap: bool):
    """(gx, gy, magnitude, orientation) of the 1/8-scaled Sobel operator."""
    d = np.array([1.0, 0.0, -1.0])  # convolution flips it: out[n] = x[n+1] − x[n−1]
    s = np.array([1.0, 2.0, 1.0])
    gx = _convolve_axis(_convolve_axis(img, s, 0, False), d, 1, wrap) / 8.0
    gy = _convolve_axis(_convolve_axis(img, s, 1, wrap), d, 0, False) / 8.0
    return gx, gy, np.hypot(gx, gy), np.arctan2(gy, gx)


# ----------------------------------------------------------------------------- groups

_IMAGE = Input(required=True, ndim=2, dtype="float",
               doc="grey image (H, W) float32 in [0, 1] (a panorama or a camera frame)")
_WRAP = Param(True, bool, doc="the image is a 360° panorama: columns wrap around "
                              "(set false for a camera image)")
_WITH_ORIENTATION = Param(True, bool, doc="compute the orientation output (one atan2 per "
                                          "pixel; the LPMP front end only needs the magnitude)")


class _GradientGroup(Group):
    roles = {"image": _IMAGE}
    outputs = {
        "magnitude": Output("gradient magnitude |∇I| = √(gx² + gy²)", np.float32),
        "orientation": Output("θ = atan2(gy, gx) in (−π, π] [rad], y downwards (not written with "
                              "`orientation: false`)", np.float32),
        "gx": Output("∂I/∂x", np.float32),
        "gy": Output("∂I/∂y (rows, downwards)", np.float32),
    }
    main_output = "magnitude"

    def setup(self, inputs):
        h, w = inputs["image"][0].shape
        self.shape = (h, w)
        return {"magnitude": Port((h, w), np.float32), "orientation": Port((h, w), np.float32),
                "gx": Port((h, w), np.float32), "gy": Port((h, w), np.float32)}

    def _image(self) -> np.ndarray:
        img = self.x("image")
        if img.dtype != np.float32 or not img.flags.c_contiguous:
            img = np.ascontiguousarray(img, dtype=np.float32)
        return img

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((32, 64), dtype=np.float32)]}


@register_group("vision.deriche_gradient")
class DericheGradient(_GradientGroup):
    """Deriche recursive gradient (the only visual input of the LPMP model).

        gx = h_x ∗ f_y ∗ I,   gy = h_y ∗ f_x ∗ I,   |∇I| = √(gx² + gy²),   θ = atan2(gy, gx)
        h(n) = −c·n·e^{−α|n|},  c = (1 − e^{−α})²/e^{−α};   f(n) = b·(α|n| + 1)·e^{−α|n|}

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` eq. (8) (α = 0.4 in Tab. II) and
    ``../shared/papers/000_561db3bc90fe481a.txt`` Tab. 1 ("Deriche" = 0.8 for the
    1500×240 panoramas of Figs. 9 and 11, 1.0 for the 750×120 of Fig. 12). Small α:
    wide smoothing (coarse edges); large α: sharp, noisier edges.

    Implemented as Deriche's second-order causal + anti-causal recursions (a few
    operations per pixel whatever α); the tests check it against the direct
    convolution with the closed-form kernels. A unit step edge gives a peak
    magnitude of 1 (the normalisation of c).

    Params: ``alpha`` α [1/px]; ``wrap`` columns wrap around (360° panorama);
    ``orientation`` whether to compute the orientation output.
    """

    params = {"alpha": Param(0.8, float, low=0, open_low=True, high=10,
                             doc="Deriche α (Tab. 1: 0.8; Tab. II: 0.4)", unit="1/px"),
              "wrap": _WRAP, "orientation": _WITH_ORIENTATION}

    def setup(self, inputs):
        ports = super().setup(inputs)
        h, w = self.shape
        self._smooth, self._deriv, self._d1, self._d2 = deriche_coefficients(self.p.alpha)
        self._pad = deriche_support(self.p.alpha) if self.p.wrap else 0
        self._scratch = (np.zeros((h, w), np.float32),
                         np.zeros((6, w + 2 * self._pad + 2), np.float32),
                         np.zeros((3, w), np.float32))
        return ports

    def step(self):
        o = self.out
        deriche_gradient_kernel(self._image(), self._smooth, self._deriv, self._d1, self._d2,
                                self.p.wrap, self._pad, o["gx"], o["gy"], o["magnitude"],
                                o["orientation"], *self._scratch, self.p.orientation)


@register_group("vision.sobel_gradient")
class SobelGradient(_GradientGroup):
    """Sobel gradient (fallback of the Deriche gradient).

        gx = (1/8)·[1 2 1]ᵀ ⊗ [−1 0 1] ∗ I,   gy = (1/8)·[−1 0 1]ᵀ ⊗ [1 2 1] ∗ I
        |∇I| = √(gx² + gy²),   θ = atan2(gy, gx)

    The 1/8 scale makes a unit intensity ramp a derivative of 1. Use it where the
    Deriche smoothing is not wanted (tiny images such as Nordland's 64×32) or to
    compare; the papers (``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.1)
    use the Deriche gradient.

    Params: ``wrap`` columns wrap around (360° panorama); ``orientation`` whether to
    compute the orientation output.
    """

    params = {"wrap": _WRAP, "orientation": _WITH_ORIENTATION}

    def setup(self, inputs):
        ports = super().setup(inputs)
        w = self.shape[1]
        self._rows = (np.zeros(w + 2, np.float32), np.zeros(w + 2, np.float32))
        return ports

    def step(self):
        o = self.out
        sobel_gradient_kernel(self._image(), self.p.wrap, o["gx"], o["gy"], o["magnitude"],
                              o["orientation"], *self._rows, self.p.orientation)
