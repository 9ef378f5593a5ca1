"""`--set` by dotted path sets any field, also one the file leaves out, where the
format has a mapping; a misspelt name still fails naming the place."""
import pytest

from neurosim import SpecError
from neurosim.spec import load_spec

from .helpers import write

NET = """
network: t
groups:
  a: {type: basic.leaky, size: 3, params: {threshold: 0.5}}
  b:
    type: basic.leaky
    size: 3
links:
  - {from: a, to: b, type: one_to_all}
"""


def test_set_adds_a_param_the_group_leaves_out(tmp_path):
    p = write(tmp_path, NET)
    spec = load_spec(p, {"groups.a.params.tau": 3.0})
    assert spec.groups["a"].params["tau"] == 3.0
    assert spec.groups["a"].params["threshold"] == 0.5  # the written ones are kept
    assert load_spec(p).groups["a"].params["tau"] == 1.0  # the default


def test_set_creates_the_params_of_a_group_without_any(tmp_path):
    spec = load_spec(write(tmp_path, NET), {"groups.b.params.tau": 3.0})
    assert spec.groups["b"].params["tau"] == 3.0


def test_set_creates_weights_of_a_link(tmp_path):
    spec = load_spec(write(tmp_path, NET), {"links.0.weights.init": "normal"})
    assert spec.links[0].weights["init"] == "normal"


def test_set_misspelt_group_is_refused_with_a_suggestion(tmp_path):
    p = write(tmp_path, NET)
    with pytest.raises(SpecError) as e:
        load_spec(p, {"groups.bb.params.tau": 3.0})
    assert str(e.value) == "--set groups.bb.params.tau: no field 'groups.bb' in the network; did you mean 'b'?"
    with pytest.raises(SpecError, match=r"^--set groups.nosuch.params.x: no field 'groups.nosuch' in the network"):
        load_spec(p, {"groups.nosuch.params.x": 1})


def test_set_misspelt_field_suggests_the_creatable_one(tmp_path):
    with pytest.raises(SpecError) as e:
        load_spec(write(tmp_path, NET), {"groups.b.parms.tau": 3.0})
    assert str(e.value) == ("--set groups.b.parms.tau: no field 'groups.b.parms' in the network; "
                            "did you mean 'params'?")


def test_set_unknown_param_is_refused_by_validation_with_file_line(tmp_path):
    p = write(tmp_path, NET)
    with pytest.raises(SpecError) as e:
        load_spec(p, {"groups.b.params.tauu": 3.0})
    # the created params sit at their group's line
    assert str(e.value).startswith(f"{p}:5 groups.b.params.tauu: unknown parameter; did you mean 'tau'?")
    with pytest.raises(SpecError) as e:
        load_spec(p, {"groups.a.params.tauu": 3.0})
    assert str(e.value).startswith(f"{p}:3 groups.a.params.tauu: unknown parameter; did you mean 'tau'?")


def test_set_refuses_to_create_a_mapping_the_format_has_not(tmp_path):
    p = write(tmp_path, NET)
    with pytest.raises(SpecError, match=r"^--set scales.s.repeat: no field 'scales' in the network"):
        load_spec(p, {"scales.s.repeat": 2})
    with pytest.raises(SpecError, match=r"^--set groups.b.size.x: 'groups.b.size' is not a mapping"):
        load_spec(p, {"groups.b.size.x": 2})
