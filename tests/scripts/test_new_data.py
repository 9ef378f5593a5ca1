"""The experiment scripts on data they were not written for (issue 19): each
script's quick mode on the last frames of the shipped Nordland half (or the last
rows of the TUC log), the TUC loaders of both environments, networks that read
no odometry without a GPS log, and the one-line errors (exit 2) for an
environment whose files are absent. Each test skips, with a message naming the
path, when the data is absent."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from neurosim import BuildError
from neurosim.network import build
from neurosim.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
sys.path.insert(0, str(SCRIPTS))

import data_options as O  # noqa: E402

pytestmark = pytest.mark.data


@pytest.fixture(scope="module")
def nordland(shared_data):
    root = Path(shared_data) / "nordland"
    for season in ("summer", "winter"):
        if not (root / season).is_dir():
            pytest.skip(f"no Nordland {season} frames under {root}")
    return root


def _tuc_or_skip(environment):
    try:
        return O.tuc_files(environment)
    except O.UsageError as e:
        pytest.skip(str(e))


def _check_baselines(rows, n_queries_max):
    assert set(rows) >= {"SAD", "SeqSLAM-10", "SeqSLAM-10 trailing"}
    for r in rows.values():
        assert 0 < r["queries"] <= n_queries_max and 0.0 <= r["recall_at_1"] <= 1.0


# ------------------------------------------------------------ no GPS needed
def test_a_network_that_reads_no_odometry_builds_without_a_gps_log(nordland, tmp_path, monkeypatch):
    """networks/mcn.yaml reads the frames alone: it builds and plays on a data root
    without nordland/gps/; networks/mcn_gcn.yaml, which reads frames.delta, names
    the missing log."""
    (tmp_path / "nordland").mkdir()
    (tmp_path / "nordland" / "summer").symlink_to(nordland / "summer", target_is_directory=True)
    monkeypatch.setenv("NEUROSIM_DATA", str(tmp_path))
    net = build(load_spec(ROOT / "networks/mcn.yaml", {"groups.frames.params.range": [1780, 1788]}), seed=0)
    net.run(8)
    assert "pose" not in net.groups["frames"].out
    assert net.groups["frames"].out["frame"][0] == 17880 and net.groups["mcn"].out["n_winners"][0] > 0
    net.close()
    with pytest.raises(BuildError, match=r"gps/summer\.csv"):
        build(load_spec(ROOT / "networks/mcn_gcn.yaml", {"groups.frames.params.range": [1780, 1788]}), seed=0)


# ------------------------------------------------ quick modes on new ranges
@pytest.mark.slow          # two MCNs over 2 × 300 frames and the baselines: ~15 s of CPU
def test_mcn_nordland_quick_on_the_last_300_frames(nordland, tmp_path):
    import mcn_nordland
    res = mcn_nordland.main([str(tmp_path), "--quick", "--range=-300:", "--theta", "0.4", "--input", "image"])
    assert res["range"] == [1488, 1788] and res["frames_per_season"] == 300
    _check_baselines(res["baselines"], 300)
    # measured on these frames: SAD 0.37, the 10-frame sequence 0.95
    assert res["baselines"]["SeqSLAM-10"]["recall_at_1"] > res["baselines"]["SAD"]["recall_at_1"] + 0.2
    for name in ("MCN-PLC θ=0.4 [image]", "MCN-PSIC θ=0.4 [image]"):
        m = res["methods"][name]
        assert m["same_protocol"]["queries"] == res["baselines"]["SAD"]["queries"]
        assert 0.0 <= m["same_protocol"]["recall_at_1"] <= 1.0
    assert set(res["methods"]["MCN-PSIC θ=0.4 [image]"]["gcn_collapses"]) == {"summer", "winter"}
    assert (tmp_path / "results.json").exists() and (tmp_path / "pr_nordland.png").exists()


def test_lpmp_nordland_quick_on_the_last_300_frames(nordland, tmp_path):
    import lpmp_nordland
    res = lpmp_nordland.main(["--out", str(tmp_path), "--quick", "--range=-300:"])
    assert res["range"] == [1488, 1788] and res["places_learned"] == 30
    _check_baselines(res["baselines"], 300)
    assert res["same_protocol"]["queries"] == res["baselines"]["SAD"]["queries"]
    assert (tmp_path / "nordland_pr.png").exists()


@pytest.mark.slow          # RatSLAM and PCNN–RatSLAM over 2 × 300 frames: ~12 s of CPU
def test_ratslam_nordland_quick_on_the_last_300_frames(nordland, tmp_path):
    import ratslam_eval
    res = ratslam_eval.main(["--dataset", "nordland", "--quick", "--range=-300:", "--out", str(tmp_path)])
    assert res["frames"] == [1488, 1788]
    _check_baselines(res["baselines"], 300)
    for name in ("ratslam", "pcnn_ratslam"):
        pr = res["networks"][name]["place_recognition"]
        assert pr["frames"] == 300 and pr["same_protocol"]["queries"] == res["baselines"]["SAD"]["queries"]
    assert (tmp_path / "results.json").exists()


@pytest.mark.parametrize("environment", ["Corridor", "Lecture_Hall"])
def test_mcn_tuc_quick_on_the_last_rows(tmp_path, environment):
    _tuc_or_skip(environment)
    import mcn_eval
    res = mcn_eval.main(["--dataset", "tuc-corridor", "--quick", "--out", str(tmp_path), "--",
                         "--range=-2000:", "--environment", environment])
    n_rows = O.tuc_rows(environment)
    assert res["range"] == [n_rows - 2000, n_rows] and res["steps"] == 2000
    assert res["environment"] == environment
    for mode in ("none", "all", "true"):
        run = res["runs"][mode]
        assert np.isfinite(run["wrapped_error_mean_m"]) and run["gcn_collapses"]["reseeds"] == 0


@pytest.mark.slow          # a script as a process: ~3.5 s
@pytest.mark.parametrize("environment", ["Corridor", "Lecture_Hall"])
def test_ratslam_tuc_quick_on_the_last_rows(tmp_path, environment):
    _tuc_or_skip(environment)
    import ratslam_eval
    res = ratslam_eval.main(["--dataset", "tuc-corridor", "--quick", "--range=-3000:", "--out", str(tmp_path),
                             "--environment", environment])
    n_rows = O.tuc_rows(environment)
    assert res["range"] == [n_rows - 3000, n_rows] and res["environment"] == environment
    assert res["runs"]["with_loops"]["steps"] == 600        # every 5th of 3,000 rows


# ----------------------------------------------------------- TUC loaders
@pytest.mark.parametrize("environment", ["Corridor", "Lecture_Hall"])
def test_tuc_loader_of_each_environment(environment):
    inp, gt = _tuc_or_skip(environment)
    from neurosim.testing import make_group
    from groups.io.datasets.tuc import TUCLogSource
    n = O.tuc_rows(environment)
    g = make_group(TUCLogSource, {"environment": environment, "range": [n - 50, n]})
    out = g.play()
    assert out["index"][:, 0].tolist() == list(range(n - 50, n))
    assert (np.diff(out["timestamp"][:, 0]) > 0).all() and np.isfinite(out["pose"]).all()
    assert g.log.input_path == inp and g.log.gt_path == gt


@pytest.mark.slow          # scripts as processes: ~3.5 s
def test_an_absent_environment_is_one_line_naming_its_files(tmp_path):
    """A data root holding only the corridor: --environment Lecture_Hall exits 2
    with one line naming both missing files (the scripts and mcn_eval alike)."""
    tuc = tmp_path / "tuc_corridor"
    tuc.mkdir()
    (tuc / "Corridor_Input.txt").write_text("")
    (tuc / "Corridor_GT.txt").write_text("")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    out = str(tmp_path / "out")
    for cmd in (["ratslam_eval.py", "--dataset", "tuc-corridor", "--out", out],
                ["mcn_eval.py", "--dataset", "tuc-corridor", "--out", out],
                ["mcn_tuc_corridor.py", out]):
        r = subprocess.run([sys.executable, str(SCRIPTS / cmd[0]), *cmd[1:], "--environment", "Lecture_Hall",
                            "--data-root", str(tmp_path)], capture_output=True, text=True, env=env, timeout=120)
        assert r.returncode == 2, (cmd, r.stderr)
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
        assert str(tuc / "Lecture_Hall_Input.txt") in lines[0] and str(tuc / "Lecture_Hall_GT.txt") in lines[0]


@pytest.mark.slow          # scripts as processes: ~4 s
def test_a_range_outside_the_data_is_one_line(nordland):
    n = min(O.nordland_count("summer"), O.nordland_count("winter"))
    for script in ("mcn_nordland.py", "lpmp_nordland.py", "ratslam_eval.py"):
        r = subprocess.run([sys.executable, str(SCRIPTS / script), "--range", f"100:{n + 1}"],
                           capture_output=True, text=True, timeout=120)
        assert r.returncode == 2 and r.stderr.strip() == \
            f"--range 100:{n + 1}: outside the {n} frames of the data (0:{n})", (script, r.stderr)
