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
from .errors import NeurosimError
from .network import Network, build
from .record import Recorder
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
        keep_network: bool = False, chunk: int = 1024, prefetch: bool = False) -> RunResult:
    t_start = time.perf_counter()
    net = build(spec, seed=seed, threads=threads, check_finite=check_finite, prefetch=prefetch)
    try:
        if load_state is not None:
            checkpoint.load(net, load_state)
        start_step = net.step_count
        recorder = None
        if out_dir is not None and net.record_items:
            recorder = Recorder(out_dir, net.record_items, chunk=chunk)
        t_build = time.perf_counter() - t_start
        t0 = time.perf_counter()
        error: NeurosimError | None = None
        try:
            done = net.run(steps, recorder=recorder, progress=progress, handle_signals=handle_signals)
        except NeurosimError as e:
            error = e
            done = net.step_count - start_step
        elapsed = time.perf_counter() - t0
        recorded = recorder.close() if recorder is not None else {}
        manifest = {
            "network": spec.name, "source": spec.source, "files": list(spec.files),
            "network_hash": spec.hash, "params": spec.params, "seed": seed, "threads": threads,
            "prefetched": [t.group.name for t in net.prefetcher.stage] if net.prefetcher is not None else [],
            "start_step": start_step, "steps": done, "end_step": net.step_count,
            "stopped": ("error" if error else "signal" if net.stopped_by_signal else "completed"),
            "error": str(error) if error else None,
            "build_s": round(t_build, 4), "run_s": round(elapsed, 4),
            "steps_per_s": round(done / elapsed, 2) if elapsed > 0 else None,
            "timings_us": net.timings(), "recordings": recorded, "versions": versions(),
            "command": sys.argv, "load_state": str(load_state) if load_state else None,
            "save_state": str(save_state) if save_state else None,
            "spec": spec.to_data(),
        }
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / "manifest.json").write_text(json.dumps(manifest, indent=1, default=str))
        # A failed step may have left groups half-updated: keep the saved state intact.
        if save_state is not None and error is None:
            checkpoint.save(net, save_state)
        if error is not None:
            raise error
        return RunResult(done, out_dir, manifest, net if keep_network else None)
    finally:
        if not keep_network:
            net.close()


