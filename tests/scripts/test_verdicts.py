"""The verdict block and results.json of the experiment scripts (issue 17):
``scripts/verdict.py`` on fixed inputs (the status computed both ways for
every comparison, the printed block against a golden text, the content of
results.json), then scripts at their quickest settings — stdout holds the
block, held / not held lines and the path of results.json, and no JSON;
results.json parses and holds the printed claims."""
import argparse
import json
import math
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
sys.path.insert(0, str(SCRIPTS))

import verdict as V  # noqa: E402

LPMP = V.PAPERS["lpmp"]


# ------------------------------------------------------------ status
@pytest.mark.parametrize("test,value,status", [
    (V.above(0.5), 0.6, V.HELD), (V.above(0.5), 0.5, V.NOT_HELD),
    (V.at_least(0.5), 0.5, V.HELD), (V.at_least(0.5), 0.49, V.NOT_HELD),
    (V.below(3.0), 2.0, V.HELD), (V.below(3.0), 3.0, V.NOT_HELD),
    (V.at_most(0.0), 0.0, V.HELD), (V.at_most(0.0), 1e-9, V.NOT_HELD),
    (V.within(25.0, 0.2), 20.0, V.HELD), (V.within(25.0, 0.2), 30.0, V.HELD),
    (V.within(25.0, 0.2), 19.9, V.NOT_HELD), (V.within(25.0, 0.2), 30.1, V.NOT_HELD),
    (V.better_than(0.26, V.HIGHER), 0.3, V.HELD), (V.better_than(0.26, V.HIGHER), 0.2, V.NOT_HELD),
    (V.better_than(3.3, V.LOWER), 2.4, V.HELD), (V.better_than(3.3, V.LOWER), 5.3, V.NOT_HELD),
    (V.above(0.5), np.float32(0.75), V.HELD), (V.at_least(8), np.int64(9), V.HELD),
])
def test_status_is_computed_from_the_stated_comparison(test, value, status):
    assert V.Claim("x", value, "", V.HIGHER, test).status == status


def test_status_without_a_value_or_a_test():
    assert V.Claim("x", 1.0, "m", V.LOWER).status == V.NO_CLAIM
    for measured, ref in ((None, 1.0), (float("nan"), 1.0), (1.0, None), (1.0, float("inf"))):
        assert V.Claim("x", measured, "", V.HIGHER, V.above(ref)).status == V.NOT_MEASURED


def test_mistakes_in_a_claim_are_refused():
    with pytest.raises(ValueError, match="direction"):
        V.Claim("x", 1.0, "", "bigger is better")
    with pytest.raises(ValueError, match="paper"):
        V.Claim("x", 1.0, "", V.HIGHER, V.above(0.0), paper="005_unknown.txt")
    with pytest.raises(ValueError, match="bool"):
        V.Claim("x", True, "", V.HIGHER, V.above(0.0))
    with pytest.raises(ValueError, match="op"):
        V.Test("!=", 1.0)
    with pytest.raises(ValueError, match="tolerance"):
        V.within(1.0, 0.0)
    with pytest.raises(ValueError, match="no better side"):
        V.better_than(1.0, V.NEUTRAL)


def test_values_for_a_person():
    assert V.format_value(0.73201) == "0.732"
    assert V.format_value(2464) == "2464" and V.format_value(np.int64(7)) == "7"
    assert V.format_value(1039.4, "images/s") == "1039 images/s"
    assert V.format_value(0.0, "m") == "0 m" and V.format_value(1e-5) == "0.00001"
    assert V.format_value(None, "m") == "n/a" and V.format_value(float("nan")) == "n/a"
    # a value that would print like the one it is compared with gets more digits
    assert V.format_value(0.26012, other=0.26044) == "0.26012"
    assert V.Test(">", 0.26044).text("", 0.26012) == "> 0.26044"


# ------------------------------------------------------------- block
CLAIMS = [
    V.Claim("field width, soft vs strict", 0.732, "m", V.HIGHER, V.better_than(0.408, V.HIGHER, "strict run"),
            '"generalization ... is largely increased by using a soft competition"', LPMP, "Fig. 9"),
    V.Claim("useful diameter outdoors", 8.75, "m", V.HIGHER, V.within(25.0, 0.2, "paper"),
            "about 25 m", LPMP, "Fig. 11"),
    V.Claim("recall@1 vs SAD", 0.167, "", V.HIGHER, V.above(0.239, "SAD baseline"),
            "single images compared by SAD"),
    V.Claim("3WD", None, "", V.LOWER, V.below(3.33, "LPMP")),
    V.Claim("dead-reckoning error", 2.926, "m", V.LOWER),
]

GOLDEN = """\
verdict of demo.py: 4 claims — 1 held, 2 not held, 1 not measured (+1 measured without a claim)
  held          field width, soft vs strict  0.732 m  higher is better
                test: > 0.408 m (strict run)
                paper: 000_561db3bc90fe481a.txt, Fig. 9 — "generalization ... is largely increased by using a soft competition"
  not held      useful diameter outdoors      8.75 m  higher is better
                test: within 20 % of 25 m (paper)
                paper: 000_561db3bc90fe481a.txt, Fig. 11 — about 25 m
  not held      recall@1 vs SAD                0.167  higher is better
                test: > 0.239 (SAD baseline)
                basis: single images compared by SAD
  not measured  3WD                              n/a  lower is better
                test: < 3.33 (LPMP)
  no claim      dead-reckoning error          2.93 m  lower is better"""


def test_block_golden():
    assert V.format_block(CLAIMS, "verdict of demo.py") == GOLDEN


def test_block_of_one_held_claim_and_of_none():
    one = V.format_block(CLAIMS[:1], "t")
    assert one.splitlines()[0] == "t: 1 claim — 1 held"
    assert V.format_block([], "t") == "t: 0 claims"
    assert V.format_block(CLAIMS[4:], "t") == ("t: 0 claims (+1 measured without a claim)\n"
                                               "  no claim      dead-reckoning error  2.93 m  lower is better")


# -------------------------------------------------------- results.json
def test_results_json_holds_the_claims_the_options_the_range_and_what_was_measured(tmp_path):
    args = argparse.Namespace(out=tmp_path / "o", quick=True, theta=[0.55, 0.4], range=None)
    measured = {"quick": True, "runs": {"a": {"auc": np.float64(0.25), "curve": np.arange(3, dtype=np.float32),
                                              "bad": float("nan"), "n": np.int64(4), "ok": np.bool_(True)}},
                "pair": (1, 2)}
    path = V.write_results(tmp_path, "demo.py", CLAIMS, measured, args, {"dataset": "nordland", "frames": [0, 300]})
    assert path == tmp_path / "results.json"
    text = path.read_text()
    assert "NaN" not in text                     # strict JSON: a non-finite value is null
    r = json.loads(text)
    assert r["script"] == "demo.py"
    assert r["verdict"] == {"held": 1, "not_held": 2, "not_measured": 1, "no_claim": 1}
    assert r["options"] == {"out": str(tmp_path / "o"), "quick": True, "theta": [0.55, 0.4], "range": None}
    assert r["data_range"] == {"dataset": "nordland", "frames": [0, 300]}
    assert r["quick"] is True and r["pair"] == [1, 2]           # the measured keys stay at the top level
    assert r["runs"]["a"] == {"auc": 0.25, "curve": [0.0, 1.0, 2.0], "bad": None, "n": 4, "ok": True}
    c = r["claims"]
    assert [x["name"] for x in c] == [x.name for x in CLAIMS]
    assert [x["status"] for x in c] == [V.HELD, V.NOT_HELD, V.NOT_HELD, V.NOT_MEASURED, V.NO_CLAIM]
    assert c[0] == {"name": "field width, soft vs strict", "status": "held", "measured": 0.732, "unit": "m",
                    "direction": "higher is better",
                    "test": {"op": ">", "reference": 0.408, "label": "strict run", "tolerance": 0.0,
                             "text": "> 0.408 m (strict run)"},
                    "says": '"generalization ... is largely increased by using a soft competition"',
                    "paper": LPMP, "where": "Fig. 9"}
    assert c[1]["test"]["op"] == "within" and c[1]["test"]["tolerance"] == 0.2
    assert c[4]["test"] is None and c[3]["measured"] is None


def test_results_json_refuses_a_measured_key_it_reserves(tmp_path):
    with pytest.raises(ValueError, match="reserved"):
        V.write_results(tmp_path, "demo.py", CLAIMS, {"claims": []}, {}, None)


def test_report_prints_the_block_and_the_path_and_no_json(tmp_path, capsys):
    path = V.report(tmp_path, "/somewhere/scripts/demo.py", CLAIMS, {"x": {"y": [1, 2]}}, {"quick": True}, None)
    out = capsys.readouterr().out
    assert out == GOLDEN + f"\nresults: {path}\n"
    assert json.loads(path.read_text())["script"] == "demo.py"


# ---------------------------------------------------- scripts, quickest
def _check_run(out: str, results_path: Path, script: str) -> dict:
    """stdout has the verdict block of ``script`` (every claim line with its
    direction), held / not held lines, the path of results.json, and no JSON;
    results.json parses and holds the claims printed, with the same status."""
    lines = out.splitlines()
    assert "{" not in out and "}" not in out, out            # no dict or JSON dump
    head = [i for i, l in enumerate(lines) if l.startswith(f"verdict of {script}")]
    assert len(head) == 1, out
    assert lines[-1] == f"results: {results_path}"
    r = json.loads(results_path.read_text())
    assert r["script"] == script and r["claims"] and r["options"] and r["data_range"]
    block = "\n".join(lines[head[0]:])
    status = re.compile(r"^  (held|not held|not measured|no claim) +(.+?)  +\S.*  (higher is better|lower is "
                        r"better|no better direction)$")
    printed = [m.groups() for m in map(status.match, lines[head[0] + 1:]) if m]
    assert [(c["status"], c["name"], c["direction"]) for c in r["claims"]] == printed, block
    assert any(s in (V.HELD, V.NOT_HELD) for s, _, _ in printed)
    n = r["verdict"]
    assert sum(n.values()) == len(r["claims"])
    assert f"{n['held']} held" in lines[head[0]] or n["held"] == 0
    return r


@pytest.mark.slow          # two LPMP sweeps of the room in-process: ~4.5 s, more on a cold numba cache
def test_place_fields_quick_prints_its_verdict(tmp_path, capsys):
    import place_fields
    res = place_fields.main(["--quick", "--figs", "9", "--out", str(tmp_path)])
    r = _check_run(capsys.readouterr().out, tmp_path / "results.json", "place_fields.py")
    assert [c["name"] for c in r["claims"]] == [
        "Fig. 9 field width at half height, soft vs strict", "Fig. 9 overlap of neighbouring fields, soft vs strict",
        "Fig. 9 overlap of neighbouring fields, strict", "Fig. 9 learned places whose own cell wins there, soft"]
    assert all(c["paper"] == LPMP for c in r["claims"])
    assert r["options"]["figs"] == "9" and r["options"]["quick"] is True
    assert r["data_range"]["sweeps"]["fig9_soft"]["world"] == "room"
    assert r["summary"] == json.loads(json.dumps(res)) and set(r["runs"]) == {"fig9_strict", "fig9_soft"}


@pytest.mark.data          # the GCN three times over 2,000 TUC rows: ~1 s once numba has compiled it
def test_mcn_eval_tuc_quick_prints_its_verdict(shared_data, tmp_path, capsys):
    import data_options as O
    try:
        O.tuc_files("Corridor")
    except O.UsageError as e:
        pytest.skip(str(e))
    import mcn_eval
    res = mcn_eval.main(["--dataset", "tuc-corridor", "--quick", "--out", str(tmp_path), "--", "--range=-2000:"])
    r = _check_run(capsys.readouterr().out, tmp_path / "results.json", "mcn_tuc_corridor.py")
    claim = r["claims"][0]
    assert claim["paper"] == V.PAPERS["mcn"] and claim["direction"] == V.LOWER
    assert claim["measured"] == res["runs"]["true"]["wrapped_error_mean_m"]
    assert claim["test"]["reference"] == res["runs"]["none"]["wrapped_error_mean_m"]
    assert claim["status"] == (V.HELD if claim["measured"] < claim["test"]["reference"] else V.NOT_HELD)
    assert r["data_range"]["rows"] == res["range"] and r["options"]["range"] == "-2000:"
    assert r["runs"].keys() == {"none", "all", "true"}


@pytest.mark.slow          # a script as a process: ~8 s
def test_homing_as_a_process_prints_only_its_verdict(tmp_path):
    """Run as a user runs it: stdout is the block and the path, progress and
    per-run lines go to stderr."""
    r = subprocess.run([sys.executable, str(SCRIPTS / "homing.py"), "--quick", "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert r.stdout.startswith("verdict of homing.py (5 starts, readout winner, quick): 2 claims"), r.stdout
    res = _check_run(r.stdout, tmp_path / "results.json", "homing.py")
    assert len(r.stdout.splitlines()) == 1 + 3 * 2 + 2 + 1        # title, 2 claims, 2 metrics, the path
    assert "static" in r.stderr and "moved_landmarks" in r.stderr
    assert res["claims"][0]["measured"] == res["summary"]["static_success_rate"]
    assert res["data_range"]["starts"] == 5 and math.isclose(res["data_range"]["start_radius_m"][1], 2.5)
