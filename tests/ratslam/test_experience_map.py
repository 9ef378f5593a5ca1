"""Experience map: relaxation kernel against the reference, relaxation of a
perturbed loop, experience creation and loop closure (OpenRatSLAM get_action)."""
import math

import numpy as np
import pytest

from groups.ratslam.experience_map import (CREATE_EDGE, CREATE_NODE, NO_ACTION, ExperienceMap, link_error,
                                           pc_distance, relax_kernel, relax_reference)
from neurosim.testing import drive


def _square_loop(n_side=5, side=10.0, drift=0.03, seed=0):
    """Experiences around a square driven with a heading drift; links hold the
    true odometric transforms; the closing link joins the last to the first."""
    n = 4 * n_side
    true = []
    for k in range(n):
        s, i = divmod(k, n_side)
        th = s * math.pi / 2
        base = [(0, 0), (side, 0), (side, side), (0, side)][s]
        step = side / n_side * i
        true.append((base[0] + step * math.cos(th), base[1] + step * math.sin(th), th))
    true = np.array(true)
    frm = np.arange(n)
    to = (frm + 1) % n
    rel = true[to] - true[frm]
    d = np.hypot(rel[:, 0], rel[:, 1])
    heading = np.array([math.atan2(r[1], r[0]) for r in rel]) - true[frm, 2]
    facing = (true[to, 2] - true[frm, 2] + math.pi) % (2 * math.pi) - math.pi
    heading = (heading + math.pi) % (2 * math.pi) - math.pi
    # the estimate: dead reckoning along the chain with a heading drift
    est = np.zeros_like(true)
    for k in range(1, n):
        a = k - 1
        th = est[a, 2] + drift
        est[k, 0] = est[a, 0] + d[a] * math.cos(th + heading[a])
        est[k, 1] = est[a, 1] + d[a] * math.sin(th + heading[a])
        est[k, 2] = th + facing[a]
    return true, est, frm, to, d, heading, facing


def test_relax_kernel_matches_reference():
    _, est, frm, to, d, h, f = _square_loop()
    order = np.argsort(frm, kind="stable")
    x, y, th = est[:, 0].copy(), est[:, 1].copy(), est[:, 2].copy()
    relax_kernel(x, y, th, frm, to, d, h, f, order, len(frm), 7, 0.5)
    xr, yr, tr = relax_reference(est[:, 0], est[:, 1], est[:, 2], frm, to, d, h, f, order, 7, 0.5)
    np.testing.assert_allclose(x, xr, atol=1e-12)
    np.testing.assert_allclose(y, yr, atol=1e-12)
    np.testing.assert_allclose(th, tr, atol=1e-12)


def test_relaxation_reduces_error_of_perturbed_loop():
    true, est, frm, to, d, h, f = _square_loop()
    order = np.argsort(frm, kind="stable")
    x, y, th = est[:, 0].copy(), est[:, 1].copy(), est[:, 2].copy()
    e0 = link_error(x, y, th, frm, to, d, h, f)[0]
    gap0 = math.hypot(x[0] - x[-1] - d[-1] * math.cos(th[-1] + h[-1]), y[0] - y[-1] - d[-1] * math.sin(th[-1] + h[-1]))
    assert gap0 > 1.0                                  # the drift leaves the loop open
    relax_kernel(x, y, th, frm, to, d, h, f, order, len(frm), 200, 0.5)
    e1 = link_error(x, y, th, frm, to, d, h, f)[0]
    assert e1.max() < 0.05 * e0.max()
    # the relaxed map has the square's shape: after a rigid alignment it is close to the truth
    from neurosim.eval import trajectory_error
    assert trajectory_error(np.c_[x, y], true)["rmse"] < 0.1 * trajectory_error(est, true)["rmse"]


def test_pc_distance_wraps():
    assert pc_distance([0.5, 29.5, 35.5], np.array([[29.5, 0.5, 0.5]]), 30, 36)[0] == pytest.approx(math.sqrt(3))


def _em(**params):
    return drive(ExperienceMap, {"max_experiences": 200, "max_links": 400, **params},
                 {"odometry": [np.zeros(2, np.float32)], "pose": [np.zeros(3, np.float32)],
                  "template": [np.array([0], np.int64)]})


def test_new_experiences_and_loop_closure():
    h = _em()
    g = h.group
    # drive 1 m per step east, the pose cells moving 2 cells per step; new template each step
    for k in range(10):
        h.feed("odometry", np.array([1.0, 0.0], np.float32))
        h.feed("pose", np.array([2.0 * k % 30, 5, 0], np.float32))
        h.feed("template", np.array([k], np.int64))
        h.step()
        assert g.out["action"][0] == CREATE_NODE
    assert g.out["count"][0] == 10 and g.out["count"][1] == 9
    np.testing.assert_allclose(g.map()["x"], np.arange(10) - 0.0 * 1, atol=1e-9)
    # template 2 seen again with the pose cells at its experience's pose (relocalised):
    # a link from the current experience (9) to experience 2 — a loop closure
    h.feed("odometry", np.array([0.5, 0.0], np.float32))
    h.feed("pose", np.array([4.0, 5, 0], np.float32))
    h.feed("template", np.array([2], np.int64))
    h.step()
    assert g.out["action"][0] == CREATE_EDGE
    assert g.out["current"][0] == 2 and g.out["count"][1] == 10
    m = g.map()
    assert (m["from"][-1], m["to"][-1]) == (9, 2)
    assert m["x"][9] - m["x"][2] < 9.0                 # relaxation pulled the ends together
    # the same template, pose cells still there: nothing happens
    h.step()
    assert g.out["action"][0] == NO_ACTION


def test_known_template_far_in_pose_cells_makes_new_experience():
    h = _em()
    g = h.group
    for k in range(3):
        h.feed("pose", np.array([k * 3.0, 0, 0], np.float32))
        h.feed("template", np.array([k], np.int64))
        h.step()
    h.feed("pose", np.array([20.0, 10, 0], np.float32))     # template 0 but the packet is elsewhere
    h.feed("template", np.array([0], np.int64))
    h.step()
    assert g.out["action"][0] == CREATE_NODE and g.out["count"][0] == 4


@pytest.mark.data
def test_relaxation_on_newcollege_graph_reduces_link_error(shared_data):
    """The real New College pose graph (odometry chain + bag-of-words loop edges,
    some wrong): relaxing the experience-map way lowers the median link residual
    of the loop edges from about 5 m to centimetres (most loops agree; the wrong
    ones keep a residual), spreading a small error over the chain."""
    from groups.io.datasets.g2o import chain_poses, read_g2o
    path = shared_data / "pose_graphs" / "NewCollege" / "NewCollege_odometry_bow_tr.g2o"
    g = read_g2o(path)
    poses = chain_poses(g)
    a, b = g.index_of(g.edge_from), g.index_of(g.edge_to)
    keep = a != b
    loop = (g.edge_to != g.edge_from + 1)[keep]
    a, b, meas = a[keep], b[keep], g.measurement[keep]
    d = np.hypot(meas[:, 0], meas[:, 1])
    heading = np.arctan2(meas[:, 1], meas[:, 0])
    facing = meas[:, 2]
    order = np.argsort(a, kind="stable")
    x, y, th = poses[:, 0].copy(), poses[:, 1].copy(), poses[:, 2].copy()
    e0 = link_error(x, y, th, a, b, d, heading, facing)[0]
    relax_kernel(x, y, th, a, b, d, heading, facing, order, len(a), 20, 0.5)
    e1 = link_error(x, y, th, a, b, d, heading, facing)[0]
    assert np.median(e0[loop]) > 2.0
    assert np.median(e1[loop]) < 0.05
    assert np.mean(e1[loop]) < 0.3 * np.mean(e0[loop])
    assert np.median(e1[~loop]) < 0.05


def test_kernel_wrap_is_the_modulo_bit_for_bit():
    """The relaxation's wrap skips the modulo where it is the identity: the same
    bits as (a + π) mod 2π − π, at the edges and far out."""
    from groups.ratslam.experience_map import _wrap
    rng = np.random.default_rng(0)
    edge = [math.pi, -math.pi, np.nextafter(math.pi, 0), np.nextafter(-math.pi, 0), np.nextafter(math.pi, 4),
            0.0, -0.0, 2 * math.pi, -2 * math.pi, 3 * math.pi, 1e300, -1e300]
    for a in edge + list(rng.normal(0, 10, 2000)) + list(rng.uniform(-math.pi, math.pi, 2000)):
        assert _wrap(float(a)) == wrap_pi_py(float(a)), a


def wrap_pi_py(a):
    return (a + math.pi) % (2 * math.pi) - math.pi
