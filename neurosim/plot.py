"""``neurosim plot RUN_DIR``: recorded activities as heatmaps over steps, and the
per-group timings as bars, in one PNG."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .record import load_recording, read_manifest


def plot_run(run_dir: str | Path, out: str | Path | None = None, max_steps: int = 2000) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    run_dir = Path(run_dir)
    manifest = read_manifest(run_dir)
    keys = list(manifest.get("recordings", {}))
    timings = manifest.get("timings_us", {})
    rows = len(keys) + (1 if timings else 0)
    fig, axes = plt.subplots(max(rows, 1), 1, figsize=(10, 2.2 * max(rows, 1)), squeeze=False)
    for ax, key in zip(axes[:, 0], keys):
        a = load_recording(run_dir, key, mmap=True)
        n = a.shape[0]
        stride = max(1, n // max_steps)  # long runs: show every k-th step
        data = np.asarray(a[::stride]).reshape(len(range(0, n, stride)), -1).astype(float)
        if data.shape[1] == 1:
            ax.plot(np.arange(0, n, stride), data[:, 0], lw=0.8)
            ax.set_xlim(0, max(n - 1, 1))
        else:
            im = ax.imshow(data.T, aspect="auto", interpolation="nearest", origin="lower",
                           extent=(0, n, 0, data.shape[1]), cmap="viridis")
            fig.colorbar(im, ax=ax, pad=0.01)
            ax.set_ylabel("neuron")
        ax.set_title(f"{key}  {list(a.shape)}", fontsize=9, loc="left")
        ax.set_xlabel("step")
    if timings:
        ax = axes[-1, 0]
        names = list(timings)
        vals = [timings[k]["mean_us"] for k in names]
        ax.barh(names, vals, color="#80b1d3")
        ax.set_xlabel("mean µs per step")
        ax.set_title("per-group time", fontsize=9, loc="left")
    fig.suptitle(f"{manifest.get('network')} — {manifest.get('steps')} steps, seed {manifest.get('seed')}")
    fig.tight_layout()
    out = Path(out) if out else run_dir / "activity.png"
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
