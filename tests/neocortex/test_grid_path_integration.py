"""Path integration of the grid-cell network (issue 19, item 4): on odometry alone
the decoded pose of ``entorhinal.grid_cells`` stays within its cell resolution
(0.5 m cells, 100 per axis: a 50 m torus) of dead reckoning of the same
odometry, on any route — straight at any angle to the grid axes, circles,
smooth curves of varying speed — and on the real TUC corridor odometry with its
frame rotated by 10°, 30° and 45°.

Before the fix (fractional shifts split trilinearly between cells, layers moved
along their fixed orientations l·20°) the same checks failed by metres (largest
distance on the torus): 1.4 m on a 60 m straight line along the x axis (the
cut-off trimmed the split's small shares, so the packet lagged), 7.8–14.3 m on
the lines at 10°–77° (a heading between two layers split the packet into two
moving 20° apart, the decode following the stronger), 28 m on the circle and
32 m on the curve (turns below one layer were lost), 34–35 m — half the torus'
diagonal — on the rotated corridor. After: 1e-11 m (float rounding)."""
import math

import numpy as np
import pytest

from groups.entorhinal.attractor import GridCellNetwork
from groups.entorhinal.grid_cells import GridCells
from neurosim.testing import drive

SHAPE = (100, 100, 18)            # the paper's GCN (section IV-B)
CELL = 0.5                        # m: the cell resolution
TORUS = SHAPE[0] * CELL           # 50 m: the decoded pose wraps around
LAYER = 2 * math.pi / SHAPE[2]    # 20°


def dead_reckoning(motion, pose0):
    """Unicycle dead reckoning in the GCN's order (translation in the robot frame,
    then the turn: section IV-B's move): x += R(θ)·(x′, y′); θ += θ′."""
    x, y, th = (float(v) for v in pose0)
    out = np.zeros((len(motion), 3))
    for k, (a, b, c) in enumerate(np.asarray(motion, np.float64)):
        x += a * math.cos(th) - b * math.sin(th)
        y += a * math.sin(th) + b * math.cos(th)
        th += c
        out[k] = x, y, th
    return out


def torus_errors(dec, ref):
    """Distance (m) between decoded and reference positions on the 50 m torus, and
    heading difference (rad, wrapped)."""
    d = (dec[:, :2] - ref[:, :2] + TORUS / 2) % TORUS - TORUS / 2
    dth = np.angle(np.exp(1j * (dec[:, 2] - ref[:, 2])))
    return np.hypot(*d.T), np.abs(dth)


def group_decode(motion, pose0):
    """The group fed ``motion`` rows ((Δs, Δθ) or (x′, y′, θ′)), its ``pose`` after
    every step; started at ``pose0`` (m, m, rad)."""
    start = [pose0[0] / CELL, pose0[1] / CELL, (pose0[2] % (2 * math.pi)) / LAYER]
    m = np.zeros(motion.shape[1], np.float32)
    h = drive(GridCells, {"start": start, "cell_size": [CELL, CELL]}, {"motion": [m]}, size=SHAPE)
    dec = np.zeros((len(motion), 3))
    for k, row in enumerate(motion):
        m[:] = row                                   # (the harness reads the array in place)
        h.step()
        dec[k] = h.out["pose"]
    return dec, h.group


def _as_fed(motion):
    """The motion as the group sees it: float32, (Δs, Δθ) → (Δs, 0, Δθ)."""
    m = np.asarray(motion, np.float32).astype(np.float64)
    return np.stack([m[:, 0], np.zeros(len(m)), m[:, 1]], 1) if m.shape[1] == 2 else m


def _routes():
    n = 1200
    out = {f"straight_{deg}deg": (np.tile([0.05, 0.0], (n, 1)), (20.0, 30.0, math.radians(deg)))
           for deg in (0, 10, 30, 45, 77)}
    out["straight_30deg_lateral_drift"] = (np.tile([0.04, 0.015, 0.0], (n, 1)), (20.0, 30.0, math.radians(30)))
    out["circle_r8m"] = (np.tile([0.05, 0.05 / 8.0], (n, 1)), (25.0, 25.0, 0.3))
    rng = np.random.default_rng(1)
    w = np.convolve(rng.normal(0.0, 1.0, n + 200), np.ones(100) / 100, "same")[100:100 + n]
    v = np.convolve(rng.random(n + 40), np.ones(40) / 40, "same")[20:20 + n]
    ds = 0.01 + 0.6 * (v - v.min()) / (v.max() - v.min())       # 0.01–0.61 m a step: shifts above one cell
    out["smooth_curve_varying_speed"] = (np.stack([ds, 0.03 * w / np.abs(w).max()], 1), (10.0, 40.0, 2.0))
    return out


ROUTES = _routes()


@pytest.mark.parametrize("name", list(ROUTES))
def test_odometry_only_decode_follows_dead_reckoning(name):
    """Every step of a 60 m route (more than one turn of the torus)."""
    motion, pose0 = ROUTES[name]
    dec, g = group_decode(motion, pose0)
    dr = dead_reckoning(_as_fed(motion), pose0)
    e, eth = torus_errors(dec, dr)
    assert e.max() < CELL, f"{name}: decode {e.max():.2f} m from dead reckoning (step {np.argmax(e)})"
    assert eth.max() < LAYER / 2, f"{name}: heading {math.degrees(eth.max()):.1f}° from dead reckoning"
    assert g.net.reseeds == 0 and g.net.kept_strongest == 0


def test_two_moves_before_the_dynamics_both_move_the_packet():
    """move → move → dynamics moves the packet by both motions (the second moves
    what the first left in the work buffer)."""
    g = GridCellNetwork((40, 40, 12), (0.5, 0.5))
    g.reset((10.0, 10.0, 1.5))
    g.move(0.8, 0.0, 0.2)
    g.move(1.1, 0.3, 0.0)
    g.run_dynamics()
    ref = dead_reckoning([(0.8, 0.0, 0.2), (1.1, 0.3, 0.0)], (5.0, 5.0, 1.5 * 2 * math.pi / 12))[-1]
    np.testing.assert_allclose(g.decode(), ref, atol=1e-9)


def test_each_layer_moves_along_its_own_orientation():
    """Conjunctive cells (section IV-B): activity in layers of different orientations
    — two heading hypotheses — moves in different directions, each along its
    layer's orientation (including the carried sub-layer remainder)."""
    shape = (60, 60, 18)
    g = GridCellNetwork(shape, (0.5, 0.5), inhibition=0.0)
    g.reset((20.0, 20.0, 0.25))                      # heading 5°
    other = np.ravel_multi_index((20, 20, 4), shape)  # and 85°
    g.inject_energy(1.0, other)
    g.run_dynamics()
    for _ in range(40):
        g.step((0.1, 0.0, 0.0))                      # 4 m
    a = g.activity()
    cells = np.argwhere(a > 0)
    assert len(cells) == 2
    got = {int(l): (i + g.frac_xy[l, 0], j + g.frac_xy[l, 1]) for i, j, l in cells}
    for l in (0, 4):
        h = (l + 0.25) * LAYER
        np.testing.assert_allclose(got[l], (20 + 8 * math.cos(h), 20 + 8 * math.sin(h)), atol=1e-9)


@pytest.mark.slow
@pytest.mark.data
@pytest.mark.parametrize("rotation", [10, 30, 45])
def test_tuc_corridor_rotated_decode_follows_dead_reckoning(shared_data, rotation):
    """The whole TUC corridor log (22,692 rows, 883 m of wheel odometry) with its
    frame rotated (the start heading turned, the odometry the same): the group's
    decoded pose stays within a cell of dead reckoning at every row, and so, as
    a tracked trajectory, as far from the (rotated) ground truth as dead reckoning
    is. Before: 17–18 m (torus mean) from dead reckoning; tracked, 6.6, 45.8 and
    47.2 m (mean) from the ground truth where dead reckoning is 65.4 m."""
    from groups.io.datasets.tuc import read_tuc_log
    d = shared_data / "tuc_corridor"
    log = read_tuc_log(d / "Corridor_Input.txt", d / "Corridor_GT.txt")
    s, th = log.integrals()
    delta = np.zeros((len(s), 2))
    delta[1:, 0] = np.diff(s)
    delta[1:, 1] = np.diff(th)                       # io.tuc_log's ``delta`` at every: 1
    gt = log.gt_pose_at(log.odom_t)
    a = math.radians(rotation)
    rot = np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])
    pose0 = (25.0, 25.0, gt[0, 2] + a)
    gt_xy = np.asarray(pose0[:2]) + (gt[:, :2] - gt[0, :2]) @ rot.T
    dec, g = group_decode(delta, pose0)
    dr = dead_reckoning(_as_fed(delta), pose0)
    e, eth = torus_errors(dec, dr)
    assert e.max() < CELL, f"rotated {rotation}°: decode {e.max():.2f} m from dead reckoning (row {np.argmax(e)})"
    assert eth.max() < LAYER / 2
    steps = (np.diff(dec[:, :2], axis=0) + TORUS / 2) % TORUS - TORUS / 2
    track = dec[0, :2] + np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)])
    e_track = np.hypot(*(track - gt_xy).T).mean()
    e_dr = np.hypot(*(dr[:, :2] - gt_xy).T).mean()
    assert abs(e_track - e_dr) < CELL, f"tracked {e_track:.2f} m from the ground truth, dead reckoning {e_dr:.2f} m"
