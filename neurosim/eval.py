"""Evaluation metrics on similarity / activity matrices and trajectories.

Conventions: ``S[i, j]`` is the similarity of query i to database entry j
(higher = more similar); ``G[i, j]`` is True where i and j are the same place.
All functions are vectorised numpy.
"""
from __future__ import annotations

import numpy as np

from .errors import NeurosimError


def _check(S, G):
    S = np.asarray(S, dtype=np.float64)
    G = np.asarray(G, dtype=bool)
    if S.shape != G.shape or S.ndim != 2:
        raise NeurosimError(f"similarity {S.shape} and ground truth {G.shape} must be equal 2-D shapes")
    return S, G


def precision_recall_best_match(S, G, valid=None):
    """The usual place-recognition curve: each query keeps its best match
    (argmax_j S[i, j]); sweeping a threshold on that score, a kept match is a true
    positive if G says so. Recall is over the queries that have a true match
    (``valid``: a boolean mask of the queries to count; default: those with any G).

    Returns (precision, recall, thresholds), recall increasing."""
    S, G = _check(S, G)
    best = np.argmax(S, axis=1)
    score = S[np.arange(S.shape[0]), best]
    correct = G[np.arange(S.shape[0]), best]
    has_match = G.any(axis=1) if valid is None else np.asarray(valid, bool)
    order = np.argsort(-score, kind="stable")
    tp = np.cumsum(correct[order] & has_match[order])
    fp = np.cumsum(~correct[order] | ~has_match[order])
    n_pos = max(int(has_match.sum()), 1)
    precision = tp / np.maximum(tp + fp, 1)
    recall = tp / n_pos
    return precision, recall, score[order]


def precision_recall_all_pairs(S, G):
    """Precision–recall over every (i, j) pair thresholded on S (loop-closure
    style: each pair above the threshold is a detection)."""
    S, G = _check(S, G)
    s = S.ravel()
    g = G.ravel()
    order = np.argsort(-s, kind="stable")
    tp = np.cumsum(g[order])
    fp = np.cumsum(~g[order])
    precision = tp / np.maximum(tp + fp, 1)
    recall = tp / max(int(g.sum()), 1)
    return precision, recall, s[order]


def auc(precision, recall) -> float:
    """Area under the precision–recall curve (step-wise, recall increasing)."""
    p = np.asarray(precision, float)
    r = np.asarray(recall, float)
    r_prev = np.concatenate([[0.0], r[:-1]])
    return float(np.sum((r - r_prev) * p))


def max_f1(precision, recall) -> float:
    p = np.asarray(precision, float)
    r = np.asarray(recall, float)
    f = np.where(p + r > 0, 2 * p * r / np.maximum(p + r, 1e-12), 0.0)
    return float(f.max()) if f.size else 0.0


def recall_at_precision(precision, recall, target: float = 1.0) -> float:
    """Highest recall reached with precision ≥ target (0 if never)."""
    ok = np.asarray(precision) >= target
    return float(np.max(np.asarray(recall)[ok])) if ok.any() else 0.0


def recall_at_k(S, G, k: int = 1) -> float:
    """Fraction of the queries with a true match whose k best candidates include one."""
    S, G = _check(S, G)
    has = G.any(axis=1)
    k = min(k, S.shape[1])
    top = np.argpartition(-S, k - 1, axis=1)[:, :k]
    hit = np.take_along_axis(G, top, axis=1).any(axis=1)
    return float(hit[has].mean()) if has.any() else 0.0


def confusion_at(scores, truth, threshold: float) -> dict:
    """TP, FP, FN, TN, precision, recall, F1 of detections ``scores ≥ threshold``
    against boolean ``truth`` (same shape)."""
    s = np.asarray(scores, float)
    t = np.asarray(truth, bool)
    det = s >= threshold
    tp = int(np.sum(det & t))
    fp = int(np.sum(det & ~t))
    fn = int(np.sum(~det & t))
    tn = int(np.sum(~det & ~t))
    p = tp / (tp + fp) if tp + fp else 0.0
    r = tp / (tp + fn) if tp + fn else 0.0
    f1 = 2 * p * r / (p + r) if p + r else 0.0
    return {"tp": tp, "fp": fp, "fn": fn, "tn": tn, "precision": p, "recall": r, "f1": f1}


def metric_ground_truth(positions_a, positions_b, radius: float, min_separation: int = 0):
    """G[i, j] = |p_a[i] − p_b[j]| ≤ radius; with ``min_separation`` > 0 (the same
    sequence), pairs fewer than that many frames apart are excluded (False)."""
    a = np.asarray(positions_a, float)[:, None, :2]
    b = np.asarray(positions_b, float)[None, :, :2]
    G = np.sqrt(((a - b) ** 2).sum(-1)) <= radius
    if min_separation:
        i = np.arange(G.shape[0])[:, None]
        j = np.arange(G.shape[1])[None, :]
        G &= np.abs(i - j) >= min_separation
    return G


def frame_ground_truth(n_query: int, n_db: int, tolerance: int = 0):
    """G[i, j] = |i − j| ≤ tolerance (Nordland: the same frame number is the same place)."""
    i = np.arange(n_query)[:, None]
    j = np.arange(n_db)[None, :]
    return np.abs(i - j) <= tolerance


def align_2d(est, ref):
    """Least-squares rigid alignment (rotation + translation, Umeyama without
    scale) of estimated 2-D positions to reference ones; returns the aligned est."""
    est = np.asarray(est, float)[:, :2]
    ref = np.asarray(ref, float)[:, :2]
    me, mr = est.mean(0), ref.mean(0)
    H = (est - me).T @ (ref - mr)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, d]) @ U.T
    return (est - me) @ R.T + mr


def trajectory_error(est, ref, align: bool = True) -> dict:
    """Absolute trajectory error of 2-D positions (after rigid alignment):
    RMSE, mean, median, max in the units of the positions."""
    est = np.asarray(est, float)[:, :2]
    ref = np.asarray(ref, float)[:, :2]
    if est.shape != ref.shape:
        raise NeurosimError(f"trajectories of different lengths: {est.shape} vs {ref.shape}")
    e = align_2d(est, ref) if align else est
    d = np.sqrt(((e - ref) ** 2).sum(1))
    return {"rmse": float(np.sqrt((d ** 2).mean())), "mean": float(d.mean()),
            "median": float(np.median(d)), "max": float(d.max())}


# --------------------------------------------------------------- context paper
# The scores of ../shared/papers/002_6d8cf0c345f63bc2.txt section VII-B, on place-cell
# activities A[q, k] (query panorama q, place cell k), the query positions X[q]
# and the positions L[k] where the place cells were learned.

def _distances(query_positions, place_positions):
    q = np.asarray(query_positions, float)[:, None, :2]
    p = np.asarray(place_positions, float)[None, :, :2]
    return np.sqrt(((q - p) ** 2).sum(-1))


def three_winners_distance(A, query_positions, place_positions, k: int = 3, normalise: str = "ideal") -> float:
    """3WD: the mean distance between each query position and the positions where
    its k = 3 most active place cells were learned, normalised so that 1 is the
    best possible score.

    The paper normalises "by the average distance between two learned places" and
    states that the result is ≥ 1 with 1 the best. We take the normaliser that
    makes both true: the same mean distance for the k *nearest* learned places (a
    perfect recogniser) — ``normalise="ideal"``, the default. ``"spacing"`` divides
    by the mean nearest-neighbour distance between learned places instead (the
    literal reading; then the score can be < 1)."""
    A = np.asarray(A, float)
    D = _distances(query_positions, place_positions)
    if A.shape != D.shape:
        raise NeurosimError(f"activities {A.shape} do not match {D.shape} (queries, learned places)")
    k = min(k, A.shape[1])
    winners = np.argsort(-A, axis=1, kind="stable")[:, :k]
    got = np.take_along_axis(D, winners, axis=1).mean()
    if normalise == "ideal":
        best = np.sort(D, axis=1)[:, :k].mean()
    elif normalise == "spacing":
        P = _distances(place_positions, place_positions)
        np.fill_diagonal(P, np.inf)
        best = P.min(axis=1).mean()
    else:
        raise NeurosimError(f"normalise must be 'ideal' or 'spacing', got {normalise!r}")
    return float(got / best) if best > 0 else float("inf")


def mean_average_precision(A, query_positions, place_positions, n_relevant: int = 3,
                           radius: float | None = None) -> float:
    """MAP: for each query, rank the place cells by activity; the relevant ones are
    the ``n_relevant`` learned nearest to the query position (or those within
    ``radius``); average precision = mean over the relevant cells of the precision
    at their rank; MAP = mean over queries (in [0, 1], 1 perfect)."""
    A = np.asarray(A, float)
    D = _distances(query_positions, place_positions)
    if radius is not None:
        relevant = D <= radius
    else:
        n = min(n_relevant, D.shape[1])
        nearest = np.argsort(D, axis=1, kind="stable")[:, :n]
        relevant = np.zeros_like(D, bool)
        np.put_along_axis(relevant, nearest, True, axis=1)
    order = np.argsort(-A, axis=1, kind="stable")
    rel_sorted = np.take_along_axis(relevant, order, axis=1)
    hits = np.cumsum(rel_sorted, axis=1)
    ranks = np.arange(1, A.shape[1] + 1)[None, :]
    prec_at = hits / ranks
    n_rel = rel_sorted.sum(axis=1)
    ap = np.where(n_rel > 0, (prec_at * rel_sorted).sum(axis=1) / np.maximum(n_rel, 1), 0.0)
    keep = n_rel > 0
    return float(ap[keep].mean()) if keep.any() else 0.0


def winners_to_noise_ratio(A, k: int = 3) -> float:
    """WNR: per query, the mean activity of the k = 3 most active place cells over
    the mean activity of the others; averaged over queries (≥ 1, higher better)."""
    A = np.asarray(A, float)
    if A.shape[1] <= k:
        raise NeurosimError(f"WNR needs more than {k} place cells, got {A.shape[1]}")
    s = -np.sort(-A, axis=1)
    win = s[:, :k].mean(axis=1)
    noise = s[:, k:].mean(axis=1)
    ratio = np.where(noise > 0, win / np.maximum(noise, 1e-300), np.inf)
    return float(np.mean(ratio[np.isfinite(ratio)])) if np.isfinite(ratio).any() else float("inf")
