"""Grid-cell attractor (groups/entorhinal): kernels against numpy references, move,
sparse vs dense dynamics, energy injection, binary code."""
import numpy as np
import pytest

from groups.entorhinal.attractor import (GridCellNetwork, Kernels, SeparableFactors, circulant_eigenbasis,
                                         carry, dynamics_reference, layer_shifts, move_reference, move_shift,
                                         occupied_axes, separable_convolve, separable_reference,
                                         separable_work_size)
from groups.entorhinal.grid_cells import GridCells
from neurosim.testing import drive

SHAPE = (40, 30, 12)


def _random_sparse(rng, n_active=50):
    a = np.zeros(int(np.prod(SHAPE)))
    cells = rng.choice(a.size, n_active, replace=False)
    a[cells] = rng.random(n_active)
    return a


def test_move_kernel_matches_numpy_reference():
    # (issue 19: the move is by whole cells with the remainders carried, no longer a
    # trilinear split; the kernel is checked against per-layer np.roll)
    rng = np.random.default_rng(0)
    a = _random_sparse(rng)
    ref_in = a.reshape(SHAPE).copy()
    idx = np.flatnonzero(a)
    dxs, dys, dl = layer_shifts(13.7, -4.0, 2.61, SHAPE[2], 0.5, 0.5, phase=0.3)
    si, fx = carry(np.zeros(SHAPE[2]), dxs)
    sj, fy = carry(np.zeros(SHAPE[2]), dys)
    sl, ft = carry(0.0, dl)
    assert np.all(np.abs(np.concatenate([fx, fy, [ft]])) <= 0.5)
    np.testing.assert_allclose(si + fx, dxs)
    assert len(set(si)) > 5 and len(set(sj)) > 5 and sl != 0      # shifts of both signs, per layer
    buf = np.zeros(a.size)
    mark = np.zeros(a.size, bool)
    touched = np.zeros(a.size, np.int64)
    n_t = move_shift(a, idx, idx.size, *SHAPE, si, sj, int(sl), buf, mark, touched, 0)
    assert not a.any(), "the moved cells are read out of the state"
    assert set(touched[:n_t]) == set(np.flatnonzero(buf)) and n_t == idx.size
    np.testing.assert_array_equal(buf.reshape(SHAPE), move_reference(ref_in, si, sj, sl))


@pytest.mark.parametrize("start_layer, heading", [(0, 0.0), (3, np.pi / 2), (6, np.pi)])
def test_move_shifts_packet_by_commanded_amount(start_layer, heading):
    g = GridCellNetwork(SHAPE, cell_size=(0.5, 0.5), inhibition=0.0)
    g.reset((10.0, 10.0, start_layer))
    p0 = g.decode()
    assert p0[2] == pytest.approx(heading)
    for _ in range(8):
        g.step((0.25, 0.0, 0.0))                     # 2 m forward in 8 steps, along the layer's heading
    p1 = g.decode()
    np.testing.assert_allclose(p1[:2] - p0[:2], [2 * np.cos(heading), 2 * np.sin(heading)], atol=0.05)
    for _ in range(2):
        g.step((0.0, 0.0, np.deg2rad(30.0)))         # 60° = 2 whole layers of 30° (no split)
    assert g.decode()[2] == pytest.approx((heading + np.deg2rad(60)) % (2 * np.pi), abs=0.02)
    g.step((1.0, 0.5, 0.0))                          # lateral component: robot-frame y′
    h = heading + np.deg2rad(60)
    d = g.decode()[:2] - p1[:2]
    np.testing.assert_allclose(d, [np.cos(h) - 0.5 * np.sin(h), np.sin(h) + 0.5 * np.cos(h)], atol=0.05)


def test_move_wraps_around():
    g = GridCellNetwork(SHAPE, inhibition=0.0)
    g.reset((38.0, 5.0, 0.0))
    g.step((3.0, 0.0, 0.0))                          # +6 cells from 38 → 4 (mod 40)
    assert g.decode()[0] == pytest.approx(4 * 0.5, abs=1e-6)


def test_circulant_eigenbasis_reproduces_the_circular_convolution():
    t = Kernels((100, 100, 18), (0.001,) * 3, (7.0, 7.0, 2.5)).inh[0]
    n = t.size
    C = t[(np.arange(n)[:, None] - np.arange(n)[None, :]) % n]
    U, s = circulant_eigenbasis(t)
    assert U.shape[1] == 29                                    # σ = 7 of 100 cells: |k| ≤ 14
    np.testing.assert_allclose(U.T @ U, np.eye(U.shape[1]), atol=1e-12)
    np.testing.assert_allclose((U * s) @ U.T, C, atol=1e-9 * C.max())
    U, s = circulant_eigenbasis(np.array([1.0, 0.5, 0.1, 0.1, 0.5]))   # odd n, full rank
    assert U.shape == (5, 5)


@pytest.mark.parametrize("shape", [SHAPE, (100, 100, 18), (9, 7, 5)])
def test_separable_convolve_matches_numpy_reference_on_the_occupied_subgrid(shape):
    rng = np.random.default_rng(4)
    k = Kernels(shape, (0.001,) * 3, (7.0, 7.0, 2.5) if shape[0] > 10 else (1.5, 1.2, 0.9))
    b = np.zeros(shape, np.float32)
    cells = rng.choice(b.size, max(5, b.size // 200), replace=False)
    b.reshape(-1)[cells] = rng.random(cells.size)
    f = SeparableFactors(k.inh)
    fx, fy = np.zeros(shape[0], bool), np.zeros(shape[1], bool)
    ox, oy = np.zeros(shape[0], np.int64), np.zeros(shape[1], np.int64)
    n_ox, n_oy = occupied_axes(np.sort(cells), cells.size, shape[1], shape[2], fx, fy, ox, oy)
    assert set(ox[:n_ox]) == set(np.unravel_index(cells, shape)[0])
    work = np.zeros(separable_work_size(shape), np.float32)
    out = np.zeros(b.size, np.float32)
    separable_convolve(b, ox, n_ox, oy, n_oy, f.fwd_x, f.back_x, f.fwd_y, f.back_y, f.circ_t, work, out)
    ref = separable_reference(b, k.inh)
    got = out[:n_ox * n_oy * shape[2]].reshape(n_ox, n_oy, shape[2])
    np.testing.assert_allclose(got, ref[np.ix_(ox[:n_ox], oy[:n_oy])], atol=1e-6 * ref.max())
    # the same as the 3-D FFT convolution with the dense kernel
    fft = np.real(np.fft.ifftn(np.fft.fftn(b.astype(np.float64)) * np.fft.fftn(k.dense(k.inh))))
    np.testing.assert_allclose(ref, fft, atol=1e-12)


@pytest.mark.parametrize("sigma_exc", [(0.001, 0.001, 0.001), (1.0, 1.0, 0.7)])
@pytest.mark.parametrize("method", ["separable", "fft"])
def test_sparse_step_equals_dense_fft_step(sigma_exc, method):
    kw = dict(shape=SHAPE, sigma_exc=sigma_exc, sigma_inh=(7.0, 7.0, 2.5), inhibition=3.0)
    sparse = GridCellNetwork(**kw, sparse_max=10 ** 12)
    dense = GridCellNetwork(**kw, sparse_max=0, dense_method=method)
    # a packet of several cells: since issue 19 the move no longer splits a packet
    # over its neighbours (one cell stays one cell), so energy spreads it first
    blob = [np.ravel_multi_index(((12 + di) % SHAPE[0], (8 + dj) % SHAPE[1], (2 + dl) % SHAPE[2]), SHAPE)
            for di in (-1, 0, 1) for dj in (-1, 0, 1) for dl in (0, 1)]
    for g in (sparse, dense):
        g.reset((12.3, 7.6, 2.4))
        for m, c in enumerate(blob):
            g.inject_energy(0.05 + 0.01 * m, c)
    for t in range(12):
        motion = (0.21 + 0.01 * t, 0.02, 0.05)
        sparse.step(motion)
        dense.step(motion)
        assert sparse.last_path == "sparse" and dense.last_path == "dense"
        np.testing.assert_allclose(sparse.act, dense.act, atol=2e-6)
    assert sparse.n_act == dense.n_act > 1


@pytest.mark.parametrize("path", ["sparse", "separable", "fft"])
def test_dynamics_match_numpy_reference(path):
    rng = np.random.default_rng(3)
    k = Kernels(SHAPE, (0.8, 0.8, 0.6), (7.0, 7.0, 2.5))
    g = GridCellNetwork(SHAPE, sigma_exc=(0.8, 0.8, 0.6), inhibition=2.0,
                        sparse_max=10 ** 12 if path == "sparse" else 0,
                        dense_method="fft" if path == "fft" else "separable")
    b = _random_sparse(rng, 30) * 0.05
    for c in np.flatnonzero(b):
        g.inject_energy(b[c], c)
    g.run_dynamics()
    assert g.last_path == ("sparse" if path == "sparse" else "dense")
    # float64 sparse path: 1e-9; the dense paths run on float32
    np.testing.assert_allclose(g.act.reshape(SHAPE), dynamics_reference(b.reshape(SHAPE), k, 2.0, 0.001),
                               atol=1e-9 if path == "sparse" else 2e-6)
    assert g.act.sum() == pytest.approx(1.0)
    assert g.act[g.act > 0].min() >= 0.001


def test_repeated_injection_moves_the_packet():
    """A loop closure: energy injected again and again at another place takes over
    (the old packet falls under the cut-off)."""
    g = GridCellNetwork(SHAPE)
    g.reset((5.0, 5.0, 0.0))
    target = np.ravel_multi_index((25, 20, 6), SHAPE)
    for _ in range(160):                             # the old mass shrinks by 1/1.05 a step: < 0.001 after 142
        g.inject_energy(0.05, target)
        g.step()
    i, j, l = np.unravel_index(np.argmax(g.act), SHAPE)
    assert (i, j, l) == (25, 20, 6)
    assert g.act.reshape(SHAPE)[:15, :15].sum() == 0.0


def test_group_code_is_top_percent_and_pose_follows_motion():
    h = drive(GridCells, {"start": [10.0, 10.0, 0.0], "top_percent": 25.0},
              {"motion": [np.array([0.2, 0.0], np.float32)]}, size=SHAPE)
    h.step(6)
    out, code = h.out["out"].reshape(-1), h.out["code"]
    active = np.flatnonzero(out > 0)
    assert h.out["n_active"][0] == active.size
    k = int(np.ceil(0.25 * active.size))
    assert code.sum() == k
    assert out[code].min() >= np.sort(out[active])[::-1][k - 1] - 1e-7
    assert out.sum() == pytest.approx(1.0, abs=1e-5)
    assert h.out["pose"][0] == pytest.approx(5.0 + 6 * 0.2, abs=0.05)
