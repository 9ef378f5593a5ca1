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
