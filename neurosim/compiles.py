"""Numba's compilations as a run sees them: when they happen, how long they
take, and which group's step caused one (so that compile time is set apart from
the rate, the timings and the profile)."""
from __future__ import annotations

import sys
import threading
import time

from .plan import GroupTask


class CompileWatch:
    """Numba's compilations while it is installed.

    It listens to numba's event API (``numba.core.event``): ``Dispatcher.compile``
    broadcasts a ``numba:compile`` event around each compilation of a signature,
    and none when it loads the signature from the cache (numba/core/dispatcher.py),
    so a cold cache is told from a warm one exactly, whichever kernels a network's
    groups call (the engine's, a group's own, a lab's) and at whichever step they
    first call them. Timing the first step could not tell them apart (loading
    the cached kernels takes ~0.5 s too), and the dispatchers' ``stats.cache_misses``
    would need the list of the dispatchers a network calls, which no one keeps.

    ``kernels``: compilations seen (a kernel's callees compiled with it count too);
    ``seconds``: the time they took (the outermost ones). ``on_start()`` is called
    when an outermost compilation starts and ``on_end(seconds, frame)`` when it
    ends, on the compiling thread; neither may raise into numba (errors are dropped)."""

    def __init__(self, on_start=None, on_end=None):
        self.on_start, self.on_end = on_start, on_end
        self.kernels = 0
        self.seconds = 0.0
        self._local = threading.local()    # per thread: nesting depth, start time
        self._listener = None

    def install(self) -> "CompileWatch":
        if self._listener is None:
            from numba.core import event

            watch = self

            class _Listener(event.Listener):
                def on_start(self, ev):
                    watch._started()

                def on_end(self, ev):
                    watch._ended()

            self._listener = _Listener()
            event.register("numba:compile", self._listener)
        return self

    def remove(self) -> None:
        if self._listener is not None:
            from numba.core import event
            try:
                event.unregister("numba:compile", self._listener)
            except ValueError:
                pass
            self._listener = None

    def __enter__(self):
        return self.install()

    def __exit__(self, *exc):
        self.remove()

    def _started(self) -> None:
        loc = self._local
        depth = getattr(loc, "depth", 0)
        loc.depth = depth + 1
        if depth == 0:
            loc.t0 = time.perf_counter()
            if self.on_start is not None:
                try:
                    self.on_start()
                except Exception:   # (a listener's error would fail the compilation)
                    pass
        self.kernels += 1

    def _ended(self) -> None:
        loc = self._local
        loc.depth = getattr(loc, "depth", 1) - 1
        if loc.depth == 0:
            dt = time.perf_counter() - loc.t0
            self.seconds += dt
            if self.on_end is not None:
                try:
                    self.on_end(dt, sys._getframe(1))
                except Exception:
                    pass


_RUN_CODE = GroupTask.run.__code__
_CHECK_CODE = GroupTask.check.__code__


def compiling_task(frame):
    """The group task whose group's ``step()`` is on the stack of ``frame`` (a
    compilation's), or None: outside a task, or in its NaN check (which its time
    does not include)."""
    prev = None
    while frame is not None:
        if frame.f_code is _RUN_CODE:
            if prev is not None and prev.f_code is _CHECK_CODE:
                return None
            task = frame.f_locals.get("self")
            return task if isinstance(task, GroupTask) else None
        prev, frame = frame, frame.f_back
    return None
