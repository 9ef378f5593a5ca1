"""Open-loop sources one step ahead: while the network computes step t, a worker
thread computes step t+1 of the groups that depend on nothing else (a robot on a
fixed trajectory and its camera, a dataset reader and its decoder, a learn
signal), so that rendering or decoding overlaps the rest of the network.

The results are the same as without prefetching, bit for bit: the rest of the
network reads *published copies* of those groups' outputs, refreshed at each
step barrier, never the arrays the worker is writing. A group is an open-loop
source when it sits in the outer time scale, runs every step, and all its inputs
come (without delay or learning) from other open-loop sources.

What it changes for a user: during a run, the source groups' own ``out`` arrays
hold the next step (read them through recordings, or :meth:`Prefetcher.output`);
a run stopped by a signal finishes the step already started; and if the rest of
the network ends a run early (an error, or end of data in a group that is not a
source), the sources are one step ahead, so that state is not saved.
"""
from __future__ import annotations

import queue
import threading

import numpy as np

from .errors import BuildError
from .runtime import GroupTask


def open_loop_sources(net) -> list[str]:
    """Names of the outer-scale groups whose inputs all come from other such groups."""
    incoming: dict[str, list] = {name: [] for name in net.groups}
    for link in net.links:
        incoming[link.target.name].append(link)
    chosen: set[str] = set()
    order = [t.group.name for gen in net.scheduler.outer.generations for t in gen if isinstance(t, GroupTask)]
    for name in order:  # topological: a group's sources come before it
        spec = net.spec.groups[name]
        if spec.scale is not None or spec.every != 1:
            continue
        if all(l.source.name in chosen and l.delay == 0 and l.rule is None for l in incoming[name]):
            chosen.add(name)
    return [n for n in order if n in chosen]


class Prefetcher:
    """Runs the open-loop sources of ``net`` on a worker thread, one step ahead."""

    def __init__(self, net):
        self.net = net
        names = open_loop_sources(net)
        rest = [n for n in net.groups if n not in names]
        self.sources = names if rest else []   # a network of sources only has nothing to overlap
        chosen = set(self.sources)
        outer = net.scheduler.outer
        self.tasks = [t for gen in outer.generations for t in gen
                      if isinstance(t, GroupTask) and t.group.name in chosen]
        if not self.tasks:
            return
        outer.generations = [g for g in ([t for t in gen if t not in self.tasks] for gen in outer.generations) if g]
        outer.parallel = [False] * len(outer.generations)
        if net.scheduler.threads > 1:
            net.scheduler._calibrated = False   # decide again without the sources
        # published copies of every source output read outside the sources
        self.published: dict[int, tuple[np.ndarray, np.ndarray]] = {}

        def publish_copy(array):
            entry = self.published.get(id(array))
            if entry is None:
                entry = self.published[id(array)] = (array, array.copy())
            return entry[1]

        by_id = {id(a): (g.name, k) for g in net.groups.values() if g.name in chosen for k, a in g.out.items()}
        for link in net.links:
            if link.source.name in chosen and link.target.name not in chosen:
                pub = publish_copy(link._src_array)
                link._src_array = pub
                if not link.delay:
                    link.x = pub
            if link.gate is not None and id(link.gate) in by_id:
                link.gate = publish_copy(link.gate)
        for block in net.scheduler.blocks:
            if block.until is not None and id(block.until) in by_id:
                block.until = publish_copy(block.until)
        net.record_items = [(key, publish_copy(a) if id(a) in by_id else a, every)
                            for key, a, every in net.record_items]
        self._names = {v: publish_copy(net.groups[v[0]].out[v[1]]) for v in by_id.values()}
        self.inflight: int | None = None     # the step the worker is computing
        self.ahead = False                   # the sources are one step past the network
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._done: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._work, name="neurosim-prefetch", daemon=True)
        self._thread.start()

    @property
    def active(self) -> bool:
        return bool(self.tasks)

    def output(self, group: str, output: str) -> np.ndarray:
        """The published value of a source output (the network's current step)."""
        return self._names[(group, output)]

    # ------------------------------------------------------------------ run
    def _run(self, step: int) -> None:
        check = self.net.check_finite
        for task in self.tasks:
            task.run(step, step, check)

    def _work(self) -> None:
        while True:
            step = self._jobs.get()
            if step is None:
                return
            try:
                self._run(step)
                self._done.put(None)
            except BaseException as e:  # raised on the main thread, at that step
                self._done.put(e)

    def begin(self, step: int, ahead: bool) -> None:
        """Make the sources' outputs of ``step`` visible to the network; with
        ``ahead``, start computing ``step + 1`` on the worker."""
        if self.inflight is not None:
            if self.inflight != step:
                raise RuntimeError(f"prefetch: step {self.inflight} in flight, step {step} asked")
            self.inflight = None
            err = self._done.get()
            if err is not None:
                raise err
        else:
            self._run(step)
        for own, pub in self.published.values():
            np.copyto(pub, own)
        if ahead:
            self.inflight = step + 1
            self._jobs.put(step + 1)

    def settle(self) -> None:
        """Wait for a step in flight when the run ends before using it."""
        if self.inflight is None:
            return
        self.inflight = None
        self._done.get()        # its error, if any, is not this run's (the run already ended)
        self.ahead = True

    def refresh(self) -> None:
        """After the sources' state was loaded: publish it again."""
        for own, pub in self.published.values():
            np.copyto(pub, own)
        self.ahead = False

    def check_saveable(self) -> None:
        if self.ahead:
            raise BuildError("the prefetched source groups (" + ", ".join(self.sources) + ") ran one step "
                             "ahead when the run ended early, so this state is not consistent; run "
                             "without --prefetch to save it")

    def close(self) -> None:
        if self.tasks and self._thread.is_alive():
            self.settle()
            self._jobs.put(None)
            self._thread.join(timeout=10)
