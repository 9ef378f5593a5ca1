"""One plan, transformed by passes that return new plans; one run loop behind
every mode; learned memory observable by name; the options combine."""
import hashlib
import json

import numpy as np
import pytest

from neurosim import checkpoint, session
from neurosim.cli import main
from neurosim.distributed import node_plan
from neurosim.loop import Observer, RunLoop
from neurosim.plan import with_prefetch, with_threads
from neurosim.record import load_recording
from neurosim.spec import load_spec

from .helpers import net_from, write
from .test_prefetch import NET as PF_NET

BRANCHES = """
network: t
groups:
  src: {type: basic.noise, size: 1000}
  a: {type: test.busy, params: {reps: 20}}
  b: {type: test.busy, params: {reps: 30}}
  sum: {type: basic.leaky, size: 1000}
links:
  - {from: src, to: a}
  - {from: src, to: b}
  - {from: [a, b], to: sum, type: one_to_one}
record: [sum]
"""


def _shape(plan):
    return [(b.name, [[t.name for t in g] for g in b.generations], b.parallel, len(b.learning), len(b.delayed))
            for b in plan.blocks], [t.name for t in plan.prefetch], plan.passes


def test_passes_return_new_plans_and_never_change_theirs(tmp_path):
    with net_from(tmp_path, PF_NET, threads=2) as net:
        base = net.base_plan
        before = _shape(base)
        pre = with_prefetch(base, net.links, net.spec.groups)
        thr = with_threads(base, 2, force=True)
        assert _shape(base) == before                     # the build's plan is untouched
        assert [t.name for t in pre.prefetch] == ["src", "gate", "heavy"]
        assert all(t.name not in ("src", "gate", "heavy") for t in pre.outer.tasks())
        assert pre.passes == ("build", "prefetch") and thr.passes[-1] == "threads 2 (forced)"
        assert not any(any(b.parallel) for b in pre.blocks) and any(thr.outer.parallel)
        assert not any(base.outer.parallel) and _shape(base) == before
        cut = node_plan(net, "main")
        assert cut.node == "main" and _shape(base) == before


def test_every_task_declares_its_interface(tmp_path):
    with net_from(tmp_path, PF_NET) as net:
        by_name = {t.name: t for t in net.plan.tasks()}
        assert by_name["protos"].reads == {"heavy"} and by_name["protos"].writes == {"protos"}
        assert by_name["loop"].reads == set()          # its inputs are delayed
        assert all(t.scale is None and isinstance(t.worker_ok, bool) for t in by_name.values())


def test_threads_calibrate_on_the_runs_own_steps_after_warm_up_also_after_a_resume(tmp_path):
    spec = load_spec(write(tmp_path, BRANCHES))
    session.run(spec, steps=40, seed=1, save_state=tmp_path / "s")
    with net_from(tmp_path, BRANCHES, seed=1, threads=2, min_parallel_us=0.0) as net:
        checkpoint.load(net, tmp_path / "s")
        assert net.step_count == 40
        net.run(RunLoop.WARMUP + RunLoop.MEASURE - 1)
        assert not any(any(b.parallel) for b in net.plan.blocks)    # still measuring
        net.run(1)                                                  # (also across calls of run)
        assert net.plan.parallel_generations() == ["outer generation 1: a, b"]
        assert net.plan.passes[-1] == "threads 2 (measured)"
        net.run(3)
        assert net.plan.passes.count("threads 2 (measured)") == 1   # measured once


def test_first_steps_compile_time_is_not_measured(tmp_path):
    """A group that is slow only on its first call (numba compiling) is measured
    on the steps after warm-up: with a threshold between its first call and its
    steady cost, no generation goes to the threads."""
    with net_from(tmp_path, BRANCHES, threads=2) as probe:
        probe.run(8)
        steady = max(t.mean_us for t in probe.plan.tasks() if t.name in ("a", "b"))
    with net_from(tmp_path, BRANCHES, threads=2, min_parallel_us=steady * 20) as net:
        for t in net.plan.tasks():
            if t.name in ("a", "b"):
                t.time_s, t.calls = 10.0, 1     # a first call of 10 s, as a compile would be
        net.run(RunLoop.WARMUP + RunLoop.MEASURE)
        assert net.plan.passes[-1] == "threads 2 (measured)"
        assert not net.plan.parallel_generations()


def test_manifest_says_which_generations_ran_in_parallel(tmp_path):
    spec = load_spec(write(tmp_path, BRANCHES))
    res = session.run(spec, steps=12, threads=2, out_dir=tmp_path / "run")
    m = json.loads((tmp_path / "run" / "manifest.json").read_text())
    assert m["plan"][0] == "build" and m["plan"][-1] == "threads 2 (measured)"
    assert m["parallel_generations"] == res.manifest["parallel_generations"]
    assert isinstance(m["parallel_generations"], list)


def test_plan_command_prints_the_plan_of_its_options(capsys):
    assert main(["plan", "networks/lpmp.yaml", "--threads", "2", "--prefetch"]) == 0
    text = capsys.readouterr().out
    assert "passes: build → prefetch → threads 2" in text
    assert "prefetch (one step ahead, before the step): robot, learn, camera, gradient" in text
    assert "scale explore: repeat 64 or until focus.done" in text
    assert main(["plan", "networks/demo_split.yaml", "--node", "brain"]) == 0
    text = capsys.readouterr().out
    assert "node brain" in text and "distribute (node brain)" in text and "generation 0: points (from sensor)" in text
    assert main(["plan", "networks/demo_split.yaml", "--node", "brian"]) == 2
    assert "did you mean 'brain'" in capsys.readouterr().err


class _Count(Observer):
    def __init__(self):
        self.events = []

    def start(self, loop):
        self.events.append(("start", loop.steps))

    def before_step(self, loop, step):
        self.events.append(("before", step))
        if step == 7:
            loop.request_stop("enough")

    def after_step(self, loop, step):
        self.events.append(("after", step))

    def end(self, loop, outcome):
        self.events.append(("end", outcome.stopped, outcome.steps))


@pytest.mark.parametrize("prefetch", [False, True])
def test_observers_see_every_step_and_may_stop_the_run(tmp_path, prefetch):
    with net_from(tmp_path, PF_NET, prefetch=prefetch) as net:
        ob = _Count()
        outcome = RunLoop(net, 20, [ob]).run()
    # with prefetch, step 7's sources were already computing: that step is finished, not dropped
    n = 8 if prefetch else 7
    assert outcome.stopped == "enough" and outcome.steps == n and outcome.end_step == n
    assert ob.events[0] == ("start", 20) and ob.events[-1] == ("end", "enough", n)
    assert [e[1] for e in ob.events if e[0] == "after"] == list(range(n))


NAMED = """
network: w
groups:
  points: {type: basic.clusters, size: 4, params: {clusters: 5, sigma: 0.02}}
  protos: {type: basic.prototypes, size: 12, params: {vigilance: 0.9}}
  trace: {type: basic.leaky, size: 12, params: {tau: 3.0}}
links:
  - {from: points, to: protos, type: one_to_all, weights: zeros, learning: one_shot, name: memory}
  - {from: protos, to: trace, type: one_to_one, weights: 0.5}
record: [protos.recruited]
"""


def test_learned_weights_and_state_are_recorded_by_name(tmp_path, capsys):
    path = write(tmp_path, NAMED)
    out = tmp_path / "run"
    assert main(["run", str(path), "--steps", "30", "--out", str(out), "--no-progress",
                 "--record", "memory.w,links[1].w", "--save-state", str(tmp_path / "s")]) == 0
    w = load_recording(out, "memory.w")
    used = load_recording(out, "memory.w.used")
    assert w.shape == (30, 12, 4) and used.shape == (30,)
    recruited = load_recording(out, "protos.recruited").reshape(30, -1).any(axis=1)
    assert used[-1] == np.count_nonzero(recruited) >= 2          # one row learned per recruit
    assert np.all(np.diff(used) >= 0) and not w[-1, used[-1]:].any() and w[-1, :used[-1]].any()
    state, _ = checkpoint.read(tmp_path / "s")
    assert np.array_equal(w[-1], state["link/0/w"])
    assert np.array_equal(load_recording(out, "links[1].w")[0], np.full(12, 0.5, np.float32))


@pytest.mark.parametrize("address, message", [
    ("memry.w", "unknown group or link name 'memry'; did you mean 'memory'?"),
    ("memory.x", "a link records its weights: write memory.w"),
    ("links[5].w", "no link links[5]: the network has 2 link(s)"),
    ("links[1].w", None),
])
def test_record_addresses_are_checked(tmp_path, capsys, address, message):
    path = write(tmp_path, NAMED)
    code = main(["check", str(path), "--record", address])
    err = capsys.readouterr().err
    if message is None:
        assert code == 0
    else:
        assert code == 2 and message in err, err


def test_state_arrays_are_recorded(tmp_path):
    """`G.state.NAME` records a declared state array (here the leaky layer's V)."""
    spec = load_spec(write(tmp_path, NAMED), record=["trace.state.v"])
    res = session.run(spec, steps=10, out_dir=tmp_path / "r", save_state=tmp_path / "s")
    v = load_recording(tmp_path / "r", "trace.state.v")
    assert v.shape == (10, 12) and "trace.state.v" in res.manifest["recordings"]
    state, _ = checkpoint.read(tmp_path / "s")
    assert np.array_equal(v[-1], state["group/trace/v"]) and not np.array_equal(v[0], v[-1])


def test_growing_state_is_refused_for_recording_with_a_reason(tmp_path, capsys):
    path = write(tmp_path, """
    network: g
    groups:
      gcn: {type: entorhinal.grid_cells, size: [20, 20, 6]}
    """)
    assert main(["check", str(path), "--record", "gcn.state.idx"]) == 2
    assert "grows as the run goes" in capsys.readouterr().err
    assert main(["check", str(path), "--record", "gcn.state.acts"]) == 2
    assert "has no state array 'acts'; did you mean 'act'?" in capsys.readouterr().err


def _digest(run_dir, keys):
    return {k: hashlib.sha256(load_recording(run_dir, k).tobytes()).hexdigest() for k in keys}


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("prefetch", [False, True])
def test_options_combine_threads_prefetch_resume_recording(tmp_path, threads, prefetch):
    """threads × prefetch × resume × recording: the same bits as the plain run."""
    spec = load_spec(write(tmp_path, PF_NET))
    keys = ["src.out", "heavy.out", "gate.out", "protos.out", "trace.out", "loop.out"]
    ref = session.run(spec, steps=24, seed=4, out_dir=tmp_path / "ref", save_state=tmp_path / "s_ref")
    assert sorted(ref.manifest["recordings"]) == sorted(keys)
    opts = dict(seed=4, threads=threads, prefetch=prefetch)
    session.run(spec, steps=10, out_dir=tmp_path / "a", save_state=tmp_path / "s_a", **opts)
    session.run(spec, steps=14, out_dir=tmp_path / "b", load_state=tmp_path / "s_a",
                save_state=tmp_path / "s_b", **opts)
    for k in keys:
        whole = load_recording(tmp_path / "ref", k)
        parts = np.concatenate([load_recording(tmp_path / "a", k), load_recording(tmp_path / "b", k)])
        assert np.array_equal(whole, parts), k
    a, _ = checkpoint.read(tmp_path / "s_ref")
    b, _ = checkpoint.read(tmp_path / "s_b")
    assert all(np.array_equal(a[k], b[k]) for k in a)
