"""The place-recognition baselines of neurosim.eval (issue 19) on hand-computed
cases: patch normalisation, the SAD matrix, the SeqSLAM-style sequence sum, the
dark-frame rule and the common protocol (±tolerance, skipped frames)."""
import numpy as np
import pytest

from neurosim import eval as ev

# A 4 × 4 difference matrix D[query i, database j]; the true match of query i is
# database i (tolerance 0).
#
#   SAD (best = smallest per row):
#     row 0: 0.2 0.5 0.9 0.4  → j = 0 ✓ (0.2)
#     row 1: 0.3 0.35 0.6 0.7 → j = 0 ✗ (0.3)
#     row 2: 0.8 0.6 0.4 0.3  → j = 3 ✗ (0.3)
#     row 3: 0.5 0.9 0.6 0.2  → j = 3 ✓ (0.2)
#   recall@1 = 2/4. Curve: the best matches sorted by score −D (ties in row order):
#   rows 0 (−0.2 ✓), 3 (−0.2 ✓), 1 (−0.3 ✗), 2 (−0.3 ✗): precision 1, 1, 2/3, 1/2;
#   recall 1/4, 1/2, 1/2, 1/2; AUC = 1/4·1 + 1/4·1 = 0.5.
#
#   Trailing sequence of L = 2 (D_seq = 2/|K| Σ_{k∈K} D[i−k, j−k], K = {0, 1} ∩ inside):
#     row 0: 2·D[0, j]                  = 0.4 1.0 1.8 0.8        → j = 0 ✓
#     row 1: 2·0.3 | 0.35+0.2 | 0.6+0.5 | 0.7+0.9 = 0.6 0.55 1.1 1.6 → j = 1 ✓ (the edge
#            j = 0 has one term only, scaled ×2: 0.6 > 0.55)
#     row 2: 1.6 | 0.6+0.3 | 0.4+0.35 | 0.3+0.6 = 1.6 0.9 0.75 0.9 → j = 2 ✓
#     row 3: 1.0 | 0.9+0.8 | 0.6+0.6 | 0.2+0.4 = 1.0 1.7 1.2 0.6   → j = 3 ✓
#   recall@1 = 1.
#
#   Centred sequence of L = 3 (offsets −1, 0, 1): D_seq[1, 1] = 0.2 + 0.35 + 0.4 = 0.95;
#   D_seq[0, 0] = 3/2 (0.2 + 0.35) = 0.825; D_seq[3, 3] = 3/2 (0.4 + 0.2) = 0.9;
#   D_seq[0, 3] = 3 · 0.4 = 1.2 (the other two pairs fall outside).
#
#   Dark frames: query 2 and database 3 skipped, trailing L = 2:
#     row 0: 0.4 1.0 1.8 (j = 3 no candidate) → 0 ✓;  row 1: 0.6 0.55 1.1 → 1 ✓
#     row 2: not scored, and its pairs leave the sums of row 3:
#     row 3: 2·0.5 = 1.0 | 2·0.9 = 1.8 (D[2,0] left out) | 2·0.6 = 1.2 (D[2,1] left out) → j = 0,
#            but its true match (database 3) is dark: a query without a match.
#   Scored 3 queries, 2 with a match, both right: recall@1 = 1. Curve: rows 0 (−0.4 ✓),
#   1 (−0.55 ✓), 3 (−1.0, no match: FP): precision 1, 1, 2/3; recall 1/2, 1, 1; AUC 1.
D = np.array([[0.2, 0.5, 0.9, 0.4],
              [0.3, 0.35, 0.6, 0.7],
              [0.8, 0.6, 0.4, 0.3],
              [0.5, 0.9, 0.6, 0.2]])
F = np.arange(4)


def test_single_image_protocol_hand_case():
    r = ev.place_recognition(D, F, F, tolerance=0, lower_is_better=True)
    assert r["recall_at_1"] == pytest.approx(0.5)
    np.testing.assert_allclose(r["precision"], [1, 1, 2 / 3, 1 / 2])
    np.testing.assert_allclose(r["recall"], [1 / 4, 1 / 2, 1 / 2, 1 / 2])
    assert r["auc"] == pytest.approx(0.5)
    assert r["queries"] == 4 and r["queries_with_match"] == 4
    # tolerance 1: row 1's j = 0 and row 2's j = 3 become true matches
    assert ev.place_recognition(D, F, F, tolerance=1, lower_is_better=True)["recall_at_1"] == 1.0


def test_trailing_sequence_hand_case():
    S = ev.sequence_difference(D, 2, window="trailing")
    np.testing.assert_allclose(S, [[0.4, 1.0, 1.8, 0.8],
                                   [0.6, 0.55, 1.1, 1.6],
                                   [1.6, 0.9, 0.75, 0.9],
                                   [1.0, 1.7, 1.2, 0.6]])
    assert ev.place_recognition(S, F, F, 0, lower_is_better=True)["recall_at_1"] == 1.0


def test_centred_sequence_hand_case():
    S = ev.sequence_difference(D, 3, window="centred")
    assert S[1, 1] == pytest.approx(0.95) and S[0, 0] == pytest.approx(0.825)
    assert S[3, 3] == pytest.approx(0.9) and S[0, 3] == pytest.approx(1.2)
    np.testing.assert_array_equal(ev.sequence_offsets(10, "centred"), np.arange(-4, 6))
    np.testing.assert_array_equal(ev.sequence_offsets(10, "trailing"), np.arange(-9, 1))


def test_dark_frames_are_skipped_in_queries_database_and_sums():
    vq = np.array([True, True, False, True])
    vd = np.array([True, True, True, False])
    S = ev.sequence_difference(D, 2, vq, vd, window="trailing")
    np.testing.assert_allclose(S[0, :3], [0.4, 1.0, 1.8])
    np.testing.assert_allclose(S[1, :3], [0.6, 0.55, 1.1])
    np.testing.assert_allclose(S[3, :3], [1.0, 1.8, 1.2])
    r = ev.place_recognition(S, F, F, 0, vq, vd, lower_is_better=True)
    assert (r["queries"], r["database"], r["queries_with_match"]) == (3, 3, 2)
    assert r["recall_at_1"] == 1.0
    np.testing.assert_allclose(r["precision"], [1, 1, 2 / 3])
    np.testing.assert_allclose(r["recall"], [1 / 2, 1, 1])
    assert r["auc"] == pytest.approx(1.0)


def test_patch_normalise_sad_and_dark_rule():
    # one 2 × 4 image, patches of 2: the left patch [[0, 2], [2, 0]] has mean 1 and std 1 → ±1;
    # the right one is flat → 0
    img = np.array([[[0.0, 2.0, 5.0, 5.0], [2.0, 0.0, 5.0, 5.0]]])
    np.testing.assert_allclose(ev.patch_normalise(img, 2)[0], [[-1, 1, 0, 0], [1, -1, 0, 0]])
    with pytest.raises(ev.NeurosimError, match="2×4 px are not a whole number of 3×3 patches"):
        ev.patch_normalise(img, 3)
    # SAD = mean |q − d|: query [0, 1, 2] against five database rows (four through the
    # 4-wide kernel, the fifth through the tail)
    q = np.array([[0.0, 1.0, 2.0]])
    db = np.array([[0, 1, 2], [1, 1, 1], [2, 2, 2], [0, 0, 0], [3, 1, 2]], float)
    np.testing.assert_allclose(ev.sad_matrix(q, db), [[0, 2 / 3, 1, 1, 1]], rtol=1e-6)
    # dark: mean ≤ 25 of 255 (on 0–255 values with scale 1)
    imgs = np.stack([np.full((2, 2), v) for v in (10.0, 25.0, 26.0)])
    assert ev.dark_frames(imgs, scale=1.0).tolist() == [True, True, False]
    # [0, 1] images (io.nordland's): a mean of 24.9/255 is dark, 25.1/255 is not
    assert ev.dark_frames(np.stack([np.full((2, 2), v / 255) for v in (24.9, 25.1)])).tolist() == [True, False]


def test_image_baselines_find_repeated_frames_and_skip_dark_ones():
    """Queries are the database frames with noise: both baselines find every one;
    a black query and a black database frame are skipped."""
    rng = np.random.default_rng(0)
    db = rng.uniform(0.2, 0.9, (12, 16, 16)).astype(np.float32)
    q = np.clip(db + rng.normal(0, 0.02, db.shape), 0, 1).astype(np.float32)
    q[4] = 0.0                                            # a tunnel in the query traverse
    db[7] = 0.05                                          # and one in the database
    res = ev.image_baselines(q, db, tolerance=0)
    assert res["dark"] == {"queries": 1, "database": 1}
    for name in ("SAD", "SeqSLAM-10", "SeqSLAM-10 trailing"):
        r = res[name]
        assert (r["queries"], r["database"], r["queries_with_match"]) == (11, 11, 10)
        assert r["recall_at_1"] == 1.0
    # only some database frames as candidates (a place every 3 frames): queries 0, 3, 6, 9
    # have theirs, and find it; the sequences still run over all twelve frames
    res = ev.image_baselines(q, db, tolerance=0, db_keep=np.arange(0, 12, 3))
    for name in ("SAD", "SeqSLAM-10"):
        r = res[name]
        assert (r["database"], r["queries_with_match"], r["recall_at_1"]) == (4, 4, 1.0)
