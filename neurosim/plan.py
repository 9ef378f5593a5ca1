"""The step plan: what one outer step runs, as data, and the passes over it.

:func:`neurosim.runtime.make_plan` turns a built network into a :class:`Plan`:
the outer time scale and each inner scale as a :class:`Block` of generations
(batches of tasks with no delay-0 path between them), with the block's learning
links and delay buffers. A task has one declared interface (:class:`Task`): what
it reads, what it writes, its scale, whether it may run on a worker thread.

Threads, prefetching, distribution and recording are *passes*: functions from a
plan to a new plan. A pass never changes the plan it is given (plans are frozen
dataclasses of tuples, as networkx's algorithms return new graphs), so a plan can
be printed (``neurosim plan``), compared and composed: every pass records itself
in :attr:`Plan.passes`. The executor (:class:`neurosim.runtime.Scheduler`) runs
whatever plan it holds; the run loop (:mod:`neurosim.loop`) swaps in the plan a
pass returns, e.g. the threads pass once the first steps have been measured.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field, replace
from typing import Callable

import numpy as np

from . import kernels
from .errors import NeurosimError, SimulationError
from .group import EndOfData


class Task:
    """One unit of a generation. ``reads``/``writes``: the groups whose outputs it
    reads (delay 0) and the groups whose outputs and state it writes; ``scale``:
    the inner scale it belongs to (``None``: the outer step); ``worker_ok``: it may
    run on a worker thread (its work releases the GIL). ``group`` is the local
    group it computes, if any. Timing is kept per task (``time_s``, ``calls``)."""

    __slots__ = ("time_s", "calls")   # (slots: the step path reads them at every call)
    name: str = ""
    reads: frozenset = frozenset()
    writes: frozenset = frozenset()
    scale: str | None = None
    worker_ok: bool = False
    every: int = 1
    group = None

    def __init__(self):
        self.time_s = 0.0
        self.calls = 0

    def run(self, step: int, tick: int, check_finite: bool) -> None:
        raise NotImplementedError

    def check(self, step: int, where: str = "") -> None:
        """Raise if an output this task wrote holds NaN or infinity (default: nothing to check)."""

    @property
    def mean_us(self) -> float:
        return 1e6 * self.time_s / self.calls if self.calls else 0.0


class GroupTask(Task):
    """Step one group (every ``every``-th tick) and check its float outputs."""

    __slots__ = ("group", "name", "every", "finite", "reads", "writes", "scale", "inner", "worker_ok")

    def __init__(self, group, every: int, finite: list[tuple[str, np.ndarray]], reads=(), scale=None):
        super().__init__()
        self.group = group
        self.name = group.name
        self.every = every
        self.finite = finite          # flat views of float outputs, to check for NaN/inf
        self.reads = frozenset(reads)
        self.writes = frozenset((group.name,))
        self.scale = scale
        self.inner = scale is not None   # (the outer step leaves the group's iteration at 0)
        self.worker_ok = type(group).parallel_safe

    def run(self, step: int, tick: int, check_finite: bool) -> None:
        if tick % self.every:
            return
        g = self.group
        g.step_index = step
        if self.inner:
            g.iteration = tick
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
        g = self.group
        for out_name, flat in self.finite:
            if not kernels.all_finite(flat):
                bad = int(np.count_nonzero(~np.isfinite(flat)))
                raise SimulationError(f"group '{g.name}' ({g.type_name}): output '{out_name}' "
                                      f"has {bad} NaN/infinite value(s) at step {step}{where} "
                                      f"(--no-check-finite to skip this check)")


class ScaleTask(Task):
    """An inner scale, run as one task of the enclosing generation: the executor
    runs the plan's block of that name."""

    def __init__(self, scale: str, reads, writes, runner):
        super().__init__()
        self.block_name = scale
        self.name = f"[scale {scale}]"
        self.reads = frozenset(reads)
        self.writes = frozenset(writes)
        self.runner = runner
        self.iterations = 0

    def run(self, step: int, tick: int, check_finite: bool) -> None:
        t0 = time.perf_counter()
        self.iterations += self.runner.run_block(self.runner.plan.block(self.block_name), step, check_finite)
        self.time_s += time.perf_counter() - t0
        self.calls += 1


@dataclass(frozen=True)
class Block:
    """A time scale: the outer step (``name`` None), or an inner scale that loops
    ``repeat`` times or until the boolean output ``until`` (group, output) is true."""

    name: str | None
    repeat: int = 1
    until: tuple[str, str] | None = None
    generations: tuple[tuple[Task, ...], ...] = ()
    parallel: tuple[bool, ...] = ()
    learning: tuple = ()          # InputLinks with a rule (run after each tick of the block)
    delayed: tuple = ()           # InputLinks with delay ≥ 1 (shifted after each tick)
    members: tuple = ()           # the groups computed in this block (their learn masks are cleared)

    def tasks(self):
        for gen in self.generations:
            yield from gen

    def is_parallel(self, gi: int) -> bool:
        return bool(self.parallel) and self.parallel[gi]


@dataclass(frozen=True)
class Plan:
    """What one outer step runs. ``prefetch``: the open-loop source groups computed
    one step ahead on a thread (removed from the outer generations); ``node``: the
    node of a distributed run this plan is cut for; ``passes``: how it was made."""

    network: str
    outer: Block
    inner: tuple[Block, ...] = ()
    threads: int = 1
    prefetch: tuple[Task, ...] = ()
    node: str | None = None
    passes: tuple[str, ...] = ()
    _index: dict = field(default=None, compare=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "_index", {b.name: b for b in self.inner})

    def block(self, name: str) -> Block:
        return self._index[name]

    @property
    def blocks(self) -> tuple[Block, ...]:
        return (self.outer, *self.inner)

    def tasks(self):
        """Every task of the plan, the prefetched sources first."""
        yield from self.prefetch
        for b in self.blocks:
            yield from b.tasks()

    def with_blocks(self, fn: Callable[[Block], Block], pass_name: str, **changes) -> "Plan":
        """A new plan whose blocks are ``fn(block)``; ``pass_name`` is recorded."""
        return replace(self, outer=fn(self.outer), inner=tuple(fn(b) for b in self.inner),
                       passes=(*self.passes, pass_name), **changes)

    def parallel_generations(self) -> list[str]:
        """The generations that run on threads, as ``scale: task, task`` lines."""
        out = []
        for b in self.blocks:
            for gi, gen in enumerate(b.generations):
                if b.is_parallel(gi):
                    out.append(f"{b.name or 'outer'} generation {gi}: " + ", ".join(t.name for t in gen))
        return out


# ------------------------------------------------------------------- passes
def with_threads(plan: Plan, threads: int, timings: dict[str, float] | None = None,
                 min_parallel_us: float = 150.0, force: bool = False) -> Plan:
    """The threads pass: a generation runs on the worker threads when at least two
    of its tasks may run on a worker and were measured (``timings``: task name →
    mean µs per call) above ``min_parallel_us`` — waking a thread costs tens of µs
    on these machines, a sequential call under 1 µs. ``force``: every generation
    of two or more tasks (benchmarks, tests). Without timings nothing is parallel
    yet (the run loop measures the first steps, then applies this pass again)."""
    threads = max(1, int(threads))

    def decide(gen) -> bool:
        if threads < 2 or len(gen) < 2:
            return False
        if force:
            return True
        if timings is None:
            return False
        heavy = [t for t in gen if t.worker_ok and timings.get(t.name, 0.0) >= min_parallel_us]
        return len(heavy) >= 2

    label = f"threads {threads}" + (" (forced)" if force else " (measured)" if timings is not None else "")
    return plan.with_blocks(lambda b: replace(b, parallel=tuple(decide(g) for g in b.generations)),
                            label, threads=threads)


def without_tasks(plan: Plan, moved: set, pass_name: str, **changes) -> Plan:
    """A new plan without the tasks in ``moved`` (empty generations dropped)."""
    def cut(b: Block) -> Block:
        gens = tuple(g for g in (tuple(t for t in gen if t not in moved) for gen in b.generations) if g)
        return replace(b, generations=gens, parallel=(False,) * len(gens))
    return plan.with_blocks(cut, pass_name, **changes)


def open_loop_sources(plan: Plan, links, specs) -> list[GroupTask]:
    """The outer-scale group tasks whose inputs all come (without delay or
    learning) from other such tasks: a robot on a fixed trajectory and its camera,
    a dataset reader and its decoder. In topological order."""
    incoming: dict[str, list] = {}
    for link in links:
        incoming.setdefault(link.target.name, []).append(link)
    chosen: dict[str, GroupTask] = {}
    for t in plan.outer.tasks():
        if type(t) is not GroupTask:
            continue
        spec = specs[t.name]
        if spec.scale is not None or spec.every != 1:
            continue
        if all(l.source.name in chosen and l.delay == 0 and l.rule is None for l in incoming.get(t.name, [])):
            chosen[t.name] = t
    return list(chosen.values())


def with_prefetch(plan: Plan, links, specs) -> Plan:
    """The prefetch pass: the open-loop sources leave the outer generations and
    are computed one step ahead (which of them on the worker is measured during
    the run; :mod:`neurosim.prefetch`). A plan with nothing else to overlap is
    returned unchanged but for the record of the pass."""
    sources = open_loop_sources(plan, links, specs)
    rest = [t for t in plan.outer.tasks() if t not in sources] + [t for b in plan.inner for t in b.tasks()]
    if not sources or not rest:
        return replace(plan, passes=(*plan.passes, "prefetch (nothing to overlap)"))
    return without_tasks(plan, set(sources), "prefetch", prefetch=tuple(sources))
