"""Run: the step plan of a built network, and the executor.

One outer step is::

    for each generation of the outer scale (networkx topological generations of
    the delay-0 links; an inner scale counts as one node):
        run its tasks — a group, or an inner scale that loops `repeat` times
        (or until a group's boolean output is true) over its own generations,
        with its own learning phase and delay buffers at each iteration —
        sequentially, or on persistent worker threads when they are heavy
    learning phase (rules of the links whose target is in the outer scale)
    shift the delay buffers of the outer scale

:func:`make_plan` builds the :class:`~neurosim.plan.Plan` of this; the passes of
:mod:`neurosim.plan` decide threads and prefetching; :class:`Scheduler` executes
whichever plan it holds. A generation runs in parallel only when the threads pass
says so — the result is the same either way, since groups write only their own
outputs and state.
"""
from __future__ import annotations

import queue
import threading

import networkx as nx
import numpy as np

from .errors import SpecError
from .plan import Block, GroupTask, Plan, ScaleTask, Task, with_threads

__all__ = ["GroupTask", "ScaleTask", "Task", "Scheduler", "make_plan"]


def make_plan(groups, specs, links, scales, runner: "Scheduler", finite_views, network: str = "") -> Plan:
    """Arrange the network into blocks — the outer scale and one per inner scale —
    with their generations, learning links and delay buffers."""
    scale_of = {n: specs[n].scale for n in groups}

    def node(n):
        s = scale_of[n]
        return ("scale", s) if s else ("group", n)

    outer_graph = nx.DiGraph()
    inner_graphs = {name: nx.DiGraph() for name in scales}
    reads: dict[str, set] = {n: set() for n in groups}
    for n in groups:  # insertion order = YAML order, which breaks ties in generations
        outer_graph.add_node(node(n))
        if scale_of[n]:
            inner_graphs[scale_of[n]].add_node(n)
    for l in links:
        if l.delay:
            continue
        a, b = l.source.name, l.target.name
        reads[b].add(a)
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

    def generations(graph, make):
        order = {n: i for i, n in enumerate(graph.nodes)}
        return tuple(tuple(make(n) for n in sorted(gen, key=order.get))
                     for gen in nx.topological_generations(graph))

    def group_task(name):
        return GroupTask(groups[name], specs[name].every, finite_views[name], reads[name], scale_of[name])

    def scale_task(scale):
        members = {n for n in groups if scale_of[n] == scale}
        outside = set().union(*(reads[n] for n in members)) - members if members else set()
        return ScaleTask(scale, outside, members, runner)

    learning = {name: [] for name in [None, *scales]}
    delayed = {name: [] for name in [None, *scales]}
    for l in links:
        sa, sb = scale_of[l.source.name], scale_of[l.target.name]
        # Learning runs at each tick of the target's scale; a delay counts ticks of
        # the scale both ends share (inner iterations), else outer steps.
        if l.rule is not None:
            learning[sb].append(l)
        if l.delay:
            delayed[sa if sa and sa == sb else None].append(l)

    def block(name, gens, repeat=1, until=None):
        return Block(name, repeat, until, gens, (False,) * len(gens), tuple(learning[name]),
                     tuple(delayed[name]), tuple(groups[n] for n in groups if scale_of[n] == name))

    inner = []
    for name, s in scales.items():
        until = None
        if s.until is not None:
            g = groups[s.until[0]]
            until = (g.name, s.until[1] or g.main_output)
        inner.append(block(name, generations(inner_graphs[name], group_task), s.repeat, until))
    outer = block(None, generations(outer_graph, lambda nd: scale_task(nd[1]) if nd[0] == "scale"
                                    else group_task(nd[1])))
    return Plan(network, outer, tuple(inner), runner.threads, passes=("build",))


class Scheduler:
    """Executes a plan; owns the worker threads. ``read(group, output)`` gives the
    array the plan's readers see (a published copy when that group is prefetched)."""

    def __init__(self, threads: int = 1, min_parallel_us: float = 150.0):
        self.threads = max(1, int(threads))
        self.min_parallel_us = min_parallel_us
        self.pool = _WorkerPool(self.threads - 1) if self.threads > 1 else None
        self.plan: Plan | None = None
        self.fixed = False            # threads decided by hand: the run loop does not measure
        self._until: dict[str, object] = {}
        self.read = None

    def close(self):
        if self.pool is not None:
            self.pool.close()
            self.pool = None

    def set_plan(self, plan: Plan) -> None:
        self.plan = plan
        self._until = {b.name: self.read(*b.until) for b in plan.inner if b.until is not None}

    # ------------------------------------------------------ plan (compat)
    @property
    def outer(self) -> Block:
        return self.plan.outer

    @property
    def blocks(self) -> tuple[Block, ...]:
        return self.plan.blocks

    def calibrate(self, timings: dict[str, float] | None = None) -> None:
        """Apply the threads pass with the measured task times (default: their
        means so far)."""
        if timings is None:
            timings = {t.name: t.mean_us for t in self.plan.tasks()}
        self.set_plan(with_threads(self.plan, self.threads, timings, self.min_parallel_us))
        self.fixed = True

    def force_parallel(self, on: bool = True) -> None:
        """Run every multi-task generation on threads (benchmarks, tests)."""
        self.set_plan(with_threads(self.plan, self.threads if on else 1, force=on))
        self.fixed = True

    # ----------------------------------------------------------------- run
    def run_step(self, step: int, check_finite: bool) -> None:
        self.run_block(self.plan.outer, step, check_finite, tick=step)

    def run_block(self, block: Block, step: int, check_finite: bool, tick: int | None = None) -> int:
        """Run one block (its iterations, for an inner scale); returns the iterations run."""
        inner = block.name is not None
        n_iter = block.repeat if inner else 1
        until = self._until.get(block.name) if inner else None
        pool = self.pool
        # Inside an inner scale the outputs are checked once, when its loop ends:
        # checking every iteration cost ~10 % of an LPMP panorama (20 focus points)
        check_each = check_finite and not inner
        it = 0
        for it in range(n_iter):
            t = it if inner else tick
            for gi, gen in enumerate(block.generations):
                if pool is not None and len(gen) > 1 and block.is_parallel(gi):
                    pool.run(gen, step, t, check_each)
                else:
                    for task in gen:
                        task.run(step, t, check_each)
            _learn(block)
            for link in block.delayed:
                link.shift_history()
            if until is not None and bool(until.flat[0]):
                break
        if check_finite and inner:
            for task in block.tasks():
                task.check(step, f" (end of inner scale '{block.name}', iteration {it})")
        return it + 1


def _learn(block: Block) -> None:
    for link in block.learning:
        if link.rule.uses_mask and not link.target.learning_marked:
            continue
        gate = 1.0 if link.gate is None else float(link.gate.flat[0])
        link.rule.apply(link, gate)
    for g in block.members:
        if g.learning_marked:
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
            tasks, step, tick, check, errstate = job
            err = None
            with np.errstate(**errstate):   # numpy's warnings as the main thread has them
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
        errstate = np.geterr()
        for q, share in zip(self.queues, shares[1:]):
            if share:
                q.put((share, step, tick, check, errstate))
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
