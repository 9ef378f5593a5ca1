"""Place fields along a line: strict vs soft competition indoors (Fig. 9) and
outdoor fields without / with the extended STM (Fig. 11) of
../shared/papers/000_561db3bc90fe481a.txt, on the synthetic world.

Five aligned places are learned (room: every 60 cm; campus: every 5 m), then
the robot sweeps the line (every 2 cm over 4.8 m; every 10 cm over 25 m) and
the 5 place cells are recorded. Writes results.json and fig9.png / fig11.png.

    python scripts/lpmp_place_fields.py [--out DIR] [--quick]
"""
from __future__ import annotations

import argparse
import time

import lpmp_common as C


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default results/lpmp_place_fields/)")
    ap.add_argument("--quick", action="store_true", help="3× coarser sweeps (short run)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    out = C.out_dir(args.out, __file__)
    coarse = 3.0 if args.quick else 1.0
    runs = {
        "fig9_strict": ("room", "fig9", {"competition": "wta"}),
        "fig9_soft": ("room", "fig9", {"competition": "soft"}),
        "fig11_no_stm": ("campus", "fig11", {"stm": 0}),
        "fig11_stm": ("campus", "fig11", {"stm": 4}),
    }
    results, metrics = {}, {}
    t0 = time.perf_counter()
    for name, (env, fig, ov) in runs.items():
        t = time.perf_counter()
        r = C.run_sweep(env, fig, overrides=ov, step=C.ENVS[env]["step"] * coarse, seed=args.seed, desc=name)
        results[name] = r
        metrics[name] = C.field_metrics(r)
        metrics[name]["counts"] = r["counts"]
        metrics[name]["seconds"] = time.perf_counter() - t
        metrics[name]["settings"] = {"env": env, "tab1": fig, **ov, "step_m": C.ENVS[env]["step"] * coarse}
        m = metrics[name]
        print(f"{name:14s} peak@place {[round(v, 2) for v in m['peak_at_place']]} "
              f"width½ {[round(v, 2) for v in m['width_half_height_m']]} m "
              f"overlap {[round(v, 2) for v in m['overlap_m']]} m winner=nearest {m['winner_is_nearest']:.2f}")
    mean = lambda v: sum(v) / len(v)  # noqa: E731
    summary = {
        "soft_widens_fields": mean(metrics["fig9_soft"]["width_half_height_m"])
        > mean(metrics["fig9_strict"]["width_half_height_m"]),
        "soft_overlaps_fields": mean(metrics["fig9_soft"]["overlap_m"]) > mean(metrics["fig9_strict"]["overlap_m"]),
        "stm_raises_peaks": mean(metrics["fig11_stm"]["peak_at_place"]) > mean(metrics["fig11_no_stm"]["peak_at_place"]),
        "stm_smooths_fields": metrics["fig11_stm"]["roughness"] < metrics["fig11_no_stm"]["roughness"],
        "outdoor_wider_than_indoor": mean(metrics["fig11_stm"]["width_half_height_m"])
        > mean(metrics["fig9_soft"]["width_half_height_m"]),
        "seconds": time.perf_counter() - t0,
        "quick": args.quick,
    }
    C.write_json(out / "results.json", {"summary": summary, "runs": metrics,
                                        "curves": {k: {"s": r["s"], "places": r["places"], "act": r["act"]}
                                                   for k, r in results.items()}})
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for fig, (left, right, lt, rt) in {"fig9": ("fig9_strict", "fig9_soft", "strict competition (WTA)",
                                                "soft competition (4 interpretations)"),
                                       "fig11": ("fig11_no_stm", "fig11_stm", "no extended STM (δ = 0)",
                                                 "extended STM (δ = 4)")}.items():
        f, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
        C.plot_fields(axes[0], results[left], lt)
        C.plot_fields(axes[1], results[right], rt)
        axes[1].legend(fontsize=7, loc="upper right")
        f.suptitle(f"{fig}: {results[left]['act'].shape[0]} positions, synthetic "
                   f"{'room' if fig == 'fig9' else 'campus'}", fontsize=10)
        f.tight_layout()
        f.savefig(out / f"{fig}.png", dpi=110)
        plt.close(f)
    print("summary:", summary)
    print("wrote", out)
    return summary


if __name__ == "__main__":
    main()
