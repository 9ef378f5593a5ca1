"""`--zenoh-config` passes Zenoh's own TLS settings through: two nodes over mutual
TLS on loopback (certificates made here with openssl) give the single-process
recordings."""
import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neurosim import session
from neurosim.distributed import free_ports
from neurosim.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"

pytestmark = pytest.mark.skipif(shutil.which("openssl") is None, reason="openssl is needed to make test certificates")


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
