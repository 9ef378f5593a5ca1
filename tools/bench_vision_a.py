"""Benchmark of the first half of the vision front end (gradient, DoG focus points,
log-polar views / rhotheta, gist profiles): ms per frame of each group at the
sizes of the project's data, and the whole LPMP front end on a 1500×240 panorama.

``run(quick=False) -> dict`` returns flat JSON-able figures; ``python
tools/bench_vision_a.py [--quick]`` prints them. Every figure is the median of
``repeats`` timed calls after one warm-up call (numba compilation excluded), on
one thread. ``load_average_1min`` records how busy the (shared) machine was.

``lpmp_frontend_ms_1500x240``: Deriche gradient (magnitude only: LPMP's sole
visual input, orientation off) → DoG focus points (N = 30) → 30 log-polar views
32×32 of radius 40 (Tab. 1, Fig. 9), on a synthetic 1500×240 panorama; target
≤ 5 ms on one core. ``lpmp_frontend_min_ms_1500x240`` is its best run.

Images: Nordland 64×32 and KITTI 1241×376 are real frames when the data is
present (``$NEUROSIM_DATA`` or ``../shared/data``), else random images of that
size; the 360×60 and 1500×240 panoramas are synthetic (a blocky scene with
texture). Colour groups get the grey frames replicated to RGB.
"""
from __future__ import annotations

import json
import os
import statistics
import sys
import time

import numpy as np

from groups.vision.focus import DogFocusPoints
from groups.vision.gist import AllProf, ProfCol, ProfGab, ProfLum
from groups.vision.gradient import DericheGradient, SobelGradient
from groups.vision.logpolar import LogPolarViews, RhoTheta
from neurosim.data import data_root
from neurosim.testing import make_group


def _group(cls, params, **inputs):
    """A group built and bound to ``inputs`` outside the runtime."""
    return make_group(cls, params, {r: [np.asarray(a)] for r, a in inputs.items()})


def _times_ms(fn, repeats: int) -> list[float]:
    fn()                                        # warm-up (compilation, caches)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(1e3 * (time.perf_counter() - t0))
    return ts


def _time_ms(fn, repeats: int) -> float:
    return statistics.median(_times_ms(fn, repeats))


def _frames() -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)

    def panorama(h, w):
        blocks = np.kron(rng.random((h // 10 + 1, w // 10 + 1)), np.ones((10, 10)))[:h, :w]
        return (0.8 * blocks + 0.2 * rng.random((h, w))).astype(np.float32)

    frames = {"64x32": rng.random((32, 64), dtype=np.float32),
              "360x60": panorama(60, 360),
              "1500x240": panorama(240, 1500),
              "1241x376": rng.random((376, 1241), dtype=np.float32)}
    root = data_root(required=False)
    if root is not None:
        try:
            from PIL import Image

            nord = root / "nordland" / "summer" / "images-01000.png"
            kitti = root / "kitti_excerpts" / "kitti_fx718_seq_first51" / "image_l" / "000000.png"
            if nord.exists():
                frames["64x32"] = np.asarray(Image.open(nord).convert("L"), np.float32) / 255.0
            if kitti.exists():
                frames["1241x376"] = np.asarray(Image.open(kitti).convert("L"), np.float32) / 255.0
        except Exception:               # a broken file must not stop the benchmark
            pass
    return frames


# LPMP settings per image size: Tab. 1 of the LPMP paper for the panoramas
# (Fig. 9: 1500×240; Fig. 12: 750×120, used for 360×60), scaled down for Nordland.
_LPMP = {
    "64x32": dict(alpha=1.0, sigma1=1.0, sigma2=2.0, size=5, radius=8.0, r_small=1.25, view=[16, 16],
                  border=4, inhibition=4.0, wrap=False),
    "360x60": dict(alpha=1.0, sigma1=1.0, sigma2=2.0, size=5, radius=20.0, r_small=3.0, view=[16, 16],
                   border=10, inhibition=10.0, wrap=True),
    "1500x240": dict(alpha=0.8, sigma1=3.0, sigma2=4.0, size=15, radius=40.0, r_small=6.25, view=[32, 32],
                     border=20, inhibition=20.0, wrap=True),
    "1241x376": dict(alpha=0.8, sigma1=3.0, sigma2=4.0, size=15, radius=40.0, r_small=6.25, view=[32, 32],
                     border=20, inhibition=20.0, wrap=False),
}


def run(quick: bool = False) -> dict:
    repeats = 5 if quick else 30
    n_points = 30
    res: dict = {"repeats": repeats, "n_points": n_points,
                 "load_average_1min": os.getloadavg()[0]}
    frames = _frames()
    for key, img in frames.items():
        s = _LPMP[key]
        rgb = np.ascontiguousarray(np.repeat(img[:, :, None], 3, axis=2))
        grad = _group(DericheGradient, {"alpha": s["alpha"], "wrap": s["wrap"], "orientation": False}, image=img)
        grad_o = _group(DericheGradient, {"alpha": s["alpha"], "wrap": s["wrap"]}, image=img)
        sobel = _group(SobelGradient, {"wrap": s["wrap"]}, image=img)
        grad.step()
        mag = grad.out["magnitude"]
        focus = _group(DogFocusPoints, {"sigma1": s["sigma1"], "sigma2": s["sigma2"], "size": s["size"],
                                        "n_points": n_points, "inhibition_radius": s["inhibition"],
                                        "border": s["border"], "wrap": s["wrap"]}, image=mag)
        focus.step()
        views = _group(LogPolarViews, {"radius": s["radius"], "r_small": s["r_small"], "size": s["view"],
                                       "wrap": s["wrap"]}, image=mag, points=focus.out["points"])
        rho = _group(RhoTheta, {"radius": min(64.0, s["radius"] * 1.6), "r_small": min(10.0, s["r_small"] * 1.6),
                                "wrap": s["wrap"]}, image=mag, points=focus.out["points"][:5])
        kappa = 4 if img.shape[1] >= 64 else 2
        gab = {"sigma": min(16.0, img.shape[0] / 4), "wavelength": min(32.0, img.shape[0] / 2)}
        res[f"deriche_gradient_ms_{key}"] = _time_ms(grad.step, repeats)
        res[f"deriche_gradient_with_orientation_ms_{key}"] = _time_ms(grad_o.step, repeats)
        res[f"sobel_gradient_ms_{key}"] = _time_ms(sobel.step, repeats)
        res[f"dog_focus_points_ms_{key}"] = _time_ms(lambda: _new_step(focus), repeats)
        res[f"focus_points_found_{key}"] = int(focus.out["count"][0])
        res[f"log_polar_views_{n_points}_ms_{key}"] = _time_ms(views.step, repeats)
        res[f"rhotheta_5_ms_{key}"] = _time_ms(rho.step, repeats)
        res[f"proflum_ms_{key}"] = _time_ms(_group(ProfLum, {"kappa": kappa}, image=img).step, repeats)
        res[f"profcol_ms_{key}"] = _time_ms(_group(ProfCol, {"kappa": kappa}, image=rgb).step, repeats)
        res[f"profgab_ms_{key}"] = _time_ms(_group(ProfGab, {"kappa": kappa, "wrap": s["wrap"], **gab},
                                                   image=img).step, repeats)
        res[f"allprof_ms_{key}"] = _time_ms(_group(AllProf, {"kappa": kappa, "wrap": s["wrap"], **gab},
                                                   image=rgb).step, repeats)
        if key == "1500x240":
            def frontend():
                grad.step()
                _new_step(focus)
                views.step()
            ts = _times_ms(frontend, 3 * repeats)
            res["lpmp_frontend_ms_1500x240"] = statistics.median(ts)
            # the best run: what an unloaded core gives (the machine is shared)
            res["lpmp_frontend_min_ms_1500x240"] = min(ts)
            res["lpmp_frontend_views_1500x240"] = int(focus.out["count"][0])
            res["lpmp_frontend_target_ms"] = 5.0
    return res


def _new_step(group):
    """Step a group as the first iteration of a new outer step (the focus group
    recomputes its points only then)."""
    group.step_index += 1
    group.step()


if __name__ == "__main__":
    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
