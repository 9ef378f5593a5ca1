"""A distributed run is closed to whoever does not hold its credentials: a
foreign Zenoh session (no credentials) cannot publish an accepted sample, stop
the run, set or read a parameter, read activity, squat a node name or make a node
write a file — against ``neurosim launch`` and against nodes started by hand with
``neurosim auth`` credentials on ``--listen tcp/127.0.0.1:PORT``. The viewer's
credentials read but do not control; the operator's control. Each attacked run
ends bit-identical to the undisturbed one.

The attacks are synchronised on the run's step (the operator's ``status``),
never on sleeps, and every wait is bounded."""
import hashlib
import json
import os
import stat
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim import SpecError, TransportError, session
from neurosim.auth import access_control, check_exposure, read_auth, write_credentials
from neurosim.control import request, watch
from neurosim.distributed import free_ports, launch
from neurosim.spec import load_spec
from neurosim.transport import Encoder, endpoints_of, open_session, zenoh_config

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"
STEPS = 10**6      # more than the attacks need: the operator stops the run after them
PLACEMENT = "sensor: [points]\n  brain: [protos, winner, trace]\n"


def _net(tmp_path):
    p = tmp_path / "demo_sec.yaml"
    p.write_text(f"include: {DEMO}\nnetwork: demo_sec\nplacement:\n  {PLACEMENT}")
    return p


def _same_as_undisturbed(run_dir: Path, tmp_path):
    """The attacked run's recordings equal the first steps of the same run in one
    process, undisturbed, bit for bit (the run was stopped at some step)."""
    arrays = {f.stem: np.load(f) for f in run_dir.glob("*.npy")}
    assert arrays and min(len(a) for a in arrays.values()) > 50
    res = session.run(load_spec(DEMO), steps=max(len(a) for a in arrays.values()), seed=3, out_dir=tmp_path / "ref")
    assert set(arrays) == set(res.manifest["recordings"])
    for k, a in arrays.items():
        ref = np.load(tmp_path / "ref" / f"{k}.npy")[:len(a)]
        assert hashlib.sha256(a.tobytes()).digest() == hashlib.sha256(ref.tobytes()).digest(), k


def _wait_step(prefix, node, endpoints, operator, step, timeout=60):
    """The run's clock: the operator's ``status`` of ``node``, until it reaches ``step``."""
    deadline = time.monotonic() + timeout
    while True:
        try:
            st = request(prefix, node, "status", connect=endpoints, auth=operator, timeout=10)
        except TransportError as e:   # the nodes are still starting (not listening yet)
            assert time.monotonic() < deadline, e
            time.sleep(0.2)
            continue
        if st["step"] >= step:
            return st["step"]
        assert time.monotonic() < deadline, f"node {node} stayed at step {st['step']}"
        time.sleep(0.05)


def _attack(prefix, endpoints, operator, viewer, tmp_path) -> dict:
    """Everything the issue's attacker did, with no credentials, then with the
    viewer's; returns what got through (the test asserts it is nothing)."""
    got = {}
    start = _wait_step(prefix, "brain", endpoints, operator, 50)
    # 1. a client without credentials is refused at connection
    for ep in endpoints:
        with pytest.raises(TransportError, match="cannot open a Zenoh session"):
            with open_session(zenoh_config(connect=[ep], mode="client")):
                pass
    # 2. a peer without credentials: the nodes never admit it (no peer), so nothing it sends counts
    heard = []
    with open_session(zenoh_config(connect=endpoints)) as s:
        import zenoh   # (only what comes from the nodes: not this session's own puts)
        s.declare_subscriber(f"{prefix}/**", lambda smp: heard.append(str(smp.key_expr)),
                             allowed_origin=zenoh.Locality.REMOTE)
        token = s.liveliness().declare_token(f"{prefix}/_node/brain/alive")     # squat a node name
        forged = Encoder(np.full(8, 7.0, np.float32))
        for k in range(200):
            s.put(f"{prefix}/points/out", bytes(forged.encode(start + k)))     # data for the coming steps
        s.put(f"{prefix}/_node/sensor/progress", json.dumps({"step": 1, "end": "completed"}).encode())
        s.put(f"{prefix}/_node/sensor/progress", json.dumps({"step": 1, "end": "error", "error": "pwned"}).encode())
        for sel in ("ctl/stop", "ctl/param?group=protos&name=vigilance&value=0.2", "ctl/status",
                    f"ctl/save?dir={tmp_path / 'evil'}", "ctl/save", "ctl/watch?output=protos.out", "hello"):
            for node in ("sensor", "brain"):
                got.setdefault("replies", []).extend(r for r in s.get(f"{prefix}/_node/{node}/{sel}", timeout=0.3))
        got["peers"] = list(s.info.peers_zid())
        _wait_step(prefix, "brain", endpoints, operator, start + 20)   # (the run went on meanwhile)
        token.undeclare()
    got["heard"] = [k for k in heard if "/_node/" not in k or "/alive" not in k]
    # 3. the viewer: reads (status, watch) but controls nothing and publishes nothing
    st = request(prefix, "brain", "status", connect=endpoints[1:], auth=viewer)
    assert st["node"] == "brain" and "protos" in st["timings_us"]
    seen = []
    assert watch(prefix, "brain", "protos.out", connect=endpoints[1:], count=2, auth=viewer,
                 on_array=lambda step, a: seen.append(step)) == 2
    for command, params in (("stop", ""), ("param", "group=protos&name=vigilance&value=0.2"), ("save", "")):
        with pytest.raises(TransportError, match="did not answer"):
            request(prefix, "brain", command, params, connect=endpoints[1:], auth=viewer, timeout=1.5)
    with open_session(zenoh_config(connect=endpoints[1:], auth=viewer, mode="client")) as s:
        now = _wait_step(prefix, "brain", endpoints, operator, 0)
        for k in range(200):
            s.put(f"{prefix}/points/out", bytes(Encoder(np.full(8, 7.0, np.float32)).encode(now + k)))
    # the operator may (a positive control: the access list does not deny everything)
    assert request(prefix, "brain", "param", "group=protos&name=vigilance", connect=endpoints, auth=operator)[
        "value"] == 0.85
    request(prefix, "brain", "stop", connect=endpoints, auth=operator)
    return got


def _assert_nothing_got_through(got, tmp_path):
    assert got["peers"] == [] and got["replies"] == [] and got["heard"] == []
    assert not (tmp_path / "evil").exists()


@pytest.mark.slow
def test_a_launched_run_is_closed_to_a_foreign_session(tmp_path):
    net = _net(tmp_path)
    info, result, got = {}, {}, {}
    started = threading.Event()

    def run():
        try:
            result["summary"] = launch(net, load_spec(net), steps=STEPS, seed=3, out_dir=tmp_path / "run",
                                       on_start=lambda i: (info.update(i), started.set()))
        except Exception as e:   # (reported by the assertion below)
            result["error"] = e
            started.set()

    t = threading.Thread(target=run)
    t.start()
    try:
        assert started.wait(60) and "error" not in result, result
        operator, viewer = read_auth(info["operator"]), read_auth(info["viewer"])
        # the credentials are the owner's only
        assert stat.S_IMODE(os.stat(info["operator"]).st_mode) == 0o600
        eps = [info["endpoints"]["sensor"], info["endpoints"]["brain"]]
        assert all(e.startswith("tcp/127.0.0.1:") for e in eps)
        got = _attack(f"neurosim/demo_sec/{info['run_id']}", eps, operator, viewer, tmp_path)
    finally:
        t.join(timeout=120)
    assert not t.is_alive() and "error" not in result, result
    _assert_nothing_got_through(got, tmp_path)
    nodes = result["summary"]["nodes"]
    assert all(n["stopped"] == "stopped by request" for n in nodes.values()), nodes   # (one cut: both nodes)
    assert all(n["exit_code"] == 0 for n in nodes.values()), nodes
    _same_as_undisturbed(tmp_path / "run", tmp_path)
    assert not list((tmp_path / "run").glob("auth-*"))      # the run's credentials die with it


@pytest.mark.slow
def test_nodes_with_auth_files_are_closed_to_a_foreign_session(tmp_path):
    net = _net(tmp_path)
    cli = [sys.executable, "-m", "neurosim.cli"]
    made = subprocess.run([*cli, "auth", str(net), "-o", str(tmp_path / "creds")], capture_output=True, text=True,
                          cwd=ROOT, timeout=60)
    assert made.returncode == 0, made.stderr
    ports = free_ports(2)
    eps = [f"tcp/127.0.0.1:{p}" for p in ports]
    run_id = f"sec{os.getpid()}"
    procs = []
    for i, node in enumerate(("sensor", "brain")):
        procs.append(subprocess.Popen(
            [*cli, "node", str(net), "--node", node, "--run", run_id, "--listen", eps[i], "--connect", eps[1 - i],
             "--auth", str(tmp_path / "creds" / f"{node}.json"), "--steps", str(STEPS), "--seed", "3",
             "--out", str(tmp_path / "run"), "--no-progress", "--timeout", "5"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT, start_new_session=True))
    try:
        got = _attack(f"neurosim/demo_sec/{run_id}", eps, read_auth(tmp_path / "creds" / "operator.json"),
                      read_auth(tmp_path / "creds" / "viewer.json"), tmp_path)
        outs = [p.communicate(timeout=120) for p in procs]
    finally:
        for p in procs:
            p.kill()
    assert [p.returncode for p in procs] == [0, 0], outs
    assert not any("unauthenticated" in err for _out, err in outs)
    _assert_nothing_got_through(got, tmp_path)
    _same_as_undisturbed(tmp_path / "run", tmp_path)


@pytest.mark.slow
def test_a_node_off_loopback_needs_authentication(tmp_path):
    port = free_ports(1)[0]
    base = [sys.executable, "-m", "neurosim.cli", "node", str(DEMO), "--node", "main", "--steps", "3",
            "--no-progress", "--listen", f"tcp/0.0.0.0:{port}"]
    refused = subprocess.run(base, capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert refused.returncode == 2 and "Traceback" not in refused.stderr
    assert (f"endpoint tcp/0.0.0.0:{port} is not on loopback and nobody would have to authenticate on it"
            in refused.stderr)
    assert "--auth FILE" in refused.stderr and "--insecure" in refused.stderr
    files = write_credentials(tmp_path / "creds", {"main": ("points",)}, "neurosim/demo/*")
    ok = subprocess.run([*base, "--auth", str(files["main"])], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert ok.returncode == 0, ok.stderr
    insecure = subprocess.run([*base, "--insecure"], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert insecure.returncode == 0, insecure.stderr


# ------------------------------------------------------------ no processes
def test_nothing_listens_and_multicast_is_off_unless_asked(tmp_path):
    listen, connect, whole = endpoints_of(zenoh_config())
    assert listen == [] and connect == []
    conf = zenoh_config()
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False
    quiet = tmp_path / "quiet.json5"
    quiet.write_text('{ mode: "peer", connect: { endpoints: ["tls/robot:7447"] } }')
    conf = zenoh_config(config_file=str(quiet))
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is False   # the file did not ask
    assert endpoints_of(conf)[:2] == ([], ["tls/robot:7447"])
    loud = tmp_path / "loud.json5"
    loud.write_text('{ scouting: { multicast: { enabled: true } }, listen: { endpoints: ["tcp/127.0.0.1:0"] } }')
    conf = zenoh_config(config_file=str(loud))
    assert json.loads(conf.get_json("scouting/multicast/enabled")) is True
    assert endpoints_of(conf)[0] == ["tcp/127.0.0.1:0"]
    assert json.loads(zenoh_config(mode="client").get_json("mode")) == "client"


def test_exposure_rules():
    nobody = {"transport": {"auth": {"usrpwd": {}}, "link": {"tls": {}}}}
    assert check_exposure(["tcp/127.0.0.1:7447"], ["tcp/[::1]:7448", "tcp/localhost:1"], nobody, False) == [
        "tcp/127.0.0.1:7447", "tcp/[::1]:7448", "tcp/localhost:1"]
    for ep in ("tcp/0.0.0.0:7447", "tcp/[::]:0", "tcp/robot.local:7447", "udp/192.168.1.2:7447"):
        with pytest.raises(SpecError, match="is not on loopback"):
            check_exposure([ep], [], nobody, False)
        assert check_exposure([ep], [], nobody, True) == []
    mtls = {"transport": {"link": {"tls": {"enable_mtls": True, "root_ca_certificate": "ca.pem"}}}}
    assert check_exposure(["tls/0.0.0.0:7447"], [], mtls, False) == []
    with pytest.raises(SpecError, match="tcp/0.0.0.0:7448"):   # a plaintext listener beside the TLS one
        check_exposure(["tls/0.0.0.0:7447", "tcp/0.0.0.0:7448"], [], mtls, False)
    usrpwd = {"transport": {"auth": {"usrpwd": {"dictionary_file": "users.txt"}}}}
    assert check_exposure(["tcp/0.0.0.0:7447"], ["tcp/robot:7447"], usrpwd, False) == []


def test_credentials_are_private_fresh_and_checked(tmp_path):
    placement = {"sensor": ("points",), "brain": ("protos", "winner")}
    files = write_credentials(tmp_path / "c", placement, "neurosim/n/r")
    assert set(files) == {"sensor", "brain", "operator", "viewer"}
    assert stat.S_IMODE(os.stat(tmp_path / "c").st_mode) == 0o700
    users = (tmp_path / "c" / "users.txt").read_text().split()
    assert len(users) == 4 and len({u.split(":")[1] for u in users}) == 4   # one password each
    node, op = read_auth(files["brain"]), read_auth(files["operator"])
    assert node["user"] == "brain" and Path(node["dictionary_file"]).is_file()
    # the folder works where it is copied (the node's machine): the dictionary is found beside the file
    assert json.loads(files["brain"].read_text())["dictionary_file"] == "users.txt"
    import shutil
    shutil.copytree(tmp_path / "c", tmp_path / "elsewhere")
    assert read_auth(tmp_path / "elsewhere" / "brain.json")["dictionary_file"] == str(
        (tmp_path / "elsewhere" / "users.txt").resolve())
    assert "dictionary_file" not in op and "access_control" not in op     # a client cannot admit others
    with pytest.raises(SpecError, match="exists and is not empty"):
        write_credentials(tmp_path / "c", placement, "neurosim/n/r")
    with pytest.raises(SpecError, match="reserved for a control role"):
        write_credentials(tmp_path / "d", {"operator": ("points",)}, "neurosim/n/r")
    os.chmod(files["viewer"], 0o644)
    with pytest.raises(SpecError, match="readable by other users"):
        read_auth(files["viewer"])
    bad = tmp_path / "bad.json"
    bad.write_text('{"user": "x"}')
    os.chmod(bad, 0o600)
    with pytest.raises(SpecError, match="expected a JSON object with 'user' and 'password'"):
        read_auth(bad)
    with pytest.raises(SpecError, match="file not found"):
        read_auth(tmp_path / "none.json")


def test_access_control_denies_by_role():
    acl = access_control({"sensor": ("points",), "brain": ("protos",)}, "neurosim/n/r")
    rules = {r["id"]: r for r in acl["rules"]}
    by_subject = {p["subjects"][0]: [k for rid in p["rules"] for k in rules[rid]["key_exprs"]] for p in acl["policies"]}
    assert by_subject["node_sensor"] == ["neurosim/n/r/protos/**", "neurosim/n/r/_node/brain/**"]
    assert by_subject["node_brain"] == ["neurosim/n/r/points/**", "neurosim/n/r/_node/sensor/**"]
    assert by_subject["operator"] == ["**"]
    assert set(by_subject["viewer"]) == {"**", *(f"neurosim/n/r/_node/*/ctl/{c}" for c in ("stop", "save", "param"))}
    assert all(r["permission"] == "deny" for r in acl["rules"])
