"""``neurosim warmup``: compile the numba kernels of networks before their first run.

Every kernel is compiled with ``cache=True``: the first process that calls it
compiles it (seconds each, about two minutes for all the reference networks on a
2-core machine) and writes it to numba's cache, which later processes load from
(milliseconds). Warming builds each network and steps it, without recording or
progress bar, so that its groups call their kernels with the very argument
types of a run (numba compiles a kernel per signature: calling it with other
types would not fill the cache a run reads).

How many steps: most kernels are first called at step 0 or 1 (a prototype layer
measures distances once it holds one), a few later, when the data first brings
their case (MCN's grid cells, at step 38 of the Nordland summer sequence). So a
network runs :data:`MIN_STEPS` steps, and when they compiled something (a cold
cache) goes on to :data:`MAX_STEPS` within :data:`BUDGET_S` seconds of stepping;
with a warm cache it stops after :data:`MIN_STEPS`, so a second warmup is quick.
``--steps N`` runs exactly N.

A network that cannot be built here (its data is absent, its group types come
from a package that is not installed) is skipped when warming the default list,
and is an error when named.
"""
from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

from .errors import NeurosimError, SpecError

#: Steps run per network; on to MAX_STEPS (within BUDGET_S s) when they compiled.
MIN_STEPS, MAX_STEPS, BUDGET_S = 3, 50, 5.0

PROJECT_ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Warmed:
    """One network warmed: numba's compilations (a kernel's callees too) and the
    seconds it took, build included; ``skipped``: why it could not be built."""

    path: Path
    kernels: int = 0
    seconds: float = 0.0
    steps: int = 0
    skipped: str | None = None


def default_networks(first: str | None = None) -> list[Path]:
    """Every network file of ``networks/`` and ``examples/`` (the working
    directory's, else the project's), ``first`` (a file name) at the head."""
    out: list[Path] = []
    for folder, pattern in (("networks", "*.yaml"), ("examples", "**/*.yaml")):
        base = next((b / folder for b in (Path.cwd(), PROJECT_ROOT) if (b / folder).is_dir()), None)
        if base is not None:
            out += sorted(base.glob(pattern))
    if first is not None:
        out.sort(key=lambda p: p.name != first)   # (stable: the rest keep their order)
    return out


def warm(path: Path, steps: int | None = None, seed: int = 0) -> Warmed:
    """Build ``path`` and step it (``steps``, or as the module says; fewer if its
    data ends), counting numba's compilations."""
    from .group import EndOfData
    from .compiles import CompileWatch
    from .network import build
    from .spec import load_spec
    t0 = time.perf_counter()
    with CompileWatch() as watch:
        net = build(load_spec(path), seed=seed)
        try:
            limit, n, t_more = steps or MIN_STEPS, 0, None
            while n < limit:
                try:
                    net.step()
                except EndOfData:
                    break
                n += 1
                if steps is None and n == MIN_STEPS and watch.kernels and t_more is None:
                    limit, t_more = MAX_STEPS, time.perf_counter()   # a cold network: on to its later kernels
                if t_more is not None and time.perf_counter() - t_more > BUDGET_S:
                    break
        finally:
            net.close()
    return Warmed(path, watch.kernels, time.perf_counter() - t0, steps=n)


def warmup(paths: list[Path] | None = None, steps: int | None = None, say=print,
           first: str | None = None) -> list[Warmed]:
    """Warm ``paths`` (default: :func:`default_networks`, ``first`` at their head,
    skipping those that cannot be built here); ``say(text, end=...)`` reports each
    as it goes. A named file that is missing or invalid raises before anything is
    compiled."""
    if steps is not None and steps < 1:
        raise SpecError(f"--steps {steps}: expected a number of steps ≥ 1")
    named = paths is not None and len(paths) > 0
    if named:
        from .spec import load_spec
        for p in paths:       # (every file checked before minutes of compiling)
            load_spec(p)
    else:
        paths = default_networks(first=first)
    done = []
    for p in paths:
        say(f"{_shown(p)} … ", end="")
        try:
            w = warm(p, steps)
        except NeurosimError as e:
            if named:
                say("")
                raise
            w = Warmed(p, skipped=str(e))
            say(f"skipped: {e}")
        else:
            say(f"{_kernels(w.kernels)} compiled in {w.seconds:.1f} s ({w.steps} steps)" if w.kernels
                else f"nothing to compile ({w.seconds:.1f} s)")
        done.append(w)
    return done


def summary(done: list[Warmed]) -> str:
    warmed = [w for w in done if w.skipped is None]
    skipped = len(done) - len(warmed)
    kernels = sum(w.kernels for w in warmed)
    seconds = sum(w.seconds for w in warmed)
    nets = f"{len(warmed)} network{'s' * (len(warmed) != 1)}" + (f" ({skipped} skipped)" if skipped else "")
    did = (f"{_kernels(kernels)} compiled for {nets} in {seconds:.1f} s" if kernels else
           f"nothing to compile for {nets} ({seconds:.1f} s): their kernels were in the cache")
    return f"warmup: {did}; numba's cache is {cache_place()}"


def cache_place() -> str:
    """Where numba writes its cache: ``NUMBA_CACHE_DIR``, else next to the sources."""
    from numba.core.config import CACHE_DIR
    return f"in {CACHE_DIR} (NUMBA_CACHE_DIR)" if CACHE_DIR else "next to the sources (__pycache__ folders)"


def _kernels(n: int) -> str:
    return f"{n} kernel" + ("" if n == 1 else "s")


def _shown(p: Path) -> str:
    try:
        return str(Path(p).resolve().relative_to(Path.cwd()))
    except ValueError:
        return str(p)
