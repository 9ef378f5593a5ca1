"""World descriptions: built-ins, YAML/JSON files, and errors that name the file,
the line and the field."""
import json
import math

import pytest

from neurosim import BuildError, SpecError
from groups.io.world.description import builtin_names, load_world, parse_world
from groups.io.world.scene import build_scene

MINIMAL = """\
world: tiny
seed: 3
materials:
  teal: [0.1, 0.6, 0.6]
  poster_x: {texture: poster, seed: 4}
objects:
  - {type: wall, points: [[0, 0], [4, 0], [4, 3], [0, 3]], closed: true, height: 2.5, material: plaster}
  - {type: box, centre: [1, 1], size: [0.5, 0.4], angle: 30, height: 0.8, material: teal}
  - {type: panel, from: [2, 0.01], to: [3, 0.01], bottom: 1, top: 1.8, material: poster_x}
  - {type: cylinder, centre: [3, 2], radius: 0.2, height: 1.2, material: "#ff0000"}
places: {a: [1, 2]}
routes: {r: [[0.5, 0.5], [3.5, 2.5]]}
"""


def write(tmp_path, text, name="w.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_builtins_load_with_their_sizes():
    assert set(builtin_names()) >= {"room", "campus", "corridor", "grid9"}
    room = load_world("room")
    x0, y0, x1, y1 = room.area
    assert (x1 - x0, y1 - y0) == (5.0, 6.0) and room.ceiling_height is not None
    campus = load_world("campus")
    assert campus.area == (0, 0, 30, 30) and campus.ceiling_height is None and campus.skyline_height
    far = [b for b in campus.boxes if math.hypot(b.centre[0] - 15, b.centre[1] - 15) > 40]
    assert len(far) >= 5 and len(campus.trees) >= 10            # distant buildings and trees
    corridor = load_world("corridor")
    assert corridor.area[2] - corridor.area[0] == pytest.approx(160.0)
    assert {"elevator_a", "elevator_b"} <= set(corridor.places)
    assert len(load_world("grid9").places) == 9
    # the paper's sweeps: a 4.8 m line with places every 60 cm, the 25 m outdoor line
    line = room.routes["line"].points
    assert math.dist(*line) == pytest.approx(4.8)
    assert math.dist(*campus.routes["line"].points) == pytest.approx(25.0)
    assert load_world("room") is room                          # cached


def test_yaml_file_round_trip(tmp_path):
    w = load_world(write(tmp_path, MINIMAL))
    assert w.name == "tiny" and len(w.walls) == 1 and w.walls[0].closed
    assert w.materials["teal"].kind == "solid" and "#ff0000" in w.materials
    assert w.area == (0, 0, 4, 3)                               # from the walls
    s = build_scene(w, colour=True)
    assert s.geometry.seg.shape[0] == 4 + 4 + 1 and s.geometry.circ.shape[0] == 1


def test_json_file_and_dict(tmp_path):
    import yaml
    data = yaml.safe_load(MINIMAL)
    p = write(tmp_path, json.dumps(data, indent=1), "w.json")
    assert load_world(p).name == "tiny"
    assert parse_world(data).places == {"a": (1.0, 2.0)}


@pytest.mark.parametrize("edit, field, line, words", [
    ("height: 2.5, material: plaster}", "objects[0].height", 7, "positive number"),
    ("type: box, centre", "objects[1].type", 8, "did you mean 'box'"),
    ("material: teal}", "objects[1].material", 8, "did you mean 'teal'"),
    ("{texture: poster, seed: 4}", "materials.poster_x.texture", 5, "unknown texture kind"),
    ("teal: [0.1, 0.6, 0.6]", "materials.teal", 4, "colour"),
    ("places: {a: [1, 2]}", "places.a[1]", 11, "expected a number, got 'two'"),
])
def test_malformed_world_names_file_line_and_field(tmp_path, edit, field, line, words):
    broken = {
        "height: 2.5, material: plaster}": "height: -2.5, material: plaster}",
        "type: box, centre": "type: boxx, centre",
        "material: teal}": "material: tael}",
        "{texture: poster, seed: 4}": "{texture: posterr, seed: 4}",
        "teal: [0.1, 0.6, 0.6]": "teal: [0.1, 0.6, 1.6]",
        "places: {a: [1, 2]}": "places: {a: [1, two]}",
    }[edit]
    p = write(tmp_path, MINIMAL.replace(edit, broken, 1))
    with pytest.raises(SpecError) as e:
        load_world(p)
    msg = str(e.value)
    assert f"{p}:{line}" in msg, msg
    assert field in msg, msg
    assert words in msg, msg


def test_unknown_field_suggests_the_close_one(tmp_path):
    p = write(tmp_path, MINIMAL.replace("closed: true", "closd: true"))
    with pytest.raises(SpecError, match=r"w\.yaml:7 objects\[0\]\.closd: unknown field; did you mean 'closed'"):
        load_world(p)
    p = write(tmp_path, MINIMAL + "camera_hieght: 1.0\n")
    with pytest.raises(SpecError, match="camera_hieght: unknown field; did you mean 'camera_height'"):
        load_world(p)


def test_top_below_bottom_and_missing_fields(tmp_path):
    p = write(tmp_path, MINIMAL.replace("bottom: 1, top: 1.8", "bottom: 1.9, top: 1.8"))
    with pytest.raises(SpecError, match=r"objects\[2\]\.top: expected a top above the bottom"):
        load_world(p)
    p = write(tmp_path, MINIMAL.replace("centre: [3, 2], ", ""))
    with pytest.raises(SpecError, match=r"w\.yaml:10 objects\[3\]: missing required field 'centre'"):
        load_world(p)
    with pytest.raises(SpecError, match="missing required field 'world'"):
        parse_world({"objects": []}, "x.yaml")


def test_syntax_errors_and_missing_files(tmp_path):
    p = write(tmp_path, "world: x\nobjects: [\n  {type: wall\n")
    with pytest.raises(SpecError, match=r"w\.yaml:\d+: not valid YAML"):
        load_world(p)
    j = write(tmp_path, '{"world": "x", "objects": [}', "w.json")
    with pytest.raises(SpecError, match=r"w\.json:1: not valid JSON"):
        load_world(j)
    with pytest.raises(BuildError, match="nope.yaml: world file not found"):
        load_world(tmp_path / "nope.yaml")
    with pytest.raises(SpecError, match="unknown world 'rooom'; did you mean 'room'"):
        load_world("rooom")
    with pytest.raises(SpecError, match="expected a mapping"):
        load_world(write(tmp_path, "- 1\n- 2\n"))


def test_camera_must_be_below_the_ceiling(tmp_path):
    p = write(tmp_path, MINIMAL + "ceiling: {height: 1.0}\ncamera_height: 1.2\n")
    with pytest.raises(SpecError, match="camera_height: expected a camera below the ceiling"):
        load_world(p)


def test_unknown_place_and_route_are_clear():
    room = load_world("room")
    with pytest.raises(SpecError, match="no route 'lin'; did you mean 'line'"):
        room.route("lin")
    with pytest.raises(SpecError, match="no place 'gaol'; did you mean 'goal'"):
        room.place("gaol")


@pytest.mark.parametrize("name", builtin_names())
def test_built_in_routes_keep_clear_of_every_solid(name):
    """Every route of every built-in world, sampled every 5 cm: no point inside a
    box, cylinder or tree trunk, and the robot's body (0.25 m, against what blocks
    it: walls and low solids) meets none of them on any leg."""
    import numpy as np

    from groups.io.world.groups import inside_solids
    from groups.io.world.robot import blocked
    from groups.io.world.scene import get_scene

    w = load_world(name)
    geom = get_scene(w, colour=False).geometry
    seg = geom.seg[(geom.seg[:, 4] < 0.5) & (geom.seg_kind != 2)]      # as io.robot's collisions
    circ = geom.circ[geom.circ[:, 3] < 0.5]
    assert w.routes
    for rname, r in w.routes.items():
        pts = list(r.points) + ([r.points[0]] if r.closed else [])
        for a, b in zip(pts[:-1], pts[1:]):
            n = int(math.dist(a, b) / 0.05) + 2
            xy = np.linspace(a, b, n)
            inside = np.flatnonzero(inside_solids(w, xy))
            assert not len(inside), f"{name} route {rname}: {xy[inside[0]]} is inside a solid"
            assert not blocked(seg, circ, a, b, 0.25), f"{name} route {rname}: leg {a} → {b} meets a solid"


def test_the_campus_loop_clears_its_solids():
    """The route world-night drives (it went through the bin and the kiosk)."""
    import numpy as np

    from groups.io.world import robot as rb
    from groups.io.world.groups import inside_solids
    w = load_world("campus")
    r = w.route("loop")
    tr = rb.route(list(r.points), 0.25, math.radians(3.0), 0.1, closed=True, repeat=3)
    assert len(tr.poses) > 900 and not inside_solids(w, tr.poses[:, :2]).any()
    # the former square [4, 4]-[26, 26] did pass through them
    old = rb.route([(4, 4), (26, 4), (26, 26), (4, 26)], 0.25, math.radians(3.0), 0.1, closed=True)
    assert inside_solids(w, old.poses[:, :2]).sum() > 0
    assert np.isfinite(tr.poses).all()
