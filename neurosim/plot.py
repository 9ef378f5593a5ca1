"""``neurosim plot RUN_DIR``: the recordings of a run over its steps — a small
output (≤ 8 values: a pose, a winner, a flag) as one line per component, a
larger one as a heatmap of the neurons that were ever active — and the per-group
timings as bars, in one PNG."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import SpecError, did_you_mean
from .record import load_recording, read_manifest

LINES_UP_TO = 8   # outputs with at most this many values are drawn as lines

# Names of the components of the outputs that carry a few physical values,
# by output name and size (the Output declarations document them in prose).
COMPONENTS = {
    ("pose", 3): ("x [m]", "y [m]", "θ [rad]"),
    ("odometry", 2): ("v [m/s]", "ω [rad/s]"),
    ("delta", 2): ("Δs [m]", "Δθ [rad]"),
    ("point", 2): ("x [px]", "y [px]"),
}


FORMATS = (".png", ".svg", ".pdf", ".jpg", ".jpeg")


def check_output(out: Path) -> None:
    """A picture file that can be written: a known format, in a folder that exists."""
    if out.suffix.lower() not in FORMATS:
        raise SpecError(f"-o {out}: expected a {', '.join(FORMATS)} file name")
    if not out.parent.is_dir():
        raise SpecError(f"-o {out}: folder {out.parent} does not exist")


def select_outputs(keys: list[str], wanted: list[str] | None, run_dir) -> list[str]:
    """The recordings to draw: all, or those named (``G.OUT``, ``G`` for
    ``G.out``, ``LINK.w``, …), in the order given. An unknown name is a
    :class:`SpecError` naming the recordings there are."""
    if not wanted:
        return keys
    out = []
    for name in wanted:
        key = name if name in keys else f"{name}.out" if f"{name}.out" in keys else None
        if key is None:
            near = did_you_mean(name, keys + [k.rsplit(".", 1)[0] for k in keys])
            raise SpecError(f"--outputs {name}: no recording '{name}' in {run_dir}{near} "
                            f"(recorded: {', '.join(keys) or 'none'})")
        out.append(key)
    return out


def component_names(key: str, width: int) -> list[str]:
    output = key.rsplit(".", 1)[-1]
    return list(COMPONENTS.get((output, width), [f"[{i}]" for i in range(width)]))


def used_rows(data: np.ndarray) -> tuple[int, int]:
    """[first, last + 1) of the neurons (columns of ``data``) that are non-zero
    at some step: a layer of capacity 200 that recruited 17 shows those 17."""
    active = np.flatnonzero(np.any(data != 0, axis=0))
    if active.size == 0:
        return 0, 0
    return int(active[0]), int(active[-1]) + 1


def _norm(data: np.ndarray, log: bool):
    from matplotlib.colors import LogNorm, SymLogNorm
    if not log:
        return None
    finite = data[np.isfinite(data)]
    nonzero = np.abs(finite[finite != 0])
    if nonzero.size == 0:
        return None
    if (finite < 0).any():
        return SymLogNorm(linthresh=float(nonzero.min()), vmin=float(finite.min()), vmax=float(finite.max()))
    return LogNorm(vmin=float(nonzero.min()), vmax=float(finite.max()))


def _steps_of(run_dir: Path, key: str, info: dict, start: int, n: int) -> np.ndarray:
    """The step number of each recorded row: recorded every ``every`` steps
    (``KEY.steps.npy`` lists them), else one row per step from the run's start."""
    if info.get("every", 1) > 1 and (run_dir / f"{key}.steps.npy").exists():
        return np.asarray(np.load(run_dir / f"{key}.steps.npy", allow_pickle=False))[:n]
    return start + np.arange(n)


def plot_run(run_dir: str | Path, out: str | Path | None = None, outputs: list[str] | None = None,
             log: bool = False, max_steps: int = 2000) -> Path:
    """Draw a run directory into ``out`` (default ``RUN_DIR/activity.png``) and
    return its path. ``outputs``: the recordings to draw (default all);
    ``log``: logarithmic colour scale (heatmaps) and y axis (lines)."""
    out = Path(out) if out else Path(run_dir) / "activity.png"
    check_output(out)   # before the drawing, which takes a while on a long run
    fig = plot_figure(run_dir, outputs, log, max_steps)
    import matplotlib.pyplot as plt
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def plot_figure(run_dir: str | Path, outputs: list[str] | None = None, log: bool = False,
                max_steps: int = 2000):
    """The matplotlib figure of :func:`plot_run` (one axes per recording, in
    order, then the timings)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.ticker import MaxNLocator

    run_dir = Path(run_dir)
    manifest = read_manifest(run_dir)
    recordings = manifest.get("recordings", {})
    keys = select_outputs(list(recordings), outputs, run_dir)
    timings = manifest.get("timings_us", {}) if not outputs else {}
    start = int(manifest.get("start_step") or 0)
    rows = max(len(keys) + (1 if timings else 0), 1)
    # A narrow right column holds each row's colour bar or legend, so that the
    # step axes of all rows line up.
    fig, grid = plt.subplots(rows, 2, figsize=(10, 2.4 * rows), squeeze=False,
                             gridspec_kw={"width_ratios": (30, 1)})
    for side in grid[:, 1]:
        side.axis("off")
    for (ax, side), key in zip(grid, keys):
        a = load_recording(run_dir, key, mmap=True)
        n = a.shape[0]
        stride = max(1, n // max_steps)  # long runs: show every k-th recorded step
        data = np.asarray(a[::stride]).reshape(len(range(0, n, stride)), -1)
        steps = _steps_of(run_dir, key, recordings[key], start, n)[::stride]
        discrete = data.dtype.kind in "biu"   # flags, indices, counts: steps, not slopes
        data = data.astype(float)
        title = f"{key}  {list(a.shape[1:]) or 'scalar'}" + (f", every {recordings[key]['every']} steps"
                                                             if recordings[key].get("every", 1) > 1 else "")
        half = (steps[1] - steps[0]) / 2 if len(steps) > 1 else 0.5
        if n == 0:
            ax.text(0.5, 0.5, "no step recorded", ha="center", va="center", transform=ax.transAxes)
        elif data.shape[1] <= LINES_UP_TO:
            names = component_names(key, data.shape[1])
            edges = np.append(steps - half, steps[-1] + half)
            for i in range(data.shape[1]):
                if discrete:   # a flag or an index holds over its step's cell
                    ax.stairs(data[:, i], edges, baseline=None, lw=1.0, label=names[i], color=f"C{i}")
                else:
                    ax.plot(steps, data[:, i], lw=1.0, label=names[i], color=f"C{i}")
            finite = data[np.isfinite(data)]
            if discrete:
                ax.yaxis.set_major_locator(MaxNLocator(integer=True))
                if finite.size and finite.min() == finite.max():   # else the locator falls back to ±0.05
                    ax.set_ylim(finite.min() - 1, finite.max() + 1)
            if data.shape[1] > 1 or names[0] != "[0]":
                side.legend(*ax.get_legend_handles_labels(), fontsize=7, loc="upper left", frameon=False,
                            borderaxespad=0)
            if log and a.dtype != bool:   # a flag has nothing to stretch
                ax.set_yscale("symlog" if (data <= 0).any() else "log")
        else:
            # Crop by neuron (the first axis of each recorded item): a layer's
            # neurons, or a weight matrix's rows (one per target neuron).
            neurons = a.shape[1] if a.ndim > 2 else data.shape[1]
            per = data.shape[1] // neurons
            lo, hi = used_rows(data.reshape(len(data), neurons, per).any(axis=2) if per > 1 else data)
            if hi == lo:
                ax.text(0.5, 0.5, f"all {data.shape[1]} values are 0 at every step", ha="center",
                        va="center", transform=ax.transAxes)
            else:
                shown = data[:, lo * per:hi * per]
                im = ax.imshow(shown.T, aspect="auto", interpolation="nearest", origin="lower",
                               extent=(steps[0] - half, steps[-1] + half, lo - 0.5, hi - 0.5),
                               cmap="viridis", norm=_norm(shown, log))
                side.axis("on")
                fig.colorbar(im, cax=side)
                # several values per row: each row's values are stacked inside its band
                ax.set_ylabel("neuron" if per == 1 else f"row ({per} values each)")
                ax.yaxis.set_major_locator(MaxNLocator(integer=True, min_n_ticks=1))
                if (lo, hi) != (0, neurons):
                    which = f"{lo}" if hi - lo == 1 else f"{lo}–{hi - 1}"
                    title += f" — {'rows ' if per > 1 else ''}{which} of {neurons} shown (the others stay 0)"
        ax.set_title(title, fontsize=9, loc="left")
        ax.set_xlabel("step")
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))   # steps: no tick between two
        if n:   # each recorded step is a cell from step − ½ to step + ½, in lines as in heatmaps
            ax.set_xlim(steps[0] - half, steps[-1] + half)
    if timings:
        ax = grid[-1, 0]
        names = list(timings)
        vals = np.array([timings[k]["mean_us"] for k in names], float)
        scale, unit = (1e3, "ms") if vals.max(initial=0) >= 1e4 else (1.0, "µs")
        ax.barh(names, vals / scale, color="#80b1d3")
        ax.set_xlabel(f"mean {unit} per step")
        ax.set_title("per-group time", fontsize=9, loc="left")
    fig.suptitle(f"{manifest.get('network')} — {manifest.get('steps')} steps, seed {manifest.get('seed')}")
    fig.tight_layout()
    return fig
