"""LPMP place cells on real Nordland frames (summer learned, winter read), quick."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "scripts"))


@pytest.mark.slow
@pytest.mark.data
def test_nordland_winter_recognised_above_chance(shared_data, tmp_path):
    if not (Path(shared_data) / "nordland" / "summer").is_dir():
        pytest.skip(f"no Nordland frames under {shared_data}")
    import lpmp_nordland as N
    res = N.main(["--quick", "--out", str(tmp_path)])           # 300 frames, 30 places
    assert res["places_learned"] == 30 and res["landmarks"] > 100
    # summer → winter is hard for local views of 64×32 frames; on the quick test
    # range 400:700, disjoint from the front end's tuning frames 100:400 (issue 19),
    # measured 0.074 ≈ 2.2× chance (0.15 ≈ 4.5× on the tuning frames themselves)
    assert res["recall_at_1_pm2"] > 1.5 * res["chance_recall_at_1"]
    assert (tmp_path / "results.json").exists() and (tmp_path / "nordland_pr.png").exists()
