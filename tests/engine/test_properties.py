"""Property tests: random valid specs load and round-trip to the same data;
random invalid edits never raise anything but SpecError."""
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from neurosim import NeurosimError, SpecError
from neurosim.spec import load_spec

from . import fixtures  # noqa: F401

pytestmark = pytest.mark.slow   # hypothesis builds ~100 specs, ~6 s

names = st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True)


@st.composite
def chain_specs(draw):
    n = draw(st.integers(1, 6))
    gnames = draw(st.lists(names, min_size=n, max_size=n, unique=True))
    groups = {gnames[0]: {"type": "basic.noise", "size": draw(st.integers(1, 20))}}
    links = []
    for prev, g in zip(gnames, gnames[1:]):
        groups[g] = {"type": "basic.leaky", "params": {"tau": draw(st.floats(1, 50))}}
        links.append({"from": prev, "to": g, "delay": draw(st.integers(0, 2))})
    return {"network": "p", "params": {"k": draw(st.floats(0, 1))}, "groups": groups, "links": links,
            "record": [gnames[-1]]}


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chain_specs())
def test_valid_specs_round_trip(tmp_path_factory, data):
    d = tmp_path_factory.mktemp("p")
    p = d / "net.yaml"
    p.write_text(yaml.safe_dump(data))
    spec = load_spec(p)
    again = d / "again.yaml"
    back = spec.to_data()
    again.write_text(yaml.safe_dump({
        "network": back["network"], "params": back["params"],
        "groups": {k: {kk: vv for kk, vv in v.items() if vv is not None and kk != "every"} for k, v in back["groups"].items()},
        "links": [{"from": l["from"], "to": l["to"], "delay": l["delay"], "type": l["type"], "role": l["role"]}
                  for l in back["links"]],
        "record": back["record"]}))
    assert load_spec(again).to_data() == back


junk = st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True), st.text(max_size=8),
                 st.lists(st.integers(), max_size=3), st.dictionaries(st.text(max_size=4), st.integers(), max_size=2))


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(chain_specs(), st.sampled_from(["groups", "links", "record", "params", "network", "placement",
                                       "scales", "include", "bogus"]), junk, st.data())
def test_invalid_edits_raise_only_spec_error(tmp_path_factory, data, key, value, draw):
    where = draw.draw(st.sampled_from(["top", "group", "link", "param"]))
    if where == "top":
        data[key] = value
    elif where == "group":
        g = next(iter(data["groups"]))
        data["groups"][g][draw.draw(st.sampled_from(["type", "size", "params", "scale", "every", "x"]))] = value
    elif where == "link" and data["links"]:
        data["links"][0][draw.draw(st.sampled_from(["from", "to", "type", "role", "delay", "weights",
                                                    "learning", "zz"]))] = value
    else:
        g = list(data["groups"])[-1]
        data["groups"][g].setdefault("params", {})["tau"] = value
    p = tmp_path_factory.mktemp("q") / "net.yaml"
    p.write_text(yaml.safe_dump(data))
    try:
        load_spec(p)
    except SpecError:
        pass
    except NeurosimError as e:  # pragma: no cover - the assertion explains
        raise AssertionError(f"expected SpecError, got {type(e).__name__}: {e}")
