"""Short real-data runs: the minicolumn network on Nordland frames and the
grid-cell network on the TUC corridor odometry (measured properties, not timings)."""
from pathlib import Path

import numpy as np
import pytest

from groups.entorhinal.attractor import GridCellNetwork
from groups.neocortex.mcn import descriptors_to_csr, overlap_score
from neurosim.network import build
from neurosim.spec import load_spec

pytestmark = pytest.mark.slow   # MCN and grid cells on real recordings, ~2 s

ROOT = Path(__file__).resolve().parents[2]


@pytest.mark.data
def test_mcn_recognises_a_repeated_nordland_traversal(shared_data):
    """150 summer frames through networks/mcn.yaml (template → sLSBH → MCN with PLCs),
    then the same 150 codes again: the second pass is predicted by the PLCs (few
    bursting columns) and each frame's winner cells match its first-pass frame."""
    n = 150
    net = build(load_spec(ROOT / "networks/mcn.yaml", {"groups.frames.params.range": [200, 200 + n]}), seed=0)
    codes, first = [], []
    mcn = net.groups["mcn"]

    def grab(_):
        codes.append(net.groups["code"].out["out"].copy())
        first.append(mcn.out["winners"][:mcn.out["n_winners"][0]].copy())
    net.run(n, on_step=grab)
    net.close()
    m = mcn.mcn
    first_burst = m.n_burst
    m.n_prev_act = 0
    second, burst, active = [], 0, 0
    for c in codes:
        second.append(m.compute(c, mcn.rng).copy())
        burst += m.n_burst
        active += m.n_active_cols
    assert first_burst >= 0
    assert burst / active < 0.1, f"second pass: {burst} of {active} active columns burst"
    S = overlap_score(descriptors_to_csr(second, m.n_cells_total), descriptors_to_csr(first, m.n_cells_total))
    hits = np.abs(np.argmax(S, axis=1) - np.arange(n)) <= 1
    # frames whose input is ambiguous (tunnels: near-black frames with near-identical codes) excluded
    C = overlap_score(np.array(codes))
    np.fill_diagonal(C, 0)
    distinct = C.max(axis=1) < 0.9
    assert distinct.sum() > 100
    assert hits[distinct].mean() >= 0.9, f"recall@1 of the repeated traversal {hits[distinct].mean():.2f}"


@pytest.mark.data
def test_grid_cells_integrate_the_tuc_odometry(shared_data):
    """1,200 rows (120 s) of the real wheel odometry move the GCN packet as dead
    reckoning of the same odometry moves: the decoded track (unwrapped on the
    50 m torus) ends within half a cell (0.5 m) of it — the grid cells integrate
    the odometry they are fed, errors and all (issue 19)."""
    spec = ROOT / "tests/neocortex/tuc_source.yaml"
    net = build(load_spec(spec), seed=0)
    log = net.groups["log"]
    delta, gt = [], []
    net.run(1200, on_step=lambda _: (delta.append(log.out["delta"].copy()), gt.append(log.out["pose"].copy())))
    net.close()
    delta, gt = np.array(delta, float), np.array(gt, float)
    g = GridCellNetwork()
    g.reset((50.0, 50.0, (gt[0, 2] % (2 * np.pi)) / (2 * np.pi / 18)))
    dec = []
    for ds, dth in delta:
        g.step((ds, 0.0, dth))
        dec.append(g.decode())
    dec = np.array(dec)
    steps = (np.diff(dec[:, :2], axis=0) + 25.0) % 50.0 - 25.0
    track = gt[0, :2] + np.concatenate([[[0.0, 0.0]], np.cumsum(steps, axis=0)])
    travelled = np.abs(delta[:, 0]).sum()
    assert travelled > 20.0
    # dead reckoning as the group integrates: translate along the heading, then turn
    th = gt[0, 2] + np.concatenate([[0.0], np.cumsum(delta[:-1, 1])])
    dr = gt[0, :2] + np.cumsum(np.stack([delta[:, 0] * np.cos(th), delta[:, 0] * np.sin(th)], 1), axis=0)
    assert np.hypot(*(track[-1] - dr[-1])) < 0.5
    assert np.hypot(*(track[-1] - gt[-1, :2])) <= np.hypot(*(dr[-1] - gt[-1, :2])) + 0.5


@pytest.mark.data
def test_bench_real_codes_are_the_evaluation_input(shared_data):
    """tools/bench_mcn.py's real-data MCN bench feeds the codes the evaluation's
    networks/mcn.yaml feeds its MCN: 40 summer frames (from frame 200, past the
    black frames of the start), computed by the
    bench (MCN idle) and by the network with its MCN learning, are identical
    sLSBH codes (2,048 of 8,192 bits set, not all the same frame)."""
    import sys
    sys.path.insert(0, str(ROOT / "tools"))
    from bench_mcn import nordland_codes
    n = 40
    got = nordland_codes("summer", (200, 200 + n))
    net = build(load_spec(ROOT / "networks/mcn.yaml", {"groups.frames.params.range": [200, 200 + n]}), seed=0)
    ref = []
    net.run(n, on_step=lambda _: ref.append(net.groups["code"].out["out"].reshape(-1).copy()))
    net.close()
    ref = np.array(ref)
    assert got.shape == (n, 8192) and got.dtype == bool
    assert np.array_equal(got, ref)
    assert (got.sum(1) == 2048).all()
    assert len({r.tobytes() for r in got}) > n // 2
