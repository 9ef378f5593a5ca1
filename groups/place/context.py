"""Context-based place cells: global (gist) and local (landmark) pathways, what–where
maps MG / ML, contexts and contextualised places, with one-shot recruitment under
a shared vigilance (``../shared/papers/002_6d8cf0c345f63bc2.txt``, sect. IV,
eqs. (1)–(7), Tab. II).

The groups, in the order a panorama flows through them:

- ``place.cxt_views``   — the panorama cut into the camera's N images (15 while
  stopped to learn, 7 while moving), and each image's global descriptor
  (proflum / profcol / profgab / allprof, sect. V-B.2, eq. 9), or only the cut
  and the κ-block means for
- ``place.cxt_gist_views`` — the same descriptors in a group of their own;
- ``place.cxt_focus``   — the N_PoI points of interest of each image (DoG of the
  Deriche gradient, sect. V-B.1), for ``vision.rhotheta``;
- ``place.cxt_gist``    — gist signatures g (eqs. 1–2) and the map MG (eq. 5);
- ``place.cxt_landmarks`` — (contextualised) landmarks l (eqs. 3–4) and ML (eq. 5);
- ``place.cxt_categories`` — contexts c (eq. 6) or (contextualised) places p (eq. 7).

One outer step is one panorama; the W-W maps are reset at its start (R(t) of eq. 5).
"""
from __future__ import annotations

import math

import numpy as np

from neurosim import BuildError, Constraint, Group, Input, Output, Param, Port, register_group

from ..vision.focus import DogMaximaWork, gaussian_window
from ..vision.gist import _GABOR
from . import context_kernels as CK

_DESCRIPTORS = ("none", "proflum", "profcol", "profgab", "allprof")
_CHANNELS = {"none": 0, "proflum": 1, "profcol": 2, "profgab": 4, "allprof": 7}

_N_A = Param(5, int, low=1, doc="N_A, orientations of the W-W maps (Tab. II)")
_SIGMA_AZIM = Param(30.0, float, low=0, open_low=True, unit="deg",
                    doc="σ_azim, std of the azimuth diffusion (Tab. II)")
_N_CXT = Param(7, int, low=1, doc="N_cxt, number of best recognised gist signatures / contexts read (Tab. II)")


def _wrap_angle(d):
    d = np.abs(d) % (2.0 * np.pi)
    return np.minimum(d, 2.0 * np.pi - d)


# ============================================================================ front end
# the Gabor bank of profgab, as vision.gist_profiles declares it (Tab. II)
_GABOR_PARAMS = {k: _GABOR[k] for k in ("sigma", "gamma", "wavelength", "psi", "n_orientations")}


class _ViewDescriptors:
    """d^g of the images from the κ-block means of the panorama: the column
    profiles of each channel (grey mean; Lab a, b means; Gabor response means),
    then each image's window of them, min-max normalised. One implementation for
    ``place.cxt_views`` (which can compute them itself) and
    ``place.cxt_gist_views`` (which computes them in a group of their own)."""

    def __init__(self, p, hk, wk, colour):
        self.p = p
        self.colour = colour
        self.wk = wk
        self.nw = max(1, p.view_width // p.kappa)
        self.nch = _CHANNELS[p.descriptor]
        if p.descriptor == "profgab":
            self.nch = p.n_orientations
        elif p.descriptor == "allprof":
            self.nch = 3 + p.n_orientations
        self.prof = np.zeros((max(self.nch, 1), wk), np.float32)
        self.starts = np.zeros(0, np.int64)
        self.bank = None
        if p.descriptor in ("profgab", "allprof"):
            from groups.vision.gist import GaborBank
            k = p.kappa
            thetas = [i * math.pi / p.n_orientations for i in range(p.n_orientations)]
            self.bank = GaborBank(hk, wk, thetas, p.sigma / k, p.gamma, p.wavelength / k, p.psi, "real", True)
            self.resp = np.zeros((p.n_orientations, hk, wk), np.float32)
        self.a = np.zeros((hk, wk), np.float32)
        self.b = np.zeros((hk, wk), np.float32)

    @property
    def size(self) -> int:
        return max(self.nch * self.nw, 1)

    def channels(self, blk):
        """Column profiles of the κ-subsampled panorama ``blk`` (H/κ, W/κ, 3 or 1),
        one row per channel."""
        from groups.vision.gist import _CBRT_LUT, _SRGB_LUT, lab_ab_kernel
        grey = (blk[..., 0] * np.float32(0.299) + blk[..., 1] * np.float32(0.587)
                + blk[..., 2] * np.float32(0.114)) if self.colour else blk[..., 0]
        rows = []
        d = self.p.descriptor
        if d in ("proflum", "allprof"):
            rows.append(grey.mean(axis=0))
        if d in ("profcol", "allprof"):
            lab_ab_kernel(np.ascontiguousarray(blk), _SRGB_LUT, _CBRT_LUT, self.a, self.b)
            rows.append(self.a.mean(axis=0))
            rows.append(self.b.mean(axis=0))
        if d in ("profgab", "allprof"):
            self.bank.responses(np.ascontiguousarray(grey, np.float32), self.resp)
            rows.extend(self.resp.mean(axis=1))
        for i, r in enumerate(rows):
            self.prof[i] = r

    def windows(self, cols, valid, out):
        """``out`` (V, N_GD): the window of the profiles centred on column
        ``cols[v]`` of each valid image (zeros for the others)."""
        if self.starts.shape[0] != out.shape[0]:
            self.starts = np.zeros(out.shape[0], np.int64)
        self.starts[:] = 0
        n = len(cols)
        self.starts[:n] = np.mod(np.round(cols / self.p.kappa).astype(np.int64) - self.nw // 2, self.wk)
        CK.view_windows_kernel(self.prof[:self.nch], self.starts, self.nw, valid, True, out)


@register_group("place.cxt_views")
class CameraViews(Group):
    """The N images of a panorama and their global descriptors d^g.

        image v (v = 0 … n_views − 1) centred on the azimuth θ_v = θ_0 + 2π v / n_views,
        view_W columns wide;
        d^g_v = [p_lum, p_a, p_b, p_θ1 … p_θ4] restricted to its columns (allprof),
        each profile p(col) = (1/(H/κ)) Σ_u C_κ(u, col) min-max normalised over the image

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-A (15 images over 360° while
    the robot is stopped to learn a place, 7 while it moves), sect. V-B.2 (proflum,
    profcol, profgab, allprof; N_GD = 7·view_W/κ) and Tab. II (view_W = 440,
    κ = 4, Gabor γ = 0.7, ψ = 0, σ_g = 16 px, λ = 32 px). The images are cut from
    the 360° panorama (``frame: world`` azimuths, a compass), so a view's column
    profiles are windows of the panorama's: the channels are computed once on the
    κ-subsampled panorama (block means), then each window is normalised. Two
    shortcuts for speed, both on the κ-subsampled image: Lab is taken of the block
    means of RGB (not the block mean of Lab), and the Gabor bank (eq. 9) filters
    the subsampled grey image with σ_g/κ and λ/κ (the same filter in pixels of the
    full image, up to the anti-aliasing of the block mean). ``descriptor: none``
    only cuts the images (the local pathway needs their centres); with ``blocks``
    the κ-block means are an output, for ``place.cxt_gist_views`` to compute the
    descriptors in a group of their own (the same numbers; the local pathway's
    gradient need not wait for them, e.g. on the other thread of ``prefetch``).

    Outputs: ``gist`` (max_views, N_GD); ``azimuth`` (max_views,) θ_v [rad];
    ``centre`` (max_views,) centre column [px]; ``valid`` (max_views,); ``grey``
    the panorama's luminance (H, W) for the local pathway (Deriche gradient);
    ``blocks`` (H/κ, W/κ, 3 or 1) with ``blocks: true``.

    Params: ``n_views`` (runtime); ``max_views``; ``view_width`` [px]; ``heading``
    θ_0 [deg]; ``descriptor``; ``kappa`` κ; ``blocks``; Gabor ``sigma``, ``gamma``,
    ``wavelength``, ``psi``, ``n_orientations``.
    """

    params = {
        "n_views": Param(15, int, low=1, runtime=True,
                         doc="images of this panorama (15 learning / 7 exploring, sect. V-A)"),
        "max_views": Param(15, int, low=1, doc="capacity: largest n_views"),
        "view_width": Param(440, int, low=4, unit="px", doc="view_W, width of each image (Tab. II)"),
        "heading": Param(0.0, float, unit="deg", runtime=True, doc="θ_0, azimuth of image 0"),
        "descriptor": Param("allprof", str, choices=_DESCRIPTORS, doc="global descriptor d^g"),
        "kappa": Param(4, int, low=1, doc="subsampling factor κ (Tab. II)"),
        "blocks": Param(False, bool, doc="also output the κ-block means (for place.cxt_gist_views)"),
        **_GABOR_PARAMS,
    }
    constraints = (Constraint(("n_views", "max_views"), lambda p: p.n_views <= p.max_views,
                              "n_views={n_views} exceeds max_views={max_views}"),)
    roles = {
        "image": Input(required=True, ndim=(2, 3), dtype="float",
                       doc="360° panorama, RGB (H, W, 3) or grey (H, W), in [0, 1]"),
        "azimuths": Input(ndim=1, dtype="float", doc="world azimuth of each column (W,) [rad]"),
    }
    outputs = {
        "gist": Output("global descriptor d^g of each image (max_views, N_GD)", np.float32),
        "azimuth": Output("θ_v, azimuth of each image's centre [rad]", np.float32),
        "centre": Output("centre column of each image [px] (−1: no image)", np.float32),
        "valid": Output("1 for the images of this panorama", np.float32),
        "count": Output("number of images of this panorama", np.float32),
        "grey": Output("the panorama's luminance (BT.601) (H, W), for the local pathway", np.float32),
        "blocks": Output("κ-block means of the panorama (H/κ, W/κ, 3 RGB or 1 grey); with `blocks: true`",
                         np.float32, optional=True),
    }
    main_output = "gist"

    def setup(self, inputs):
        p = self.p
        shape = inputs["image"][0].shape
        if shape is None or len(shape) not in (2, 3) or (len(shape) == 3 and shape[2] != 3):
            raise BuildError(f"group '{self.name}': input 'image' has shape {shape}, "
                             f"expected (H, W) grey or (H, W, 3) RGB")
        h, w = shape[:2]
        self._colour = len(shape) == 3
        if p.descriptor in ("profcol", "allprof") and not self._colour:
            raise BuildError(f"group '{self.name}': descriptor '{p.descriptor}' needs an RGB image "
                             f"(set the camera's colour: true); got {shape}")
        if p.view_width > w:
            raise BuildError(f"group '{self.name}': view_width={p.view_width} px is wider than the "
                             f"{w}-column panorama")
        k = p.kappa
        self._hw = (h, w)
        hk, wk = h // k, w // k
        self._desc = _ViewDescriptors(p, hk, wk, self._colour)
        self._nch = self._desc.nch
        self._block = np.zeros((hk, wk, 3 if self._colour else 1), np.float32)
        self._default_az = np.mod(-np.arange(w) * 2.0 * np.pi / w, 2.0 * np.pi)
        n_gd = self._desc.size
        mv = p.max_views
        self.shape = (mv, n_gd)
        ports = {"gist": Port((mv, n_gd), np.float32),
                 "azimuth": Port((mv,), np.float32), "centre": Port((mv,), np.float32),
                 "valid": Port((mv,), np.float32), "count": Port((1,), np.float32),
                 "grey": Port((h, w), np.float32)}
        if p.blocks:
            ports["blocks"] = Port(self._block.shape, np.float32)
        return ports

    def step(self):
        p = self.p
        o = self.out
        n = min(p.n_views, p.max_views)
        az = (np.asarray(self.x("azimuths"), np.float64).ravel() if self.has_input("azimuths")
              else self._default_az)
        want = math.radians(p.heading) + 2.0 * np.pi * np.arange(n) / n
        cols = np.argmin(_wrap_angle(az[None, :] - want[:, None]), axis=1)
        o["valid"][:] = 0.0
        o["valid"][:n] = 1.0
        o["centre"][:] = -1.0
        o["centre"][:n] = cols
        o["azimuth"][:] = 0.0
        o["azimuth"][:n] = az[cols]
        o["count"][0] = n
        img = self.x("image")
        if img.dtype != np.float32 or not img.flags.c_contiguous:
            img = np.ascontiguousarray(img, dtype=np.float32)
        blk = o["blocks"] if p.blocks else self._block
        if self._colour and (self._nch or p.blocks):
            CK.rgb_block_grey_kernel(img, p.kappa, blk, o["grey"])   # one pass: Y and the κ-block means
        elif self._colour:
            from groups.vision.gist import luminance_kernel
            luminance_kernel(img, o["grey"])
        else:
            o["grey"][...] = img
            if self._nch or p.blocks:
                CK.block_mean_kernel(img[:, :, None], p.kappa, blk)
        if self._nch == 0:
            o["gist"][...] = 0.0
            return
        self._desc.channels(blk)
        self._desc.windows(cols, o["valid"], o["gist"])

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((48, 240, 3), dtype=np.float32)]}

    @classmethod
    def example_params(cls, tmp_path):
        return {"view_width": 64, "n_views": 5, "max_views": 5, "sigma": 4.0, "wavelength": 8.0}

    @classmethod
    def example_size(cls):
        return None


@register_group("place.cxt_gist_views")
class GistViews(Group):
    """The global descriptors d^g of the images cut by ``place.cxt_views``, in a
    group of their own.

        d^g_v = [p_lum, p_a, p_b, p_θ1 … p_θ4] restricted to the columns of image v
        (allprof), each profile p(col) = (1/(H/κ)) Σ_u C_κ(u, col) min-max
        normalised over the image

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.2 (proflum, profcol,
    profgab, allprof; the Gabor bank of eq. 9; N_GD = 7·view_W/κ) and Tab. II
    (view_W = 440, κ = 4, γ = 0.7, ψ = 0, σ_g = 16 px, λ = 32 px). The same numbers
    as ``place.cxt_views`` computing them itself (one implementation), from its
    ``blocks`` (the κ-block means of the panorama) and its image centres: split off
    so that the local pathway (the Deriche gradient of ``views.grey``) does not wait
    for the descriptors, and the two can run on different threads (``prefetch``
    may stage the camera, the cut and the gradient without this group).

    Outputs: ``gist`` (V, N_GD), zeros for the images not valid.

    Params: ``view_width`` [px] and ``kappa`` κ (as ``place.cxt_views``, which cut
    the images); ``descriptor``; Gabor ``sigma``, ``gamma``, ``wavelength``, ``psi``,
    ``n_orientations``.
    """

    params = {
        "view_width": Param(440, int, low=4, unit="px", doc="view_W, width of each image (Tab. II)"),
        "descriptor": Param("allprof", str, choices=_DESCRIPTORS[1:], doc="global descriptor d^g"),
        "kappa": Param(4, int, low=1, doc="subsampling factor κ of the blocks (Tab. II)"),
        **_GABOR_PARAMS,
    }
    roles = {
        "blocks": Input(required=True, ndim=3, dtype="float",
                        doc="κ-block means of the panorama (H/κ, W/κ, 3 RGB or 1 grey), place.cxt_views.blocks"),
        "centres": Input(required=True, ndim=1, dtype="float", doc="centre column of each image (V,) [px]"),
        "valid": Input(ndim=1, dtype="number", doc="1 for the images of this panorama (V,)"),
    }
    outputs = {"gist": Output("global descriptor d^g of each image (V, N_GD), zeros for the images not valid",
                              np.float32)}
    main_output = "gist"

    def setup(self, inputs):
        p = self.p
        hk, wk, c = inputs["blocks"][0].shape
        if c not in (1, 3):
            raise BuildError(f"group '{self.name}': input 'blocks' has {c} channels, expected 3 (RGB) or 1 (grey)")
        if p.descriptor in ("profcol", "allprof") and c != 3:
            raise BuildError(f"group '{self.name}': descriptor '{p.descriptor}' needs RGB blocks "
                             f"(an RGB camera); got {c} channel")
        if p.view_width // p.kappa > wk:
            raise BuildError(f"group '{self.name}': view_width={p.view_width} px is wider than the "
                             f"{wk * p.kappa}-column panorama")
        self._desc = _ViewDescriptors(p, hk, wk, c == 3)
        self._v = int(np.prod(inputs["centres"][0].shape))
        self.shape = (self._v, self._desc.size)
        return {"gist": Port(self.shape, np.float32)}

    def step(self):
        blk = self.x("blocks")
        if blk.dtype != np.float32 or not blk.flags.c_contiguous:
            blk = np.ascontiguousarray(blk, dtype=np.float32)
        centres = np.asarray(self.x("centres"), np.float64).ravel()
        valid = (np.asarray(self.x("valid"), np.float32).ravel() if self.has_input("valid")
                 else (centres >= 0).astype(np.float32))
        if not np.any(valid > 0):
            self.out["gist"][...] = 0.0
            return
        self._desc.channels(blk)
        self._desc.windows(centres, valid, self.out["gist"])   # (the invalid images' windows: zeros)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"blocks": [rng.random((12, 60, 3), dtype=np.float32)],
                "centres": [np.array([0.0, 48.0, 96.0, 144.0, 192.0], np.float32)]}

    @classmethod
    def example_params(cls, tmp_path):
        return {"view_width": 64, "sigma": 4.0, "wavelength": 8.0}

    @classmethod
    def example_size(cls):
        return None


@register_group("place.cxt_focus")
class ViewFocusPoints(Group):
    """The N_PoI points of interest of each image of the panorama.

        D = (G_σ1 − G_σ2) ∗ |∇I|     (|∇I| the Deriche gradient, eq. 8)
        per image v: the N_PoI most salient local maxima of D whose column is in the
        image, no two closer than r_big / 2

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. V-B.1 and Tab. II
    (σ_DoG1 = 8 px, σ_DoG2 = 2 px, N_PoI = 5, r_big = 64 px → 32 px apart). The DoG
    and its local maxima are computed once on the panorama (``vision.dog_focus_points``'
    kernels, wrap-around columns; ``dog: decimated``, the default, filters with the
    wide Gaussian at half resolution — 2×2 block means, σ_h = √(σ² − 1/4)/2,
    bilinear upsampling — and the narrow one on ±3σ: 1.2 % of max |D| on campus
    gradients, 1.6× faster; ``exact`` keeps both on the ``size`` window), then each image keeps its own best points: a
    point seen by two overlapping images is a point of interest of both, as for a
    camera panning over 360°. Output rows are image-major: row v·N_PoI + s.

    Outputs: ``points`` (V·N_PoI, 2) (x, y) [px] (−1: none); ``valid``; ``view``
    (image index of each row); ``azimuth`` (world azimuth of each point [rad]).

    Params: ``sigma1``, ``sigma2``, ``size`` [px]; ``n_poi``; ``inhibition_radius``
    [px]; ``border`` [px]; ``view_width`` [px] (as ``place.cxt_views``); ``margin``
    [px] (points this close to an image's side are not its own); ``dog``.
    """

    params = {
        "sigma1": Param(8.0, float, low=0, open_low=True, unit="px", doc="σ_DoG1 (Tab. II)"),
        "sigma2": Param(2.0, float, low=0, open_low=True, unit="px", doc="σ_DoG2 (Tab. II)"),
        "size": Param(33, int, low=1, unit="px", doc="DoG window"),
        "n_poi": Param(5, int, low=1, doc="N_PoI, points of interest per image (Tab. II)"),
        "inhibition_radius": Param(32.0, float, low=0, unit="px", doc="r_big / 2 (Tab. II)"),
        "border": Param(20, int, low=0, unit="px", doc="rows this close to the top/bottom are dropped"),
        "view_width": Param(440, int, low=4, unit="px", doc="view_W (Tab. II)"),
        "margin": Param(0, int, low=0, unit="px", doc="points closer than this to an image side are not its own"),
        "dog": Param("decimated", str, choices=("decimated", "exact"),
                     doc="decimated: the wide Gaussian at half resolution, the narrow one on ±3σ "
                         "(≈ 1–2 % of max |D|, 1.6× faster); exact: both on the `size` window"),
    }
    roles = {
        "image": Input(required=True, ndim=2, dtype="float", doc="gradient magnitude |∇I| (H, W)"),
        "centres": Input(required=True, ndim=1, dtype="float", doc="centre column of each image (V,)"),
        "valid": Input(ndim=1, dtype="number", doc="1 for the images of this panorama (V,)"),
        "azimuths": Input(ndim=1, dtype="float", doc="world azimuth of each column (W,) [rad]"),
    }
    outputs = {
        "points": Output("(x, y) of each point of interest [px] (−1: none), row v·N_PoI + s", np.float32),
        "valid": Output("1 for the rows that hold a point", np.float32),
        "view": Output("image index v of each row", np.int64),
        "azimuth": Output("world azimuth of each point [rad]", np.float32),
        "count": Output("number of points of interest", np.float32),
    }
    main_output = "points"

    def setup(self, inputs):
        h, w = inputs["image"][0].shape
        p = self.p
        if 2 * p.border >= h:
            raise BuildError(f"group '{self.name}': border={p.border} px leaves no row of the {h}-row image")
        v = int(np.prod(inputs["centres"][0].shape))
        s_lo, s_hi = sorted((p.sigma1, p.sigma2))
        self._g1 = gaussian_window(s_lo, p.size)
        self._g2 = gaussian_window(s_hi, p.size)
        self._decimated = p.dog == "decimated" and w % 2 == 0 and h >= 4
        if self._decimated:
            r_s = min(int(math.ceil(3.0 * s_lo)), p.size // 2)
            self._gs = gaussian_window(s_lo, 2 * r_s + 1)
            s_h = math.sqrt(max(s_hi * s_hi - 0.25, 1e-6)) / 2.0
            self._gh = gaussian_window(s_h, 2 * ((p.size // 2 + 1) // 2) + 1)
            h2, w2 = h // 2, w // 2
            self._half = np.zeros((h2, w2), np.float32)
            self._half_v = np.zeros((h2, w2), np.float32)
            self._lhalf = np.zeros((h2, w), np.float32)
            self._acc = np.zeros(w, np.float32)
            self._row = np.zeros(w, np.float32)
            self._pad = np.zeros(w + self._gs.size + self._gh.size, np.float32)
            self._c0, self._c1, self._fx = CK.decimated_columns(w)
        r = self._g1.size // 2
        self._hw = (h, w)
        self._dog = np.zeros((h, w), np.float32)
        self._work = DogMaximaWork(h, w, r)
        self._v = v
        n = v * p.n_poi
        self.shape = (n,)
        self._pview = np.zeros(n, np.int64)
        self._default_az = np.mod(-np.arange(w) * 2.0 * np.pi / w, 2.0 * np.pi)
        self._ones = np.ones(v, np.float32)
        return {"points": Port((n, 2), np.float32), "valid": Port((n,), np.float32),
                "view": Port((n,), np.int64), "azimuth": Port((n,), np.float32),
                "count": Port((1,), np.float32)}

    def step(self):
        p = self.p
        img = self.x("image")
        if img.dtype != np.float32 or not img.flags.c_contiguous:
            img = np.ascontiguousarray(img, dtype=np.float32)
        h, w = self._hw
        i0, i1 = max(p.border - 1, 0), min(h - p.border + 1, h)
        if self._decimated:
            CK.dog_decimated_kernel(img, self._gs, self._gh, self._dog, self._half, self._half_v, self._lhalf,
                                    self._acc, self._row, self._pad, self._c0, self._c1, self._fx, i0, i1)
        else:
            self._work.dog(img, self._g1, self._g2, True, self._dog, i0, i1)
        wk = self._work
        nc = wk.maxima(self._dog, 0.0, p.border, True)
        order = np.argsort(-wk.cv[:nc], kind="stable")
        cy = wk.cy[:nc][order].astype(np.float64)
        cx = wk.cx[:nc][order].astype(np.float64)
        cv = wk.cv[:nc][order]
        centres = np.asarray(self.x("centres"), np.float64).ravel()
        valid = (np.asarray(self.x("valid"), np.float32).ravel() if self.has_input("valid") else self._ones)
        o = self.out
        half = 0.5 * p.view_width - p.margin
        CK.view_focus_kernel(cy, cx, cv, nc, centres, valid, half, p.n_poi, float(p.inhibition_radius),
                             float(w), o["points"], o["valid"], self._pview)
        o["view"][:] = self._pview
        az = (np.asarray(self.x("azimuths"), np.float64).ravel() if self.has_input("azimuths")
              else self._default_az)
        xs = np.clip(o["points"][:, 0].astype(np.int64), 0, w - 1)
        o["azimuth"][:] = np.where(o["valid"] > 0, az[xs], 0.0)
        o["count"][0] = float(o["valid"].sum())

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((64, 256), dtype=np.float32)],
                "centres": [np.array([32.0, 160.0], np.float32)], "valid": [np.ones(2, np.float32)]}

    @classmethod
    def example_params(cls, tmp_path):
        return {"view_width": 96, "size": 9, "sigma1": 2.0, "sigma2": 1.0}

    @classmethod
    def example_size(cls):
        return None


# ============================================================================ signatures
class _Signatures(Group):
    """Shared machinery: one-shot prototypes over a preallocated capacity and a W-W
    map (capacity, N_A) reset at the start of each panorama (R of eq. 5)."""

    recruits = True

    def _setup_common(self, d):
        cap = self.n
        self.prototypes = np.zeros((cap, d), np.float32)
        self._ww = np.zeros((cap, self.p.n_a), np.float32)
        self._flag = np.zeros(cap, np.bool_)
        self._touched = np.zeros(cap, np.int64)
        self._n_touched = 0
        self._reset_all = False
        self._sigma = math.radians(self.p.sigma_azim)

    def _reset_ww(self):
        if self._reset_all:
            # after a restore the rows touched by the last panorama are not known
            # (they are not state): clear the whole map once
            self._ww[...] = 0.0
            self._flag[:] = False
            self._n_touched = 0
            self._reset_all = False
        self._n_touched = CK.ww_reset_kernel(self._ww, self._touched, self._flag, self._n_touched)

    def set_state(self, state):
        super().set_state(state)
        self._reset_all = True


@register_group("place.cxt_gist")
class GistSignatures(_Signatures):
    """Gist signatures g (global pathway) and the what–where map MG.

        g_i(t) = 1 − (1/N_GD) Σ_{j=1}^{N_GD} |w_ij^GD(t) − d_j^g(t)|                         (1)
        dw_ij^GD/dt = d_j^g(t) − w_ij^GD(t)      (one shot: w_i^GD ← d^g at recruitment)   (2)
        MG(t) = max[(g ⊗ a), MG(t − dt)·(1 − R(t))]                                            (5)

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. IV and Tab. II (N_A = 5,
    σ_azim = 30°, N_cxt = 7). a is the vector of N_A azimuth cells at 2πj/N_A with a
    Gaussian diffusion σ_azim around the image's azimuth. As the paper implements it
    ("only the N_cxt most recognized gist signatures are read"), g ⊗ a is taken over
    the N_cxt best signatures of each image: they are what MG, and the landmarks
    (eq. 3), read. R resets MG at the start of each panorama (one outer step).

    Recruitment (one shot) while ``learn`` is on: each image of the panorama
    recruits a signature (w ← d^g, g = 1), unless one already reaches ``reuse``
    (then that one is its signature; ``reuse: 1`` is the paper's: only a perfect
    recognition). The images are taken in order, each seeing those recruited before it.

    Outputs: ``ww`` MG (N_G, N_A); ``top`` / ``top_value`` (V, N_cxt) the read
    signatures of each image and their g; ``count`` N_G; ``evaluated`` the g_i
    computed this step; ``recruited`` this step.

    ``threshold`` RT > 0 passes the read g through LPMP's f^RT(g) = [g − RT]⁺/(1 − RT)
    (not in the paper): profile similarities of unrelated images sit near 0.8 and
    MG would be nearly the same everywhere. The networks use RT = 0.5, calibrated
    on experiment 1 (``scripts/context_variants.py``): with it the number of
    places learned from MG grows with the vigilance for the four descriptors.

    Cost: the N_cxt best g_i of an image are found exactly without computing every
    g_i (``context_kernels.gist_topk_row``): an L1 lower bound from block sums of
    32 components is computed for all N_G signatures (N_GD/32 terms each, a
    vectorised scan ~25× cheaper than eq. 1), then one from blocks of 8, and eq. 1
    only for the ~1 % the bounds cannot exclude. ``evaluated`` counts the g_i
    computed by eq. 1.

    Params: ``n_a`` N_A; ``sigma_azim`` σ_azim [deg]; ``n_cxt`` N_cxt; ``reuse``; ``threshold``.
    """

    params = {"n_a": _N_A, "sigma_azim": _SIGMA_AZIM, "n_cxt": _N_CXT,
              "reuse": Param(1.0, float, low=0, high=1,
                             doc="while learning, an image whose best g ≥ reuse reuses that signature"),
              "threshold": Param(0.0, float, low=0, high=1, open_high=True,
                                 doc="RT: the read g go through f^RT(g) = [g − RT]⁺/(1 − RT) (0: none)")}
    roles = {
        "descriptors": Input(required=True, ndim=2, dtype="float", doc="d^g of each image (V, N_GD)"),
        "mask": Input(ndim=1, dtype="number", doc="1 for the images of this panorama (V,)"),
        "azimuth": Input(ndim=1, dtype="float", doc="azimuth of each image (V,) [rad]"),
        "learn": Input(topologies=("modulation",), doc="> 0: learn the panorama's images"),
    }
    default_size = 4096
    state = ("prototypes",)
    memory = ("the gist signatures, recruited one-shot over the capacity with their block-sum bounds (kept "
              "beside them for the pruned search)")
    main_output = "ww"
    outputs = {
        "ww": Output("MG, the gist what–where map (N_G, N_A)", np.float32),
        "top": Output("the N_cxt read signatures of each image (V, N_cxt)", np.int64),
        "top_value": Output("their g (V, N_cxt)", np.float32),
        "count": Output("N_G, learned gist signatures", np.float32),
        "evaluated": Output("g_i computed by eq. 1 this step", np.float32),
        "recruited": Output("signatures recruited this step", np.float32),
    }

    def setup(self, inputs):
        v, d = inputs["descriptors"][0].shape
        self._v = int(v)
        self._setup_common(int(d))
        cap = self.n
        k = self.p.n_cxt
        self._X = np.zeros((self._v, int(d)), np.float32)
        self._mask = np.ones(self._v, np.float32)
        self._az = np.zeros(self._v, np.float64)
        self._top = np.zeros((self._v, k), np.int64)
        self._topv = np.zeros((self._v, k), np.float32)
        b, c = CK.GIST_BLOCK, CK.GIST_COARSE
        self._b, self._c = b, c
        nf = (int(d) + b - 1) // b
        self._pfine = np.zeros((cap, nf), np.float32)
        self._pcoarse = np.zeros(((nf + c - 1) // c, cap), np.float32)   # transposed: vectorised scan
        self._xfine = np.zeros((self._v, self._pfine.shape[1]), np.float32)
        self._xcoarse = np.zeros((self._v, self._pcoarse.shape[0]), np.float32)
        self._lb = np.zeros((self._v, cap), np.float32)
        self._bd = np.zeros(2 * k, np.float32)           # [the k best | the seeds' exact distances]
        self._bi = np.zeros(2 * k, np.int64)
        self._counters = np.zeros(2, np.int64)
        self.shape = (cap,)
        return {"ww": Port((cap, self.p.n_a), np.float32), "top": Port((self._v, k), np.int64),
                "top_value": Port((self._v, k), np.float32), "count": Port((1,), np.float32),
                "evaluated": Port((1,), np.float32), "recruited": Port((1,), np.float32)}

    def init(self):
        self._ww = self.out["ww"]

    def set_state(self, state):
        super().set_state(state)
        for i in range(self.active):                      # the block sums of the lower bound
            CK.gist_bounds_kernel(self.prototypes[i], self._b, self._c, self._pfine[i], self._xcoarse[0])
            self._pcoarse[:, i] = self._xcoarse[0]

    def step(self):
        p = self.p
        o = self.out
        self._reset_ww()
        self._X[...] = self.x("descriptors")
        if self.has_input("mask"):
            self._mask[:] = np.asarray(self.x("mask")).reshape(-1)
        if self.has_input("azimuth"):
            self._az[:] = np.asarray(self.x("azimuth"), np.float64).reshape(-1)
        learn = self.modulation("learn", 0.0) > 0.0
        before = self.active
        after = CK.gist_panorama_kernel(self.prototypes, self._pfine, self._pcoarse, before, self.capacity,
                                        self._X, self._mask, learn, float(p.reuse), p.n_cxt, self._b, self._c,
                                        self._xfine, self._xcoarse, self._lb, self._bd, self._bi, self._top,
                                        self._topv, self._counters)
        for _ in range(after - before):                   # the engine's bookkeeping of the recruits
            self.recruit()
        a = CK.azimuth_cells(self._az, p.n_a, self._sigma)
        self._n_touched = CK.mg_update_kernel(self._ww, self._top, self._topv, a, self._mask, float(p.threshold),
                                              self._touched, self._flag, self._n_touched)
        o["top"][...] = self._top
        o["top_value"][...] = self._topv
        o["count"][0] = self.active
        o["evaluated"][0] = float(self._counters[0])
        o["recruited"][0] = float(self._counters[1])

    @classmethod
    def example_inputs(cls, params, rng):
        return {"descriptors": [rng.random((4, 12), dtype=np.float32)],
                "azimuth": [rng.uniform(0, 6.28, 4).astype(np.float32)], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return 32


@register_group("place.cxt_landmarks")
class ContextLandmarks(_Signatures):
    """Landmark signatures l (local pathway), contextualised by the gist, and ML.

        l_i(t) = (1/N_cxt) Σ_{q=1}^{N_cxt} ( max^q_{k=1..N_G} (w_ik^G g_k(t)) ×
                 (1 − (1/N_LD) Σ_{j=1}^{N_LD} |w_ij^LD(t) − d_j^l(t)|) )               (3)
        dw_ij^LD/dt = d_j^l − w_ij^LD  (one shot),    dw_ik^G/dt = l_i(t) · g_k(t)     (4)
        ML(t) = max[(l ⊗ a), ML(t − dt)·(1 − R(t))]                                      (5)

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. IV, Tab. II. As the paper
    implements it, only the N_cxt best gist signatures of the PoI's image are read,
    and only the landmarks linked to one of them are computed (the others are 0):
    the number of landmarks evaluated per PoI is bounded by what N_cxt signatures
    carry, not by N_L — what keeps the cost constant (``evaluated`` counts them).

    Choices where the paper is silent: (i) eq. 4 in one shot: a landmark recruited
    (l = 1) gets w_ik^G = g_k for the N_cxt read signatures of its image (including
    the one recruited for that image, g = 1), and no others; (ii) the sum over q of
    the q-th maxima is averaged over the links the landmark has (|links_i| ≤ N_cxt)
    rather than N_cxt, so that a landmark learned while fewer than N_cxt signatures
    existed is not penalised for ever; (iii) a landmark just recruited takes the
    activity eq. 3 gives it with its new weights (similarity 1), so ML holds the same
    value at learning as on a perfect revisit. Without a ``context`` link, l_i is
    the plain similarity (the LPMP and Stack variants); with a ``global`` link, d^l
    is the concatenation [d^l, d^g of the PoI's image] (Stack_L, sect. VII-A).

    The W-W merging of a PoI takes its ``interpretations`` most active computed
    landmarks (LPMP's competition: a couple "visual signature – azimuth where it was
    observed"; the max of eq. 5 over every computed landmark and every PoI would make
    ML nearly uniform, every landmark reaching ~0.9 on one of 75 PoIs). A PoI that
    recruits a landmark enters ML through it alone.

    (iv) Fan-out (not in the paper): a gist signature links to at most ``fanout`` =
    F landmarks, its F strongest w_ik^G (a weaker link is pruned: w_ik^G = 0 on both
    sides). On a route the robot revisits, an old signature keeps being read and
    would gather the landmarks of every later image that reads it, so that the
    landmarks computed per PoI would grow with the route; with F they are at most
    N_cxt · F (the constant cost the paper claims). F = 64 never binds on the
    74-panorama protocol of the experiments.

    The whole panorama is one numba call (``context_kernels.landmarks_panorama_kernel``).

    Recruitment while ``learn`` is on: each valid PoI recruits a landmark unless one
    reaches ``reuse`` (1: only a perfect recognition, the paper's). Outputs:
    ``ww`` ML (N_L, N_A); ``count`` N_L; ``evaluated`` landmarks computed this step
    (all PoIs); ``recruited``.

    Params: ``n_a``; ``sigma_azim`` [deg]; ``n_cxt``; ``reuse``; ``threshold``;
    ``interpretations``; ``gist_capacity``; ``fanout`` F.
    """

    params = {"n_a": _N_A, "sigma_azim": _SIGMA_AZIM, "n_cxt": _N_CXT,
              "reuse": Param(1.0, float, low=0, high=1,
                             doc="while learning, a PoI whose best similarity ≥ reuse reuses that landmark"),
              "threshold": Param(0.0, float, low=0, high=1, open_high=True,
                                 doc="recognition threshold RT: the similarity goes through "
                                     "f^RT(s) = [s − RT]⁺/(1 − RT) (0: none, the paper's eq. 3)"),
              "gist_capacity": Param(4096, int, low=1, doc="size of the gist group feeding `context`"),
              "fanout": Param(64, int, low=1,
                              doc="F, landmarks a gist signature links to at most (its F strongest "
                                  "w_ik^G; not in the paper: bounds the landmarks computed per PoI by "
                                  "N_cxt·F, the constant cost)"),
              "interpretations": Param(1, int, low=1,
                                       doc="landmarks per PoI entering ML: the most active (LPMP's "
                                           "competition; 000_561db3bc90fe481a.txt Tab. 1 'Nb. Int.')")}
    roles = {
        "descriptors": Input(required=True, ndim=2, dtype="float", doc="d^l of each PoI (P, N_LD) (rhotheta)"),
        "mask": Input(ndim=1, dtype="number", doc="1 for the valid PoIs (P,)"),
        "azimuth": Input(ndim=1, dtype="float", doc="azimuth of each PoI (P,) [rad]"),
        "view": Input(ndim=1, dtype="number", doc="image of each PoI (P,) (needed with context / global)"),
        "context": Input(ndim=2, dtype="number", doc="read gist signatures of each image (V, N_cxt) (cxt_gist.top)"),
        "context_value": Input(ndim=2, dtype="float", doc="their g (V, N_cxt) (cxt_gist.top_value)"),
        "global": Input(ndim=2, dtype="float", doc="Stack_L: d^g of each image (V, N_GD), concatenated to d^l"),
        "learn": Input(topologies=("modulation",), doc="> 0: learn the panorama's PoIs"),
    }
    default_size = 16384
    state = ("prototypes", "lnk_g", "lnk_w", "lnk_n", "fan_l", "fan_w", "fan_n")
    memory = ("the landmark prototypes and their links to the gist signatures (eq. 3): sparse lists no link "
              "type holds")
    main_output = "ww"
    outputs = {
        "ww": Output("ML, the landmark what–where map (N_L, N_A)", np.float32),
        "count": Output("N_L, learned landmarks", np.float32),
        "evaluated": Output("landmarks computed this step (all PoIs)", np.float32),
        "recruited": Output("landmarks recruited this step", np.float32),
    }

    def setup(self, inputs):
        p, n_ld = inputs["descriptors"][0].shape
        self._p = int(p)
        self._use_context = bool(inputs.get("context"))
        if self._use_context and not inputs.get("context_value"):
            raise BuildError(f"group '{self.name}': a `context` link needs a `context_value` link too "
                             f"(cxt_gist.top and cxt_gist.top_value)")
        self._stack = bool(inputs.get("global"))
        if (self._use_context or self._stack) and not inputs.get("view"):
            raise BuildError(f"group '{self.name}': `context` / `global` need a `view` link "
                             f"(the image of each PoI, cxt_focus.view)")
        n_gd = int(inputs["global"][0].shape[1]) if self._stack else 0
        if self._use_context:
            shp = inputs["context"][0].shape
            self._n_g = None           # gist capacity: learned from the max index seen
            self._kc = int(shp[1]) if shp is not None else self.p.n_cxt
        else:
            self._kc = self.p.n_cxt
        d = int(n_ld) + n_gd
        self._setup_common(d)
        cap = self.n
        kc = self._kc
        self.lnk_g = np.zeros((cap, kc), np.int64)
        self.lnk_w = np.zeros((cap, kc), np.float32)
        self.lnk_n = np.zeros(cap, np.int64)
        self._gcap = int(self.p.gist_capacity)
        fo = int(self.p.fanout)
        self.fan_l = np.zeros((self._gcap if self._use_context else 1, fo), np.int64)
        self.fan_w = np.zeros(self.fan_l.shape, np.float32)
        self.fan_n = np.zeros(self.fan_l.shape[0], np.int64)
        self._res = np.zeros(4, np.int64)
        self._G0 = np.zeros((1, max(n_gd, 1)), np.float32)
        self._view0 = np.zeros(self._p, np.int64)
        self._top0 = np.full((1, kc), -1, np.int64)
        self._topv0 = np.zeros((1, kc), np.float32)
        self._gval = np.zeros(self._gcap, np.float32)
        self._stamp = np.zeros(cap, np.int64)
        self._stamp_id = 0
        self._x = np.zeros(d, np.float32)
        self._n_ld = int(n_ld)
        self._mask = np.ones(self._p, np.float32)
        self._az = np.zeros(self._p, np.float64)
        self._cand_i = np.zeros(cap, np.int64)
        self._cand_l = np.zeros(cap, np.float32)
        self._cand_s = np.zeros(cap, np.float32)
        self.shape = (cap,)
        return {"ww": Port((cap, self.p.n_a), np.float32), "count": Port((1,), np.float32),
                "evaluated": Port((1,), np.float32), "recruited": Port((1,), np.float32)}

    def init(self):
        self._ww = self.out["ww"]

    def _grow_gist(self, k):
        if k >= self._gcap:
            raise BuildError(f"group '{self.name}': gist signature {k} beyond gist_capacity={self._gcap} "
                             f"(set it to the gist group's size)")

    def step(self):
        p = self.p
        o = self.out
        self._reset_ww()
        X = self.x("descriptors")
        if X.dtype != np.float32 or not X.flags.c_contiguous:
            X = np.ascontiguousarray(X, np.float32)
        if self.has_input("mask"):
            self._mask[:] = np.asarray(self.x("mask")).reshape(-1)
        if self.has_input("azimuth"):
            self._az[:] = np.asarray(self.x("azimuth"), np.float64).reshape(-1)
        view = (np.asarray(self.x("view")).reshape(-1).astype(np.int64)
                if self.has_input("view") else self._view0)
        G = np.ascontiguousarray(self.x("global"), np.float32) if self._stack else self._G0
        if self._use_context:
            top = np.ascontiguousarray(self.x("context"), np.int64)
            topv = np.ascontiguousarray(self.x("context_value"), np.float32)
            mx = int(top.max()) if top.size else -1
            if mx >= 0:
                self._grow_gist(mx)
        else:
            top, topv = self._top0, self._topv0
        learn = self.modulation("learn", 0.0) > 0.0
        a_all = CK.azimuth_cells(self._az, p.n_a, self._sigma)
        before = self.active
        r = self._res
        after = CK.landmarks_panorama_kernel(
            self.prototypes, before, self.capacity, X, G, view, self._mask, self._n_ld, self._use_context,
            self._stack, top, topv, self.fan_l, self.fan_w, self.fan_n, self.lnk_g, self.lnk_w, self.lnk_n,
            self._gval, self._stamp, self._stamp_id, float(p.threshold), learn, float(p.reuse),
            int(p.interpretations), a_all, self._ww, self._touched, self._flag, self._n_touched, self._x,
            self._cand_i, self._cand_l, self._cand_s, r)
        self._stamp_id = int(r[2])
        self._n_touched = int(r[3])
        for _ in range(after - before):                   # the engine's bookkeeping of the recruits
            self.recruit()
        o["count"][0] = self.active
        o["evaluated"][0] = float(r[0])
        o["recruited"][0] = float(r[1])

    @classmethod
    def example_inputs(cls, params, rng):
        return {"descriptors": [rng.random((6, 10), dtype=np.float32)],
                "azimuth": [rng.uniform(0, 6.28, 6).astype(np.float32)], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return 64


# ============================================================================ categories
@register_group("place.cxt_categories")
class ContextCategories(Group):
    """Contexts c (eq. 6) or contextualised places p (eq. 7): categories of W-W patterns.

        c_i(t) = 1 − (1/(ρ_MG N_MG)) Σ_{j=1}^{ρ_MG N_MG} max^q |w_ij^MG(t) − m_j^g(t)|                 (6)
        p_i(t) = (1/N_cxt) Σ_{q=1}^{N_cxt} H( max^q_{k=1..N_C} (w_ik^C c_k(t)) ) ×
                 (1 − (1/(ρ_ML N_ML)) Σ_{h=1}^{ρ_ML N_ML} max^h |w_ij^ML(t) − m_j^l(t)|)             (7)
        dw_ij/dt = m_j − w_ij (one shot),   dw_ik^C/dt = p_i · c_k                       (as (2), (4))

    ``../shared/papers/002_6d8cf0c345f63bc2.txt`` sect. IV and Tab. II (ρ_M = 0.33,
    N_cxt = 7), shared vigilance v (sect. IV: "whenever none of the learned places
    activities is greater than a vigilance level v, new categories (signatures,
    contexts and places) and associations are learned").

    Reading: ρ_M is "the ratio of the W-W pattern used to code for a place that is
    necessary and sufficient in order to recognize it" (robustness to occlusion): the
    sum runs over the ⌈ρ_M W_i⌉ best-matching couples (smallest |w − m|) among the
    W_i couples the cell learned (its non-zero afferents; couples below ``prune``
    × the pattern's max are not kept: the pruning of weak links — an absent couple
    of weight w costs only w in |w − m|, so the tails of the azimuth diffusion would
    match everywhere and make every place recognised everywhere). With a ``context`` link (the N_cxt
    best contexts of a ``cxt_categories`` group), only the cells linked to one of
    them are computed — the others are 0 — and the Heaviside term counts the cell's
    linked contexts among the read ones; as for the landmarks the sum over q is
    averaged over the cell's links (≤ N_cxt) so that an in-context cell has the
    factor 1 (the paper's stated purpose of H: same dynamics, same vigilance).
    Stack_P: several ``in`` links are concatenated (MG then ML).

    Recruitment while ``learn`` is on (and ``learning``): one cell, w ← m (couples
    > prune · max m), linked to the read contexts (w^C = c_k > 0 → H = 1); it is at 1 at
    once. ``novel`` = 1 when no cell reaches the vigilance (fed back with delay 1
    into ``place.learn_signal``: the next panorama learns). ``top`` the N_cxt best
    cells (for a downstream group's context). ``evaluated`` counts the cells computed.

    Cost: without a ``context`` link (the contexts of Cxt_LP / Cxt_P, and every
    variant's places but Cxt_LP's / Cxt_P's) eq. 6 is computed for every learned cell
    (a numba scan with an in-place selection of the ⌈ρ_M W_i⌉ best couples, ~1 µs
    per cell): linear in N_C, as in the paper, where only the local pathway is
    restricted by N_cxt. With one, only the cells linked to the read contexts.

    Params: ``rho_m`` ρ_M; ``n_cxt`` N_cxt; ``vigilance`` v (runtime); ``learning``
    (runtime: false during exploration); ``prune``.
    """

    params = {
        "rho_m": Param(0.33, float, low=0, high=1, open_low=True, doc="ρ_M, ratio of required W-W couples (Tab. II)"),
        "n_cxt": _N_CXT,
        "vigilance": Param(0.8, float, low=0, high=1, runtime=True, doc="v: novel when the best cell is below"),
        "learning": Param(True, bool, runtime=True, doc="false: no novelty, no recruitment (exploration)"),
        "max_couples": Param(1024, int, low=1, doc="capacity of a cell's pattern (the strongest kept)"),
        "context_capacity": Param(1024, int, low=1, doc="size of the group feeding `context`"),
        "prune": Param(0.5, float, low=0, high=1,
                       doc="learned couples with w ≤ prune · max(m) are not kept (pruned links)"),
    }
    roles = {
        "in": Input(required=True, multiple=True, ndim=(1, 2), dtype="float",
                    doc="W-W map(s) MG / ML (N, N_A); several are concatenated (Stack_P)"),
        "context": Input(ndim=1, dtype="number", doc="the N_cxt best contexts (a cxt_categories' `top`)"),
        "learn": Input(topologies=("modulation",), doc="> 0: recruit a cell"),
    }
    recruits = True
    default_size = 1024
    state = ("ptr", "pat_j", "pat_w", "cl_k", "cl_n", "head", "ent_c", "ent_next", "n_ent")
    memory = ("the learned W-W patterns of the places and their contexts, as sparse pruned lists (a dense "
              "one_to_all would be N_cat × N_L·N_A)")
    outputs = {
        "out": Output("c_i (contexts) or p_i (places)", np.float32),
        "winner": Output("best cell (−1: none)", np.int64),
        "best": Output("its activity", np.float32),
        "novel": Output("1 when no cell reaches the vigilance", np.float32),
        "recruited": Output("a cell was recruited", np.bool_),
        "count": Output("learned cells", np.float32),
        "top": Output("the N_cxt best cells (−1: none)", np.int64),
        "top_value": Output("their activity", np.float32),
        "evaluated": Output("cells computed this step", np.float32),
    }

    def setup(self, inputs):
        sizes = [int(np.prod(i.shape)) for i in inputs["in"]]
        self._sizes = sizes
        self._m = np.zeros(sum(sizes), np.float32)
        cap = self.n
        k = self.p.n_cxt
        self._use_context = bool(inputs.get("context"))
        self.ptr = np.zeros(cap + 1, np.int64)
        mc = int(self.p.max_couples)
        self.pat_j = np.zeros(cap * mc, np.int64)
        self.pat_w = np.zeros(cap * mc, np.float32)
        self.cl_k = np.zeros((cap, k), np.int64)
        self.cl_n = np.zeros(cap, np.int64)
        self.head = np.full(int(self.p.context_capacity), -1, np.int64)
        self.ent_c = np.zeros(cap * k, np.int64)
        self.ent_next = np.zeros(cap * k, np.int64)
        self.n_ent = np.int64(0)
        self._intop = np.zeros(self.head.size, np.bool_)
        self._stamp = np.zeros(cap, np.int64)
        self._stamp_id = 0
        self._cells = np.zeros(cap, np.int64)
        self._factor = np.zeros(cap, np.float64)
        self._all = np.arange(cap, dtype=np.int64)
        self._scratch = np.zeros(mc, np.float32)
        return {"out": Port(self.shape), "winner": Port((1,), np.int64), "best": Port((1,), np.float32),
                "novel": Port((1,), np.float32), "recruited": Port((1,), np.bool_),
                "count": Port((1,), np.float32), "top": Port((k,), np.int64), "top_value": Port((k,), np.float32),
                "evaluated": Port((1,), np.float32)}

    def _grow_head(self, k):
        if k >= self.head.size:
            raise BuildError(f"group '{self.name}': context {k} beyond context_capacity={self.head.size} "
                             f"(set it to the context group's size)")

    def _gather(self):
        o = 0
        for link, n in zip(self.inputs["in"], self._sizes):
            self._m[o:o + n] = link.x.reshape(-1)
            o += n

    def step(self):
        p = self.p
        o = self.out
        out = o["out"].reshape(-1)
        self._gather()
        out[:] = 0.0
        n = self.active
        if self._use_context:
            top = np.asarray(self.x("context"), np.int64).reshape(-1)
            mx = int(top.max()) if top.size else -1
            if mx >= 0:
                self._grow_head(mx)
            self._stamp_id += 1
            nc = CK.context_candidates_kernel(top, self.head, self.ent_c, self.ent_next, self._stamp,
                                              self._stamp_id, self.cl_k, self.cl_n, self._intop,
                                              self._cells, self._factor)
            cells = self._cells[:nc]
            CK.category_kernel(self.ptr, self.pat_j, self.pat_w, self._m, float(p.rho_m), cells, nc,
                               self._scratch, out)
            out[cells] *= self._factor[:nc]
        else:
            nc = n
            CK.category_kernel(self.ptr, self.pat_j, self.pat_w, self._m, float(p.rho_m), self._all, n,
                               self._scratch, out)
        winner = int(np.argmax(out[:n])) if n else -1
        best = float(out[winner]) if n else 0.0
        novel = p.learning and (n == 0 or best < p.vigilance)
        o["recruited"][0] = False
        if p.learning and self.modulation("learn", 0.0) > 0.0:
            k = self._learn(top if self._use_context else None)
            if k >= 0:
                out[k] = 1.0
                winner, best, novel = k, 1.0, False
                o["recruited"][0] = True
        o["novel"][0] = 1.0 if novel else 0.0
        o["winner"][0] = winner
        o["best"][0] = best
        o["count"][0] = self.active
        o["evaluated"][0] = nc
        kk = p.n_cxt
        o["top"][:] = -1
        o["top_value"][:] = 0.0
        if self.active:
            act = out[:self.active]
            m = min(kk, act.size)
            idx = np.argpartition(-act, m - 1)[:m] if m < act.size else np.arange(act.size)
            idx = idx[np.lexsort((idx, -act[idx]))]
            idx = idx[act[idx] > 0]
            o["top"][:idx.size] = idx
            o["top_value"][:idx.size] = act[idx]

    def _learn(self, top) -> int:
        k = self.recruit()
        if k < 0:
            return -1
        mx = float(self._m.max()) if self._m.size else 0.0
        j = np.flatnonzero(self._m > max(self.p.prune * mx, 1e-6))
        mc = int(self.p.max_couples)
        if j.size > mc:                                   # keep the strongest couples
            j = np.sort(j[np.argsort(-self._m[j], kind="stable")[:mc]])
        s = int(self.ptr[k])
        e = s + j.size
        self.pat_j[s:e] = j
        self.pat_w[s:e] = self._m[j]
        self.ptr[k + 1] = e
        if top is not None:
            ks = top[top >= 0]
            nl = ks.size
            self.cl_k[k, :nl] = ks
            self.cl_n[k] = nl
            e0 = int(self.n_ent)
            for q, c in enumerate(ks):
                self._grow_head(int(c))
                self.ent_c[e0 + q] = k
                self.ent_next[e0 + q] = self.head[c]
                self.head[c] = e0 + q
            self.n_ent = np.int64(e0 + nl)
        return k

    @classmethod
    def example_inputs(cls, params, rng):
        return {"in": [rng.random((8, 5), dtype=np.float32)], "learn": [np.ones(1, np.float32)]}

    @classmethod
    def example_links(cls):
        return {"learn": {"type": "modulation"}}

    @classmethod
    def example_size(cls):
        return 16
