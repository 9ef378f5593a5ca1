"""Occlusion robustness of the place cells with ρ_L (Fig. 12 of
../shared/papers/000_561db3bc90fe481a.txt) on the synthetic campus.

Five places learned every 5 m with the whole panorama; during the sweep back
along the 25 m line (every 10 cm), half of the panorama is occluded from the
middle of the sweep on. Tab. 1 Fig. 12 column (750×120, Gaussian g^ρ, ρ1 = 0.2,
ρ2 = 1, δ = 4), ρ_L = 1 (eq. 2) vs ρ_L = 0.25 (eq. 5). Writes results.json and
fig12.png.

    python scripts/lpmp_occlusion.py [--out DIR] [--quick]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import lpmp_common as C


def occlusion_measures(res: dict) -> dict:
    s, places, act = res["s"], res["places"], res["act"]
    cut = res["occlusion_s"]
    idx = [int(np.argmin(np.abs(s - d))) for d in places]
    occl = [k for k, d in enumerate(places) if d <= cut + 1e-9]
    free = [k for k in range(len(places)) if k not in occl]
    peaks = np.array([act[i, k] for k, i in enumerate(idx)])
    region = s <= cut + 1e-9
    nearest = np.argmin(np.abs(s[:, None] - places[None, :]), axis=1)
    winner = np.argmax(act, axis=1)
    return {"occluded_places": occl, "peak_occluded": float(peaks[occl].mean()),
            "peak_visible": float(peaks[free].mean()),
            "collapse_ratio": float(peaks[occl].mean() / max(peaks[free].mean(), 1e-9)),
            "winner_is_nearest_occluded": float(np.mean((winner == nearest)[region])),
            "winner_is_nearest_visible": float(np.mean((winner == nearest)[~region])),
            "max_activity_occluded": float(act[region].max(axis=1).mean())}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default results/lpmp_occlusion/)")
    ap.add_argument("--quick", action="store_true", help="3× coarser sweep (short run)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    out = C.out_dir(args.out, __file__)
    step = C.ENVS["campus"]["step"] * (3.0 if args.quick else 1.0)
    results, metrics = {}, {}
    t0 = time.perf_counter()
    for name, rho in (("rho_l_1", 1.0), ("rho_l_0.25", 0.25)):
        r = C.run_sweep("campus", "fig12", overrides={"rho_l": rho}, step=step, seed=args.seed, desc=name,
                        occlude_from_middle=True, occlusion=[0.0, 180.0])
        results[name] = r
        m = C.field_metrics(r)
        m.update(occlusion_measures(r))
        m["counts"] = r["counts"]
        m["settings"] = {"rho_l": rho, "step_m": step, "occlusion_deg": [0.0, 180.0], "tab1": "fig12"}
        metrics[name] = m
        print(f"{name:11s} peak occluded {m['peak_occluded']:.2f} visible {m['peak_visible']:.2f} "
              f"winner=nearest occluded {m['winner_is_nearest_occluded']:.2f} "
              f"visible {m['winner_is_nearest_visible']:.2f}")
    summary = {
        "rho_l_025_keeps_fields": metrics["rho_l_0.25"]["collapse_ratio"] > metrics["rho_l_1"]["collapse_ratio"],
        "collapse_ratio_rho1": metrics["rho_l_1"]["collapse_ratio"],
        "collapse_ratio_rho025": metrics["rho_l_0.25"]["collapse_ratio"],
        "seconds": time.perf_counter() - t0, "quick": args.quick,
    }
    C.write_json(out / "results.json", {"summary": summary, "runs": metrics,
                                        "curves": {k: {"s": r["s"], "places": r["places"], "act": r["act"],
                                                       "occlusion_s": r["occlusion_s"]}
                                                   for k, r in results.items()}})
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
    C.plot_fields(axes[0], results["rho_l_1"], "ρ_L = 1 (eq. 2): half the panorama occluded")
    C.plot_fields(axes[1], results["rho_l_0.25"], "ρ_L = 0.25 (eq. 5)")
    axes[1].legend(fontsize=7, loc="upper right")
    f.tight_layout()
    f.savefig(out / "fig12.png", dpi=110)
    plt.close(f)
    print("summary:", summary)
    print("wrote", out)
    return summary


if __name__ == "__main__":
    main()
