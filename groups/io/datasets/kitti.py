"""``io.kitti``: a KITTI odometry sequence — left grey images, poses, calibration.

Layout (``kitti_excerpts/SOURCE.txt``): ``<seq>/image_l/NNNNNN.png`` (or KITTI's
``image_0``), ``<seq>/poses.txt`` — one line of 12 floats per image, the
row-major 3×4 [R | t] of camera 0 in the frame of camera 0 at the first image
(x right, y down, z forward, metres) — and ``<seq>/calib.txt`` — 3×4 projection
matrices, labelled ``P0: …`` in KITTI's own files, unlabelled (P0, P1, … in
order) in the staged excerpts, which hold only P0 and P1. ``times.txt`` (one
time per image) is used when present, else 10 Hz.

Planar pose on the ground: forward z → x, left (−x) → y, and the yaw of the
optical axis, θ = atan2(−R₀₂, R₂₂), so that (x, y, θ) follows the repository's
convention (θ counter-clockwise from x). ``delta``/``odometry`` are the planar
increments between consecutive poses (:func:`~.kinematics.increments_from_poses`)
and their rates; ``pose_matrix`` is the full 4×4 pose (float64);
``intrinsics`` = [f_x, f_y, c_x, c_y] of P0 in pixels, scaled with ``size``.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosim import BuildError, Output, Param, Port, register_group
from neurosim.data import data_path

from .base import SequenceSource
from .image_folder import IMAGE_PARAMS, ImageSequence, header_size, list_images
from .kinematics import increments_from_poses, rates_from_increments
from .parsing import parse_numeric, read_lines, require_dir

POSES_WHAT = "KITTI poses: 12 floats per line, the row-major 3×4 [R|t] of each image"
CALIB_WHAT = "KITTI calibration: lines 'P0: 12 floats' (labels optional)"


def read_kitti_poses(path: str | Path) -> np.ndarray:
    """(n, 4, 4) float64 camera-0 poses of a KITTI ``poses.txt``."""
    text = read_lines(path, POSES_WHAT)
    a = parse_numeric(text, slice(None), 12, POSES_WHAT)
    poses = np.zeros((len(a), 4, 4))
    poses[:, :3, :] = a.reshape(-1, 3, 4)
    poses[:, 3, 3] = 1.0
    det = np.linalg.det(poses[:, :3, :3])
    bad = np.flatnonzero(np.abs(det - 1.0) > 1e-3)
    if bad.size:
        k = int(bad[0])
        raise BuildError(f"{text.where(k)}: the rotation part has determinant {det[k]:.4f} "
                         f"(expected a rotation matrix; {POSES_WHAT})")
    return poses


def read_kitti_calib(path: str | Path) -> dict[str, np.ndarray]:
    """Projection matrices of a KITTI ``calib.txt`` as {"P0": (3, 4), …}
    (unlabelled lines are P0, P1, … in order; a ``Tr`` line is kept as "Tr")."""
    text = read_lines(path, CALIB_WHAT)
    out: dict[str, np.ndarray] = {}
    for k, line in enumerate(text.lines):
        label, sep, rest = line.partition(":")
        if sep and not _is_number(label):
            name = label.strip()
            body = rest
        else:
            name = f"P{len([n for n in out if n.startswith('P')])}"
            body = line
        fields = body.split()
        if len(fields) != 12:
            raise BuildError(f"{text.where(k)}: expected 12 numbers for {name} ({CALIB_WHAT}), "
                             f"found {len(fields)}" + (" (the file is truncated)" if k == len(text.lines) - 1
                                                       and not text.last_terminated else ""))
        try:
            out[name] = np.array(fields, np.float64).reshape(3, 4)
        except ValueError:
            raise BuildError(f"{text.where(k)}: expected numbers ({CALIB_WHAT})") from None
    if "P0" not in out:
        raise BuildError(f"{text.path}: no P0 matrix (expected {CALIB_WHAT})")
    return out


def _is_number(s: str) -> bool:
    try:
        float(s)
        return True
    except ValueError:
        return False


def planar_poses(poses: np.ndarray) -> np.ndarray:
    """(n, 3) ground-plane (x forward, y left, θ) of camera poses (x right, y down, z forward)."""
    x = poses[:, 2, 3]
    y = -poses[:, 0, 3]
    theta = np.arctan2(-poses[:, 0, 2], poses[:, 2, 2])
    return np.stack([x, y, theta], axis=1)


@dataclass(frozen=True)
class KittiSequence:
    folder: Path
    images: list[Path]
    poses: np.ndarray            # (n, 4, 4)
    calib: dict[str, np.ndarray]
    times: np.ndarray            # (n,) s

    @property
    def baseline(self) -> float | None:
        """Stereo baseline (m) from P1, if present: −P1[0, 3] / P1[0, 0]."""
        p1 = self.calib.get("P1")
        return None if p1 is None else float(-p1[0, 3] / p1[0, 0])


def read_kitti_sequence(folder: str | Path, image_dir: str = "image_l", rate: float = 10.0) -> KittiSequence:
    d = require_dir(folder, "a KITTI sequence folder with image_l/ (or image_0/), poses.txt, calib.txt")
    img_dir = d / image_dir
    if not img_dir.is_dir() and image_dir == "image_l" and (d / "image_0").is_dir():
        img_dir = d / "image_0"
    images = list_images(img_dir, "*.png", "the KITTI left grey images NNNNNN.png")
    poses = read_kitti_poses(d / "poses.txt")
    if len(poses) != len(images):
        raise BuildError(f"{d / 'poses.txt'}: {len(poses)} poses for {len(images)} images in {img_dir} "
                         f"(expected one pose line per image; file truncated?)")
    calib = read_kitti_calib(d / "calib.txt")
    tfile = d / "times.txt"
    if tfile.is_file():
        tt = read_lines(tfile, "KITTI times: one time (s) per line")
        times = parse_numeric(tt, slice(None), 1, "time in s")[:, 0]
        if len(times) != len(images):
            raise BuildError(f"{tfile}: {len(times)} times for {len(images)} images (expected one per image)")
    else:
        times = np.arange(len(images)) / rate
    return KittiSequence(d, images, poses, calib, times)


@register_group("io.kitti")
class Kitti(SequenceSource):
    """A KITTI odometry sequence: left grey images with ground-truth poses.

        pose_k = (t_z, −t_x, atan2(−R₀₂, R₂₂)) of the camera-0 pose [R | t]_k
        (Δs_k, Δθ_k) = planar increment between pose_{k−1} and pose_k;  (v, ω)_k = (Δs_k, Δθ_k) / Δt_k

    Outputs: ``image`` float32 in [0, 1]; ``pose`` [x, y, θ] planar (m, m, rad);
    ``pose_matrix`` (4, 4) float64; ``delta`` [Δs, Δθ] and ``odometry`` [v, ω]
    since the previous step; ``timestamp`` [s]; ``intrinsics`` [f_x, f_y, c_x,
    c_y] px. See the module docstring for the conventions."""

    params = {
        "sequence": Param("kitti_fx718_seq_first51", str,
                          doc="sequence folder under <data root>/kitti_excerpts (when path is null)"),
        "path": Param(None, str, nullable=True, doc="a KITTI sequence folder (null: from sequence)"),
        "image_dir": Param("image_l", str, doc="image subfolder (image_l, or KITTI's image_0)"),
        "rate": Param(10.0, float, low=0, open_low=True, unit="1/s", doc="frame rate when there is no times.txt"),
        **IMAGE_PARAMS,
        **SequenceSource.params,
    }
    outputs = {
        "image": Output("left camera image in [0, 1] (grey, or as `color` / `size` say)", np.float32),
        "pose": Output("planar pose x forward m, y left m, θ rad", np.float32),
        "pose_matrix": Output("camera-0 pose [R | t] (4, 4) in the first camera frame", np.float64),
        "delta": Output("Δs m, Δθ rad since the previous step", np.float32),
        "odometry": Output("v m/s, ω rad/s since the previous step", np.float32),
        "timestamp": Output("time of the frame [s]", np.float64),
        "index": Output("image index", np.int64),
        "intrinsics": Output("f_x, f_y, c_x, c_y px (scaled to the output image)", np.float32),
    }
    main_output = "image"

    def setup(self, inputs):
        folder = Path(self.p.path) if self.p.path else data_path("kitti_excerpts", self.p.sequence)
        seq = read_kitti_sequence(folder, self.p.image_dir, self.p.rate)
        self.sequence = seq
        sel = self._select(len(seq.images))
        self._images = ImageSequence([seq.images[i] for i in sel], self.p.color, self.p.size,
                                     self.p.preload, self.p.preload_mb)
        self.shape = self._images.shape
        planar = planar_poses(seq.poses[sel])
        delta = increments_from_poses(planar)
        t = seq.times[sel]
        p0 = seq.calib["P0"]
        h0, w0 = header_size(seq.images[0])
        h, w = self._images.shape[:2]
        intr = np.array([p0[0, 0] * w / w0, p0[1, 1] * h / h0, p0[0, 2] * w / w0, p0[1, 2] * h / h0])
        self._columns = {
            "pose": planar.astype(np.float32), "pose_matrix": seq.poses[sel],
            "delta": delta.astype(np.float32), "odometry": rates_from_increments(delta, t).astype(np.float32),
            "timestamp": t[:, None], "index": sel[:, None],
            "intrinsics": np.broadcast_to(intr.astype(np.float32), (len(sel), 4))}
        return {"image": Port(self._images.shape, np.float32),
                "pose": Port((3,), np.float32),
                "pose_matrix": Port((4, 4), np.float64),
                "delta": Port((2,), np.float32),
                "odometry": Port((2,), np.float32),
                "timestamp": Port((1,), np.float64),
                "index": Port((1,), np.int64),
                "intrinsics": Port((4,), np.float32)}

    def emit(self, k):
        self._images.read_into(k, self.out["image"])

    @classmethod
    def example_size(cls):
        return None

