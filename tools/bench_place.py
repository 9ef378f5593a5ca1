"""Benchmarks of the LPMP place-cell groups (groups/place), for
``tools/bench.py lpmp``: ms per panorama of Pr, PrPh and EC-DG at Tab. 1 sizes
(../shared/papers/000_561db3bc90fe481a.txt: 32×32 views, 90 × 15 direction
cells, 20 focus points per panorama), and panoramas/s of the whole
``networks/lpmp.yaml`` on a 1500×240 synthetic route at the start and at the
end of a long run (a place learned every 4 panoramas), for the inner-scale
network (one focus point per iteration, keys ``lpmp_*``, run with ``prefetch``:
the robot, camera and gradient of step t+1 computed on a second thread while the
rest computes step t, the same numbers; ``lpmp_serial_*`` without it) and its batch form
``networks/lpmp_batch.yaml`` (keys ``lpmp_batch_*``; the same activities), and
the batch form with Pr's full landmark scan (``pruning: false``, keys
``lpmp_batch_fullscan_*``) to give the pruning's speed-up measured in the same run."""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import groups.place  # noqa: E402,F401
import groups.vision.focus  # noqa: E402,F401
import groups.vision.gradient  # noqa: E402,F401
import groups.vision.logpolar  # noqa: E402,F401
from groups.place import kernels as K  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402
from neurosim.testing import drive  # noqa: E402

POINTS = 20           # focus points per panorama
VIEW = 32 * 32        # Tab. 1 X_l × Y_l


def _median_ms(fn, repeats):
    fn()                                            # warm-up (numba compile excluded)
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return 1e3 * statistics.median(ts)


def group_costs(n_landmarks: int, n_places: int, repeats: int) -> dict:
    """ms per panorama (20 points) of Pr, PrPh and EC-DG with ``n_landmarks`` learned
    landmarks (and as many triplets) and ``n_places`` place cells."""
    rng = np.random.default_rng(0)
    view = rng.random(VIEW, dtype=np.float32).reshape(32, 32)
    protos = rng.random((n_landmarks, VIEW), dtype=np.float32)
    prs = {}
    for pruning in (True, False):
        h = drive("place.pr", {"pruning": pruning}, {"view": [view]}, size=n_landmarks,
                  links={"view": {"type": "one_to_all", "learning": "one_shot", "weights": {"init": "zeros"}}})
        h.group.inputs["view"][0].w[:] = protos
        h.group.active = n_landmarks
        prs[pruning] = h
    pr = prs[True]

    def stepper(g):
        def run():
            for _ in range(POINTS):
                g.step()
        return run

    l = pr.out["out"]
    th = K.ring_activity(1.0, 90, 0.33, "linear", 0, 2 * math.pi, True).astype(np.float32)
    ph = K.ring_activity(0.1, 15, 8.0, "linear", -0.5, 0.5, False).astype(np.float32)
    prph = drive("place.prph", {"stm": 4}, {"landmarks": [l], "azimuth": [th], "elevation": [ph]},
                 size=n_landmarks)
    g = prph.group
    g.a[:] = rng.integers(0, n_landmarks, n_landmarks)
    g.b[:] = rng.integers(0, 90, n_landmarks)
    g.c[:] = rng.integers(0, 15, n_landmarks)
    g.active = n_landmarks

    def run_prph():
        for _ in range(POINTS):
            g.step()
        g.step_index += 1

    m = rng.random(n_landmarks, dtype=np.float32)
    ec = drive("place.ec_dg", {"rho_l": 0.25}, {"in": [m]}, size=n_places,
               links={"in": {"type": "one_to_all", "weights": {"init": "zeros"},
                             "learning": {"rule": "binary_one_shot", "threshold": 0.999}}})
    w = ec.group.inputs["in"][0].w
    per = max(1, n_landmarks // n_places)
    for k in range(n_places):
        w[k, k * per:(k + 1) * per] = 1.0
    ec.group.active = n_places
    # random prototypes are the worst case of the pruned scan (all at the same distance: nothing pruned)
    return {"pr_ms": _median_ms(stepper(pr.group), repeats),
            "pr_fullscan_ms": _median_ms(stepper(prs[False].group), repeats),
            "prph_ms": _median_ms(run_prph, repeats), "ec_ms": _median_ms(ec.group.step, repeats)}


FRONT_END = ("robot", "camera", "gradient", "focus", "views")


def network_run(panoramas: int, period: int, network: str = "lpmp", prefix: str = "lpmp",
                extra: dict | None = None, prefetch: bool = False) -> dict:
    """panoramas/s of networks/lpmp.yaml (1500×240) back and forth on the campus line,
    learning a place every ``period`` panoramas; split by group at start and end
    (``*_ms_*_front_end``: the camera and vision groups, which are not LPMP's)."""
    n_places = panoramas // period + 8
    ov = {"world": "campus", "learn_steps": [], "places": n_places, **(extra or {}),
          "landmarks": n_places * POINTS + 64, "triplets": n_places * POINTS + 64,
          "groups.learn.params.period": period,
          "groups.robot.params.trajectory": "line", "groups.robot.params.step": 0.1,
          "groups.robot.params.repeat": 2 + panoramas // 250}
    net = build(load_spec(ROOT / "networks" / f"{network}.yaml", ov, record=[]), seed=0, prefetch=prefetch)
    window = min(100, max(10, panoramas // 10))
    for _ in range(3):
        net.step()                                   # warm-up (numba compile, calibration)

    def measure():
        net.reset_timings()
        t = time.perf_counter()
        net.run(window)                              # (run, not step: prefetching needs the horizon)
        dt = time.perf_counter() - t
        split = {k: 1e3 * v["total_s"] / window for k, v in net.timings().items() if "total_s" in v}
        return window / dt, split

    start, split0 = measure()
    net.run(max(0, panoramas - window - net.step_count))
    end, split1 = measure()
    out = {f"{prefix}_pano_per_s_start": start, f"{prefix}_pano_per_s_end": end,
           f"{prefix}_panoramas": int(net.step_count), f"{prefix}_places_learned": int(net.groups["ec"].active),
           f"{prefix}_landmarks_learned": int(net.groups["pr"].active),
           f"{prefix}_triplets_learned": int(net.groups["prph"].active)}
    for when, split in (("start", split0), ("end", split1)):
        for k, v in split.items():
            out[f"{prefix}_ms_{when}_{k.strip('[]').replace(' ', '_')}"] = v
        out[f"{prefix}_ms_{when}_front_end"] = sum(v for k, v in split.items() if k in FRONT_END)
    net.close()
    return out


def run(quick: bool = False) -> dict:
    out: dict = {}
    sizes = [(200, 10), (2000, 100)] if quick else [(200, 10), (2000, 100), (10000, 500)]
    for n_l, n_p in sizes:
        for k, v in group_costs(n_l, n_p, 3 if quick else 10).items():
            out[f"{k}_per_pano_{n_l}lm_{n_p}pc"] = v
    n = 200 if quick else 2000
    out.update(network_run(n, 4, prefetch=True))
    out.update(network_run(n, 4, prefix="lpmp_serial"))
    for when in ("start", "end"):
        out[f"lpmp_prefetch_speedup_{when}"] = (out[f"lpmp_pano_per_s_{when}"]
                                                / out[f"lpmp_serial_pano_per_s_{when}"])
    out.update(network_run(n, 4, "lpmp_batch", "lpmp_batch"))
    # the same batch network with the full landmark scan (the code before the pruning), same run
    out.update(network_run(n, 4, "lpmp_batch", "lpmp_batch_fullscan", {"groups.pr.params.pruning": False}))
    for when in ("start", "end"):
        out[f"lpmp_batch_pruning_speedup_{when}"] = (out[f"lpmp_batch_pano_per_s_{when}"]
                                                     / out[f"lpmp_batch_fullscan_pano_per_s_{when}"])
    return out


if __name__ == "__main__":
    import json
    print(json.dumps(run("--quick" in sys.argv), indent=1))
