"""Benchmark of the context-based place cells (networks/cxt_lp.yaml,
../shared/papers/002_6d8cf0c345f63bc2.txt), for ``tools/bench.py place``:
panoramas/s of Cxt_LP on a 1500×240 synthetic route (the campus line driven
back and forth every 10 cm, live rendering) at the start and at the end of a long
run (a place learned every 4 panoramas: 2,000 panoramas → 500 places, 3,500 gist
signatures, ~8,000 landmarks). Each panorama is 7 camera images (the exploration
protocol, sect. V-A) and learns with them.

Start and end are measured under the same load: after the long run, a fresh
network (the start) and the long-run one (the end) are timed in alternating
windows of ``chunk`` panoramas, so that a change of the machine's load between
the two does not show as a change of cost. The rates are those of a long run:
each window is timed from the end of its first panorama to the end of its last
(a run starts with the prefetch pipeline empty — its first panorama's sources
cannot have been computed ahead — which a user's single long run pays once, and
which alternating short windows would pay every ``chunk`` panoramas: one
panorama's sources unoverlapped in ten). Keys:

- ``cxt_lp_pano_per_s_start`` / ``_end``: whole network, live rendering included,
  run with ``prefetch`` (the robot, the camera, the cut into images and the
  Deriche gradient of step t+1 on a second thread while the main thread computes
  the gist descriptors, ``place.cxt_gist_views``, and the rest of step t; the same
  numbers);
  ``cxt_lp_serial_*`` the same without it;
- ``cxt_lp_serial_model_pano_per_s_start`` / ``_end``: the serial windows without the
  world render (the ``camera`` group's time subtracted — the model's own cost);
- ``cxt_lp_ms_start_<group>`` / ``cxt_lp_ms_end_<group>``: per-group ms per panorama;
- ``cxt_lp_landmarks_evaluated_per_pano_*``, ``cxt_lp_gists_evaluated_per_pano_*``:
  the work counters (independent of the load) — bounded by N_cxt and the fan-out.

``python tools/bench_context.py [--quick]`` (quick: 200 panoramas, 50 places)."""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import groups  # noqa: E402,F401
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402


def _build(network, panoramas, period, n_views, prefetch):
    n_places = panoramas // period + 8
    ov = {"world": "campus", "vigilance": 0.0, "places": n_places, "contexts": n_places,
          "gists": n_places * n_views + 64, "landmarks": n_places * n_views * 5 + 64, "n_views": n_views,
          "groups.learn.params.period": period,
          "groups.robot.params.trajectory": "line", "groups.robot.params.step": 0.1,
          "groups.robot.params.repeat": 2 + panoramas // 250}
    return build(load_spec(ROOT / "networks" / f"{network}.yaml", ov, record=[]), seed=0, prefetch=prefetch)


class _Window:
    """Accumulated time, per-group time and work counters over timed panoramas."""

    def __init__(self):
        self.n = 0
        self.n_timed = 0      # panoramas in dt (each window's first one excluded)
        self.dt = 0.0
        self.split: dict = {}
        self.ev_l = 0.0
        self.ev_g = 0.0
        self.ev_p = 0.0

    def run(self, net, steps):
        net.reset_timings()
        ends = []

        def on_step(net):
            self._count(net)
            ends.append(time.perf_counter())
        net.run(steps, on_step=on_step)       # (run, not step: prefetching needs the horizon)
        self.dt += ends[-1] - ends[0]         # the steady state: from the end of the first panorama
        self.n_timed += steps - 1
        self.n += steps
        for k, v in net.timings().items():
            if "total_s" in v:
                self.split[k] = self.split.get(k, 0.0) + v["total_s"]

    def _count(self, net):
        self.ev_l += float(net.groups["landmarks"].out["evaluated"][0])
        self.ev_p += float(net.groups["places"].out["evaluated"][0])
        if "gist" in net.groups:
            self.ev_g += float(net.groups["gist"].out["evaluated"][0])

    def ms(self):
        return {k.strip("[]").replace(" ", "_"): 1e3 * v / self.n for k, v in self.split.items()}


def network_run(panoramas: int, period: int, network: str = "cxt_lp", prefix: str = "cxt_lp",
                n_views: int = 7, chunk: int = 10, rounds: int = 8, prefetch: bool = True) -> dict:
    window = chunk * rounds
    late = _build(network, panoramas, period, n_views, prefetch)
    late.run(max(0, panoramas - window))
    fresh = _build(network, panoramas, period, n_views, prefetch)
    fresh.run(3)                                         # numba dispatch, first allocations
    start, end = _Window(), _Window()
    for _ in range(rounds):                              # alternate: the same load for both
        start.run(fresh, chunk)
        end.run(late, chunk)
    out = {}
    for tag, w in (("start", start), ("end", end)):
        ms = w.ms()
        cam = ms.get("camera", 0.0)
        out[f"{prefix}_pano_per_s_{tag}"] = w.n_timed / w.dt
        if not prefetch:   # (with prefetch the camera runs on the other thread: nothing to subtract)
            out[f"{prefix}_model_pano_per_s_{tag}"] = w.n_timed / max(w.dt - 1e-3 * cam * w.n_timed, 1e-9)
        out[f"{prefix}_landmarks_evaluated_per_pano_{tag}"] = w.ev_l / w.n
        out[f"{prefix}_gists_evaluated_per_pano_{tag}"] = w.ev_g / w.n
        out[f"{prefix}_places_evaluated_per_pano_{tag}"] = w.ev_p / w.n
        for k, v in ms.items():
            out[f"{prefix}_ms_{tag}_{k}"] = v
    g = late.groups
    out.update({f"{prefix}_end_over_start": out[f"{prefix}_pano_per_s_end"] / out[f"{prefix}_pano_per_s_start"],

                f"{prefix}_panoramas": int(late.step_count), f"{prefix}_places_learned": int(g["places"].active),
                f"{prefix}_places_learned_at_start": int(fresh.groups["places"].active),
                f"{prefix}_landmarks_learned": int(g["landmarks"].active),
                f"{prefix}_gists_learned": int(g["gist"].active) if "gist" in g else 0})
    if not prefetch:
        out[f"{prefix}_model_end_over_start"] = (out[f"{prefix}_model_pano_per_s_end"]
                                                 / out[f"{prefix}_model_pano_per_s_start"])
    fresh.close()
    late.close()
    return out


def run(quick: bool = False) -> dict:
    n, rounds = (200, 4) if quick else (2000, 8)
    out = network_run(n, 4, rounds=rounds)
    out.update(network_run(n, 4, prefix="cxt_lp_serial", rounds=rounds, prefetch=False))
    for tag in ("start", "end"):
        out[f"cxt_lp_prefetch_speedup_{tag}"] = out[f"cxt_lp_pano_per_s_{tag}"] / out[f"cxt_lp_serial_pano_per_s_{tag}"]
    return out


if __name__ == "__main__":
    import json
    print(json.dumps(run("--quick" in sys.argv), indent=1))
