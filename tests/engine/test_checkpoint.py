"""Checkpoints: resume gives the same numbers; corrupt or incompatible
checkpoints give a clear error and change nothing; writes are atomic."""
import json
import os

import numpy as np
import pytest

from neurosim import BuildError, checkpoint
from neurosim.network import build
from neurosim.spec import load_spec

from .helpers import net_from, write

NET = """
network: ck
groups:
  points: {type: basic.clusters, size: 6, params: {clusters: 8, sigma: 0.05}}
  protos: {type: basic.prototypes, size: 40, params: {vigilance: 0.9}}
  trace: {type: basic.leaky, size: 40, params: {tau: 3.0}}
  noise: {type: basic.noise, size: 40}
links:
  - {from: points, to: protos, type: one_to_all, weights: zeros, learning: one_shot}
  - {from: protos, to: trace, type: one_to_one}
  - {from: noise, to: trace, type: random, density: 0.2, seed: 3}
  - {from: trace, to: trace, type: one_to_one, delay: 2, weights: 0.1}
"""


def _state(net):
    arrays, meta = net.get_state()
    return arrays, meta["step"]


def test_resume_equals_uninterrupted(tmp_path):
    spec = load_spec(write(tmp_path, NET))
    with build(spec, seed=7) as full:
        full.run(100)
        ref, _ = _state(full)
    with build(spec, seed=7) as first:
        first.run(40)
        checkpoint.save(first, tmp_path / "ck")
    with build(spec, seed=7) as resumed:
        checkpoint.load(resumed, tmp_path / "ck")
        assert resumed.step_count == 40
        resumed.run(60)
        got, step = _state(resumed)
    assert step == 100
    assert ref.keys() == got.keys()
    for k in ref:
        assert np.array_equal(ref[k], got[k]), k


def test_load_into_other_seed_restores_rng(tmp_path):
    spec = load_spec(write(tmp_path, NET))
    with build(spec, seed=1) as a:
        a.run(10)
        checkpoint.save(a, tmp_path / "ck")
        a.run(5)
        ref = a.groups["noise"].out["out"].copy()
    with build(spec, seed=99) as b:
        checkpoint.load(b, tmp_path / "ck")
        b.run(5)
        assert np.array_equal(ref, b.groups["noise"].out["out"])


def test_corrupted_checkpoint_changes_nothing(tmp_path):
    spec = load_spec(write(tmp_path, NET))
    with build(spec, seed=1) as a:
        a.run(10)
        checkpoint.save(a, tmp_path / "ck")
    data = next((tmp_path / "ck").glob("state-*.npz"))
    blob = bytearray(data.read_bytes())
    blob[len(blob) // 2] ^= 0xFF
    data.write_bytes(bytes(blob))
    with build(spec, seed=1) as b:
        before, _ = _state(b)
        with pytest.raises(BuildError, match="corrupted checkpoint"):
            checkpoint.load(b, tmp_path / "ck")
        after, step = _state(b)
        assert step == 0 and all(np.array_equal(before[k], after[k]) for k in before)
    (tmp_path / "ck" / "manifest.json").write_text('{"format": 1, "kind": "neuros')
    with build(spec) as c, pytest.raises(BuildError, match=r"manifest.json:1: corrupted checkpoint manifest"):
        checkpoint.load(c, tmp_path / "ck")


def test_incompatible_checkpoint_refused_whole(tmp_path):
    spec = load_spec(write(tmp_path, NET))
    with build(spec, seed=1) as a:
        a.run(10)
        checkpoint.save(a, tmp_path / "ck")
    other = load_spec(write(tmp_path, NET.replace("size: 40, params: {vigilance", "size: 30, params: {vigilance")
                            .replace("trace: {type: basic.leaky, size: 40", "trace: {type: basic.leaky, size: 30")
                            .replace("noise: {type: basic.noise, size: 40", "noise: {type: basic.noise, size: 30"),
                            "other.yaml"))
    with build(other, seed=1) as b:
        before, _ = _state(b)
        with pytest.raises(BuildError, match=r"incompatible with network 'ck': .*'link/0/w' is float32\[40, 6\] in the checkpoint, float32\[30, 6\]"):
            checkpoint.load(b, tmp_path / "ck")
        after, _ = _state(b)
        assert all(np.array_equal(before[k], after[k]) for k in before)
    renamed = load_spec(write(tmp_path, NET.replace("  noise:", "  noize:").replace("from: noise", "from: noize"), "renamed.yaml"))
    with build(renamed) as c, pytest.raises(BuildError, match="groups not in the checkpoint: noize"):
        checkpoint.load(c, tmp_path / "ck")


def test_state_version_change_refused_by_name(tmp_path, monkeypatch):
    """Same arrays, new meaning: a group type that raised its state_version refuses
    checkpoints of the old version, naming the group, and loads nothing."""
    spec = load_spec(write(tmp_path, NET))
    with build(spec, seed=1) as a:
        a.run(10)
        checkpoint.save(a, tmp_path / "ck")
    manifest = json.loads((tmp_path / "ck" / "manifest.json").read_text())
    assert manifest["groups"]["protos"]["version"] == 1
    with build(spec, seed=1) as b:
        before, _ = _state(b)
        monkeypatch.setattr(type(b.groups["protos"]), "state_version", 2)
        with pytest.raises(BuildError, match=r"group 'protos' \(basic.prototypes\) has state version 1 in the "
                                             r"checkpoint, 2 in this build"):
            checkpoint.load(b, tmp_path / "ck")
        after, _ = _state(b)
        assert all(np.array_equal(before[k], after[k]) for k in before)
        monkeypatch.undo()
        checkpoint.load(b, tmp_path / "ck")   # the same version loads
        assert b.step_count == 10


def test_crash_during_save_keeps_old_checkpoint(tmp_path, monkeypatch):
    spec = load_spec(write(tmp_path, NET))
    with build(spec, seed=1) as a:
        a.run(5)
        checkpoint.save(a, tmp_path / "ck")
        a.run(5)
        real_replace = os.replace

        def crash(src, dst):
            if str(dst).endswith("manifest.json"):
                raise OSError("disk died")
            return real_replace(src, dst)

        monkeypatch.setattr(os, "replace", crash)
        with pytest.raises(OSError):
            checkpoint.save(a, tmp_path / "ck")
    monkeypatch.undo()
    with build(spec, seed=1) as b:
        checkpoint.load(b, tmp_path / "ck")
        assert b.step_count == 5  # the old, complete checkpoint
    assert json.loads((tmp_path / "ck" / "manifest.json").read_text())["step"] == 5


def test_not_a_checkpoint(tmp_path):
    spec = load_spec(write(tmp_path, NET))
    (tmp_path / "empty").mkdir()
    with build(spec) as n, pytest.raises(BuildError, match="is not a neurosim checkpoint"):
        checkpoint.load(n, tmp_path / "empty")


def test_a_manifest_naming_a_file_outside_its_folder_is_refused_and_nothing_is_deleted(tmp_path):
    """A checkpoint manifest names its data file; one that names a path outside its
    folder is neither read nor, when the checkpoint is saved over, deleted."""
    keep = tmp_path / "keep" / "thesis.txt"
    keep.parent.mkdir()
    keep.write_text("years of work")
    ck = tmp_path / "ck"
    with net_from(tmp_path, NET) as net:
        net.run(3)
        checkpoint.save(net, ck)
        m = json.loads((ck / "manifest.json").read_text())
        m["data"] = "../keep/thesis.txt"
        (ck / "manifest.json").write_text(json.dumps(m))
        with pytest.raises(BuildError, match="is not a checkpoint file of this folder"):
            checkpoint.read(ck)
        checkpoint.save(net, ck)          # saving over it must not delete what it names
    assert keep.read_text() == "years of work"
    checkpoint.read(ck)
