"""Pose cells: the packet-box attractor against the dense FFT reference, path
integration against np.roll, the population vector, energy injection (eq. 12)."""
import math

import numpy as np
import pytest

from groups.ratslam.pose_cells import (PoseCells, attractor_kernel, attractor_reference, find_best_kernel,
                                       find_best_reference, gaussian_1d, gaussian_3d, path_integration_kernel,
                                       path_integration_reference, pose_step_kernel, work_buffer)
from neurosim.testing import drive

DIMS = (30, 30, 36)


def _packet(centre, dims=DIMS, spread=1.5, seed=0):
    rng = np.random.default_rng(seed)
    P = np.zeros(dims)
    idx = np.indices((7, 7, 7)).reshape(3, -1).T - 3
    for d in idx:
        P[tuple((np.array(centre) + d) % dims)] = math.exp(-(d ** 2).sum() / (2 * spread ** 2)) * rng.uniform(0.5, 1)
    return P / P.sum()


def _attract(P):
    bufs = [work_buffer(P.shape) for _ in range(3)]
    Q = P.copy()
    attractor_kernel(Q, gaussian_1d(7, 1.0), gaussian_1d(5, 2.0), 0.00002, *bufs)
    return Q


def test_separable_kernel_is_openratslam_3d():
    w = gaussian_1d(7, 1.0)
    np.testing.assert_allclose(np.einsum("i,j,k->ijk", w, w, w), gaussian_3d(7, 1.0), rtol=1e-12)


@pytest.mark.slow
@pytest.mark.parametrize("centre", [(15, 15, 18), (0, 29, 35), (1, 14, 0)])   # interior and across the wraps
def test_attractor_box_equals_dense(centre):
    P = _packet(centre)
    np.testing.assert_allclose(_attract(P), attractor_reference(P, 7, 1.0, 5, 2.0, 0.00002), atol=1e-12)


def test_attractor_two_packets_equals_dense():
    P = _packet((3, 3, 3)) + 0.5 * _packet((20, 25, 30), seed=1)
    P /= P.sum()
    np.testing.assert_allclose(_attract(P), attractor_reference(P, 7, 1.0, 5, 2.0, 0.00002), atol=1e-12)


def test_attractor_keeps_a_stable_packet():
    P = np.zeros(DIMS)
    P[10, 12, 5] = 1.0
    for _ in range(50):
        P = _attract(P)
    assert P.sum() == pytest.approx(1.0)
    assert np.unravel_index(np.argmax(P), DIMS) == (10, 12, 5)
    assert np.count_nonzero(P) < 7 ** 3          # compact: the inhibition keeps it inside the kernel


@pytest.mark.slow
@pytest.mark.parametrize("v,w", [(0.37, 0.0), (2.6, 0.0), (-1.3, 0.0), (0.0, 2.4), (0.8, -0.7)])
def test_path_integration_kernel_matches_reference(v, w):
    P = _packet((5, 28, 7))
    Q = P.copy()
    path_integration_kernel(Q, np.zeros(DIMS), v, w)
    np.testing.assert_allclose(Q, path_integration_reference(P, v, w), atol=1e-13)
    assert Q.sum() == pytest.approx(1.0)


def test_path_integration_moves_packet_by_commanded_amount():
    """A packet heading θ = 40° (layer 4 of 36) driven 10 steps at 0.7 cells/step
    ends 7 cells along (cos 40°, sin 40°); a turn of 3.5 layers rotates it."""
    h = drive(PoseCells, {"cell_size": 2.0, "dt": 0.5}, {"odometry": [np.zeros(2, np.float32)]})
    g = h.group
    g.cells[...] = 0
    g.cells[10, 10, 4] = 1.0
    h.step(30)                                  # settle into the attractor's packet shape
    x0, y0, t0 = g.out["pose"].astype(float)
    assert (x0, y0, t0) == pytest.approx((10, 10, 4), abs=1e-6)
    v = 0.7 * 2.0 / 0.5                         # m/s giving 0.7 cells per step
    h.feed("odometry", np.array([v, 0.0], np.float32))
    h.step(10)
    x1, y1, t1 = g.out["pose"].astype(float)
    th = 2 * math.pi * 4 / 36
    assert x1 - x0 == pytest.approx(7 * math.cos(th), abs=0.15)
    assert y1 - y0 == pytest.approx(7 * math.sin(th), abs=0.15)
    assert t1 == pytest.approx(4, abs=0.05)
    w = 3.5 * (2 * math.pi / 36) / 0.5          # rad/s giving 3.5 layers per step
    h.feed("odometry", np.array([0.0, w], np.float32))
    h.step(1)
    assert g.out["pose"][2] == pytest.approx(7.5, abs=0.15)


def test_find_best_matches_reference_across_wrap():
    P = _packet((29, 0, 35), seed=3)
    got = find_best_kernel(P, 3)
    ref = find_best_reference(P, 3)
    for a, b, d in zip(got, ref, DIMS):
        assert min(abs(a - b), d - abs(a - b)) < 1e-9
    assert min(abs(got[0] - 29), 30 - abs(got[0] - 29)) < 0.5     # near the max, wrapped


def test_injection_energy_decay_bookkeeping():
    """Eq. 12 with OpenRatSLAM's decay: a template re-seen on consecutive steps
    injects ε(30 − e^{1.2·d})/30 at its stored pose with d = 1, then 2 (the decay
    never falls below δ_a = 1), then
    nothing (the exponential passes 30)."""
    h = drive(PoseCells, {"recent": 0}, {"odometry": [np.zeros(2, np.float32)],
                                        "template": [np.array([0], np.int64)]})
    g = h.group
    h.step()                                   # template 0 stored at the start pose (15, 15, 0)
    assert tuple(g.vt_pose[0]) == (15, 15, 0)
    g.cells[...] = 0
    g.cells[3, 25, 20] = 1.0                   # kidnap
    h.feed("template", np.array([1], np.int64))
    h.step(5)
    h.feed("template", np.array([0], np.int64))
    energies = []
    for _ in range(4):
        h.step()
        energies.append(float(g.out["energy"][0]))
    e = lambda d: 0.15 * (30 - math.exp(1.2 * d)) / 30
    assert energies == pytest.approx([e(1.0), e(2.0), 0.0, 0.0], rel=1e-6)
    assert g.vt_decay[0] == pytest.approx(4.0 - 3 * 0.05)


def test_injection_sequence_relocalises():
    """A sequence of known templates along a path pulls the packet back (the
    usual RatSLAM relocalisation: each new template restarts the injection)."""
    h = drive(PoseCells, {"recent": 0}, {"odometry": [np.zeros(2, np.float32)],
                                        "template": [np.array([0], np.int64)]})
    g = h.group
    for k in range(20):                        # learn 20 templates while standing still
        h.feed("template", np.array([k], np.int64))
        h.step()
    g.cells[...] = 0
    g.cells[3, 25, 20] = 1.0
    for k in range(20):
        h.feed("template", np.array([k], np.int64))
        h.step()
    assert np.unravel_index(np.argmax(g.cells), DIMS) == (15, 15, 0)


def test_attractor_whole_theta_axis_equals_dense():
    """Activity spread over every θ layer: the box wraps the whole θ axis (the
    circular branch of the convolutions and of the θ padding)."""
    P = np.zeros(DIMS)
    rng = np.random.default_rng(7)
    P[12:15, 4:7, :] = rng.uniform(0.1, 1.0, (3, 3, DIMS[2]))
    P[0, 29, 3] = 0.2                                      # and one cell across the x, y wraps
    P /= P.sum()
    np.testing.assert_allclose(_attract(P), attractor_reference(P, 7, 1.0, 5, 2.0, 0.00002), atol=1e-12)


def test_pose_step_kernel_is_the_three_kernels():
    """The fused step (attractor, path integration and arg-max inside the packet's
    box) gives bit for bit the separate kernels, over steps with
    injections far from the packet (several packets, boxes across the wraps)."""
    we, wi = gaussian_1d(7, 1.0), gaussian_1d(5, 2.0)
    rng = np.random.default_rng(3)
    A = np.zeros(DIMS)
    A[28, 1, 34] = 1.0
    B = A.copy()
    bufs_a = [work_buffer(DIMS) for _ in range(3)]
    bufs_b = [work_buffer(DIMS) for _ in range(3)]
    tmp, tmp_a = np.zeros(DIMS), np.zeros(DIMS)
    box = np.zeros(6, np.int64)
    idx = [np.zeros(d, np.int64) for d in DIMS]
    occ = [np.zeros(d, np.bool_) for d in DIMS]
    wrap = np.zeros((4, max(DIMS)), np.int64)
    pv = np.zeros((3, max(DIMS)))
    for step in range(120):
        if step % 15 == 7:
            c = tuple(int(rng.integers(0, d)) for d in DIMS)
            A[c] += 0.1
            B[c] += 0.1
        v, w = float(rng.normal(0.6, 1.2)), float(rng.normal(0, 1.5))
        attractor_kernel(A, we, wi, 0.00002, *bufs_a)
        path_integration_kernel(A, tmp_a, v, w)
        best_a = find_best_kernel(A, 3)
        _, x, y, t = pose_step_kernel(B, we, wi, 0.00002, *bufs_b, tmp, v, w, 3, box, *idx, *occ, wrap, pv)
        assert np.array_equal(A, B), step
        assert (x, y, t) == best_a
        assert not tmp.any()                               # the work array is left zero
    ref = attractor_reference(B, 7, 1.0, 5, 2.0, 0.00002)  # and the attractor still matches the dense one
    attractor_kernel(B, we, wi, 0.00002, *bufs_b)
    np.testing.assert_allclose(B, ref, atol=1e-12)
