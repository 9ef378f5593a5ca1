"""Evaluation of the minicolumn network (MCN) and the grid-cell network (GCN) of
``../shared/papers/003_f315cfbc06222fac.txt`` (issue 8): one entry point over the
three experiments, each in its own module.

    python scripts/mcn_eval.py --dataset nordland [--quick] [--out DIR] [options …]
    python scripts/mcn_eval.py --dataset world-corridor [--quick] [--out DIR] [options …]
    python scripts/mcn_eval.py --dataset tuc-corridor [--quick] [--out DIR] [options …]

- nordland (``scripts/mcn_nordland.py``): summer as database, winter as query;
  sLSBH codes of the downsampled image (and of the gist profiles, ``--input``)
  through MCN-PLC (``networks/mcn.yaml``) and MCN-PSIC driven by the GPS
  odometry (``networks/mcn_gcn.yaml``); precision–recall and AUC of the overlap
  score against the frame ground truth (±2 frames), against the plain pairwise
  sLSBH similarity on the same inputs.
- world-corridor (``scripts/mcn_world_corridor.py``): the synthetic repetitive
  corridor driven back and forth with odometry; MCN-PLC vs MCN-PSIC, true and
  false loop matches at the threshold (pairs ≥ 20 frames apart, true within
  5 m) and the PR curves.
- tuc-corridor (``scripts/mcn_tuc_corridor.py``): the GCN on the real wheel
  odometry alone; drift of the decoded position against the ground truth, with
  and without energy injection at the recorded loop proposals.

Every run prints its verdict (each claim, the measured value, held / not held,
the direction of the metric; ``scripts/verdict.py``) and writes ``results.json``
(everything measured, the claims, the options, the data range) and PNG figures
into ``--out`` (default ``results/mcn_eval/<dataset>``); options after the
dataset's are passed to its module (``python scripts/mcn_eval.py --dataset
nordland -- --help`` lists them):
``--range A:B`` (frames, or odometry rows), ``--data-root DIR``, and for
tuc-corridor ``--environment Corridor|Lecture_Hall``; for nordland
``--calibrate A:B`` and ``--test C:D`` (the frames the MCN runs compared with
the baselines are chosen on, and the disjoint ones every figure is reported on;
``--range`` is an alias of ``--test`` there; defaults 100:400 and 400:).
``--quick`` runs each dataset in a few minutes (nordland: about 3, as it runs
every MCN on the calibration frames too).
"""
from __future__ import annotations

import argparse
import importlib
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import data_options as O  # noqa: E402
from mcn_common import ROOT  # noqa: E402

MODULES = {"nordland": "mcn_nordland", "world-corridor": "mcn_world_corridor", "tuc-corridor": "mcn_tuc_corridor"}


def main(argv=None):
    ap = O.Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--dataset", required=True, choices=sorted(MODULES), help="which experiment")
    ap.add_argument("--quick", action="store_true", help="a short run (under 3 minutes)")
    ap.add_argument("--out", default=None, help="output folder (default results/mcn_eval/<dataset>)")
    a, rest = ap.parse_known_args(argv)
    if rest[:1] == ["--"]:
        rest = rest[1:]
    out = Path(a.out) if a.out else ROOT / "results" / "mcn_eval" / a.dataset
    module = importlib.import_module(MODULES[a.dataset])
    t0 = time.perf_counter()
    res = module.main([str(out)] + (["--quick"] if a.quick else []) + rest)
    print(f"{a.dataset}: {time.perf_counter() - t0:.1f} s, results in {out}", file=sys.stderr)
    return res


if __name__ == "__main__":
    O.run_main(main)
