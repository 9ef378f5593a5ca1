"""A new user's first hour (issue 17): every mistake of that hour is refused with
one line naming the place and what was expected, exit 2, no traceback (an
exception escaping ``main`` would fail these tests). Golden texts: the words of
each message are asserted, so a message that loses its place or its advice fails."""
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from neurosim.cli import main
from neurosim.network import build
from neurosim.spec import load_spec
from neurosim.yamlio import load_yaml, parse_scalar

from .helpers import write

ROOT = Path(__file__).resolve().parents[2]
DEMO = "networks/demo.yaml"
NET = """
network: t
params: {vigilance: 0.85}
groups:
  points: {type: basic.clusters, size: 4}
  protos: {type: basic.prototypes, size: 10, params: {vigilance: "${vigilance}"}}
links:
  - {from: points, to: protos, type: one_to_all, learning: one_shot}
"""


def error_of(capsys, argv, code=2) -> str:
    assert main(argv) == code
    return capsys.readouterr().err


# ------------------------------------------------------------------ refused options
def test_negative_seed(tmp_path, capsys):
    want = "neurosim: error: --seed -1: expected an integer ≥ 0 (the root of every group's random generator)\n"
    assert error_of(capsys, ["run", DEMO, "--seed", "-1", "--steps", "2", "--no-progress",
                             "--out", str(tmp_path / "r")]) == want
    assert error_of(capsys, ["check", DEMO, "--seed", "-1"]) == want
    assert not (tmp_path / "r").exists()


def test_out_under_a_file(tmp_path, capsys):
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    err = error_of(capsys, ["run", DEMO, "--steps", "2", "--no-progress", "--out", str(f / "run")])
    assert err == f"neurosim: error: --out {f / 'run'}: {f} is a file, so the run folder cannot be made under it\n"
    assert f.read_text() == "keep me"


@pytest.mark.parametrize("steps", ["-5", "0"])
def test_steps_below_one(tmp_path, capsys, steps):
    err = error_of(capsys, ["run", DEMO, "--steps", steps, "--no-progress", "--out", str(tmp_path / "r")])
    assert err == (f"neurosim: error: --steps {steps}: expected a number of steps ≥ 1 (or leave --steps out "
                   f"to run until the sources end)\n")
    assert not (tmp_path / "r").exists()        # no empty run folder


@pytest.mark.parametrize("threads", ["0", "-2"])
def test_threads_below_one(tmp_path, capsys, threads):
    err = error_of(capsys, ["run", DEMO, "--steps", "2", "--threads", threads, "--no-progress",
                            "--out", str(tmp_path / "r")])
    assert err == f"neurosim: error: --threads {threads}: expected an integer ≥ 1 (1: no worker thread)\n"


# ------------------------------------------------------------------ scientific notation
@pytest.mark.parametrize("text, value", [("1e3", 1000.0), ("1.0e30", 1e30), ("-2E+4", -20000.0),
                                         ("1.0e-5", 1e-5), (".5e2", 50.0)])
def test_scientific_notation_is_a_float(text, value):
    assert parse_scalar(text) == value and isinstance(parse_scalar(text), float)


def test_what_is_not_a_number_stays_a_string():
    assert [parse_scalar(t) for t in ("1e3x", "e3", "1e", "v1e3")] == ["1e3x", "e3", "1e", "v1e3"]
    assert parse_scalar("12") == 12 and parse_scalar("1.5") == 1.5


def test_scientific_notation_in_a_file_a_weight_and_set(tmp_path):
    p = write(tmp_path, """
    network: sci
    params: {vigilance: 0.85}
    groups:
      c: {type: basic.constant, size: 4, params: {value: 1.0}}
      t: {type: basic.leaky, params: {tau: 1e3}}
      protos: {type: basic.prototypes, size: 8, params: {vigilance: "${vigilance}"}}
    links:
      - {from: c, to: t, type: one_to_one, weights: 1.0e30}
      - {from: c, to: protos, type: one_to_all, learning: one_shot}
    """)
    spec = load_spec(p, {"vigilance": parse_scalar("1e-1")})
    assert spec.groups["t"].params["tau"] == 1000.0
    assert spec.links[0].weights == {"init": "constant", "value": 1e30}
    assert spec.params["vigilance"] == 0.1 and spec.groups["protos"].params["vigilance"] == 0.1
    assert load_yaml(p).mark_of("groups").line == 3       # marks kept


def test_scientific_notation_out_of_bounds_names_its_line(tmp_path, capsys):
    p = write(tmp_path, NET.replace('vigilance: "${vigilance}"', "vigilance: 2e0"))
    err = error_of(capsys, ["check", str(p)])
    assert err == f"neurosim: error: {p}:5 groups.protos.params.vigilance: expected a float in the range [0, 1], got 2.0\n"
    assert main(["check", DEMO, "--set", "vigilance=1e-1"]) == 0


# ------------------------------------------------------------------ every message names a place
def test_learning_shorthand_keeps_its_line(tmp_path, capsys):
    p = write(tmp_path, NET.replace("learning: one_shot", "learning: one_shott"))
    assert error_of(capsys, ["check", str(p)]) == (
        f"neurosim: error: {p}:7 links[0].learning.rule: unknown learning rule 'one_shott'; "
        f"did you mean 'one_shot'? (see `neurosim list`)\n")


def test_record_option_is_named_as_the_place(capsys):
    err = error_of(capsys, ["check", DEMO, "--record", "protos.outt"])
    assert err == ("neurosim: error: --record protos.outt: group 'protos' has no output 'outt'; "
                   "did you mean 'out'? (outputs: out, winner, recruited)\n")
    assert "None" not in err


def test_record_in_the_file_keeps_its_line(tmp_path, capsys):
    p = write(tmp_path, NET + "record: [protos.outt]\n")
    assert error_of(capsys, ["check", str(p)]).startswith(
        f"neurosim: error: {p}:8 record: group 'protos' has no output 'outt'; did you mean 'out'?")


# ------------------------------------------------------------------ messages mended
def test_network_name_must_start_with_a_letter(tmp_path, capsys):
    p = write(tmp_path, NET.replace("network: t", "network: 9net"))
    assert error_of(capsys, ["check", str(p)]) == (
        f"neurosim: error: {p}:1 network: expected a name that starts with a letter (or _) and holds only "
        f"letters, digits and _, got '9net'\n")


def test_a_file_name_that_is_no_network_name(tmp_path, capsys):
    p = write(tmp_path, NET.replace("network: t\n", ""), name="9-net.yaml")
    err = error_of(capsys, ["check", str(p)])
    assert err.startswith(f"neurosim: error: {p}:1 network: no `network:` name, and the file name '9-net' is not one")
    assert err.endswith("add `network: NAME`\n")


@pytest.mark.parametrize("text", ["", "# nothing yet\n", "\n\n"])
def test_empty_file(tmp_path, capsys, text):
    p = tmp_path / "9.yaml"
    p.write_text(text)
    assert error_of(capsys, ["check", str(p)]) == (
        f"neurosim: error: {p}:1: the file is empty (a network file holds at least groups:, "
        f"e.g. examples/tour.yaml)\n")


@pytest.mark.parametrize("line", ["  protos: {type: basic.prototypes, size: 10, params: {vigilance: ${vigilance}}}",
                                  "  protos: {type: basic.prototypes, size: [${dims}], params: {vigilance: 0.8}}"])
def test_unquoted_reference_in_a_flow_mapping(tmp_path, capsys, line):
    lines = NET.strip("\n").splitlines()
    lines[4] = line
    p = write(tmp_path, "\n".join(lines) + "\n")
    ref = "${vigilance}" if "vigilance: $" in line else "${dims}"
    assert error_of(capsys, ["check", str(p)]) == (
        f"neurosim: error: {p}:5: YAML syntax error: {ref} inside a flow mapping {{...}} or list [...] must be "
        f"quoted: write \"{ref}\" (unquoted, YAML reads its '{{' as the start of a mapping)\n")


def test_other_syntax_errors_keep_yaml_s_words(tmp_path, capsys):
    p = write(tmp_path, NET.replace("size: 10, params", "size: 10 params: {"))
    err = error_of(capsys, ["check", str(p)])
    assert err.startswith(f"neurosim: error: {p}:5: YAML syntax error: ") and "quoted" not in err


def test_misspelt_world_one_message_with_a_suggestion(capsys):
    err = error_of(capsys, ["check", "networks/world_views.yaml", "--set", "world=rooom"])
    assert err == ("neurosim: error: networks/world_views.yaml:14 groups.robot (io.robot): param world: unknown "
                   "world 'rooom'; did you mean 'room'? (built-in worlds: campus, corridor, cxt_abc, grid9, "
                   "room; or a .yaml/.json world file)\n")
    assert err.count("rooom") == 1 and err.count("group") == 1


@pytest.fixture(scope="module")
def checkpoint_dir(tmp_path_factory):
    ck = tmp_path_factory.mktemp("ck") / "ck"
    assert main(["run", DEMO, "--steps", "3", "--no-progress", "--out", str(ck.parent / "r"),
                 "--save-state", str(ck)]) == 0
    return ck


def test_load_state_given_the_manifest_file(tmp_path, capsys, checkpoint_dir):
    m = checkpoint_dir / "manifest.json"
    err = error_of(capsys, ["run", DEMO, "--steps", "2", "--no-progress", "--out", str(tmp_path / "r"),
                            "--load-state", str(m)])
    assert err == (f"neurosim: error: {m}: this is a file; a checkpoint is the folder that holds manifest.json "
                   f"and its state-….npz (give the folder {checkpoint_dir})\n")


@pytest.mark.parametrize("cut, line, problem", [
    (0.5, None, "Unterminated string starting at column"),
    (None, 2, "Expecting value at column 9"),
])
def test_broken_manifest_names_the_file_and_the_problem(tmp_path, capsys, checkpoint_dir, cut, line, problem):
    import shutil
    ck = tmp_path / "ck"
    shutil.copytree(checkpoint_dir, ck)
    m = ck / "manifest.json"
    text = m.read_text()
    if cut is not None:
        # cut inside a string, as a full disk or a killed copy leaves it
        at = text.index('"', int(len(text) * cut)) + 3
        m.write_text(text[:at])
        line = text[:at].count("\n") + 1
    else:
        m.write_text('{"format": 1,\n"kind": }\n')
    err = error_of(capsys, ["run", DEMO, "--steps", "2", "--no-progress", "--out", str(tmp_path / "r"),
                            "--load-state", str(ck)])
    assert err.startswith(f"neurosim: error: {m}:{line}: corrupted checkpoint manifest: not valid JSON ({problem}")
    assert err.endswith("); nothing was loaded (the file was cut or edited: save the state again)\n")


def test_a_manifest_that_is_no_mapping(tmp_path, capsys, checkpoint_dir):
    import shutil
    ck = tmp_path / "ck"
    shutil.copytree(checkpoint_dir, ck)
    (ck / "manifest.json").write_text("[1, 2]")
    err = error_of(capsys, ["run", DEMO, "--steps", "2", "--no-progress", "--out", str(tmp_path / "r"),
                            "--load-state", str(ck)])
    assert err == f"neurosim: error: {ck / 'manifest.json'}: not a neurosim checkpoint manifest\n"


def test_unknown_season_lists_the_seasons(tmp_path, capsys):
    root = tmp_path / "nordland"
    for d in ("summer", "winter", "gps"):
        (root / d).mkdir(parents=True)
    p = write(tmp_path, f"""
    network: n
    groups:
      frames: {{type: io.nordland, params: {{season: autum, root: "{root}", gps: false}}}}
    """)
    assert error_of(capsys, ["check", str(p)]) == (
        f"neurosim: error: {p}:3 groups.frames (io.nordland): param season: no season 'autum' in {root} "
        f"(seasons there: summer, winter)\n")


def test_unknown_season_suggests(tmp_path):
    from neurosim import BuildError
    root = tmp_path / "nordland"
    for d in ("summer", "winter", "gps"):
        (root / d).mkdir(parents=True)
    p = write(tmp_path, f"""
    network: n
    groups:
      frames: {{type: io.nordland, params: {{season: wintr, root: "{root}", gps: false}}}}
    """)
    with pytest.raises(BuildError) as e:
        build(load_spec(p))
    assert str(e.value).endswith("param season: no season 'wintr' in "
                                 f"{root}; did you mean 'winter'? (seasons there: summer, winter)")


@pytest.mark.parametrize("huge_group, text", [
    ("protos", NET.replace("size: 10", "size: 100000000000000")),
    ("points", NET.replace("size: 4}", "size: 100000000000000}")),
])
def test_huge_size_is_blamed_on_its_group(tmp_path, capsys, huge_group, text):
    p = write(tmp_path, text)
    line = {"points": 4, "protos": 5}[huge_group]
    err = error_of(capsys, ["check", str(p)])
    assert err.startswith(f"neurosim: error: {p}:{line} groups.{huge_group}: 100,000,000,000,000 neurons "
                          f"(size: [100000000000000]) is more than this machine's memory holds (")
    assert err.endswith("); give it a smaller size\n") and "Unable to allocate" in err


def test_a_folder_given_as_the_network(tmp_path, capsys):
    empty = tmp_path / "empty"
    empty.mkdir()
    assert error_of(capsys, ["check", str(empty)]) == (
        f"neurosim: error: {empty}: this is a folder; expected a network .yaml file (it holds no .yaml file)\n")
    write(empty, NET, "b.yaml")
    write(empty, NET, "a.yaml")
    assert error_of(capsys, ["check", str(empty)]) == (
        f"neurosim: error: {empty}: this is a folder; expected a network .yaml file (in it: a.yaml, b.yaml)\n")


def test_list_a_family(capsys):
    assert main(["list", "basic"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("Group types of the basic family:\n")
    listed = [l.strip() for l in out.splitlines() if l.startswith("  basic.")]
    assert listed == ["basic.clusters", "basic.constant", "basic.counter", "basic.leaky", "basic.noise",
                      "basic.prototypes", "basic.wta"]
    assert "   params:" in out and "io." not in out


def test_list_summaries_are_whole_sentences(capsys):
    assert main(["list"]) == 0
    lines = capsys.readouterr().out.splitlines()
    summaries = {lines[i].strip(): lines[i + 1].strip() for i, l in enumerate(lines[:-1])
                 if l.startswith("  ") and not l.startswith("   ") and "." in l.strip().split()[0]
                 and not l.strip().startswith("`")}
    assert summaries["basic.leaky"].startswith("Leaky integrator neurons: each potential V_i relaxes")
    assert summaries["basic.prototypes"].endswith("a free neuron learns the input when no prototype is "
                                                  "similar enough.")
    assert len(summaries) > 30                                    # every type was read
    cut = [name for name, s in summaries.items() if s.endswith(":")]
    assert cut == [], f"summaries that stop at a colon: {cut}"


NAN_NET = """
network: nanet
groups:
  c: {type: basic.constant, size: 4, params: {value: 3.0e+38}}
  t: {type: basic.leaky, size: 4}
links:
  - {from: c, to: t, type: one_to_all, weights: 10.0}
"""


def test_nan_stop_prints_no_numpy_warning_first(tmp_path, capsys):
    p = write(tmp_path, NAN_NET)
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        err = error_of(capsys, ["run", str(p), "--steps", "3", "--no-progress", "--out", str(tmp_path / "r")],
                       code=1)
    assert err == ("neurosim: error: group 't' (basic.leaky): output 'out' has 4 NaN/infinite value(s) at "
                   "step 0 (--no-check-finite to skip this check)\n")
    assert [w for w in seen if issubclass(w.category, RuntimeWarning)] == []
    # not hidden for good: without the check, numpy's warning is the user's only sign
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        assert main(["run", str(p), "--steps", "2", "--no-progress", "--no-check-finite",
                     "--out", str(tmp_path / "r2")]) == 0
    assert any("overflow" in str(w.message) for w in seen)
    assert np.geterr()["over"] == "warn"        # the caller's setting is left as it was


def test_worker_threads_take_the_callers_warning_setting():
    """A parallel generation's tasks on worker threads warn as the main thread
    has it (quiet during a checked step, loud otherwise)."""
    from neurosim.runtime import _WorkerPool

    class Overflow:
        mean_us = 1.0

        def run(self, step, tick, check):
            np.float32(3e38) * np.float32(10.0)

    pool = _WorkerPool(1)
    try:
        for quiet in (True, False):
            with warnings.catch_warnings(record=True) as seen:
                warnings.simplefilter("always")
                with np.errstate(over="ignore" if quiet else "warn"):
                    pool.run([Overflow(), Overflow()], 0, 0, True)
            assert bool(seen) is not quiet
    finally:
        pool.close()


# ------------------------------------------------------------------ scripts
def test_place_fields_help_shows_dataset():
    r = subprocess.run([sys.executable, str(ROOT / "scripts" / "place_fields.py"), "--help"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 0, r.stderr
    assert "--dataset {synthetic,nordland}" in r.stdout and "lpmp_nordland.py" in r.stdout
    assert "(Figs. 9, 11, 12 of\n\noptions" not in r.stdout        # the description is whole


def test_subprocess_mistake_has_no_traceback(tmp_path):
    r = subprocess.run([sys.executable, "-m", "neurosim.cli", "run", DEMO, "--seed", "-1", "--steps", "1"],
                       capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert r.stderr.strip().count("\n") == 0                      # one line
