"""A network split over nodes (OS processes on loopback) gives the same
recordings and saved state as one process, bit for bit; faults stop the others
within a bounded time with a message naming the node and the step; nothing hangs.

Synchronisation is on step numbers (the nodes' progress messages, read from a
Zenoh session of the test), never on sleeps. Every wait is bounded."""
import hashlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from neurosim import checkpoint, session
from neurosim.distributed import free_ports, launch
from neurosim.spec import load_spec
from neurosim.transport import Encoder, open_session, zenoh_config

pytestmark = pytest.mark.slow   # every test starts Zenoh nodes as processes (3–8 s each)

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"
STEPS = 150

NETS = {
    "two": "sensor: [points]\n  brain: [protos, winner, trace]\n",
    "three": "sensor: [points]\n  cortex: [protos]\n  motor: [winner, trace]\n",
}


def split_file(tmp_path, name):
    p = tmp_path / f"demo_{name}.yaml"
    p.write_text(f"include: {DEMO}\nnetwork: demo_{name}\nplacement:\n  {NETS[name]}")
    return p


def digest(run_dir: Path, keys) -> dict:
    return {k: hashlib.sha256(np.load(run_dir / f"{k}.npy", allow_pickle=False).tobytes()).hexdigest() for k in keys}


def state_arrays(dirs) -> dict:
    out = {}
    for d in dirs:
        arrays, _ = checkpoint.read(d)
        out.update(arrays)
    return out


@pytest.fixture(scope="module")
def single(tmp_path_factory):
    d = tmp_path_factory.mktemp("single")
    res = session.run(load_spec(DEMO), steps=STEPS, seed=4, out_dir=d / "run", save_state=d / "state")
    return d, list(res.manifest["recordings"])


@pytest.mark.parametrize("split", ["two", "three"])
def test_split_is_bit_identical(tmp_path, single, split):
    ref_dir, keys = single
    net = split_file(tmp_path, split)
    out = tmp_path / "run"
    summary = launch(net, load_spec(net), steps=STEPS, seed=4, out_dir=out, save_state=tmp_path / "state")
    assert all(n["stopped"] == "completed" and n["steps"] == STEPS for n in summary["nodes"].values())
    assert digest(out, keys) == digest(ref_dir / "run", keys)
    ref = state_arrays([ref_dir / "state"])
    got = state_arrays(sorted((tmp_path / "state").iterdir()))
    assert ref.keys() == got.keys()
    for k in ref:
        assert np.array_equal(ref[k], got[k]), k


def _node_cmd(net, node, ports, i, run_id, *extra, fixtures=False):
    cmd = ["node", str(net), "--node", node, "--run", run_id, "--listen", f"tcp/127.0.0.1:{ports[i]}",
           "--no-progress", "--timeout", "3", "--wait-peers", "20"]
    for j, p in enumerate(ports):
        if j != i:
            cmd += ["--connect", f"tcp/127.0.0.1:{p}"]
    cmd += list(extra)
    pre = "import tests.engine.fixtures;" if fixtures else ""
    return [sys.executable, "-c", f"{pre}import sys; from neurosim.cli import main; sys.exit(main(sys.argv[1:]))", *cmd]


def _spawn(cmd):
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                            start_new_session=True)


def _run_nodes(net, run_id, steps, nodes: dict, fixtures=False):
    """Run the nodes ``{name: extra args}`` of ``net`` to their end (bounded);
    returns their (returncode, stderr) in the same order."""
    ports = free_ports(len(nodes))
    procs = [_spawn(_node_cmd(net, node, ports, i, run_id, "--steps", str(steps), *extra, fixtures=fixtures))
             for i, (node, extra) in enumerate(nodes.items())]
    try:
        errs = [p.communicate(timeout=60)[1] for p in procs]
    finally:
        for p in procs:
            p.kill()
    return [(p.returncode, e) for p, e in zip(procs, errs)]


class Progress:
    """Listens to the nodes' progress messages: the test's clock is their step."""

    def __init__(self, ports, prefix):
        self.steps = {}
        self.cond = threading.Condition()
        self.ctx = open_session(zenoh_config(connect=[f"tcp/127.0.0.1:{p}" for p in ports]))
        self.session = self.ctx.__enter__()
        self.sub = self.session.declare_subscriber(f"{prefix}/_node/*/progress", self._on)

    def _on(self, sample):
        node = str(sample.key_expr).split("/")[-2]
        msg = json.loads(sample.payload.to_bytes())
        with self.cond:
            self.steps[node] = max(self.steps.get(node, -1), msg["step"])
            self.cond.notify_all()

    def wait_step(self, node, step, timeout=60):
        deadline = time.monotonic() + timeout
        with self.cond:
            while self.steps.get(node, -1) < step:
                left = deadline - time.monotonic()
                assert left > 0, f"node {node} did not reach step {step} (at {self.steps.get(node)})"
                self.cond.wait(left)

    def close(self):
        self.sub.undeclare()
        self.ctx.__exit__(None, None, None)


@pytest.mark.parametrize("mode", ["sync", "async"])
@pytest.mark.parametrize("victim", ["sensor", "brain"])
def test_kill_9_stops_the_peer_with_a_message(tmp_path, mode, victim):
    """Either node killed, in either mode: the other stops within --timeout (3 s)
    + 2 s, non-zero, naming it, and saves its state."""
    net = split_file(tmp_path, "two")
    ports = free_ports(2)
    run_id = f"kill{mode}{victim}{os.getpid()}"
    nodes = {n: _spawn(_node_cmd(net, n, ports, i, run_id, "--steps", "100000000", "--mode", mode,
                                 "--save-state", str(tmp_path / f"{n}_state")))
             for i, n in enumerate(("sensor", "brain"))}
    other = "brain" if victim == "sensor" else "sensor"
    prog = Progress(ports, f"neurosim/demo_two/{run_id}")
    try:
        prog.wait_step(other, 30)
        os.kill(nodes[victim].pid, signal.SIGKILL)
        t0 = time.monotonic()
        out, err = nodes[other].communicate(timeout=30)
        took = time.monotonic() - t0
    finally:
        prog.close()
        for p in nodes.values():
            p.kill()
    assert nodes[other].returncode == 1, err
    assert f"node '{victim}'" in err and ("at step" in err or "for step" in err), err
    assert "Traceback" not in err
    assert took < 3 + 2, took
    assert (tmp_path / f"{other}_state" / "manifest.json").exists()  # --save-state honoured on a fault


def test_peer_that_never_comes(tmp_path):
    net = split_file(tmp_path, "two")
    ports = free_ports(2)
    cmd = _node_cmd(net, "brain", ports, 1, f"lonely{os.getpid()}", "--steps", "10")
    cmd[cmd.index("--wait-peers") + 1] = "2"
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert r.returncode == 1
    assert "peer node(s) sensor never came" in r.stderr and "Traceback" not in r.stderr


def test_group_raising_in_a_remote_node(tmp_path):
    net = tmp_path / "bad.yaml"
    net.write_text("""
network: bad
groups:
  src: {type: basic.noise, size: 8}
  bad: {type: test.raises, params: {at: 7}}
  sink: {type: basic.leaky, size: 4}
links:
  - {from: src, to: bad}
  - {from: bad, to: sink, type: one_to_one}
placement:
  a: [src, sink]
  b: [bad]
""")
    (rc_a, err_a), (rc_b, err_b) = _run_nodes(net, f"raise{os.getpid()}", 50, {"a": (), "b": ()}, fixtures=True)
    assert rc_b == 1 and "group 'bad' (test.raises) failed at step 7" in err_b
    assert rc_a == 1 and "node 'b' stopped at step 7" in err_a, err_a


def test_duplicate_node_name_refused(tmp_path):
    net = split_file(tmp_path, "two")
    ports = free_ports(3)
    run_id = f"dup{os.getpid()}"
    first = _spawn(_node_cmd(net, "brain", ports[:2], 1, run_id, "--steps", "10"))
    prog = Progress(ports[:2], f"neurosim/demo_two/{run_id}")
    try:
        # the first brain is up when its liveliness is visible: wait for its token
        lv = prog.session.liveliness()
        deadline = time.monotonic() + 30
        while not list(lv.get(f"neurosim/demo_two/{run_id}/_node/brain/alive", timeout=1.0)):
            assert time.monotonic() < deadline, "first node never declared itself"
        cmd = _node_cmd(net, "brain", [ports[0], ports[2]], 1, run_id, "--steps", "10")
        cmd += ["--connect", f"tcp/127.0.0.1:{ports[1]}"]
        r = subprocess.run(cmd, capture_output=True, text=True, timeout=60, cwd=ROOT)
    finally:
        prog.close()
        first.kill()
    assert r.returncode == 1 and "node 'brain' is already running" in r.stderr, r.stderr


def test_malformed_and_foreign_messages_are_dropped(tmp_path, single):
    ref_dir, keys = single
    net = split_file(tmp_path, "two")
    ports = free_ports(3)  # the third is the jammer's: the nodes connect to it too
    run_id = f"jam{os.getpid()}"
    out = tmp_path / "run"
    stop = threading.Event()
    with open_session(zenoh_config(listen=[f"tcp/127.0.0.1:{ports[2]}"])) as s:
        bad = s.declare_publisher(f"neurosim/demo_two/{run_id}/points/out")
        other_run = s.declare_publisher(f"neurosim/demo_two/other{run_id}/points/out")
        good = bytes(Encoder(np.zeros(8, np.float32)).encode(0))

        def jam():
            for k in range(20000):  # bounded
                if stop.is_set():
                    return
                bad.put(b"garbage" * (k % 5))
                bad.put(good[:-4])                 # truncated
                bad.put(good + b"x" * 100)         # oversized
                other_run.put(good)                # another run on the same fabric
                stop.wait(0.0005)

        t = threading.Thread(target=jam)
        t.start()
        procs = [_spawn(_node_cmd(net, n, ports[:2], i, run_id, "--steps", str(STEPS), "--seed", "4",
                                  "--out", str(out), "--connect", f"tcp/127.0.0.1:{ports[2]}"))
                 for i, n in enumerate(("sensor", "brain"))]
        try:
            codes = [p.wait(timeout=120) for p in procs]
        finally:
            stop.set()
            t.join()
            for p in procs:
                p.kill()
    assert codes == [0, 0], [p.stderr.read() for p in procs]
    assert digest(out, keys) == digest(ref_dir / "run", keys)
    m = json.loads((out / "manifest-brain.json").read_text())
    assert m["dropped_messages"] > 0


def test_control_and_watch_a_running_node(tmp_path):
    from neurosim.control import request, watch
    from neurosim import TransportError

    ports = free_ports(1)
    run_id = f"ctl{os.getpid()}"
    node = _spawn([sys.executable, "-m", "neurosim.cli", "node", str(DEMO), "--node", "main", "--run", run_id,
                   "--listen", f"tcp/127.0.0.1:{ports[0]}", "--steps", "100000000", "--no-progress",
                   "--save-state", str(tmp_path / "state")])
    prefix = f"neurosim/demo/{run_id}"
    ep = [f"tcp/127.0.0.1:{ports[0]}"]
    prog = Progress(ports, prefix)
    try:
        prog.wait_step("main", 20)
        st = request(prefix, "main", "status", connect=ep)
        assert st["node"] == "main" and st["step"] >= 20 and "protos" in st["timings_us"]
        seen = []
        assert watch(prefix, "main", "protos.out", connect=ep, count=3, on_array=lambda s, a: seen.append((s, a.shape))) == 3
        assert [shape for _, shape in seen] == [(64,)] * 3 and seen[1][0] == seen[0][0] + 1
        weights = []   # learned memory is watchable too: the prototypes the link holds
        assert watch(prefix, "main", "links[0].w", connect=ep, count=2, on_array=lambda s, a: weights.append(a)) == 2
        assert weights[0].shape == (64, 8) and np.count_nonzero(weights[-1].any(axis=1)) >= 2
        with pytest.raises(TransportError, match="unknown group 'protoss'; did you mean 'protos'"):
            request(prefix, "main", "watch", "output=protoss.out", connect=ep)
        assert request(prefix, "main", "param", "group=protos&name=vigilance&value=0.5", connect=ep)["value"] == 0.5
        with pytest.raises(TransportError, match="cannot be changed while the network runs"):
            request(prefix, "main", "param", "group=winner&name=threshold&value=1", connect=ep)
        with pytest.raises(TransportError, match="a folder from the network is refused"):
            request(prefix, "main", "save", f"dir={tmp_path / 'elsewhere'}", connect=ep)
        assert not (tmp_path / "elsewhere").exists()
        saved = request(prefix, "main", "save", connect=ep)
        assert (tmp_path / "state" / "manifest.json").exists() and saved["step"] >= 20
        request(prefix, "main", "stop", connect=ep)
        out, err = node.communicate(timeout=30)
    finally:
        prog.close()
        node.kill()
    assert node.returncode == 0, err
    assert "stopped by request" in out


def test_async_mode_records_input_age(tmp_path):
    net = split_file(tmp_path, "two")
    out = tmp_path / "run"
    summary = launch(net, load_spec(net), steps=200, out_dir=out, mode="async")
    assert all(n["steps"] == 200 for n in summary["nodes"].values())
    src = np.load(out / "points.out.source_step.npy", allow_pickle=False)
    assert src.shape == (200,)
    # −1 until the first message arrives, then the step of the newest value used: never going back
    seen = src[src >= 0]
    assert seen.size > 0 and np.all(src[np.argmax(src >= 0):] >= 0) and np.all(np.diff(seen) >= 0)
    assert seen.max() <= 199


def test_split_with_threads_and_prefetch_is_bit_identical(tmp_path, single):
    """The options combine with distribution: every node with --threads 2 --prefetch."""
    ref_dir, keys = single
    net = split_file(tmp_path, "two")
    out = tmp_path / "run"
    summary = launch(net, load_spec(net), steps=STEPS, seed=4, out_dir=out, save_state=tmp_path / "state",
                     extra=["--threads", "2", "--prefetch"])
    assert all(n["stopped"] == "completed" and n["steps"] == STEPS for n in summary["nodes"].values())
    assert digest(out, keys) == digest(ref_dir / "run", keys)
    ref = state_arrays([ref_dir / "state"])
    got = state_arrays(sorted((tmp_path / "state").iterdir()))
    assert all(np.array_equal(ref[k], got[k]) for k in ref)


def test_node_runs_with_prefetch_and_the_nan_check(tmp_path):
    """`neurosim node NET --node main --prefetch` (a network without placement is
    one node, main) runs its sources one step ahead and records what `run` records."""
    from neurosim.cli import main
    world = ROOT / "networks" / "world_views.yaml"
    port = free_ports(1)[0]
    common = ["--steps", "14", "--no-progress", "--record", "camera.image,views.recruited"]
    assert main(["node", str(world), "--node", "main", "--prefetch", "--out", str(tmp_path / "node"),
                 "--listen", f"tcp/127.0.0.1:{port}", "--wait-peers", "1", *common]) == 0
    m = json.loads((tmp_path / "node" / "manifest-main.json").read_text())
    assert m["stopped"] == "completed" and "prefetch" in m["plan"] and m["prefetched"]
    assert main(["run", str(world), "--out", str(tmp_path / "run"), *common]) == 0
    keys = ["camera.image", "views.recruited"]
    assert digest(tmp_path / "node", keys) == digest(tmp_path / "run", keys)


def test_distributed_resume_equals_the_uninterrupted_run(tmp_path, single):
    """launch N steps → save (each node its part) → launch --load-state M steps
    gives the recordings of the single-process N + M run (and never deadlocks:
    the peers start at the checkpoint's step)."""
    ref_dir, keys = single
    net = split_file(tmp_path, "two")
    first, second = 90, STEPS - 90
    launch(net, load_spec(net), steps=first, seed=4, out_dir=tmp_path / "a", save_state=tmp_path / "s")
    summary = launch(net, load_spec(net), steps=second, seed=4, out_dir=tmp_path / "b",
                     load_state=tmp_path / "s", save_state=tmp_path / "s2")
    assert all(n["stopped"] == "completed" and n["steps"] == second for n in summary["nodes"].values())
    for k in keys:
        whole = np.load(ref_dir / "run" / f"{k}.npy")
        parts = np.concatenate([np.load(tmp_path / "a" / f"{k}.npy"), np.load(tmp_path / "b" / f"{k}.npy")])
        assert np.array_equal(whole, parts), k
    ref = state_arrays([ref_dir / "state"])
    got = state_arrays(sorted((tmp_path / "s2").iterdir()))
    assert ref.keys() == got.keys() and all(np.array_equal(ref[k], got[k]) for k in ref)


def test_launch_without_steps_of_an_endless_network_refuses_before_starting(tmp_path, capsys):
    """`neurosim launch networks/demo_split.yaml` (no finite source, no --steps):
    one message at once, exit 2, no node started."""
    from neurosim.cli import main
    t0 = time.monotonic()
    assert main(["launch", str(ROOT / "networks" / "demo_split.yaml"), "--out", str(tmp_path / "run")]) == 2
    assert time.monotonic() - t0 < 10
    assert "no finite source: give --steps N" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()       # nothing started, nothing written


def test_a_consumers_failure_stops_its_producer(tmp_path):
    """The producer has no input from its consumer; when the consumer fails, the
    producer stops too, non-zero, with the consumer's message (it ran on, rc 0)."""
    net = tmp_path / "bad.yaml"
    net.write_text("""
network: bad
groups:
  src: {type: basic.noise, size: 8}
  bad: {type: test.raises, params: {at: 7}}
placement:
  a: [src]
  b: [bad]
links:
  - {from: src, to: bad}
""")
    (rc_a, err_a), (rc_b, err_b) = _run_nodes(net, f"cons{os.getpid()}", 200000, {"a": (), "b": ()}, fixtures=True)
    assert rc_b == 1 and "failed at step 7" in err_b
    assert rc_a == 1 and "node 'b' stopped at step 7" in err_a, err_a


def test_nodes_of_different_runs_refuse_to_start_naming_the_field(tmp_path):
    """Two nodes started with different --set values (or seeds) meet, compare their
    identity, and both refuse: exit 2, naming the peer and the first differing field."""
    net = split_file(tmp_path, "two")
    run_id = f"hs{os.getpid()}"
    (rc_a, err_a), (rc_b, err_b) = _run_nodes(net, run_id, 50, {"sensor": ("--set", "vigilance=0.999"), "brain": ()})
    # whichever asks first refuses (exit 2) naming the field; it tells the other why
    # as it leaves, so that one stops too (exit 2 or 1), before any step
    assert rc_a in (1, 2) and rc_b in (1, 2) and 2 in (rc_a, rc_b)
    refused = {"sensor": "node 'brain' is not running the same run as node 'sensor' (neurosim/demo_two/"
                         f"{run_id}): params.vigilance is 0.85 there, 0.999 here",
               "brain": "node 'sensor' is not running the same run as node 'brain' (neurosim/demo_two/"
                        f"{run_id}): params.vigilance is 0.999 there, 0.85 here"}
    assert refused["sensor"] in err_a or refused["brain"] in err_b, (err_a, err_b)
    assert "params.vigilance is" in err_a and "params.vigilance is" in err_b, (err_a, err_b)
    assert "Traceback" not in err_a + err_b


ASYNC_NET = """
network: async_{name}
groups:
  src: {{type: basic.noise, size: 64}}
  made: {{type: test.busy, size: 64, params: {{reps: {producer}}}}}
  used: {{type: test.busy, size: 64, params: {{reps: {consumer}}}}}
links:
  - {{from: src, to: made, type: one_to_one}}
  - {{from: made, to: used, type: one_to_one}}
placement:
  producer: [src, made]
  consumer: [used]
"""


@pytest.mark.parametrize("name,producer,consumer", [("slow_producer", 20000, 5000), ("fast_producer", 5000, 20000)])
def test_async_semantics(tmp_path, name, producer, consumer):
    """What an asynchronous consumer sees (README, "async"): the newest value at
    each of its steps, its step recorded (source_step). A slower producer: values
    are used several times (source_step repeats, never ahead of the step). A
    faster one: values are skipped (source_step jumps) and the producer runs
    ahead (source_step > step). A producer that ends normally leaves its last value
    to the consumer, which runs its own steps (one that dies or fails stops it).""" 
    net = tmp_path / f"{name}.yaml"
    net.write_text(ASYNC_NET.format(name=name, producer=producer, consumer=consumer))
    out = tmp_path / "run"
    codes = _run_nodes(net, f"as{name}{os.getpid()}", 400,
                       {n: ["--mode", "async", "--out", str(out), "--timeout", "15"] for n in ("producer", "consumer")},
                       fixtures=True)
    assert [c for c, _ in codes] == [0, 0], codes
    src = np.load(out / "made.out.source_step.npy")
    steps = np.arange(len(src))
    assert src[0] >= 0                   # it started on a real first value, not on zeros
    assert np.all(np.diff(src) >= 0)     # never an older value than before
    assert len(src) == 400
    age = steps - src
    if name == "slow_producer":   # each value used several times, the consumer drawing ahead
        assert (np.diff(src) == 0).sum() > 30 and (np.diff(src) > 0).sum() > 3
        assert age[-1] > age[len(age) // 2]
    else:                         # values skipped, the producer ahead (negative age)
        assert (np.diff(src) > 1).sum() > 3 and (age < 0).any()
