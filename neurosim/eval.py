"""Evaluation metrics on similarity / activity matrices and trajectories.

Conventions: ``S[i, j]`` is the similarity of query i to database entry j
(higher = more similar); ``G[i, j]`` is True where i and j are the same place.
All functions are vectorised numpy, but for the SAD kernel of the image
baselines (numba).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from .errors import NeurosimError
from .kernels import l1_sum4_f32, l1_sum_f32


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


# Issue 19: 3WD and MAP rank the *learned* places against each other, so a model
# that learns few places is never far from "the nearest learned place" and scores
# well (one place: 3WD = MAP = 1 exactly). The two measures below do not depend on
# the learned places alone: how many were learned, and how many query positions
# are answered by a place learned near them.

#: default radius of :func:`coverage` (m): 2 · d_learn = 1.86 m of
#: ../shared/papers/002_6d8cf0c345f63bc2.txt sect. V-A / VI-A — learning panoramas
#: are d_learn = 0.93 m apart and a place is learned at most every other one ("an
#: intermediate panorama has to be used to test the recognition": 34 places at
#: most), so 1.86 m is the finest spacing of places the protocol allows. A
#: winner within it is the nearest place or a neighbour of it; a model whose
#: places are sparser than that cannot cover every position, however well it
#: ranks the few it has.
COVERAGE_RADIUS = 1.86


def places_learned(recruited) -> int:
    """The number of places a model learned: the steps at which a place was
    recruited, from the per-step flags ``recruited`` (a sequence of 0/1 or
    booleans, one per learning step, e.g. ``places.out["recruited"][0]``). A
    2-D array counts one row per place (the positions where they were learned)."""
    r = np.asarray(recruited)
    if r.ndim == 2:
        return int(r.shape[0])
    if r.ndim > 2:
        raise NeurosimError(f"places_learned: expected per-step flags (n,) or place positions (n, d), got {r.shape}")
    return int(np.count_nonzero(r))


def _positions(x, what: str) -> np.ndarray:
    a = np.asarray(x, float)
    if a.ndim == 1:
        a = a[:, None]                       # positions along a line (route metres, frame numbers)
    if a.ndim != 2:
        raise NeurosimError(f"{what}: expected positions (n,) or (n, d), got shape {a.shape}")
    return a[:, :2]


def winner_positions(A, place_positions, min_activity: float = 0.0) -> np.ndarray:
    """The position of the place that wins each query: row q is
    ``place_positions[argmax_k A[q, k]]``, the position where that place was
    **recruited** (not the centroid of the positions where it won during
    learning: the centroid is made by the model's own answers, so a model that
    confuses places drags them towards where it confuses them — the single place
    of a one-place model would sit mid-route and "cover" the middle — and it can
    fall where no image was ever learned; the recruitment position is fixed by
    the learning protocol alone and is the position 3WD and MAP use, "the
    position where they were originally learned", sect. VII-B).

    No place wins — the row is NaN — when the highest activity is ≤
    ``min_activity`` (default 0: a silent layer), not finite, or reached by
    more than one place (a tie: the competition picks none; e.g. all places
    saturated at the same level). ``A`` (n_query, n_places); ``place_positions``
    (n_places,) or (n_places, d). Returns (n_query, min(d, 2)) float."""
    A = np.asarray(A, float)
    P = _positions(place_positions, "winner_positions")
    if A.ndim != 2 or A.shape[1] != P.shape[0]:
        raise NeurosimError(f"winner_positions: activities {A.shape} for {P.shape[0]} learned places")
    out = np.full((A.shape[0], P.shape[1]), np.nan)
    if A.shape[1] == 0 or A.shape[0] == 0:
        return out
    Af = np.where(np.isfinite(A), A, -np.inf)
    top = Af.max(axis=1)
    best = np.argmax(Af, axis=1)
    single = (Af == top[:, None]).sum(axis=1) == 1
    wins = np.isfinite(top) & (top > min_activity) & single
    out[wins] = P[best[wins]]
    return out


def coverage(winner_positions, query_positions, radius: float = COVERAGE_RADIUS) -> float:
    """The fraction of the queries (the steps at which the model answers) whose
    winning place was learned within ``radius`` of the query's true position:
    mean over q of [‖w_q − x_q‖ ≤ radius], with ``winner_positions`` w (n, d) as
    :func:`winner_positions` gives them (the recruitment position of the
    winner) and x the ``query_positions`` (n, d); a query where no place wins
    (a NaN row) counts as not covered. In [0, 1], higher is better; 0 for no
    queries. Unlike 3WD and MAP it cannot be won by learning few places: a
    model with one place covers at most the queries within ``radius`` of it.
    ``radius``: :data:`COVERAGE_RADIUS` (1.86 m, 2 · d_learn of the context
    paper) by default, in the units of the positions (frames on Nordland)."""
    W = _positions(winner_positions, "coverage")
    X = _positions(query_positions, "coverage")
    if W.shape != X.shape:
        raise NeurosimError(f"coverage: winner positions {W.shape} and query positions {X.shape} differ")
    if not radius >= 0:
        raise NeurosimError(f"coverage: radius must be ≥ 0, got {radius}")
    if W.shape[0] == 0:
        return 0.0
    d = np.sqrt(((W - X) ** 2).sum(axis=1))          # NaN where no place won: NaN ≤ r is False
    return float(np.mean(np.where(np.isnan(d), False, d <= radius)))


# ------------------------------------------------------------------ baselines
# The two image baselines every place-recognition result is printed beside
# (issue 19): a single patch-normalised image compared by the sum of absolute
# differences (SAD), and a SeqSLAM-style sequence match that sums those
# differences along the diagonal of the difference matrix. One protocol for
# models and baselines alike (:func:`place_recognition`): the database and the
# queries are frames of two traverses indexed in frame units (Nordland: frame k
# of summer is the place of frame k of winter), a match is true within
# ± ``tolerance`` frames, and dark frames (mean intensity ≤ 25 of 255) are
# skipped in both: a dark query is not scored and a dark database frame is no
# candidate.

#: mean intensity (of 255) at or below which a frame is dark (tunnels, night, the
#: blank first frames of Nordland): skipped as query and as database entry
DARK_MEAN = 25.0
#: side of the square patches of the SeqSLAM patch normalisation (px)
PATCH = 8
#: frames of the SeqSLAM-style sequence
SEQUENCE_LENGTH = 10
#: ± frames within which a match is the same place
TOLERANCE = 2


def dark_frames(images, threshold: float = DARK_MEAN, scale: float = 255.0) -> np.ndarray:
    """Boolean mask (n,) of the frames whose mean intensity × ``scale`` is ≤
    ``threshold``; ``images`` (n, h, w) with values in [0, 1] by default
    (``scale`` = 255; pass ``scale=1`` for 8-bit values)."""
    a = np.asarray(images, np.float64)
    if a.ndim < 2:
        raise NeurosimError(f"dark_frames: expected (n, h, w) images, got shape {a.shape}")
    return a.reshape(a.shape[0], -1).mean(axis=1) * scale <= threshold


def patch_normalise(images, patch: int = PATCH) -> np.ndarray:
    """SeqSLAM's patch normalisation (Milford & Wyeth, ICRA 2012; OpenSeqSLAM's
    ``patchNormalize``): every non-overlapping ``patch`` × ``patch`` block of each
    image minus its mean, over its standard deviation (a flat block becomes 0).
    ``images`` (n, h, w) with h and w multiples of ``patch``; float32 out."""
    a = np.asarray(images, np.float64)
    if a.ndim == 2:
        a = a[None]
    n, h, w = a.shape
    if patch < 1 or h % patch or w % patch:
        raise NeurosimError(f"patch_normalise: images of {h}×{w} px are not a whole number of "
                            f"{patch}×{patch} patches")
    b = a.reshape(n, h // patch, patch, w // patch, patch)
    mean = b.mean(axis=(2, 4), keepdims=True)
    std = b.std(axis=(2, 4), keepdims=True)
    z = np.where(std > 0, (b - mean) / np.where(std > 0, std, 1.0), 0.0)
    return z.reshape(n, h, w).astype(np.float32)


@njit(nogil=True, cache=True)
def _sad_kernel(Q, B, out):
    """out[i, j] = Σ_p |Q[i, p] − B[j, p]| / P over float32 rows (the order of the
    sum fixed by :func:`~neurosim.kernels.l1_sum_f32`; ``l1_sum4_f32`` gives the
    same bits for four rows at once)."""
    inv = np.float32(1.0 / Q.shape[1])
    m = B.shape[0]
    m4 = m - m % 4
    for i in range(Q.shape[0]):
        q = Q[i]
        for j in range(0, m4, 4):               # four database rows per load of the query
            s0, s1, s2, s3 = l1_sum4_f32(q, B[j], B[j + 1], B[j + 2], B[j + 3])
            out[i, j] = s0 * inv
            out[i, j + 1] = s1 * inv
            out[i, j + 2] = s2 * inv
            out[i, j + 3] = s3 * inv
        for j in range(m4, m):
            out[i, j] = l1_sum_f32(q, B[j]) * inv


def sad_matrix(queries, database) -> np.ndarray:
    """D[i, j] = mean_p |q_i(p) − d_j(p)| between two sets of images (any shape
    per image, flattened), float64 (n_query, n_db). Lower = more similar."""
    Q = np.ascontiguousarray(np.asarray(queries, np.float32).reshape(len(queries), -1))
    B = np.ascontiguousarray(np.asarray(database, np.float32).reshape(len(database), -1))
    if Q.shape[1] != B.shape[1]:
        raise NeurosimError(f"sad_matrix: query images of {Q.shape[1]} values, database images of {B.shape[1]}")
    out = np.zeros((Q.shape[0], B.shape[0]), np.float32)
    if Q.size and B.size:
        _sad_kernel(Q, B, out)
    return out.astype(np.float64)


def sequence_offsets(length: int = SEQUENCE_LENGTH, window: str = "centred") -> np.ndarray:
    """Frame offsets k of an L-frame sequence about the compared pair:
    ``centred`` −⌊(L−1)/2⌋ … ⌈(L−1)/2⌉ (SeqSLAM: −4 … 5 for L = 10), ``trailing``
    −(L−1) … 0 (the current frame and the L − 1 before it: what an online system
    has seen when it decides)."""
    if length < 1:
        raise NeurosimError(f"sequence length must be ≥ 1, got {length}")
    if window == "centred":
        return np.arange(length) - (length - 1) // 2
    if window == "trailing":
        return np.arange(length) - (length - 1)
    raise NeurosimError(f"sequence window must be 'centred' or 'trailing', got {window!r}")


def sequence_difference(D, length: int = SEQUENCE_LENGTH, query_valid=None, db_valid=None,
                        window: str = "centred") -> np.ndarray:
    """SeqSLAM-style sequence difference: the differences summed along the
    diagonal over L frames about (i, j),

        D_seq[i, j] = L / |K_ij| · Σ_{k ∈ K_ij} D[i + k, j + k],
        K_ij = {k ∈ offsets(L) : 0 ≤ i + k < n_q, 0 ≤ j + k < n_db,
                query i + k and database j + k valid}

    i.e. the sum over the L-frame sequence at velocity 1 (the two traverses are
    frame-synchronised: Milford & Wyeth, SeqSLAM, ICRA 2012, with the velocity
    search fixed at 1 and no local contrast enhancement), pairs that hold a
    skipped (dark) frame or fall outside the traverses left out and the sum
    scaled back to L terms. ``window`` (:func:`sequence_offsets`): ``centred``
    as SeqSLAM (uses ⌈(L−1)/2⌉ frames after the query), or ``trailing`` (causal).
    inf where K_ij is empty."""
    D = np.asarray(D, np.float64)
    nq, nd = D.shape
    vq = np.ones(nq, bool) if query_valid is None else np.asarray(query_valid, bool)
    vd = np.ones(nd, bool) if db_valid is None else np.asarray(db_valid, bool)
    ok = vq[:, None] & vd[None, :] & np.isfinite(D)
    Dv = np.where(ok, D, 0.0)
    total = np.zeros_like(Dv)
    count = np.zeros(D.shape, np.int64)
    for k in sequence_offsets(length, window):      # one shifted copy per offset: vectorised
        k = int(k)
        if abs(k) >= min(nq, nd):
            continue
        if k >= 0:
            total[:nq - k, :nd - k] += Dv[k:, k:]
            count[:nq - k, :nd - k] += ok[k:, k:]
        else:
            total[-k:, -k:] += Dv[:nq + k, :nd + k]
            count[-k:, -k:] += ok[:nq + k, :nd + k]
    return np.where(count > 0, total * length / np.maximum(count, 1), np.inf)


def place_recognition(S, query_frames, db_frames, tolerance: int = TOLERANCE, query_valid=None,
                      db_valid=None, lower_is_better: bool = False) -> dict:
    """Precision–recall, AUC, max F1 and recall@1 of a similarity (or, with
    ``lower_is_better``, difference) matrix ``S`` (n_query, n_db) under the
    common protocol: G[i, j] = |query_frames[i] − db_frames[j]| ≤ tolerance
    (frame units); queries with ``query_valid`` False are not scored, database
    entries with ``db_valid`` False are no candidates. Each scored query keeps
    its best candidate (:func:`precision_recall_best_match`); recall counts the
    scored queries that have a true candidate."""
    S = np.asarray(S, np.float64)
    qf = np.asarray(query_frames, np.int64).reshape(-1)
    df = np.asarray(db_frames, np.int64).reshape(-1)
    if S.shape != (qf.size, df.size):
        raise NeurosimError(f"place_recognition: matrix {S.shape} for {qf.size} queries and {df.size} "
                            f"database frames")
    vq = np.ones(qf.size, bool) if query_valid is None else np.asarray(query_valid, bool).reshape(-1)
    vd = np.ones(df.size, bool) if db_valid is None else np.asarray(db_valid, bool).reshape(-1)
    sim = -S if lower_is_better else S.copy()
    sim = np.where(np.isfinite(sim), sim, -np.inf)
    sim = sim[vq][:, vd]
    G = np.abs(qf[vq][:, None] - df[vd][None, :]) <= tolerance
    res = {"queries": int(vq.sum()), "database": int(vd.sum()),
           "queries_with_match": int(G.any(axis=1).sum()) if G.size else 0}
    if sim.size == 0:
        return {**res, "recall_at_1": 0.0, "auc": 0.0, "max_f1": 0.0, "recall_at_100p": 0.0,
                "precision": np.zeros(0), "recall": np.zeros(0)}
    p, r, _ = precision_recall_best_match(sim, G)
    return {**res, "recall_at_1": recall_at_k(sim, G, 1), "auc": auc(p, r), "max_f1": max_f1(p, r),
            "recall_at_100p": recall_at_precision(p, r, 1.0), "precision": p, "recall": r}


def image_baselines(query_images, db_images, query_frames=None, db_frames=None, tolerance: int = TOLERANCE,
                    length: int = SEQUENCE_LENGTH, patch: int = PATCH, dark: float = DARK_MEAN,
                    db_keep=None) -> dict:
    """The baselines on the same frames as a model: ``"SAD"`` — each query's
    patch-normalised image (:func:`patch_normalise`) against every database
    image by :func:`sad_matrix`; ``"SeqSLAM-L"`` — the same differences summed
    over centred L-frame sequences (:func:`sequence_difference`, as SeqSLAM);
    ``"SeqSLAM-L trailing"`` — over the L frames up to the query (causal, as an
    online model decides). Frames default to 0…n−1; dark frames
    (:func:`dark_frames`, mean ≤ ``dark`` of 255 on [0, 1] images) are skipped
    in both sets. ``db_keep`` (indices into the database): only these are
    candidates, the sequences still run over every database frame (a model
    that stores a place every N frames, having seen the frames between).
    Returns {name: :func:`place_recognition` dict} and ``"dark"``: the counts of
    skipped frames."""
    qi = np.asarray(query_images, np.float32)
    di = np.asarray(db_images, np.float32)
    qf = np.arange(len(qi)) if query_frames is None else np.asarray(query_frames)
    df = np.arange(len(di)) if db_frames is None else np.asarray(db_frames)
    vq = ~dark_frames(qi, dark)
    vd = ~dark_frames(di, dark)
    keep = np.arange(len(di)) if db_keep is None else np.asarray(db_keep, np.int64)
    D = sad_matrix(patch_normalise(qi, patch), patch_normalise(di, patch))
    out = {"SAD": place_recognition(D[:, keep], qf, df[keep], tolerance, vq, vd[keep], lower_is_better=True)}
    for window, name in (("centred", f"SeqSLAM-{length}"), ("trailing", f"SeqSLAM-{length} trailing")):
        Dseq = sequence_difference(D, length, vq, vd, window)
        out[name] = place_recognition(Dseq[:, keep], qf, df[keep], tolerance, vq, vd[keep], lower_is_better=True)
    out["dark"] = {"queries": int((~vq).sum()), "database": int((~vd[keep]).sum())}
    return out


def summary_row(res: dict) -> dict:
    """The scalar part of a :func:`place_recognition` dict (for JSON and printing)."""
    return {k: v for k, v in res.items() if k not in ("precision", "recall")}


def format_comparison(rows: dict, title: str = "") -> str:
    """A table of recall@1, AUC and max F1 of named :func:`place_recognition`
    results, one per line (model and baselines side by side)."""
    w = max([len(n) for n in rows] + [6])
    lines = [title] if title else []
    lines.append(f"  {'method':{w}s}  recall@1    AUC  max F1  queries")
    for name, r in rows.items():
        lines.append(f"  {name:{w}s}  {r['recall_at_1']:8.3f} {r['auc']:6.3f} {r['max_f1']:7.3f}  {r['queries']:7d}")
    return "\n".join(lines)
