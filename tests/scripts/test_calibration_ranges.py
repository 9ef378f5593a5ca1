"""Calibration and test ranges of the scripts on recorded data (issue 19, item 2):
every tuned value is chosen on ``--calibrate A:B`` and every figure reported on
``--test C:D`` (``--range`` its alias), the two disjoint. The helpers of
scripts/data_options.py on fixed inputs, every script's defaults parsed
without running a model, the one-line refusals (exit 2) as a user sees them,
and one short run printing both ranges and writing them to results.json."""
import argparse
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
sys.path.insert(0, str(SCRIPTS))

import data_options as O  # noqa: E402

NORDLAND_FRAMES = 1788          # the staged half (shared/data/README.md)
TUC_CORRIDOR_ROWS = 22692       # odom2 rows of Corridor_Input.txt


def _args(calibrate=None, test=None, range=None):
    return argparse.Namespace(calibrate=calibrate, test=test, range=range)


def _overlap(a, b):
    return max(a[0], b[0]) < min(a[1], b[1])


# ------------------------------------------------------------ the helpers
def test_split_ranges_from_the_options_and_the_defaults():
    split = O.Split(calibrate="100:400", test="400:", quick=300)
    assert O.split_ranges(_args(), 1788, split) == ((100, 400), (400, 1788))
    assert O.split_ranges(_args(), 1788, split, quick=True) == ((100, 400), (400, 700))
    assert O.split_ranges(_args(test="-300:"), 1788, split) == ((100, 400), (1488, 1788))
    assert O.split_ranges(_args(range="-300:"), 1788, split) == ((100, 400), (1488, 1788))   # the alias
    assert O.split_ranges(_args(calibrate="0:50", test="50:60"), 1788, split) == ((0, 50), (50, 60))
    assert O.split_ranges(_args(), 1788, split, test_first=10) == ((100, 400), (400, 410))
    half = O.Split(calibrate=lambda n: f"{n // 2}:", test=lambda n: f":{n // 2}", quick=6000, what="rows")
    assert half.defaults(22692) == ((11346, 22692), (0, 11346))
    assert half.defaults(22692, quick=True) == ((11346, 17346), (0, 6000))


@pytest.mark.parametrize("args,message", [
    (_args(calibrate="100:400", test="300:600"),
     "--calibrate 100:400 and --test 300:600 overlap on frames 300:400: tuned values must be chosen on frames the "
     "figures are not reported on; give disjoint ranges"),
    (_args(range="0:"), "--calibrate 100:400 and --range 0:1788 overlap on frames 100:400: tuned values must be "
                        "chosen on frames the figures are not reported on; give disjoint ranges"),
    (_args(test="1:2", range="3:4"), "--range 3:4 and --test 1:2: --range is an alias of --test; give one"),
    (_args(calibrate="100:1789"), "--calibrate 100:1789: outside the 1788 frames of the data (0:1788)"),
    (_args(test="500:400"), "--test 500:400: selects no frames (A must be below B; the data has 0:1788)"),
])
def test_overlapping_or_bad_ranges_are_one_line(args, message):
    with pytest.raises(O.UsageError) as e:
        O.split_ranges(args, 1788, O.Split("100:400", "400:", 300))
    assert str(e.value) == message and "\n" not in str(e.value)


def test_a_test_range_on_the_frames_a_fixed_value_was_tuned_on_is_refused():
    tuned = (O.Tuned("ρ_L = 0.25", (100, 400), "Nordland frames", "lpmp_nordland.py"),)
    O.check_tuned((400, 700), tuned, "Nordland frames")
    O.check_tuned((100, 400), tuned, "TUC Corridor odometry rows")           # other data: not compared
    with pytest.raises(O.UsageError, match=r"^--range 350:650 overlaps Nordland frames 100:400, where ρ_L = 0.25 "
                                           r"was tuned \(lpmp_nordland.py\)"):
        O.check_tuned((350, 650), tuned, "Nordland frames", "--range")


# -------------------------------------------- every script's defaults
def _splits():
    import context_variants
    import lpmp_nordland
    import mcn_nordland
    import ratslam_eval
    return {
        "lpmp_nordland.py": (lpmp_nordland.SPLIT, NORDLAND_FRAMES, lpmp_nordland.TUNED),
        "mcn_nordland.py": (mcn_nordland.SPLIT, NORDLAND_FRAMES, ()),
        "ratslam_eval.py --dataset nordland": (ratslam_eval.SPLIT_NORDLAND, NORDLAND_FRAMES, ()),
        "ratslam_eval.py --dataset tuc-corridor": (ratslam_eval.SPLIT_TUC, TUC_CORRIDOR_ROWS, ()),
        "context_variants.py (Nordland)": (context_variants.SPLIT, NORDLAND_FRAMES, context_variants.TUNED),
    }


@pytest.mark.parametrize("quick", [False, True])
def test_every_scripts_default_ranges_are_disjoint_and_clear_of_past_tuning(quick):
    for name, (split, n, tuned) in _splits().items():
        cal, test = split.defaults(n, quick)
        assert cal[1] > cal[0] and test[1] > test[0], name
        assert not _overlap(cal, test), (name, cal, test)
        for t in tuned:
            assert not _overlap(t.range, test), (name, t, test)
        O.check_tuned(test, tuned, "Nordland frames")
        if quick and split.quick:
            assert cal[1] - cal[0] <= split.quick and test[1] - test[0] <= split.quick, name


def test_the_ranges_the_old_defaults_used_are_now_the_calibration():
    """LPMP's quick run used to report frames 100:400, where ρ_L was chosen: they
    are now its calibration range, and its test range starts after them."""
    import lpmp_nordland
    cal, test = lpmp_nordland.SPLIT.defaults(NORDLAND_FRAMES, quick=True)
    assert cal == lpmp_nordland.TUNED[0].range == (100, 400) and test == (400, 700)


def test_every_script_takes_the_options(capsys):
    import context_variants
    import lpmp_nordland
    import mcn_nordland
    import ratslam_eval
    for mod in (lpmp_nordland, mcn_nordland, ratslam_eval, context_variants):
        with pytest.raises(SystemExit):
            mod.main(["--help"])
        out = capsys.readouterr().out
        assert "--calibrate A:B" in out and "--test C:D" in out and "--range C:D" in out, mod.__name__


# ------------------------------------------------- as a user sees them
def _run(script, *args, timeout=120):
    return subprocess.run([sys.executable, str(SCRIPTS / script), *args], capture_output=True, text=True,
                          timeout=timeout)


def _one_line(r):
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in r.stderr, r.stderr
    return lines[0]


@pytest.mark.data
@pytest.mark.slow          # four scripts as processes, refused before any model runs: ~10 s
def test_overlapping_ranges_are_refused_by_each_script(shared_data, tmp_path):
    if not (Path(shared_data) / "nordland" / "summer").is_dir():
        pytest.skip(f"no Nordland frames under {shared_data}")
    out = str(tmp_path / "out")
    for cmd in (["lpmp_nordland.py", "--out", out], ["mcn_nordland.py", out], ["mcn_eval.py", "--dataset", "nordland",
                "--out", out, "--"], ["ratslam_eval.py", "--out", out], ["context_variants.py", "--out", out]):
        line = _one_line(_run(*cmd, "--calibrate", "1000:1300", "--test", "1200:1500"))
        assert line == ("--calibrate 1000:1300 and --test 1200:1500 overlap on frames 1200:1300: tuned values must "
                        "be chosen on frames the figures are not reported on; give disjoint ranges"), cmd
    # the frames LPMP's ρ_L and front end were tuned on cannot be a test range, whatever --calibrate says
    for cmd in (["lpmp_nordland.py", "--out", out], ["context_variants.py", "--out", out]):
        line = _one_line(_run(*cmd, "--calibrate", "1000:1300", "--range", "300:600"))
        assert line.startswith("--range 300:600 overlaps Nordland frames 100:400, where "), line
    try:
        O.tuc_files("Corridor")
    except O.UsageError:
        return
    line = _one_line(_run("ratslam_eval.py", "--dataset", "tuc-corridor", "--out", out, "--test=-3000:"))
    assert line == ("--calibrate 11346:22692 and --test 19692:22692 overlap on odometry rows 19692:22692: tuned "
                    "values must be chosen on odometry rows the figures are not reported on; give disjoint ranges")


@pytest.mark.data
@pytest.mark.slow          # the TUC back end 2 × 4 times over 1,000 rows, as a process: ~15 s
def test_a_run_prints_both_ranges_and_writes_them(shared_data, tmp_path):
    try:
        O.tuc_files("Corridor")
    except O.UsageError as e:
        pytest.skip(str(e))
    r = _run("ratslam_eval.py", "--dataset", "tuc-corridor", "--out", str(tmp_path), "--calibrate", "12000:13000",
             "--test", "0:1000", "--proposal-thresholds", "0", "0.6", timeout=300)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    cal = [l for l in lines if l.startswith("calibration: ")]
    test = [l for l in lines if l.startswith("test: ")]
    assert len(cal) == 1 and len(test) == 1, r.stdout
    assert cal[0].startswith("calibration: TUC Corridor odometry rows 12000:13000 (chosen here: "
                             "proposal threshold σ = ")
    assert test[0].startswith("test:        TUC Corridor odometry rows 0:1000 ")
    verdict = [i for i, l in enumerate(lines) if l.startswith("verdict of")]
    assert lines.index(cal[0]) < lines.index(test[0]) < verdict[0] and len(verdict) == 1
    res = json.loads((tmp_path / "results.json").read_text())
    assert res["calibration"]["range"] == [12000, 13000] and res["test"]["range"] == [0, 1000]
    assert res["calibration"]["data"] == res["test"]["data"] == "TUC Corridor odometry rows"
    sigma = res["calibration"]["chosen"]["proposal threshold σ"]
    assert sigma in (0.0, 0.6) and res["proposal_threshold"] == sigma
    c = res["proposal_threshold_calibration"]
    assert c["range"] == [12000, 13000] and [x["threshold"] for x in c["runs"]] == [0.0, 0.6]
    assert res["range"] == res["data_range"]["rows"] == [0, 1000]
    assert res["options"]["calibrate"] == "12000:13000" and res["options"]["test"] == "0:1000"
    assert any(c["status"] in ("held", "not held") for c in res["claims"])
