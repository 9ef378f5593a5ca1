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


@pytest.mark.slow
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


def _clustered_views(rng, n_protos, n_views, shape=(32, 32)):
    """Landmark prototypes as noisy copies of a few smooth base views (the same
    objects seen from nearby places), with exact duplicates (ties), and views near them."""
    m = shape[0] * shape[1]
    base = rng.random((12,) + shape).astype(np.float32)
    base = (base + np.roll(base, 1, 1) + np.roll(base, 1, 2)) / 3          # some spatial structure
    base = base.reshape(12, m)
    pick = rng.integers(0, 12, n_protos)
    protos = np.clip(base[pick] + 0.08 * rng.standard_normal((n_protos, m)), 0, 1).astype(np.float32)
    protos[n_protos // 2] = protos[3]                                        # duplicates: equal distances
    protos[n_protos - 1] = protos[3]
    views = np.clip(base[rng.integers(0, 12, n_views)] + 0.08 * rng.standard_normal((n_views, m)),
                    0, 1).astype(np.float32)
    views[0] = protos[3]                                                     # a perfectly recognised view
    return protos, views


def test_block_partition_lower_bounds_the_distance():
    rng = np.random.default_rng(7)
    for shape in ((32, 32), (16, 16), (30, 31), (100,)):
        fine_of, coarse_of, nf, nc = K.block_partition(shape)
        m = int(np.prod(shape))
        assert fine_of.shape == (m,) and fine_of.max() == nf - 1 and coarse_of.max() == nc - 1
        x = rng.random((40, m), dtype=np.float32)
        fine = np.zeros((40, nf), np.float32)
        coarse = np.zeros((40, nc), np.float32)
        K.block_sums_kernel(x, 0, 40, fine_of, coarse_of, fine, coarse)
        np.testing.assert_allclose(fine[5], np.bincount(fine_of, x[5].astype(np.float64)), rtol=1e-5)
        np.testing.assert_allclose(coarse.sum(1), x.sum(1), rtol=1e-5)
        d = np.abs(x[:, None] - x[None]).sum(-1)
        lb_f = np.abs(fine[:, None] - fine[None]).sum(-1)
        lb_c = np.abs(coarse[:, None] - coarse[None]).sum(-1)
        assert np.all(lb_c <= lb_f + 1e-3) and np.all(lb_f <= d + 1e-3)
        assert lb_f.mean() > 0.01 * d.mean()


@pytest.mark.parametrize("keep", [1, 2, 4, 16, 500])
def test_pruned_distances_give_the_full_scan_to_the_bit(keep):
    rng = np.random.default_rng(keep)
    n, p = 400, 20
    protos, views = _clustered_views(rng, n, p)
    valid = np.ones(p, np.float32)
    valid[[5, 11]] = 0.0
    full = np.zeros((p, n), np.float32)
    K.batch_distance_kernel(protos, views, valid, n, full)
    fine_of, coarse_of, nf, nc = K.block_partition((32, 32))
    wf, wc = np.zeros((n, nf), np.float32), np.zeros((n, nc), np.float32)
    vf, vc = np.zeros((p, nf), np.float32), np.zeros((p, nc), np.float32)
    K.block_sums_kernel(protos, 0, n, fine_of, coarse_of, wf, wc)
    K.block_sums_kernel(views, 0, p, fine_of, coarse_of, vf, vc)
    out = np.zeros((p, n), np.float32)
    K.pruned_distance_kernel(protos, wf, wc, views, vf, vc, valid, n, keep, np.zeros((p, n), np.float32),
                             np.zeros((p, keep), np.float32), np.zeros((p, keep), np.int64), out)
    computed = 0
    for i in np.flatnonzero(valid):
        done = out[i] != K.PRUNED
        computed += done.mean()
        np.testing.assert_array_equal(out[i][done], full[i][done])      # the same float32 values
        assert np.all(full[i][~done] > np.sort(full[i])[min(keep, n) - 1])  # pruned: never among the keep best
        a, b = np.zeros(n, np.float32), np.zeros(n, np.float32)
        wa = K.recognition_kernel(full[i], n, np.float32(0.7), keep, a)
        wb = K.recognition_kernel(out[i], n, np.float32(0.7), keep, b)
        assert wa == wb and np.array_equal(a, b)
        assert int(np.argmin(out[i])) == int(np.argmin(full[i]))
    frac = computed / np.count_nonzero(valid)
    if keep >= n:
        assert frac == 1.0
    elif keep <= 4:
        assert frac < 0.5, frac                                           # it does prune


def test_sparse_prph_update_equals_the_dense_one():
    rng = np.random.default_rng(11)
    n, n_l, n_t, n_p = 300, 50, 90, 15
    a, b, c = rng.integers(0, n_l, n), rng.integers(0, n_t, n), rng.integers(0, n_p, n)
    head, nxt = np.full(n_l + 5, -1, np.int64), np.full(n, -1, np.int64)
    K.prph_link_kernel(a, 0, 200, head, nxt)                       # in two batches, as recruited
    K.prph_link_kernel(a, 200, n, head, nxt)
    for delta in (0, 4):
        m1 = np.zeros(n, np.float32)
        q1 = np.zeros(n, np.float32)
        m2, q2 = m1.copy(), q1.copy()
        for it in range(30):
            if it % 6 == 0:
                K.stm_new_exploration(m1, q1, n, delta)
                K.stm_new_exploration(m2, q2, n, delta)
            l = (rng.random(n_l + 5) * (rng.random(n_l + 5) < 0.1)).astype(np.float32)
            th = rng.random(n_t).astype(np.float32)
            ph = rng.random(n_p).astype(np.float32)
            K.prph_update_kernel(l, th, ph, a, b, c, n, np.float32(delta), m1, q1)
            K.prph_sparse_update_kernel(l, int(a.max()) + 1, th, ph, head, nxt, b, c, np.float32(delta), m2, q2)
            np.testing.assert_array_equal(m1, m2)
            np.testing.assert_array_equal(q1, q2)
        assert m1.max() > 0
