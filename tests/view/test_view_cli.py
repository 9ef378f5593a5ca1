"""The view's commands: their mistakes are one message and exit 2, and
`run --view` prints the page's URL with its token and serves it during the run."""
import re
import subprocess
import sys
import urllib.request
from pathlib import Path

import pytest

from neurosim.cli import main

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"


@pytest.mark.parametrize("argv, message", [
    (["view", "nowhere"], "nowhere: no such run folder or network file"),
    (["view", str(DEMO)], f"{DEMO}: a network file: to watch its running nodes give --run ID and --connect "
                          f"ENDPOINT (and --auth FILE); to watch a run of this process: neurosim run {DEMO} --view"),
    (["view", str(ROOT / "networks")], "networks: not a run folder (no manifest.json; a run's --out folder has one)"),
    (["view", str(ROOT / "networks"), "--rate", "0"], "--rate 0: expected steps per second in (0, 10000]"),
    (["run", str(DEMO), "--listen", "127.0.0.1:0"], "--listen is an option of --view: add --view"),
    (["run", str(DEMO), "--view", "--listen", "127.0.0.1:99999"],
     "--listen 127.0.0.1:99999: expected HOST:PORT with a port from 0 to 65535 (0: a free one)"),
])
def test_a_mistake_is_one_message_and_exit_2(argv, message, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err, err


def test_no_node_there_is_one_message_and_exit_1(capsys):
    assert main(["view", str(DEMO), "--run", "r1", "--connect", "tcp/127.0.0.1:1", "--timeout", "1"]) == 1
    err = capsys.readouterr().err
    assert "cannot open a Zenoh session" in err and "Traceback" not in err, err


def test_a_broken_manifest_is_named(tmp_path, capsys):
    (tmp_path / "manifest.json").write_text('{"network": "x", "spec": ')
    assert main(["view", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert f"{tmp_path / 'manifest.json'}: not a readable manifest" in err and "Traceback" not in err


@pytest.mark.slow   # a process
def test_run_view_prints_a_url_whose_page_is_served_while_it_runs(tmp_path):
    proc = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "run", str(DEMO), "--steps", "100000000",
                             "--view", "--view-paused", "--no-browser", "--no-progress", "--out", str(tmp_path / "r")],
                            stderr=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        line = proc.stderr.readline()
        m = re.fullmatch(r"neurosim view: (http://127\.0\.0\.1:(\d+)/\?token=([\w-]{20,}))\n", line)
        assert m, line
        with urllib.request.urlopen(m.group(1), timeout=10) as r:
            assert r.status == 200 and b"view.js" in r.read()
        with pytest.raises(urllib.error.HTTPError, match="403"):
            urllib.request.urlopen(f"http://127.0.0.1:{m.group(2)}/", timeout=10)
    finally:
        proc.terminate()              # paused: the signal stops it at its barrier
        out, err = proc.communicate(timeout=30)
    assert proc.returncode == 0, err
    assert "0 steps" in out and "signal" in out, out
