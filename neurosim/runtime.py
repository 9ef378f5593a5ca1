"""Run: the step plan and the scheduler.

One outer step is::

    for each generation of the outer scale (networkx topological generations of
    the delay-0 links; an inner scale counts as one node):
        run its tasks — a group, or an inner scale that loops `repeat` times
        (or until a group's boolean output is true) over its own generations,
        with its own learning phase and delay buffers at each iteration —
        sequentially, or on persistent worker threads when they are heavy
    learning phase (rules of the links whose target is in the outer scale)
    shift the delay buffers of the outer scale

A generation runs in parallel only when at least two of its tasks have been
measured (during the first steps) to take more than ``min_parallel_us`` each:
waking a Python thread costs tens of µs here, a sequential call under 1 µs. The
result is the same either way — groups write only their own outputs and state.
"""
from __future__ import annotations

import queue
import threading
import time
from dataclasses import dataclass, field

import networkx as nx
import numpy as np

from . import kernels
from .errors import NeurosimError, SimulationError, SpecError
from .group import EndOfData, Group


class GroupTask:
    __slots__ = ("group", "every", "finite", "time_s", "calls", "name")

    def __init__(self, group: Group, every: int, finite: list[tuple[str, np.ndarray]]):
        self.group = group
        self.every = every
        self.finite = finite          # flat views of float outputs, to check for NaN/inf
        self.time_s = 0.0
        self.calls = 0
        self.name = group.name

    def run(self, step: int, tick: int, check_finite: bool) -> None:
        if tick % self.every:
            return
        g = self.group
        g.step_index = step
        t0 = time.perf_counter()
        try:
            g.step()
        except (EndOfData, NeurosimError):
            raise
        except Exception as e:
            raise SimulationError(f"group '{g.name}' ({g.type_name}) failed at step {step}: "
                                  f"{type(e).__name__}: {e}") from e
        self.time_s += time.perf_counter() - t0
        self.calls += 1
        if check_finite:
            self.check(step)

    def check(self, step: int, where: str = "") -> None:
        """Raise if an output holds NaN or infinity."""
        g = self.group
        for out_name, flat in self.finite:
            if not kernels.all_finite(flat):
                bad = int(np.count_nonzero(~np.isfinite(flat)))
                raise SimulationError(f"group '{g.name}' ({g.type_name}): output '{out_name}' "
                                      f"has {bad} NaN/infinite value(s) at step {step}{where} "
                                      f"(--no-check-finite to skip this check)")

    @property
    def mean_us(self) -> float:
        return 1e6 * self.time_s / self.calls if self.calls else 0.0


@dataclass
class Block:
    """A time scale: the outer step, or an inner scale that loops."""

    name: str | None
    repeat: int = 1
    until: np.ndarray | None = None
    generations: list[list] = field(default_factory=list)
    parallel: list[bool] = field(default_factory=list)
    learning: list = field(default_factory=list)      # InputLinks with a rule
    delayed: list = field(default_factory=list)       # InputLinks with delay ≥ 1
    members: list[Group] = field(default_factory=list)
    time_s: float = 0.0
    calls: int = 0
    iterations: int = 0

    def tasks(self):
        for gen in self.generations:
            yield from gen

    @property
    def mean_us(self) -> float:
        return 1e6 * self.time_s / self.calls if self.calls else 0.0


class ScaleTask:
    """An inner scale, run as one task of the enclosing generation."""

    __slots__ = ("block", "runner", "name")

    def __init__(self, block: Block, runner: "Scheduler"):
        self.block = block
        self.runner = runner
        self.name = f"[scale {block.name}]"

    def run(self, step: int, tick: int, check_finite: bool) -> None:
        t0 = time.perf_counter()
        self.runner.run_block(self.block, step, check_finite)
        self.block.time_s += time.perf_counter() - t0
        self.block.calls += 1

    @property
    def mean_us(self) -> float:
        return self.block.mean_us

    @property
    def group(self):
        return None


def build_blocks(groups: dict[str, Group], specs, links, scales, runner: "Scheduler",
                 finite_views) -> Block:
    """Arrange the network into blocks — the outer scale and one per inner scale —
    with their generations, learning links and delay buffers; returns the outer."""
    scale_of = {n: specs[n].scale for n in groups}
    outer = Block(None)
    inner = {name: Block(name, repeat=s.repeat) for name, s in scales.items()}

    def node(n):
        s = scale_of[n]
        return ("scale", s) if s else ("group", n)

    outer_graph = nx.DiGraph()
    inner_graphs = {name: nx.DiGraph() for name in inner}
    for n in groups:  # insertion order = YAML order, which breaks ties in generations
        outer_graph.add_node(node(n))
        if scale_of[n]:
            inner_graphs[scale_of[n]].add_node(n)
    for l in links:
        if l.delay:
            continue
        a, b = l.source.name, l.target.name
        sa, sb = scale_of[a], scale_of[b]
        if sa and sa == sb:
            inner_graphs[sa].add_edge(a, b)
        elif node(a) != node(b):
            outer_graph.add_edge(node(a), node(b))
    try:
        cyc = nx.find_cycle(outer_graph)
        names = " → ".join(f"scale {x[1]}" if x[0] == "scale" else x[1] for x, _ in cyc)
        raise SpecError(f"the inner scales cannot be ordered: {names} (a group outside a scale "
                        f"sits between two groups of that scale; move it into the scale or "
                        f"give a link `delay: 1`)")
    except nx.NetworkXNoCycle:
        pass

    def tasks_of(graph, make):
        order = {n: i for i, n in enumerate(graph.nodes)}
        return [[make(n) for n in sorted(gen, key=order.get)]
                for gen in nx.topological_generations(graph)]

    def group_task(name):
        return GroupTask(groups[name], specs[name].every, finite_views[name])

    for name, block in inner.items():
        block.generations = tasks_of(inner_graphs[name], group_task)
        block.members = [groups[n] for n in groups if scale_of[n] == name]
        until = scales[name].until
        if until is not None:
            g = groups[until[0]]
            out = until[1] or g.main_output
            block.until = g.out[out]
    outer.generations = tasks_of(
        outer_graph, lambda nd: ScaleTask(inner[nd[1]], runner) if nd[0] == "scale" else group_task(nd[1]))
    outer.members = [groups[n] for n in groups if not scale_of[n]]

    for l in links:
        sa, sb = scale_of[l.source.name], scale_of[l.target.name]
        # Learning runs at each tick of the target's scale; a delay counts ticks of
        # the scale both ends share (inner iterations), else outer steps.
        if l.rule is not None:
            (inner[sb] if sb else outer).learning.append(l)
        if l.delay:
            (inner[sa] if sa and sa == sb else outer).delayed.append(l)
    runner.outer = outer
    runner.blocks = [outer, *inner.values()]
    for block in runner.blocks:
        block.parallel = [False] * len(block.generations)
    return outer


class Scheduler:
    """Executes blocks; owns the worker threads."""

    def __init__(self, threads: int = 1, min_parallel_us: float = 150.0, calibration_steps: int = 3):
        self.threads = max(1, int(threads))
        self.min_parallel_us = min_parallel_us
        self.calibration_steps = calibration_steps
        self.pool = _WorkerPool(self.threads - 1) if self.threads > 1 else None
        self.outer: Block | None = None
        self.blocks: list[Block] = []
        self._calibrated = self.threads == 1

    def close(self):
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    # ---------------------------------------------------------------- plan
    def calibrate(self) -> None:
        """Decide which generations run on threads, from the measured task times."""
        for block in self.blocks:
            block.parallel = []
            for gen in block.generations:
                heavy = [t for t in gen if _parallel_safe(t) and t.mean_us >= self.min_parallel_us]
                block.parallel.append(self.pool is not None and len(heavy) >= 2)
        self._calibrated = True

    def force_parallel(self, on: bool = True) -> None:
        """Run every multi-task generation on threads (benchmarks, tests)."""
        for block in self.blocks:
            block.parallel = [on and self.pool is not None and len(g) > 1 for g in block.generations]
        self._calibrated = True

    # ----------------------------------------------------------------- run
    def run_step(self, step: int, check_finite: bool) -> None:
        if not self._calibrated and step >= self.calibration_steps:
            self.calibrate()
        self.run_block(self.outer, step, check_finite, tick=step)

    def run_block(self, block: Block, step: int, check_finite: bool, tick: int | None = None) -> None:
        inner = block.name is not None
        n_iter = block.repeat if inner else 1
        # Inside an inner scale the outputs are checked once, when its loop ends:
        # checking every iteration cost ~10 % of an LPMP panorama (20 focus points)
        check_each = check_finite and not inner
        for it in range(n_iter):
            t = it if inner else tick
            for gi, gen in enumerate(block.generations):
                if len(gen) > 1 and block.parallel and block.parallel[gi]:
                    self.pool.run(gen, step, t, check_each)
                else:
                    for task in gen:
                        task.run(step, t, check_each)
            _learn(block)
            for link in block.delayed:
                link.shift_history()
            block.iterations += 1
            if block.until is not None and bool(block.until.flat[0]):
                break
        if check_finite and inner:
            for task in block.tasks():
                check = getattr(task, "check", None)   # group tasks (and their wrappers)
                if check is not None:
                    check(step, f" (end of inner scale '{block.name}', iteration {it})")


def _parallel_safe(task) -> bool:
    flag = getattr(task, "parallel_safe", None)
    if flag is not None:
        return flag
    g = task.group
    return True if g is None else type(g).parallel_safe


def _learn(block: Block) -> None:
    for link in block.learning:
        if link.rule.uses_mask and not link.target._learn_dirty:
            continue
        gate = 1.0 if link.gate is None else float(link.gate.flat[0])
        link.rule.apply(link, gate)
    for g in block.members:
        if g._learn_dirty:
            g.clear_learning()


class _WorkerPool:
    """Persistent worker threads, one hand-off per parallel generation: the main
    thread runs the first share of the tasks itself and waits for the others."""

    def __init__(self, n_workers: int):
        self.queues = [queue.SimpleQueue() for _ in range(n_workers)]
        self.done: queue.SimpleQueue = queue.SimpleQueue()
        self.threads = [threading.Thread(target=self._work, args=(q,), daemon=True,
                                         name=f"neurosim-worker-{i}")
                        for i, q in enumerate(self.queues)]
        for t in self.threads:
            t.start()

    def _work(self, q):
        while True:
            job = q.get()
            if job is None:
                return
            tasks, step, tick, check = job
            err = None
            for task in tasks:
                try:
                    task.run(step, tick, check)
                except BaseException as e:  # reported on the main thread
                    err = e
                    break
            self.done.put(err)

    def run(self, gen, step, tick, check):
        shares = _balance(gen, len(self.queues) + 1)
        sent = 0
        for q, share in zip(self.queues, shares[1:]):
            if share:
                q.put((share, step, tick, check))
                sent += 1
        errors = []
        for task in shares[0]:
            try:
                task.run(step, tick, check)
            except BaseException as e:
                errors.append(e)
                break
        for _ in range(sent):  # always collect every worker: nothing is left running
            e = self.done.get()
            if e is not None:
                errors.append(e)
        if errors:
            raise errors[0]

    def close(self):
        for q in self.queues:
            q.put(None)
        for t in self.threads:
            t.join(timeout=5)


def _balance(tasks, k):
    """Longest-processing-time-first split of tasks into k shares (by measured time)."""
    shares = [[] for _ in range(k)]
    loads = [0.0] * k
    for t in sorted(tasks, key=lambda t: -t.mean_us):
        i = loads.index(min(loads))
        shares[i].append(t)
        loads[i] += t.mean_us or 1.0
    return shares
