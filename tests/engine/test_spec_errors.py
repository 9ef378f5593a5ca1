"""Golden messages: every class of spec error names file:line, the field path,
the expectation and the value, with a suggestion for misspelt names."""
import pytest

from neurosim import BuildError, SpecError
from neurosim.network import build
from neurosim.spec import load_spec

from .helpers import write

BASE = """
network: t
groups:
  points: {type: basic.clusters, size: 4}
  protos: {type: basic.prototypes, size: 10, params: {vigilance: 0.8}}
links:
  - {from: points, to: protos, type: one_to_all, learning: one_shot}
"""


def err(tmp_path, text, exc=SpecError, **kw):
    p = write(tmp_path, text)
    with pytest.raises(exc) as e:
        build(load_spec(p, **kw))
    return str(e.value), p


def test_valid_base_builds(tmp_path):
    build(load_spec(write(tmp_path, BASE))).close()


def test_unknown_type_suggests(tmp_path):
    msg, p = err(tmp_path, BASE.replace("basic.prototypes", "basic.protoypes"))
    assert msg == (f"{p}:4 groups.protos.type: unknown group type 'basic.protoypes'; "
                   f"did you mean 'basic.prototypes'? (see `neurosim list`)")


def test_unknown_param_suggests(tmp_path):
    msg, p = err(tmp_path, BASE.replace("vigilance: 0.8", "vigilence: 0.8"))
    assert msg.startswith(f"{p}:4 groups.protos.params.vigilence: unknown parameter; did you mean 'vigilance'?")


def test_param_bounds(tmp_path):
    msg, p = err(tmp_path, BASE.replace("vigilance: 0.8", "vigilance: 1.5"))
    assert msg == f"{p}:4 groups.protos.params.vigilance: expected a float in the range [0, 1], got 1.5"


def test_param_type(tmp_path):
    msg, p = err(tmp_path, BASE.replace("vigilance: 0.8", "vigilance: high"))
    assert msg == f"{p}:4 groups.protos.params.vigilance: expected a float in the range [0, 1], got 'high'"


def test_param_line_on_its_own_line(tmp_path):
    text = BASE.replace("protos: {type: basic.prototypes, size: 10, params: {vigilance: 0.8}}",
                        "protos:\n    type: basic.prototypes\n    params:\n      vigilance: -1")
    msg, p = err(tmp_path, text)
    assert msg.startswith(f"{p}:7 groups.protos.params.vigilance: expected a float")


def test_unknown_group_in_link(tmp_path):
    msg, p = err(tmp_path, BASE.replace("to: protos", "to: protoz"))
    assert msg == f"{p}:6 links[0].to: unknown group 'protoz'; did you mean 'protos'?"


def test_unknown_output_suggests(tmp_path):
    msg, p = err(tmp_path, BASE.replace("from: points,", "from: points.lable,"))
    assert msg == (f"{p}:6 links: group 'points' has no output 'lable'; did you mean 'label'? "
                   f"(outputs: out, label)")


def test_unknown_role_suggests(tmp_path):
    msg, p = err(tmp_path, BASE.replace("learning: one_shot}", "learning: one_shot}\n"
                                        "  - {from: points.label, to: protos, role: vigilence, type: modulation}"))
    assert msg.startswith(f"{p}:7 links[1].role: group 'protos' (basic.prototypes) has no input role "
                          f"'vigilence'; did you mean 'vigilance'?")


def test_missing_required_role(tmp_path):
    msg, p = err(tmp_path, "network: t\ngroups:\n  w: {type: basic.wta, size: 3}\n")
    assert msg == f"{p}:3 groups.w: required input role 'in' of basic.wta is not fed by any link (competing activities)"


def test_role_topology(tmp_path):
    msg, p = err(tmp_path, BASE.replace("type: one_to_all, learning: one_shot", "type: one_to_one"))
    assert msg == (f"{p}:6 links[0].type: role 'in' of basic.prototypes accepts links of type "
                   f"one_to_all, not 'one_to_one'")


def test_delay0_cycle_printed(tmp_path):
    text = """
    network: t
    groups:
      a: {type: test.copy, size: 2}
      b: {type: test.copy, size: 2}
      c: {type: test.copy, size: 2}
    links:
      - {from: a, to: b}
      - {from: b, to: c}
      - {from: c, to: a}
    """
    msg, p = err(tmp_path, text)
    assert "cycle of delay-0 links: a → b → c → a" in msg and msg.startswith(f"{p}:")
    assert "delay: 1" in msg
    # the same with a delay is fine
    build(load_spec(write(tmp_path, text.replace("{from: c, to: a}", "{from: c, to: a, delay: 1}")))).close()


def test_duplicate_group_name(tmp_path):
    msg, p = err(tmp_path, BASE.replace("groups:\n", "groups:\n  protos: {type: basic.constant}\n"))
    assert msg == f"{p}:5: duplicate key 'protos' (first defined at line 3)"


def test_bad_param_reference(tmp_path):
    text = "params: {vig: 0.8}\n" + BASE.replace("vigilance: 0.8", "vigilance: '${vigg}'")
    msg, p = err(tmp_path, text)
    assert msg == (f"{p}:6 groups.protos.params.vigilance: unknown network parameter '${{vigg}}'; "
                   f"did you mean 'vig'? (defined: vig)")


def test_param_substitution_and_set(tmp_path):
    p = write(tmp_path, "params: {vig: 0.8}\n" + BASE.replace("vigilance: 0.8", "vigilance: '${vig}'"))
    assert load_spec(p).groups["protos"].params["vigilance"] == 0.8
    assert load_spec(p, {"vig": 0.9}).groups["protos"].params["vigilance"] == 0.9
    assert load_spec(p, {"groups.protos.size": 20}).groups["protos"].size == (20,)
    with pytest.raises(SpecError, match=r"--set vgi: unknown network parameter; did you mean 'vig'\?"):
        load_spec(p, {"vgi": 1})


def test_include_loop(tmp_path):
    write(tmp_path, "include: b.yaml\n" + BASE, "a.yaml")
    write(tmp_path, "include: a.yaml\n", "b.yaml")
    with pytest.raises(SpecError, match=r"include loop: .*a.yaml → .*b.yaml → .*a.yaml"):
        load_spec(tmp_path / "a.yaml")


def test_include_variant_overrides_one_param(tmp_path):
    write(tmp_path, BASE, "base.yaml")
    v = write(tmp_path, "include: base.yaml\nnetwork: variant\ngroups:\n  protos: {params: {vigilance: 0.5}}\n",
              "variant.yaml")
    spec = load_spec(v)
    assert spec.name == "variant"
    assert spec.groups["protos"].params["vigilance"] == 0.5
    assert spec.groups["protos"].size == (10,) and len(spec.links) == 1
    bad = write(tmp_path, "include: base.yaml\ngroups:\n  protos: {params: {vigilance: 5}}\n", "bad.yaml")
    with pytest.raises(SpecError, match=r"bad.yaml:3 groups.protos.params.vigilance: expected a float"):
        load_spec(bad)


def test_yaml_syntax_error_has_line(tmp_path):
    msg, p = err(tmp_path, BASE.replace("size: 4}", "size: 4"))
    assert msg.startswith(f"{p}:") and "YAML syntax error" in msg


def test_unknown_top_level_key(tmp_path):
    msg, p = err(tmp_path, "netwrok: t\n" + BASE)
    assert msg.startswith(f"{p}:1 netwrok: unknown top-level key; did you mean 'network'?")


def test_unknown_link_key(tmp_path):
    msg, p = err(tmp_path, BASE.replace("learning: one_shot}", "learning: one_shot, dealy: 1}"))
    assert msg.startswith(f"{p}:6 links[0].dealy: unknown key in a link of type one_to_all; did you mean 'delay'?")


def test_shape_mismatch(tmp_path):
    text = """
    network: t
    groups:
      a: {type: basic.noise, size: 5}
      b: {type: basic.leaky, size: 4}
    links:
      - {from: a, to: b, type: one_to_one}
    """
    msg, p = err(tmp_path, text, BuildError)
    assert msg.startswith(f"{p}:6 links[0]: link a.out → b (in) (one_to_one): source has 5 neurons (5,), "
                          f"target has 4 (4,)")


def test_dtype_mismatch(tmp_path):
    text = """
    network: t
    groups:
      a: {type: test.bool_source}
      b: {type: test.needs_float}
    links:
      - {from: a, to: b}
    """
    msg, p = err(tmp_path, text, BuildError)
    assert msg == (f"{p}:6 links: a.out → b (in): role 'in' of test.needs_float expects float values, "
                   f"the source output is bool")


def test_setup_error_names_the_group_once(tmp_path):
    """The location prefix names the group; its own leading "group 'r' (type): " is dropped."""
    text = """
    network: t
    groups:
      r: {type: test.refuses}
    """
    msg, p = err(tmp_path, text, BuildError)
    assert msg == f"{p}:3 groups.r (test.refuses): n (3) must be even"


def test_placement_errors(tmp_path):
    msg, p = err(tmp_path, BASE + "placement:\n  robot: [points]\n  brain: [protos, points]\n")
    assert msg == (f"{p}:9 placement.brain[1]: group 'points' is already placed on node 'robot' "
                   f"(each group runs on exactly one node)")
    msg, p = err(tmp_path, BASE + "placement:\n  robot: [points]\n")
    assert "groups not placed on any node: protos" in msg
    msg, p = err(tmp_path, BASE + "placement:\n  robot: [points, protoss]\n")
    assert "unknown group 'protoss'; did you mean 'protos'?" in msg


def test_record_unknown(tmp_path):
    msg, p = err(tmp_path, BASE + "record: [protoss]\n")
    assert msg == f"{p}:7 record[0]: unknown group 'protoss'; did you mean 'protos'?"
    msg, p = err(tmp_path, BASE + "record: [protos.winer]\n")
    assert "group 'protos' has no output 'winer'; did you mean 'winner'?" in msg


def test_schema_version(tmp_path):
    msg, p = err(tmp_path, "schema_version: 7\n" + BASE)
    assert msg.startswith(f"{p}:1 schema_version: expected 1, got 7")


def test_unsafe_yaml_tag_refused(tmp_path):
    msg, p = err(tmp_path, BASE.replace("size: 4}", "size: !!python/object/apply:os.system [echo hi]}"))
    assert "is not allowed in a network file" in msg


def test_scale_errors(tmp_path):
    text = """
    network: t
    scales: {inner: {repeat: 3, until: c.done}}
    groups:
      c: {type: basic.counter, scale: innr}
    """
    msg, p = err(tmp_path, text)
    assert msg == f"{p}:4 groups.c.scale: unknown scale 'innr'; did you mean 'inner'? (declare it under scales:)"
    msg, p = err(tmp_path, text.replace("innr", "inner").replace("repeat: 3", "repeat: 0"))
    assert "scales.inner.repeat: expected an integer ≥ 1, got 0" in msg


def test_missing_data_like_file(tmp_path):
    text = """
    network: t
    groups:
      a: {type: basic.noise, size: 3}
      b: {type: basic.leaky, size: 2}
    links:
      - {from: a, to: b, type: pattern, file: nowhere.npy}
    """
    msg, p = err(tmp_path, text, BuildError)
    assert "weight file" in msg and "nowhere.npy not found" in msg and msg.startswith(f"{p}:6")


def test_file_not_found():
    with pytest.raises(SpecError, match="no_such.yaml: file not found"):
        load_spec("no_such.yaml")


def test_misfit_size_is_refused_with_its_line(tmp_path, capsys):
    """A `size:` the type does not take (its shape comes from its params) is refused,
    never ignored: `ratslam.pose_cells` is (n_xy, n_xy, n_th) from its params."""
    text = BASE.replace("groups:\n", "groups:\n  pose: {type: ratslam.pose_cells, size: 7}\n"
                        "  odo: {type: basic.constant, size: 2}\n")
    text += "  - {from: odo, to: pose, role: odometry}\n"
    msg, p = err(tmp_path, text, BuildError)
    assert msg.startswith(f"{p}:3 groups.pose.size: ratslam.pose_cells does not take this size: it gave [7], "
                          f"the group's shape is [")
    from neurosim.cli import main
    assert main(["check", str(p)]) == 2
    assert capsys.readouterr().err.strip().endswith(f"see `neurosim list ratslam.pose_cells`)")


def test_size_a_type_honours_is_kept(tmp_path):
    net = build(load_spec(write(tmp_path, BASE.replace("size: 10", "size: [2, 5]"))))
    with net:
        assert net.groups["protos"].shape == (2, 5)


def test_cross_parameter_rules_are_checked_when_the_file_is_read(tmp_path):
    """Rules between parameters are declared with them and checked at spec time,
    naming the parameter's line (not found later by setup)."""
    p = write(tmp_path, """
    network: r
    groups:
      code: {type: basic.constant, size: 64}
      mcn:
        type: neocortex.minicolumns
        params: {k_max: 10,
                 k_min: 20}
    """)
    with pytest.raises(SpecError) as e:
        load_spec(p)
    assert str(e.value) == (f"{p}:7 groups.mcn.params.k_min: k_min (20) must not exceed k_max (10) "
                            f"(neocortex.minicolumns)")
    p = write(tmp_path, """
    network: r
    groups:
      pose: {type: ratslam.pose_cells, params: {i_dim: 4}}
    """)
    with pytest.raises(SpecError, match=r":3 groups.pose.params.i_dim: i_dim = 4 must be odd \(ratslam.pose_cells\)"):
        load_spec(p)
