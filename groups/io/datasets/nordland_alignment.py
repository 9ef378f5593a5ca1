"""Which GPS time belongs to which Nordland frame.

Frame ``images-N`` is second N of the season's *video*; the GPS log starts at its
own first fix. Two facts, both measured on the data (``tests/io/test_datasets_nordland.py``):

1. **Summer runs in real time with one constant offset.** A GPS fix at e seconds
   after the first fix is frame second N = e + o. The offset o is found by
   matching the train's stops: for every pair of consecutive frames (10 s apart)
   the frame difference d_k = mean |I_k − I_{k−1}| is near zero while the train
   stands; the GPS distance covered between the same two instants,
   D_k(o) = s(N_k − o) − s(N_{k−1} − o), is zero then too. o maximises the Pearson
   correlation of log(d_k + 10⁻³) with log(1 + D_k(o)) over the frame pairs
   (dark tunnel frames excluded), searched over whole seconds:

       summer: o = 168 s (r = 0.93; the video starts 168 s before the first fix,
       05:38:00, and its first 17 frames, 10…170, are the blank station standstill).

   An independent cue agrees: the dark (tunnel) frames fall into the GPS gaps
   (no fix in tunnels) best for o = 167–168 s (:func:`tunnel_agreement`). The
   estimate over each 2 000-s window of frames that holds a stop gives 165–169 s
   (no drift over the 5 h). The correlation peak is broad (±10 s costs only
   0.006–0.015, the frame difference follows the speed, not only the stops); the
   stop-set Jaccard index is flat over 164–171 s: o is good to about ±4 s.

2. **The other seasons are not real time.** NRK synchronised the four videos
   along the track, so the winter video shows the train where the summer video
   shows it: winter frames stand still exactly where summer frames do (e.g.
   1290–1780, 50 frames, in both), while the winter train's real stops, in its
   GPS log, have other lengths and places. No single offset fits (best winter
   o = 100 s, r = 0.33); the implied offset wanders between +170 and −640 s.
   Winter GPS times are therefore found by **track matching**: the position of
   frame N on the reference (summer) track is looked up on the winter GPS track
   (monotone nearest fix, :func:`monotone_nearest`; 96.8 % of the frames match a
   fix within 30 m, the rest — tunnels — are interpolated). With that warp the
   winter frame stills agree with the winter GPS stops (r = 0.89; Jaccard index
   of the still sets 0.81, against 0.27 for the best constant offset), and the
   winter position of frame N lies a median 5.3 m (95 %: 12.5 m) from the
   summer position of frame N.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from neurosim import BuildError

from .nordland_gps import NordlandGPS

DARK = 15.0 / 255.0          # mean intensity under which a frame is "dark" (tunnel, night)
MAX_MATCH_DIST = 30.0        # m; a frame farther than this from every fix is unmatched


def frame_differences(frames: np.ndarray, dark: float = DARK) -> tuple[np.ndarray, np.ndarray]:
    """``d (n-1,)``: mean absolute difference of consecutive frames, and
    ``valid (n-1,)``: neither frame dark."""
    f = frames.reshape(len(frames), -1)
    d = np.abs(np.diff(f, axis=0)).mean(axis=1)
    m = f.mean(axis=1)
    return d, (m[1:] > dark) & (m[:-1] > dark)


@dataclass(frozen=True)
class OffsetEstimate:
    offset: float            # s: frame second = GPS elapsed + offset
    score: float             # correlation at the best offset
    offsets: np.ndarray      # every offset tried
    scores: np.ndarray       # and its correlation (nan where too few pairs)


def estimate_offset(frame_seconds: np.ndarray, diff: np.ndarray, valid: np.ndarray,
                    gps_t: np.ndarray, gps_dist: np.ndarray, search=(-1800.0, 1800.0), step: float = 1.0,
                    min_pairs: int = 50, chunk: int = 200) -> OffsetEstimate:
    """The constant offset o (frame second = GPS time + o) that best matches the
    frame differences to the GPS distance covered between consecutive frames
    (see the module docstring). Vectorised over offsets in chunks."""
    n0, n1 = np.asarray(frame_seconds[:-1], np.float64), np.asarray(frame_seconds[1:], np.float64)
    a = np.log(np.asarray(diff, np.float64) + 1e-3)
    offsets = np.arange(search[0], search[1] + step / 2, step, dtype=np.float64)
    scores = np.full(len(offsets), np.nan)
    for c in range(0, len(offsets), chunk):
        o = offsets[c:c + chunk, None]
        t0, t1 = n0[None, :] - o, n1[None, :] - o
        m = (t0 >= gps_t[0]) & (t1 <= gps_t[-1]) & valid[None, :]
        b = np.log1p(np.interp(t1, gps_t, gps_dist) - np.interp(t0, gps_t, gps_dist))
        scores[c:c + chunk] = _masked_corr(np.broadcast_to(a, m.shape), b, m, min_pairs)
    if not np.isfinite(scores).any():
        raise BuildError(f"cannot estimate the GPS offset: fewer than {min_pairs} frame pairs overlap the GPS "
                         f"log for every offset in [{search[0]}, {search[1]}] s")
    best = int(np.nanargmax(scores))
    return OffsetEstimate(float(offsets[best]), float(scores[best]), offsets, scores)


def _masked_corr(a, b, m, min_pairs):
    """Row-wise Pearson correlation of a and b over the mask m."""
    n = m.sum(axis=1)
    w = m.astype(np.float64)
    with np.errstate(invalid="ignore", divide="ignore"):
        ma = (a * w).sum(1) / n
        mb = (b * w).sum(1) / n
        da, db = (a - ma[:, None]) * w, (b - mb[:, None]) * w
        r = (da * db).sum(1) / np.sqrt((da * da).sum(1) * (db * db).sum(1))
    r[(n < min_pairs) | ~np.isfinite(r)] = np.nan
    return r


def tunnel_agreement(frame_seconds: np.ndarray, frame_means: np.ndarray, gps: NordlandGPS,
                     offsets: np.ndarray, dark: float = DARK, max_age: float = 3.0) -> np.ndarray:
    """Jaccard index, per offset, between the dark frames and the frames that fall
    into a GPS gap (no fix within ``max_age`` s): tunnels seen by both sensors."""
    dk = frame_means <= dark
    out = np.zeros(len(offsets))
    for i, o in enumerate(offsets):
        t = frame_seconds - o
        inside = (t >= gps.t[0]) & (t <= gps.t[-1])
        gap = gps.fix_age(t) > max_age
        union = ((dk | gap) & inside).sum()
        out[i] = ((dk & gap) & inside).sum() / union if union else 0.0
    return out


@njit(nogil=True, cache=True)
def _monotone_nearest(query, ref, window):
    n = query.shape[0]
    idx = np.empty(n, np.int64)
    dist = np.empty(n, np.float64)
    j = 0
    for k in range(n):
        best = np.inf
        bj = j
        for i in range(j, min(j + window, ref.shape[0])):
            dx = ref[i, 0] - query[k, 0]
            dy = ref[i, 1] - query[k, 1]
            d = dx * dx + dy * dy
            if d < best:
                best = d
                bj = i
        idx[k] = bj
        dist[k] = np.sqrt(best)
        j = bj
    return idx, dist


def monotone_nearest(query: np.ndarray, ref: np.ndarray, window: int = 1500) -> tuple[np.ndarray, np.ndarray]:
    """For each query point in order, the nearest reference point at or after the
    previous match, among the next ``window`` reference points: a monotone
    matching of a track onto another one (numba kernel)."""
    return _monotone_nearest(np.ascontiguousarray(query, np.float64), np.ascontiguousarray(ref, np.float64),
                             int(window))


def monotone_nearest_reference(query, ref, window=1500):
    """Plain-numpy reference of :func:`monotone_nearest` (for the tests)."""
    idx = np.empty(len(query), np.int64)
    dist = np.empty(len(query))
    j = 0
    for k, q in enumerate(np.asarray(query, np.float64)):
        seg = np.asarray(ref, np.float64)[j:j + window]
        d = np.hypot(seg[:, 0] - q[0], seg[:, 1] - q[1])
        b = int(np.argmin(d))
        idx[k], dist[k], j = j + b, d[b], j + b
    return idx, dist


def track_warp(frame_seconds: np.ndarray, ref_xy: np.ndarray, ref_ok: np.ndarray, gps: NordlandGPS, origin,
               max_dist: float = MAX_MATCH_DIST, window: int = 1500) -> tuple[np.ndarray, np.ndarray]:
    """GPS times of ``gps`` at which its train passed the reference positions
    ``ref_xy`` (one per frame, in order; ``ref_ok`` marks the trustworthy ones).
    Frames between matches get times interpolated between their matched
    neighbours; before the first and after the last match the video is taken to
    run in real time. Returns (times, matched)."""
    xy = gps.positions(origin)
    idx, dist = monotone_nearest(ref_xy, xy, window)
    matched = ref_ok & (dist <= max_dist)
    if matched.sum() < 2:
        raise BuildError(f"{gps.path}: the GPS track never comes within {max_dist} m of the reference track "
                         f"(expected the same railway line)")
    k = np.flatnonzero(matched)
    n = np.asarray(frame_seconds, np.float64)
    tk = gps.t[idx[k]].astype(np.float64)
    times = np.interp(n, n[k], tk)
    times[:k[0]] = tk[0] - (n[k[0]] - n[:k[0]])
    times[k[-1] + 1:] = tk[-1] + (n[k[-1] + 1:] - n[k[-1]])
    return times, matched
