"""scripts/context_variants.py reports the places learned and the coverage beside
3WD / MAP / WNR (issue 19, item 5): in its table, in results.json and in the
verdict block — on fixed inputs, then in a quick run of the script."""
import json
import sys
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = ROOT / "scripts"
sys.path.insert(0, str(SCRIPTS))

import context_variants as CV  # noqa: E402
import verdict as V  # noqa: E402


def _model(places, coverage, radius=3.72, scores=True):
    sc = {"places": places, "coverage": coverage, "coverage_radius": radius, "queries": 45,
          "queries_without_winner": 0, "framerate_learn_start": 10.0, "framerate_learn_end": 9.0,
          "framerate_explore": 8.0}
    if scores:
        sc.update({"3WD": 1.5, "MAP": 0.7, "WNR": 2.0})
    return sc


def test_coverage_scores_of_a_run():
    P = np.c_[[0.0, 10.0], [0.0, 0.0]]
    q = np.c_[[0.0, 3.0, 10.0, 5.0], np.zeros(4)]
    A = np.array([[1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]])   # the last query: no winner
    sc = CV.coverage_scores(A, q, P, 2.0)
    assert sc == {"coverage": 0.5, "coverage_radius": 2.0, "queries": 4, "queries_without_winner": 1}
    # a model that learned nothing answers nothing
    assert CV.coverage_scores(np.zeros((4, 0)), q, P[:0], 2.0)["coverage"] == 0.0


def test_table_and_claims_hold_places_and_coverage_for_every_model():
    e2 = {k: _model(17, 1.0) for k in CV.MODELS}
    e2["Cxt_L"] = _model(1, 0.05, scores=False)            # one place: no 3WD / MAP / WNR, yet a coverage
    e2["Stack_P"] = _model(14, 1.0)
    table = CV.score_table(e2, "experiment 2", "m")
    head = table.splitlines()[1].split()
    assert head == ["model", "places", "cover≤3.72m", "3WD", "MAP", "WNR"]
    row = dict(l.split(None, 1) for l in table.splitlines()[2:])
    assert row["Cxt_L"].split() == ["1", "0.050", "n/a", "n/a", "n/a"]
    assert row["LPMP"].split() == ["17", "1.000", "1.500", "0.700", "2.000"]

    e1 = {d: {str(v): 5 for v in (0.6, 0.7, 0.8, 0.9, 0.98)}
          for d in ("rhotheta", "proflum", "profcol", "profgab", "allprof")}
    cl = {c.name: c for c in CV.claims(e1, e2, {"skipped": "test"})}
    for k in CV.MODELS:
        assert cl[f"Exp. 2 {k} places learned"].status == V.NO_CLAIM
        assert cl[f"Exp. 2 {k} places learned"].measured == e2[k]["places"]
    cov = {k: cl[f"Exp. 2 {k} coverage (winner within 3.72 m)"] for k in CV.MODELS}
    assert cov["LPMP"].status == V.NO_CLAIM                 # the reference
    assert cov["Cxt_L"].status == V.NOT_HELD                # few places: below LPMP's coverage
    assert cov["Stack_P"].status == V.HELD                  # ≥ LPMP's (1.0 ≥ 1.0)
    assert cov["Cxt_LP"].test.reference == 1.0 and cov["Cxt_LP"].paper is None
    # on Nordland too, in frames
    nord = {k: _model(40, 0.1, radius=2.0) for k in CV.MODELS}
    cl = {c.name: c for c in CV.claims(e1, e2, dict(nord, frames=[100, 250]))}
    assert cl["Nordland: Cxt_P coverage (winner within 2 frames)"].status == V.HELD
    assert cl["Nordland: Cxt_P places learned"].measured == 40


@pytest.mark.slow          # the quick run without Nordland: ~20 s, more on a cold numba cache
def test_quick_run_prints_and_writes_places_and_coverage(tmp_path, capsys):
    assert CV.main(["--quick", "--no-nordland", "--out", str(tmp_path)]) == 0
    cap = capsys.readouterr()
    # the table (stderr, with the progress): one row per model, every column filled
    lines = cap.err.splitlines()
    i = lines.index("  experiment 2, synthetic route")
    assert lines[i + 1].split() == ["model", "places", "cover≤3.72m", "3WD", "MAP", "WNR"]
    r = json.loads((tmp_path / "results.json").read_text())
    for k, line in zip(CV.MODELS, lines[i + 2:i + 2 + len(CV.MODELS)]):
        sc = r["experiment2"][k]
        f = line.split()
        assert f[0] == k and int(f[1]) == sc["places"] and float(f[2]) == pytest.approx(sc["coverage"], abs=5e-4)
        assert 0.0 <= sc["coverage"] <= 1.0 and sc["coverage_radius"] == pytest.approx(3.72)
        assert sc["queries"] > 0 and 0 <= sc["queries_without_winner"] <= sc["queries"]
    assert "definition" in r["coverage"] and "radius" in r["coverage"]
    # the verdict (stdout): both measures per model, in results.json with their status
    names = {c["name"]: c for c in r["claims"]}
    for k in CV.MODELS:
        assert f"Exp. 2 {k} places learned" in cap.out
        assert f"Exp. 2 {k} coverage (winner within 3.72 m)" in cap.out
        assert names[f"Exp. 2 {k} places learned"]["measured"] == r["experiment2"][k]["places"]
        c = names[f"Exp. 2 {k} coverage (winner within 3.72 m)"]
        assert c["measured"] == pytest.approx(r["experiment2"][k]["coverage"])
        assert c["status"] == (V.NO_CLAIM if k == "LPMP" else
                               V.HELD if c["measured"] >= r["experiment2"]["LPMP"]["coverage"] else V.NOT_HELD)
    assert "{" not in cap.out                               # no JSON on stdout
