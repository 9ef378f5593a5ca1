"""RatSLAM's visual front end: view-template preprocessing and scanline
intensity-profile visual odometry.

Follows the OpenRatSLAM lineage (Ball, Heath, Wiles, Wyeth, Corke, Milford,
"OpenRatSLAM: an open source brain-based SLAM system", Autonomous Robots 34,
2013; files ``local_view_match.cpp`` and ``visual_odometry.cpp``, whose
parameter names we keep in the docs), which is the RatSLAM of the PCNN–CANN
paper ``../shared/papers/004_2e60a4223700f367.txt`` (its "traditional RatSLAM"
baseline; local view cells, path integration sections).

- Template: crop → block means → optional global normalisation → optional
  patch normalisation; its column means are the 1-D intensity profile.
- Odometry: the column profile of a crop of the current and the previous frame
  are compared at every shift s in (−max_shift, max_shift) by the mean
  absolute difference over their overlap; the best shift is the rotation
  (v_rot = s·fov/width·hz, rad/s) and the remaining difference the
  translation (v_trans = min_diff·vtrans_scaling, clipped to vtrans_max).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group


# ------------------------------------------------------------ image helpers
def grey_float(image: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Grey float32 image in [0, 1] from (H, W) or (H, W, 3), uint8 (/255) or float (as given)."""
    img = image.mean(axis=2) if image.ndim == 3 else image
    np.copyto(out, img, casting="unsafe")
    if image.dtype == np.uint8:
        out *= np.float32(1.0 / 255.0)
    return out


def resolve_crop(crop, h: int, w: int, what: str) -> tuple[int, int, int, int]:
    """``[x_min, x_max, y_min, y_max]`` with −1 meaning the image border (OpenRatSLAM's
    ``image_crop_*``), checked against an (h, w) image."""
    x0, x1, y0, y1 = (int(c) for c in crop)
    x1 = w if x1 == -1 else x1
    y1 = h if y1 == -1 else y1
    if not (0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h):
        raise BuildError(f"{what}: crop [x_min, x_max, y_min, y_max] = {list(crop)} does not fit "
                         f"a {w}×{h} image (need 0 ≤ x_min < x_max ≤ {w}, 0 ≤ y_min < y_max ≤ {h}; "
                         f"−1 = the border)")
    return x0, x1, y0, y1


# ----------------------------------------------------------------- kernels
@njit(nogil=True, cache=True)
def block_mean_kernel(img, x0, y0, bx, by, out):
    """out[r, c] = mean of img[y0 + r·by : y0 + (r+1)·by, x0 + c·bx : x0 + (c+1)·bx]."""
    ny, nx = out.shape
    inv = 1.0 / (bx * by)
    for r in range(ny):
        for c in range(nx):
            acc = 0.0
            for y in range(y0 + r * by, y0 + (r + 1) * by):
                for x in range(x0 + c * bx, x0 + (c + 1) * bx):
                    acc += img[y, x]
            out[r, c] = acc * inv


def block_mean_reference(img, x0, y0, bx, by, nx, ny):
    sub = np.asarray(img, np.float64)[y0:y0 + ny * by, x0:x0 + nx * bx]
    return sub.reshape(ny, by, nx, bx).mean(axis=(1, 3)).astype(np.float32)


@njit(nogil=True, cache=True)
def patch_normalise_kernel(src, radius, min_std, out):
    """OpenRatSLAM patch normalisation: each pixel minus the mean, over the std, of
    its (2r+1)² patch (borders clamped), mapped by (z + 3)/6 and clipped to [0, 1];
    0.5 where the patch std is below ``min_std``."""
    ny, nx = src.shape
    n = (2 * radius + 1) * (2 * radius + 1)
    for y in range(ny):
        for x in range(nx):
            s = 0.0
            for py in range(y - radius, y + radius + 1):
                cy = min(max(py, 0), ny - 1)
                for px in range(x - radius, x + radius + 1):
                    cx = min(max(px, 0), nx - 1)
                    s += src[cy, cx]
            mean = s / n
            v = 0.0
            for py in range(y - radius, y + radius + 1):
                cy = min(max(py, 0), ny - 1)
                for px in range(x - radius, x + radius + 1):
                    cx = min(max(px, 0), nx - 1)
                    d = src[cy, cx] - mean
                    v += d * d
            std = math.sqrt(v / n)
            if std < min_std or std == 0.0:
                out[y, x] = 0.5
            else:
                z = ((src[y, x] - mean) / std + 3.0) / 6.0
                out[y, x] = min(1.0, max(0.0, z))


def patch_normalise_reference(src, radius, min_std):
    src = np.asarray(src, np.float64)
    ny, nx = src.shape
    pad = np.pad(src, radius, mode="edge")
    k = 2 * radius + 1
    win = np.lib.stride_tricks.sliding_window_view(pad, (k, k))      # (ny, nx, k, k)
    mean = win.mean(axis=(2, 3))
    std = np.sqrt(((win - mean[..., None, None]) ** 2).mean(axis=(2, 3)))
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.clip(((src - mean) / std + 3.0) / 6.0, 0.0, 1.0)
    z[(std < min_std) | (std == 0)] = 0.5
    return z.astype(np.float32)


@njit(nogil=True, cache=True)
def profile_shift_kernel(cur, prev, max_shift):
    """Best alignment of two intensity profiles (OpenRatSLAM ``visual_odo``).

    For each s in [0, max_shift): mean |cur[k] − prev[k+s]| over the overlap
    (content moved by −s), then mean |cur[k+s] − prev[k]| (moved by +s), keeping
    the first strict minimum. Returns ``(shift, min_diff)``."""
    n = cur.shape[0]
    best = 1e300
    shift = 0
    for s in range(max_shift):
        acc = 0.0
        for k in range(n - s):
            acc += abs(cur[k] - prev[k + s])
        acc /= n - s
        if acc < best:
            best = acc
            shift = -s
    for s in range(max_shift):
        acc = 0.0
        for k in range(n - s):
            acc += abs(cur[k + s] - prev[k])
        acc /= n - s
        if acc < best:
            best = acc
            shift = s
    return shift, best


def profile_shift_reference(cur, prev, max_shift):
    cur = np.asarray(cur, np.float64)
    prev = np.asarray(prev, np.float64)
    n = cur.size
    cands = []
    for s in range(max_shift):
        cands.append((np.abs(cur[:n - s] - prev[s:]).mean(), -s))
    for s in range(max_shift):
        cands.append((np.abs(cur[s:] - prev[:n - s]).mean(), s))
    diffs = np.array([c[0] for c in cands])
    i = int(np.argmin(diffs))            # first minimum, like the strict '<' of the kernel
    return cands[i][1], float(diffs[i])


# ------------------------------------------------------------------ groups
_CROP_DOC = "[x_min, x_max, y_min, y_max] in pixels, −1 = the image border"


@register_group("vision.template")
class ViewTemplate(Group):
    """RatSLAM view template (OpenRatSLAM ``LocalViewMatch::convert_view_to_view_template``).

    V[r, c] = mean of the crop's block (r, c), block = ⌊crop/size⌋ pixels (the
    remainder at the right/bottom is dropped, as in OpenRatSLAM); intensities in
    [0, 1]. With ``normalisation`` = ν > 0: V ← clip(V·ν/mean(V), 0, 1)
    (``vt_normalisation``). With ``patch_normalise`` = r > 0: V ← clip(((V − μ_p)/σ_p
    + 3)/6, 0, 1) over the (2r+1)² patch p of each pixel, 0.5 where σ_p <
    ``min_patch_std`` (``vt_patch_normalise``, ``vt_min_patch_normalisation_std``).
    Outputs the template, its column-mean profile P[c] = mean_r V[r, c] (the 1-D
    scanline profile; with size [n, 1] it is the template) and its mean
    (OpenRatSLAM's fast rejection of templates in the matcher).

    RatSLAM of ``../shared/papers/004_2e60a4223700f367.txt`` (local view cells), in
    the OpenRatSLAM implementation. Defaults: the New College configuration
    (60×10 template, patch radius 2).
    """

    params = {
        "crop": Param([0, -1, 0, -1], list, item=int, length=4, low=-1, unit="px", doc=_CROP_DOC),
        "size": Param([60, 10], list, item=int, length=2, low=1, unit="px",
                      doc="[template_x_size, template_y_size]"),
        "normalisation": Param(0.0, float, low=0,
                               doc="vt_normalisation: scale to this mean intensity (0 = off)"),
        "patch_normalise": Param(2, int, low=0, unit="px", doc="vt_patch_normalise: patch radius (0 = off)"),
        "min_patch_std": Param(0.0, float, low=0, doc="vt_min_patch_normalisation_std"),
    }
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="number",
                            doc="grey image (H, W) or (H, W, 3); uint8 or float in [0, 1]")}
    outputs = {
        "out": Output("view template V (size_y, size_x) in [0, 1]", np.float32),
        "profile": Output("column intensity profile P[c] = mean_r V[r, c] of the template", np.float32),
        "mean": Output("mean of the template", np.float32),
    }
    main_output = "out"

    def setup(self, inputs):
        shape = inputs["image"][0].shape
        h, w = shape[:2]
        what = f"group '{self.name}' (vision.template)"
        self._crop = resolve_crop(self.p.crop, h, w, what)
        x0, x1, y0, y1 = self._crop
        nx, ny = self.p.size
        bx, by = (x1 - x0) // nx, (y1 - y0) // ny
        if bx < 1 or by < 1:
            raise BuildError(f"{what}: template size {nx}×{ny} is larger than the crop "
                             f"{x1 - x0}×{y1 - y0}")
        self._blocks = (bx, by)
        self.shape = (ny, nx)
        self._grey = np.zeros((h, w), np.float32)
        self._raw = np.zeros((ny, nx), np.float32)
        return {"out": Port((ny, nx), np.float32), "profile": Port((nx,), np.float32),
                "mean": Port((1,), np.float32)}

    def step(self):
        img = grey_float(self.x("image"), self._grey)
        x0, _, y0, _ = self._crop
        bx, by = self._blocks
        v = self.out["out"]
        p = self.p
        block_mean_kernel(img, x0, y0, bx, by, self._raw if p.patch_normalise > 0 else v)
        if p.patch_normalise > 0:
            src = self._raw
            if p.normalisation > 0:
                _global_normalise(src, p.normalisation)
            patch_normalise_kernel(src, p.patch_normalise, p.min_patch_std, v)
        elif p.normalisation > 0:
            _global_normalise(v, p.normalisation)
        v.mean(axis=0, out=self.out["profile"])
        self.out["mean"][0] = v.mean()

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((32, 64), dtype=np.float32)]}


def _global_normalise(v: np.ndarray, target_mean: float) -> None:
    m = float(v.mean())
    if m > 0:
        v *= np.float32(target_mean / m)
    np.clip(v, 0.0, 1.0, out=v)


@register_group("vision.scanline_odometry")
class ScanlineOdometry(Group):
    """Scanline intensity-profile visual odometry (OpenRatSLAM ``VisualOdometry``;
    Milford & Wyeth, "Mapping a suburb with a single camera using a biologically
    inspired SLAM system", IEEE T-RO 24(5), 2008).

    P_t[c] = mean over the crop's rows of I_t[·, c] (intensities in [0, 1])
    d(s) = mean_k |P_t[k] − P_{t−1}[k + s]| (s ≤ 0), mean_k |P_t[k + s] − P_{t−1}[k]| (s ≥ 0),
           over the overlap, |s| < max_shift
    s* = argmin d(s);  v_rot = s*·(fov/W)·hz·π/180 [rad/s] (W the image width)
    v_trans = min(d_trans(s*_trans)·vtrans_scaling, vtrans_max) [m/s]

    where the translation uses its own crop (``vtrans_*``, usually the ground in
    front of the robot) and the rotation another (``vrot_*``, the far field).
    A positive v_rot means the scene moved to larger x (the camera turned to
    its left). Outputs ``out`` = [v_trans, v_rot], the shift and the residual.
    The first frame has no predecessor and outputs zeros (OpenRatSLAM compares
    it with an empty profile). RatSLAM path integration of
    ``../shared/papers/004_2e60a4223700f367.txt``; defaults are OpenRatSLAM's.
    """

    params = {
        "vtrans_crop": Param([0, -1, 0, -1], list, item=int, length=4, low=-1, unit="px",
                             doc="translation profile crop " + _CROP_DOC),
        "vrot_crop": Param([0, -1, 0, -1], list, item=int, length=4, low=-1, unit="px",
                           doc="rotation profile crop " + _CROP_DOC),
        "camera_fov_deg": Param(50.0, float, low=0, high=360, open_low=True, unit="deg",
                                doc="horizontal field of view of the camera"),
        "camera_hz": Param(10.0, float, low=0, open_low=True, unit="Hz", doc="frame rate"),
        "vtrans_scaling": Param(100.0, float, low=0, unit="m/s per unit difference",
                                doc="translation speed per unit of mean profile difference"),
        "vtrans_max": Param(20.0, float, low=0, unit="m/s", doc="translation speed clip"),
        "max_shift": Param(40, int, low=1, unit="px", doc="profile shifts searched, each direction (slen)"),
    }
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="number",
                            doc="grey image (H, W) or (H, W, 3); uint8 or float in [0, 1]")}
    outputs = {
        "out": Output("[v_trans m/s, v_rot rad/s]", np.float32),
        "shift": Output("rotation profile shift s* [px]", np.int32),
        "residual": Output("translation profile difference at its best shift", np.float32),
    }
    state = ("prev_trans", "prev_rot", "has_prev")
    main_output = "out"

    def setup(self, inputs):
        shape = inputs["image"][0].shape
        h, w = shape[:2]
        what = f"group '{self.name}' (vision.scanline_odometry)"
        self._ct = resolve_crop(self.p.vtrans_crop, h, w, what + " vtrans_crop")
        self._cr = resolve_crop(self.p.vrot_crop, h, w, what + " vrot_crop")
        for crop, name in ((self._ct, "vtrans_crop"), (self._cr, "vrot_crop")):
            if self.p.max_shift >= crop[1] - crop[0]:
                raise BuildError(f"{what}: max_shift = {self.p.max_shift} must be smaller than the "
                                 f"{name} width {crop[1] - crop[0]} px")
        self._width = w
        self.shape = (2,)
        self._grey = np.zeros((h, w), np.float32)
        self.prev_trans = np.zeros(self._ct[1] - self._ct[0], np.float32)
        self.prev_rot = np.zeros(self._cr[1] - self._cr[0], np.float32)
        self._cur_trans = np.zeros_like(self.prev_trans)
        self._cur_rot = np.zeros_like(self.prev_rot)
        self.has_prev = np.zeros((), np.bool_)
        return {"out": Port((2,), np.float32), "shift": Port((1,), np.int32),
                "residual": Port((1,), np.float32)}

    def step(self):
        img = grey_float(self.x("image"), self._grey)
        column_profile(img, self._ct, self._cur_trans)
        column_profile(img, self._cr, self._cur_rot)
        out = self.out["out"]
        if not self.has_prev:
            out[:] = 0.0
            self.out["shift"][0] = 0
            self.out["residual"][0] = 0.0
        else:
            _, diff = profile_shift_kernel(self._cur_trans, self.prev_trans, self.p.max_shift)
            shift, _ = profile_shift_kernel(self._cur_rot, self.prev_rot, self.p.max_shift)
            p = self.p
            out[0] = min(diff * p.vtrans_scaling, p.vtrans_max)
            out[1] = shift * p.camera_fov_deg / self._width * p.camera_hz * math.pi / 180.0
            self.out["shift"][0] = shift
            self.out["residual"][0] = diff
        self.prev_trans[:] = self._cur_trans
        self.prev_rot[:] = self._cur_rot
        self.has_prev[...] = True

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((32, 64), dtype=np.float32)]}


def column_profile(img: np.ndarray, crop, out: np.ndarray) -> np.ndarray:
    """Mean over the crop's rows of each of its columns (OpenRatSLAM's one-row template)."""
    x0, x1, y0, y1 = crop
    img[y0:y1, x0:x1].mean(axis=0, out=out)
    return out


__all__ = ["ViewTemplate", "ScanlineOdometry", "block_mean_kernel", "block_mean_reference",
           "patch_normalise_kernel", "patch_normalise_reference", "profile_shift_kernel",
           "profile_shift_reference", "column_profile", "grey_float", "resolve_crop"]
