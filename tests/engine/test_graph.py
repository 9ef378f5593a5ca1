"""``neurosim graph``: the DOT text has one edge per link, labelled by its role
and type, one cluster per inner scale and one edge per learning gate, and the
Graphviz layout keeps every group inside its scale's box, every label off the
boxes and every box inside the picture."""
from __future__ import annotations

import sys
from pathlib import Path

import pygraphviz
import pytest

from neurosim.cli import main
from neurosim.describe import graph_dot, link_label
from neurosim.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
PICTURED = [ROOT / "networks" / "world_views.yaml", ROOT / "networks" / "lpmp.yaml",
            ROOT / "examples" / "tour.yaml", ROOT / "networks" / "homing.yaml"]

GATED = """\
network: gated
scales:
  inner: {repeat: 5, until: ticks.done}
groups:
  ticks:  {type: basic.counter, scale: inner, params: {period: 3}}
  points: {type: basic.clusters, size: 4, params: {clusters: 3, sigma: 0.02}}
  protos: {type: basic.prototypes, size: 16, scale: inner}
  vig:    {type: basic.constant, params: {value: 1.0}}
  trace:  {type: basic.leaky, params: {tau: 5.0}}
links:
  - {from: points, to: protos, type: one_to_all, weights: zeros, learning: {rule: one_shot, gate: vig.out}}
  - {from: protos, to: trace, type: one_to_one}
  - {from: trace, to: trace, type: one_to_one, weights: 0.5, delay: 1}
  - {from: trace, to: trace, role: inhibit, type: one_to_one, weights: 0.1, delay: 2}
"""


def _graph(spec) -> pygraphviz.AGraph:
    return pygraphviz.AGraph(string=graph_dot(spec))


def _edges_by_id(graph) -> dict:
    """{id: (source, target, attributes)}, the attributes read at once (a
    pygraphviz edge object of a multigraph may later resolve to its sibling)."""
    return {e.attr["id"]: (e[0], e[1], dict(e.attr)) for e in graph.edges()}


def _box(node):
    """(x0, y0, x1, y1) of a laid-out node, in points."""
    x, y = map(float, node.attr["pos"].split(","))
    w, h = float(node.attr["width"]) * 72 / 2, float(node.attr["height"]) * 72 / 2
    return x - w, y - h, x + w, y + h


def _inside(point, box, margin=0.0) -> bool:
    return box[0] - margin <= point[0] <= box[2] + margin and box[1] - margin <= point[1] <= box[3] + margin


@pytest.mark.parametrize("path", PICTURED, ids=lambda p: p.stem)
def test_every_link_is_an_edge_with_its_role_and_every_scale_a_cluster(path):
    spec = load_spec(path)
    graph = _graph(spec)
    edges = _edges_by_id(graph)
    assert sorted(edges) == sorted(f"links[{i}]" for i in range(len(spec.links)))
    for i, link in enumerate(spec.links):
        e = edges[f"links[{i}]"]
        assert (e[0], e[1]) == (link.source, link.target)
        role_line, type_line = e[2]["label"].split("\\n")[:2]
        assert role_line == (f"{link.output} → " if link.output else "") + link.role
        assert type_line == link.type
        assert ("delay" in e[2]["label"]) == bool(link.delay)
    clusters = {s.name: set(s.nodes()) for s in graph.subgraphs()}
    assert clusters == {f"cluster_{name}": {g for g, gs in spec.groups.items() if gs.scale == name}
                        for name in spec.scales}
    enders = {n for n in spec.groups if graph.get_node(n).attr.get("peripheries") == "2"}
    assert enders == {s.until[0] for s in spec.scales.values() if s.until}   # the group that ends each loop


def test_world_views_draws_both_links_from_robot_to_camera():
    """Two links between one pair were drawn with one label (the `pose` link was invisible)."""
    edges = _edges_by_id(_graph(load_spec(ROOT / "networks" / "world_views.yaml")))
    pair = sorted(e[2]["label"].split("\\n")[0] for e in edges.values() if (e[0], e[1]) == ("robot", "camera"))
    assert pair == ["pose → pose", "time → time"]


@pytest.mark.parametrize("path", PICTURED, ids=lambda p: p.stem)
def test_layout_keeps_groups_in_their_scale_and_labels_off_the_boxes(path):
    spec = load_spec(path)
    graph = _graph(spec)
    graph.layout("dot")
    bb = tuple(map(float, graph.graph_attr["bb"].split(",")))
    boxes = {n: _box(graph.get_node(n)) for n in spec.groups}
    for n, b in boxes.items():   # nothing clipped: every box within the drawing
        assert _inside(b[:2], bb, 0.5) and _inside(b[2:], bb, 0.5), n
    for s in graph.subgraphs():
        cb = tuple(map(float, s.graph_attr["bb"].split(",")))
        for n, b in boxes.items():
            centre = ((b[0] + b[2]) / 2, (b[1] + b[3]) / 2)
            assert _inside(centre, cb) == (spec.groups[n].scale == s.name.removeprefix("cluster_")), (s.name, n)
    for eid, (_s, _t, attrs) in _edges_by_id(graph).items():
        lp = tuple(map(float, attrs["lp"].split(",")))
        hit = [n for n, b in boxes.items() if _inside(lp, b)]
        assert not hit, f"label of {eid} over {hit}"


def test_gate_is_drawn_and_self_loops_take_opposite_sides(tmp_path):
    path = tmp_path / "gated.yaml"
    path.write_text(GATED)
    spec = load_spec(path)
    edges = _edges_by_id(_graph(spec))
    gate = edges["links[0].gate"]
    assert (gate[0], gate[1]) == ("vig", "protos") and gate[2]["style"] == "dotted"
    assert "gate vig.out" in edges["links[0]"][2]["label"]
    assert link_label(spec.links[0]).split("\n")[2] == "learn one_shot (gate vig.out)"
    assert {edges["links[2]"][2]["tailport"], edges["links[3]"][2]["tailport"]} == {"n", "s"}
    graph = _graph(spec)
    graph.layout("dot")
    labels = [tuple(map(float, a["lp"].split(","))) for s, t, a in _edges_by_id(graph).values() if s == t == "trace"]
    assert abs(labels[0][1] - labels[1][1]) > 30   # one above the box, one below: not over each other


def test_cli_graph_writes_pictures_and_dot(tmp_path, capsys):
    net = str(ROOT / "networks" / "lpmp.yaml")
    for suffix in (".png", ".svg"):
        assert main(["graph", net, "-o", str(tmp_path / f"g{suffix}")]) == 0
    assert (tmp_path / "g.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "cluster_explore" in (tmp_path / "g.svg").read_text()
    capsys.readouterr()
    assert main(["graph", net]) == 0
    assert capsys.readouterr().out == graph_dot(load_spec(net))


def test_cli_graph_without_graphviz_names_the_fix(tmp_path, capsys, monkeypatch):
    monkeypatch.setitem(sys.modules, "pygraphviz", None)   # import fails
    monkeypatch.setattr("shutil.which", lambda name: None)
    out = tmp_path / "g.png"
    assert main(["graph", str(ROOT / "examples" / "tour.yaml"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "pip install 'neurosim[plot]'" in err and "g.dot" in err
    assert not out.exists()


def test_cli_graph_into_a_missing_folder_exits_2_in_one_line(tmp_path, capsys):
    assert main(["graph", str(ROOT / "examples" / "tour.yaml"), "-o", str(tmp_path / "nowhere" / "g.svg")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "folder" in err and "does not exist" in err
