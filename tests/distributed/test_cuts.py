"""Coordinated cuts: a save or a stop asked of one node of a synchronous run
(``ctl save``, ``ctl stop``, SIGTERM to ``launch``) happens on every node before
the same step, so that the saved states are one consistent cut: resumed, it
continues exactly as the uninterrupted run.

Synchronised on the nodes' steps (the operator's ``status``), every wait bounded."""
import hashlib
import os
import json
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim import TransportError, session
from neurosim.auth import read_auth
from neurosim.control import request
from neurosim.distributed import launch
from neurosim.spec import load_spec

pytestmark = pytest.mark.slow   # Zenoh nodes as processes

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"
NETS = {
    "two": "sensor: [points]\n  brain: [protos, winner, trace]\n",
    "three": "sensor: [points]\n  cortex: [protos]\n  motor: [winner, trace]\n",
}


def _launch_endless(net, out, *extra):
    """`neurosim launch` of an endless run writing to ``out`` (the test stops it)."""
    return subprocess.Popen([sys.executable, "-m", "neurosim.cli", "launch", str(net), "--steps", "1000000",
                             "--out", str(out), *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, cwd=ROOT, start_new_session=True)


def _end(proc):
    """Stop a launch left running by a failed test: SIGTERM first (its nodes stop
    with it), then SIGKILL (its nodes then get SIGTERM from the kernel)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()


def _net(tmp_path, name):
    p = tmp_path / f"demo_{name}.yaml"
    p.write_text(f"include: {DEMO}\nnetwork: demo_{name}\nplacement:\n  {NETS[name]}")
    return p


def _operator(out: Path, timeout=60):
    """The run id, the nodes' endpoints and the operator's credentials of the
    launch writing to ``out`` (its launch.json, written once the nodes started)."""
    deadline = time.monotonic() + timeout
    while not (out / "launch.json").exists():
        assert time.monotonic() < deadline, "launch wrote no launch.json"
        time.sleep(0.05)
    info = json.loads((out / "launch.json").read_text())
    return info["run_id"], list(info["endpoints"].values()), read_auth(info["operator"])


def _status(prefix, node, ports_or_eps, auth, step, timeout=60):
    deadline = time.monotonic() + timeout
    while True:
        try:
            st = request(prefix, node, "status", connect=ports_or_eps, auth=auth, timeout=5)
            if st["step"] >= step:
                return st
        except TransportError:   # (not listening yet)
            pass
        assert time.monotonic() < deadline, f"{node} never reached step {step}"
        time.sleep(0.05)


def _same_as_one_process(run_dir: Path, tmp_path, start=0, seed=5):
    """The recordings of ``run_dir`` equal steps ``start…`` of one uninterrupted process."""
    arrays = {f.stem: np.load(f) for f in run_dir.glob("*.npy")}
    assert arrays
    n = start + max(len(a) for a in arrays.values())
    ref_dir = tmp_path / f"ref{n}"
    if not ref_dir.exists():
        session.run(load_spec(DEMO), steps=n, seed=seed, out_dir=ref_dir)
    for k, a in arrays.items():
        ref = np.load(ref_dir / f"{k}.npy")[start:start + len(a)]
        assert hashlib.sha256(a.tobytes()).digest() == hashlib.sha256(ref.tobytes()).digest(), k
    return {k: len(a) for k, a in arrays.items()}


@pytest.mark.parametrize("name", ["two", "three"])
def test_ctl_save_is_one_cut_that_resumes_bit_for_bit(tmp_path, name):
    net = _net(tmp_path, name)
    spec = load_spec(net)
    nodes = list(spec.placement)
    out = tmp_path / "run"
    proc = _launch_endless(net, out, "--seed", "5", "--save-state", str(tmp_path / "end"))
    try:
        run_id, eps, op = _operator(out)
        prefix = f"neurosim/demo_{name}/{run_id}"
        _status(prefix, nodes[-1], eps, op, 40)
        reply = request(prefix, nodes[-1], "save", connect=eps, auth=op)
        at = reply["saving_at_step"]
        assert reply["nodes"] == "all" and at > 40
        # every node saves its part before step `at`; keep the cut before the end-of-run save replaces it
        cut = tmp_path / "cut"
        for node in nodes:
            deadline = time.monotonic() + 60
            m = tmp_path / "end" / node / "manifest.json"
            while not (m.exists() and json.loads(m.read_text())["step"] == at):
                assert time.monotonic() < deadline, f"{node} did not save at step {at}"
                time.sleep(0.02)
            shutil.copytree(tmp_path / "end" / node, cut / node)
        stop = request(prefix, nodes[0], "stop", connect=eps, auth=op)
        assert stop["stopping_at_step"] > at
        _out, err = proc.communicate(timeout=120)
    finally:
        _end(proc)
    assert proc.returncode == 0, err
    for node in nodes:   # the stop was one cut too: every node ends at the same step
        m = json.loads((out / f"manifest-{node}.json").read_text())
        assert m["end_step"] == stop["stopping_at_step"] and m["stopped"] == "stopped by request", m
    _same_as_one_process(out, tmp_path)
    # the cut resumes exactly where it was taken
    launch(net, spec, steps=60, seed=5, out_dir=tmp_path / "resumed", load_state=cut)
    lengths = _same_as_one_process(tmp_path / "resumed", tmp_path, start=at)
    assert set(lengths.values()) == {60}


def test_sigterm_to_launch_stops_every_node_at_one_step_and_saves(tmp_path):
    net = _net(tmp_path, "two")
    out = tmp_path / "run"
    proc = _launch_endless(net, out, "--seed", "5", "--save-state", str(tmp_path / "state"))
    try:
        run_id, eps, op = _operator(out)
        _status(f"neurosim/demo_two/{run_id}", "brain", eps, op, 40)
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=60)
    finally:
        _end(proc)
    assert proc.returncode == 0, err
    ends = {}
    for node in ("sensor", "brain"):
        m = json.loads((out / f"manifest-{node}.json").read_text())
        assert m["stopped"] == "signal", m
        ends[node] = m["end_step"]
        assert json.loads((tmp_path / "state" / node / "manifest.json").read_text())["step"] == m["end_step"]
    assert len(set(ends.values())) == 1, ends
    _same_as_one_process(out, tmp_path)
    assert not list(out.glob("auth-*"))
    # and the saved cut resumes bit for bit
    launch(net, load_spec(net), steps=40, seed=5, out_dir=tmp_path / "resumed", load_state=tmp_path / "state")
    _same_as_one_process(tmp_path / "resumed", tmp_path, start=ends["brain"])


def test_launch_save_then_resume_equals_the_whole_run_cli(tmp_path):
    """As the issue writes it: `launch networks/demo_split.yaml --steps 500
    --save-state S`, then `--load-state S --steps 500`, equals `--steps 1000`."""
    net = ROOT / "networks" / "demo_split.yaml"
    cli = [sys.executable, "-m", "neurosim.cli", "launch", str(net)]

    def launch_cli(*args):
        r = subprocess.run([*cli, *args], capture_output=True, text=True, cwd=ROOT, timeout=300)
        assert r.returncode == 0, r.stderr
    launch_cli("--steps", "500", "--save-state", str(tmp_path / "S"), "--out", str(tmp_path / "a"))
    launch_cli("--load-state", str(tmp_path / "S"), "--steps", "500", "--out", str(tmp_path / "b"))
    launch_cli("--steps", "1000", "--out", str(tmp_path / "whole"))
    keys = [f.stem for f in (tmp_path / "whole").glob("*.npy")]
    assert keys
    for k in keys:
        both = np.concatenate([np.load(tmp_path / "a" / f"{k}.npy"), np.load(tmp_path / "b" / f"{k}.npy")])
        whole = np.load(tmp_path / "whole" / f"{k}.npy")
        assert both.shape == whole.shape and hashlib.sha256(both.tobytes()).digest() == \
            hashlib.sha256(whole.tobytes()).digest(), k


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/status").read_text().split("State:")[1].split()[0]
    except (FileNotFoundError, IndexError):
        return False
    return state != "Z"   # (a zombie has ended; nobody may reap it in a container)


# The kernel sends the parent-death signal once per exiting thread of launch: a
# node that took the repeat for a second Ctrl-C stopped at once ("end of data" on
# its peer), one that got it after its run loop died before its manifest.
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_kill_9_of_launch_leaves_no_orphan(tmp_path):
    net = _net(tmp_path, "two")
    out = tmp_path / "run"
    proc = _launch_endless(net, out)
    pids = []
    try:
        run_id, eps, op = _operator(out)
        pids = list(json.loads((out / "launch.json").read_text())["pids"].values())
        _status(f"neurosim/demo_two/{run_id}", "brain", eps, op, 20)
        proc.kill()
        proc.wait(timeout=10)
        deadline = time.monotonic() + 30
        while any(_alive(p) for p in pids):
            assert time.monotonic() < deadline, "launch's nodes outlived it"
            time.sleep(0.05)
    finally:
        _end(proc)
        for p in pids:
            if _alive(p):
                os.kill(p, signal.SIGKILL)
    # both ended cleanly, by the signal (the producer may instead see its consumer end first)
    ends = {n: json.loads((out / f"manifest-{n}.json").read_text()) for n in ("sensor", "brain")}
    assert ends["brain"]["stopped"] == "signal" and ends["sensor"]["stopped"] in ("signal", "end of data"), {n: e["stopped"] for n, e in ends.items()}
