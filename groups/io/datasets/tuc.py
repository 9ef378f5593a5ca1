"""``io.tuc_log``: the TUC SLAM dataset (TU Chemnitz corridor / lecture hall).

Files (``tuc_corridor/readme.txt``): ``<Env>_Input.txt`` holds ``odom2 t vx vy ω
cov_vx cov_vy cov_ω`` at 10 Hz (m/s, m/s, rad/s; body frame) and the visual
front end's proposals ``loop t1 t2 similarity`` (t1 the current, t2 the earlier
time, similarity in (0, 1]); ``<Env>_GT.txt`` holds ``point2 t x y 0 0 0 0`` and
``angle t yaw 0`` at 5 Hz. Licence CC BY-NC-SA 4.0 (read in place, never copied).

Per step (one odometry row, or every N-th):

- ``delta`` = (Δs, Δθ) = (∫ v_x dt, ∫ ω dt) between the previous and the
  current step's times, trapezoid rule over the 10 Hz rows (the lateral v_y —
  median |v_y| = 0.0004 m/s in the corridor log — is dropped: a unicycle);
- ``odometry`` = (v, ω) = delta / Δt (the rows themselves at ``every: 1``,
  up to the trapezoid average);
- ``pose`` = ground truth (x, y, yaw) interpolated at the step's time (linear;
  yaw on the unwrapped angle);
- ``loops`` (K, 3): the proposals whose t1 falls in (t_{k−1}, t_k], as rows
  [t2 (s), similarity, step index of t2 in this run (−1 if before the range)],
  best similarity first, padded with [−1, 0, −1]; ``n_loops`` their count.
  Whether a proposal is a true loop closure: :func:`~.ground_truth.loop_truth`.

Timing, measured on the corridor log: the distance covered over 5-s windows by
the ground truth and by ∫ v_x dt correlate best at lag 0.0 s (r = 0.993), so
positions and odometry share one clock; the ground-truth *yaw*, however, trails
the integrated turn rate by ≈ 0.9 s (r = 0.940 at lag 0, 0.980 at 0.9 s) — it
looks smoothed or derived from the track. Over the whole 2 269-s run
dead reckoning from the odometry ends 37 m (max 191 m) from the ground truth;
after 120 s it is within 0.7 m.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosim import BuildError, Output, Param, Port, register_group
from neurosim.data import data_path

from .base import SequenceSource
from .ground_truth import headings_at, positions_at
from .parsing import check_unknown_tags, parse_numeric, read_lines, tags

INPUT_WHAT = "a TUC input log of 'odom2 t vx vy omega cov…' and 'loop t1 t2 similarity' lines"
GT_WHAT = "a TUC ground-truth log of 'point2 t x y …' and 'angle t yaw …' lines"
COVERAGE_SLACK = 1.0   # s by which the ground truth and the odometry may differ in start / end


@dataclass(frozen=True)
class TUCLog:
    """Parsed TUC input and ground-truth logs (arrays in time order)."""

    input_path: Path
    gt_path: Path
    odom_t: np.ndarray       # (n,) s
    odom: np.ndarray         # (n, 3) vx m/s, vy m/s, ω rad/s
    odom_cov: np.ndarray     # (n, 3)
    loop_t1: np.ndarray      # (m,) s, current time
    loop_t2: np.ndarray      # (m,) s, earlier time
    loop_sim: np.ndarray     # (m,) similarity in (0, 1]
    gt_t: np.ndarray         # (g,) s
    gt_xy: np.ndarray        # (g, 2) m
    gt_yaw: np.ndarray       # (g,) rad

    def gt_pose_at(self, t) -> np.ndarray:
        """Ground-truth (x, y, yaw) at times ``t``."""
        return np.concatenate([positions_at(t, self.gt_t, self.gt_xy),
                               headings_at(t, self.gt_t, self.gt_yaw)[:, None]], axis=1)

    def integrals(self) -> tuple[np.ndarray, np.ndarray]:
        """Cumulative ∫ v_x dt and ∫ ω dt at every odometry time (trapezoid)."""
        dt = np.diff(self.odom_t)
        s = np.concatenate([[0.0], np.cumsum(0.5 * (self.odom[1:, 0] + self.odom[:-1, 0]) * dt)])
        th = np.concatenate([[0.0], np.cumsum(0.5 * (self.odom[1:, 2] + self.odom[:-1, 2]) * dt)])
        return s, th


def _increasing(text, rows, t, what):
    bad = np.flatnonzero(np.diff(t) <= 0)
    if bad.size:
        k = int(rows[bad[0] + 1])
        raise BuildError(f"{text.where(k)}: time {t[bad[0] + 1]} is not after the previous {what} line's "
                         f"{t[bad[0]]} (expected increasing time stamps)")


def read_tuc_log(input_path: str | Path, gt_path: str | Path) -> TUCLog:
    """Parse a TUC input log and its ground truth; a missing, malformed or
    truncated file, or ground truth that does not cover the odometry, is one
    BuildError naming the file (and line)."""
    text = read_lines(input_path, INPUT_WHAT)
    tag = tags(text)
    check_unknown_tags(text, tag, ("odom2", "loop"), INPUT_WHAT)
    ro, rl = np.flatnonzero(tag == "odom2"), np.flatnonzero(tag == "loop")
    if ro.size < 2:
        raise BuildError(f"{text.path}: {ro.size} odom2 line(s) (expected {INPUT_WHAT})")
    od = parse_numeric(text, ro, 8, "odom2 t vx vy omega cov_vx cov_vy cov_omega", first_field=1)
    lp = parse_numeric(text, rl, 4, "loop t1 t2 similarity", first_field=1)
    _increasing(text, ro, od[:, 0], "odom2")
    if lp.size and not ((lp[:, 2] >= 0) & (lp[:, 2] <= 1)).all():
        k = int(rl[np.flatnonzero((lp[:, 2] < 0) | (lp[:, 2] > 1))[0]])
        raise BuildError(f"{text.where(k)}: similarity outside [0, 1] (expected loop t1 t2 similarity)")

    gtext = read_lines(gt_path, GT_WHAT)
    gtag = tags(gtext)
    check_unknown_tags(gtext, gtag, ("point2", "angle"), GT_WHAT)
    rp, ra = np.flatnonzero(gtag == "point2"), np.flatnonzero(gtag == "angle")
    pt = parse_numeric(gtext, rp, 8, "point2 t x y cov(4)", first_field=1)
    an = parse_numeric(gtext, ra, 4, "angle t yaw cov", first_field=1)
    if len(pt) < 2:
        raise BuildError(f"{gtext.path}: {len(pt)} point2 line(s) (expected {GT_WHAT})")
    _increasing(gtext, rp, pt[:, 0], "point2")
    if len(an) != len(pt) or not np.allclose(an[:, 0], pt[:, 0]):
        n = min(len(an), len(pt))
        k = int(np.flatnonzero(~np.isclose(an[:n, 0], pt[:n, 0]))[0]) if n and not np.allclose(
            an[:n, 0], pt[:n, 0]) else n
        where = gtext.where(int(ra[k])) if k < len(ra) else f"{gtext.path}"
        raise BuildError(f"{where}: {len(pt)} point2 and {len(an)} angle lines, first differing at entry {k} "
                         f"(expected one angle line per point2 line, same time stamps; file truncated?)")
    t0, t1 = od[0, 0], od[-1, 0]
    if abs(pt[0, 0] - t0) > COVERAGE_SLACK or abs(pt[-1, 0] - t1) > COVERAGE_SLACK:
        short = gtext.path if pt[-1, 0] < t1 else text.path      # the one that ends first
        raise BuildError(f"{short}: the ground truth covers {pt[0, 0]:.1f}–{pt[-1, 0]:.1f} s but the odometry "
                         f"{t0:.1f}–{t1:.1f} s (expected the same span within {COVERAGE_SLACK} s: a file is "
                         f"truncated, or the two files are not of the same run)")
    if lp.size:
        out = (lp[:, :2] < t0 - COVERAGE_SLACK) | (lp[:, :2] > t1 + COVERAGE_SLACK)
        if out.any():
            k = int(rl[np.flatnonzero(out.any(axis=1))[0]])
            raise BuildError(f"{text.where(k)}: loop time outside the odometry span {t0:.1f}–{t1:.1f} s "
                             f"(odometry truncated?)")
    return TUCLog(text.path, gtext.path, od[:, 0], od[:, 1:4], od[:, 4:7], lp[:, 0], lp[:, 1], lp[:, 2],
                  pt[:, 0], pt[:, 1:3], an[:, 1])


def loop_table(step_t: np.ndarray, prev_t: float, t1, t2, sim, max_loops: int | None, last_t=None):
    """Dense (n_steps, K, 3) table of the proposals per step (see the module
    docstring) and the count per step; vectorised by sort + rank."""
    n = len(step_t)
    bounds = np.concatenate([[prev_t], step_t])
    if last_t is not None:
        bounds[-1] = max(bounds[-1], last_t)
    k = np.searchsorted(bounds, t1, side="left") - 1          # bounds[k] < t1 <= bounds[k+1]
    keep = (k >= 0) & (k < n)
    k, t2s, sims = k[keep], np.asarray(t2)[keep], np.asarray(sim)[keep]
    order = np.lexsort((-sims, k))
    k, t2s, sims = k[order], t2s[order], sims[order]
    counts = np.bincount(k, minlength=n)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.arange(len(k)) - first[k]
    kmax = int(counts.max()) if counts.size and counts.max() > 0 else 1
    width = kmax if max_loops is None else int(max_loops)
    table = np.zeros((n, width, 3), np.float64)
    table[:, :, 0] = -1.0            # padding (finite, so recordings and checks stay clean)
    table[:, :, 2] = -1
    use = rank < width
    # step index of t2: nearest selected step, −1 when before the first one
    j = np.clip(np.searchsorted(step_t, t2s, side="left"), 0, n - 1)
    jm = np.clip(j - 1, 0, n - 1)
    j = np.where(np.abs(step_t[jm] - t2s) < np.abs(step_t[j] - t2s), jm, j)
    j = np.where(t2s < bounds[0], -1, j)
    table[k[use], rank[use]] = np.stack([t2s[use], sims[use], j[use]], axis=1)
    return table, np.minimum(counts, width)


@register_group("io.tuc_log")
class TUCLogSource(SequenceSource):
    """TUC corridor / lecture-hall odometry with loop proposals and ground truth.

        Δs_k = ∫_{t_{k−1}}^{t_k} v_x dt,  Δθ_k = ∫_{t_{k−1}}^{t_k} ω dt  (trapezoid over the 10 Hz rows)
        (v, ω)_k = (Δs_k, Δθ_k) / (t_k − t_{k−1});  pose_k = ground truth at t_k
        loops_k = {(t2, similarity) : t_{k−1} < t1 ≤ t_k}

    Details in the module docstring. ``range`` indexes the odometry rows."""

    params = {
        "environment": Param("Corridor", str, choices=("Corridor", "Lecture_Hall"),
                             doc="which TUC log, when input/ground_truth are null"),
        "input": Param(None, str, nullable=True,
                       doc="the *_Input.txt log (null: <data root>/tuc_corridor/<environment>_Input.txt)"),
        "ground_truth": Param(None, str, nullable=True,
                              doc="the *_GT.txt log (null: beside the input, <environment>_GT.txt)"),
        "max_loops": Param(None, int, low=1, nullable=True,
                           doc="rows of the loops output (null: the most proposals any step gets)"),
        **SequenceSource.params,
    }
    outputs = {
        "odometry": Output("v m/s, ω rad/s since the previous step", np.float32),
        "delta": Output("Δs m, Δθ rad since the previous step", np.float32),
        "pose": Output("ground truth x m, y m, yaw rad", np.float32),
        "timestamp": Output("time of the log entry [s]", np.float64),
        "loops": Output("[t2 s, similarity, step of t2] per loop proposal (max_loops, 3)", np.float32),
        "n_loops": Output("proposals this step", np.int64),
        "index": Output("odometry row", np.int64),
    }
    main_output = "odometry"

    def setup(self, inputs):
        env = self.p.environment
        inp = Path(self.p.input) if self.p.input else data_path("tuc_corridor") / f"{env}_Input.txt"
        gt = Path(self.p.ground_truth) if self.p.ground_truth else inp.with_name(
            inp.name.replace("_Input", "_GT") if "_Input" in inp.name else f"{env}_GT.txt")
        logd = read_tuc_log(inp, gt)
        self.log = logd
        sel = self._select(len(logd.odom_t))
        t = logd.odom_t[sel]
        s, th = logd.integrals()
        delta = np.zeros((len(sel), 2))
        delta[1:, 0] = np.diff(s[sel])
        delta[1:, 1] = np.diff(th[sel])
        rates = np.zeros_like(delta)
        rates[1:] = delta[1:] / np.diff(t)[:, None]
        prev_t = logd.odom_t[sel[0] - 1] if sel[0] > 0 else -np.inf
        # proposals stamped after the last odometry row (39 in the corridor log, ≤ 0.22 s
        # later) belong to the last step when the run plays to the end of the log
        last_t = np.inf if sel[-1] == len(logd.odom_t) - 1 else None
        table, counts = loop_table(t, prev_t, logd.loop_t1, logd.loop_t2, logd.loop_sim, self.p.max_loops,
                                   last_t)
        self._columns = {
            "odometry": rates.astype(np.float32), "delta": delta.astype(np.float32),
            "pose": logd.gt_pose_at(t).astype(np.float32), "timestamp": t[:, None],
            "loops": table.astype(np.float32), "n_loops": counts[:, None].astype(np.int64),
            "index": sel[:, None]}
        width = table.shape[1]
        return {"odometry": Port((2,), np.float32),
                "delta": Port((2,), np.float32),
                "pose": Port((3,), np.float32),
                "timestamp": Port((1,), np.float64),
                "loops": Port((width, 3), np.float32),
                "n_loops": Port((1,), np.int64),
                "index": Port((1,), np.int64)}

    @classmethod
    def example_size(cls):
        return None
