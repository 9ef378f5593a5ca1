"""Ground truth "is the same place" predicates and positions per step, vectorised.

Two notions, as the place-recognition literature uses them:

- **by frame number** (Nordland: frame N of one season is the place of frame N
  of another): i ≡ j  ⇔  |i − j| ≤ τ, with τ = 1–2 frames at Nordland's 10-s
  spacing;
- **by metric radius** (TUC corridor, Sussex routes, KITTI): i ≡ j  ⇔
  ‖p_i − p_j‖ ≤ r with p the ground-truth positions (TUC, as in the MCN
  paper: a loop proposal (t₁, t₂) is true if ‖p(t₁) − p(t₂)‖ ≤ r, r = 1–3 m).

Every function takes arrays and broadcasts; ``pairwise=True`` gives the full
query × reference matrix that precision–recall code expects.
"""
from __future__ import annotations

import numpy as np


def same_place_frames(i, j, tolerance: int = 1, pairwise: bool = False) -> np.ndarray:
    """``|i − j| ≤ tolerance`` for frame numbers/indices (elementwise, or the
    (len(i), len(j)) matrix when ``pairwise``)."""
    i = np.asarray(i, np.int64)
    j = np.asarray(j, np.int64)
    if pairwise:
        return np.abs(i[:, None] - j[None, :]) <= tolerance
    return np.abs(i - j) <= tolerance


def frame_ground_truth_matrix(n_query: int, n_ref: int | None = None, tolerance: int = 1) -> np.ndarray:
    """Boolean (n_query, n_ref) matrix of the identity ground truth with a
    tolerance band (query k matches references k − τ … k + τ)."""
    n_ref = n_query if n_ref is None else n_ref
    return same_place_frames(np.arange(n_query), np.arange(n_ref), tolerance, pairwise=True)


def same_place_metric(pos_a, pos_b, radius: float, pairwise: bool = False) -> np.ndarray:
    """``‖a − b‖ ≤ radius`` for positions (…, D) (only the first two coordinates
    are used, so poses (x, y, θ) can be passed directly)."""
    a = np.asarray(pos_a, np.float64)[..., :2]
    b = np.asarray(pos_b, np.float64)[..., :2]
    if pairwise:
        d2 = ((a[:, None, :] - b[None, :, :]) ** 2).sum(-1)
    else:
        d2 = ((a - b) ** 2).sum(-1)
    return d2 <= radius * radius


def positions_at(times, gt_t, gt_xy) -> np.ndarray:
    """Ground-truth positions (n, 2) at ``times`` by linear interpolation of a
    trajectory ``gt_xy`` sampled at increasing ``gt_t`` (held at the ends)."""
    times = np.asarray(times, np.float64)
    gt_t = np.asarray(gt_t, np.float64)
    gt_xy = np.asarray(gt_xy, np.float64)
    return np.stack([np.interp(times, gt_t, gt_xy[:, c]) for c in range(gt_xy.shape[1])], axis=-1)


def headings_at(times, gt_t, gt_theta) -> np.ndarray:
    """Ground-truth headings at ``times``, interpolated on the unwrapped angle and
    wrapped back to [−π, π)."""
    th = np.interp(np.asarray(times, np.float64), gt_t, np.unwrap(np.asarray(gt_theta, np.float64)))
    return (th + np.pi) % (2 * np.pi) - np.pi


def loop_truth(t1, t2, gt_t, gt_xy, radius: float) -> np.ndarray:
    """Whether each loop proposal joining times ``t1`` and ``t2`` is a true loop
    closure: the ground-truth positions at both times lie within ``radius``."""
    return same_place_metric(positions_at(t1, gt_t, gt_xy), positions_at(t2, gt_t, gt_xy), radius)


def revisits(positions, radius: float, min_separation: int) -> np.ndarray:
    """Pairs (i, j), j < i − min_separation, of steps whose positions lie within
    ``radius``: the places a trajectory comes back to (vectorised over the
    pair matrix; fine for a few thousand steps)."""
    p = np.asarray(positions, np.float64)[:, :2]
    close = same_place_metric(p, p, radius, pairwise=True)
    i, j = np.nonzero(np.tril(close, k=-(min_separation + 1)))
    return np.stack([i, j], axis=1)
