"""A unicycle robot: exact kinematics, trajectory generators, odometry with noise
and bias, collisions with the world's solids.

Kinematics (unicycle, speed ``v`` along the heading, turn rate ``ω``, time step
``dt``), integrated exactly over one step as an arc of a circle::

    θ' = θ + ω dt
    x' = x + v dt · sinc(ω dt / 2) · cos(θ + ω dt / 2)
    y' = y + v dt · sinc(ω dt / 2) · sin(θ + ω dt / 2)

(``sinc(u) = sin(u) / u``; the chord of the arc points halfway between the two
headings). Odometry ``(v, ω)`` at step ``k`` is the motion that took pose ``k-1``
to pose ``k``; at step 0 it is zero. Every trajectory below is made of such arcs
(straight legs, turns in place, U-turns, circles), so integrating its noiseless
odometry gives back its poses.

Measured odometry: ``v_m = s · v + b_v + σ_v n₁``, ``ω_m = ω + b_ω + σ_ω n₂`` with
``n₁, n₂ ~ N(0, 1)`` from the group's generator (scale ``s``, biases ``b``,
standard deviations ``σ``).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosim import BuildError, SpecError

TWO_PI = 2.0 * math.pi


def wrap(a):
    """Angle(s) wrapped to [0, 2π)."""
    return np.mod(a, TWO_PI)


def wrap_pi(a):
    """Angle(s) wrapped to [-π, π)."""
    return np.mod(np.asarray(a) + math.pi, TWO_PI) - math.pi


def unicycle_step(x: float, y: float, th: float, v: float, w: float, dt: float) -> tuple[float, float, float]:
    """Exact arc motion of one step (see the module docstring)."""
    dth = w * dt
    chord = v * dt * np.sinc(dth / (2 * math.pi))      # np.sinc(u) = sin(πu)/(πu)
    mid = th + dth / 2
    return x + chord * math.cos(mid), y + chord * math.sin(mid), th + dth


def integrate_odometry(start, odometry: np.ndarray, dt: float) -> np.ndarray:
    """Poses (N, 3) from ``start`` (x, y, θ) and odometry (N, 2): pose 0 is the
    start, pose k applies odometry k to pose k-1 (odometry 0 is ignored).
    Headings are unwrapped (cumulative); wrap them for display."""
    od = np.asarray(odometry, np.float64)
    n = len(od)
    out = np.empty((n, 3))
    if n == 0:
        return out
    dth = od[1:, 1] * dt
    th = start[2] + np.concatenate([[0.0], np.cumsum(dth)])
    chord = od[1:, 0] * dt * np.sinc(dth / (2 * math.pi))
    mid = th[:-1] + dth / 2
    out[:, 0] = start[0] + np.concatenate([[0.0], np.cumsum(chord * np.cos(mid))])
    out[:, 1] = start[1] + np.concatenate([[0.0], np.cumsum(chord * np.sin(mid))])
    out[:, 2] = th
    return out


@dataclass
class Trajectory:
    """Poses (N, 3) with unwrapped headings and the exact odometry (N, 2) (v, ω)
    that produces them; ``dt`` seconds per step."""

    poses: np.ndarray
    odometry: np.ndarray
    dt: float

    def __len__(self):
        return len(self.poses)


def _from_motions(start, motions: list[tuple[float, float]], dt: float) -> Trajectory:
    """A trajectory from a start pose and per-step (arc length ds, heading change dθ)."""
    m = np.zeros((len(motions) + 1, 2))
    if motions:
        m[1:] = np.asarray(motions, np.float64)
    odo = m / dt
    return Trajectory(integrate_odometry(start, odo, dt), odo, dt)


def _leg(length: float, step: float) -> list[tuple[float, float]]:
    """Straight steps of equal length (at most ``step``) covering ``length`` exactly."""
    if length <= 1e-12:
        return []
    n = max(1, int(math.ceil(length / step - 1e-9)))
    return [(length / n, 0.0)] * n


def _turn(dth: float, max_step: float) -> list[tuple[float, float]]:
    """Turn in place by ``dth`` in equal steps of at most ``max_step`` radians."""
    if abs(dth) <= 1e-12:
        return []
    n = max(1, int(math.ceil(abs(dth) / max_step - 1e-9)))
    return [(0.0, dth / n)] * n


def line(start, end, step: float, dt: float) -> Trajectory:
    """Straight sweep from ``start`` to ``end`` (heading along the line) every
    ``step`` metres (the last step is exactly at ``end``)."""
    dx, dy = end[0] - start[0], end[1] - start[1]
    length = math.hypot(dx, dy)
    heading = math.atan2(dy, dx) if length > 0 else 0.0
    return _from_motions((start[0], start[1], heading), _leg(length, step), dt)


def grid(x0: float, y0: float, x1: float, y1: float, nx: int, ny: int, dt: float) -> Trajectory:
    """A ``nx`` × ``ny`` grid of positions visited row by row in a serpentine: one
    step per grid node, straight along a row, a half-circle U-turn (one step)
    between rows. Every frame is exactly at a node."""
    if nx < 1 or ny < 1:
        raise ValueError("grid shape must be at least 1 x 1")
    xs = np.linspace(x0, x1, nx) if nx > 1 else np.array([x0])
    ys = np.linspace(y0, y1, ny) if ny > 1 else np.array([y0])
    if nx == 1:   # a single column: a line along y
        tr = line((x0, ys[0]), (x0, ys[-1]), abs(ys[1] - ys[0]) if ny > 1 else 1.0, dt)
        return tr
    dxs = xs[1] - xs[0]
    heading = 0.0 if dxs > 0 else math.pi
    motions: list[tuple[float, float]] = []
    side = 1.0
    for j in range(ny):
        motions += [(abs(dxs), 0.0)] * (nx - 1)
        if j < ny - 1:
            dy = ys[j + 1] - ys[j]
            # half circle of diameter |dy|: turning left when the row runs east and y grows
            sign = side * (1.0 if dy > 0 else -1.0) * (1.0 if dxs > 0 else -1.0)
            motions.append((math.pi * abs(dy) / 2, sign * math.pi))
            side = -side
    return _from_motions((xs[0], ys[0], heading), motions, dt)


def loop(centre, radius: float, step: float, dt: float, repeat: int = 1, clockwise: bool = False) -> Trajectory:
    """Circles of ``radius`` around ``centre`` (counter-clockwise by default),
    starting east of the centre, ``repeat`` times; arcs of about ``step`` metres."""
    n = max(3, int(round(TWO_PI * radius / step)))
    dth = (-1.0 if clockwise else 1.0) * TWO_PI / n
    start = (centre[0] + radius, centre[1], math.pi / 2 if not clockwise else -math.pi / 2)
    return _from_motions(start, [(radius * abs(dth), dth)] * (n * repeat), dt)


def route(points, step: float, turn_step: float, dt: float, closed: bool = False, repeat: int = 1) -> Trajectory:
    """Drive through waypoints: turn in place towards the next one (steps of at
    most ``turn_step`` rad), then straight steps of at most ``step`` m. A closed
    route comes back to its first point and is looped ``repeat`` times; an open
    one is driven back and forth (traversal 2, 4, ... in reverse), as a robot
    does in a corridor."""
    pts = [tuple(map(float, p)) for p in points]
    if len(pts) < 2:
        raise ValueError("a route needs at least two points")
    if closed:
        pts = pts + [pts[0]]
    legs_fwd = list(zip(pts[:-1], pts[1:]))
    traversals = []
    for r in range(repeat):
        if closed or r % 2 == 0:
            traversals.append(legs_fwd)
        else:
            traversals.append([(b, a) for a, b in reversed(legs_fwd)])
    first = next(((a, b) for a, b in legs_fwd if math.hypot(b[0] - a[0], b[1] - a[1]) > 1e-12), None)
    if first is None:
        raise ValueError("all the route's points are the same")
    heading = math.atan2(first[1][1] - first[0][1], first[1][0] - first[0][0])
    motions: list[tuple[float, float]] = []
    th = heading
    for legs in traversals:
        for a, b in legs:
            length = math.hypot(b[0] - a[0], b[1] - a[1])
            if length <= 1e-12:
                continue
            want = math.atan2(b[1] - a[1], b[0] - a[0])
            d = float(wrap_pi(want - th))
            motions += _turn(d, turn_step)
            th += d
            motions += _leg(length, step)
    return _from_motions((pts[0][0], pts[0][1], heading), motions, dt)


def read_route_file(path: str | Path) -> list[tuple[float, float]]:
    """Waypoints from a text file: one ``x y`` or ``x, y`` (metres) per line;
    ``#`` starts a comment; a first line of column names is allowed. Extra
    columns are ignored. Errors name the file and line."""
    p = Path(path).expanduser()
    try:
        text = p.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BuildError(f"{p}: route file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BuildError(f"{p}: cannot read the route file ({e})") from None
    pts = []
    seen_data = False
    for i, raw in enumerate(text.splitlines(), 1):
        line_ = raw.split("#", 1)[0].strip()
        if not line_:
            continue
        fields = [f for f in line_.replace(",", " ").replace(";", " ").split() if f]
        try:
            x, y = float(fields[0]), float(fields[1])
        except (ValueError, IndexError):
            if not seen_data and not pts and any(c.isalpha() for c in line_):
                seen_data = True      # a header line
                continue
            raise SpecError(f"{p}:{i}: expected a waypoint 'x, y' (two numbers in metres), "
                            f"got {raw.strip()!r}") from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise SpecError(f"{p}:{i}: expected finite coordinates, got {raw.strip()!r}")
        seen_data = True
        pts.append((x, y))
    if len(pts) < 2:
        raise BuildError(f"{p}: expected at least 2 waypoints, found {len(pts)}")
    return pts


# ------------------------------------------------------------------ odometry
@dataclass(frozen=True)
class OdometryModel:
    """Measured odometry from the true (v, ω): scale, biases and Gaussian noise."""

    sigma_v: float = 0.0       # m/s
    sigma_w: float = 0.0       # rad/s
    bias_v: float = 0.0        # m/s
    bias_w: float = 0.0        # rad/s
    scale: float = 1.0

    def measure(self, v: float, w: float, rng: np.random.Generator) -> tuple[float, float]:
        vm = self.scale * v + self.bias_v
        wm = w + self.bias_w
        if self.sigma_v > 0 or self.sigma_w > 0:
            n = rng.standard_normal(2)
            vm += self.sigma_v * n[0]
            wm += self.sigma_w * n[1]
        return vm, wm


# ----------------------------------------------------------------- collisions
def blocked(seg: np.ndarray, circ: np.ndarray, p0, p1, radius: float) -> bool:
    """Whether a disc of ``radius`` moving straight from ``p0`` to ``p1`` meets a
    solid (segments (N, ≥4) x0 y0 x1 y1; cylinders (M, ≥3) cx cy r): the moving
    centre comes closer than ``radius`` to a segment or a cylinder."""
    p0 = np.asarray(p0, np.float64)
    p1 = np.asarray(p1, np.float64)
    if len(seg):
        a, b = seg[:, 0:2], seg[:, 2:4]
        if _segment_distance(a, b, p0, p1).min() < radius:
            return True
    if len(circ):
        c = circ[:, 0:2]
        d = _point_segment_distance(c, p0, p1)
        if np.any(d < circ[:, 2] + radius):
            return True
    return False


def _point_segment_distance(p, a, b):
    """Distance of points p (N, 2) to the segment a-b (2,) or segments a, b (N, 2)."""
    ab = b - a
    den = np.sum(ab * ab, axis=-1)
    t = np.where(den > 0, np.sum((p - a) * ab, axis=-1) / np.where(den > 0, den, 1.0), 0.0)
    t = np.clip(t, 0.0, 1.0)
    q = a + ab * t[..., None]
    return np.hypot(*(p - q).T)


def _segment_distance(a, b, p0, p1):
    """Distances between segments a-b (N) and the segment p0-p1 (0 if they cross)."""
    def cross(u, v):
        return u[..., 0] * v[..., 1] - u[..., 1] * v[..., 0]
    d1 = cross(b - a, p0 - a)
    d2 = cross(b - a, p1 - a)
    d3 = cross(p1 - p0, a - p0)
    d4 = cross(p1 - p0, b - p0)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    n = len(a)
    dist = np.minimum.reduce([
        _point_segment_distance(np.broadcast_to(p0, (n, 2)), a, b),
        _point_segment_distance(np.broadcast_to(p1, (n, 2)), a, b),
        _point_segment_distance(a, p0, p1),
        _point_segment_distance(b, p0, p1)])
    return np.where(crossing, 0.0, dist)


__all__ = ["Trajectory", "OdometryModel", "unicycle_step", "integrate_odometry", "line", "grid", "loop",
           "route", "read_route_file", "blocked", "wrap", "wrap_pi"]
