"""Every reference network (and example) resumes exactly: run N steps → save →
resume M steps gives, bit for bit, the recordings and the saved state of one
uninterrupted run of N + M steps (every output of every group is recorded).

This is the contract a checkpoint makes: state that grows (minicolumns, grid-cell
packets, recruited prototypes) is saved at its used size and restored at it, and
nothing a group needs to continue is left out of its declared state."""
from pathlib import Path

import numpy as np
import pytest

from neurosim import BuildError, checkpoint, session
from neurosim.data import data_root
from neurosim.network import build
from neurosim.record import load_recording
from neurosim.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted((ROOT / "networks").glob("*.yaml")) + [ROOT / "examples" / "tour.yaml"]
N, M = 4, 4


def every_output(path: Path):
    """The spec with every output of every group recorded (None: the data is absent)."""
    spec = load_spec(path)
    try:
        net = build(spec)
    except BuildError as e:
        if data_root(required=False) is None or "not found" in str(e):
            pytest.skip(f"{path.name} needs the shared data ({e})")
        raise
    with net:
        outputs = [f"{g}.{o}" for g, group in net.groups.items() for o in group.out]
    return load_spec(path, record=outputs)


def resumed_equals_uninterrupted(spec, tmp_path: Path, **options) -> None:
    full = session.run(spec, steps=N + M, out_dir=tmp_path / "full", save_state=tmp_path / "s_full", **options)
    session.run(spec, steps=N, out_dir=tmp_path / "a", save_state=tmp_path / "s_a", **options)
    session.run(spec, steps=M, out_dir=tmp_path / "b", load_state=tmp_path / "s_a",
                save_state=tmp_path / "s_b", **options)
    assert full.steps == N + M
    for key in full.manifest["recordings"]:
        whole = load_recording(tmp_path / "full", key)
        parts = np.concatenate([load_recording(tmp_path / "a", key), load_recording(tmp_path / "b", key)])
        assert whole.shape == parts.shape and np.array_equal(whole, parts, equal_nan=True), key
    ref, ref_meta = checkpoint.read(tmp_path / "s_full")
    got, got_meta = checkpoint.read(tmp_path / "s_b")
    assert sorted(ref) == sorted(got)
    for key in ref:
        assert ref[key].shape == got[key].shape and np.array_equal(ref[key], got[key], equal_nan=True), key
    assert ref_meta["rng"] == got_meta["rng"] and got_meta["step"] == N + M


# The quick selection (-m "not slow") resumes the networks that take under
# half a second (engine, world, vision templates, minicolumns, grid cells);
# the full suite resumes them all.
QUICK = {"demo", "demo_split", "tour", "world_views", "mcn", "mcn_gcn"}


@pytest.mark.parametrize("path", [p if p.stem in QUICK else pytest.param(p, marks=pytest.mark.slow) for p in FILES],
                         ids=[p.stem for p in FILES])
def test_resume_is_the_uninterrupted_run(path, tmp_path):
    resumed_equals_uninterrupted(every_output(path), tmp_path)


@pytest.mark.slow
def test_cli_resume_of_the_minicolumn_and_grid_cell_network(tmp_path, capsys):
    """`neurosim run networks/mcn_gcn.yaml --steps 40 --save-state S`, then
    `--load-state S --steps 40`, records what `--steps 80` records."""
    from neurosim.cli import main
    path = ROOT / "networks" / "mcn_gcn.yaml"
    every_output(path)   # (skips without the data)
    common = [str(path), "--no-progress", "--record", "mcn.winners,mcn.stats,gcn.pose,gcn.code"]
    assert main(["run", *common, "--steps", "80", "--out", str(tmp_path / "full")]) == 0
    assert main(["run", *common, "--steps", "40", "--out", str(tmp_path / "a"),
                 "--save-state", str(tmp_path / "s")]) == 0
    assert main(["run", *common, "--steps", "40", "--out", str(tmp_path / "b"),
                 "--load-state", str(tmp_path / "s")]) == 0
    for key in ("mcn.winners", "mcn.stats", "gcn.pose", "gcn.code"):
        whole = load_recording(tmp_path / "full", key)
        assert whole.shape[0] == 80
        parts = np.concatenate([load_recording(tmp_path / "a", key), load_recording(tmp_path / "b", key)])
        assert np.array_equal(whole, parts), key
    assert load_recording(tmp_path / "full", "mcn.stats")[-1, 3] > 40   # columns were created
