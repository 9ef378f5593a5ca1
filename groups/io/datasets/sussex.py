"""``io.sussex_route``: the Sussex RC-car route logs (positions and IMU heading).

``<date>/unwrapped_dataset<N>/database_entries.csv`` (``sussex_routes/SOURCE.txt``):
``Timestamp [ms], X [mm], Y [mm], Z [mm]`` (UTM 30U easting/northing/height in
mm), ``Heading, Pitch, Roll [degrees]`` (IMU), ``Filename`` (the panoramic
image — absent from the staged data), ``GPS quality`` (NMEA: 4 RTK fixed, 5 RTK
float, 2 DGPS), ``UTM zone``; 5 Hz. Licence GPL-2 (read in place, never copied).

What the data say about the IMU heading (measured over the 16 runs): it is a
*relative* yaw — every run starts at 0 (359.9375 or 0.0) whatever the car's
orientation — turning the same way as the compass (slope 0.91–1.03 against the
direction of travel); its offset to the direction of travel is a constant per
run (about −40° on the runs that start from the usual spot, +150° on
2020-11-04/6 and the 2020-11-26 runs), and in 2020-11-04/8 it jumps by −142°
between rows 209 and 210 (0.2 s), so one offset cannot fit that run.

Per step:

- ``pose`` = (x, y, θ): UTM easting/northing in metres minus ``origin``; θ the
  direction of travel, atan2 of the displacement over ±``heading_window``
  samples, held while slower than 0.2 m/s (ground truth that does not depend on
  the IMU);
- ``compass`` = [θ_c], θ_c = π/2 − (heading + offset) in radians
  (counter-clockwise from east, like θ), offset = ``heading_offset`` degrees, or
  when null the median of (direction of travel − heading) over the samples
  moving faster than 0.3 m/s;
- ``delta`` = (Δs, Δθ): Δs = ‖p_k − p_{k−1}‖ (m), Δθ = −Δheading wrapped (rad),
  with a jump above ``max_turn_rate`` taken as an IMU glitch (Δθ = 0, logged);
  ``odometry`` = delta / Δt;
- ``gps_quality`` [q], ``timestamp`` [s from the first row].
"""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosim import BuildError, Output, Param, Port, register_group
from neurosim.data import data_path

from .base import SequenceSource
from .kinematics import compass_to_math, rates_from_increments, wrap_angle
from .parsing import parse_csv_columns, read_lines

log = logging.getLogger(__name__)

WHAT = "a Sussex route log 'Timestamp [ms],X [mm],Y [mm],Z [mm],Heading [degrees],…,GPS quality,UTM zone'"
COLUMNS = ("Timestamp [ms]", "X [mm]", "Y [mm]", "Z [mm]", "Heading [degrees]", "Pitch [degrees]",
           "Roll [degrees]", "GPS quality")
MOVING = 0.3      # m/s above which the direction of travel is trusted for the heading offset
HOLD = 0.2        # m/s below which the direction of travel is held


@dataclass(frozen=True)
class SussexRoute:
    path: Path
    t: np.ndarray          # s since the first row
    east: np.ndarray       # m (UTM)
    north: np.ndarray      # m (UTM)
    z: np.ndarray          # m
    heading: np.ndarray    # deg, IMU (relative yaw, clockwise)
    pitch: np.ndarray
    roll: np.ndarray
    quality: np.ndarray    # NMEA fix quality
    zone: str

    def travel_direction(self, window: int = 2) -> np.ndarray:
        """θ of the direction of travel (rad, counter-clockwise from east) from the
        displacement over ±window samples, held where slower than HOLD."""
        n = len(self.t)
        i0 = np.clip(np.arange(n) - window, 0, n - 1)
        i1 = np.clip(np.arange(n) + window, 0, n - 1)
        dx, dy = self.east[i1] - self.east[i0], self.north[i1] - self.north[i0]
        dt = np.maximum(self.t[i1] - self.t[i0], 1e-9)
        moving = np.hypot(dx, dy) / dt > HOLD
        theta = np.arctan2(dy, dx)
        if not moving.any():
            return np.zeros(n)
        k = np.maximum.accumulate(np.where(moving, np.arange(n), -1))
        k[k < 0] = np.flatnonzero(moving)[0]
        return theta[k]

    def heading_offset(self) -> float:
        """Degrees to add to the IMU heading so that it matches the direction of
        travel (compass bearing) on average while moving faster than MOVING m/s."""
        n = len(self.t)
        i0, i1 = np.clip(np.arange(n) - 2, 0, n - 1), np.clip(np.arange(n) + 2, 0, n - 1)
        dx, dy = self.east[i1] - self.east[i0], self.north[i1] - self.north[i0]
        v = np.hypot(dx, dy) / np.maximum(self.t[i1] - self.t[i0], 1e-9)
        m = v > MOVING
        if m.sum() < 5:
            return 0.0
        bearing = np.degrees(np.arctan2(dx, dy))
        diff = (bearing[m] - self.heading[m] + 180.0) % 360.0 - 180.0
        # circular median: centre on the circular mean first
        mean = np.degrees(np.angle(np.exp(1j * np.radians(diff)).mean()))
        return float((np.median((diff - mean + 180.0) % 360.0 - 180.0) + mean + 180.0) % 360.0 - 180.0)


def read_sussex_route(path: str | Path) -> SussexRoute:
    text = read_lines(path, WHAT)
    header = [h.strip() for h in text.lines[0].split(",")]
    missing = [c for c in COLUMNS if c not in header]
    if missing:
        raise BuildError(f"{text.where(0)}: header lacks {', '.join(repr(m) for m in missing)} (expected {WHAT})")
    cols = [header.index(c) for c in COLUMNS]
    a = parse_csv_columns(text, slice(1, None), len(header), cols, WHAT)
    if len(a) < 2:
        raise BuildError(f"{text.path}: {len(a)} data row(s) (expected a route of 5 Hz rows)")
    t = a[:, 0] / 1000.0
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        raise BuildError(f"{text.where(int(bad[0]) + 2)}: timestamp {a[bad[0] + 1, 0]} ms is not after the "
                         f"previous row's {a[bad[0], 0]} ms (expected increasing times)")
    zone = text.lines[1].split(",")[header.index("UTM zone")].strip() if "UTM zone" in header else ""
    return SussexRoute(text.path, t - t[0], a[:, 1] / 1000.0, a[:, 2] / 1000.0, a[:, 3] / 1000.0,
                       a[:, 4], a[:, 5], a[:, 6], a[:, 7].astype(np.int64), zone)


def route_increments(route: SussexRoute, max_turn_rate: float) -> tuple[np.ndarray, np.ndarray]:
    """(n, 2) per-row [Δs, Δθ] since the previous row, and the mask of IMU glitches."""
    n = len(route.t)
    delta = np.zeros((n, 2))
    delta[1:, 0] = np.hypot(np.diff(route.east), np.diff(route.north))
    dth = -wrap_angle(np.radians(np.diff(route.heading)))
    glitch = np.zeros(n, bool)
    glitch[1:] = np.abs(dth) > max_turn_rate * np.diff(route.t)
    dth[glitch[1:]] = 0.0
    delta[1:, 1] = dth
    return delta, glitch


@register_group("io.sussex_route")
class SussexRouteSource(SequenceSource):
    """One drive of the Sussex RC car: ground-truth pose, IMU compass and odometry.

        pose_k = (E_k − E_0, N_k − N_0, direction of travel);  compass_k = π/2 − (heading_k + offset)
        Δs_k = ‖p_k − p_{k−1}‖,  Δθ_k = −wrap(heading_k − heading_{k−1});  (v, ω)_k = (Δs_k, Δθ_k) / Δt_k

    Details and the IMU caveats in the module docstring. ``range`` indexes the rows."""

    params = {
        "date": Param("2020-11-04", str, doc="recording day folder under <data root>/sussex_routes"),
        "run": Param(1, int, low=1, doc="N of unwrapped_dataset<N>"),
        "path": Param(None, str, nullable=True, doc="a database_entries.csv (null: from date and run)"),
        "origin": Param(None, list, item=float, length=2, nullable=True, unit="m",
                        doc="[easting, northing] subtracted from the positions (null: the first position "
                            "floored to the kilometre, the same for every run on the campus)"),
        "heading_offset": Param(None, float, nullable=True, unit="deg",
                                doc="added to the IMU heading for the compass (null: estimated per run "
                                    "from the direction of travel)"),
        "heading_window": Param(2, int, low=1, unit="samples",
                                doc="± samples over which the direction of travel is measured"),
        "max_turn_rate": Param(float(np.pi), float, low=0, open_low=True, unit="rad/s",
                               doc="IMU heading changes faster than this are glitches (Δθ = 0)"),
        **SequenceSource.params,
    }
    outputs = {
        "pose": Output("x east m, y north m (minus origin), θ rad (direction of travel)", np.float32),
        "compass": Output("IMU heading + offset, rad counter-clockwise from east", np.float32),
        "delta": Output("Δs m, Δθ rad since the previous step", np.float32),
        "odometry": Output("v m/s, ω rad/s since the previous step", np.float32),
        "timestamp": Output("s since the first row", np.float64),
        "gps_quality": Output("NMEA fix quality (4 RTK fixed, 5 float, 2 DGPS)", np.int64),
        "index": Output("row of the route file", np.int64),
    }
    main_output = "odometry"

    def setup(self, inputs):
        path = Path(self.p.path) if self.p.path else data_path(
            "sussex_routes", self.p.date, f"unwrapped_dataset{self.p.run}", "database_entries.csv")
        route = read_sussex_route(path)
        self.route = route
        sel = self._select(len(route.t))
        if self.p.origin is None:
            origin = (np.floor(route.east[0] / 1000.0) * 1000.0, np.floor(route.north[0] / 1000.0) * 1000.0)
        else:
            origin = tuple(self.p.origin)
        self.origin = origin
        offset = route.heading_offset() if self.p.heading_offset is None else self.p.heading_offset
        self.heading_offset_deg = offset
        delta_rows, glitch = route_increments(route, self.p.max_turn_rate)
        if glitch.any():
            log.warning("%s: IMU heading jumps at row(s) %s taken as glitches", path,
                        ", ".join(str(int(k)) for k in np.flatnonzero(glitch)[:5]))
        self.glitches = np.flatnonzero(glitch)
        cum = np.cumsum(delta_rows, axis=0)
        delta = np.zeros((len(sel), 2))
        delta[1:] = cum[sel[1:]] - cum[sel[:-1]]
        t = route.t[sel]
        pose = np.stack([route.east[sel] - origin[0], route.north[sel] - origin[1],
                         route.travel_direction(self.p.heading_window)[sel]], axis=1)
        compass = compass_to_math(np.radians(route.heading[sel] + offset))
        self._columns = {
            "pose": pose.astype(np.float32), "compass": compass[:, None].astype(np.float32),
            "delta": delta.astype(np.float32), "odometry": rates_from_increments(delta, t).astype(np.float32),
            "timestamp": t[:, None], "gps_quality": route.quality[sel][:, None], "index": sel[:, None]}
        return {"pose": Port((3,), np.float32),
                "compass": Port((1,), np.float32),
                "delta": Port((2,), np.float32),
                "odometry": Port((2,), np.float32),
                "timestamp": Port((1,), np.float64),
                "gps_quality": Port((1,), np.int64),
                "index": Port((1,), np.int64)}

    @classmethod
    def example_size(cls):
        return None
