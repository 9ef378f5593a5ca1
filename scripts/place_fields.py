"""Place fields of the LPMP place cells along a line (Figs. 9, 11, 12 of
../shared/papers/000_561db3bc90fe481a.txt) on the synthetic world, or place
recognition on the Nordland frames (``--dataset nordland``).

Five aligned places are learned, then the robot sweeps the line and the 5
place cells are recorded:

- Fig. 9: strict (WTA) vs soft competition, indoors (``room``: places every
  60 cm, sweep every 2 cm over 4.8 m);
- Fig. 11: outdoors (``campus``: places every 5 m, sweep every 10 cm over
  25 m), without and with the extended STM (δ = 4);
- Fig. 12: half the panorama occluded from the middle of the sweep on, ρ_L = 1
  (eq. 2) vs 0.25 (eq. 5), Tab. 1 Fig. 12 column.

Per curve: peak activity at each learned place, field width at half height
(above the curve's minimum) and at half maximum, overlap of neighbouring
fields, fraction of sweep positions whose winner is the nearest place. Prints
the verdict of the paper's claims (``verdict.py``; the per-run lines go to
stderr) and writes results.json and fig9.png, fig11.png, fig12.png into
``--out``.

Outdoor field size (Fig. 11, sect. 2.3: "a useful diameter of about 25 m").
On the synthetic campus the half-height widths stay ~1.5–2.5 m (indoors ~0.7 m,
so outdoor fields are wider, as the paper predicts, but not 25 m). The cause
is the synthetic world and its views, not a parameter of the model: the
fraction of a cell's learned triplets found again falls from ~0.7 at the
place to ~0.35 three metres away (the 20 focus points land on the salient
near objects — lamp posts 2.5 m from the line, benches, trees — whose
log-polar views change within a few metres), so P_k has a sharp peak over a
broad low plateau. Removing every object within 7 m of the line widens the
fields only to ~2–3 m; more interpretations (W = 20, i.e. W/N_L = 20 %), a lower
RT (0.5) or a wider ρ1 (1.0) raise the plateau (width at half max 4–10 m) but
not the half-height width. Tab. 1 values are kept; ``useful_diameter_m`` (the
extent where the cell stays above its minimum by 10 % of its range, our reading
of the paper's phrase) is reported next to the half-height width.

``--dataset nordland`` runs scripts/lpmp_nordland.py (a place every N summer
frames, the winter traverse read; recall@1 within ±2 frames, precision–recall);
its options follow (``--every``, ``--fov``, …).

    python scripts/place_fields.py [--out DIR] [--quick] [--figs 9,11,12]
    python scripts/place_fields.py --dataset nordland [--out DIR] [--quick] [...]
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import lpmp_common as C
import verdict as V

#: the sweeps of each figure: name → (environment, Tab. 1 column, overrides, occluded)
RUNS = {
    "9": {"fig9_strict": ("room", "fig9", {"competition": "wta"}, False),
          "fig9_soft": ("room", "fig9", {"competition": "soft"}, False)},
    "11": {"fig11_no_stm": ("campus", "fig11", {"stm": 0}, False),
           "fig11_stm": ("campus", "fig11", {"stm": 4}, False)},
    "12": {"fig12_rho_l_1": ("campus", "fig12", {"rho_l": 1.0}, True),
           "fig12_rho_l_0.25": ("campus", "fig12", {"rho_l": 0.25}, True)},
}
PANELS = {
    "fig9": ("fig9_strict", "fig9_soft", "strict competition, WTA", "soft competition (4 interpretations)"),
    "fig11": ("fig11_no_stm", "fig11_stm", "no extended STM, δ = 0", "extended STM (δ = 4)"),
    "fig12": ("fig12_rho_l_1", "fig12_rho_l_0.25", "ρ_L = 1 (eq. 2): half the panorama occluded",
              "ρ_L = 0.25 (eq. 5)"),
}


def occlusion_measures(res: dict) -> dict:
    """Fig. 12: mean peak of the places learned in the occluded part of the sweep
    over that of the visible part (the collapse ratio), and winners per part."""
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


def summarise(metrics: dict) -> dict:
    """The paper's qualitative claims, on the runs that were made."""
    mean = lambda v: float(np.mean(v))  # noqa: E731
    out = {}
    if "fig9_soft" in metrics:
        s, w = metrics["fig9_soft"], metrics["fig9_strict"]
        out["soft_widens_fields"] = mean(s["width_half_height_m"]) > mean(w["width_half_height_m"])
        out["soft_overlaps_fields"] = mean(s["overlap_m"]) > mean(w["overlap_m"])
    if "fig11_stm" in metrics:
        s, n = metrics["fig11_stm"], metrics["fig11_no_stm"]
        out["stm_raises_peaks"] = mean(s["peak_at_place"]) > mean(n["peak_at_place"])
        out["stm_smooths_fields"] = s["roughness"] < n["roughness"]
        out["outdoor_field_width_half_height_m"] = mean(s["width_half_height_m"])
        out["outdoor_useful_diameter_m"] = mean(s["useful_diameter_m"])
    if "fig11_stm" in metrics and "fig9_soft" in metrics:
        out["outdoor_wider_than_indoor"] = (mean(metrics["fig11_stm"]["width_half_height_m"])
                                            > mean(metrics["fig9_soft"]["width_half_height_m"]))
        out["indoor_field_width_half_height_m"] = mean(metrics["fig9_soft"]["width_half_height_m"])
    if "fig12_rho_l_0.25" in metrics:
        a, b = metrics["fig12_rho_l_1"], metrics["fig12_rho_l_0.25"]
        out["rho_l_025_keeps_fields"] = b["collapse_ratio"] > a["collapse_ratio"]
        out["collapse_ratio_rho1"] = a["collapse_ratio"]
        out["collapse_ratio_rho025"] = b["collapse_ratio"]
    return out


#: Fig. 12: "collapsed" fields — the places learned in the occluded part peak below half
#: the visible ones' (our reading); fields that "do not collapse" keep at least 80 % of it
COLLAPSED, KEPT = 0.5, 0.8
#: Fig. 11: the useful diameter "of about 25 m", held within 20 %
DIAMETER_M, DIAMETER_TOLERANCE = 25.0, 0.2


def claims(metrics: dict) -> list:
    """The claims of ../shared/papers/000_561db3bc90fe481a.txt Figs. 9, 11, 12 on
    the runs that were made: each a number of this run against the paper's
    value or against the run the paper contrasts it with."""
    mean = lambda v: float(np.mean(v))  # noqa: E731
    P = V.PAPERS["lpmp"]
    out = []
    if "fig9_soft" in metrics:
        s, w = metrics["fig9_soft"], metrics["fig9_strict"]
        out += [
            V.Claim("Fig. 9 field width at half height, soft vs strict", mean(s["width_half_height_m"]), "m",
                    V.HIGHER, V.better_than(mean(w["width_half_height_m"]), V.HIGHER, "strict competition, WTA"),
                    '"generalization expressed by place field extent and overlap is largely increased by using a '
                    'soft competition"', P, "sect. 4, Fig. 9"),
            V.Claim("Fig. 9 overlap of neighbouring fields, soft vs strict", mean(s["overlap_m"]), "m", V.HIGHER,
                    V.better_than(mean(w["overlap_m"]), V.HIGHER, "strict competition, WTA"),
                    "soft competition makes the fields overlap", P, "sect. 4, Fig. 9"),
            V.Claim("Fig. 9 overlap of neighbouring fields, strict", mean(w["overlap_m"]), "m", V.HIGHER,
                    V.at_most(0.0, "none"), '"using a strict competition prevents place fields from overlapping"',
                    P, "sect. 4, Fig. 9"),
            V.Claim("Fig. 9 learned places whose own cell wins there, soft", int(sum(s["is_max_at_own_place"])),
                    "", V.HIGHER, V.at_least(len(s["is_max_at_own_place"]), "all the learned places"),
                    "the cell of a place responds most at that place: the learned places pave the line",
                    P, "sect. 2.3, Fig. 9"),
        ]
    if "fig11_stm" in metrics:
        s, n = metrics["fig11_stm"], metrics["fig11_no_stm"]
        out += [
            V.Claim("Fig. 11 peak at the learned places, STM vs none", mean(s["peak_at_place"]), "", V.HIGHER,
                    V.better_than(mean(n["peak_at_place"]), V.HIGHER, "no extended STM, δ = 0"),
                    "without the STM even at a learned place the activity can be very low", P, "sect. 5, Fig. 11"),
            V.Claim("Fig. 11 roughness of the fields, STM vs none", s["roughness"], "", V.LOWER,
                    V.better_than(n["roughness"], V.LOWER, "no extended STM, δ = 0"),
                    "unstable fields without the STM, robust ones with it", P, "sect. 5, Fig. 11"),
            V.Claim("Fig. 11 useful diameter outdoors (STM)", mean(s["useful_diameter_m"]), "m", V.HIGHER,
                    V.within(DIAMETER_M, DIAMETER_TOLERANCE, "paper"),
                    '"the useful diameter of the place fields is about 25 m"', P, "sect. 2.3, Fig. 11"),
        ]
    if "fig11_stm" in metrics and "fig9_soft" in metrics:
        out.append(V.Claim("field width at half height, outdoors vs indoors",
                           mean(metrics["fig11_stm"]["width_half_height_m"]), "m", V.HIGHER,
                           V.better_than(mean(metrics["fig9_soft"]["width_half_height_m"]), V.HIGHER,
                                         "indoors, Fig. 9 soft"),
                           '"in an outdoor environment, the place field are really larger than in an indoor '
                           'environment"', P, "sect. 2.3"))
    if "fig12_rho_l_0.25" in metrics:
        a, b = metrics["fig12_rho_l_1"], metrics["fig12_rho_l_0.25"]
        out += [
            V.Claim("Fig. 12 occluded/visible peak ratio, ρ_L = 1", a["collapse_ratio"], "", V.HIGHER,
                    V.at_most(COLLAPSED, "collapsed: below half"),
                    '"collapsed place fields as soon as the visual field is occluded"', P, "sect. 6, Fig. 12"),
            V.Claim("Fig. 12 occluded/visible peak ratio, ρ_L = 0.25", b["collapse_ratio"], "", V.HIGHER,
                    V.at_least(KEPT, "kept: 80 % or more"),
                    '"the PC activities do not collapse as long as this ratio of landmark can be integrated"', P,
                    "sect. 6, Fig. 12"),
        ]
    return out


def main(argv=None):
    argv = list(sys.argv[1:] if argv is None else argv)
    # --dataset nordland hands the other options to lpmp_nordland.py, whose options differ
    pick = argparse.ArgumentParser(add_help=False)
    pick.add_argument("--dataset", default="synthetic")
    known, rest = pick.parse_known_args(argv)
    if known.dataset == "nordland":
        import lpmp_nordland
        return lpmp_nordland.main(rest)
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0].replace("\n", " "))
    ap.add_argument("--dataset", choices=("synthetic", "nordland"), default="synthetic",
                    help="synthetic: the place fields of Figs. 9, 11, 12 (default); nordland: place "
                         "recognition on the Nordland frames, with the options of scripts/lpmp_nordland.py "
                         "(--dataset nordland --help lists them)")
    ap.add_argument("--out", default=None, help="output folder (default results/place_fields/)")
    ap.add_argument("--quick", action="store_true", help="3× coarser sweeps (a short run)")
    ap.add_argument("--figs", default="9,11,12", help="which figures, e.g. 9,11")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    figs = [f.strip() for f in args.figs.split(",") if f.strip()]
    bad = [f for f in figs if f not in RUNS]
    if bad:
        ap.error(f"--figs: unknown figure(s) {bad}; expected some of {sorted(RUNS)}")
    out = C.out_dir(args.out, __file__)
    coarse = 3.0 if args.quick else 1.0
    results, metrics = {}, {}
    t0 = time.perf_counter()
    for fig in figs:
        for name, (env, tab, ov, occluded) in RUNS[fig].items():
            t = time.perf_counter()
            step = C.ENVS[env]["step"] * coarse
            r = C.run_sweep(env, tab, overrides=ov, step=step, seed=args.seed, desc=name,
                            occlude_from_middle=occluded, occlusion=[0.0, 180.0] if occluded else None)
            results[name] = r
            m = C.field_metrics(r)
            if occluded:
                m.update(occlusion_measures(r))
            m["counts"] = r["counts"]
            m["seconds"] = time.perf_counter() - t
            m["settings"] = {"env": env, "tab1": tab, **ov, "step_m": step,
                             **({"occlusion_deg": [0.0, 180.0]} if occluded else {})}
            metrics[name] = m
            line = (f"{name:17s} peak@place {[round(v, 2) for v in m['peak_at_place']]} "
                    f"width½ {[round(v, 1) for v in m['width_half_height_m']]} m "
                    f"useful {[round(v, 1) for v in m['useful_diameter_m']]} m "
                    f"overlap {[round(v, 2) for v in m['overlap_m']]} m winner=nearest {m['winner_is_nearest']:.2f}")
            if occluded:
                line += f" collapse ratio {m['collapse_ratio']:.2f}"
            print(line, file=sys.stderr, flush=True)
    summary = summarise(metrics)
    summary.update(seconds=time.perf_counter() - t0, quick=args.quick, figs=figs)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    for fig, (left, right, lt, rt) in PANELS.items():
        if left not in results:
            continue
        f, axes = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
        C.plot_fields(axes[0], results[left], lt)
        C.plot_fields(axes[1], results[right], rt)
        axes[1].legend(fontsize=7, loc="upper right")
        env = RUNS[fig[3:]][left][0]
        f.suptitle(f"{fig}: {results[left]['act'].shape[0]} positions, synthetic {env}", fontsize=10)
        f.tight_layout()
        f.savefig(out / f"{fig}.png", dpi=110)
        plt.close(f)
    sweeps = {k: {"world": C.ENVS[m["settings"]["env"]]["world"],
                  "line_m": [list(p) for p in C.ENVS[m["settings"]["env"]]["line"]],
                  "places_m": C.ENVS[m["settings"]["env"]]["places"], "step_m": m["settings"]["step_m"],
                  "positions": int(len(results[k]["s"]))} for k, m in metrics.items()}
    V.report(out, __file__, claims(metrics),
             {"summary": summary, "runs": metrics,
              "curves": {k: {"s": r["s"], "places": r["places"], "act": r["act"], "occlusion_s": r["occlusion_s"]}
                         for k, r in results.items()}},
             args, {"dataset": "synthetic", "sweeps": sweeps},
             f"verdict of place_fields.py (Figs. {', '.join(figs)}, synthetic world{', quick' if args.quick else ''})")
    return summary


if __name__ == "__main__":
    main()
