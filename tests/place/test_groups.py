"""Pr, Ph, PrPh (compressed and full tensor), EC-DG and learn-signal groups."""
import math

import numpy as np
import pytest

from neurosim.testing import drive
from groups.place import kernels as K

ONE_SHOT = {"type": "one_to_all", "learning": "one_shot", "weights": {"init": "zeros"}}
BINARY = {"type": "one_to_all", "weights": {"init": "zeros"},
          "learning": {"rule": "binary_one_shot", "threshold": 0.999}}
MOD = {"type": "modulation"}


def _pr(params=None, size=10, dim=16):
    view = np.zeros(dim, np.float32)
    learn = np.zeros(1, np.float32)
    h = drive("place.pr", params or {}, {"view": [view], "learn": [learn]}, size=size,
              links={"view": ONE_SHOT, "learn": MOD})
    return h, view, learn


def test_pr_one_shot_recruitment_and_recognition():
    rng = np.random.default_rng(0)
    h, view, learn = _pr({"threshold": 0.7})
    views = rng.random((3, 16), dtype=np.float32)
    learn[0] = 1
    for v in views:
        view[:] = v
        h.step()
        assert h.out["recruited"][0] and h.out["out"][h.out["landmark"][0]] == 1.0
    assert h.group.active == 3
    np.testing.assert_array_equal(h.group.inputs["view"][0].w[:3], views)   # Δω = I · R
    # the same view again while learning: recognised perfectly → reused, no recruitment
    view[:] = views[1]
    h.step()
    assert not h.out["recruited"][0] and h.out["landmark"][0] == 1 and h.group.active == 3
    learn[0] = 0
    view[:] = views[2]
    h.step()
    ref = K.recognition_reference(views, views[2], 0.7, 4)
    np.testing.assert_allclose(h.out["out"][:3], ref, atol=1e-6)
    assert h.out["winner"][0] == 2 and h.out["out"][2] == pytest.approx(1.0)


def test_pr_soft_keeps_w_interpretations_wta_keeps_one():
    rng = np.random.default_rng(1)
    base = rng.random(16, dtype=np.float32)
    protos = np.clip(base + 0.03 * rng.standard_normal((8, 16)), 0, 1).astype(np.float32)
    counts = {}
    for comp in ("soft", "wta"):
        h, view, learn = _pr({"threshold": 0.5, "competition": comp, "interpretations": 4})
        learn[0] = 1
        for v in protos:
            view[:] = v
            h.step()
        learn[0] = 0
        view[:] = base
        h.step()
        counts[comp] = int(np.count_nonzero(h.out["out"]))
        w = int(np.argmax(h.out["out"]))
        assert h.out["winner"][0] == w
    assert counts == {"soft": 4, "wta": 1}


def test_pr_interpretation_ratio_grows_w():
    h, view, learn = _pr({"threshold": 0.0, "interpretation_ratio": 0.5, "interpretations": 1}, size=20)
    rng = np.random.default_rng(2)
    learn[0] = 1
    for _ in range(10):
        view[:] = rng.random(16)
        h.step()
    learn[0] = 0
    h.step()
    assert np.count_nonzero(h.out["out"]) == 5          # W = ⌈0.5 · 10⌉


def test_pr_novelty_recruits_without_learn_signal():
    h, view, learn = _pr({"novelty": 0.95})
    view[:] = 0.2
    h.step()
    assert h.group.active == 1
    view[:] = 0.21                                         # similarity 0.99 ≥ 0.95: recognised
    h.step()
    assert h.group.active == 1
    view[:] = 0.9
    h.step()
    assert h.group.active == 2


def test_ph_group_ring_and_batch():
    d = np.array([0.5], np.float32)
    h = drive("place.ph", {"rho": 0.33}, {"direction": [d]}, size=90)
    h.step()
    ref = K.ring_activity(0.5, 90, 0.33, "linear", 0.0, 2 * math.pi, True)
    np.testing.assert_allclose(h.out["out"], ref, atol=1e-6)
    assert h.out["peak"][0] == int(np.argmax(ref))
    batch = np.array([0.5, 6.2, 3.0], np.float32)
    hb = drive("place.ph", {"rho": 0.2, "diffusion": "gaussian"}, {"direction": [batch]}, size=90)
    hb.step()
    assert hb.out["out"].shape == (3, 90)
    for i, v in enumerate(batch):
        np.testing.assert_allclose(hb.out["out"][i], K.ring_activity(float(v), 90, 0.2, "gaussian",
                                                                     0, 2 * math.pi, True), atol=1e-6)
    he = drive("place.ph", {"rho": 1.0, "range": [-30.0, 30.0], "wrap": False},
               {"direction": [np.array([math.radians(-30)], np.float32)]}, size=15)
    he.step()
    assert he.out["out"][0] == pytest.approx(1.0) and he.out["peak"][0] == 0
    # no wrap: −30° is far from +30° (60° = π/3 → 1 − 1/3)
    assert he.out["out"][14] == pytest.approx(1 - 1 / 3, abs=1e-5)


def _sequence(rng, n_pano, pts, n_l, n_t, n_p, learn_at):
    """Random explorations: per panorama a list of (L, θ, φ, learn) per focus point;
    learning panoramas have one neuron at 1 in L (the recruited landmark)."""
    seq = []
    for t in range(n_pano):
        rows = []
        for _ in range(pts):
            l = (rng.random(n_l) * (rng.random(n_l) < 0.4)).astype(np.float32)
            if t in learn_at:
                l[rng.integers(n_l)] = 1.0
            th = K.ring_activity(rng.uniform(0, 2 * np.pi), n_t, 0.33, "linear", 0, 2 * np.pi, True)
            ph = K.ring_activity(rng.uniform(-.5, .5), n_p, 1.0, "linear", -.5, .5, False)
            rows.append((l, th.astype(np.float32), ph.astype(np.float32)))
        seq.append((rows, t in learn_at))
    return seq


@pytest.mark.parametrize("delta,rho_l", [(0, 1.0), (4, 1.0), (4, 0.25)])
def test_compressed_prph_equals_full_tensor(delta, rho_l):
    """The compressed PrPh (one neuron per learned triplet) and the full tensor
    give the same place-cell activities, panorama after panorama."""
    rng = np.random.default_rng(delta + int(10 * rho_l))
    n_l, n_t, n_p = 10, 24, 5
    arrays = {"landmarks": np.zeros(n_l, np.float32), "azimuth": np.zeros(n_t, np.float32),
              "elevation": np.zeros(n_p, np.float32), "learn": np.zeros(1, np.float32)}
    comp = drive("place.prph", {"stm": delta}, {k: [v] for k, v in arrays.items()}, size=200,
                 links={"learn": MOD})
    tens = drive("place.prph_tensor", {"stm": delta}, {k: [v] for k, v in arrays.items()},
                 links={"learn": MOD})
    learn_ec = np.zeros(1, np.float32)
    ec_c = drive("place.ec_dg", {"rho_l": rho_l}, {"in": [comp.out["out"]], "learn": [learn_ec]}, size=8,
                 links={"in": BINARY, "learn": MOD})
    ec_t = drive("place.ec_dg", {"rho_l": rho_l}, {"in": [tens.out["out"]], "learn": [learn_ec]}, size=8,
                 links={"in": BINARY, "learn": MOD})
    seq = _sequence(rng, 14, 6, n_l, n_t, n_p, learn_at={0, 5, 9})
    checked = 0
    for rows, learning in seq:
        for i, (l, th, ph) in enumerate(rows):
            arrays["landmarks"][:] = l
            arrays["azimuth"][:] = th
            arrays["elevation"][:] = ph
            arrays["learn"][0] = 1.0 if learning else 0.0
            # one panorama = one outer step: its points are the iterations of the inner scale
            comp.group.iteration = tens.group.iteration = i
            comp.group.step()
            tens.group.step()
        comp.group.clear_learning()
        comp.group.step_index += 1
        tens.group.step_index += 1
        learn_ec[0] = 1.0 if learning else 0.0
        ec_c.step()
        ec_t.step()
        np.testing.assert_allclose(ec_c.out["out"], ec_t.out["out"], atol=1e-6)
        # each compressed triplet carries the tensor's value at its (a, b, c)
        g = comp.group
        n = g.active
        np.testing.assert_allclose(g.m[:n], tens.group.m[g.a[:n], g.b[:n], g.c[:n]], atol=1e-6)
        checked += int(ec_c.group.active > 0 and not learning)
    assert ec_c.group.active == 3 and checked >= 9
    assert np.any(ec_c.out["out"][:3] > 0) and np.all(ec_c.out["size"][:3] >= 6)


def test_ec_recruitment_binary_weights_and_vigilance():
    m = np.zeros(12, np.float32)
    learn = np.zeros(1, np.float32)
    h = drive("place.ec_dg", {"vigilance": 0.8, "rho_l": 1.0}, {"in": [m], "learn": [learn]}, size=4,
              links={"in": BINARY, "learn": MOD})
    h.step()
    assert h.out["novel"][0] == 1.0 and h.group.active == 0        # nothing learned: novel
    m[[1, 4, 7]] = 1.0
    m[[2, 3]] = 0.6                                                 # not at 1: not learned (H_1)
    learn[0] = 1
    h.step()
    assert h.out["recruited"][0] and h.out["out"][0] == 1.0
    np.testing.assert_array_equal(np.flatnonzero(h.group.inputs["in"][0].w[0]), [1, 4, 7])
    learn[0] = 0
    m[:] = 0
    m[[1, 4, 7]] = [1.0, 0.9, 0.2]
    h.step()
    assert h.out["size"][0] == 3
    assert h.out["out"][0] == pytest.approx((1 + .9 + .2) / 3)
    assert h.out["novel"][0] == 1.0                                  # 0.7 < vigilance 0.8
    m[7] = 0.8
    h.step()
    assert h.out["out"][0] == pytest.approx(0.9, abs=1e-6) and h.out["novel"][0] == 0.0


def test_learn_signal_steps_period_and_novelty():
    novel = np.zeros(1, np.float32)
    h = drive("place.learn_signal", {"steps": [1], "period": 4, "phase": 2, "stop": 9},
              {"novel": [novel]}, links={"novel": MOD})
    outs = []
    for t in range(12):
        novel[0] = 1.0 if t == 11 else 0.0
        h.step()
        outs.append(int(h.out["out"][0]))
    assert outs == [0, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0, 1]


@pytest.mark.parametrize("params", [{"competition": "soft"}, {"competition": "wta"},
                                    {"interpretation_ratio": 0.05, "novelty": 0.9}])
def test_pr_pruned_scan_gives_the_outputs_of_the_full_scan(params):
    """place.pr and place.pr_batch with the exact pruning (default) and with the
    full scan (pruning: false): the same outputs to the bit, learning included."""
    rng = np.random.default_rng(4)
    base = rng.random((6, 16, 16)).astype(np.float32)
    views = np.clip(base[rng.integers(0, 6, (30, 8))] + 0.1 * rng.standard_normal((30, 8, 16, 16)),
                    0, 1).astype(np.float32)
    outs = {}
    for pruning in (True, False):
        view = np.zeros((16, 16), np.float32)
        learn = np.zeros(1, np.float32)
        inner = drive("place.pr", dict(params, threshold=0.6, pruning=pruning), {"view": [view], "learn": [learn]},
                      size=200, links={"view": ONE_SHOT, "learn": MOD})
        batch_views = np.zeros((8, 16, 16), np.float32)
        mask = np.ones(8, np.float32)
        blearn = np.zeros(1, np.float32)
        batch = drive("place.pr_batch", dict(params, threshold=0.6, pruning=pruning),
                      {"views": [batch_views], "mask": [mask], "learn": [blearn]}, size=200,
                      links={"learn": MOD})
        rec_i, rec_b = [], []
        for t, pano in enumerate(views):
            learn[0] = blearn[0] = 1.0 if t % 5 == 0 else 0.0
            mask[:] = 1.0
            mask[t % 8] = 0.0
            for i, v in enumerate(pano):
                if mask[i] > 0:
                    view[...] = v
                    inner.step()
                    rec_i.append((inner.out["out"].copy(), int(inner.out["winner"][0]), int(inner.out["landmark"][0])))
            batch_views[...] = pano
            batch.step()
            rec_b.append((batch.out["out"].copy(), batch.out["winner"].copy(), batch.out["landmark"].copy()))
        outs[pruning] = (rec_i, rec_b, inner.group.active, batch.group.active)
    (ri1, rb1, ai1, ab1), (ri0, rb0, ai0, ab0) = outs[True], outs[False]
    assert ai1 == ai0 and ab1 == ab0 and ai1 > 10
    for (o1, w1, l1), (o0, w0, l0) in zip(ri1, ri0):
        assert w1 == w0 and l1 == l0 and np.array_equal(o1, o0)
    for (o1, w1, l1), (o0, w0, l0) in zip(rb1, rb0):
        assert np.array_equal(w1, w0) and np.array_equal(l1, l0) and np.array_equal(o1, o0)
