"""A reference network split over two nodes gives the same recordings and saved
state as one process, bit for bit: RatSLAM on the first Nordland frames, with the
camera and template on one node and the view cells, pose cells and experience
map on the other (networks/ratslam_split.yaml)."""
import hashlib
from pathlib import Path

import numpy as np
import pytest

from neurosim import checkpoint, session
from neurosim.data import data_root
from neurosim.distributed import launch
from neurosim.spec import load_spec

pytestmark = pytest.mark.slow   # RatSLAM over two processes, ~7 s

ROOT = Path(__file__).resolve().parents[2]
SPLIT = ROOT / "networks" / "ratslam_split.yaml"
FRAMES = 60


def _digests(run_dir, keys):
    return {k: hashlib.sha256(np.load(run_dir / f"{k}.npy", allow_pickle=False).tobytes()).hexdigest()
            for k in keys}


def test_ratslam_split_over_two_nodes_is_bit_identical(tmp_path):
    nordland = data_root() / "nordland"
    if not nordland.is_dir():
        pytest.skip(f"Nordland frames not found at {nordland} (set NEUROSIM_DATA)")
    overrides = {"range": [0, FRAMES], "templates": 500}
    spec = load_spec(SPLIT, overrides)
    single = session.run(spec, steps=FRAMES, out_dir=tmp_path / "single", save_state=tmp_path / "state1")
    keys = sorted(single.manifest["recordings"])
    assert "map.current" in keys and "view.id" in keys
    summary = launch(SPLIT, spec, steps=FRAMES, out_dir=tmp_path / "split", save_state=tmp_path / "state2",
                     overrides=[f"range=[0, {FRAMES}]", "templates=500"])
    assert {n: r["steps"] for n, r in summary["nodes"].items()} == {"robot": FRAMES, "workstation": FRAMES}
    view_ids = np.load(tmp_path / "single" / "view.id.npy")
    assert len(np.unique(view_ids)) > 3   # the run did something worth comparing
    assert _digests(tmp_path / "split", keys) == _digests(tmp_path / "single", keys)
    ref, _ = checkpoint.read(tmp_path / "state1")
    got = {}
    for d in sorted((tmp_path / "state2").iterdir()):
        got.update(checkpoint.read(d)[0])
    assert ref.keys() == got.keys()
    for k in ref:
        assert np.array_equal(ref[k], got[k]), k
