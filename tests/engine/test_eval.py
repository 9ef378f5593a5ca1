"""Metrics on hand-computed cases."""
import numpy as np
import pytest

from neurosim import eval as ev


def test_best_match_pr_hand_case():
    S = np.array([[0.9, 0.1, 0.0],     # best 0, correct
                  [0.2, 0.3, 0.8],     # best 2, wrong (truth 1)
                  [0.0, 0.1, 0.6]])    # best 2, correct
    G = np.eye(3, dtype=bool)
    p, r, t = ev.precision_recall_best_match(S, G)
    assert list(t) == [0.9, 0.8, 0.6]
    np.testing.assert_allclose(p, [1.0, 0.5, 2 / 3])
    np.testing.assert_allclose(r, [1 / 3, 1 / 3, 2 / 3])
    assert ev.auc(p, r) == pytest.approx(1 / 3 * 1.0 + 0 + 1 / 3 * 2 / 3)
    assert ev.max_f1(p, r) == pytest.approx(2 / 3)
    assert ev.recall_at_precision(p, r, 1.0) == pytest.approx(1 / 3)
    assert ev.recall_at_k(S, G, 1) == pytest.approx(2 / 3)
    assert ev.recall_at_k(S, G, 2) == pytest.approx(1.0)


def test_all_pairs_and_confusion():
    S = np.array([[0.9, 0.2], [0.4, 0.7]])
    G = np.array([[True, False], [False, True]])
    p, r, _ = ev.precision_recall_all_pairs(S, G)
    np.testing.assert_allclose(p, [1, 1, 2 / 3, 0.5])
    np.testing.assert_allclose(r, [0.5, 1, 1, 1])
    c = ev.confusion_at(S, G, 0.5)
    assert (c["tp"], c["fp"], c["fn"], c["tn"]) == (2, 0, 0, 2) and c["f1"] == 1.0


def test_ground_truths():
    G = ev.frame_ground_truth(4, 4, tolerance=1)
    assert G[0, 1] and not G[0, 2]
    pos = np.array([[0, 0], [1, 0], [5, 0], [0.5, 0]])
    M = ev.metric_ground_truth(pos, pos, radius=1.0, min_separation=2)
    assert M[0, 3] and not M[0, 1] and not M[0, 2]


def test_trajectory_error_is_rotation_invariant():
    t = np.linspace(0, 2 * np.pi, 50)
    ref = np.c_[np.cos(t), np.sin(t)] * 10
    a = 0.7
    R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    est = ref @ R.T + [3, -2]
    assert ev.trajectory_error(est, ref)["rmse"] < 1e-9
    assert ev.trajectory_error(est, ref, align=False)["rmse"] > 1


def test_three_winners_distance_hand_case():
    places = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0], [4, 0]])
    q = np.array([[2.0, 0]])
    perfect = np.array([[0.1, 0.5, 1.0, 0.5, 0.1]])  # winners: 2, 1, 3 → distances 0, 1, 1
    assert ev.three_winners_distance(perfect, q, places) == pytest.approx(1.0)
    wrong = np.array([[1.0, 0.9, 0.0, 0.1, 0.8]])    # winners: 0, 1, 4 → 2, 1, 2 → 5/3 over 2/3
    assert ev.three_winners_distance(wrong, q, places) == pytest.approx(2.5)
    assert ev.three_winners_distance(wrong, q, places, normalise="spacing") == pytest.approx(5 / 3)


def test_map_hand_case():
    places = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0]])
    q = np.array([[0.0, 0]])
    # relevant (2 nearest): cells 0 and 1; ranking 0, 2, 1, 3 → precisions 1 and 2/3
    A = np.array([[0.9, 0.5, 0.7, 0.1]])
    assert ev.mean_average_precision(A, q, places, n_relevant=2) == pytest.approx((1 + 2 / 3) / 2)
    assert ev.mean_average_precision(A, q, places, radius=0.5) == pytest.approx(1.0)


def test_wnr_hand_case():
    A = np.array([[1.0, 0.8, 0.6, 0.2, 0.2], [0.5, 0.5, 0.5, 0.5, 0.5]])
    assert ev.winners_to_noise_ratio(A) == pytest.approx((0.8 / 0.2 + 1.0) / 2)


# --- context paper (002_6d8cf0c345f63bc2.txt sect. VII-B): more hand cases

def test_three_winners_distance_two_queries_ratio_of_means():
    places = np.array([[0.0, 0], [1, 0], [2, 0], [3, 0]])
    q = np.array([[0.0, 0], [3.0, 0]])
    A = np.array([[1.0, 0.9, 0.8, 0.0],      # winners 0, 1, 2 → 0, 1, 2 (the nearest: ideal)
                  [0.9, 0.8, 0.0, 1.0]])     # winners 3, 0, 1 → 0, 3, 2 (ideal 0, 1, 2)
    # mean got = (3 + 5) / 6, mean ideal = (3 + 3) / 6 → 8 / 6
    assert ev.three_winners_distance(A, q, places) == pytest.approx(8 / 6)
    # literal normaliser: the mean nearest-neighbour spacing of the learned places (1 m)
    assert ev.three_winners_distance(A, q, places, normalise="spacing") == pytest.approx(8 / 6)
    assert ev.three_winners_distance(A[:1], q[:1], places) == pytest.approx(1.0)   # 1 is the best


def test_map_two_queries_and_wnr_edge_cases():
    places = np.array([[0.0, 0], [1, 0], [5, 0], [6, 0]])
    q = np.array([[0.0, 0], [6.0, 0]])
    A = np.array([[0.1, 0.9, 0.5, 0.8],      # relevant 0, 1: ranks 4 and 1 → (1 + 2/4) / 2 = 0.75
                  [0.1, 0.2, 0.7, 0.9]])     # relevant 3, 2: ranks 1, 2 → 1
    assert ev.mean_average_precision(A, q, places, n_relevant=2) == pytest.approx((0.75 + 1.0) / 2)
    # WNR: winners 3 levels vs the mean of the others; a query with silent noise is left out
    W = np.array([[0.9, 0.6, 0.3, 0.2, 0.1], [1.0, 1.0, 1.0, 0.0, 0.0]])
    assert ev.winners_to_noise_ratio(W) == pytest.approx(0.6 / 0.15)
    with pytest.raises(Exception):
        ev.winners_to_noise_ratio(W[:, :3])
