"""Why loop closures make the TUC corridor's experience map worse (issue 17):
the ground-truth classification of proposals and closures in
scripts/ratslam_eval.py (true and the same direction / true but opposite
directions / false), the proposal filter of its diagnostic run, the count of
same-direction revisits, and — on the real log — the quick run's account: its
closures are mostly false or join opposite-direction passes, the window holds
no same-direction return, and with only the true same-direction proposals the
map is as good as the odometry."""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))

import ratslam_eval as R  # noqa: E402


def test_pair_kinds_separate_true_opposite_and_false():
    here = np.array([[0.0, 0.0, 0.1], [0.0, 0.0, 0.1], [10.0, 0.0, 0.0], [0.0, 2.9, math.pi - 0.2]])
    then = np.array([[1.0, 1.0, -0.1], [0.5, 0.0, math.pi], [0.0, 0.0, 0.0], [0.0, 0.0, -math.pi + 0.1]])
    assert R.pair_kinds(here, then, 3.0).tolist() == [0, 1, 2, 0]      # the last: yaw wraps, 0.3 rad apart
    assert R.pair_kinds(here, then, 1.0).tolist() == [2, 1, 2, 2]


def test_closure_kinds_compare_with_the_creation_of_the_closed_experience():
    # steps 0–3 create experiences 0–3 going +x; the robot turns back and at step 4
    # closes on experience 1 (created at step 1, same place, opposite way), at step 5
    # on experience 3 (created at step 3, 30 m away), at step 6 on experience 0 going +x again
    tr = {"map.action": np.array([1, 1, 1, 1, 2, 2, 2, 0]),
          "map.current": np.array([0, 1, 2, 3, 1, 3, 0, 0]),
          "log.pose": np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [31, 0, 0],
                                [1.5, 0, math.pi], [1, 0, math.pi], [0.2, 0, 0.1], [0.2, 0, 0.1]], float)}
    assert R.closure_kinds(tr).tolist() == [1, 2, 0]
    assert R._kind_counts(R.closure_kinds(tr)) == {R.TRUE_SAME: 1, R.TRUE_OPPOSITE: 1, R.FALSE: 1}
    tr["map.action"][4:7] = 0
    assert R.closure_kinds(tr).size == 0


def test_same_direction_revisits_count_only_returns_the_same_way():
    x = np.r_[np.linspace(0, 40, 81), np.linspace(40, 0, 81)]         # down a corridor and back
    yaw = np.r_[np.zeros(81), np.full(81, math.pi)]
    back_and_forth = np.c_[x, np.zeros_like(x), yaw]
    assert R.same_direction_revisits(back_and_forth) == 0
    still = np.zeros((50, 3))                                          # standing still is no return
    assert R.same_direction_revisits(still) == 0
    a = np.linspace(0, 2 * math.pi, 100, endpoint=False)              # a 10 m-radius circle twice
    ring = np.c_[10 * np.cos(a), 10 * np.sin(a), a + math.pi / 2]
    twice = np.r_[ring, ring]
    # the whole second lap, and the first lap's last 3 m (back within 3 m of its start)
    assert R.same_direction_revisits(twice) == 100 + 4


class _Log:
    """The parts of a built io.tuc_log that keep_proposals touches."""

    def __init__(self, loops):
        self._columns = {"loops": loops}


def test_keep_proposals_turns_down_the_rest():
    loops = np.array([[[3.0, 0.9, 0.0], [4.0, 0.5, 1.0]], [[5.0, 0.2, 2.0], [-1.0, 0.0, -1.0]]], np.float32)
    log = _Log(loops.copy())
    R.keep_proposals(log, np.array([[True, False], [False, True]]))
    got = log._columns["loops"]
    assert got[:, :, 2].tolist() == [[0.0, -1.0], [-1.0, -1.0]]
    assert np.array_equal(got[:, :, :2], loops[:, :, :2])


@pytest.mark.data
@pytest.mark.slow          # three back-end runs over the quick window and their figures: ~20 s
def test_quick_corridor_loops_are_wrong_not_the_back_end(shared_data, tmp_path):
    import data_options as O
    try:
        O.tuc_files("Corridor")
    except O.UsageError as e:
        pytest.skip(str(e))
    res = R.eval_tuc(tmp_path, quick=True, rng=(0, O.tuc_rows("Corridor")))
    w, n, o = (res["runs"][k] for k in ("with_loops", "without_loops", "true_loops_only"))
    c = w["loop_closure_kinds"]
    assert sum(c.values()) == w["loop_closures"] > 0
    # the recorded proposals: most closures false or between opposite-direction passes
    assert c[R.FALSE] + c[R.TRUE_OPPOSITE] > 2 * c[R.TRUE_SAME]
    assert res["proposals"][R.FALSE] > 0.4 * sum(res["proposals"].values())
    assert w["ate_m"]["rmse"] > 2 * n["ate_m"]["rmse"]
    # no return to a place passed the same way in rows 0:6000, so right proposals change little
    assert res["same_direction_revisit_steps"] == 0
    assert o["loop_closure_kinds"][R.TRUE_OPPOSITE] == o["loop_closure_kinds"][R.FALSE] == 0
    assert abs(o["ate_m"]["rmse"] - n["ate_m"]["rmse"]) < 0.5
    assert "opposite directions" in res["explanation"] and "none, so no correct loop closure" in res["explanation"]
    names = [cl.name for cl in R.claims({**res, "quick": True})]
    assert any("opposite-direction" in s for s in names) and any("ground-truth filter" in s for s in names)
    assert (tmp_path / "tuc_closures.png").is_file()
