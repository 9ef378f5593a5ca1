"""Bag-of-words place cells (groups/place/bow.py): hand-computed eqs. (1)-(4) of
../shared/papers/001_396ed065013e9bba.txt, vigilance recruitment, the merging
matrix, kernels against their numpy references, and a small whole network."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import groups.place.bow as bow
from neurosim.testing import drive

ROOT = Path(__file__).resolve().parents[2]


# ------------------------------------------------------------------ what
def test_what_eq2_hand_computed():
    # two learned landmarks, L = 4 bins
    W = np.zeros((4, 4), np.float32)
    W[0] = [2, 0, 1, 0]
    W[1] = [0, 3, 0, 1]
    H = np.array([[2, 1, 1, 0]], np.float32)        # |W0-a| = 0+1+0+0 = 1 -> 1 - 1/4 = 0.75
    act = np.zeros((1, 4), np.float32)              # |W1-a| = 2+2+1+1 = 6 -> 1 - 6/4 = -0.5
    win, best, rec = np.zeros(1, np.int64), np.zeros(1, np.float32), np.zeros(1, bool)
    n = bow.what_kernel(H, np.ones(1, bool), W, 2, 0.7, True, act, win, best, rec)
    assert n == 2 and not rec[0] and win[0] == 0
    np.testing.assert_allclose(act[0, :2], [0.75, -0.5])
    assert best[0] == pytest.approx(0.75)
    # vigilance above 0.75: not recognised, recruited: eq. (1) copies a_i (a_j = 1)
    n = bow.what_kernel(H, np.ones(1, bool), W, 2, 0.8, True, act, win, best, rec)
    assert n == 3 and rec[0] and win[0] == 2 and best[0] == 1.0
    np.testing.assert_array_equal(W[2], H[0])
    np.testing.assert_allclose(act[0, :3], [0.75, -0.5, 1.0])


def test_what_vigilance_recruitment_sequence():
    """Landmarks in order: the second copy of a landmark is recognised by the neuron
    the first one recruited (within one image); learning off: nothing recruited."""
    h = drive(bow.BowWhat, {"vigilance": 0.9}, size=8,
              inputs={"histograms": [np.array([[4, 0, 0, 0], [0, 4, 0, 0], [4, 0, 0, 0],
                                               [3, 0, 0, 0], [0, 0, 0, 0]], np.float32)],
                      "count": [np.array([4, 4, 4, 3, 0], np.float32)]})
    h.step()
    o = h.out
    assert h.group.active == 3                # [4,0,0,0], [0,4,0,0], then [3,0,0,0] (a = 0.75 < 0.9)
    np.testing.assert_array_equal(o["winner"], [0, 1, 0, 2, -1])
    np.testing.assert_array_equal(o["recruited"], [True, True, False, True, False])
    np.testing.assert_allclose(o["out"][2, :2], [1.0, 1 - 8 / 4])
    np.testing.assert_allclose(o["out"][3, :3], [0.75, 1 - 7 / 4, 1.0])
    assert o["out"][4].sum() == 0 and o["count"][0] == 3
    np.testing.assert_array_equal(h.group.W[:3], [[4, 0, 0, 0], [0, 4, 0, 0], [3, 0, 0, 0]])
    # the same image again: everything recognised at 1, nothing new
    h.step()
    assert h.group.active == 3 and not o["recruited"].any()
    np.testing.assert_allclose(o["best"][:4], 1.0)


def test_what_learn_gate():
    H = np.array([[1, 2, 0]], np.float32)
    h = drive(bow.BowWhat, {}, size=4, inputs={"histograms": [H], "learn": [np.zeros(1, np.float32)]},
              links={"learn": {"type": "modulation"}})
    h.step()
    assert h.group.active == 0 and h.out["winner"][0] == -1 and h.out["best"][0] == 0
    h.feed("learn", np.ones(1, np.float32))
    h.step()
    assert h.group.active == 1 and h.out["recruited"][0]


def test_what_capacity_is_never_exceeded():
    H = np.eye(5, dtype=np.float32) * 5
    h = drive(bow.BowWhat, {}, size=3, inputs={"histograms": [H]})
    h.step()
    assert h.group.active == 3
    np.testing.assert_array_equal(h.out["recruited"], [True, True, True, False, False])
    assert (h.out["winner"][3:] >= 0).all()      # best of the learned ones, below the vigilance


def test_what_kernel_matches_reference():
    rng = np.random.default_rng(3)
    for vig in (0.5, 0.8, 0.95):
        H = rng.integers(0, 3, (12, 30)).astype(np.float32)
        valid = rng.random(12) > 0.2
        W = np.zeros((10, 30), np.float32)
        W[:2] = rng.integers(0, 3, (2, 30))
        act = np.zeros((12, 10), np.float32)
        win, best, rec = np.zeros(12, np.int64), np.zeros(12, np.float32), np.zeros(12, bool)
        ref = bow.what_reference(H, valid, W, 2, vig, True)
        n = bow.what_kernel(H, valid, W, 2, vig, True, act, win, best, rec)
        np.testing.assert_allclose(act, ref[0], atol=1e-6)
        np.testing.assert_array_equal(win, ref[1])
        np.testing.assert_allclose(best, ref[2], atol=1e-6)
        np.testing.assert_array_equal(rec, ref[3])
        np.testing.assert_allclose(W, ref[4])
        assert n == ref[5]


# ----------------------------------------------------------------- where
def test_preferred_directions_eq4():
    # X_total = 360 px, dim = 4: dist = 90, μ = 45, 135, 225, 315
    np.testing.assert_allclose(bow.preferred_directions(4, 360.0), [45, 135, 225, 315])


def test_where_eq3_gaussian_hand_computed():
    h = drive(bow.BowWhere, {"x_total": 360.0, "sigma": 30.0, "profile": "gaussian", "wrap": False}, size=4,
              inputs={"x": [np.array([100.0, 45.0], np.float32)]})
    h.step()
    o = h.out["out"]
    mu = np.array([45, 135, 225, 315.0])
    np.testing.assert_allclose(o[0], np.exp(-(100 - mu) ** 2 / (2 * 30 ** 2)), rtol=1e-6)
    assert o[1, 0] == pytest.approx(1.0) and o[0].argmax() == 1      # 100 is closest to 135


def test_where_winner_diffusion_and_wrap():
    h = drive(bow.BowWhere, {"x_total": 360.0, "sigma": 90.0}, size=4,
              inputs={"x": [np.array([350.0, 100.0], np.float32)], "count": [np.array([5, 0], np.float32)]})
    h.step()
    o = h.out["out"]
    # 350 px wraps: closest μ is 315 (35 px) -> 1; neighbours 45 and 225 at 90 px; 135 at 180 px
    np.testing.assert_allclose(o[0], [math.exp(-0.5), math.exp(-2.0), math.exp(-0.5), 1.0], rtol=1e-6)
    assert o[1].sum() == 0                      # empty slot


def test_where_kernel_matches_reference():
    rng = np.random.default_rng(0)
    a = rng.random(20) * 1080
    valid = rng.random(20) > 0.3
    for winner in (True, False):
        for wrap in (True, False):
            out = np.zeros((20, 36), np.float32)
            bow.where_kernel(a, valid, bow.preferred_directions(36, 1080.0), 30.0, 1080.0, wrap, winner, out)
            np.testing.assert_allclose(out, bow.where_reference(a, valid, 36, 1080.0, 30.0, wrap, winner),
                                       atol=1e-6)


# ---------------------------------------------------------------- merging
def test_merge_hand_computed():
    what = np.array([[0.2, 0.9, 0.0],      # landmark 0 -> what neuron 1 at 0.9
                     [1.0, 0.0, 0.0],      # landmark 1 -> neuron 0 at 1
                     [0.0, 0.5, 0.1],      # landmark 2 -> neuron 1 at 0.5 (max with landmark 0)
                     [0.0, 0.0, 0.0]], np.float32)   # empty slot
    where = np.array([[1.0, 0.5], [0.0, 1.0], [0.2, 1.0], [1.0, 1.0]], np.float32)
    h = drive(bow.BowMerge, {}, inputs={"what": [what], "where": [where]})
    h.step()
    np.testing.assert_allclose(h.out["out"], [[0.0, 1.0], [0.9, 0.5], [0.0, 0.0]])
    np.testing.assert_allclose(h.out["out"], bow.merge_reference(what, where))
    # cleared at each step without a reset link
    h.feed("what", np.zeros_like(what))
    h.step()
    assert h.out["out"].sum() == 0


def test_merge_reset_integrates_images():
    what1 = np.array([[1.0, 0.0]], np.float32)
    what2 = np.array([[0.0, 0.8]], np.float32)
    where = np.array([[1.0, 0.25]], np.float32)
    h = drive(bow.BowMerge, {}, inputs={"what": [what1], "where": [where], "reset": [np.ones(1, np.float32)]},
              links={"reset": {"type": "modulation"}})
    h.step()
    h.feed("what", what2)
    h.feed("reset", np.zeros(1, np.float32))
    h.step()                                   # second image added to the first
    np.testing.assert_allclose(h.out["out"], [[1.0, 0.25], [0.8, 0.2]])


def test_merge_kernel_matches_reference():
    rng = np.random.default_rng(1)
    what = rng.random((15, 40)).astype(np.float32) * (rng.random((15, 1)) > 0.2)
    where = rng.random((15, 12)).astype(np.float32)
    M = np.zeros((40, 12), np.float32)
    bow.merge_kernel(what, where, M)
    np.testing.assert_allclose(M, bow.merge_reference(what, where), atol=1e-6)


# -------------------------------------------------------- whole pipeline
def test_what_where_merge_place_cell_chain():
    """The same landmarks → P = 1; the landmarks shifted by one where neuron → P
    = the diffusion value; another landmark set → lower."""
    from groups.place.ec import PlaceCells

    H = np.array([[3, 0, 1, 0], [0, 2, 0, 2], [1, 1, 1, 1]], np.float32)
    cnt = H.sum(axis=1)
    x = np.array([45.0, 135.0, 300.0], np.float32)
    what = drive(bow.BowWhat, {"vigilance": 0.9}, size=8, inputs={"histograms": [H], "count": [cnt]})
    where = drive(bow.BowWhere, {"x_total": 360.0, "sigma": 90.0}, size=4, inputs={"x": [x], "count": [cnt]})
    merge = drive(bow.BowMerge, {}, inputs={"what": [what.out["out"]], "where": [where.out["out"]]})
    learn = np.ones(1, np.float32)
    ec = drive(PlaceCells, {}, size=4, inputs={"in": [merge.out["out"]], "learn": [learn]},
               links={"in": {"type": "one_to_all", "weights": {"init": "zeros"},
                             "learning": {"rule": "binary_one_shot", "threshold": 0.999}},
                      "learn": {"type": "modulation"}})

    def step():
        what.step(); where.step(); merge.step(); ec.step()
        return ec.out["out"][0]

    step()
    assert ec.group.active == 1
    learn[:] = 0
    assert step() == pytest.approx(1.0)
    x0 = x.copy()                              # (feed copies into the array given to drive)
    where.feed("x", x0 + 90.0)                 # every landmark one neuron further
    assert step() == pytest.approx(math.exp(-0.5), rel=1e-5)
    H2 = H.copy()
    H2[0] = [3, 0, 0, 1]                       # one landmark changed: recognised at 1 - 2/4 < 0.9
    what.feed("histograms", H2)
    where.feed("x", x0)
    assert step() == pytest.approx(2 / 3, rel=1e-5)   # its entry is gone from the constellation


def test_network_recognises_learned_place(tmp_path):
    """networks/bow.yaml on grid9 (small panoramas): P = 1 when the place is
    learned, high back at it (the image differs slightly with the time of the
    frame, so not exactly 1), near zero at the opposite corner."""
    pytest.importorskip("cv2")
    import groups  # noqa: F401
    from neurosim import GROUPS
    from neurosim.network import build
    from neurosim.spec import load_spec
    from neurosim.testing import make_group
    from PIL import Image

    tpl = tmp_path / "templates"
    tpl.mkdir()
    for i, pose in enumerate(([0.6, 0.6, 0.0], [1.9, 1.9, 90.0], [1.2, 0.9, 45.0])):
        g = make_group(GROUPS.get("io.panorama"), {"world": "grid9", "width": 720, "height": 120,
                                                   "frame": "world", "pose": pose}, {})
        g.step()
        Image.fromarray((g.out["image"] * 255).astype(np.uint8)).save(tpl / f"t{i}.png")
    pts = [[0.5, 0.5], [2.0, 2.0], [0.5, 0.5]]
    spec = load_spec(ROOT / "networks" / "bow.yaml",
                     {"width": 720, "height": 120, "n_words": 50, "templates": str(tpl),
                      "vocabulary": str(tmp_path / "v.npy"), "where_sigma": 20.0,
                      "groups.robot.params.trajectory": "route", "groups.robot.params.points": pts,
                      "groups.robot.params.step": 10.0, "groups.robot.params.turn_rate": 36000.0},
                     record=[])
    net = build(spec, seed=0)
    assert (tmp_path / "v.npy").exists()
    P, pos = [], []
    for _ in range(net.default_steps()):
        net.step()
        P.append(float(net.groups["ec"].out["out"][0]))
        pos.append(net.groups["robot"].out["pose"][:2].copy())
    pos = np.array(pos)
    back = [i for i in range(1, len(P)) if np.hypot(*(pos[i] - [0.5, 0.5])) < 1e-6]
    other = [i for i in range(len(P)) if np.hypot(*(pos[i] - [2.0, 2.0])) < 1e-6]
    assert net.groups["ec"].active == 1 and net.groups["what"].active > 3
    assert P[0] == pytest.approx(1.0)
    assert back and min(P[i] for i in back) > 0.5
    assert max(P[i] for i in other) < 0.2


def test_bow_tests_script_quick(tmp_path):
    """scripts/bow_tests.py --quick: test #1 (P = 1 back at the learned place,
    falling with the distance), test #2 (the nine places recognised), test #3."""
    pytest.importorskip("cv2")
    import importlib.util
    import json

    spec = importlib.util.spec_from_file_location("bow_tests", ROOT / "scripts" / "bow_tests.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    res = mod.main(["--quick", "--out", str(tmp_path)])
    assert json.loads((tmp_path / "results.json").read_text())["quick"] is True
    assert (tmp_path / "bow_tests.png").stat().st_size > 0
    t1 = res["test1"]
    assert t1["activity_at_learned"] == pytest.approx(1.0)
    assert t1["max_elsewhere"] < 0.9 and t1["corr_activity_distance"] < -0.3
    t2 = res["test2"]["winner_sigma30"]
    assert t2["recognition_rate_exact"] >= 8 / 9
    own = np.array(t2["activity_matrix_exact"])
    assert (own.diagonal()[:, None] >= own).all(axis=1).mean() >= 8 / 9
    # vigilance recruits several places along the route, but not one per frame
    assert 2 <= res["test3"]["n_places"] < res["test3"]["frames"], res["test3"]
