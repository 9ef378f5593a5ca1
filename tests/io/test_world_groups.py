"""The registered groups io.robot and io.panorama, driven without the runtime
(neurosim.testing.drive)."""
import math

import numpy as np
import pytest

from neurosim import GROUPS, BuildError, EndOfData, SpecError
from neurosim.testing import drive
from groups.io.world import robot as rb
from groups.io.world.description import load_world
from groups.io.world.render import Renderer
from groups.io.world.scene import get_scene

TWO_PI = 2 * math.pi


def run_robot(params, n=None, seed=0):
    h = drive("io.robot", params, seed=seed)
    poses, odo = [], []
    try:
        for _ in range(n or 10**6):
            h.step()
            poses.append(h.out["pose"].copy())
            odo.append(h.out["odometry"].copy())
    except EndOfData:
        pass
    return h, np.array(poses), np.array(odo)


def test_registered_with_documented_params():
    for name in ("io.robot", "io.panorama"):
        cls = GROUPS.get(name)
        assert cls.__doc__.strip().startswith(("Unicycle", "360°"))
        assert all(d.doc for d in cls.params.values())


def test_panorama_outputs_and_conventions():
    h = drive("io.panorama", {"world": "room", "pose": [2.5, 3.0, 90.0]})
    h.step()
    out = h.out
    assert out["image"].shape == (60, 360) and out["image"].dtype == np.float32
    assert 0 <= out["image"].min() and out["image"].max() <= 1 and out["image"].std() > 0.05
    assert out["heading"][0] == pytest.approx(math.pi / 2)
    # column j looks at heading − 2π j / W
    np.testing.assert_allclose(out["azimuth"], np.mod(math.pi / 2 - np.arange(360) * TWO_PI / 360, TWO_PI),
                               atol=1e-6)
    assert out["elevation"][0] > 0 > out["elevation"][-1]
    assert out["elevation"][0] == pytest.approx(math.radians(29.5))
    assert np.all(out["visible"] == 1)
    rgb = drive("io.panorama", {"colour": True, "width": 64, "height": 16}).step()
    assert rgb.out["image"].shape == (16, 64, 3)


def test_panorama_renders_the_pose_it_is_fed():
    pose = np.array([1.2, 4.1, 2.0])
    h = drive("io.panorama", {"world": "room", "width": 120, "height": 30}, {"pose": [pose.copy()]})
    h.step()
    r = Renderer(get_scene(load_world("room"), False), 120, 30)
    np.testing.assert_array_equal(h.out["image"], r.render(*pose))
    # turning the robot by k columns rolls its image by k
    h.feed("pose", pose + [0, 0, 7 * TWO_PI / 120])
    before = r.render(*pose).copy()
    h.step()
    assert (np.abs(np.roll(before, 7, axis=1) - h.out["image"]) < 1e-6).mean() > 0.99


def test_world_frame_panorama_does_not_turn_with_the_robot():
    imgs = []
    for th in (0.0, 1.234, 4.0):
        h = drive("io.panorama", {"world": "campus", "width": 180, "height": 20, "frame": "world",
                                  "distractors": False}, {"pose": [np.array([10.0, 12.0, th])]})
        h.step()
        imgs.append(h.out["image"].copy())
        np.testing.assert_allclose(h.out["azimuth"], np.mod(-np.arange(180) * TWO_PI / 180, TWO_PI), atol=1e-6)
    assert np.abs(imgs[0] - imgs[1]).mean() < 0.01 and np.abs(imgs[0] - imgs[2]).mean() < 0.01


def test_half_panorama_occlusion_from_a_step():
    p = {"world": "campus", "width": 90, "height": 20, "occlusion": [0, 180], "occlusion_start": 2,
         "occlusion_stop": 4, "occlusion_value": 0.0, "pose": [15, 15, 30], "distractors": False}
    h = drive("io.panorama", p)
    seen = []
    for _ in range(5):
        h.step()
        seen.append((h.out["visible"].copy(), h.out["image"].copy()))
    assert np.all(seen[0][0] == 1) and np.all(seen[4][0] == 1)
    vis, img = seen[2]
    assert vis.sum() == 45
    # the hidden half is the robot's left, azimuths [0°, 180°) CCW from ahead: column 0 (ahead)
    # and the columns W/2+1..W-1 (column j looks at -360° j / W); behind (W/2) is the right's
    hidden = np.r_[0, 46:90]
    assert np.all(vis[hidden] == 0) and np.all(vis[1:46] == 1)
    assert np.all(img[:, hidden] == 0) and np.array_equal(img[:, 1:46], seen[0][1][:, 1:46])


def test_compass_bias_noise_and_determinism():
    p = {"width": 40, "height": 8, "compass_bias": 5.0, "pose": [2, 2, 10]}
    h = drive("io.panorama", p).step()
    assert h.out["heading"][0] == pytest.approx(math.radians(15))
    assert h.out["azimuth"][0] == pytest.approx(math.radians(15), abs=1e-6)
    noisy = {**p, "compass_noise": 3.0, "photons": 200.0, "illumination": 0.3, "gain": 3.0}
    a = drive("io.panorama", noisy, seed=1).step(3)
    b = drive("io.panorama", noisy, seed=1).step(3)
    c = drive("io.panorama", noisy, seed=2).step(3)
    assert np.array_equal(a.out["image"], b.out["image"]) and a.out["heading"][0] == b.out["heading"][0]
    assert not np.array_equal(a.out["image"], c.out["image"]) and a.out["heading"][0] != c.out["heading"][0]


def test_distractors_follow_the_time_input_and_extra_walkers_are_seeded():
    base = {"world": "corridor", "width": 120, "height": 20, "pose": [30, 1.2, 0]}
    h = drive("io.panorama", base, {"time": [np.array([0.0])]}).step()
    a = h.out["image"].copy()
    h.feed("time", np.array([0.0]))
    h.step()
    assert np.array_equal(a, h.out["image"])                 # same time, same people
    h.feed("time", np.array([4.0]))
    h.step()
    assert not np.array_equal(a, h.out["image"])
    x = {"world": "room", "width": 90, "height": 20, "extra_distractors": 3, "distractors": True}
    i1 = drive("io.panorama", x, seed=4).step(5).out["image"].copy()
    i2 = drive("io.panorama", x, seed=4).step(5).out["image"].copy()
    i3 = drive("io.panorama", {**x, "extra_distractors": 0}, seed=4).step(5).out["image"]
    assert np.array_equal(i1, i2) and not np.array_equal(i1, i3)


def test_robot_line_sweep_ground_truth_and_end():
    h, poses, odo = run_robot({"world": "room", "trajectory": "line", "step": 0.6})
    assert h.group.length() == 9 == len(poses)               # the 9 places of the line, every 60 cm
    np.testing.assert_allclose(poses[:, :2], [load_world("room").places[f"l{i}"] for i in range(9)], atol=1e-9)
    assert np.all(odo[0] == 0) and np.allclose(odo[1:], [0.6 / 0.1, 0])
    np.testing.assert_allclose(h.out["time"], 0.8)
    with pytest.raises(EndOfData):
        h.group.step()


@pytest.mark.parametrize("params", [
    {"trajectory": "loop", "radius": 1.2, "step": 0.1, "repeat": 2},
    {"trajectory": "grid", "grid_shape": [4, 3]},
    {"trajectory": "route", "route": "tour", "repeat": 2, "step": 0.2},
    {"trajectory": "places", "places": ["h0", "h2", "h4", "goal"], "step": 0.3},
    {"trajectory": "line", "repeat": 3, "step": 0.4},
])
def test_robot_odometry_integrates_back_to_the_pose(params):
    h, poses, odo = run_robot({"world": "room", **params})
    back = rb.integrate_odometry(poses[0], odo, 0.1)
    np.testing.assert_allclose(back[:, :2], poses[:, :2], atol=1e-9)
    np.testing.assert_allclose(np.mod(back[:, 2], TWO_PI), poses[:, 2], atol=1e-9)
    assert len(poses) == h.group.length()


def test_noisy_odometry_drifts_and_is_seeded():
    p = {"world": "room", "trajectory": "loop", "radius": 1.5, "odometry_noise": [0.02, 2.0],
         "odometry_bias": [0.0, 1.0]}
    _, poses, odo = run_robot(p, seed=3)
    _, _, odo2 = run_robot(p, seed=3)
    assert np.array_equal(odo, odo2)
    back = rb.integrate_odometry(poses[0], odo, 0.1)
    err = np.hypot(*(back[:, :2] - poses[:, :2]).T)
    assert err[-1] > 0.05 and err[1] < 0.01


def test_robot_route_file(tmp_path):
    f = tmp_path / "route.txt"
    f.write_text("1 1\n4 1\n4 5\n")
    _, poses, _ = run_robot({"world": "room", "trajectory": "route_file", "file": str(f), "step": 0.5})
    assert np.allclose(poses[0, :2], (1, 1)) and np.allclose(poses[-1, :2], (4, 5))


def test_closed_loop_homing_by_heading_action():
    """Drive towards the goal by feeding the direction to it each step (a stand-in
    for a homing network): the robot reaches the goal and solids stop it."""
    goal = np.array([2.5, 3.0])
    h = drive("io.robot", {"world": "room", "trajectory": "action", "action_mode": "heading", "speed": 0.4,
                           "start": [1.0, 1.0], "heading": 0.0, "max_steps": 200},
              {"action": [np.array([0.0, 0.4])]})
    dists = []
    for _ in range(100):
        pose = h.group.pose_now
        d = goal - pose[:2]
        h.feed("action", np.array([math.atan2(d[1], d[0]), min(0.4, np.hypot(*d) / 0.1)]))
        h.step()
        dists.append(np.hypot(*(goal - h.out["pose"][:2])))
    assert dists[-1] < 0.05 and dists[0] > 1.5
    # velocity mode into the south wall: stopped before it, odometry reports no motion
    w = drive("io.robot", {"world": "room", "trajectory": "action", "start": [2.5, 1.0], "heading": -90.0},
              {"action": [np.array([0.5, 0.0])]})
    for _ in range(40):
        w.step()
    assert w.out["pose"][1] >= w.group.p.body_radius - 1e-9 and w.out["odometry"][0] == 0.0
    assert w.out["pose"][1] < 0.5


def test_robot_and_panorama_errors_name_the_group_and_param(tmp_path):
    with pytest.raises(BuildError, match="trajectory 'action' needs a link to role 'action'"):
        drive("io.robot", {"trajectory": "action"})
    with pytest.raises(BuildError, match="set trajectory: action"):
        drive("io.robot", {"trajectory": "line"}, {"action": [np.zeros(2)]})
    with pytest.raises(SpecError, match=r"group 'g': param world: unknown world 'campuss'; "
                                        r"did you mean 'campus'\? \(built-in worlds: "):
        drive("io.panorama", {"world": "campuss"})
    with pytest.raises(SpecError, match="no route 'nope'"):
        drive("io.robot", {"trajectory": "route", "route": "nope"})
    with pytest.raises(SpecError, match="param start: a line needs both start and end"):
        drive("io.robot", {"trajectory": "line", "end": [1, 1]})
    with pytest.raises(BuildError, match="route file not found"):
        drive("io.robot", {"trajectory": "route_file", "file": str(tmp_path / "x.csv")})
    with pytest.raises(SpecError, match="occlusion_stop: expected a step after occlusion_start"):
        drive("io.panorama", {"occlusion": [0, 90], "occlusion_start": 5, "occlusion_stop": 5})
    with pytest.raises(SpecError, match="camera_height: expected a camera below the ceiling"):
        drive("io.panorama", {"world": "room", "camera_height": 3.0})


NET = """\
schema_version: 1
network: world_sweep
groups:
  robot:  {type: io.robot, params: {world: room, trajectory: line, step: 0.6}}
  camera: {type: io.panorama, params: {world: room, width: 90, height: 20}}
links:
  - {from: robot.pose, to: camera, role: pose}
  - {from: robot.time, to: camera, role: time}
"""


def test_runs_in_a_network_until_the_sweep_ends(tmp_path):
    from neurosim.network import build
    from neurosim.spec import load_spec

    f = tmp_path / "net.yaml"
    f.write_text(NET)
    net = build(load_spec(f), seed=0)
    try:
        assert net.default_steps() == 9
        images, poses = [], []
        for _ in range(9):
            net.step()
            images.append(net.groups["camera"].out["image"].copy())
            poses.append(net.groups["robot"].out["pose"].copy())
    finally:
        net.close()
    r = Renderer(get_scene(load_world("room"), False), 90, 20)
    for img, pose in zip(images, poses):
        np.testing.assert_array_equal(img, r.render(*pose))
    assert np.abs(images[0] - images[-1]).mean() > 0.02      # the view changes along the line


def test_scripted_poses_inside_furniture_are_reported(caplog):
    from groups.io.world.groups import inside_solids
    room = load_world("room")
    assert inside_solids(room, [[4.65, 0.7], [4.45, 5.45], [2.5, 3.0]]).tolist() == [True, True, False]
    with caplog.at_level("WARNING"):
        drive("io.robot", {"world": "room", "trajectory": "grid", "grid_shape": [5, 5]})
    assert not caplog.records                                   # the default 5 x 5 grid is free
    with caplog.at_level("WARNING"):
        drive("io.robot", {"world": "room", "trajectory": "line", "start": [4.0, 0.7], "end": [4.9, 0.7]})
    assert "inside a solid" in caplog.text and "step" in caplog.text
