"""Global "gist" descriptors of the context-based model: column profiles of a
subsampled image on three visual channels — luminance (proflum), chrominance
(profcol: a and b of Lab) and texture (profgab: a Gabor bank) — and their
concatenation (allprof).

Profile of a channel C (H, W) with the subsampling factor κ:

    C_κ(u, v) = mean of C over the κ×κ block (u, v)        (H/κ × W/κ, remainder cropped)
    p(v)      = (1/(H/κ)) Σ_u C_κ(u, v)                     (the normalised column sum)
    then the profile is rescaled by ``normalise`` (minmax → [0, 1] by default)

so a panorama rolled by a multiple of κ columns has the rolled profile.
``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.2, eq. (9), Tab. II.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group

from .logpolar import NORMALISATIONS, _normalise

# ----------------------------------------------------------------------------- kernels (numba)


@njit(nogil=True, cache=True, error_model="numpy")
def luminance_kernel(rgb, out):
    """ITU-R BT.601 luma Y = 0.299 R + 0.587 G + 0.114 B (what a 'grey scale
    image' means for an 8-bit camera frame; PIL's convert('L'))."""
    h, w = out.shape
    for i in range(h):
        for j in range(w):
            out[i, j] = (np.float32(0.299) * rgb[i, j, 0] + np.float32(0.587) * rgb[i, j, 1]
                         + np.float32(0.114) * rgb[i, j, 2])


# Lab conversion by table: per-pixel pow(·, 2.4) and cube roots in libm cost
# ~150 ns per pixel (57 ms on a 1500×240 frame). The sRGB decoding curve is
# tabulated on [0, 1]; the cube root on u = √t (smooth for t above the linear
# segment of f), both with linear interpolation: max error 1e-4 in a*, b*.
_LUT_N = 4096
_U_MAX = 1.05
_SRGB_LUT = np.linspace(0.0, 1.0, _LUT_N + 1)
_SRGB_LUT = np.where(_SRGB_LUT <= 0.04045, _SRGB_LUT / 12.92,
                     ((_SRGB_LUT + 0.055) / 1.055) ** 2.4).astype(np.float32)
_CBRT_LUT = (np.linspace(0.0, _U_MAX, _LUT_N + 1) ** (2.0 / 3.0)).astype(np.float32)


@njit(nogil=True, cache=True, error_model="numpy", inline="always")
def _lerp(lut, t):
    k = min(int(t), lut.size - 2)
    f = t - np.float32(k)
    return lut[k] + f * (lut[k + 1] - lut[k])


@njit(nogil=True, cache=True, error_model="numpy", inline="always")
def _srgb_linear(c, lut):
    return _lerp(lut, min(max(c, np.float32(0.0)), np.float32(1.0)) * np.float32(lut.size - 1))


@njit(nogil=True, cache=True, error_model="numpy", inline="always")
def _lab_f(t, lut):
    # f(t) = t^(1/3) above (6/29)³, the linear segment t/(3·(6/29)²) + 4/29 below
    if t > np.float32(0.008856451679035631):
        u = min(np.sqrt(t), np.float32(_U_MAX))
        return _lerp(lut, u * np.float32((lut.size - 1) / _U_MAX))
    return t * np.float32(7.787037037037037) + np.float32(0.13793103448275862)


@njit(nogil=True, cache=True, error_model="numpy")
def lab_ab_kernel(rgb, srgb_lut, cbrt_lut, a_out, b_out):
    """a* and b* of CIE L*a*b* (D65 white) from sRGB values in [0, 1]:
    linearise, XYZ = M·rgb, a = 500 (f(X/Xn) − f(Y/Yn)), b = 200 (f(Y/Yn) − f(Z/Zn)).
    ``srgb_lut``, ``cbrt_lut``: the module's ``_SRGB_LUT``, ``_CBRT_LUT``."""
    h, w = a_out.shape
    for i in range(h):
        for j in range(w):
            r = _srgb_linear(rgb[i, j, 0], srgb_lut)
            g = _srgb_linear(rgb[i, j, 1], srgb_lut)
            b = _srgb_linear(rgb[i, j, 2], srgb_lut)
            x = (np.float32(0.4124564) * r + np.float32(0.3575761) * g
                 + np.float32(0.1804375) * b) * np.float32(1.0 / 0.95047)
            y = np.float32(0.2126729) * r + np.float32(0.7151522) * g + np.float32(0.0721750) * b
            z = (np.float32(0.0193339) * r + np.float32(0.1191920) * g
                 + np.float32(0.9503041) * b) * np.float32(1.0 / 1.08883)
            fx = _lab_f(x, cbrt_lut)
            fy = _lab_f(y, cbrt_lut)
            fz = _lab_f(z, cbrt_lut)
            a_out[i, j] = np.float32(500.0) * (fx - fy)
            b_out[i, j] = np.float32(200.0) * (fy - fz)


@njit(nogil=True, cache=True, error_model="numpy")
def column_profile_kernel(chan, kappa, mode, out):
    """out[v] = mean of ``chan`` over rows 0…κ·⌊H/κ⌋ and columns κv…κv+κ−1 (the
    column mean of the κ-subsampled image), then normalised (``mode`` indexes
    ``NORMALISATIONS``)."""
    h = (chan.shape[0] // kappa) * kappa
    n = out.size
    for v in range(n):
        out[v] = 0.0
    for i in range(h):
        row = chan[i]
        for v in range(n):
            s = np.float32(0.0)
            c0 = np.uint64(kappa * v)        # uint64 columns: numba tests every signed index for wrap-around
            for t in range(kappa):
                s += row[c0 + np.uint64(t)]
            out[v] += s
    scale = np.float32(1.0 / (h * kappa))
    for v in range(n):
        out[v] *= scale
    _normalise(out, mode)


# ----------------------------------------------------------------------------- Gabor bank (FFT)


def gabor_kernel(shape, theta: float, sigma: float, gamma: float, wavelength: float, psi: float,
                 complex_: bool) -> np.ndarray:
    """Eq. (9) sampled on the periodic grid ``shape`` (offsets −n/2…n/2 − 1 in
    FFT order), y pointing up (θ counter-clockwise on the screen):

        g(x, y) = exp(−(x'² + γ² y'²)/(2σ²)) · e^{i(2π x'/λ + ψ)},
        x' = x cos θ + y sin θ,  y' = y cos θ − x sin θ

    divided by the sum of its envelope. Real part only unless ``complex_``."""
    hp, wp = shape
    dy = np.fft.fftfreq(hp) * hp
    dx = np.fft.fftfreq(wp) * wp
    yy = -dy[:, None]                       # rows grow downwards, y grows upwards
    xx = dx[None, :]
    xr = xx * math.cos(theta) + yy * math.sin(theta)
    yr = yy * math.cos(theta) - xx * math.sin(theta)
    env = np.exp(-(xr ** 2 + gamma ** 2 * yr ** 2) / (2.0 * sigma ** 2))
    phase = 2.0 * math.pi * xr / wavelength + psi
    k = env * (np.exp(1j * phase) if complex_ else np.cos(phase))
    return k / env.sum()


def fft_size(n: int) -> int:
    """The smallest 5-smooth number ≥ n (pocketfft is fastest on those)."""
    m = n
    while True:
        k = m
        for f in (2, 3, 5):
            while k % f == 0:
                k //= f
        if k == 1:
            return m
        m += 1


class GaborBank:
    """Convolution of one grey image with a bank of Gabor filters by FFT (their
    support, ~3σ/γ ≈ 70 px at Tab. II's σ_g = 16, γ = 0.7, is far too wide for a
    direct stencil). Rows are mirror-padded by the envelope's reach; columns are
    periodic when ``wrap`` (a 360° panorama), mirror-padded otherwise. The result
    is the rectified response |Re(g ∗ I)| (``response='real'``, the phase ψ
    matters) or the energy |g ∗ I| (``'magnitude'``), per orientation."""

    def __init__(self, h, w, thetas, sigma, gamma, wavelength, psi, response, wrap):
        reach = int(math.ceil(3.0 * sigma / min(gamma, 1.0)))
        self.h, self.w = h, w
        # mirror padding of at least the envelope's reach, grown to an FFT-friendly size
        hp = fft_size(h + 2 * reach)
        self.py = (hp - h) // 2
        self.py_end = hp - h - self.py
        if wrap:
            self.px = self.px_end = 0
        else:
            wp = fft_size(w + 2 * reach)
            self.px = (wp - w) // 2
            self.px_end = wp - w - self.px
        self.shape = (hp, w + self.px + self.px_end)
        self.complex_ = response == "magnitude"
        ks = [gabor_kernel(self.shape, t, sigma, gamma, wavelength, psi, self.complex_) for t in thetas]
        if self.complex_:
            self.kf = [np.fft.fft2(k).astype(np.complex64) for k in ks]
        else:
            self.kf = [np.fft.rfft2(k.real).astype(np.complex64) for k in ks]

    def pad(self, grey: np.ndarray) -> np.ndarray:
        return np.pad(grey, ((self.py, self.py_end), (self.px, self.px_end)), mode="symmetric")

    def responses(self, grey: np.ndarray, out: np.ndarray) -> None:
        """out[k] = rectified response of filter k on the (H, W) image."""
        g = self.pad(grey.astype(np.float32, copy=False))
        ys = slice(self.py, self.py + self.h)
        xs = slice(self.px, self.px + self.w)
        if self.complex_:
            f = np.fft.fft2(g)
            for k, kf in enumerate(self.kf):
                out[k] = np.abs(np.fft.ifft2(f * kf)[ys, xs])
        else:
            f = np.fft.rfft2(g)
            for k, kf in enumerate(self.kf):
                out[k] = np.abs(np.fft.irfft2(f * kf, s=self.shape)[ys, xs])


# ----------------------------------------------------------------------------- numpy references


def luminance_reference(rgb):
    return rgb[..., 0] * 0.299 + rgb[..., 1] * 0.587 + rgb[..., 2] * 0.114


def lab_ab_reference(rgb):
    c = rgb.astype(np.float64)
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    m = np.array([[0.4124564, 0.3575761, 0.1804375],
                  [0.2126729, 0.7151522, 0.0721750],
                  [0.0193339, 0.1191920, 0.9503041]])
    xyz = lin @ m.T / np.array([0.95047, 1.0, 1.08883])
    d = 6.0 / 29.0
    f = np.where(xyz > d ** 3, np.cbrt(xyz), xyz / (3 * d * d) + 4.0 / 29.0)
    return 500.0 * (f[..., 0] - f[..., 1]), 200.0 * (f[..., 1] - f[..., 2])


def column_profile_reference(chan, kappa, normalise):
    h = (chan.shape[0] // kappa) * kappa
    n = chan.shape[1] // kappa
    sub = chan[:h, :n * kappa].astype(np.float64).reshape(h // kappa, kappa, n, kappa).mean(axis=(1, 3))
    p = sub.mean(axis=0)
    if normalise == "minmax":
        d = p.max() - p.min()
        p = np.zeros_like(p) if d <= 1e-6 * max(abs(p.max()), abs(p.min())) else (p - p.min()) / d
    elif normalise == "max":
        p = p / p.max() if p.max() > 0 else np.zeros_like(p)
    elif normalise == "l2":
        nrm = np.linalg.norm(p)
        p = p / nrm if nrm > 0 else np.zeros_like(p)
    return p


def gabor_reference(grey, bank: GaborBank):
    """The bank's responses by direct circular convolution of the padded image
    (O(N²): small images only)."""
    g = bank.pad(grey.astype(np.float64))
    hp, wp = bank.shape
    out = np.zeros((len(bank.kf), bank.h, bank.w))
    for k, kf in enumerate(bank.kf):
        ker = np.fft.ifft2(kf) if bank.complex_ else np.fft.irfft2(kf, s=bank.shape)
        acc = np.zeros((hp, wp), complex if bank.complex_ else float)
        for dy in range(hp):
            for dx in range(wp):
                if ker[dy, dx] != 0:
                    acc += ker[dy, dx] * np.roll(np.roll(g, dy, axis=0), dx, axis=1)
        out[k] = np.abs(acc[bank.py:bank.py + bank.h, bank.px:bank.px + bank.w])
    return out


# ----------------------------------------------------------------------------- groups

_KAPPA = Param(4, int, low=1, doc="subsampling factor κ (Tab. II)")
_NORMALISE = Param("minmax", str, choices=NORMALISATIONS,
                   doc="per profile: minmax → [0, 1], max → divide by the max, l2 → unit norm, none")
_GABOR = {
    "sigma": Param(16.0, float, low=0, open_low=True, unit="px", doc="σ_g, std of the Gabor envelope (Tab. II)"),
    "gamma": Param(0.7, float, low=0, open_low=True, doc="γ, spatial aspect ratio (Tab. II)"),
    "wavelength": Param(32.0, float, low=0, open_low=True, unit="px", doc="λ, wavelength (Tab. II)"),
    "psi": Param(0.0, float, unit="rad", doc="ψ, phase offset (Tab. II)"),
    "n_orientations": Param(4, int, low=1, doc="orientations θ_k = kπ/n (the paper: 0, π/4, π/2, 3π/4)"),
    "response": Param("real", str, choices=("real", "magnitude"),
                      doc="profile of |Re(g ∗ I)| (uses ψ) or of the energy |g ∗ I|"),
    "wrap": Param(False, bool, doc="columns wrap around (a 360° panorama); the paper's views are 440×240 crops"),
}


class _ProfileGroup(Group):
    needs_colour = False
    n_profiles = 1
    flat = False

    def setup(self, inputs):
        shape = inputs["image"][0].shape
        src = inputs["image"][0].source
        if shape is None or len(shape) not in (2, 3) or (len(shape) == 3 and shape[2] != 3):
            raise BuildError(f"group '{self.name}': input 'image' from '{src}' has shape {shape}, "
                             f"expected (H, W) grey or (H, W, 3) RGB")
        if self.needs_colour and len(shape) != 3:
            raise BuildError(f"group '{self.name}' ({self.type_name}) needs an RGB image (H, W, 3); "
                             f"'{src}' gives {shape}")
        h, w = shape[:2]
        k = self.p.kappa
        if h < k or w < k:
            raise BuildError(f"group '{self.name}': the {h}×{w} image is smaller than κ = {k}")
        self._hw = (h, w)
        self._colour = len(shape) == 3
        self._mode = NORMALISATIONS.index(self.p.normalise)
        self._n = w // k
        self._grey = np.zeros((h, w), np.float32)
        self._profiles = np.zeros((self.n_profiles, self._n), np.float32)
        out_shape = (self.n_profiles * self._n,) if self.flat or self.n_profiles == 1 else (self.n_profiles, self._n)
        self.shape = out_shape
        self._setup_channels(h, w)
        return {"out": Port(out_shape, np.float32)}

    def _setup_channels(self, h, w):
        pass

    def _rgb(self) -> np.ndarray:
        x = self.x("image")
        if x.dtype != np.float32 or not x.flags.c_contiguous:
            x = np.ascontiguousarray(x, dtype=np.float32)
        return x

    def _grey_image(self, x) -> np.ndarray:
        if not self._colour:
            return x
        luminance_kernel(x, self._grey)
        return self._grey

    def step(self):
        x = self._rgb()
        self._fill(x, self._profiles)
        self.out["out"].reshape(self._profiles.shape)[...] = self._profiles

    def _profile(self, chan, row):
        column_profile_kernel(chan, self.p.kappa, self._mode, row)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((48, 96, 3), dtype=np.float32)]}

    @classmethod
    def example_size(cls):
        return None


@register_group("vision.proflum")
class ProfLum(_ProfileGroup):
    """proflum: the luminance scanline profile.

        p_lum(v) = normalise( (1/(H/κ)) Σ_u Y_κ(u, v) ),   Y = grey image (BT.601 luma of RGB)

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.2 ("the grey scale
    image is subsampled at a factor of κ; a 1-D vector represents the normalised
    sum of the pixels intensity in each column", as Milford's scanline profile),
    Tab. II (κ = 4). Output (W/κ,).

    Params: ``kappa`` κ; ``normalise``.
    """

    params = {"kappa": _KAPPA, "normalise": _NORMALISE}
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="float",
                            doc="grey (H, W) or RGB (H, W, 3) image in [0, 1]")}
    outputs = {"out": Output("luminance profile p_lum (W/κ,)", np.float32)}

    def _fill(self, x, prof):
        self._profile(self._grey_image(x), prof[0])


@register_group("vision.profcol")
class ProfCol(_ProfileGroup):
    """profcol: scanline profiles of the two chromatic channels of CIE Lab.

        p_a(v), p_b(v) = profiles (as proflum) of a* (red–green) and b* (yellow–blue)

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.2 (Lab removes the
    lightness and keeps two homogeneous colour-opponent dimensions), Tab. II
    (κ = 4). sRGB input with the D65 white. Output (2, W/κ): row 0 a*, row 1 b*.

    Params: ``kappa`` κ; ``normalise`` (per channel).
    """

    params = {"kappa": _KAPPA, "normalise": _NORMALISE}
    roles = {"image": Input(required=True, ndim=3, dtype="float", doc="RGB image (H, W, 3), sRGB in [0, 1]")}
    needs_colour = True
    n_profiles = 2
    outputs = {"out": Output("a* and b* profiles (2, W/κ): row 0 a*, row 1 b*", np.float32)}

    def _setup_channels(self, h, w):
        self._a = np.zeros((h, w), np.float32)
        self._b = np.zeros((h, w), np.float32)

    def _fill(self, x, prof):
        lab_ab_kernel(x, _SRGB_LUT, _CBRT_LUT, self._a, self._b)
        self._profile(self._a, prof[0])
        self._profile(self._b, prof[1])


@register_group("vision.profgab")
class ProfGab(_ProfileGroup):
    """profgab: one scanline profile per filter of a Gabor bank.

        g_θ(x, y) = exp(−(x'² + γ² y'²)/(2σ_g²)) · e^{i(2π x'/λ + ψ)}          (eq. 9)
        x' = x cos θ + y sin θ,  y' = y cos θ − x sin θ,  θ ∈ {0, π/4, π/2, 3π/4}
        p_θ(v) = profile (as proflum) of |Re(g_θ ∗ Y)|

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.2 and Tab. II
    (γ = 0.7, ψ = 0, σ_g = 16 px, λ = 32 px, κ = 4). The paper does not say whether
    the filters run before or after subsampling; σ_g and λ are given in pixels of
    the image, so the bank filters the full-resolution grey image and the
    rectified responses are then subsampled like the other channels. θ is
    counter-clockwise on the screen; kernels are normalised by the sum of their
    envelope. Output (n_orientations, W/κ).

    Params: ``kappa``; ``normalise``; ``sigma`` σ_g [px]; ``gamma`` γ;
    ``wavelength`` λ [px]; ``psi`` ψ [rad]; ``n_orientations``; ``response``;
    ``wrap``.
    """

    params = {"kappa": _KAPPA, "normalise": _NORMALISE, **_GABOR}
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="float",
                            doc="grey (H, W) or RGB (H, W, 3) image in [0, 1]")}
    outputs = {"out": Output("one Gabor-energy profile p_θ per orientation (n_orientations, W/κ)", np.float32)}

    @property
    def n_profiles(self):  # type: ignore[override]
        return self.p.n_orientations

    def _setup_channels(self, h, w):
        p = self.p
        thetas = [k * math.pi / p.n_orientations for k in range(p.n_orientations)]
        self._bank = GaborBank(h, w, thetas, p.sigma, p.gamma, p.wavelength, p.psi, p.response, p.wrap)
        self._resp = np.zeros((p.n_orientations, h, w), np.float32)

    def _fill(self, x, prof):
        self._bank.responses(self._grey_image(x), self._resp)
        for k in range(self._resp.shape[0]):
            self._profile(self._resp[k], prof[k])


@register_group("vision.allprof")
class AllProf(ProfGab):
    """allprof: the concatenation of proflum, profcol and profgab, without further
    normalisation (each profile keeps its own).

        d^g = [p_lum, p_a, p_b, p_θ1 … p_θ4]     (7·W/κ values)

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.2 ("the complete
    holistic descriptor size is thus 7·view_W/κ") and Tab. II. Needs an RGB image.
    Output (3 + n_orientations)·W/κ, in that order.

    Params: those of proflum, profcol and profgab.
    """

    roles = {"image": Input(required=True, ndim=3, dtype="float", doc="RGB image (H, W, 3), sRGB in [0, 1]")}
    needs_colour = True
    flat = True
    outputs = {"out": Output("d^g = [p_lum, p_a, p_b, p_θ1 …] profiles, concatenated ((3 + n_orientations)·W/κ,)",
                             np.float32)}

    @property
    def n_profiles(self):  # type: ignore[override]
        return 3 + self.p.n_orientations

    def _setup_channels(self, h, w):
        super()._setup_channels(h, w)
        self._a = np.zeros((h, w), np.float32)
        self._b = np.zeros((h, w), np.float32)

    def _fill(self, x, prof):
        grey = self._grey_image(x)
        self._profile(grey, prof[0])
        lab_ab_kernel(x, _SRGB_LUT, _CBRT_LUT, self._a, self._b)
        self._profile(self._a, prof[1])
        self._profile(self._b, prof[2])
        self._bank.responses(grey, self._resp)
        for k in range(self._resp.shape[0]):
            self._profile(self._resp[k], prof[3 + k])
