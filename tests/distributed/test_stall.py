"""A node that stalls (its process suspended past the peers' ``--timeout``)
reports itself when it wakes, not its healthy peer; the peer names it."""
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from neurosim.control import request
from neurosim.distributed import free_ports

pytestmark = pytest.mark.slow   # two Zenoh nodes as processes

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"


def test_a_stalled_node_reports_itself(tmp_path):
    net = tmp_path / "demo_stall.yaml"
    net.write_text(f"include: {DEMO}\nnetwork: demo_stall\nplacement:\n  sensor: [points]\n  brain: [protos, winner, trace]\n")
    ports = free_ports(2)
    eps = [f"tcp/127.0.0.1:{p}" for p in ports]
    run_id = f"stall{os.getpid()}"
    procs = {}
    for i, node in enumerate(("sensor", "brain")):
        cmd = [sys.executable, "-m", "neurosim.cli", "node", str(net), "--node", node, "--run", run_id,
               "--listen", eps[i], "--steps", "1000000", "--no-progress", "--timeout", "2"]
        if i:
            cmd += ["--connect", eps[0]]
        procs[node] = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                                       start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while True:   # until the run is under way (the brain's own step)
            try:
                if request(f"neurosim/demo_stall/{run_id}", "brain", "status", connect=eps[1:], timeout=5)["step"] > 20:
                    break
            except Exception:
                pass
            assert time.monotonic() < deadline
            time.sleep(0.05)
        procs["brain"].send_signal(signal.SIGSTOP)
        _out, sensor_err = procs["sensor"].communicate(timeout=60)   # the sensor gives up on it...
        procs["brain"].send_signal(signal.SIGCONT)                  # ...then the brain wakes
        _out, brain_err = procs["brain"].communicate(timeout=60)
    finally:
        for p in procs.values():
            p.kill()
    assert procs["sensor"].returncode == 1 and "node 'brain' stopped answering" in sensor_err, sensor_err
    assert procs["brain"].returncode == 1, brain_err
    assert "node 'brain' stalled: node 'sensor' waited 2 s for it and stopped at step" in brain_err, brain_err
