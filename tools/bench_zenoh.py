"""Zenoh benchmarks (``python tools/bench.py zenoh --json``), measured side by side
in the same run on loopback:

- ``raw_oneway_us_1kb`` / ``_64kb``: zenoh-python ping-pong between two processes
  (a publisher/subscriber pair each way), half the median round trip;
- ``hop_oneway_us_1kb`` / ``_64kb``: neurosim's two-node synchronous chain
  ``a.src → b.relay → a.sink`` (every step crosses twice), half the time per step
  minus the same network's time per step in one process;
- ``split20_hz``: a 20-group chain of 1,000-neuron numba groups split 10 + 10 over
  two nodes, steps per second (the producer may run ``window`` steps ahead);
- the same with ``_auth``: both sides authenticated (user–password) under the
  run's access control, as ``neurosim launch`` runs by default.
"""
from __future__ import annotations

import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from neurosim.distributed import free_ports, launch  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402
from neurosim.network import build  # noqa: E402


def _single_rate(spec, steps: int) -> float:
    """Steps/s of the same network in one process, after a warm-up."""
    with build(spec) as net:
        net.run(20)
        t0 = time.perf_counter()
        net.run(steps)
        return steps / (time.perf_counter() - t0)

ECHO = r"""
import json, sys, zenoh, threading
port = sys.argv[1]
c = zenoh.Config(); c.insert_json5("mode", '"peer"'); c.insert_json5("scouting/multicast/enabled", "false")
c.insert_json5("connect/endpoints", f'["tcp/127.0.0.1:{port}"]')
if len(sys.argv) > 2:   # credentials (and the access control) of a node of the run
    from neurosim.auth import read_auth
    auth = read_auth(sys.argv[2])
    c.insert_json5("transport/auth/usrpwd", json.dumps({k: auth[k] for k in ("user", "password", "dictionary_file")}))
    c.insert_json5("access_control", json.dumps(auth["access_control"]))
with zenoh.open(c) as s:
    pub = s.declare_publisher("bench/pong")
    done = threading.Event()
    def on(sample):
        b = sample.payload.to_bytes()
        if b == b"stop":
            done.set()
        else:
            pub.put(b)
    sub = s.declare_subscriber("bench/ping", on)
    print("ready", flush=True)
    done.wait(120)
"""


def raw(quick: bool, auth: bool = False) -> dict:
    """The ping-pong; with ``auth``, both sessions authenticate as two nodes of a run
    and apply its access control (:mod:`neurosim.auth`), as ``launch`` does."""
    import queue

    import zenoh
    port = free_ports(1)[0]
    c = zenoh.Config()
    c.insert_json5("mode", '"peer"')
    c.insert_json5("scouting/multicast/enabled", "false")
    c.insert_json5("listen/endpoints", f'["tcp/127.0.0.1:{port}"]')
    echo_args = []
    suffix = "_auth" if auth else ""
    if auth:
        from neurosim.auth import read_auth, write_credentials
        files = write_credentials(Path(tempfile.mkdtemp(prefix="nsauth-")) / "auth",
                                  {"a": ("src",), "b": ("relay",)}, "bench")
        mine = read_auth(files["a"])
        c.insert_json5("transport/auth/usrpwd", json.dumps({k: mine[k] for k in ("user", "password",
                                                                                 "dictionary_file")}))
        c.insert_json5("access_control", json.dumps(mine["access_control"]))
        echo_args = [str(files["b"])]
    out = {}
    with zenoh.open(c) as s:
        q = queue.SimpleQueue()
        sub = s.declare_subscriber("bench/pong", lambda smp: q.put(smp.payload.to_bytes()))
        pub = s.declare_publisher("bench/ping")
        echo = subprocess.Popen([sys.executable, "-c", ECHO, str(port), *echo_args], stdout=subprocess.PIPE,
                                text=True, cwd=ROOT)
        try:
            assert echo.stdout.readline().strip() == "ready"
            for size, key in ((1024, "1kb"), (65536, "64kb")):
                payload = bytes(size)
                # wait until the echo's subscription is matched (a round trip succeeds)
                deadline = time.monotonic() + 20
                while True:
                    pub.put(payload)
                    try:
                        q.get(timeout=0.2)
                        break
                    except queue.Empty:
                        if time.monotonic() > deadline:
                            raise RuntimeError("echo process never answered")
                n = 300 if quick else 2000
                rtts = []
                for _ in range(n):
                    t0 = time.perf_counter()
                    pub.put(payload)
                    q.get(timeout=10)
                    rtts.append(time.perf_counter() - t0)
                out[f"raw_oneway_us_{key}{suffix}"] = round(1e6 * float(np.median(rtts)) / 2, 2)
            pub.put(b"stop")
        finally:
            echo.wait(timeout=20)
            sub.undeclare()
    return out


HOP = """
network: hop
groups:
  src: {type: basic.noise, size: SIZE}
  relay: {type: basic.leaky, size: SIZE}
  sink: {type: basic.leaky, size: SIZE}
links:
  - {from: src, to: relay, type: one_to_one}
  - {from: relay, to: sink, type: one_to_one}
placement:
  a: [src, sink]
  b: [relay]
"""


def _steps_per_s(manifest_nodes, node):
    return manifest_nodes[node]["steady_steps_per_s"]  # after the first step (compilation)


def hop(quick: bool, auth: bool = False) -> dict:
    out = {}
    suffix = "_auth" if auth else ""
    d = Path(tempfile.mkdtemp(prefix="nshop-"))
    steps = 500 if quick else 3000
    for size, key in ((256, "1kb"), (16384, "64kb")):
        f = d / f"hop{size}.yaml"
        f.write_text(HOP.replace("SIZE", str(size)))
        spec = load_spec(f)
        single = _single_rate(spec, steps)
        res = launch(f, spec, steps=steps, out_dir=d / f"run{size}{suffix}", authenticate=auth)
        two = _steps_per_s(res["nodes"], "a")
        out[f"hop_oneway_us_{key}{suffix}"] = round((1e6 / two - 1e6 / single) / 2, 2)
        out[f"hop_steps_per_s_{key}{suffix}"] = two
    return out


def split20(quick: bool, auth: bool = False) -> dict:
    d = Path(tempfile.mkdtemp(prefix="nssplit-"))
    lines = ["network: split20", "groups:", "  src: {type: basic.noise, size: 1000}"]
    links = ["links:", "  - {from: src, to: n0, type: one_to_one}"]
    for i in range(20):
        lines.append(f"  n{i}: {{type: basic.leaky, size: 1000, params: {{tau: 2.0}}}}")
        if i:
            links.append(f"  - {{from: n{i - 1}, to: n{i}, type: one_to_one}}")
    place = ["placement:", "  a: [src, " + ", ".join(f"n{i}" for i in range(10)) + "]",
             "  b: [" + ", ".join(f"n{i}" for i in range(10, 20)) + "]"]
    f = d / "split20.yaml"
    f.write_text("\n".join(lines + links + place) + "\n")
    steps = 2000 if quick else 10000
    spec = load_spec(f)
    single = round(_single_rate(spec, steps), 1)
    res = launch(f, spec, steps=steps, out_dir=d / ("run_auth" if auth else "run"), authenticate=auth)
    return {"split20_hz" + ("_auth" if auth else ""): min(n["steady_steps_per_s"] for n in res["nodes"].values()),
            "split20_single_process_hz": single}


def run(quick: bool = False) -> dict:
    out = {}
    for auth in (False, True):   # without and with authentication and access control, side by side
        for part in (raw, hop, split20):
            out.update(part(quick, auth))
    for k in ("1kb", "64kb", "1kb_auth", "64kb_auth"):
        out[f"hop_over_raw_{k}"] = round(out[f"hop_oneway_us_{k}"] / out[f"raw_oneway_us_{k}"], 2)
    return out


if __name__ == "__main__":
    print(json.dumps(run("--quick" in sys.argv), indent=1))
