"""``io.nordland`` and ``io.nordland_gps``: the Nordland railway frames and GPS.

Data (``nordland/SOURCE.txt``, ``nordland/gps/SOURCE.txt``): 64×32 grey PNG frames
``<season>/images-NNNNN.png`` (N = second of the season's video, every 10 s),
and per season a 1 Hz GPS log ``gps/<season>.csv``.

Ground truth: frame N of one season is the same place as frame N of another
(NRK synchronised the videos along the track; tolerance ±1–2 frames, see
:func:`~.ground_truth.same_place_frames`). Metric ground truth and odometry come
from the GPS, aligned to the frames as :mod:`.nordland_alignment` explains
(summer: constant offset 168 s found from the stops; other seasons: matched
onto the summer track).

Per step (one frame):

- ``pose`` = (x, y, θ): x east, y north in metres about ``origin`` (azimuthal
  equidistant, :mod:`.geo`), θ = π/2 − course (rad, counter-clockwise from
  east), interpolated at the frame's GPS time;
- ``delta`` = (Δs, Δθ): Δs = s(t_k) − s(t_{k−1}) with s = ∫ v dt the
  speed-field distance, Δθ = θ(t_k) − θ(t_{k−1}) (unwrapped);
- ``odometry`` = (v, ω) = delta / (N_k − N_{k−1}): per second of the *video*
  (= real time in summer; the synchronised timeline in the other seasons);
- ``gt_valid``: a GPS fix lies within 5 s of the frame's GPS time (false in
  tunnels and other gaps of the log, where the pose, distance and heading are
  interpolated between the fixes around the gap, and before the first or past
  the last fix, where they are held at that fix, so that ``delta`` and
  ``odometry`` are 0: odometry unavailable).

Frames outside the GPS coverage always play: the summer log has a 740-s gap
and the winter log ends before the last frames of the full ride (past the
staged 1,788), and a network that never reads odometry must not depend on it.
Which frames lack a fix is logged once per log and frame selection
(:func:`report_coverage`). With ``gps: false`` the log is not read at all
(``networks/mcn.yaml``: the MCN reads the frames alone).
"""
from __future__ import annotations

import logging
import re
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path

import numpy as np

from neurosim import BuildError, Output, Param, Port, register_group
from neurosim.data import data_path
from neurosim.errors import did_you_mean

from .base import SequenceSource
from .image_folder import IMAGE_PARAMS, ImageSequence
from .kinematics import wrap_angle
from .nordland_alignment import (estimate_offset, frame_differences, track_warp)
from .nordland_gps import NORDLAND_ORIGIN, NordlandGPS, read_nordland_gps
from .parsing import require_dir

log = logging.getLogger(__name__)

FRAME_NAME = re.compile(r"images-(\d+)\.png")
FIX_AGE_VALID = 5.0     # s


def nordland_root(root: str | None) -> Path:
    if root is None:
        return data_path("nordland")
    return require_dir(root, "the Nordland folder holding <season>/images-NNNNN.png and gps/<season>.csv")


def _check_season(root: Path, season: str, gps: bool = False) -> None:
    """Refuse a season the Nordland folder does not hold, listing those it holds
    (season folders of frames, or the GPS logs gps/<season>.csv)."""
    if gps:
        there = (root / "gps" / f"{season}.csv").is_file()
        known = sorted(p.stem for p in (root / "gps").glob("*.csv"))
    else:
        there = (root / season).is_dir()
        known = sorted(p.name for p in root.iterdir() if p.is_dir() and p.name != "gps")
    if not there:
        raise BuildError(f"param season: no season '{season}' in {root}{did_you_mean(season, known)} "
                         f"(seasons there: {', '.join(known) or 'none'})")


def list_frames(folder: Path) -> tuple[np.ndarray, list[Path]]:
    """Frame numbers and files of ``folder/images-NNNNN.png``, in frame order."""
    d = require_dir(folder, "a Nordland season folder of images-NNNNN.png frames")
    found = []
    for p in d.iterdir():
        m = FRAME_NAME.fullmatch(p.name)
        if m:
            found.append((int(m.group(1)), p))
    if not found:
        raise BuildError(f"{d}: no frame named images-NNNNN.png (expected the Nordland frames)")
    found.sort()
    return np.array([n for n, _ in found], np.int64), [p for _, p in found]


def _stamp(*paths: Path) -> tuple:
    return tuple((str(p), p.stat().st_mtime_ns, p.stat().st_size) for p in paths)


@lru_cache(maxsize=4)
def _grey_frames(folder: str, stamp: tuple) -> tuple[np.ndarray, np.ndarray]:
    numbers, files = list_frames(Path(folder))
    seq = ImageSequence(files, "grey", None, True, 1e9)
    seq.frames.setflags(write=False)
    return numbers, seq.frames


def season_frames(root: Path, season: str) -> tuple[np.ndarray, np.ndarray]:
    """All frames of a season, grey, native size, (n, 32, 64) float32 (cached)."""
    folder = require_dir(root / season, f"the Nordland season folder '{season}' of images-NNNNN.png frames")
    folder = folder.resolve()          # a linked copy of the frames shares the cache
    return _grey_frames(str(folder), _stamp(folder))


@lru_cache(maxsize=8)
def _gps(path: str, stamp: tuple, max_bad_rows: int) -> NordlandGPS:
    return read_nordland_gps(path, max_bad_rows)


def season_gps(root: Path, season: str, max_bad_rows: int = 10) -> NordlandGPS:
    path = root / "gps" / f"{season}.csv"
    if not path.is_file():
        raise BuildError(f"{path}: not found (expected the Nordland GPS log of season '{season}')")
    return _gps(str(path), _stamp(path), max_bad_rows)


@dataclass(frozen=True)
class NordlandAlignment:
    """GPS time (s since the season's first fix) of every frame of a season."""

    season: str
    method: str                   # "offset" or "track"
    frame_numbers: np.ndarray     # (n,) frame second N of every frame
    gps_time: np.ndarray          # (n,) GPS time of every frame
    offset: float | None          # frame second − GPS time, for method "offset"
    score: float | None           # correlation of the offset estimate / matched fraction of the track
    gps: NordlandGPS


def align_season(root: Path, season: str, method: str = "auto", offset: float | None = None,
                 reference: str = "summer", origin=NORDLAND_ORIGIN, max_bad_rows: int = 10) -> NordlandAlignment:
    """Align a season's frames to its GPS log (see :mod:`.nordland_alignment`).

    ``method``: ``offset`` (constant; estimated from the stops unless ``offset``
    is given), ``track`` (matched onto the ``reference`` season's track), or
    ``auto`` (``offset`` for the reference season or when an offset is given,
    ``track`` otherwise)."""
    if method == "auto":
        method = "offset" if (season == reference or offset is not None) else "track"
    gps = season_gps(root, season, max_bad_rows)
    numbers, _ = list_frames(root / season)
    if method == "offset":
        score = None
        if offset is None:
            offset, score = _estimated_offset(root, season, gps, max_bad_rows)
        return NordlandAlignment(season, "offset", numbers, numbers - float(offset), float(offset), score, gps)
    if method != "track":
        raise BuildError(f"alignment {method!r}: expected one of 'auto', 'offset', 'track'")
    if season == reference:
        raise BuildError(f"season '{season}' cannot be track-matched onto itself (use alignment: offset)")
    ref = align_season(root, reference, "offset", None, reference, origin, max_bad_rows)
    # the reference position of frame N, whatever frames the reference folder holds
    ref_times = numbers - ref.offset
    od = ref.gps.odometry_at(ref_times, origin)
    ref_ok = (od["fix_age"] <= 3.0)
    times, matched = track_warp(numbers, od["xy"], ref_ok, gps, origin)
    return NordlandAlignment(season, "track", numbers, times, None, float(matched.mean()), gps)


@lru_cache(maxsize=8)
def _offset_cached(folder: str, stamp: tuple, gps_path: str, gps_stamp: tuple, max_bad_rows: int):
    numbers, frames = _grey_frames(folder, stamp)
    gps = _gps(gps_path, gps_stamp, max_bad_rows)
    d, valid = frame_differences(frames)
    est = estimate_offset(numbers, d, valid, gps.t, gps.track_distance())
    log.info("%s: GPS offset %.0f s (correlation %.3f)", gps_path, est.offset, est.score)
    return est.offset, est.score


def _estimated_offset(root: Path, season: str, gps: NordlandGPS, max_bad_rows: int) -> tuple[float, float]:
    folder = (root / season).resolve()
    return _offset_cached(str(folder), _stamp(folder), str(gps.path), _stamp(gps.path), max_bad_rows)


def frame_ground_truth(align: NordlandAlignment, sel: np.ndarray, origin=NORDLAND_ORIGIN) -> dict[str, np.ndarray]:
    """Pose, increments, rates and validity of the selected frames (indices into
    the season's frames) from an alignment."""
    t = align.gps_time[sel]
    od = align.gps.odometry_at(t, origin)
    pose = np.concatenate([od["xy"], wrap_angle(od["theta"])[:, None]], axis=1)
    delta = np.zeros((len(sel), 2))
    delta[1:, 0] = np.diff(od["s"])
    delta[1:, 1] = np.diff(od["theta"])
    dn = np.zeros(len(sel))
    dn[1:] = np.diff(align.frame_numbers[sel])
    rates = np.zeros_like(delta)
    rates[1:] = delta[1:] / dn[1:, None]
    return {"pose": pose, "delta": delta, "odometry": rates, "gps_time": t,
            "gt_valid": od["fix_age"] <= FIX_AGE_VALID}


_REPORTED: set = set()


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, stop) of the runs of True in a boolean array."""
    d = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def coverage(gps: NordlandGPS, numbers: np.ndarray, gt: dict) -> dict:
    """Which frames lack a GPS fix within FIX_AGE_VALID s: ``before`` the first
    fix, ``past`` the last one, ``gaps`` (runs of frames inside the log), each a
    list of (first frame number, last frame number, frames, seconds without a fix)."""
    t, ok = gt["gps_time"], gt["gt_valid"]
    before = t < gps.t[0]
    past = t > gps.t[-1]
    inside = ~ok & ~before & ~past
    out = {}
    for key, m in (("before", before), ("past", past), ("gaps", inside)):
        rows = []
        for a, b in _runs(m):
            lo = np.searchsorted(gps.t, t[a]) - 1           # the fixes around the run
            hi = np.searchsorted(gps.t, t[b - 1])
            span = (gps.t[min(hi, len(gps.t) - 1)] - gps.t[max(lo, 0)]) if key == "gaps" else float("inf")
            rows.append((int(numbers[a]), int(numbers[b - 1]), b - a, float(span)))
        out[key] = rows
    return out


def report_coverage(season: str, gps: NordlandGPS, numbers: np.ndarray, gt: dict) -> dict:
    """Log once per GPS log and frame selection which frames have no fix nearby
    (see :func:`coverage`); they play, marked ``gt_valid`` false (in a gap the
    pose, distance and heading are interpolated between the fixes around it;
    before the first or past the last fix they are held at that fix, so
    ``delta`` and ``odometry`` are 0). Returns the coverage."""
    cov = coverage(gps, numbers, gt)
    key = (str(gps.path), season, int(numbers[0]), int(numbers[-1]), len(numbers))
    n_bad = sum(r[2] for rows in cov.values() for r in rows)
    if n_bad and key not in _REPORTED:
        _REPORTED.add(key)
        parts = []
        if cov["before"]:
            a, b, n, _ = cov["before"][0]
            parts.append(f"{n} before the first fix (images-{a:05d}…{b:05d})")
        if cov["gaps"]:
            a, b, n, span = max(cov["gaps"], key=lambda r: r[3])
            parts.append(f"{sum(r[2] for r in cov['gaps'])} in {len(cov['gaps'])} gap(s) of the log, odometry "
                         f"interpolated across them (longest: images-{a:05d}…{b:05d}, {span:.0f} s between fixes)")
        if cov["past"]:
            a, b, n, _ = cov["past"][0]
            parts.append(f"{n} past its end at line {int(gps.lines[-1])}, {gps.t[-1]:.0f} s after its first fix "
                         f"(images-{a:05d}…{b:05d}: pose held at the last fix, delta and odometry 0; the log "
                         f"is shorter than the ride or truncated — choose a range it covers to use them)")
        log.warning("io.nordland %s: %d of %d frames have no GPS fix within %.0f s of %s (gt_valid false; they "
                    "play): %s", season, n_bad, len(numbers), FIX_AGE_VALID, gps.path, "; ".join(parts))
    return cov


NORDLAND_PARAMS = {
    "season": Param("summer", str, doc="season folder under the Nordland root (summer, winter, …)"),
    "root": Param(None, str, nullable=True,
                  doc="Nordland folder (null: <data root>/nordland, see neurosim.data)"),
    "origin": Param(list(NORDLAND_ORIGIN), list, item=float, length=2, unit="deg",
                    doc="[lat, lon] of the origin of the local metres (default Trondheim S)"),
    "max_bad_rows": Param(10, int, low=0, doc="malformed GPS rows skipped before the log counts as broken"),
}


@register_group("io.nordland")
class Nordland(SequenceSource):
    """Nordland railway frames of one season with GPS ground truth and odometry.

        t_k = N_k − o (summer, o = 168 s from the stops) or t_k = warp(N_k) (track-matched seasons)
        pose_k = (x, y)(t_k), θ(t_k) = π/2 − course(t_k)
        Δs_k = s(t_k) − s(t_{k−1}),  s(t) = ∫ v dt;   Δθ_k = θ(t_k) − θ(t_{k−1})
        (v, ω)_k = (Δs_k, Δθ_k) / (N_k − N_{k−1})

    Outputs: ``image`` (32, 64) float32 in [0, 1] (or as ``color``/``size`` say);
    ``frame`` [N] (frame number = video second); ``timestamp`` [N] s; with
    ``gps``: ``pose`` [x, y, θ] (m, m, rad), ``delta`` [Δs, Δθ] (m, rad) and
    ``odometry`` [v, ω] (m/s, rad/s per video second) since the previous step,
    ``gps_time`` [s since the first fix], ``gt_valid`` [bool]. Equations in the
    module docstring; the GPS↔frame alignment in :mod:`.nordland_alignment`.
    ``range`` indexes the season's frames in order (index k is images-{10(k+1)}
    for the staged data). Frames without a GPS fix nearby (tunnels, gaps of the
    log, before its first or past its last fix) play with ``gt_valid`` false —
    past the log's end with the pose held and ``delta``/``odometry`` 0 — and are
    reported once; a network that reads no GPS output sets ``gps: false`` and
    needs no log at all."""

    params = {
        **NORDLAND_PARAMS,
        **IMAGE_PARAMS,
        "gps": Param(True, bool, doc="read the GPS log and give its outputs (pose, delta, odometry, gps_time, "
                                     "gt_valid); false for a network that reads the frames alone"),
        "alignment": Param("auto", str, choices=("auto", "offset", "track"),
                           doc="frames↔GPS: constant offset, matching onto the reference track, or auto "
                               "(offset for the reference season, track otherwise)"),
        "gps_offset": Param(None, float, nullable=True, unit="s",
                            doc="frame second − GPS time, to impose a constant offset (null: estimate)"),
        "reference_season": Param("summer", str, doc="season whose video runs in real time"),
        **SequenceSource.params,
    }
    outputs = {
        "image": Output("frame in [0, 1], (32, 64) grey by default (or as `color` / `size` say)", np.float32),
        "frame": Output("frame number N (video second)", np.int64),
        "timestamp": Output("s of the video", np.float64),
        "pose": Output("x east m, y north m, θ rad; with `gps`", np.float32, optional=True),
        "delta": Output("Δs m, Δθ rad since the previous step; with `gps`", np.float32, optional=True),
        "odometry": Output("v m/s, ω rad/s (per video second) since the previous step; with `gps`",
                           np.float32, optional=True),
        "gps_time": Output("s since the first GPS fix; with `gps`", np.float64, optional=True),
        "gt_valid": Output("a GPS fix lies within 5 s; with `gps`", np.bool_, optional=True),
    }
    main_output = "image"

    def setup(self, inputs):
        root = nordland_root(self.p.root)
        _check_season(root, self.p.season)
        folder = root / self.p.season
        numbers, files = list_frames(folder)
        sel = self._select(len(numbers))
        if self.p.color == "grey" and self.p.size is None and (self.p.gps or self.p.preload):
            # the alignment decodes every frame anyway: reuse them
            _, frames = season_frames(root, self.p.season)
            self._frames = frames[sel]
            shape = self._frames.shape[1:]
        else:
            self._images = ImageSequence([files[i] for i in sel], self.p.color, self.p.size,
                                         self.p.preload, self.p.preload_mb)
            self._frames = self._images.frames
            shape = self._images.shape
        self.shape = shape
        self._columns = {"frame": numbers[sel][:, None], "timestamp": numbers[sel].astype(np.float64)[:, None]}
        ports = {"image": Port(shape, np.float32),
                 "frame": Port((1,), np.int64),
                 "timestamp": Port((1,), np.float64)}
        if self.p.gps:
            align = align_season(root, self.p.season, self.p.alignment, self.p.gps_offset,
                                 self.p.reference_season, tuple(self.p.origin), self.p.max_bad_rows)
            self.alignment = align
            gt = frame_ground_truth(align, sel, tuple(self.p.origin))
            report_coverage(self.p.season, align.gps, numbers[sel], gt)
            self._columns.update({
                "pose": gt["pose"].astype(np.float32), "delta": gt["delta"].astype(np.float32),
                "odometry": gt["odometry"].astype(np.float32), "gps_time": gt["gps_time"][:, None],
                "gt_valid": gt["gt_valid"][:, None]})
            ports.update({
                "pose": Port((3,), np.float32),
                "delta": Port((2,), np.float32),
                "odometry": Port((2,), np.float32),
                "gps_time": Port((1,), np.float64),
                "gt_valid": Port((1,), np.bool_)})
        return ports

    def emit(self, k):
        if self._frames is not None:
            self.out["image"][...] = self._frames[k]
        else:
            self._images.read_into(k, self.out["image"])

    @classmethod
    def example_size(cls):
        return None


@register_group("io.nordland_gps")
class NordlandGPSSource(SequenceSource):
    """The Nordland GPS log of one season as a path-integration source, without
    frames (t_k = k / rate; Δs_k = s(t_k) − s(t_{k−1}), s = ∫ v dt;
    Δθ_k = θ(t_k) − θ(t_{k−1}), θ = π/2 − course; (v, ω)_k = (Δs_k, Δθ_k)·rate): one step per 1/``rate`` s of GPS time (interpolated across gaps), or
    one per fix when ``rate`` is null.

    Outputs (equations in :mod:`.nordland_gps`): ``pose`` [x, y, θ] (m, m, rad),
    ``delta`` [Δs, Δθ] (m, rad), ``odometry`` [v, ω] (m/s, rad/s) since the
    previous step, ``timestamp`` [s since the first fix], ``gt_valid`` [a fix
    lies within 1.5 steps]."""

    params = {
        **NORDLAND_PARAMS,
        "rate": Param(1.0, float, low=0, open_low=True, nullable=True, unit="1/s",
                      doc="steps per second of GPS time (null: one step per fix)"),
        **SequenceSource.params,
    }
    outputs = {
        "pose": Output("x east m, y north m, θ rad", np.float32),
        "delta": Output("Δs m, Δθ rad since the previous step", np.float32),
        "odometry": Output("v m/s, ω rad/s since the previous step", np.float32),
        "timestamp": Output("s since the first GPS fix", np.float64),
        "gt_valid": Output("a fix lies within 1.5 steps", np.bool_),
    }
    main_output = "odometry"

    def setup(self, inputs):
        root = nordland_root(self.p.root)
        _check_season(root, self.p.season, gps=True)
        gps = season_gps(root, self.p.season, self.p.max_bad_rows)
        times = gps.t if self.p.rate is None else np.arange(0.0, gps.t[-1] + 1e-9, 1.0 / self.p.rate)
        sel = self._select(len(times))
        t = times[sel]
        od = gps.odometry_at(t, tuple(self.p.origin))
        delta = np.zeros((len(t), 2))
        delta[1:, 0] = np.diff(od["s"])
        delta[1:, 1] = np.diff(od["theta"])
        rates = np.zeros_like(delta)
        rates[1:] = delta[1:] / np.diff(t)[:, None]
        step = 1.0 / self.p.rate if self.p.rate else 1.0
        self.gps = gps
        self._columns = {
            "pose": np.concatenate([od["xy"], wrap_angle(od["theta"])[:, None]], axis=1).astype(np.float32),
            "delta": delta.astype(np.float32), "odometry": rates.astype(np.float32),
            "timestamp": t[:, None], "gt_valid": (od["fix_age"] <= 1.5 * step)[:, None]}
        return {"pose": Port((3,), np.float32),
                "delta": Port((2,), np.float32),
                "odometry": Port((2,), np.float32),
                "timestamp": Port((1,), np.float64),
                "gt_valid": Port((1,), np.bool_)}

    @classmethod
    def example_size(cls):
        return None
