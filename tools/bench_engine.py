"""Engine benchmarks (``python tools/bench.py engine --json``).

Every figure is measured in this run, on this machine; compare ratios measured
together, never absolute numbers across runs (the machines are shared and noisy).

- ``overhead_us_per_group_step``: 100 groups whose step does nothing, per
  group-step, with the NaN check on (default) and off;
- ``chain20_hz``: a chain of 20 ``basic.leaky`` groups of 1,000 neurons (numba)
  linked one_to_one, steps per second in one process;
- ``threads_speedup``: two independent numba branches of ~1 ms per step each,
  2 threads vs 1 (same network, same run);
- ``threaded_sync_us``: cost of one parallel-generation hand-off (two trivial
  groups forced onto the threads, minus the same run sequential);
- ``record_mb_per_s``, ``record_peak_rss_mb`` and the RSS at 10 % and 100 % of a
  100,000-step recorded run (memory must stay flat), in a subprocess;
- ``cold_start_s`` / ``warm_start_s``: wall time of ``neurosim run`` on the demo
  network to its first step, with an empty and with a warm numba cache.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np
from numba import njit

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from neurosim import Group, Input, Param, Port, register_group  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402


@njit(nogil=True, cache=True)
def _work(x, out, reps):
    for r in range(reps):
        for i in range(x.size):
            out[i] = np.sin(x[i] + out[i] * 1e-3 + r)


@register_group("bench.busy")
class Busy(Group):
    """reps·n sines of GIL-free numba work per step (benchmark load)."""

    params = {"reps": Param(100, int, low=1, doc="repetitions of the sine loop")}
    roles = {"in": Input(required=True, doc="input")}
    default_size = 1000

    def step(self):
        _work(self.x("in").reshape(-1), self.out["out"].reshape(-1), self.p.reps)


@register_group("bench.idle")
class Idle(Group):
    """A group whose step does nothing (scheduler overhead)."""

    default_size = 1

    def step(self):
        pass


def _net(text: str, **kw):
    d = Path(tempfile.mkdtemp(prefix="nsbench-"))
    p = d / "net.yaml"
    p.write_text(textwrap.dedent(text))
    return build(load_spec(p), **kw)


def _rate(net, steps: int, warm: int = 20) -> float:
    net.run(warm)
    t0 = time.perf_counter()
    net.run(steps)
    return steps / (time.perf_counter() - t0)


def overhead(quick: bool) -> dict:
    n = 100
    text = "network: idle\ngroups:\n" + "".join(f"  g{i}: {{type: bench.idle}}\n" for i in range(n))
    steps = 2000 if quick else 10000
    out = {}
    for check in (True, False):
        with _net(text, check_finite=check) as net:
            rates = [_rate(net, steps) for _ in range(3)]
        out["on" if check else "off"] = 1e6 / max(rates) / n
    return {"overhead_us_per_group_step": round(out["on"], 3),
            "overhead_us_per_group_step_no_check": round(out["off"], 3)}


def chain20(quick: bool) -> dict:
    lines = ["network: chain20", "groups:", "  src: {type: basic.noise, size: 1000}"]
    links = ["links:", "  - {from: src, to: n0, type: one_to_one}"]
    for i in range(20):
        lines.append(f"  n{i}: {{type: basic.leaky, size: 1000, params: {{tau: 2.0}}}}")
        if i:
            links.append(f"  - {{from: n{i - 1}, to: n{i}, type: one_to_one}}")
    steps = 2000 if quick else 10000
    with _net("\n".join(lines + links) + "\n") as net:
        rate = max(_rate(net, steps) for _ in range(3))
        per_group = {k: v["mean_us"] for k, v in net.timings().items()}
    return {"chain20_hz": round(rate, 1), "chain20_group_mean_us": round(float(np.median(list(per_group.values()))), 3)}


BRANCHES = """
network: branches
groups:
  src: {type: basic.noise, size: 1000}
  a: {type: bench.busy, params: {reps: REPS}}
  b: {type: bench.busy, params: {reps: REPS}}
  join: {type: basic.leaky, size: 1000}
links:
  - {from: src, to: a}
  - {from: src, to: b}
  - {from: [a, b], to: join, type: one_to_one}
"""


def threads(quick: bool) -> dict:
    # ~1 ms of numba work per branch and step: calibrate reps on this machine
    with _net(BRANCHES.replace("REPS", "10")) as net:
        net.run(5)  # numba compilation
        net.reset_timings()
        net.run(30)
        us10 = net.timings()["a"]["mean_us"]
    reps = max(1, int(round(10 * 1000.0 / max(us10, 1e-3))))
    steps = 100 if quick else 400
    rates = {}
    for k in (1, 2):
        with _net(BRANCHES.replace("REPS", str(reps)), threads=k) as net:
            net.run(5)
            net.reset_timings()
            net.run(5)
            net.scheduler.calibrate()
            rates[k] = max(_rate(net, steps, warm=5) for _ in range(2))
            branch_us = net.timings()["a"]["mean_us"]
            parallel = any(any(b.parallel) for b in net.scheduler.blocks)
    # hand-off cost: two trivial groups forced onto the threads, vs sequential
    trivial = "network: sync\ngroups:\n  a: {type: bench.idle}\n  b: {type: bench.idle}\n"
    n = 2000 if quick else 10000
    with _net(trivial, threads=1) as seq:
        r1 = max(_rate(seq, n) for _ in range(3))
    with _net(trivial, threads=2) as par:
        par.scheduler.force_parallel()
        r2 = max(_rate(par, n) for _ in range(3))
    return {"threads_speedup": round(rates[2] / rates[1], 3), "threads_branch_us": round(branch_us, 1),
            "threads_parallel_chosen": parallel, "threaded_sync_us": round(1e6 / r2 - 1e6 / r1, 2)}


RECORD_SCRIPT = r"""
import json, sys, time, resource
from pathlib import Path
sys.path.insert(0, sys.argv[1])
from neurosim.spec import load_spec
from neurosim import session
out = Path(sys.argv[2]); steps = int(sys.argv[3])
net_file = out.parent / "rec.yaml"
net_file.write_text('''network: rec
groups:
  src: {type: basic.noise, size: 1000}
  leaky: {type: basic.leaky, size: 1000}
links:
  - {from: src, to: leaky, type: one_to_one}
record: [src, leaky]
''')
def rss():
    for line in open('/proc/self/status'):
        if line.startswith('VmRSS:'):
            return int(line.split()[1]) / 1024
samples = {}
from neurosim.loop import Observer
class RSS(Observer):
    def after_step(self, loop, step):
        if step + 1 in (steps // 10, steps):
            samples[step + 1] = rss()
t0 = time.perf_counter()
res = session.run(load_spec(net_file), steps=steps, out_dir=out, observers=[RSS()])
dt = time.perf_counter() - t0
size = sum(p.stat().st_size for p in out.glob('*.npy'))
print(json.dumps({"mb": size / 1e6, "s": dt, "run_s": res.manifest["run_s"], "rss": samples,
                  "peak": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}))
"""


def record(quick: bool) -> dict:
    steps = 10000 if quick else 100000
    d = Path(tempfile.mkdtemp(prefix="nsrec-"))
    r = subprocess.run([sys.executable, "-c", RECORD_SCRIPT, str(ROOT), str(d / "run"), str(steps)],
                       capture_output=True, text=True, timeout=900)
    if r.returncode:
        raise RuntimeError(r.stderr)
    m = json.loads(r.stdout.strip().splitlines()[-1])
    rss = {int(k): v for k, v in m["rss"].items()}
    early, late = rss[steps // 10], rss[steps]
    for p in d.rglob("*.npy"):
        p.unlink()
    return {"record_steps": steps, "record_mb": round(m["mb"], 1), "record_mb_per_s": round(m["mb"] / m["run_s"], 1),
            "record_steps_per_s": round(steps / m["run_s"], 1), "record_rss_mb_at_10pct": round(early, 1),
            "record_rss_mb_at_end": round(late, 1), "record_peak_rss_mb": round(m["peak"], 1)}


def start(quick: bool) -> dict:
    """Wall time of `neurosim run networks/demo.yaml --steps 1` (interpreter start,
    imports, build, first step with its numba compilation)."""
    def once(cache_dir):
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "neurosim.cli", "run", str(ROOT / "networks" / "demo.yaml"),
                        "--steps", "1", "--no-progress", "--out", str(Path(cache_dir) / "run")],
                       env=env, check=True, capture_output=True, timeout=600)
        return time.perf_counter() - t0
    cache = Path(tempfile.mkdtemp(prefix="nscache-"))
    cold = once(cache)
    warm = min(once(cache) for _ in range(2))
    return {"cold_start_s": round(cold, 3), "warm_start_s": round(warm, 3)}


def run(quick: bool = False) -> dict:
    out = {}
    for part in (overhead, chain20, threads, record, start):
        out.update(part(quick))
    return out


if __name__ == "__main__":
    print(json.dumps(run("--quick" in sys.argv), indent=1))
