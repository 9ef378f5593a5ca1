"""A launch's folder replays like a run's: the recordings of every node, under
the network the launch ran."""
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neurosim.view.frames import decode_frames, encode_frames
from neurosim.view.model import Replay

pytestmark = pytest.mark.slow   # two node processes
ROOT = Path(__file__).resolve().parents[2]


def test_a_launch_folder_replays_the_recordings_of_every_node(tmp_path):
    out = tmp_path / "run"
    res = subprocess.run([sys.executable, "-m", "neurosim.cli", "launch", str(ROOT / "networks" / "demo_split.yaml"),
                          "--steps", "120", "--out", str(out)], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert res.returncode == 0, res.stderr
    replay = Replay(out, rate=1000)
    try:
        assert replay.spec.name == "demo_split" and replay.length == 120
        assert {"points.label", "protos.out", "trace.out"} <= set(replay.arrays)   # of both nodes
        replay.command({"op": "seek", "index": 77})
        snap = replay.shown()
        assert snap.step == 77
        msg = decode_frames(encode_frames(snap, {"trace.out": {"w": 64, "h": 1, "slice": -1}}))
        row = np.load(out / "trace.out.npy")[77]
        assert np.isclose(msg["frames"]["trace.out"]["hi"], row.max())
        info = replay.describe()
        assert set(info["groups"]) == {"points", "protos", "winner", "trace"} and "<svg" in info["svg"]
    finally:
        replay.close()
