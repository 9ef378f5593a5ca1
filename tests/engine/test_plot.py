"""``neurosim plot RUN_DIR``: small outputs as lines named by component, large
ones as heatmaps cropped to the neurons ever active, steps on the x axis,
``--outputs`` and ``--log``; an unknown output name exits 2 in one line."""
from __future__ import annotations

import json
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.colors import LogNorm

from neurosim.cli import main
from neurosim.plot import plot_figure

matplotlib.use("Agg")
ROOT = Path(__file__).resolve().parents[2]


def _run_dir(tmp_path, recordings: dict, start: int = 0, every: dict | None = None) -> Path:
    """A run directory as `neurosim run --out` writes it: a manifest and one
    .npy per recording (and KEY.steps.npy for those recorded every k steps)."""
    d = tmp_path / "run"
    d.mkdir()
    every = every or {}
    rec = {}
    for key, a in recordings.items():
        np.save(d / f"{key}.npy", a)
        rec[key] = {"file": f"{key}.npy", "shape": list(a.shape), "dtype": str(a.dtype), "every": every.get(key, 1)}
        if every.get(key, 1) > 1:
            np.save(d / f"{key}.steps.npy", start + every[key] * np.arange(len(a), dtype=np.int64))
    manifest = {"network": "synthetic", "steps": 40, "seed": 0, "start_step": start, "recordings": rec,
                "timings_us": {"robot": {"mean_us": 12.0}, "views": {"mean_us": 175000.0}}}
    (d / "manifest.json").write_text(json.dumps(manifest))
    return d


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp_path = tmp_path_factory.mktemp("plot")
    steps = 40
    pose = np.stack([np.full(steps, 2.5), np.linspace(0.6, 3.5, steps), np.full(steps, np.pi / 2)], 1)
    views = np.zeros((steps, 200), np.float32)
    for t in range(steps):
        views[t, : 1 + t // 4] = 0.5 + 0.5 * np.random.default_rng(t).random(1 + t // 4)   # 10 used of 200
    winner = (np.arange(steps) // 4).astype(np.int64)[:, None]
    return _run_dir(tmp_path, {"robot.pose": pose, "views.out": views, "views.winner": winner}, start=100)


@pytest.fixture(scope="module")
def axes(run):
    """The axes of the default figure of ``run`` (drawn once for the module)."""
    return _axes_of(plot_figure(run))


def _axes_of(fig) -> dict:
    """{recording key: its axes} from the axes titles ("KEY  [shape]…")."""
    return {ax.get_title(loc="left").split("  ")[0]: ax for ax in fig.axes if ax.get_title(loc="left")}


def test_a_three_vector_is_drawn_as_named_lines_over_steps(axes):
    ax = axes["robot.pose"]
    assert not ax.images
    lines = ax.get_lines()
    assert [l.get_label() for l in lines] == ["x [m]", "y [m]", "θ [rad]"]
    np.testing.assert_array_equal(lines[1].get_xdata(), 100 + np.arange(40))   # steps, from the run's start
    np.testing.assert_allclose(lines[1].get_ydata(), np.linspace(0.6, 3.5, 40))
    assert ax.get_xlabel() == "step"


def test_a_large_output_is_a_heatmap_of_the_neurons_ever_active(axes):
    ax = axes["views.out"]
    (im,) = ax.images
    assert im.get_array().shape == (10, 40)   # 10 neurons used of 200, one column per step
    assert im.get_extent() == [99.5, 139.5, -0.5, 9.5]
    assert "0–9 of 200 shown" in ax.get_title(loc="left")


def test_weights_are_cropped_to_the_rows_in_use(tmp_path):
    w = np.zeros((12, 32, 8), np.float32)
    for t in range(12):
        w[t, : 1 + t // 4] = 0.25   # rows 0–2 (one per recruited target neuron) of 32
    ax = _axes_of(plot_figure(_run_dir(tmp_path, {"memory.w": w})))["memory.w"]
    assert ax.images[0].get_array().shape == (3 * 8, 12)   # whole rows: 8 values each
    assert "rows 0–2 of 32 shown" in ax.get_title(loc="left") and ax.get_ylabel() == "row (8 values each)"


def test_an_index_is_a_step_function_with_integer_ticks(axes):
    ax = axes["views.winner"]
    assert not ax.get_lines() and len(ax.patches) == 1   # ax.stairs: one StepPatch
    assert all(float(t).is_integer() for t in ax.get_yticks())


def test_outputs_selects_and_orders_and_log_scales(run, axes):
    fig = plot_figure(run, outputs=["views", "robot.pose"], log=True)
    titled = [ax.get_title(loc="left").split("  ")[0] for ax in fig.axes if ax.get_title(loc="left")]
    assert titled == ["views.out", "robot.pose"]   # `views` is views.out; no timings when outputs are chosen
    chosen = _axes_of(fig)
    assert isinstance(chosen["views.out"].images[0].norm, LogNorm)
    assert chosen["robot.pose"].get_yscale() == "log"
    assert axes["robot.pose"].get_yscale() == "linear"   # the default figure is linear


def test_recorded_every_k_steps_uses_the_recorded_step_numbers(tmp_path):
    d = _run_dir(tmp_path, {"trace.out": np.arange(8, dtype=np.float32)[:, None]}, every={"trace.out": 5})
    ax = _axes_of(plot_figure(d))["trace.out"]
    np.testing.assert_array_equal(ax.get_lines()[0].get_xdata(), 5 * np.arange(8))


def test_timings_in_ms_when_large(axes):
    fig = axes["robot.pose"].figure
    assert fig.axes[-2].get_xlabel() == "mean ms per step"   # the last axes is the empty side column


def test_cli_plot_unknown_output_exits_2_in_one_line(run, capsys):
    assert main(["plot", str(run), "--outputs", "robot.pose,view"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "--outputs view: no recording 'view'" in err and "did you mean 'views'?" in err
    assert not (run / "activity.png").exists()


def test_cli_plot_of_a_real_run(tmp_path, capsys):
    out = tmp_path / "demo"
    assert main(["run", str(ROOT / "networks" / "demo.yaml"), "--steps", "30", "--out", str(out),
                 "--no-progress"]) == 0
    fig = plot_figure(out)
    axes = _axes_of(fig)
    protos = axes["protos.out"]
    used = int(np.any(np.load(out / "protos.out.npy") != 0, axis=0).nonzero()[0].max()) + 1
    assert protos.images[0].get_array().shape == (used, 30) and used < 64
    assert axes["points.label"].get_lines() == [] and len(axes["points.label"].patches) == 1
    assert main(["plot", str(out), "--outputs", "protos,trace", "--log", "-o", str(tmp_path / "p.png")]) == 0
    assert (tmp_path / "p.png").read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize("name, message", [("plot.txt", "expected a .png, .svg, .pdf, .jpg, .jpeg file name"),
                                           ("nowhere/plot.png", "does not exist")])
def test_cli_plot_bad_output_file_exits_2_in_one_line(run, tmp_path, capsys, name, message):
    assert main(["plot", str(run), "-o", str(tmp_path / name)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and message in err and "Traceback" not in err
