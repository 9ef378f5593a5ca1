"""`--zenoh-config` passes Zenoh's own TLS settings through: two nodes over mutual
TLS on loopback (certificates made here with openssl) give the single-process
recordings."""
import hashlib
import json
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim import session
from neurosim.distributed import free_ports
from neurosim.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"

pytestmark = [pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl is needed to make test certificates"),
              pytest.mark.slow]   # two nodes over TLS, ~8 s


def _certs(d: Path):
    def run(*a):
        subprocess.run(["openssl", *a], cwd=d, check=True, capture_output=True, timeout=60)
    run("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", "ca-key.pem", "-out", "ca.pem", "-days", "2",
        "-subj", "/CN=neurosim-test-ca", "-addext", "basicConstraints=critical,CA:TRUE",
        "-addext", "keyUsage=critical,keyCertSign,cRLSign")
    (d / "ext.cnf").write_text("basicConstraints=CA:FALSE\nsubjectAltName=DNS:localhost\n"
                               "keyUsage=digitalSignature,keyEncipherment\nextendedKeyUsage=serverAuth,clientAuth\n")
    for name in ("robot", "workstation"):
        run("req", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}-key.pem", "-out", f"{name}.csr",
            "-subj", "/CN=localhost")
        run("x509", "-req", "-in", f"{name}.csr", "-CA", "ca.pem", "-CAkey", "ca-key.pem", "-CAcreateserial",
            "-out", f"{name}.pem", "-days", "2", "-extfile", "ext.cnf")


def _config(d: Path, name: str) -> Path:
    tls = {"root_ca_certificate": str(d / "ca.pem"), "enable_mtls": True,
           "listen_private_key": str(d / f"{name}-key.pem"), "listen_certificate": str(d / f"{name}.pem"),
           "connect_private_key": str(d / f"{name}-key.pem"), "connect_certificate": str(d / f"{name}.pem")}
    conf = {"mode": "peer", "scouting": {"multicast": {"enabled": False}}, "transport": {"link": {"tls": tls}}}
    p = d / f"{name}.json5"
    p.write_text(json.dumps(conf))
    return p


def test_two_nodes_over_mutual_tls(tmp_path):
    _certs(tmp_path)
    net = tmp_path / "split.yaml"
    net.write_text(f"include: {DEMO}\nnetwork: demo_tls\nplacement:\n  sensor: [points]\n  brain: [protos, winner, trace]\n")
    port = free_ports(1)[0]
    out = tmp_path / "run"
    common = ["--run", "tls", "--steps", "60", "--seed", "1", "--out", str(out), "--no-progress", "--timeout", "10"]
    robot = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "node", str(net), "--node", "sensor",
                              "--zenoh-config", str(_config(tmp_path, "robot")),
                              "--listen", f"tls/localhost:{port}", *common],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    ws = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "node", str(net), "--node", "brain",
                           "--zenoh-config", str(_config(tmp_path, "workstation")),
                           "--connect", f"tls/localhost:{port}", *common],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT)
    try:
        outs = [p.communicate(timeout=120) for p in (robot, ws)]
    finally:
        robot.kill()
        ws.kill()
    assert robot.returncode == 0 and ws.returncode == 0, outs
    ref = session.run(load_spec(DEMO), steps=60, seed=1, out_dir=tmp_path / "single").manifest["recordings"]
    for key in ref:
        a = np.load(tmp_path / "single" / f"{key}.npy")
        b = np.load(out / f"{key}.npy")
        assert hashlib.sha256(a.tobytes()).digest() == hashlib.sha256(b.tobytes()).digest(), key


def _listening(pid: int) -> set[int]:
    """The TCP ports process ``pid`` listens on (from ``ss``)."""
    out = subprocess.run(["ss", "-ltnpH"], capture_output=True, text=True, timeout=10).stdout
    return {int(line.split()[3].rsplit(":", 1)[1]) for line in out.splitlines() if f"pid={pid}," in line}


@pytest.mark.skipif(shutil.which("ss") is None, reason="ss (iproute2) is needed to list listening sockets")
def test_the_tls_examples_listen_in_plaintext_nowhere(tmp_path):
    """The shipped example configurations, as the README uses them (host names
    and ports replaced by loopback): the robot listens on its TLS port only, the
    workstation on nothing, and the run completes."""
    certs = tmp_path / "certs"
    certs.mkdir()
    _certs(certs)
    for f in ("robot-tls.json5", "workstation-tls.json5"):
        shutil.copy(ROOT / "examples" / "zenoh" / f, tmp_path / f)
    net = tmp_path / "split.yaml"
    net.write_text(f"include: {DEMO}\nnetwork: demo_tls2\nplacement:\n  robot: [points]\n  brain: [protos, winner, trace]\n")
    port = free_ports(1)[0]
    common = ["--run", "tls2", "--steps", "300", "--no-progress", "--timeout", "10"]
    cli = [sys.executable, "-m", "neurosim.cli", "node", str(net)]
    robot = subprocess.Popen([*cli, "--node", "robot", "--zenoh-config", "robot-tls.json5",
                              "--listen", f"tls/localhost:{port}", *common],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    ws = subprocess.Popen([*cli, "--node", "brain", "--zenoh-config", "workstation-tls.json5",
                           "--connect", f"tls/localhost:{port}", *common],
                          stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        deadline = time.monotonic() + 60
        while port not in _listening(robot.pid):      # until the robot's node has opened its listener
            assert robot.poll() is None and time.monotonic() < deadline, robot.stderr.read() if robot.poll() else ""
            time.sleep(0.05)
        seen_robot, seen_ws = set(), set()
        while ws.poll() is None and robot.poll() is None and time.monotonic() < deadline:
            seen_robot |= _listening(robot.pid)
            seen_ws |= _listening(ws.pid)
            time.sleep(0.05)
        outs = [p.communicate(timeout=120) for p in (robot, ws)]
    finally:
        robot.kill()
        ws.kill()
    assert robot.returncode == 0 and ws.returncode == 0, outs
    assert seen_robot <= {port} and seen_ws == set(), (seen_robot, seen_ws)
