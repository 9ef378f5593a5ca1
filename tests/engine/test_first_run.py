"""A network's first run (issue 17): the step that compiles the numba kernels is
said on stderr, kept out of the progress bar's rate, the timings and the profile;
``neurosim warmup`` compiles them ahead; ``--profile`` accounts for the whole run.

The cold-cache tests run ``neurosim`` in a subprocess on an empty
``NUMBA_CACHE_DIR`` (in this process the kernels are compiled already):
``networks/demo.yaml`` calls three kernels (the NaN check's ``all_finite``, the
leaky layer's step, the prototypes' distances, the last one first at step 1)."""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from neurosim import Group, Param, Port, register_group
from neurosim.cli import main
from neurosim.loop import Observer, Progress
from neurosim.profiling import CompileNotice, Profiler

from .helpers import net_from, write

ROOT = Path(__file__).resolve().parents[2]
DEMO = ROOT / "networks" / "demo.yaml"
MESSAGE = "compiling kernels (first run only; later runs use the numba cache) …"


@register_group("test.late_kernel")
class LateKernel(Group):
    """Calls a kernel of its own from step ``at`` on: a new dispatcher per group,
    not cached, so it compiles there (a kernel first called late in a run)."""

    params = {"at": Param(5, int, low=0)}
    default_size = 4

    def setup(self, inputs):
        return {"out": Port(self.shape)}

    def init(self):
        def total(x):
            s = 0.0
            for v in x:
                s += v
            return s
        self._kernel = njit(total)

    def step(self):
        if self.step_index >= self.p.at:
            self.out["out"][0] = 0.5 * self._kernel(self.out["out"]) + 1.0


LATE = """
network: late
groups:
  src:   {type: basic.noise, size: 16}
  late:  {type: test.late_kernel, params: {at: 5}}
  trace: {type: basic.leaky, size: 16, params: {tau: 3.0}}
links:
  - {from: src, to: trace, type: one_to_one}
"""


def _neurosim(args, cache: Path, timeout=600):
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    return subprocess.run([sys.executable, "-m", "neurosim.cli", *map(str, args)], env=env, cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout)


# ------------------------------------------------------------ the compile line
@pytest.mark.slow
def test_the_first_run_says_it_compiles_and_the_second_does_not(tmp_path):
    cache = tmp_path / "numba-cache"
    cold = _neurosim(["run", DEMO, "--steps", "200", "--no-progress", "--out", tmp_path / "cold"], cache)
    assert cold.returncode == 0, cold.stderr
    assert cold.stderr.count(MESSAGE) == 1, cold.stderr             # one line, once
    assert re.search(r"\(\d+\.\d\d s compiling [1-9]\d* kernels?, then [\d.]+ steps/s\), completed", cold.stdout)
    warm = _neurosim(["run", DEMO, "--steps", "200", "--no-progress", "--out", tmp_path / "warm"], cache)
    assert warm.returncode == 0, warm.stderr
    assert MESSAGE not in warm.stderr and "compiling" not in warm.stdout
    # the timings of the cold run leave the compilations out (protos compiles at step 1)
    cold_t = json.loads((tmp_path / "cold" / "manifest.json").read_text())["timings_us"]
    warm_t = json.loads((tmp_path / "warm" / "manifest.json").read_text())["timings_us"]
    assert cold_t["protos"]["compile_s"] > 0.01 and "compile_s" not in warm_t["protos"]
    assert cold_t["protos"]["calls"] == 198 and warm_t["protos"]["calls"] == 199
    for name in cold_t:   # µs per step, not the compilations' 100 ms spread over the run
        assert cold_t[name]["mean_us"] < 20 * warm_t[name]["mean_us"] + 200, (name, cold_t, warm_t)


@pytest.mark.slow
def test_warmup_then_run_compiles_nothing(tmp_path):
    cache = tmp_path / "numba-cache"
    first = _neurosim(["warmup", DEMO], cache)
    assert first.returncode == 0, first.stderr
    assert re.search(r"networks/demo\.yaml … [1-9]\d* kernels? compiled in [\d.]+ s \(\d+ steps\)", first.stdout)
    assert f"numba's cache is in {cache} (NUMBA_CACHE_DIR)" in first.stdout
    run = _neurosim(["run", DEMO, "--steps", "300", "--out", tmp_path / "run"], cache)   # with its bar
    assert run.returncode == 0, run.stderr
    assert MESSAGE not in run.stderr
    t0 = time.perf_counter()
    second = _neurosim(["warmup", DEMO], cache)
    assert second.returncode == 0 and "networks/demo.yaml … nothing to compile" in second.stdout
    assert "warmup: nothing to compile for 1 network" in second.stdout
    assert time.perf_counter() - t0 < 30      # (loading the cached kernels, not compiling them)


def test_warmup_of_a_missing_file(capsys, tmp_path):
    assert main(["warmup", str(DEMO), "nope.yaml"]) == 2
    cap = capsys.readouterr()
    assert cap.err == "neurosim: error: nope.yaml: file not found\n"
    assert cap.out == ""            # refused before anything is compiled


def test_warmup_refuses_zero_steps(capsys):
    assert main(["warmup", "--steps", "0", str(DEMO)]) == 2
    assert capsys.readouterr().err == "neurosim: error: --steps 0: expected a number of steps ≥ 1\n"


def test_warmup_in_this_process(capsys):
    assert main(["warmup", str(DEMO), "--steps", "2"]) == 0     # (compiled already here)
    out = capsys.readouterr().out.splitlines()
    assert out[0].startswith("networks/demo.yaml … ") and out[-1].startswith("warmup: ")


def test_the_default_warmup_list():
    from neurosim.warmup import default_networks
    nets = default_networks(first="world_views.yaml")
    assert nets[0].name == "world_views.yaml"
    names = {p.relative_to(ROOT).as_posix() for p in nets}
    assert {"networks/demo.yaml", "networks/lpmp.yaml", "examples/tour.yaml"} <= names
    assert len([p for p in nets if p.parent.name == "networks"]) == len(list((ROOT / "networks").glob("*.yaml")))


def test_the_notice_speaks_once_per_run_when_numba_compiles(tmp_path, capsys):
    with net_from(tmp_path, LATE) as net:
        notice = CompileNotice()
        net.run(10, observers=[notice])
    assert capsys.readouterr().err.count(MESSAGE) == 1
    assert notice.kernels >= 1 and notice.seconds > 0
    with net_from(tmp_path, LATE.replace("at: 5", "at: 50")) as net:   # (nothing compiles in 10 steps)
        net.run(10, observers=[CompileNotice()])
    assert MESSAGE not in capsys.readouterr().err


# ----------------------------------------------------- timings without compiles
def test_timings_leave_out_the_first_step_and_later_compilations(tmp_path):
    with net_from(tmp_path, LATE) as net:
        net.run(40)
        t = net.timings()
    assert t["src"]["calls"] == 39 and "first_s" in t["src"]
    late = t["late"]
    assert late["calls"] == 38 and late["compile_s"] > 0.01       # the call at step 5 compiled
    assert late["mean_us"] < 1000                                    # (the compilation: ~100 ms)
    with net_from(tmp_path, LATE) as net:    # stepped by hand, outside the run loop: everything
        for _ in range(3):
            net.step()
        assert net.timings()["src"]["calls"] == 3


def test_a_one_step_run_keeps_its_step_in_the_timings(tmp_path):
    with net_from(tmp_path, LATE) as net:
        net.run(1)
        assert net.timings()["src"]["calls"] == 1


def test_the_progress_rate_leaves_out_the_first_step(tmp_path, capsys):
    """A first step of 1.5 s, then 2 ms steps: no rate the bar shows counts the
    first step (tqdm's first measure would be 1 step in 1.5 s: 0.7 step/s, an ETA
    of minutes, smoothed away only over the next displays)."""
    shown = []

    class Spy(Observer):
        def after_step(self, loop, step):
            rate = bar.bar.format_dict["rate"]
            if rate is not None:
                shown.append(rate)
    with net_from(tmp_path, LATE.replace("at: 5", "at: 10000")) as net:
        step = net.step
        n = [0]

        def slow_step(**kw):
            time.sleep(1.5 if n[0] == 0 else 0.002)
            n[0] += 1
            step(**kw)
        net.step = slow_step
        bar = Progress()
        net.run(400, observers=[bar, Spy()])
    assert shown and min(shown) > 100, shown       # (~400 step/s)


# ------------------------------------------------------------------ --profile
def _table(text: str) -> dict[str, float]:
    """label → total s of each line of a profile table (groups as '  name')."""
    rows = {}
    for line in text.splitlines():
        fields = re.split(r"\s{2,}", line.strip())
        numbers = [f for f in fields[1:] if re.fullmatch(r"-?\d+\.\d+", f)]
        if numbers:
            indent = len(line) - len(line.lstrip())
            rows[("  " if indent == 4 else "") + fields[0]] = float(numbers[-1])
    return rows


CATEGORIES = ["groups (compute)", "links (projections, delay buffers)", "learning (rules)", "recording",
              "scheduler (plan, NaN checks, hand-offs)", "waiting (remote inputs, backpressure)",
              "other (run loop, progress bar, observers)"]


def _check_profile(text: str, run_s: float, groups: set[str]) -> dict:
    rows = _table(text)
    for c in CATEGORIES:
        assert c in rows, (c, text)
    apart = [k for k in rows if k.startswith("first step")] + [k for k in rows if re.match(r"step \d+, compiling", k)]
    assert apart and apart[0].startswith("first step"), text
    lines = [k for k in CATEGORIES] + [k for k in rows if k.startswith("overlapped")]
    total = sum(rows[k] for k in lines) + sum(rows[k] for k in apart)
    assert abs(total - run_s) <= 0.05 * run_s, (total, run_s, text)
    assert abs(sum(rows["  " + g] for g in groups) - rows["groups (compute)"]) < 1e-3, text
    steady = next(v for k, v in rows.items() if k.startswith("the other "))
    assert abs(sum(rows[k] for k in lines) - steady) <= 1e-3 + 0.01 * steady, text
    assert rows["other (run loop, progress bar, observers)"] < 0.25 * steady, text   # the named lines cover it
    return rows


def test_profile_accounts_for_the_whole_run(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", str(DEMO), "--steps", "3000", "--profile", "--no-progress", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    m = json.loads((out / "manifest.json").read_text())
    rows = _check_profile(text, m["run_s"], {"points", "protos", "winner", "trace"})
    assert rows["recording"] > 0 and rows["learning (rules)"] > 0 and rows["links (projections, delay buffers)"] > 0
    assert "the other 2999 steps:" in text and f"(the run: 3000 steps, {m['run_s']:.4f} s)" in text


def test_profile_sets_apart_a_later_compilation(tmp_path, capsys):
    net = write(tmp_path, LATE)
    assert main(["run", str(net), "--steps", "400", "--profile", "--no-progress", "--out", str(tmp_path / "r")]) == 0
    text = capsys.readouterr().out
    m = json.loads((tmp_path / "r" / "manifest.json").read_text())
    rows = _check_profile(text, m["run_s"], {"src", "late", "trace"})
    assert re.search(r"^  step 5, compiling [1-9]\d* kernels?\s", text, re.M), text
    assert rows["step 5, compiling 1 kernel"] > 0.01
    assert "the other 398 steps:" in text
    assert rows["  late"] < 0.05                     # its compilation is not in its compute


PARALLEL = """
network: par
groups:
  src:  {type: basic.noise, size: 3000}
  cam:  {type: test.busy, size: 3000, params: {reps: 30}}
  a:    {type: test.busy, size: 3000, params: {reps: 30}}
  b:    {type: test.busy, size: 3000, params: {reps: 30}}
  protos: {type: basic.prototypes, size: 20, params: {vigilance: 0.99}}
links:
  - {from: src, to: cam}
  - {from: cam, to: a, delay: 1}
  - {from: cam, to: b, delay: 1}
  - {from: a, to: protos, type: one_to_all, weights: zeros, learning: one_shot}
"""


def test_profile_with_threads_and_prefetch_still_adds_up(tmp_path, capsys):
    net = write(tmp_path, PARALLEL)
    assert main(["run", str(net), "--steps", "80", "--threads", "2", "--prefetch", "--profile", "--no-progress",
                 "--out", str(tmp_path / "r")]) == 0
    text = capsys.readouterr().out
    m = json.loads((tmp_path / "r" / "manifest.json").read_text())
    assert m["parallel_generations"] and m["prefetched"], m     # both at work
    rows = _check_profile(text, m["run_s"], {"src", "cam", "a", "b", "protos"})
    assert rows.get("overlapped on worker threads (−)", 0.0) <= 0      # (a and b at the same time)
    assert rows["scheduler (plan, NaN checks, hand-offs)"] > -0.01 * m["run_s"]


def test_the_profiler_puts_the_network_back(tmp_path):
    with net_from(tmp_path, PARALLEL, threads=2) as net:
        classes = {type(l) for l in net.links}
        prof = Profiler()
        net.run(20, observers=[prof])
        assert {type(l) for l in net.links} == classes
        assert "step" not in net.__dict__ and "run" not in net.scheduler.pool.__dict__
        assert all("apply" not in l.rule.__dict__ for l in net.links if l.rule is not None)
        assert prof.report["steps"] == 20 and set(prof.report["groups"]) == {"src", "cam", "a", "b", "protos"}
        net.run(5)                    # and it runs as before
        assert net.step_count == 25
    assert np.isfinite(prof.report["other_s"])


def test_a_network_without_profiler_runs_its_own_code(tmp_path):
    """The default path: no wrapper in place during a run."""
    seen = []

    class Look(Observer):
        def after_step(self, loop, step):
            seen.append((type(loop.net.links[0]).__name__, "step" in loop.net.__dict__))
    with net_from(tmp_path, PARALLEL) as net:
        net.run(3, observers=[Look()])
    assert seen == [("InputLink", False)] * 3
