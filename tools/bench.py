"""Benchmarks: ``python tools/bench.py AREA [--json] [--quick]`` prints one JSON
object of figures measured in this run (AREA: engine, world, vision, zenoh, ratslam, mcn, lpmp, place, view).

Speed targets are measured here, never asserted in timed tests: the machines are
shared and noisy, so compare ratios measured in the same run."""
from __future__ import annotations

import argparse
import importlib
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

AREAS = {
    "engine": ["bench_engine"],
    "world": ["bench_world"],
    "vision": ["bench_vision_a", "bench_vision_b"],
    "zenoh": ["bench_zenoh"],
    "ratslam": ["bench_ratslam"],
    "mcn": ["bench_mcn"],
    "lpmp": ["bench_place"],
    "place": ["bench_place", "bench_context"],
    "view": ["bench_view"],
}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("area", choices=sorted(AREAS))
    ap.add_argument("--json", action="store_true", help="print JSON only (default: JSON too)")
    ap.add_argument("--quick", action="store_true", help="fewer repeats (a smoke run)")
    args = ap.parse_args(argv)
    out: dict = {"area": args.area, "quick": args.quick}
    for mod in AREAS[args.area]:
        try:
            m = importlib.import_module(mod)
        except ModuleNotFoundError as e:
            if e.name == mod:
                print(f"bench: {args.area}: module tools/{mod}.py is not there yet", file=sys.stderr)
                return 2
            raise
        out.update(m.run(quick=args.quick))
    print(json.dumps(out, indent=None if args.json else 1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
