"""Benchmark of the synthetic world: panoramas per second on one core.

``run(quick)`` returns a flat dict of figures; ``python tools/bench.py world --json``
prints them. Targets (issue 3): ``pano_per_s_360x60`` >= 500 and
``pano_per_s_1500x240`` >= 100 (grey, the built-in ``room``, one thread).

Each figure: renders along the room's line sweep (the camera moves, as in a
place-field experiment), after a warm-up call (numba compilation excluded),
timed with ``time.perf_counter``, median over repeats of a batch.
"""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _poses(world, n):
    """``n`` poses along the world's 'line' route (or around its start)."""
    import numpy as np
    if "line" in world.routes:
        (x0, y0), (x1, y1) = world.routes["line"].points[0], world.routes["line"].points[-1]
    else:
        x0, y0, _ = world.start
        x1, y1 = x0 + 1.0, y0
    t = np.linspace(0, 1, n)
    th = np.linspace(0, 2 * math.pi, n, endpoint=False)
    return [(x0 + (x1 - x0) * a, y0 + (y1 - y0) * a, b) for a, b in zip(t, th)]


def _rate(fn, poses, repeats: int) -> float:
    fn(*poses[0])                                        # warm-up (compilation, caches)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for p in poses:
            fn(*p)
        times.append((time.perf_counter() - t0) / len(poses))
    return 1.0 / statistics.median(times)


def run(quick: bool = False) -> dict:
    from groups.io.world.description import load_world
    from groups.io.world.render import Renderer
    from groups.io.world.scene import build_scene, get_scene

    repeats = 3 if quick else 9
    out: dict = {}
    cases = [("room", False, 360, 60, ""), ("room", False, 1500, 240, ""),
             ("room", True, 360, 60, "_rgb"), ("room", True, 1500, 240, "_rgb"),
             ("campus", False, 360, 60, "_campus"), ("campus", False, 1500, 240, "_campus"),
             ("corridor", False, 360, 60, "_corridor"), ("corridor", False, 1500, 240, "_corridor")]
    if quick:
        cases = cases[:4]
    for name, colour, w, h, tag in cases:
        world = load_world(name)
        r = Renderer(get_scene(world, colour), w, h)
        r.set_time(0.0)
        img = r.new_image()
        n = 200 if w * h <= 360 * 60 else 30
        poses = _poses(world, n if not quick else n // 4)
        out[f"pano_per_s_{w}x{h}{tag}"] = round(_rate(lambda x, y, th: r.render(x, y, th, img), poses, repeats), 1)

    # the whole group step (compass, azimuths, distractors) at the paper's 1500 x 240
    from neurosim.testing import drive
    hpano = drive("io.panorama", {"world": "campus", "width": 1500, "height": 240})
    group_rate = _rate(lambda: hpano.step(), [()] * (10 if quick else 30), repeats)
    out["group_step_per_s_1500x240_campus"] = round(group_rate, 1)

    t0 = time.perf_counter()
    build_scene(load_world("campus"), colour=True)
    out["scene_build_s_campus_rgb"] = round(time.perf_counter() - t0, 3)
    return out


if __name__ == "__main__":  # pragma: no cover
    import json
    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
