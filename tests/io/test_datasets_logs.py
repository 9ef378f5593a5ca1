"""Log sources on the real data: io.tuc_log (odometry, loop proposals, ground truth
in time), io.sussex_route (positions, IMU heading, odometry), io.g2o (counts,
chain, loops) — and each one's rejection of truncated copies written to tmp_path.

Figures measured on the staged data and asserted below:
- TUC corridor: distance over 5-s windows, ground truth vs ∫v dt, best at lag 0.0 s
  (r = 0.993); dead reckoning within 0.7 m of the ground truth after 120 s;
- Sussex 2020-11-04/1: odometry (position steps + IMU turn rate) dead-reckons the
  59 m route to within 2.0 m; IMU heading offset to the travel direction −41°;
- New College: 12 816 vertices, 12 815 odometry edges, 641 loop edges, 9 self-edges.
"""
import numpy as np
import pytest

from groups.io.datasets.g2o import G2OGraph, chain_poses, read_g2o, se2_between
from groups.io.datasets.ground_truth import loop_truth
from groups.io.datasets.kinematics import integrate_increments, wrap_angle
from groups.io.datasets.sussex import SussexRouteSource, read_sussex_route
from groups.io.datasets.tuc import TUCLogSource, loop_table, read_tuc_log
from neurosim import BuildError
from neurosim.testing import make_group


def build(cls, **params):
    """The source built and bound by neurosim.testing (not stepped)."""
    return make_group(cls, params)


def run(g):
    """Every output of the source, stacked over its steps to the end."""
    return g.play()


pytestmark = pytest.mark.data


# -------------------------------------------------------------------- TUC
@pytest.fixture(scope="module")
def tuc(shared_data):
    d = shared_data / "tuc_corridor"
    return read_tuc_log(d / "Corridor_Input.txt", d / "Corridor_GT.txt")


def test_tuc_counts_and_spans(tuc):
    assert len(tuc.odom_t) == 22692 and len(tuc.loop_t1) == 10019 and len(tuc.gt_t) == 11346
    assert tuc.odom_t[-1] == pytest.approx(2269.19, abs=0.01) and tuc.gt_t[-1] == 2269.0
    np.testing.assert_allclose(np.diff(tuc.odom_t), 0.1, atol=1e-3)
    assert (tuc.loop_t1 > tuc.loop_t2).all()                 # current time, earlier time
    path = np.hypot(*np.diff(tuc.gt_xy, axis=0).T).sum()
    assert path == pytest.approx(864, abs=2)                 # SOURCE.txt: path 864 m


def test_tuc_ground_truth_and_odometry_line_up_in_time(tuc):
    s, _ = tuc.integrals()
    gs = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(tuc.gt_xy, axis=0).T))])
    w = 25                                                   # 5-s windows of the 5 Hz ground truth
    lags = np.arange(-2.0, 2.01, 0.1)
    r = [np.corrcoef(np.diff(np.interp(tuc.gt_t, tuc.odom_t + lag, s)[::w]), np.diff(gs[::w]))[0, 1]
         for lag in lags]
    best = lags[int(np.argmax(r))]
    assert abs(best) <= 0.15, f"odometry and ground truth are {best:.1f} s apart"
    assert max(r) > 0.99
    # dead reckoning from the first ground-truth pose stays close for the first two minutes
    g = build(TUCLogSource, range=[0, 1201])
    out = run(g)
    est = integrate_increments(out["delta"].astype(np.float64), out["pose"][0].astype(np.float64))
    err = np.hypot(*(est[:, :2] - out["pose"][:, :2]).T)
    assert err.max() < 1.0                                   # measured 0.69 m over ~45 m
    np.testing.assert_allclose(out["timestamp"][:, 0], tuc.odom_t[:1201])


@pytest.mark.slow
def test_tuc_loop_proposals_per_step(tuc):
    g = build(TUCLogSource)
    out = run(g)
    assert out["n_loops"].sum() == len(tuc.loop_t1)          # every proposal reaches a step
    k = int(np.argmax(out["n_loops"][:, 0]))
    rows = out["loops"][k, : out["n_loops"][k, 0]]
    assert (np.diff(rows[:, 1]) <= 0).all()                  # best similarity first
    t = out["timestamp"][:, 0]
    assert (t[rows[:, 2].astype(int)] <= t[k]).all()         # earlier steps
    np.testing.assert_allclose(t[rows[:, 2].astype(int)], rows[:, 0], atol=0.051)
    assert (out["loops"][k, out["n_loops"][k, 0]:, [0, 2]] == -1).all()          # padding
    # about a third of the proposals are true within 2 m (the front end is fooled by the corridor)
    frac = loop_truth(tuc.loop_t1, tuc.loop_t2, tuc.gt_t, tuc.gt_xy, 2.0).mean()
    assert 0.2 < frac < 0.5


def test_loop_table_with_selection():
    step_t = np.array([1.0, 2.0, 3.0])
    table, n = loop_table(step_t, 0.5, [0.7, 1.5, 1.6, 3.0, 3.5], [0.1, 1.0, 0.9, 2.1, 1.0],
                          [0.5, 0.2, 0.9, 0.4, 0.3], None)
    assert n.tolist() == [1, 2, 1]
    assert table[1, :, 1].tolist() == pytest.approx([0.9, 0.2])
    assert table[1, :, 2].tolist() == [0, 0] and table[0, 0, 2] == -1 and table[2, 0, 2] == 1


@pytest.mark.slow
def test_tuc_rejects_truncated_files(shared_data, tmp_path):
    d = shared_data / "tuc_corridor"
    data = (d / "Corridor_Input.txt").read_bytes()
    gt = tmp_path / "Corridor_GT.txt"
    gt.write_bytes((d / "Corridor_GT.txt").read_bytes())
    inp = tmp_path / "Corridor_Input.txt"
    inp.write_bytes(data[: int(len(data) * 0.9)])            # cut inside the loop lines
    with pytest.raises(BuildError, match=r"Corridor_Input\.txt:\d+: the file is truncated.*loop t1 t2"):
        build(TUCLogSource, input=str(inp))
    inp.write_bytes(data[: data.rfind(b"\n", 0, len(data) // 3) + 1])   # whole lines, odometry only
    with pytest.raises(BuildError, match=r"Corridor_Input\.txt: the ground truth covers 0\.0–2269\.0 s but "
                                         r"the odometry 0\.0–\d+\.\d s .*truncated"):
        build(TUCLogSource, input=str(inp))
    inp.write_bytes(data)
    g = gt.read_bytes()
    gt.write_bytes(g[: len(g) // 2 + 7])
    with pytest.raises(BuildError, match=r"Corridor_GT\.txt"):
        build(TUCLogSource, input=str(inp))


# ----------------------------------------------------------------- Sussex
def test_sussex_route_odometry_and_compass(shared_data):
    g = build(SussexRouteSource, date="2020-11-04", run=1)
    out = run(g)
    assert g.length() == 480 and out["gps_quality"].min() == 4
    assert g.origin == (704000.0, 5638000.0)
    np.testing.assert_allclose(np.diff(out["timestamp"][:, 0]), 0.2, atol=0.01)
    path = out["delta"][:, 0].sum()
    assert path == pytest.approx(59.2, abs=0.5)
    # dead reckoning from the first moving sample, with the IMU turn rate
    k = int(np.argmax(out["odometry"][:, 0] > 0.5))
    est = integrate_increments(out["delta"][k + 1:].astype(np.float64), out["pose"][k].astype(np.float64))
    err = np.hypot(*(est[:, :2] - out["pose"][k + 1:, :2]).T)
    assert err.max() < 3.0                                    # measured 2.0 m over 59 m
    # the IMU heading is relative (starts at 0): the per-run offset is estimated
    assert g.route.heading[0] == pytest.approx(359.9375)
    assert g.heading_offset_deg == pytest.approx(-41, abs=3)
    moving = out["odometry"][:, 0] > 0.4
    dev = np.degrees(wrap_angle(out["compass"][moving, 0] - out["pose"][moving, 2]))
    assert np.median(np.abs(dev)) < 5                         # compass ≈ direction of travel


def test_sussex_heading_glitch_is_caught(shared_data):
    g = build(SussexRouteSource, date="2020-11-04", run=8)
    assert g.glitches.tolist() == [209]                       # −142° in 0.2 s
    assert np.abs(run(g)["odometry"][:, 1]).max() < np.pi


def test_sussex_rejects_truncated_files(shared_data, tmp_path):
    src = shared_data / "sussex_routes" / "2020-11-05" / "unwrapped_dataset2" / "database_entries.csv"
    data = src.read_bytes()
    p = tmp_path / "database_entries.csv"
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(BuildError, match=r"database_entries\.csv:\d+: the file is truncated.*expected 10"):
        build(SussexRouteSource, path=str(p))
    p.write_bytes(data[:120])                                 # the header and a piece of row 1
    with pytest.raises(BuildError, match=r"database_entries\.csv:2: the file is truncated"):
        read_sussex_route(p)
    p.write_bytes(data[: data.index(b"\n") + 1])
    with pytest.raises(BuildError, match=r"database_entries\.csv: 0 data row"):
        read_sussex_route(p)
    with pytest.raises(BuildError, match="unwrapped_dataset99"):
        build(SussexRouteSource, run=99)


# -------------------------------------------------------------------- g2o
@pytest.fixture(scope="module")
def new_college(shared_data):
    return shared_data / "pose_graphs" / "NewCollege" / "NewCollege_odometry_bow_tr.g2o"


def test_g2o_counts_match_the_file(new_college):
    g = read_g2o(new_college)
    lines = new_college.read_text().splitlines()
    n_v = sum(1 for s in lines if s.startswith("VERTEX_SE2"))
    n_e = sum(1 for s in lines if s.startswith("EDGE_SE2"))
    assert len(g.ids) == n_v == 12816
    assert len(g.edge_from) == n_e == 13465
    assert g.is_odometry.sum() == 12815 and g.is_loop.sum() == 641 and g.is_self.sum() == 9
    assert (np.abs(g.edge_from - g.edge_to)[g.is_loop] >= 50).sum() == 633
    np.testing.assert_allclose(g.information[0], np.diag([4500.0, 4500.0, 45000.0]))
    # the initial guesses are the composed odometry
    np.testing.assert_allclose(chain_poses(g)[:, :2], g.poses[:, :2], atol=1e-4)


@pytest.mark.slow
def test_g2o_source_steps_and_loops(new_college):
    g = build(G2OGraph)
    out = run(g)
    assert g.length() == 12816 and out["n_loops"].sum() == 641
    k = int(np.flatnonzero(out["n_loops"][:, 0])[0])
    j = int(out["loops"][k, 0, 0])
    assert j < k
    graph = g.graph
    # a loop edge's measurement is between the two vertices (in the earlier one's frame)
    e = int(np.flatnonzero(graph.is_loop & ((graph.edge_from == k) | (graph.edge_to == k)))[0])
    rel = graph.measurement[e] if graph.edge_from[e] == j else se2_between(graph.measurement[e], np.zeros(3))
    np.testing.assert_allclose(out["loops"][k, 0, 1:], rel, atol=1e-5)
    np.testing.assert_allclose(out["edge"][1:], graph.measurement[graph.is_odometry], atol=1e-6)
    # every 10th vertex: the relative poses compose the skipped odometry
    sub = run(build(G2OGraph, every=10, range=[0, 1001]))
    np.testing.assert_allclose(sub["edge"][1:], se2_between(g.graph.poses[0:991:10], g.graph.poses[10:1001:10]),
                               atol=1e-3)


def test_g2o_rejects_truncated_and_broken_files(new_college, tmp_path):
    data = new_college.read_bytes()
    p = tmp_path / "g.g2o"
    p.write_bytes(data[: len(data) // 2])                    # inside the odometry edges, mid-line
    with pytest.raises(BuildError, match=r"g\.g2o:\d+: the file is truncated.*expected 12 fields"):
        read_g2o(p)
    p.write_bytes(data[: data.rfind(b"\n", 0, len(data) // 2) + 1])   # whole lines
    with pytest.raises(BuildError, match=r"g\.g2o:\d+: no odometry edge \d+ → \d+ .*truncated"):
        read_g2o(p)
    p.write_text("VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 7 1 0 0 1 0 0 1 0 1\n")
    with pytest.raises(BuildError, match=r"g\.g2o:3: edge 0 → 7 refers to an undeclared vertex"):
        read_g2o(p)
    p.write_text("VERTEX_SE2 0 0 0 0\nVERTEX_XYZ 1 1 0 0\n")
    with pytest.raises(BuildError, match=r"g\.g2o:2: .*unknown record type 'VERTEX_XYZ'"):
        read_g2o(p)
