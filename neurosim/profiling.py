"""What a run says about its own time: the compile notice of a first run
(:class:`CompileNotice`) and ``--profile``'s breakdown of the whole run time
(:class:`Profiler`); both are run loop observers."""
from __future__ import annotations

import sys
import time

from .compiles import CompileWatch
from .loop import Observer
from .plan import ScaleTask


class CompileNotice(Observer):
    """Says once, on stderr, that numba is compiling kernels, when it starts to (a
    cold cache: the first run after an install or a change of the code; later runs
    load them from the cache). A context manager too, to cover the build (a few
    groups call kernels when they set up)::

        with CompileNotice() as notice:
            session.run(spec, ..., observers=[notice])

    After the run: ``kernels`` and ``seconds`` compiled, ``first_s`` (run start to
    the end of the first step) and ``steady_steps_per_s`` (the steps after it)."""

    MESSAGE = "compiling kernels (first run only; later runs use the numba cache) …"

    def __init__(self, prefix: str = ""):
        self.prefix = prefix
        self.said = False
        self.watch = CompileWatch(on_start=self._say)
        self.first_s: float | None = None
        self.steady_steps_per_s: float | None = None
        self._in_with = False

    @property
    def kernels(self) -> int:
        return self.watch.kernels

    @property
    def seconds(self) -> float:
        return self.watch.seconds

    def __enter__(self):
        self._in_with = True
        self.watch.install()
        return self

    def __exit__(self, *exc):
        self._in_with = False
        self.watch.remove()

    def _say(self) -> None:
        if not self.said:
            self.said = True
            from tqdm import tqdm   # (above a progress bar, which it redraws)
            tqdm.write(self.prefix + self.MESSAGE, file=sys.stderr)

    def start(self, loop):
        self.watch.install()

    def end(self, loop, outcome):
        self.first_s, self.steady_steps_per_s = outcome.first_s, outcome.steady_steps_per_s
        if not self._in_with:        # (a context manager keeps it to its end)
            self.watch.remove()


class Profiler(Observer):
    """Where a run's whole time goes (``neurosim run --profile``): each group's
    compute, the links (projections through their topology, delay buffers),
    learning (the rules), recording, the scheduler (the plan's loops, the NaN
    check, hand-offs, publishing), waiting (remote inputs, backpressure, control,
    the prefetch worker), work overlapped on worker threads, and the rest of the
    run loop ("other": progress bar, reports, the loop itself). Set apart, out of
    the shares: the first step (its kernels load or compile) and, from the start
    of a compilation to the end of its step, any later step that compiles one.

    When the run starts it wraps, as instance attributes, the network's ``step``,
    its links' class (a subclass timing the projections and delay shifts), its
    rules' ``apply``, the worker pool's and prefetcher's hand-offs and the other
    observers (``profile_as`` names an observer's line, "recording"; otherwise its
    ``before_step`` counts as waiting and its other hooks as other), and puts them
    back when the run ends: a run without it runs what it always ran. Put it first
    among the observers (it times the others from their start). ``report`` (after
    the run) holds the figures, in seconds."""

    def __init__(self):
        self.report: dict | None = None
        self._undo: list = []

    # ---------------------------------------------------------- installation
    def start(self, loop):
        net = self.net = loop.net
        pc = time.perf_counter
        self.tasks = list(net.plan.tasks())
        self.prefetched = [t for t in net.plan.prefetch]
        n_links = max((l.index for l in net.links), default=-1) + 1
        # one flat list of accumulators, so that a snapshot is one copy:
        # [step, par_wall, par_tasks, prefetch_wall, recording, waiting, other,
        #  projections per link, shifts per link, learning per link]
        self.STEP, self.PAR_WALL, self.PAR_TASKS, self.PF_WALL, self.REC, self.WAIT, self.OTHER = range(7)
        self.PROJ, self.SHIFT, self.LEARN = 7, 7 + n_links, 7 + 2 * n_links
        acc = self.acc = [0.0] * (7 + 3 * n_links)
        self.excluded = [0.0] * (len(acc) + 2 * len(self.tasks))
        self.watch = CompileWatch(on_start=self._compiling)
        self.waits_for_peers = any(t.group is None and not isinstance(t, ScaleTask) for t in self.tasks)
        self.first_s, self.first_kernels = 0.0, 0
        self.later: list[dict] = []   # compiling steps after the first: step, kernels, seconds
        self._cut = None
        self._t_step = None
        self.steps = 0

        # the network's step
        step = net.step

        def timed_step(*, _ahead=False):
            t0 = pc()
            self._t_step = t0
            if self.steps == 0:
                self._cut_begin(t0)
            try:
                step(_ahead=_ahead)
            finally:
                t1 = pc()
                acc[0] += t1 - t0
                self._t_step = None
                self.steps += 1
                if self._cut is not None:
                    self._cut_end(t1)
        net.step = timed_step
        self._undo.append(lambda: net.__dict__.pop("step", None))

        # the links: a subclass per link class (same slots, so __class__ can change)
        classes = {}
        for link in net.links:
            base = type(link)
            if base not in classes:
                classes[base] = _timed_link_class(base, acc, self.PROJ, self.SHIFT)
            link.__class__ = classes[base]
            self._undo.append(lambda link=link, base=base: setattr(link, "__class__", base))
            if link.rule is not None:
                link.rule.apply = _timed(link.rule.apply, acc, self.LEARN + link.index)
                self._undo.append(lambda r=link.rule: r.__dict__.pop("apply", None))

        # parallel generations: their wall time on the main thread and their tasks'
        # time, whose difference ran at the same time on the workers
        pool = net.scheduler.pool
        if pool is not None:
            run = pool.run

            def timed_run(gen, step, tick, check):
                before = sum(t.time_s for t in gen)
                t0 = pc()
                try:
                    run(gen, step, tick, check)
                finally:
                    acc[1] += pc() - t0
                    acc[2] += sum(t.time_s for t in gen) - before
            pool.run = timed_run
            self._undo.append(lambda: pool.__dict__.pop("run", None))
        pf = net.prefetcher
        if pf is not None:
            pf.begin = _timed(pf.begin, acc, self.PF_WALL)
            self._undo.append(lambda: pf.__dict__.pop("begin", None))

        # the other observers (the loop calls the list's entries, from the next on)
        obs = loop.observers
        for i, ob in enumerate(obs):
            if ob is not self:
                obs[i] = _timed_observer(ob, acc, self)
        self.watch.install()

    def _capture(self) -> list:
        return self.acc + [t.time_s for t in self.tasks] + [float(t.calls) for t in self.tasks]

    def _compiling(self):
        self._cut_begin(time.perf_counter())

    def _cut_begin(self, now: float) -> None:
        """Set apart from ``now`` to the end of the step being computed."""
        if self._cut is not None:
            return
        snap = self._capture()
        if self._t_step is not None and now > self._t_step:
            snap[self.STEP] += now - self._t_step     # (the step so far stays in)
        self._cut = (snap, now, self.watch.kernels, self.steps)

    def _cut_end(self, now: float) -> None:
        snap, t, k0, steps = self._cut
        self._cut = None
        cur = self._capture()
        ex = self.excluded
        for i, (c, s) in enumerate(zip(cur, snap)):
            ex[i] += c - s
        if steps == 0:
            self.first_s += now - t
            self.first_kernels += self.watch.kernels - k0
        else:
            self.later.append({"step": self.net.step_count - 1, "kernels": self.watch.kernels - k0,
                               "seconds": now - t})

    # -------------------------------------------------------------- the end
    def end(self, loop, outcome):
        self.watch.remove()
        if self._cut is not None:           # (a step that raised)
            self._cut_end(time.perf_counter())
        try:
            self.report = self._report(outcome)
        finally:
            for undo in reversed(self._undo):
                undo()
            self._undo.clear()

    def _report(self, outcome) -> dict:
        net = self.net
        n = len(self.acc)
        tot = [c - e for c, e in zip(self._capture(), self.excluded)]
        acc = tot[:n]
        times = dict(zip(self.tasks, tot[n:n + len(self.tasks)]))
        calls = dict(zip(self.tasks, tot[n + len(self.tasks):]))
        proj_by_group: dict[str, float] = {}
        for link in net.links:
            proj_by_group[link.target.name] = proj_by_group.get(link.target.name, 0.0) + acc[self.PROJ + link.index]
        groups, receives = {}, 0.0
        leaf = 0.0
        for t in self.tasks:
            if isinstance(t, ScaleTask):
                continue                      # (its groups are counted, its loop is the scheduler's)
            leaf += times[t]
            if t.group is None:               # a remote group's receive task: waiting for it
                receives += times[t]
                continue
            s = max(times[t] - proj_by_group.get(t.name, 0.0), 0.0)
            c = int(round(calls[t]))
            groups[t.name] = {"calls": c, "total_s": s, "mean_us": 1e6 * s / c if c else 0.0}
        proj = sum(acc[self.PROJ:self.SHIFT])
        shift = sum(acc[self.SHIFT:self.LEARN])
        learn = sum(acc[self.LEARN:])
        measured = leaf + shift + learn       # inside the steps, on whichever thread
        # A parallel generation's tasks took longer, added up, than the generation on
        # the main thread: the difference ran at the same time on the workers (the
        # overlap line, negative); shorter, the difference is the hand-off (waking
        # the workers, waiting for one to be scheduled) and stays in the scheduler's.
        overlap_par = max(acc[self.PAR_TASKS] - acc[self.PAR_WALL], 0.0)
        # The prefetched sources ran in the prefetcher's hand-off or on its worker:
        # beyond the hand-off's time on the main thread they overlapped the step; short
        # of it, the main thread waited for the worker (or copied what it published).
        pf = sum(times[t] for t in self.prefetched) - acc[self.PF_WALL] if self.prefetched else 0.0
        scheduler = acc[self.STEP] - measured + overlap_par + pf
        waiting = receives + acc[self.WAIT] + max(-pf, 0.0)
        overlap = overlap_par + max(pf, 0.0)
        steady_s = max(outcome.run_s - self.first_s - sum(c["seconds"] for c in self.later), 0.0)
        named = (sum(g["total_s"] for g in groups.values()) + proj + shift + learn + acc[self.REC]
                 + scheduler + waiting - overlap)
        return {
            "steps": outcome.steps, "run_s": outcome.run_s,
            "first_step_s": self.first_s, "first_step_kernels": self.first_kernels,
            "waits_for_peers": self.waits_for_peers,
            "compiling": self.later, "compile_s": self.watch.seconds, "kernels": self.watch.kernels,
            "steady_steps": max(outcome.steps - 1 - len(self.later), 0), "steady_s": steady_s,
            "groups": groups, "links_s": proj + shift, "learning_s": learn, "recording_s": acc[self.REC],
            "scheduler_s": scheduler, "waiting_s": waiting, "overlap_s": overlap,
            "other_s": steady_s - named,
        }


def _timed(fn, acc, k):
    """``fn`` whose time adds up in ``acc[k]``."""
    pc = time.perf_counter

    def timed(*args, **kw):
        t0 = pc()
        try:
            return fn(*args, **kw)
        finally:
            acc[k] += pc() - t0
    return timed


def _timed_link_class(base, acc, proj0: int, shift0: int):
    """A subclass of the link class ``base`` that times its projections (into
    ``acc[proj0 + index]``) and its delay shifts (``acc[shift0 + index]``)."""
    pc = time.perf_counter

    class Timed(base):
        __slots__ = ()

        def project(self):
            t0 = pc()
            r = base.project(self)
            acc[proj0 + self.index] += pc() - t0
            return r

        def scalar(self):
            t0 = pc()
            r = base.scalar(self)
            acc[proj0 + self.index] += pc() - t0
            return r

        def prototype_distance(self, active, out):
            t0 = pc()
            r = base.prototype_distance(self, active, out)
            acc[proj0 + self.index] += pc() - t0
            return r

        def max_product(self, active, out):
            t0 = pc()
            r = base.max_product(self, active, out)
            acc[proj0 + self.index] += pc() - t0
            return r

        def shift_history(self):
            t0 = pc()
            base.shift_history(self)
            acc[shift0 + self.index] += pc() - t0

    Timed.__name__ = Timed.__qualname__ = f"Timed{base.__name__}"
    return Timed


def _timed_observer(ob, acc, prof):
    """A proxy of observer ``ob`` whose hooks are timed into its line of the profile."""
    kind = getattr(ob, "profile_as", None)
    k_after = prof.REC if kind == "recording" else prof.OTHER
    k_before = prof.REC if kind == "recording" else prof.WAIT
    pc = time.perf_counter
    methods = {"observed": ob, "__repr__": lambda self: f"Timed({ob!r})"}
    for name, k in (("start", k_after), ("before_step", k_before), ("after_step", k_after)):
        if getattr(type(ob), name) is not getattr(Observer, name):
            def hook(self, loop, *args, _fn=getattr(ob, name), _k=k):
                t0 = pc()
                try:
                    return _fn(loop, *args)
                finally:
                    acc[_k] += pc() - t0
            methods[name] = hook
    methods["end"] = lambda self, loop, outcome: ob.end(loop, outcome)
    return type(f"Timed{type(ob).__name__}", (Observer,), methods)()
