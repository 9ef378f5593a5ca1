"""Planar (unicycle) odometry: increments from poses and the inverse, path
integration of increments, vectorised.

Convention: pose ``(x, y, θ)`` with θ counter-clockwise from the x axis;
an increment ``(Δs, Δθ)`` is the distance travelled and the heading change over
one step. Integration uses the mid-point heading,

    θ_k = θ_{k-1} + Δθ_k,   x_k = x_{k-1} + Δs_k cos(θ_{k-1} + Δθ_k / 2),
    y_k = y_{k-1} + Δs_k sin(θ_{k-1} + Δθ_k / 2),

exact for a constant-curvature arc up to O(Δθ²) in the chord length.
"""
from __future__ import annotations

import numpy as np


def wrap_angle(a):
    """Angle(s) wrapped to [-π, π)."""
    return (np.asarray(a) + np.pi) % (2 * np.pi) - np.pi


def compass_to_math(bearing_rad):
    """Compass bearing (clockwise from north) → math angle (counter-clockwise from east)."""
    return wrap_angle(np.pi / 2 - np.asarray(bearing_rad))


def integrate_increments(delta: np.ndarray, pose0=(0.0, 0.0, 0.0)) -> np.ndarray:
    """Poses ``(n, 3)`` reached by applying increments ``delta (n, 2)`` from ``pose0``
    (row k is the pose after increment k)."""
    delta = np.asarray(delta, np.float64)
    x0, y0, th0 = (float(v) for v in pose0)
    theta = th0 + np.cumsum(delta[:, 1])
    mid = theta - delta[:, 1] / 2
    x = x0 + np.cumsum(delta[:, 0] * np.cos(mid))
    y = y0 + np.cumsum(delta[:, 0] * np.sin(mid))
    return np.stack([x, y, theta], axis=1)


def increments_from_poses(poses: np.ndarray) -> np.ndarray:
    """Increments ``(n, 2)`` between consecutive poses (row 0 is zero): Δs is the
    signed chord length (negative when moving backwards relative to the heading)
    and Δθ the wrapped heading change."""
    poses = np.asarray(poses, np.float64)
    out = np.zeros((len(poses), 2), np.float64)
    if len(poses) > 1:
        d = np.diff(poses[:, :2], axis=0)
        dth = wrap_angle(np.diff(poses[:, 2]))
        mid = poses[:-1, 2] + dth / 2
        out[1:, 0] = d[:, 0] * np.cos(mid) + d[:, 1] * np.sin(mid)
        out[1:, 1] = dth
    return out


def rates_from_increments(delta: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``[v, ω]`` per step: the increment divided by the time since the previous
    step (zeros at the first step and wherever Δt is zero)."""
    delta = np.asarray(delta, np.float64)
    dt = np.zeros(len(t))
    dt[1:] = np.diff(np.asarray(t, np.float64))
    out = np.zeros_like(delta)
    ok = dt > 0
    out[ok] = delta[ok] / dt[ok, None]
    return out
