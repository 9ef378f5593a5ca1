"""LPMP place-cell kernels against their numpy references and hand values."""
import math

import numpy as np
import pytest

from groups.place import kernels as K


@pytest.mark.parametrize("keep", [1, 2, 4, 50])
def test_recognition_kernel_matches_reference(keep):
    rng = np.random.default_rng(keep)
    protos = rng.random((30, 64), dtype=np.float32)
    view = (protos[7] + 0.05 * rng.standard_normal(64)).astype(np.float32)
    dist = np.abs(protos - view).mean(axis=1).astype(np.float32)
    out = np.full(40, -1.0, np.float32)
    winner = K.recognition_kernel(dist, 30, np.float32(0.6), keep, out)
    ref = K.recognition_reference(protos, view, 0.6, keep)
    np.testing.assert_allclose(out[:30], ref, atol=1e-5)
    assert np.all(out[30:] == 0)
    assert winner == 7
    assert np.count_nonzero(out) == min(keep, np.count_nonzero(ref > 0) if keep >= 30 else keep)


def test_recognition_f_rt_by_hand():
    # similarity 0.9 with RT 0.8 → (0.9 − 0.8)/(1 − 0.8) = 0.5; below RT → 0
    dist = np.array([0.1, 0.3, 0.0], np.float32)
    out = np.zeros(3, np.float32)
    K.recognition_kernel(dist, 3, np.float32(0.8), 10, out)
    np.testing.assert_allclose(out, [0.5, 0.0, 1.0], atol=1e-6)


def test_topk_mean_by_hand():
    m = np.array([1.0, 0.2, 0.6, 0.9, 0.0, 0.4, 0.8, 0.1], np.float32)
    w = np.zeros((2, 8), np.float32)
    w[0, [0, 1, 2, 3]] = 1            # W_0 = 4
    w[1, [1, 4, 5, 6, 7]] = 1         # W_1 = 5
    indptr = np.array([0, 4, 9], np.int64)
    indices = np.array([0, 1, 2, 3, 1, 4, 5, 6, 7], np.int64)
    out = np.zeros(2, np.float32)
    scratch = np.zeros(8, np.float32)
    K.topk_mean_kernel(indptr, indices, m, 2, 1.0, scratch, out)       # eq. 2: plain mean
    np.testing.assert_allclose(out, [(1 + .2 + .6 + .9) / 4, (.2 + 0 + .4 + .8 + .1) / 5], atol=1e-6)
    K.topk_mean_kernel(indptr, indices, m, 2, 0.5, scratch, out)       # ⌈4·.5⌉ = 2, ⌈5·.5⌉ = 3
    np.testing.assert_allclose(out, [(1 + .9) / 2, (.8 + .4 + .2) / 3], atol=1e-6)
    K.topk_mean_kernel(indptr, indices, m, 2, 0.25, scratch, out)      # 1 and ⌈1.25⌉ = 2
    np.testing.assert_allclose(out, [1.0, (.8 + .4) / 2], atol=1e-6)
    np.testing.assert_allclose(K.topk_mean_reference(w, m, 0.25), out, atol=1e-6)


def test_topk_mean_random_matches_reference():
    rng = np.random.default_rng(3)
    w = (rng.random((20, 300)) < 0.07).astype(np.float32)
    w[5] = 0                                                         # an empty cell → 0
    m = rng.random(300, dtype=np.float32)
    indptr = np.zeros(21, np.int64)
    idx = [np.flatnonzero(r) for r in w]
    indptr[1:] = np.cumsum([len(i) for i in idx])
    indices = np.concatenate(idx).astype(np.int64)
    for rho in (1.0, 0.6, 0.25, 0.01):
        out = np.zeros(20, np.float32)
        K.topk_mean_kernel(indptr, indices, m, 20, rho, np.zeros(300, np.float32), out)
        np.testing.assert_allclose(out, K.topk_mean_reference(w, m, rho), atol=1e-6)


@pytest.mark.parametrize("delta", [0, 1, 4])
def test_prph_kernel_matches_reference_over_panoramas(delta):
    rng = np.random.default_rng(delta)
    n, n_l, n_t, n_p = 40, 12, 18, 5
    a, b, c = rng.integers(0, n_l, n), rng.integers(0, n_t, n), rng.integers(0, n_p, n)
    m = np.zeros(n, np.float32)
    q = np.zeros(n, np.float32)
    m_ref = q_ref = None
    for pano in range(7):
        pts = rng.integers(0, 6)                     # some panoramas see few or no points
        ls = rng.random((pts, n_l)).astype(np.float32) * (rng.random((pts, n_l)) < 0.3)
        ths = rng.random((pts, n_t)).astype(np.float32)
        phs = rng.random((pts, n_p)).astype(np.float32)
        K.stm_new_exploration(m, q, n, delta)
        for l, th, ph in zip(ls, ths, phs):
            K.prph_update_kernel(l, th, ph, a, b, c, n, np.float32(delta), m, q)
        m_ref, q_ref = K.prph_reference(ls, ths, phs, a, b, c, delta, m_ref, q_ref)
        np.testing.assert_allclose(m, m_ref, atol=1e-6)
        np.testing.assert_allclose(q, q_ref, atol=1e-6)


def test_stm_keeps_a_triplet_delta_minus_one_panoramas():
    a = b = c = np.zeros(1, np.int64)
    one = np.ones(1, np.float32)
    m = np.zeros(1, np.float32)
    q = np.zeros(1, np.float32)
    K.stm_new_exploration(m, q, 1, 4)
    K.prph_update_kernel(one * 0.7, one, one, a, b, c, 1, np.float32(4), m, q)
    kept = []
    for _ in range(5):                               # never seen again
        K.stm_new_exploration(m, q, 1, 4)
        kept.append(float(m[0]))
    assert kept == pytest.approx([0.7, 0.7, 0.7, 0.0, 0.0])


def test_linear_diffusion_by_hand_and_wrap():
    n = 90
    g = K.ring_activity(0.0, n, 0.33, "linear", 0.0, 2 * math.pi, True)
    assert g[0] == pytest.approx(1.0)
    step = 2 * math.pi / n
    assert g[1] == pytest.approx(1 - step / (0.33 * math.pi))
    # wrap-around: the neuron just below 2π is as near as neuron 1
    assert g[n - 1] == pytest.approx(g[1])
    assert np.all(g >= 0) and np.count_nonzero(g) == 2 * int(0.33 * math.pi / step) + 1
    # a direction near 2π activates neurons 0 and 89 like one near 0
    g2 = K.ring_activity(2 * math.pi - step / 2, n, 0.33, "linear", 0.0, 2 * math.pi, True)
    assert g2[0] == pytest.approx(g2[n - 1])


def test_gaussian_diffusion_half_width_and_flat():
    delta = np.array([0.0, 0.2 * math.pi / 2, math.pi])
    lin = K.diffusion_profile(delta, 0.2, "linear")
    gau = K.diffusion_profile(delta, 0.2, "gaussian")
    assert lin[1] == pytest.approx(0.5) and gau[1] == pytest.approx(0.5)   # same half-height width
    assert lin[2] == 0.0 and 0.0 < gau[2] < 1e-6
    np.testing.assert_array_equal(K.diffusion_profile(delta, None, "linear"), 1.0)
    np.testing.assert_array_equal(K.diffusion_profile(delta, float("inf"), "gaussian"), 1.0)


def test_fast_prototype_distance_matches_numpy():
    rng = np.random.default_rng(5)
    w = rng.random((50, 1024), dtype=np.float32)
    x = rng.random(1024, dtype=np.float32)
    out = np.zeros(60, np.float32)
    K.prototype_distance_kernel(w, x, 50, out)
    ref = np.abs(w.astype(np.float64) - x).mean(axis=1)
    np.testing.assert_allclose(out[:50], ref, atol=1e-5)
    assert np.all(out[50:] == 0)


@pytest.mark.parametrize("rho,diff,wrap", [(0.33, "linear", True), (0.2, "gaussian", True),
                                           (1.0, "linear", False), (None, "linear", True)])
def test_ring_kernel_matches_numpy(rho, diff, wrap):
    lo, hi = (0.0, 2 * math.pi) if wrap else (-0.5, 0.5)
    n = 90 if wrap else 15
    d = np.random.default_rng(1).uniform(lo - (1 if wrap else 0), hi + (7 if wrap else 0), 12)
    pref = K.preferred_directions(n, lo, hi, wrap)
    out = np.zeros((12, n))
    peak = np.zeros(12, np.int64)
    K.ring_kernel(pref, d, hi - lo, wrap, -1.0 if rho is None else rho, diff == "gaussian", out, peak)
    for p, v in enumerate(d):
        ref = K.ring_activity(float(v), n, rho, diff, lo, hi, wrap)
        np.testing.assert_allclose(out[p], ref, atol=1e-9)
        delta = np.abs(pref - v)
        if wrap:
            delta = np.minimum(delta % (hi - lo), (hi - lo) - delta % (hi - lo))
        assert peak[p] == int(np.argmin(delta))
