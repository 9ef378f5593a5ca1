"""The YAML networks on real data at quick settings (a few hundred steps)."""
import numpy as np
import pytest

from neurosim import EndOfData
from neurosim.eval import trajectory_error
from neurosim.network import build
from neurosim.spec import load_spec

ROOT = __import__("pathlib").Path(__file__).resolve().parents[2]


def _run(net, trace):
    rows = {k: [] for k in trace}
    while True:
        try:
            net.step()
        except EndOfData:
            break
        for k in trace:
            g, o = k.split(".")
            rows[k].append(np.array(net.groups[g].out[o]).copy())
    return {k: np.array(v) for k, v in rows.items()}


@pytest.mark.slow
@pytest.mark.data
@pytest.mark.parametrize("name", ["ratslam", "pcnn_ratslam"])
def test_nordland_network_maps_the_track(shared_data, name):
    """200 summer frames driven by the GPS odometry: view cells learn templates,
    every step has an experience, and the experience map follows the GPS track
    (rigidly aligned) to within a fraction of the distance travelled."""
    net = build(load_spec(ROOT / "networks" / f"{name}.yaml", {"range": [200, 400]}), seed=0)
    tr = _run(net, ["camera.pose", "camera.delta", "map.pose", "map.current", "view.new", "view.count"])
    assert len(tr["map.current"]) == 200
    assert (tr["map.current"] >= 0).all()
    assert 20 <= int(tr["view.count"][-1, 0]) <= 200
    travelled = float(np.abs(tr["camera.delta"][:, 0]).sum())
    assert travelled > 20_000                      # 200 frames × 10 s of train
    ate = trajectory_error(tr["map.pose"][:, :2], tr["camera.pose"][:, :2])
    # false loop closures (St Lucia threshold on these 64×32 frames) bend the map: measured
    # 11 % (ratslam) of the distance; a broken path integration or relaxation gives ≫ 20 %
    assert ate["rmse"] < 0.2 * travelled, ate


@pytest.mark.slow
@pytest.mark.data
def test_tuc_back_end_follows_odometry(shared_data):
    """The back end on 300 steps (2 Hz) of the TUC corridor odometry without loop
    proposals: the experience map is the dead-reckoned path, close to the ground
    truth over this short stretch."""
    import yaml
    doc = {"network": "tuc_backend", "groups": {
        "log": {"type": "io.tuc_log", "params": {"every": 5, "range": [0, 1500]}},
        "view": {"type": "ratslam.external_view_cells", "size": 2000, "params": {"threshold": 2.0}},
        "pose": {"type": "ratslam.pose_cells", "params": {"dt": 0.5}},
        "map": {"type": "ratslam.experience_map", "params": {"dt": 0.5}}},
        "links": [{"from": "log.loops", "to": "view", "role": "loops"},
                  {"from": "log.odometry", "to": "pose", "role": "odometry"},
                  {"from": "view.id", "to": "pose", "role": "template"},
                  {"from": "log.odometry", "to": "map", "role": "odometry"},
                  {"from": "pose.pose", "to": "map", "role": "pose"},
                  {"from": "view.id", "to": "map", "role": "template"}]}
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = __import__("pathlib").Path(d) / "tuc.yaml"
        p.write_text(yaml.safe_dump(doc))
        net = build(load_spec(p), seed=0)
        tr = _run(net, ["log.pose", "map.pose", "map.count"])
    assert len(tr["map.pose"]) == 300
    assert tr["map.count"][-1, 0] == 300                 # a new view every step → one experience each
    ate = trajectory_error(tr["map.pose"][:, :2], tr["log.pose"][:, :2])
    assert ate["rmse"] < 1.0, ate
