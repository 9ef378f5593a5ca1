"""Benchmark of the context-based place cells (networks/cxt_lp.yaml,
../shared/papers/002_6d8cf0c345f63bc2.txt), for ``tools/bench.py place``:
panoramas/s of Cxt_LP on a 1500×240 synthetic route at the start and at the end
of a long run (a place learned every 4 panoramas), measured as
``tools/bench_place.py`` measures LPMP (same window, same warm-up, same route:
the campus line driven back and forth every 10 cm). Each panorama is 7 camera
images (the exploration protocol, sect. V-A) and learns with them.

Keys: ``cxt_lp_pano_per_s_start`` / ``_end``, the learned counts, and the
landmarks computed per panorama at the start and the end (``evaluated``: the
constant-cost claim in work, independent of the machine's load)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import groups  # noqa: E402,F401
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402


def network_run(panoramas: int, period: int, network: str = "cxt_lp", prefix: str = "cxt_lp",
                n_views: int = 7) -> dict:
    n_places = panoramas // period + 8
    ov = {"world": "campus", "vigilance": 0.0, "places": n_places, "contexts": n_places,
          "gists": n_places * n_views + 64, "landmarks": n_places * n_views * 5 + 64, "n_views": n_views,
          "groups.learn.params.period": period,
          "groups.robot.params.trajectory": "line", "groups.robot.params.step": 0.1,
          "groups.robot.params.repeat": 2 + panoramas // 250}
    net = build(load_spec(ROOT / "networks" / f"{network}.yaml", ov, record=[]), seed=0)
    window = min(100, max(10, panoramas // 10))
    for _ in range(3):
        net.step()

    def measure():
        net.reset_timings()
        ev = 0.0
        t = time.perf_counter()
        for _ in range(window):
            net.step()
            ev += float(net.groups["landmarks"].out["evaluated"][0])
        dt = time.perf_counter() - t
        split = {k: 1e3 * v["total_s"] / window for k, v in net.timings().items() if "total_s" in v}
        return window / dt, split, ev / window

    start, split0, ev0 = measure()
    while net.step_count < panoramas - window:
        net.step()
    end, split1, ev1 = measure()
    g = net.groups
    out = {f"{prefix}_pano_per_s_start": start, f"{prefix}_pano_per_s_end": end,
           f"{prefix}_panoramas": int(net.step_count), f"{prefix}_places_learned": int(g["places"].active),
           f"{prefix}_landmarks_learned": int(g["landmarks"].active),
           f"{prefix}_gists_learned": int(g["gist"].active) if "gist" in g else 0,
           f"{prefix}_landmarks_evaluated_per_pano_start": ev0,
           f"{prefix}_landmarks_evaluated_per_pano_end": ev1}
    for k, v in split0.items():
        out[f"{prefix}_ms_start_{k.strip('[]').replace(' ', '_')}"] = v
    for k, v in split1.items():
        out[f"{prefix}_ms_end_{k.strip('[]').replace(' ', '_')}"] = v
    net.close()
    return out


def run(quick: bool = False) -> dict:
    return network_run(200 if quick else 2000, 4)


if __name__ == "__main__":
    import json
    print(json.dumps(run("--quick" in sys.argv), indent=1))
