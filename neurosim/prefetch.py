"""Open-loop sources one step ahead: while the network computes step t, a worker
thread computes step t+1 of groups that depend on nothing else (a robot on a
fixed trajectory and its camera, a dataset reader and its decoder, a learn
signal), so that rendering or decoding overlaps the rest of the network. Which
of the sources the worker takes is measured over the first steps: the set of
them, closed upstream, that balances the two threads.

The results are the same as without prefetching, bit for bit: the rest of the
network reads *published copies* of those groups' outputs, refreshed at each
step barrier, never the arrays the worker is writing. A group is an open-loop
source when it sits in the outer time scale, runs every step, and all its inputs
come (without delay or learning) from other open-loop sources.

The prefetch pass (:func:`neurosim.plan.with_prefetch`) chooses the sources and
takes them out of the plan's generations; this module executes them.

What it changes for a user: during a run, the source groups' own ``out`` arrays
hold the next step (read them through recordings, or :meth:`Network.read`);
a run stopped by a signal finishes the step already started; and if the rest of
the network ends a run early (an error, or end of data in a group that is not a
source), the sources are one step ahead, so that state is not saved.
"""
from __future__ import annotations

import queue
import threading
import time

import numpy as np

from .errors import BuildError
from .links import read_only
from .plan import open_loop_sources as plan_sources


def open_loop_sources(net) -> list[str]:
    """Names of the outer-scale groups whose inputs all come from other such groups."""
    return [t.name for t in plan_sources(net.base_plan, net.links, net.spec.groups)]


class Prefetcher:
    """Runs the open-loop sources of a plan (``tasks``, the prefetch pass's) on a
    worker thread, one step ahead.

    The sources run on the main thread for the first ``CALIBRATION`` steps, which
    measures them; then the worker takes the *stage*: the sources, closed
    upstream, that balance the two threads (the stage's cost against the rest of
    the sources plus the network; :meth:`_balanced_stage`). The other sources stay on
    the main thread, at the start of each step, reading the stage's published
    outputs like the rest of the network does. Readers outside the stage are bound
    to published copies when the stage is chosen (:meth:`_split`)."""

    CALIBRATION = (2, 5)   # measure the 3rd-5th steps run (after the first ones' compilation)

    def __init__(self, net, tasks):
        self.net = net
        self.tasks = list(tasks)
        self.sources = [t.name for t in self.tasks]
        chosen = set(self.sources)
        self.stage: list = []                  # run on the worker, one step ahead (after calibration)
        self.on_main: list = list(self.tasks)  # run on the main thread at the start of the step
        self.inflight: int | None = None       # the step the worker is computing
        self.ahead = False                     # the sources are one step past the network
        self._outputs = {id(a): (g.name, k) for g in net.groups.values() if g.name in chosen
                         for k, a in g.out.items()}
        # published copies: (own array, copy, producing group), made for the outputs
        # someone outside the worker reads (observers through Network.read, links at the split)
        self.published: dict[int, tuple[np.ndarray, np.ndarray, str]] = {}
        self._src_s = [0.0] * len(self.tasks)   # calibration: time of each source
        self._rest_s = 0.0                      # and of the main thread between two steps' sources
        self._t_last: float | None = None
        self._calls = 0                         # steps begun (a resumed run counts from its start)
        self._split_done = False
        self._jobs: queue.SimpleQueue = queue.SimpleQueue()
        self._done: queue.SimpleQueue = queue.SimpleQueue()
        self._thread = threading.Thread(target=self._work, name="neurosim-prefetch", daemon=True)
        self._thread.start()

    def _copy_of(self, array) -> np.ndarray:
        entry = self.published.get(id(array))
        if entry is None:
            entry = self.published[id(array)] = (array, array.copy(), self._outputs[id(array)][0])
        return entry[1]

    def output(self, group: str, output: str) -> np.ndarray:
        """A source output as of the network's current step (a published copy,
        refreshed at each step barrier)."""
        own = self.net.groups[group].out[output]
        return self._copy_of(own) if id(own) in self._outputs else own

    # ------------------------------------------------------------ calibration
    def _split(self) -> None:
        """Choose the stage from the measured costs, and point its readers
        outside the stage at published copies."""
        self._split_done = True
        chosen = self._balanced_stage(self._src_s, self._rest_s)
        self.stage = [t for i, t in enumerate(self.tasks) if i in chosen]
        self.on_main = [t for i, t in enumerate(self.tasks) if i not in chosen]
        staged = {t.group.name for t in self.stage}
        net = self.net
        for link in net.links:
            if link.source.name in staged and link.target.name not in staged:
                pub = self._copy_of(link._src_array)
                link._src_array = pub
                if not link.delay:
                    link.x = read_only(pub)
            if link.gate is not None and self._outputs.get(id(link.gate), ("",))[0] in staged:
                link.gate = self._copy_of(link.gate)

    MAX_SUBSETS = 12   # sources up to which every upstream-closed subset is tried (else prefixes)

    def _balanced_stage(self, src: list[float], rest: float) -> set[int]:
        """Indices (into ``self.tasks``) of the stage: the non-empty set of sources,
        closed upstream (a staged source's source inputs are staged too), whose
        slower thread — the stage against the other sources plus the network — is
        fastest; ties go to the smaller stage, then the earlier sources. A DAG of
        sources (e.g. a camera feeding two descriptor chains) can balance better
        than any prefix of one topological order."""
        n = len(self.tasks)
        index = {t.group.name: i for i, t in enumerate(self.tasks)}
        upstream = [0] * n
        for link in self.net.links:
            i, j = index.get(link.source.name), index.get(link.target.name)
            if i is not None and j is not None:
                upstream[j] |= 1 << i
        total = sum(src)
        if n <= self.MAX_SUBSETS:
            candidates = range(1, 1 << n)
        else:   # a prefix of the topological order is always closed upstream
            candidates = [(1 << k) - 1 for k in range(1, n + 1)]
        best = None
        for mask in candidates:
            if any(mask >> j & 1 and upstream[j] & ~mask for j in range(n)):
                continue
            staged = sum(src[j] for j in range(n) if mask >> j & 1)
            key = (max(staged, total - staged + rest), bin(mask).count("1"),
                   [j for j in range(n) if mask >> j & 1])
            if best is None or key < best:
                best = key
        return set(best[2])

    # ------------------------------------------------------------------ run
    def _run(self, tasks, step: int) -> None:
        check = self.net.check_finite
        for task in tasks:
            task.run(step, step, check)

    def _work(self) -> None:
        while True:
            job = self._jobs.get()
            if job is None:
                return
            step, errstate = job
            try:
                with np.errstate(**errstate):   # numpy's warnings as the main thread has them
                    self._run(self.stage, step)
                self._done.put(None)
            except BaseException as e:  # raised on the main thread, at that step
                self._done.put(e)

    def _publish(self, groups: set[str]) -> None:
        for own, pub, g in self.published.values():
            if g in groups:
                np.copyto(pub, own)

    def begin(self, step: int, ahead: bool) -> None:
        """Compute the sources of ``step`` (or collect them from the worker) and
        publish them; with ``ahead``, start the stage of ``step + 1`` on the worker."""
        lo, hi = self.CALIBRATION
        t0 = time.perf_counter()
        n = self._calls
        self._calls += 1
        measuring = not self._split_done and lo <= n < hi
        if not self._split_done:
            if lo < n <= hi and self._t_last is not None:
                self._rest_s += t0 - self._t_last     # the network since the last sources
            if n >= hi:
                self._split()
        if self.inflight is not None:
            if self.inflight != step:
                raise RuntimeError(f"prefetch: step {self.inflight} in flight, step {step} asked")
            self.inflight = None
            err = self._done.get()
            if err is not None:
                raise err
        elif self.stage:
            self._run(self.stage, step)
        staged = {t.group.name for t in self.stage}
        self._publish(staged)
        if ahead and self.stage:
            self.inflight = step + 1
            self._jobs.put((step + 1, np.geterr()))
        if measuring:
            for i, task in enumerate(self.on_main):
                t = time.perf_counter()
                task.run(step, step, self.net.check_finite)
                self._src_s[i] += time.perf_counter() - t
        else:
            self._run(self.on_main, step)
        self._publish({t.group.name for t in self.on_main})
        self._t_last = time.perf_counter()

    def settle(self) -> None:
        """Wait for a step in flight when the run ends before using it."""
        if self.inflight is None:
            return
        self.inflight = None
        self._done.get()        # its error, if any, is not this run's (the run already ended)
        self.ahead = True

    def refresh(self) -> None:
        """After the sources' state was loaded: publish it again."""
        for own, pub, _g in self.published.values():
            np.copyto(pub, own)
        self.ahead = False

    def check_saveable(self) -> None:
        if self.ahead:
            raise BuildError("the prefetched source groups (" + ", ".join(t.group.name for t in self.stage) +
                             ") ran one step ahead when the run ended early, so this state is not "
                             "consistent; run without --prefetch to save it")

    def close(self) -> None:
        if self._thread.is_alive():
            self.settle()
            self._jobs.put(None)
            self._thread.join(timeout=10)
