"""Bag-of-words place cells (groups/place/bow.py): hand-computed eqs. (1)-(4) of
../shared/papers/001_396ed065013e9bba.txt, vigilance recruitment, strict vs soft
competition, the merging matrix, the 12-snapshot landmark input (central 60 %,
north reference), kernels against their numpy references, the networks
(bow_places*.yaml) and the displacement behaviour in grid9 at small settings."""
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
    np.testing.assert_allclose(o["activity"][2, :2], [1.0, 1 - 8 / 4])
    np.testing.assert_allclose(o["activity"][3, :3], [0.75, 1 - 7 / 4, 1.0])
    # strict competition: only the detected landmark's neuron is left in `out`
    np.testing.assert_allclose(o["out"][2, :3], [1.0, 0.0, 0.0])
    np.testing.assert_allclose(o["out"][3, :3], [0.0, 0.0, 1.0])
    assert o["out"][4].sum() == 0 and o["activity"][4].sum() == 0 and o["count"][0] == 3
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


# ---------------------------------------------------- soft competition
def test_compete_strict_and_soft_hand_computed():
    act = np.array([[0.95, 0.80, 0.90, 0.60, 0.90],
                    [0.50, 0.40, 0.30, 0.20, 0.10],
                    [0.70, 0.99, 0.00, 0.00, 0.00]], np.float32)
    winner = np.array([0, 0, -1], np.int64)
    out = np.zeros_like(act)
    bow.compete_kernel(act, winner, 1, 0.0, out)               # strict: the winner only
    np.testing.assert_allclose(out, [[0.95, 0, 0, 0, 0], [0.5, 0, 0, 0, 0], [0, 0, 0, 0, 0]])
    bow.compete_kernel(act, winner, 3, 0.7, out)               # soft: 3 best above 0.7 (tie: lower index)
    np.testing.assert_allclose(out, [[0.95, 0, 0.9, 0, 0.9], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0]])
    bow.compete_kernel(act, winner, 3, 0.85, out)
    np.testing.assert_allclose(out, [[0.95, 0, 0.9, 0, 0.9], [0, 0, 0, 0, 0], [0, 0, 0, 0, 0]])
    bow.compete_kernel(act, winner, 2, 0.0, out)
    np.testing.assert_allclose(out, [[0.95, 0, 0.9, 0, 0], [0.5, 0.4, 0, 0, 0], [0, 0, 0, 0, 0]])


def test_compete_kernel_matches_reference():
    rng = np.random.default_rng(5)
    act = np.round(rng.random((20, 30)), 1).astype(np.float32)     # many ties
    winner = np.where(rng.random(20) > 0.2, act.argmax(axis=1), -1).astype(np.int64)
    out = np.zeros_like(act)
    for keep in (1, 2, 4, 40):
        for th in (0.0, 0.5, 0.85):
            bow.compete_kernel(act, winner, keep, th, out)
            np.testing.assert_allclose(out, bow.compete_reference(act, winner, keep, th), err_msg=f"{keep} {th}")


def test_soft_competition_differs_from_strict():
    """A landmark seen from a displaced position is best matched by another
    neuron: strict feeds only that one to the matrix; soft also feeds the neuron
    that learned it, so the place's learned entry keeps its activity."""
    learned = np.array([[4, 2, 0, 0, 0, 0], [0, 0, 3, 3, 0, 0]], np.float32)
    seen = np.array([[3, 2, 0, 0, 1, 0]], np.float32)        # |W0 − a| = 2 → a0 = 1 − 2/6 = 2/3
    outs = {}
    for comp in ("wta", "soft"):
        h = drive(bow.BowWhat, {"competition": comp, "interpretations": 2, "threshold": 0.3}, size=4,
                  inputs={"histograms": [learned.copy()], "learn": [np.ones(1, np.float32)]},
                  links={"learn": {"type": "modulation"}})
        h.step()                                              # learns neurons 0 and 1
        h.group.W[2] = [3, 2, 0, 0, 1, 1]                     # a competitor: |W2 − a| = 1 → a2 = 5/6 wins
        h.group.active = 3
        h.feed("learn", np.zeros(1, np.float32))
        h.feed("histograms", np.vstack([seen, np.zeros((1, 6), np.float32)]))
        h.step()
        outs[comp] = h.out["out"][0].copy()
        assert h.out["winner"][0] == 2
        np.testing.assert_allclose(h.out["activity"][0, :3], [2 / 3, 1 - 12 / 6, 5 / 6], rtol=1e-6)
    np.testing.assert_allclose(outs["wta"], [0, 0, 5 / 6, 0], rtol=1e-6)
    np.testing.assert_allclose(outs["soft"], [2 / 3, 0, 5 / 6, 0], rtol=1e-6)
    where = np.array([[1.0, 0.2]], np.float32)
    M = {c: bow.merge_reference(outs[c][None, :], where) for c in outs}
    assert M["wta"][0, 0] == 0 and M["soft"][0, 0] == pytest.approx(2 / 3, rel=1e-6)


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
    what = np.array([[0.2, 0.9, 0.0],      # landmark 0: neurons 0 (0.2) and 1 (0.9)
                     [1.0, 0.0, 0.0],      # landmark 1 -> neuron 0 at 1
                     [0.0, 0.5, 0.1],      # landmark 2: neurons 1 (0.5) and 2 (0.1)
                     [0.0, 0.0, 0.0]], np.float32)   # empty slot
    where = np.array([[1.0, 0.5], [0.0, 1.0], [0.2, 1.0], [1.0, 1.0]], np.float32)
    h = drive(bow.BowMerge, {}, inputs={"what": [what], "where": [where]})
    h.step()
    # every non-zero what neuron enters: M_jd = max_l what_lj · where_ld
    np.testing.assert_allclose(h.out["out"], [[0.2, 1.0], [0.9, 0.5], [0.02, 0.1]], rtol=1e-6)
    np.testing.assert_allclose(h.out["out"], bow.merge_reference(what, where), rtol=1e-6)
    # after the strict competition (one neuron per landmark): the detected landmarks only
    strict = np.zeros_like(what)
    bow.compete_kernel(what, what.argmax(axis=1) * (what.max(axis=1) > 0) - (what.max(axis=1) <= 0), 1, 0.0,
                       strict)
    h2 = drive(bow.BowMerge, {}, inputs={"what": [strict], "where": [where]})
    h2.step()
    np.testing.assert_allclose(h2.out["out"], [[0.0, 1.0], [0.9, 0.5], [0.0, 0.0]])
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


# ------------------------------------------------------- landmark input
def test_snapshot_maps_geometry():
    """Image s looks at panorama column s·W/S; its edges at ±fov/2; the rows of the
    centre column are the equirectangular rows of the elevations ±atan(h/2f)."""
    W, H, S = 1440, 240, 12
    cols, rows, f = bow.snapshot_maps(W, H, S, 60.0, (240, 180), (-30.0, 30.0))
    assert cols.shape == rows.shape == (S, 180, 240)
    assert f == pytest.approx(120 / math.tan(math.radians(30)))
    mid = (cols[:, :, 119] + cols[:, :, 120]) / 2
    np.testing.assert_allclose(mid, np.arange(S)[:, None] * W / S + 0 * mid, atol=1e-9)
    half = math.degrees(math.atan((120 - 0.5) / f)) * W / 360
    assert cols[0, 90, -1] == pytest.approx(half) and cols[0, 90, 0] == pytest.approx(-half)
    top = math.degrees(math.atan2(89.5, math.hypot(0.5, f)))
    assert rows[0, 0, 120] == pytest.approx((30 - top) / 60 * H - 0.5, rel=1e-9)


def test_snapshot_images_sample_the_panorama():
    pano = np.tile(np.linspace(0, 1, 360, endpoint=False, dtype=np.float32), (60, 1))
    ims = bow.snapshot_images(pano, 4, 40.0, (32, 24), (-30.0, 30.0))
    assert ims.shape == (4, 24, 32)
    # image 1 is centred on column 90 (value 0.25), increasing to the right
    assert ims[1, 12, 15:17].mean() == pytest.approx(0.25, abs=0.01)
    assert (np.diff(ims[1, 12]) > 0).all()
    # image 0 straddles the wrap at column 0: values near 1 on the left, near 0 on the right
    assert ims[0, 12, 0] > 0.9 and ims[0, 12, -1] < 0.1


def test_image_landmarks_matches_sift_bow():
    from groups.vision.sift_bow import assign_words, landmarks

    rng = np.random.default_rng(2)
    xy = (rng.random((80, 2)) * [200, 100]).astype(np.float32)
    desc = rng.random((80, 128)).astype(np.float32)
    vocab = rng.random((20, 128)).astype(np.float32)
    a = [np.zeros((6, 20), np.float32), np.zeros(6, np.float32), np.zeros(6, np.float32), np.zeros(6, np.float32)]
    b = [x.copy() for x in a]
    landmarks(xy, desc, vocab, 6, 20, 3, *a)
    bow.image_landmarks(xy, assign_words(desc, vocab), 6, 20, 3, *b)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)


def _blob_panorama(col, W=720, H=120, half=20):
    """A plain panorama with one textured patch centred on column ``col``."""
    rng = np.random.default_rng(0)
    pano = np.full((H, W), 0.5, np.float32)
    cs = np.arange(col - half, col + half) % W
    pano[40:80, cs] = rng.random((40, cs.size)) > 0.5
    return pano


@pytest.mark.parametrize("col", [0, 150])
def test_bow_landmarks_central_part_and_north_reference(col, tmp_path):
    """S = 12 images of 61°, one every 30°: a patch centred on a snapshot's axis
    (column 0 = north) is outside the central 60 % of its neighbours, so all its
    landmarks come from that snapshot, with α ≈ its column; a patch 15° off the
    axes (column 150 of 720 = 75°) is central in two overlapping images."""
    pytest.importorskip("cv2")
    vocab = np.random.default_rng(0).random((30, 128), dtype=np.float32) * 100
    np.save(tmp_path / "v.npy", vocab)
    h = drive(bow.BowLandmarks, {"vocabulary_file": str(tmp_path / "v.npy"), "n_words": 30,
                                 "image_size": [120, 90], "n_landmarks": 4},
              inputs={"image": [_blob_panorama(col)]})
    h.step()
    o = h.out
    v = o["count"] > 0
    assert v.sum() >= 2 and o["histograms"].shape == (48, 30)
    assert (o["histograms"][~v] == 0).all() and (o["histograms"][v].sum(axis=1) == o["count"][v]).all()
    d = np.abs(o["x"][v] - col) % 720
    assert (np.minimum(d, 720 - d) < 25).all(), o["x"][v]
    snaps = set(o["snapshot"][v].tolist())
    assert snaps == ({0} if col == 0 else {2, 3}), snaps
    if col:
        return
    # without the central filter, the neighbours' views of the patch's edges come in too
    h2 = drive(bow.BowLandmarks, {"vocabulary_file": str(tmp_path / "v.npy"), "n_words": 30,
                                  "image_size": [120, 90], "n_landmarks": 4, "centre": 1.0},
               inputs={"image": [_blob_panorama(col)]})
    h2.step()
    assert len(set(h2.out["snapshot"][h2.out["count"] > 0].tolist())) > len(snaps)


# -------------------------------------------------------------- networks
NETS = ("bow_places.yaml", "bow_places_soft.yaml", "bow_places_diffusion.yaml", "bow_places_soft_rho.yaml")


@pytest.mark.parametrize("name", NETS)
def test_networks_build(name, tmp_path):
    """The base and its variants validate and build (with a vocabulary file, so
    that no template images are needed); the variants change what they say."""
    pytest.importorskip("cv2")
    from neurosim.network import build
    from neurosim.spec import load_spec

    np.save(tmp_path / "v.npy", np.random.default_rng(0).random((100, 128), dtype=np.float32))
    spec = load_spec(ROOT / "networks" / name, {"vocabulary": str(tmp_path / "v.npy")}, record=[])
    net = build(spec, seed=0)
    try:
        what, where = spec.groups["what"].params, spec.groups["where"].params
        assert spec.groups["bow"].type == "place.bow_landmarks"
        assert spec.groups["bow"].params["snapshots"] == 12 and spec.groups["bow"].params["centre"] == 0.6
        assert net.groups["bow"].out["histograms"].shape == (120, 100)
        if "soft" in name:
            assert what["competition"] == "soft" and what["interpretations"] == 4 and what["threshold"] > 0
        else:
            assert what["competition"] == "wta"
        assert spec.groups["ec"].params["rho_l"] == (0.5 if name == "bow_places_soft_rho.yaml" else 1.0)
        assert where["sigma"] == (120.0 if name == "bow_places_diffusion.yaml" else 40.0)
    finally:
        net.close()


def _script():
    import importlib.util

    spec = importlib.util.spec_from_file_location("bow_places", ROOT / "scripts" / "bow_places.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


SMALL = {"width": 720, "height": 120, "image_size": [120, 90], "n_words": 50}


@pytest.mark.slow
def test_displacement_strict_falls_soft_holds_better(tmp_path):
    """grid9 at small settings, three places learned (p1, p5, p9): back at a place
    its cell is at 1 and wins; displaced by 10 cm the paper's strict model keeps
    the right winner but its cell falls far below 1 (the paper's stated
    weakness); soft competition keeps more of it, and soft + ρ_L = 0.5 more still."""
    pytest.importorskip("cv2")
    bp = _script()
    from groups.io.world.description import load_world

    base = {**bp.load_spec(bp.BASE, record=[]).params, **SMALL}
    tpl = tmp_path / "templates"
    bp.render_templates(tpl, 3, base)
    common = {**SMALL, "vocabulary": str(tmp_path / "v.npy"), "templates": str(tpl)}
    w = load_world("grid9").places
    places = {k: tuple(w[k]) for k in ("p1", "p5", "p9")}
    variants = {"strict": ("bow_places.yaml", {}), "soft": ("bow_places_soft.yaml", {}),
                "soft_rho": ("bow_places_soft_rho.yaml", {})}
    res, mats = bp.test2(common, variants, places, [0.1], 2, 0.5)
    r = res["variants"]
    for v in variants:
        assert r[v]["recognition_rate_exact"] == 1.0
        np.testing.assert_allclose(np.diag(mats[v]), 1.0, atol=0.05)
    own = {v: r[v]["displacement"]["0.100"]["mean_own_activity"] for v in variants}
    assert own["strict"] < 0.7, own
    assert own["soft"] > own["strict"] + 0.05, own
    assert own["soft_rho"] > own["soft"], own
    assert r["strict"]["displacement"]["0.100"]["recognition_rate"] >= 0.5


@pytest.mark.long
def test_bow_places_script_quick(tmp_path):
    """scripts/bow_places.py --quick: test #1 (P = 1 back at the learned place,
    falling with the distance), test #2 (the nine places recognised; the own
    cell falls with the displacement, less with soft competition), test #3."""
    pytest.importorskip("cv2")
    import json

    res = _script().main(["--quick", "--out", str(tmp_path)])
    assert json.loads((tmp_path / "results.json").read_text())["quick"] is True
    for f in ("test1_maps.png", "test2_places.png", "displacement.png", "test3_incremental.png"):
        assert (tmp_path / f).stat().st_size > 0
    t1 = res["test1"]["variants"]["strict"]
    assert t1["activity_at_learned"] == pytest.approx(1.0)
    assert t1["max_elsewhere"] < 0.9 and t1["corr_activity_distance"] < -0.3
    t2 = res["test2"]["variants"]
    for v in t2:
        assert t2[v]["recognition_rate_exact"] >= 8 / 9
    s, f = t2["strict"]["displacement"], t2["soft"]["displacement"]
    assert s["0.005"]["mean_own_activity"] < 0.8 and s["0.050"]["mean_own_activity"] < 0.6
    assert all(f[d]["mean_own_activity"] > s[d]["mean_own_activity"] for d in s)
    r = t2["soft_rho_l_0.5"]["displacement"]
    assert r["0.050"]["mean_own_activity"] > f["0.050"]["mean_own_activity"]
    t3 = res["test3"]
    assert 2 <= t3["variants"]["strict"]["n_places"] < t3["frames"], t3
