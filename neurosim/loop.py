"""The run loop: the one way a network is stepped over a run, in ``neurosim run``,
``neurosim node``, ``neurosim launch`` and the Python API (:meth:`Network.run`).

It owns what every mode needs: the number of steps (or the sources' length), stop
requests (Ctrl-C / SIGTERM, an observer, :meth:`Network.request_stop`), the end of
data, the first steps' measurement and the threads pass it feeds, and the
outcome. Everything else sees the run through :class:`Observer` — the recorder,
the progress bar, a distributed node's progress reports, backpressure and
control server, a live viewer — called at the step barrier, where no group is
running.
"""
from __future__ import annotations

import signal
import sys
import time
from dataclasses import dataclass, field

from .compiles import CompileWatch, compiling_task
from .errors import BuildError, NeurosimError
from .group import EndOfData
from .plan import with_threads


class Observer:
    """Sees a run go by. ``before_step`` may call ``loop.request_stop(reason)``
    (a control server) or wait (backpressure); ``after_step`` sees the outputs of
    step ``step`` (the network's ``step_count`` is ``step + 1``). An observer
    that falls behind must drop what it cannot keep up with: the loop waits for
    no one but the observers it is given."""

    def start(self, loop: "RunLoop") -> None:
        pass

    def before_step(self, loop: "RunLoop", step: int) -> None:
        pass

    def after_step(self, loop: "RunLoop", step: int) -> None:
        pass

    def end(self, loop: "RunLoop", outcome: "Outcome") -> None:
        pass


@dataclass
class Outcome:
    """How a run ended. ``stopped``: completed, end of data, signal, stopped by
    request, or error (``error`` then holds it)."""

    steps: int
    start_step: int
    end_step: int
    stopped: str
    error: NeurosimError | None = None
    run_s: float = 0.0
    steady_steps_per_s: float | None = None
    parallel: list[str] = field(default_factory=list)
    #: seconds from the run's start to the end of its first step (observers'
    #: start included): the numba kernels load or compile there
    first_s: float | None = None
    #: numba compilations during the run (a kernel's callees too), and their seconds
    compiled: int = 0
    compile_s: float = 0.0

    @property
    def steps_per_s(self) -> float | None:
        return round(self.steps / self.run_s, 2) if self.run_s > 0 else None


class Progress(Observer):
    """A tqdm progress bar (on stderr). Its rate and remaining time leave out the
    first step and any step that compiled a kernel: a first step of 20 s would
    otherwise show a rate of 0.05 step/s and an hour to go, and keep the rate low
    for many updates after (tqdm smooths it)."""

    def __init__(self, desc: str | None = None):
        self.desc = desc
        self.bar = None
        self._set_apart = True        # the next step is not counted in the rate
        self._watch = None

    def start(self, loop):
        from tqdm import tqdm
        self.bar = tqdm(total=loop.steps, unit="step", dynamic_ncols=True, mininterval=0.5, leave=False,
                        desc=self.desc)
        self._watch = CompileWatch(on_start=self._compiling)
        self._watch.install()

    def _compiling(self):
        self._set_apart = True

    def after_step(self, loop, step):
        if self._set_apart:
            self._set_apart = False
            self._skip()
        else:
            self.bar.update(1)

    def _skip(self) -> None:
        """Count a step without it entering the rate: tqdm's rate is the smoothed
        ratio of the steps to the time between two displays, so the display is
        moved to now; ``initial`` makes its fallback (steps since ``initial`` over
        the time elapsed, before its first measure) say "?" rather than a rate with
        the compilation in it."""
        b = self.bar
        b.n += 1
        b.initial = b.n
        b.last_print_n = b.n
        b.last_print_t = b._time()
        b.refresh()

    def end(self, loop, outcome):
        if self._watch is not None:
            self._watch.remove()
        if self.bar is not None:
            self.bar.close()


class Recording(Observer):
    """Streams the network's record items (or ``items``) to a run directory."""

    profile_as = "recording"

    def __init__(self, out_dir, items, chunk: int = 1024):
        self.out_dir, self.items, self.chunk = out_dir, items, chunk
        self.recorder = None
        self.recorded: dict = {}

    def start(self, loop):
        from .record import Recorder
        try:
            self.recorder = Recorder(self.out_dir, self.items, chunk=self.chunk)
        except OSError as e:   # e.g. --out names an existing file, or a read-only folder
            raise BuildError(f"{self.out_dir}: cannot write the recordings there ({e.strerror or e})") from None

    def after_step(self, loop, step):
        self.recorder.record(step)

    def end(self, loop, outcome):
        if self.recorder is not None:
            self.recorded = self.recorder.close()


class _Call(Observer):
    """``on_step(network)`` after every step (the Python API's callback)."""

    def __init__(self, fn):
        self.fn = fn

    def after_step(self, loop, step):
        self.fn(loop.net)


class RunLoop:
    """Steps ``net`` for ``steps`` outer steps (``None``: until its sources end)."""

    #: Steps run before measuring (the first ones compile numba kernels), and the
    #: steps measured before the threads pass decides which generations run in
    #: parallel. Counted from the run's own first step, also after a resume.
    WARMUP, MEASURE = 2, 3

    def __init__(self, net, steps: int | None, observers=(), handle_signals: bool = False):
        self.net = net
        if steps is None:
            steps = net.default_steps()
            if steps is None:
                raise BuildError("the network has no finite source: give --steps N")
        if steps < 0:
            raise BuildError(f"--steps {steps}: expected a number of steps ≥ 0")
        self.steps = int(steps)
        self.observers = list(observers)
        # True: SIGINT/SIGTERM stop the run after the current step; a callable is
        # called instead (a distributed node agrees with its peers on the step)
        self.handle_signals = handle_signals
        self.stop_reason: str | None = None
        self._stop_at: tuple[int, str] | None = None
        self._clear_at: set[int] = set()

    def request_stop(self, reason: str = "stopped by request") -> None:
        """Stop after the step being computed (the first request's reason is kept)."""
        if self.stop_reason is None:
            self.stop_reason = reason

    def stop_before(self, step: int, reason: str) -> None:
        """Stop before step ``step`` (a planned stop: nothing is prefetched past it;
        a later plan replaces it)."""
        self._stop_at = (step, reason)
        self.clear_before(step)

    def clear_before(self, step: int) -> None:
        """Nothing may be in flight at the barrier before step ``step`` (a planned
        save there: the prefetched sources do not run ahead into it)."""
        self._clear_at.add(step)

    def _on_signal(self, signum, frame):
        if callable(self.handle_signals):
            self.handle_signals(signum)
        else:
            self.net.request_stop("signal")

    def run(self) -> Outcome:
        net = self.net
        pf = net.prefetcher
        old = {}
        if self.handle_signals:
            for sig in (signal.SIGINT, signal.SIGTERM):
                old[sig] = signal.signal(sig, self._on_signal)
        start = net.step_count
        done, stopped, error = 0, "completed", None
        # numba's compilations during the run: a group's calls that compile a kernel
        # are set apart from its timings (net.timings()), as its first step is
        self._compiling: dict = {}
        compiles = CompileWatch(on_start=self._compiles)
        compiles.install()
        t0 = time.perf_counter()
        t1 = c1 = None
        started = []
        try:
            for ob in self.observers:
                ob.start(self)
                started.append(ob)
            # (an observer's hook that does nothing is not called at every step)
            before = _hooked(self.observers, "before_step")
            after = _hooked(self.observers, "after_step")
            for i in range(self.steps):
                if net.stop_requested:
                    self.request_stop(net.stop_requested)
                for ob in before:
                    ob.before_step(self, net.step_count)
                if self._stop_at is not None and net.step_count >= self._stop_at[0]:
                    self.request_stop(self._stop_at[1])
                # a step whose sources are already computing is finished, not dropped
                if self.stop_reason is not None and (pf is None or pf.inflight is None):
                    stopped = self.stop_reason
                    break
                self._measure(net)
                try:
                    net.step(_ahead=pf is not None and i + 1 < self.steps and self.stop_reason is None
                             and not net.stop_requested and net.step_count + 1 not in self._clear_at)
                except EndOfData:
                    stopped = "end of data"
                    break
                done += 1
                if done == 1:
                    t1 = time.perf_counter()   # after the first step (compilation, peers' first message)
                    c1 = compiles.seconds
                    if net.steps_taken == 1:
                        net.mark_first_step()
                if self._compiling:
                    self._set_apart(net)
                self._calibrate(net)
                for ob in after:
                    ob.after_step(self, net.step_count - 1)
        except NeurosimError as e:
            stopped, error = "error", e
        finally:
            if pf is not None:
                pf.settle()
            for sig, h in old.items():
                signal.signal(sig, h)
            compiles.remove()
            if self._compiling:
                self._set_apart(net)
        t_end = time.perf_counter()
        # the steady rate: after the first step, without the later compilations
        t_steady = t_end - t1 - (compiles.seconds - c1) if t1 is not None else 0.0
        steady = round((done - 1) / t_steady, 2) if done > 1 and t_steady > 0 else None
        outcome = Outcome(done, start, net.step_count, stopped, error, round(t_end - t0, 4), steady,
                          net.plan.parallel_generations(), round(t1 - t0, 4) if t1 is not None else None,
                          compiles.kernels, round(compiles.seconds, 4))
        end_error = None
        for ob in started:
            try:
                ob.end(self, outcome)
            except NeurosimError as e:   # (an observer that cannot finish, e.g. a full disk)
                end_error = end_error or e
        if end_error is not None and outcome.error is None:
            outcome.error, outcome.stopped = end_error, "error"
        return outcome

    def _compiles(self) -> None:
        # (on the compiling thread) a compilation starts: if it is in a group's step
        # after the network's first step (which is set apart whole), that call
        # of the group — the compilation, numba writing its cache, the work — will
        # be set apart from its timings when it has ended
        if self.net.steps_taken >= 1:
            task = compiling_task(sys._getframe(1))
            if task is not None and task not in self._compiling:
                self._compiling[task] = (task.time_s, task.calls)

    def _set_apart(self, net) -> None:
        for task, (s0, c0) in list(self._compiling.items()):
            if task.calls > c0:                 # (its call has ended)
                net.set_apart(task.name, task.time_s - s0, task.calls - c0)
                del self._compiling[task]

    # The threads pass is applied once per network, on the steps it has run since
    # it was built (not its step number: a resumed run measures its own steps).
    def _measure(self, net) -> None:
        if net.steps_taken == self.WARMUP and net.scheduler.threads > 1 and not net.plan_fixed:
            net.calibration = {t.name: (t.time_s, t.calls) for t in net.plan.tasks()}

    def _calibrate(self, net) -> None:
        if net.calibration is not None and net.steps_taken == self.WARMUP + self.MEASURE:
            if not net.plan_fixed:
                net.use_plan(with_threads(net.plan, net.scheduler.threads, _measured(net, net.calibration),
                                          net.scheduler.min_parallel_us))
            net.calibration = None


def _measured(net, snapshot) -> dict[str, float]:
    """Mean µs per call of each task since ``snapshot`` (the measured steps)."""
    out = {}
    for t in net.plan.tasks():
        s0, c0 = snapshot.get(t.name, (0.0, 0))
        if t.calls > c0:
            out[t.name] = 1e6 * (t.time_s - s0) / (t.calls - c0)
    return out


def _hooked(observers, name: str) -> list:
    """The observers whose hook ``name`` is their own (not :class:`Observer`'s no-op)."""
    base = getattr(Observer, name)
    return [ob for ob in observers if getattr(type(ob), name, base) is not base]
