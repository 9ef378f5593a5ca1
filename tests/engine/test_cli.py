"""The command line: exit codes, one-line messages without tracebacks, the run
directory (manifest + streamed recordings), plot, graph, plan, list, schema."""
import json
import re
import subprocess
import sys

import numpy as np
import pytest

from neurosim.cli import main

from .helpers import write

DEMO = "networks/demo.yaml"


def test_run_writes_manifest_and_recordings(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", DEMO, "--steps", "50", "--out", str(out), "--seed", "2", "--no-progress",
                 "--profile", "--set", "vigilance=0.8", "--record", "winner"]) == 0
    text = capsys.readouterr().out
    assert "demo: 50 steps" in text and "mean µs" in text
    m = json.loads((out / "manifest.json").read_text())
    for key in ("network_hash", "params", "seed", "versions", "timings_us", "recordings", "steps_per_s"):
        assert key in m
    assert m["params"]["vigilance"] == 0.8 and m["seed"] == 2 and m["steps"] == 50
    assert set(m["timings_us"]) == {"points", "protos", "winner", "trace"}
    a = np.load(out / "protos.out.npy", allow_pickle=False)
    assert a.shape == (50, 64)
    assert "winner.out" in m["recordings"]


def test_default_network_runs_on_the_synthetic_world(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "--steps", "12", "--out", str(out), "--no-progress"]) == 0
    m = json.loads((out / "manifest.json").read_text())
    assert m["network"] == "world_views" and m["steps"] == 12
    recruited = np.load(out / "views.recruited.npy")
    assert recruited.sum() in range(1, 13)  # view cells recruited one-shot as the robot moves


def test_run_save_and_resume(tmp_path):
    ck = tmp_path / "ck"
    assert main(["run", DEMO, "--steps", "30", "--out", str(tmp_path / "a"), "--no-progress",
                 "--save-state", str(ck)]) == 0
    assert main(["run", DEMO, "--steps", "30", "--out", str(tmp_path / "b"), "--no-progress",
                 "--load-state", str(ck)]) == 0
    m = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert m["start_step"] == 30 and m["end_step"] == 60


@pytest.mark.parametrize("args, code, message", [
    (["check", "nowhere.yaml"], 2, "neurosim: error: nowhere.yaml: file not found"),
    (["run", DEMO, "--steps", "3", "--set", "vigilanse=0.1"], 2, "did you mean 'vigilance'?"),
    (["run", DEMO, "--steps", "3", "--set", "vigilance=2"], 2, "expected a float in the range [0, 1], got 2"),
    (["run", DEMO, "--steps", "3", "--load-state", "no_such_dir"], 2, "checkpoint directory not found"),
    (["list", "basic.protoype"], 2, "did you mean 'basic.prototypes'?"),
])
@pytest.mark.slow
def test_user_errors_exit_2_without_traceback(args, code, message, tmp_path):
    r = subprocess.run([sys.executable, "-m", "neurosim.cli", *args, "--help"] if False else
                       [sys.executable, "-m", "neurosim.cli", *args],
                       capture_output=True, text=True, cwd=".", timeout=120)
    assert r.returncode == code, r.stderr
    assert message in r.stderr
    assert "Traceback" not in r.stderr


def test_runtime_error_exits_1_and_keeps_state(tmp_path, capsys):
    net = write(tmp_path, """
    network: t
    groups:
      bad: {type: test.raises, params: {at: 3}}
    """)
    from . import fixtures  # noqa: F401
    ck = tmp_path / "ck"
    assert main(["run", str(net), "--steps", "2", "--no-progress", "--out", str(tmp_path / "a"),
                 "--save-state", str(ck)]) == 0
    before = (ck / "manifest.json").read_text()
    code = main(["run", str(net), "--steps", "10", "--no-progress", "--out", str(tmp_path / "b"),
                 "--save-state", str(ck)])
    assert code == 1
    assert "group 'bad' (test.raises) failed at step 3" in capsys.readouterr().err
    assert (ck / "manifest.json").read_text() == before  # the saved state is intact
    m = json.loads((tmp_path / "b" / "manifest.json").read_text())
    assert m["stopped"] == "error" and m["steps"] == 3


@pytest.mark.slow
def test_plot_graph_plan_list_schema(tmp_path, capsys):
    out = tmp_path / "run"
    main(["run", DEMO, "--steps", "20", "--out", str(out), "--no-progress"])
    assert main(["plot", str(out)]) == 0
    assert (out / "activity.png").stat().st_size > 5000
    assert main(["graph", DEMO, "-o", str(tmp_path / "g.png")]) == 0
    assert (tmp_path / "g.png").stat().st_size > 5000
    assert main(["graph", DEMO, "-o", str(tmp_path / "g.dot")]) == 0
    dot = (tmp_path / "g.dot").read_text()
    assert '"points" -> "protos"' in dot and "one_to_all" in dot
    capsys.readouterr()
    assert main(["plan", DEMO]) == 0
    plan = capsys.readouterr().out
    assert "generation 0: points" in plan and "learning: one_shot on points.out → protos (in)" in plan
    assert main(["list", "basic.prototypes"]) == 0
    text = capsys.readouterr().out
    assert "vigilance: a float in the range [0, 1], default 0.9" in text and "s_k = 1" in text
    assert main(["schema", "-o", str(tmp_path / "s.json")]) == 0
    schema = json.loads((tmp_path / "s.json").read_text())
    assert "basic.prototypes" in schema["properties"]["groups"]["additionalProperties"]["properties"]["type"]["enum"]


@pytest.mark.slow
def test_sigterm_stops_cleanly_and_saves(tmp_path):
    ck = tmp_path / "ck"
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "run", DEMO, "--steps", "100000000",
                             "--out", str(out), "--save-state", str(ck)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        # synchronise on the progress bar reporting steps done (not on a sleep)
        buf = ""
        for ch in iter(lambda: proc.stderr.read(1), ""):
            buf += ch
            if re.search(r"\b[1-9][0-9]*/100000000 \[", buf):
                break
        proc.send_signal(15)
        stdout, stderr = proc.communicate(timeout=60)
    finally:
        proc.kill()
    assert proc.returncode == 0, stderr
    assert "signal" in stdout
    m = json.loads((ck / "manifest.json").read_text())
    assert m["step"] > 0


def test_list_says_where_a_types_memory_lives(capsys):
    assert main(["list", "basic.prototypes"]) == 0
    text = capsys.readouterr().out
    assert "memory:\n    on the weights of its incoming links (in), by their rule" in text
    assert main(["list", "place.pr_batch"]) == 0
    text = capsys.readouterr().out
    assert "in its own state (prototypes): the landmark prototypes" in text
    assert main(["list", "neocortex.minicolumns"]) == 0
    text = capsys.readouterr().out
    assert "rules (checked when the file is read):\n    k_min (…) must not exceed k_max (…)" in text
    assert "winners int32[" in text     # outputs from the class declaration, with their dtype


def test_out_naming_a_file_is_a_clear_error(tmp_path, capsys):
    f = tmp_path / "notes.txt"
    f.write_text("keep me")
    assert main(["run", DEMO, "--steps", "3", "--out", str(f), "--no-progress"]) == 2
    assert "this is a file; the run needs a folder" in capsys.readouterr().err
    assert f.read_text() == "keep me"
