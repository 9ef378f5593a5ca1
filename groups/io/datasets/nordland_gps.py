"""The Nordland GPS logs (``nordland/gps/<season>.csv``): parsing, cleaning and
GPS-derived odometry.

Format (see ``nordland/gps/SOURCE.txt``): header ``tid,lat,lon,speed,course,alt``,
one row per second, old-Mac CR line endings; ``tid`` = time of day HHMMSScc,
``lat``/``lon`` = degrees × 1e5, ``speed`` = 0.01 knot, ``course`` = 0.01° true
bearing, ``alt`` probably 0.1 m.

What the files hold besides clean rows, and what is done about it (each logged):

- a malformed row (summer, line 7192: ``322.28,-0.36,1.41,0,,``): rows that do
  not have six integer fields are skipped, up to ``max_bad_rows``; a malformed
  *last* row without a line terminator means the file was truncated (error; the
  real logs end without a terminator after a complete row);
- repeated and out-of-order time stamps (35 rows in summer, 44 in winter): a row
  whose time is not after every earlier row's is dropped;
- gaps (≈ 350 of 2 s, a few of 20–160 s: tunnels, and in summer a 740 s and a
  2 348 s gap past frame 17 880): positions, distance and heading are
  interpolated linearly across them and ``fix_age`` tells how far the nearest
  fix is;
- impossible speeds (winter lines 18368–18370: ``5121200`` = 51 212 kn): a
  speed above ``MAX_SPEED`` is replaced by the speed derived from the positions;
- the course is meaningless at standstill (0 while the train waits): below
  ``V_MIN`` the last course of a moving train is held;
- the last 1 122 rows of ``winter.csv`` (lines 32386–33507, 16:08:12–16:28:33)
  are byte-identical to ``summer.csv`` lines 32854–33975, the rows after the
  summer log's 2 348-s gap: one recording copied into both logs. It lies past the
  staged frames (GPS time > 32 000 s); left as it is, noted here.

GPS-derived odometry, in the symbols of a unicycle: v(t) = speed (m/s);
heading θ(t) = π/2 − ψ(t) with ψ the (held, unwrapped) course, so
ω = dθ/dt (rad/s, counter-clockwise positive); the travelled distance
s(t) = ∫ v dt by the trapezoid rule over the fixes. Increments between any two
times are differences of s and θ (see :meth:`NordlandGPS.odometry_at`).
"""
from __future__ import annotations

import logging
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from neurosim import BuildError

from .geo import haversine, latlon_to_local
from .parsing import read_lines

log = logging.getLogger(__name__)

KNOT = 1852.0 / 3600.0          # m/s per knot
MAX_SPEED = 60.0                # m/s; the train never exceeds ~35 m/s
V_MIN = 1.0                     # m/s; below it the course is not trusted
HEADER = "tid,lat,lon,speed,course,alt"
#: Trondheim S, the first fix of the summer ride: default origin of local metres.
NORDLAND_ORIGIN = (63.43674, 10.40070)

_ROW = re.compile(r"-?\d+(?:\.\d+)?(?:,-?\d+(?:\.\d+)?){5}")


def tid_to_seconds(tid: np.ndarray) -> np.ndarray:
    """HHMMSScc time of day → seconds of day (float64)."""
    tid = np.asarray(tid, np.int64)
    return (tid // 1000000) * 3600 + (tid // 10000 % 100) * 60 + (tid // 100 % 100) + (tid % 100) / 100.0


@dataclass(frozen=True)
class NordlandGPS:
    """One season's cleaned GPS log; arrays are per kept fix, in time order."""

    path: Path
    t: np.ndarray            # s since the first kept fix
    tod0: float              # time of day of the first kept fix, s
    lat: np.ndarray          # degrees
    lon: np.ndarray          # degrees
    speed: np.ndarray        # m/s (repaired where impossible)
    course: np.ndarray       # rad, compass bearing as recorded (clockwise from north)
    alt: np.ndarray          # file units (probably 0.1 m)
    lines: np.ndarray        # 1-based line number of each kept fix
    skipped_lines: tuple = field(default=())        # malformed rows skipped
    dropped_time_lines: tuple = field(default=())   # repeated / out-of-order time stamps
    repaired_speed_lines: tuple = field(default=())

    def __len__(self):
        return len(self.t)

    # ---------------------------------------------------------------- tracks
    def positions(self, origin=NORDLAND_ORIGIN) -> np.ndarray:
        """(n, 2) east/north metres of the fixes about ``origin`` (lat, lon degrees)."""
        return latlon_to_local(self.lat, self.lon, origin)

    def track_distance(self) -> np.ndarray:
        """Cumulative great-circle distance along the fixes (m): the distance the
        *positions* say the train covered (for stop matching)."""
        d = haversine(self.lat[:-1], self.lon[:-1], self.lat[1:], self.lon[1:])
        return np.concatenate([[0.0], np.cumsum(d)])

    def odometry_distance(self) -> np.ndarray:
        """s(t) = ∫ v dt, trapezoid rule over the fixes (m): the distance the
        *speed* field says the train covered."""
        return np.concatenate([[0.0], np.cumsum(0.5 * (self.speed[1:] + self.speed[:-1]) * np.diff(self.t))])

    def heading(self) -> np.ndarray:
        """θ(t) unwrapped, rad, counter-clockwise from east: π/2 − course, with the
        course held while the train moves slower than ``V_MIN``."""
        moving = self.speed >= V_MIN
        if not moving.any():
            return np.full(len(self.t), np.pi / 2)
        k = np.where(moving, np.arange(len(self.t)), -1)
        k = np.maximum.accumulate(k)
        k[k < 0] = np.flatnonzero(moving)[0]         # before the first move: its first course
        psi = np.unwrap(self.course[k])
        return np.pi / 2 - psi

    def fix_age(self, times: np.ndarray) -> np.ndarray:
        """Seconds from each time to the nearest fix (∞ outside the log)."""
        times = np.asarray(times, np.float64)
        i = np.clip(np.searchsorted(self.t, times), 1, len(self.t) - 1)
        age = np.minimum(np.abs(self.t[i] - times), np.abs(times - self.t[i - 1]))
        age[(times < self.t[0]) | (times > self.t[-1])] = np.inf
        return age

    def odometry_at(self, times: np.ndarray, origin=NORDLAND_ORIGIN) -> dict[str, np.ndarray]:
        """Ground truth and odometry sampled at GPS times ``times`` (s since the
        first fix, non-decreasing): ``xy`` (n, 2) m, ``theta`` (n,) rad,
        ``s`` (n,) cumulative odometry distance m, ``fix_age`` (n,) s. Times
        before the first fix (after the last) take the first (last) fix."""
        times = np.asarray(times, np.float64)
        xy = self.positions(origin)
        return {
            "xy": np.stack([np.interp(times, self.t, xy[:, 0]), np.interp(times, self.t, xy[:, 1])], axis=1),
            "theta": np.interp(times, self.t, self.heading()),
            "s": np.interp(times, self.t, self.odometry_distance()),
            "fix_age": self.fix_age(times),
        }


def read_nordland_gps(path: str | Path, max_bad_rows: int = 10) -> NordlandGPS:
    """Parse and clean one Nordland GPS log (see the module docstring)."""
    text = read_lines(path, "a Nordland GPS log 'tid,lat,lon,speed,course,alt'")
    p = text.path
    if text.lines[0].replace(" ", "").lower() != HEADER:
        raise BuildError(f"{text.where(0)}: expected the header {HEADER!r}, found {text.lines[0][:60]!r}")
    body = text.lines[1:]
    if not body:
        raise BuildError(f"{p}: the log has a header but no rows (expected one row per second)")
    ok = np.fromiter((_ROW.fullmatch(s.replace(" ", "")) is not None for s in body), bool, len(body))
    bad = np.flatnonzero(~ok)
    if bad.size and bad[-1] == len(body) - 1 and not text.last_terminated:
        raise BuildError(f"{text.where(len(body))}: the file is truncated: its last row is incomplete "
                         f"(expected 6 comma-separated integers 'tid,lat,lon,speed,course,alt', "
                         f"found {body[-1][:60]!r})")
    if bad.size > max_bad_rows:
        k = int(bad[0])
        raise BuildError(f"{text.where(k + 1)}: malformed row {body[k][:60]!r} (expected 6 comma-separated "
                         f"integers 'tid,lat,lon,speed,course,alt'); {bad.size} such rows, more than "
                         f"max_bad_rows = {max_bad_rows}")
    skipped = tuple(int(text.linenos[k + 1]) for k in bad)
    for ln in skipped:
        log.warning("%s:%d: malformed GPS row skipped", p, ln)
    good = [s for s, g in zip(body, ok) if g]
    a = np.array(",".join(good).replace(" ", "").split(","), dtype=np.float64).reshape(-1, 6)
    lines = text.linenos[1:][ok]
    tod = tid_to_seconds(a[:, 0].astype(np.int64))
    wrap = np.concatenate([[0.0], np.cumsum(np.diff(tod) < -43200) * 86400.0])   # past midnight
    tod = tod + wrap
    # keep a fix only if it comes after every fix kept before it
    keep = np.concatenate([[True], tod[1:] > np.maximum.accumulate(tod)[:-1]])
    dropped = tuple(int(x) for x in lines[~keep])
    a, tod, lines = a[keep], tod[keep], lines[keep]
    if len(a) < 2:
        raise BuildError(f"{p}: only {len(a)} usable GPS row(s) (expected a log of one row per second)")
    lat, lon = a[:, 1] / 1e5, a[:, 2] / 1e5
    if not ((np.abs(lat) <= 90).all() and (np.abs(lon) <= 180).all()):
        k = int(np.flatnonzero((np.abs(lat) > 90) | (np.abs(lon) > 180))[0])
        raise BuildError(f"{p}:{lines[k]}: latitude/longitude out of range (expected degrees × 1e5)")
    t = tod - tod[0]
    speed = a[:, 3] * 0.01 * KNOT
    bad_v = speed > MAX_SPEED
    repaired = tuple(int(x) for x in lines[bad_v])
    if bad_v.any():
        d = haversine(lat[:-1], lon[:-1], lat[1:], lon[1:]) / np.diff(t)
        pos_speed = np.concatenate([[d[0]], 0.5 * (d[1:] + d[:-1]), [d[-1]]])
        speed = np.where(bad_v, pos_speed, speed)
        log.warning("%s: %d impossible speed(s) replaced by the speed from positions (lines %s)",
                    p, len(repaired), ", ".join(map(str, repaired[:5])))
    return NordlandGPS(p, t, float(tod[0]), lat, lon, speed, np.radians(a[:, 4] * 0.01), a[:, 5], lines,
                       skipped, dropped, repaired)
