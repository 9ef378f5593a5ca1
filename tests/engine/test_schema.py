"""`neurosim schema`: a valid Draft 2020-12 schema that accepts every shipped
network and example file, and still refuses the mistakes spec.py refuses."""
import copy
import json
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

jsonschema = pytest.importorskip("jsonschema")

from neurosim import SpecError  # noqa: E402
from neurosim.schema import json_schema  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
NETWORKS = sorted((ROOT / "networks").glob("*.yaml"))
EXAMPLES = sorted((ROOT / "examples").rglob("*.yaml"))
MYLAB = ROOT / "examples" / "mylab"


@pytest.fixture(scope="module")
def validator():
    # examples/mylab/oja.yaml uses the lab's plugin type: register it as an
    # installed plugin would (its import runs the decorators)
    with pytest.MonkeyPatch.context() as mp:
        mp.syspath_prepend(str(MYLAB))
        import mylab  # noqa: F401
        schema = json_schema()
    sys.modules.pop("mylab", None)
    return jsonschema.Draft202012Validator(schema)


def _errors(validator, doc) -> list[str]:
    return [f"{'/'.join(map(str, e.absolute_path)) or '(top)'}: {e.message[:200]}"
            for e in validator.iter_errors(doc)]


def _problems(validator, files) -> list[str]:
    out = []
    for f in files:
        for e in _errors(validator, yaml.safe_load(f.read_text())):
            out.append(f"{f.relative_to(ROOT)}: {e}")
    return out


@pytest.mark.slow
def test_schema_is_valid_draft_2020_12():
    jsonschema.Draft202012Validator.check_schema(json_schema())


def test_every_shipped_file_validates(validator):
    assert NETWORKS and EXAMPLES
    problems = _problems(validator, NETWORKS + EXAMPLES)
    assert not problems, "schema rejects shipped files:\n" + "\n".join(problems)


@pytest.mark.slow
def test_cli_schema_validates_the_networks():
    out = subprocess.run([sys.executable, "-m", "neurosim.cli", "schema"], capture_output=True,
                         text=True, check=True, cwd=ROOT).stdout
    schema = json.loads(out)
    jsonschema.Draft202012Validator.check_schema(schema)
    # the plugin type of examples/mylab is not installed in this process
    files = NETWORKS + [f for f in EXAMPLES if MYLAB not in f.parents]
    problems = _problems(jsonschema.Draft202012Validator(schema), files)
    assert not problems, "`neurosim schema` rejects shipped files:\n" + "\n".join(problems)


BASE = {
    "network": "t",
    "params": {"n": 3, "t": 2.0, "src": "a", "k": 1},
    "groups": {"a": {"type": "basic.leaky", "size": 3},
               "a1": {"type": "basic.leaky", "size": 3},
               "b": {"type": "basic.leaky", "size": 3, "params": {"tau": 2.0}}},
    "links": [{"from": "a", "to": "b"}],
}


def _variant(edit):
    doc = copy.deepcopy(BASE)
    edit(doc)
    return doc


def _spec_refuses(tmp_path, doc):
    p = tmp_path / "net.yaml"
    p.write_text(json.dumps(doc))   # JSON is YAML, and quotes every string (safe_dump leaves 1e3 bare)
    with pytest.raises(SpecError):
        load_spec(p)


BROKEN = {
    "misspelt top-level key": (lambda d: d.update(grups={}), "(top)", "'grups' was unexpected"),
    "unknown group type": (lambda d: d["groups"]["a"].update(type="basic.leeky"), "groups/a/type",
                           "is not one of"),
    "unknown parameter": (lambda d: d["groups"]["b"]["params"].update(tauu=2.0), "groups/b/params",
                          "'tauu' was unexpected"),
    "string for a float": (lambda d: d["groups"]["b"]["params"].update(tau="fast"), "groups/b/params/tau",
                           "not valid"),
    # a quoted "1e3" is a string for both (unquoted, 1e3 is a float: neurosim reads YAML 1.2 floats)
    "numeric string for a float": (lambda d: d["groups"]["b"]["params"].update(tau="1e3"),
                                   "groups/b/params/tau", "not valid"),
    "interpolated string for a float": (lambda d: d["groups"]["b"]["params"].update(tau="${t}0"),
                                        "groups/b/params/tau", "not valid"),
    "link without to": (lambda d: d["links"][0].pop("to"), "links/0", "'to' is a required property"),
    "unknown link key": (lambda d: d["links"][0].update(radius=2), "links/0", "'radius' was unexpected"),
    "group without type": (lambda d: d["groups"]["a"].pop("type"), "groups/a", "'type' is a required"),
    "network parameter referring to another": (lambda d: d["params"].update(m="${n}"), "params/m",
                                               "should not be valid"),
}


@pytest.mark.parametrize("name", BROKEN)
def test_broken_document_is_rejected(validator, tmp_path, name):
    edit, path, message = BROKEN[name]
    doc = _variant(edit)
    errors = _errors(validator, doc)
    assert any(e.startswith(f"{path}: ") and message in e for e in errors), errors
    _spec_refuses(tmp_path, doc)  # the schema refuses only what spec.py refuses


ACCEPTED = {
    # ${name} inside a list: a shape, a list of addresses
    "substitution in a size list": lambda d: d["groups"]["a"].update(size=["${n}"]),
    "substitution as a link source": lambda d: d["links"][0].update({"from": "${src}"}),
    "interpolated link source": lambda d: d["links"][0].update({"from": ["a${k}"]}),
    "substitution of a float": lambda d: d["groups"]["b"]["params"].update(tau="${t}"),
    "topology key of the link's type": lambda d: d["links"][0].update(type="one_to_neighborhood", radius=1),
}


@pytest.mark.parametrize("name", ACCEPTED)
def test_substitutions_are_accepted_as_by_spec(validator, tmp_path, name):
    doc = _variant(ACCEPTED[name])
    assert not _errors(validator, doc)
    p = tmp_path / "net.yaml"
    p.write_text(yaml.safe_dump(doc))
    load_spec(p)


def test_an_including_file_may_leave_out_what_its_base_gives(validator):
    # spec.py deep-merges a group over the base's: {params: ...} alone restates one value
    variant = {"include": "base.yaml", "groups": {"b": {"params": {"tau": 3.0}}}}
    assert not _errors(validator, variant)
    assert not _errors(validator, {"include": ["base.yaml"], "params": {"n": 4}})
    # without include nothing completes the file
    assert any("'groups' is a required property" in e for e in _errors(validator, {"network": "t"}))
    # a missing required parameter: refused alone, accepted over a base
    folder = {"groups": {"f": {"type": "io.image_folder"}}}
    assert _errors(validator, folder)
    assert not _errors(validator, {"include": "base.yaml", **folder})


def test_schema_knows_each_types_outputs():
    """The per-type branch describes the type's declared outputs (editors show it)."""
    from neurosim.schema import json_schema
    text = json.dumps(json_schema(), ensure_ascii=False)
    assert "basic.prototypes — outputs: out (float32): " in text and "recruited (bool)" in text
