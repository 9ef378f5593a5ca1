"""One headless run of a network, as ``neurosim run`` does it: build, optionally
load a checkpoint, step with recording and a progress bar, write the manifest
(network hash, resolved params, seed, versions, per-group timings), save state."""
from __future__ import annotations

import json
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from . import __version__, checkpoint
from .errors import BuildError
from .loop import Progress, Recording, RunLoop
from .network import Network, build
from .spec import NetworkSpec


def versions() -> dict:
    import numba
    import numpy
    out = {"neurosim": __version__, "python": platform.python_version(), "numpy": numpy.__version__,
           "numba": numba.__version__}
    try:
        import zenoh  # noqa: F401
        from importlib.metadata import version
        out["eclipse-zenoh"] = version("eclipse-zenoh")
    except Exception:
        pass
    return out


@dataclass
class RunResult:
    steps: int
    out_dir: Path | None
    manifest: dict = field(default_factory=dict)
    network: Network | None = None


def run(spec: NetworkSpec, *, steps: int | None, seed: int = 0, out_dir: Path | None = None,
        threads: int = 1, load_state: Path | None = None, save_state: Path | None = None,
        check_finite: bool = True, progress: bool = False, handle_signals: bool = False,
        keep_network: bool = False, chunk: int = 1024, prefetch: bool = False, observers=()) -> RunResult:
    """Build ``spec``, optionally load a checkpoint, run it through the run loop
    with a recorder (when ``out_dir``) and ``observers``, write the manifest and
    save the state (unless the run failed: a failed step may have left groups
    half-updated, so the saved state is kept intact)."""
    if out_dir is not None and out_dir.exists() and not out_dir.is_dir():
        raise BuildError(f"--out {out_dir}: this is a file; the run needs a folder for its recordings "
                         f"and manifest")
    if out_dir is not None:   # a folder to be made under a file: mkdir would fail after the run
        blocking = next((p for p in out_dir.parents if p.exists() and not p.is_dir()), None)
        if blocking is not None:
            raise BuildError(f"--out {out_dir}: {blocking} is a file, so the run folder cannot be made "
                             f"under it")
    t_start = time.perf_counter()
    net = build(spec, seed=seed, threads=threads, check_finite=check_finite, prefetch=prefetch)
    try:
        if load_state is not None:
            checkpoint.load(net, load_state)
        obs = list(observers)
        recording = None
        items = net.record_items()
        if out_dir is not None and items:
            recording = Recording(out_dir, items, chunk=chunk)
            obs.append(recording)
        if progress:
            obs.append(Progress())
        t_build = time.perf_counter() - t_start
        outcome = RunLoop(net, steps, obs, handle_signals=handle_signals).run()
        manifest = {
            "network": spec.name, "source": spec.source, "files": list(spec.files),
            "network_hash": spec.hash, "params": spec.params, "seed": seed, "threads": threads,
            "plan": list(net.plan.passes), "parallel_generations": outcome.parallel,
            "prefetched": [t.group.name for t in net.prefetcher.stage] if net.prefetcher is not None else [],
            "start_step": outcome.start_step, "steps": outcome.steps, "end_step": outcome.end_step,
            # the sources' end is the end of a complete run
            "stopped": "completed" if outcome.stopped == "end of data" else outcome.stopped,
            "error": str(outcome.error) if outcome.error else None,
            "build_s": round(t_build, 4), "run_s": outcome.run_s, "steps_per_s": outcome.steps_per_s,
            "timings_us": net.timings(), "recordings": recording.recorded if recording else {},
            "versions": versions(), "command": sys.argv,
            "load_state": str(load_state) if load_state else None,
            "save_state": str(save_state) if save_state else None,
            "spec": spec.to_data(),
        }
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1, default=str))
        if save_state is not None and outcome.error is None:
            checkpoint.save(net, save_state)
        if outcome.error is not None:
            raise outcome.error
        return RunResult(outcome.steps, out_dir, manifest, net if keep_network else None)
    finally:
        if not keep_network:
            net.close()
