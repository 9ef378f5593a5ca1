"""Unicycle kinematics and trajectories: noiseless odometry integrates back to the
trajectory; steps, grid nodes, loops and routes are where they should be."""
import math

import numpy as np
import pytest

from neurosim import BuildError, SpecError
from groups.io.world import robot as rb

DT = 0.1


def check_integrates_back(tr: rb.Trajectory, atol=1e-9):
    back = rb.integrate_odometry(tr.poses[0], tr.odometry, tr.dt)
    np.testing.assert_allclose(back, tr.poses, atol=atol)
    # and step by step with the scalar update the robot uses in closed loop
    x, y, th = tr.poses[0]
    for k in range(1, len(tr)):
        x, y, th = rb.unicycle_step(x, y, th, *tr.odometry[k], tr.dt)
    np.testing.assert_allclose((x, y, th), tr.poses[-1], atol=1e-9)


def test_arc_step_is_exact_on_a_circle():
    # v = 1 m/s, ω = 0.5 rad/s: a circle of radius 2 centred left of the start
    x, y, th = 0.0, 0.0, 0.0
    for _ in range(40):
        x, y, th = rb.unicycle_step(x, y, th, 1.0, 0.5, 0.25)
        assert math.hypot(x - 0.0, y - 2.0) == pytest.approx(2.0, abs=1e-12)
    # straight motion is the ω → 0 limit
    a = rb.unicycle_step(1.0, 2.0, 0.3, 0.7, 1e-12, 1.0)
    assert a[0] == pytest.approx(1.0 + 0.7 * math.cos(0.3)) and a[1] == pytest.approx(2.0 + 0.7 * math.sin(0.3))


def test_line_sweep_every_step():
    tr = rb.line((2.5, 0.6), (2.5, 5.4), 0.02, DT)      # the paper's 4.8 m line every 2 cm
    assert len(tr) == 241
    np.testing.assert_allclose(tr.poses[:, 0], 2.5)
    np.testing.assert_allclose(np.diff(tr.poses[:, 1]), 0.02, atol=1e-12)
    np.testing.assert_allclose(tr.poses[-1, :2], (2.5, 5.4), atol=1e-9)
    assert np.allclose(tr.poses[:, 2], math.pi / 2)
    assert np.allclose(tr.odometry[1:], [0.02 / DT, 0.0]) and np.all(tr.odometry[0] == 0)
    check_integrates_back(tr)
    tr = rb.line((0, 0), (1, 0), 0.3, DT)                # 1 m in steps of at most 0.3: 4 of 0.25
    assert len(tr) == 5 and np.allclose(np.diff(tr.poses[:, 0]), 0.25)


def test_grid_visits_every_node_once():
    tr = rb.grid(1.0, 1.0, 4.0, 5.0, 5, 5, DT)
    assert len(tr) == 25
    xs, ys = np.linspace(1, 4, 5), np.linspace(1, 5, 5)
    nodes = {(round(x, 9), round(y, 9)) for x in xs for y in ys}
    got = {(round(x, 9), round(y, 9)) for x, y in tr.poses[:, :2]}
    assert got == nodes
    check_integrates_back(tr)
    # serpentine: rows alternate east / west
    headings = np.mod(tr.poses[:, 2], 2 * math.pi)
    assert np.allclose(headings[:5], 0) and np.allclose(headings[5:10], math.pi)
    for kw in ((4.0, 1.0, 1.0, 5.0), (1.0, 5.0, 4.0, 1.0)):          # other corners / directions
        t2 = rb.grid(*kw, 3, 4, DT)
        check_integrates_back(t2)
        assert {(round(x, 9), round(y, 9)) for x, y in t2.poses[:, :2]} == {
            (round(x, 9), round(y, 9)) for x in np.linspace(kw[0], kw[2], 3) for y in np.linspace(kw[1], kw[3], 4)}
    assert len(rb.grid(0, 0, 0, 2, 1, 5, DT)) == 5


def test_loop_closes_and_repeats():
    tr = rb.loop((3.0, 3.0), 1.0, 0.1, DT, repeat=2)
    r = np.hypot(tr.poses[:, 0] - 3, tr.poses[:, 1] - 3)
    np.testing.assert_allclose(r, 1.0, atol=1e-9)
    np.testing.assert_allclose(tr.poses[-1, :2], tr.poses[0, :2], atol=1e-9)
    assert tr.poses[-1, 2] - tr.poses[0, 2] == pytest.approx(4 * math.pi)
    check_integrates_back(tr)
    cw = rb.loop((0, 0), 2.0, 0.2, DT, clockwise=True)
    assert cw.poses[-1, 2] - cw.poses[0, 2] == pytest.approx(-2 * math.pi)
    check_integrates_back(cw)


def test_route_turns_in_place_and_repeats():
    pts = [(0, 0), (2, 0), (2, 1), (0, 1)]
    tr = rb.route(pts, 0.25, math.radians(30), DT, closed=True, repeat=3)
    check_integrates_back(tr, atol=1e-8)
    # every waypoint is reached exactly, and the loop comes home
    for p in pts:
        assert np.min(np.hypot(*(tr.poses[:, :2] - p).T)) < 1e-9
    np.testing.assert_allclose(tr.poses[-1, :2], (0, 0), atol=1e-9)
    v, w = tr.odometry[1:].T
    assert np.all((v == 0) | (w == 0))                      # straight or turning in place
    assert np.max(np.abs(w)) * DT <= math.radians(30) + 1e-12
    # an open route repeated is driven back and forth
    op = rb.route([(0, 0), (3, 0)], 0.5, math.radians(45), DT, repeat=3)
    check_integrates_back(op)
    assert np.allclose(op.poses[-1, :2], (3, 0)) and np.any(np.abs(op.poses[:, 0]) < 1e-12)
    with pytest.raises(ValueError):
        rb.route([(1, 1)], 0.1, 0.1, DT)


def test_route_file(tmp_path):
    p = tmp_path / "r.csv"
    p.write_text("x,y\n# a comment\n0, 0\n1.5 0   # inline\n\n1.5;2\n")
    assert rb.read_route_file(p) == [(0, 0), (1.5, 0), (1.5, 2)]
    p.write_text("0, 0\n1, oops\n")
    with pytest.raises(SpecError, match=r"r\.csv:2: expected a waypoint"):
        rb.read_route_file(p)
    p.write_text("0 0\n")
    with pytest.raises(BuildError, match="at least 2 waypoints"):
        rb.read_route_file(p)
    with pytest.raises(BuildError, match="route file not found"):
        rb.read_route_file(tmp_path / "missing.csv")


def test_odometry_noise_and_bias():
    m = rb.OdometryModel(sigma_v=0.01, sigma_w=0.02, bias_v=0.005, bias_w=-0.01, scale=1.1)
    rng = np.random.default_rng(0)
    meas = np.array([m.measure(0.2, 0.1, rng) for _ in range(20000)])
    assert meas[:, 0].mean() == pytest.approx(1.1 * 0.2 + 0.005, abs=3e-4)
    assert meas[:, 1].mean() == pytest.approx(0.1 - 0.01, abs=6e-4)
    assert meas[:, 0].std() == pytest.approx(0.01, rel=0.05)
    assert meas[:, 1].std() == pytest.approx(0.02, rel=0.05)
    assert rb.OdometryModel().measure(0.3, -0.2, rng) == (0.3, -0.2)


def test_collisions():
    seg = np.array([[1.0, -1.0, 1.0, 1.0]])                  # a wall at x = 1
    circ = np.array([[0.0, 3.0, 0.5]])
    assert rb.blocked(seg, circ, (0, 0), (2, 0), 0.2)          # crosses the wall
    assert rb.blocked(seg, circ, (0, 0), (0.85, 0), 0.2)       # ends within the body radius
    assert not rb.blocked(seg, circ, (0, 0), (0.7, 0), 0.2)
    assert rb.blocked(seg, circ, (0, 1.0), (0, 2.4), 0.2)      # the cylinder
    assert not rb.blocked(seg, circ, (-1, 0), (-1, 5), 0.2)
