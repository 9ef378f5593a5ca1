"""Places learned and coverage (issue 19, item 5) on hand-computed cases, and the
issue's point: 3WD and MAP (002_6d8cf0c345f63bc2.txt sect. VII-B) can be won by
learning few places, coverage cannot."""
import numpy as np
import pytest

from neurosim import eval as ev
from neurosim.errors import NeurosimError


def _line(x):
    """Positions along the x axis as (n, 2)."""
    x = np.asarray(x, float)
    return np.c_[x, np.zeros_like(x)]


# ------------------------------------------------------------ places learned
def test_places_learned_counts_recruitments_or_rows():
    assert ev.places_learned([0, 1, 0, 0, 1, 1, 0]) == 3
    assert ev.places_learned(np.array([False, True, True])) == 2
    assert ev.places_learned([]) == 0
    assert ev.places_learned(_line([0.0, 1.86, 3.72])) == 3        # one row per learned place
    with pytest.raises(NeurosimError):
        ev.places_learned(np.zeros((2, 2, 2)))


# ------------------------------------------------------------ winner positions
def test_winner_position_is_where_the_winner_was_recruited():
    P = _line([0.0, 5.0, 10.0])
    A = np.array([[0.9, 0.1, 0.0],        # place 0 wins → x = 0
                  [0.2, 0.3, 0.8],        # place 2 → x = 10
                  [0.0, 0.0, 0.0],        # silent: no winner
                  [0.4, 0.4, 0.1],        # tie at the top: no winner
                  [np.nan, 0.2, 0.1]])    # a non-finite activity is no candidate → place 1
    W = ev.winner_positions(A, P)
    np.testing.assert_array_equal(W[[0, 1, 4]], [[0.0, 0.0], [10.0, 0.0], [5.0, 0.0]])
    assert np.isnan(W[2]).all() and np.isnan(W[3]).all()
    # a top activity at or below min_activity is no winner
    assert np.isnan(ev.winner_positions(A, P, min_activity=0.85)[1]).all()
    # positions along a line may be 1-D
    np.testing.assert_array_equal(ev.winner_positions(A[:2], [0.0, 5.0, 10.0])[:, 0], [0.0, 10.0])
    with pytest.raises(NeurosimError):
        ev.winner_positions(A, P[:2])


# ------------------------------------------------------------ coverage
def test_coverage_all_covered():
    q = _line([0.0, 1.0, 2.0])
    W = _line([0.5, 1.0, 3.86])           # 0.5, 0, 1.86 m away: the radius itself is covered
    assert ev.coverage(W, q, radius=1.86) == 1.0


def test_coverage_none_covered():
    q = _line([0.0, 10.0])
    W = _line([5.0, 0.0])
    assert ev.coverage(W, q, radius=1.86) == 0.0
    assert ev.coverage(W, q, radius=5.0) == 0.5                     # the radius is a parameter
    assert ev.coverage(W, q, radius=10.0) == 1.0


def test_coverage_a_place_learned_far_away():
    # three places at 0, 2 and 20 m; the query at 2 m is won by the place learned at 20 m
    P = _line([0.0, 2.0, 20.0])
    q = _line([0.0, 2.0, 20.0, 1.0])
    A = np.array([[1.0, 0.5, 0.0], [0.1, 0.3, 0.9], [0.0, 0.1, 1.0], [0.2, 0.9, 0.1]])
    W = ev.winner_positions(A, P)
    # covered: 0 (0 m), 2 (0 m), 3 (1 m); not: 1 (18 m)
    assert ev.coverage(W, q, radius=1.86) == pytest.approx(3 / 4)


def test_coverage_query_without_a_winner_is_not_covered():
    P = _line([0.0, 4.0])
    q = _line([0.0, 4.0, 4.0])
    A = np.array([[1.0, 0.0], [0.0, 0.0], [0.7, 0.7]])   # a winner, a silent layer, a tie
    W = ev.winner_positions(A, P)
    assert ev.coverage(W, q, radius=1.86) == pytest.approx(1 / 3)
    assert ev.coverage(np.full((2, 2), np.nan), _line([0.0, 1.0])) == 0.0
    assert ev.coverage(np.zeros((0, 2)), np.zeros((0, 2))) == 0.0


def test_coverage_2d_distance_default_radius_and_errors():
    # 2-D positions: (1.2, 1.2) is 1.697 m from the origin (covered at 1.86), (1.4, 1.4) 1.98 m (not)
    W = np.array([[1.2, 1.2], [1.4, 1.4]])
    assert ev.coverage(W, np.zeros((2, 2))) == 0.5
    # default radius: 2 · d_learn of the context paper (0.93 m; a place at most every other panorama)
    assert ev.COVERAGE_RADIUS == pytest.approx(2 * 0.93)
    with pytest.raises(NeurosimError, match="differ"):
        ev.coverage(np.zeros((2, 2)), np.zeros((3, 2)))
    with pytest.raises(NeurosimError, match="radius"):
        ev.coverage(np.zeros((2, 2)), np.zeros((2, 2)), radius=-1.0)


# ------------------------------------------------------------ the point
#: the protocol of the paper's route (sect. V-A): learning panoramas every 0.93 m, a place at most
#: every other one (every 1.86 m), exploration queries every 0.71 m offset by 0.35 m, 63.1 m long
ROUTE = 63.1
QUERIES = _line(0.35 + 0.71 * np.arange(88))                    # 0.35 … 62.12 m


def _recogniser(places, queries, width=2.0):
    """Place-cell activities falling with the distance to where each place was learned."""
    d = np.abs(queries[:, :1] - places[None, :, 0])
    return np.exp(-d / width)


def test_a_model_of_one_place_scores_best_on_3wd_and_map_and_low_on_coverage():
    one = _line([ROUTE / 2])                                      # one place, mid-route
    A1 = np.ones((len(QUERIES), 1))                               # it answers every query
    assert ev.places_learned(one) == 1
    assert ev.three_winners_distance(A1, QUERIES, one) == 1.0     # "the best result"
    assert ev.mean_average_precision(A1, QUERIES, one) == 1.0     # "a perfect precision"
    cov1 = ev.coverage(ev.winner_positions(A1, one), QUERIES)
    # covered: the queries within 1.86 m of 31.55 m, k = 42 … 46 (30.17 … 33.01 m; k = 41 and 47
    # are 2.09 and 2.17 m away), 5 of 88
    assert cov1 == pytest.approx(5 / 88) and cov1 < 0.1

    # 34 places every 1.86 m with a recogniser that errs: at one query in three its runner-up
    # is a place learned 4 places (7.44 m) away — worse on 3WD and MAP, yet its winner is
    # always the nearest place, and it covers every query
    dense = _line(np.arange(34) * 1.86)
    A = _recogniser(dense, QUERIES)
    near = np.argmin(np.abs(QUERIES[:, :1] - dense[None, :, 0]), axis=1)
    wrong = np.arange(len(QUERIES)) % 3 == 0
    far = np.where(near + 4 <= 33, near + 4, near - 4)
    A[wrong, far[wrong]] = A[wrong, near[wrong]] - 1e-3           # just below the winner
    assert ev.places_learned(dense) == 34
    assert ev.three_winners_distance(A, QUERIES, dense) > 1.0
    assert ev.mean_average_precision(A, QUERIES, dense) < 1.0
    assert ev.coverage(ev.winner_positions(A, dense), QUERIES) == 1.0


def test_seven_places_beat_a_dense_model_on_3wd_and_map_not_on_coverage():
    """The issue's numbers: 7 places get 3WD ≈ 1 and MAP ≈ 0.8 while LPMP learns far
    more; ranked on 3WD / MAP the sparse model wins, on coverage it loses."""
    sparse = _line(np.linspace(4.5, ROUTE - 4.5, 7))               # 7 places, ~9 m apart
    dense = _line(np.arange(34) * 1.86)
    As = _recogniser(sparse, QUERIES, width=9.0)                  # wide fields: always the nearest
    Ad = _recogniser(dense, QUERIES, width=2.0)
    rng = np.random.default_rng(0)
    Ad = Ad + rng.uniform(0.0, 0.5, Ad.shape)                     # a noisy recogniser
    s = {k: (ev.three_winners_distance(A, QUERIES, P), ev.mean_average_precision(A, QUERIES, P),
             ev.coverage(ev.winner_positions(A, P), QUERIES))
         for k, (A, P) in {"sparse": (As, sparse), "dense": (Ad, dense)}.items()}
    assert s["sparse"][0] == pytest.approx(1.0)                   # the 3 nearest always win
    assert s["sparse"][0] < s["dense"][0] and s["sparse"][1] > s["dense"][1]
    assert s["sparse"][2] < 0.5 < s["dense"][2]
