"""LPMP place cells on the Nordland railway frames (summer → winter).

A place is learned every N frames of the summer traverse; the winter traverse
is then read and each frame's place cells recorded. Ground truth: frame k of
summer is the same place as frame k of winter; a match counts within ±2
frames. Azimuth = the column position relative to the direction of travel
(the GPS course), i.e. the column bearing of a forward camera of ``--fov``
degrees: the train has the same course at the same place in both seasons, so
adding the course itself would rotate both constellations alike; elevation
from the row. Reports recall@1, the precision–recall
curve of the best place cell's activity (AUC, max F1), prints the verdict
(``verdict.py``) and writes results.json + nordland_pr.png.

Front end scaled to the frames (Tab. 1 Fig. 12 column shrunk: 8×8 views of
radius 6 px, 8 focus points, DoG σ 1/2 px); ρ_L = 0.25 was chosen among six
variants (RT, ρ_L, view radius, interpretations, g^ρ) on frames 100–400 (RT
stayed networks/lpmp.yaml's 0.7, calibrated on the synthetic room). Those
frames are therefore the calibration range (``--calibrate``, default 100:400)
and the figures are reported on a disjoint test range (``--test``, default
400: to the end; ``--quick``: the first 300 of each, 100:400 and 400:700); a
test range overlapping 100:400 is refused (one line, exit 2), whatever
``--calibrate`` says, since the fixed values were tuned there. ρ_L itself is re-chosen in every
run on the calibration range among ``--choose-rho-l`` (default 0.25 0.5 1.0:
the highest recall@1 of the one protocol below; measured on 100:400 in the
quick run: 0.167, 0.123, 0.116, so 0.25 as before) and the test range is
reported with it; ``--choose-rho-l 0.25`` keeps it fixed.

The network is networks/lpmp.yaml with the synthetic robot and camera
replaced by io.nordland and the front end scaled to the 64×32 frames (the
variant is written to the output folder as lpmp_nordland.yaml).

Beside the result, on the same frames and in one protocol (``neurosim.eval``:
±2 frames, dark frames — mean ≤ 25 of 255 — skipped as queries and as
database entries): the single patch-normalised image compared by SAD and the
10-frame SeqSLAM-style sequence sum, against the same database (the summer
frames where places were learned; the sequences run over the frames between),
with the place cells scored the same way (``same_protocol``).

    python scripts/lpmp_nordland.py [--out DIR] [--quick] [--every N] [--calibrate A:B] [--test C:D]
                                    [--frames N] [--choose-rho-l V …] [--data-root DIR]

``--test`` selects the frames C:D of each season every figure is reported on
(``--range`` is its alias, ``--start S`` the older form of ``--test S:``;
``--frames N``: its first N frames); ``--calibrate`` the frames the tuned values
are chosen on. Both are printed and written to results.json.
"""
from __future__ import annotations

import sys
import time

import numpy as np
import yaml

import data_options as O
import lpmp_common as C
import verdict as V
from neurosim import eval as ev
from neurosim.network import build
from neurosim.spec import load_spec

LEARNED = {"pr", "prph", "ec", "ph_theta", "ph_phi"}

#: calibration on the frames ρ_L and the front end were tuned on, test after them (issue 19, item 2)
SPLIT = O.Split(calibrate="100:400", test="400:", quick=300)
#: the fixed values of this script tuned before on Nordland frames (the docstring)
TUNED = (O.Tuned("ρ_L = 0.25 and the front end's scale (view radius 6 px, 8 focus points; RT, interpretations, "
                 "g^ρ kept)", (100, 400), "Nordland frames", "lpmp_nordland.py: chosen among six variants"),)
#: ρ_L of the Nordland variant (chosen on TUNED's frames), and the values it is re-chosen among
RHO_L = 0.25
RHO_L_CANDIDATES = (0.25, 0.5, 1.0)


def nordland_network(path, fov: float, vfov: float):
    """The lpmp.yaml graph fed by io.nordland instead of io.robot + io.panorama."""
    doc = yaml.safe_load(C.NETWORK.read_text())
    doc["network"] = "lpmp_nordland"
    doc["doc"] = "LPMP place cells on Nordland frames (written by scripts/lpmp_nordland.py)"
    g = doc["groups"]
    del g["robot"], g["camera"]
    g["frames"] = {"type": "io.nordland", "params": {"season": "${season}", "range": "${range}", "gps": False}}
    g["gradient"]["params"]["wrap"] = False
    g["focus"]["params"].update({"border": 3, "wrap": False, "fov": fov, "azimuth0": -fov / 2, "vfov": vfov})
    g["views"]["params"].update({"wrap": False, "r_small": 1.0})
    g["ph_phi"]["params"]["range"] = [-vfov / 2, vfov / 2]
    doc["params"].update({"season": "summer", "range": None})
    links = [l for l in doc["links"] if l["from"] not in ("robot.pose", "robot.time", "camera.image",
                                                          "camera.azimuth", "camera.elevation")]
    links = [{"from": "frames.image", "to": "gradient"}] + links
    doc["links"] = links
    doc["record"] = ["ec"]
    return doc


def run_season(doc_path, season, rng_frames, learn_every, snap=None, progress=True, desc=""):
    from tqdm import tqdm
    ov = {"season": season, "range": list(rng_frames)}
    if learn_every:
        ov["groups.learn.params.period"] = learn_every
        ov["learn_steps"] = []
    else:
        ov["learn_steps"] = []
    net = build(load_spec(doc_path, ov, record=[]), seed=0)
    if snap is not None:
        net.set_state(*snap, only=LEARNED)
        net.step_count = 0
    n = rng_frames[1] - rng_frames[0]
    acts = []
    it = range(n)
    if progress:
        it = tqdm(it, desc=desc, leave=False, mininterval=2.0)
    for _ in it:
        net.step()
        acts.append(net.groups["ec"].out["out"].copy())
    out = net.get_state(only=LEARNED) if learn_every else None
    counts = {k: int(net.groups[k].active) for k in ("pr", "prph", "ec")}
    net.close()
    return np.asarray(acts), out, counts


def evaluate(out, rng_frames, args, rho_l: float, name: str = "lpmp_nordland.yaml", progress: str = "") -> dict:
    """Learn a place every ``args.every`` summer frames of ``rng_frames``, query the
    winter ones; the place cells' scores in the one protocol of the baselines."""
    n = rng_frames[1] - rng_frames[0]
    doc = nordland_network(out / name, args.fov, args.fov / 2)
    cap = n // args.every + 8
    doc["params"].update({"width": 64, "height": 32, "alpha": 1.0, "dog_sigma1": 1.0, "dog_sigma2": 2.0,
                          "dog_size": 5, "view": [8, 8], "radius": 6.0, "n_points": 8,
                          "rho1": 0.2, "rho2": 1.0, "diffusion": "gaussian", "stm": 0, "rho_l": rho_l,
                          "places": cap, "landmarks": cap * 8 + 16, "triplets": cap * 8 + 16})
    doc["groups"]["focus"]["params"]["inhibition_radius"] = 6.0
    for kv in args.set:
        k, v = kv.split("=", 1)
        doc["params"][k] = yaml.safe_load(v)
    path = out / name
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    _, snap, counts = run_season(path, "summer", rng_frames, args.every, desc=f"{progress}summer (learning)")
    acts, _, _ = run_season(path, "winter", rng_frames, 0, snap=snap, desc=f"{progress}winter")
    n_places = counts["ec"]
    S = acts[:, :n_places]
    place_frames = np.arange(n_places) * args.every          # learn_signal period from step 0
    q = np.arange(n)
    _, imgs_s = O.nordland_images("summer", rng_frames)
    _, imgs_w = O.nordland_images("winter", rng_frames)
    same = ev.place_recognition(S, q, place_frames, 2, ~ev.dark_frames(imgs_w), ~ev.dark_frames(imgs_s)[place_frames])
    return {"doc": doc, "S": S, "counts": counts, "n_places": n_places, "place_frames": place_frames, "q": q,
            "imgs": (imgs_s, imgs_w), "same": same}


def main(argv=None):
    ap = O.Parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default results/lpmp_nordland/)")
    ap.add_argument("--quick", action="store_true", help="300 frames of each range instead of all of them")
    ap.add_argument("--every", type=int, default=10, help="learn a place every N summer frames")
    ap.add_argument("--fov", type=float, default=60.0, help="horizontal field of view of the cab camera [deg]")
    ap.add_argument("--start", type=int, default=None, help="the older form of --test START: (the test range from "
                                                             "this frame to the end)")
    ap.add_argument("--frames", type=int, default=None, help="the first N frames of the test range (default: all)")
    O.add_split(ap, SPLIT, "frames of each season", "ρ_L among --choose-rho-l; the front end was chosen on "
                                                    "100:400")
    ap.add_argument("--choose-rho-l", type=float, nargs="+", default=list(RHO_L_CANDIDATES), metavar="V",
                    help="choose ρ_L on the calibration range among these values (default "
                         f"{' '.join(f'{v:g}' for v in RHO_L_CANDIDATES)}; one value: ρ_L fixed)")
    O.add_data_root(ap)
    ap.add_argument("--set", nargs="*", default=[], metavar="K=V",
                    help="network parameters of the variant, e.g. rt=0.6 rho_l=1.0")
    args = ap.parse_args(argv)
    if args.frames is not None and args.frames < 1:
        raise O.UsageError(f"--frames {args.frames}: expected at least 1")
    if args.every < 1:
        raise O.UsageError(f"--every {args.every}: expected at least 1")
    if args.start is not None:
        if args.test is not None or args.range is not None:
            raise O.UsageError(f"--start {args.start}: the older form of --test {args.start}:; give one of them")
        args.test = f"{args.start}:"
    O.use_data_root(args.data_root)
    n_total = min(O.nordland_count("summer"), O.nordland_count("winter"))
    t_opt = "--range" if args.range is not None else "--start" if args.start is not None else "--test"
    if args.start is not None:
        O.parse_range(args.test, n_total, option="--start")          # the error names the option typed
    cal, rng_frames = O.split_ranges(args, n_total, SPLIT, args.quick, args.frames)
    O.check_tuned(rng_frames, TUNED, "Nordland frames", t_opt)
    n = rng_frames[1] - rng_frames[0]
    out = C.out_dir(args.out, __file__)
    t0 = time.perf_counter()
    rho_l, chosen_on = RHO_L, {}
    cands = list(args.choose_rho_l or ())
    if any(kv.split("=", 1)[0] == "rho_l" for kv in args.set):        # --set rho_l=… fixes it
        cands = []
    elif len(cands) == 1:
        rho_l, cands = cands[0], []
    for v in cands:
        r = evaluate(out, cal, args, v, "lpmp_nordland_calibration.yaml", f"calibration ρ_L={v:g} ")
        chosen_on[f"{v:g}"] = ev.summary_row(r["same"])
        print(f"calibration {O.format_range(cal)}: ρ_L = {v:g}, recall@1 {r['same']['recall_at_1']:.3f}",
              file=sys.stderr, flush=True)
    if cands:
        rho_l = max(cands, key=lambda v: chosen_on[f"{v:g}"]["recall_at_1"])
    run = evaluate(out, rng_frames, args, rho_l)
    doc, S, counts, n_places = run["doc"], run["S"], run["counts"], run["n_places"]
    place_frames, q, same = run["place_frames"], run["q"], run["same"]
    imgs_s, imgs_w = run["imgs"]
    G = np.abs(q[:, None] - place_frames[None, :]) <= 2
    P, R, _ = ev.precision_recall_best_match(S, G)
    r1 = ev.recall_at_k(S, G, 1)
    nearest = np.argmin(np.abs(q[:, None] - place_frames[None, :]), axis=1)
    lit = S.max(axis=1) > 0
    # the baselines and the place cells in one protocol, on the same frames and database
    base = ev.image_baselines(imgs_w, imgs_s, db_keep=place_frames)
    dark = base.pop("dark")
    table = {**base, f"LPMP (a place every {args.every} frames)": same}
    res = {"frames": n, "range": list(rng_frames), "calibration_range": list(cal), "every": args.every,
           "fov_deg": args.fov,
           "places_learned": n_places, "landmarks": counts["pr"], "triplets": counts["prph"],
           "recall_at_1_pm2": r1, "pr_auc": ev.auc(P, R), "max_f1": ev.max_f1(P, R),
           "recall_at_100_precision": ev.recall_at_precision(P, R, 1.0),
           "winner_is_nearest_place": float(np.mean(np.argmax(S, axis=1)[lit] == nearest[lit])),
           "chance_recall_at_1": 1.0 / max(n_places, 1),
           "settings": {k: doc["params"][k] for k in ("rt", "rho_l", "n_points", "competition", "interpretations",
                                                         "view", "radius", "rho1", "rho2", "diffusion")},
           "rho_l_calibration": ({"candidates": cands, "on": list(cal), "chosen": rho_l,
                                  "scores": chosen_on} if cands else
                                 {"fixed": rho_l, "tuned_on": list(TUNED[0].range) if rho_l == RHO_L else None}),
           "same_protocol": ev.summary_row(same),
           "baselines": {k: ev.summary_row(v) for k, v in base.items()},
           "protocol": {"database": f"summer frames of the learned places (every {args.every})",
                        "queries": "winter", "tolerance_frames": 2, "dark_mean_max": ev.DARK_MEAN,
                        "dark_skipped": dark},
           "seconds": time.perf_counter() - t0, "quick": args.quick}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    f, axes = plt.subplots(1, 2, figsize=(10, 4))
    axes[0].plot(R, P)
    axes[0].set_xlabel("recall")
    axes[0].set_ylabel("precision")
    axes[0].set_title(f"Nordland summer→winter: recall@1 (±2 frames) {r1:.2f}, AUC {res['pr_auc']:.2f}",
                      fontsize=9)
    axes[1].imshow(S.T, aspect="auto", origin="lower", cmap="viridis")
    axes[1].set_xlabel("winter frame")
    axes[1].set_ylabel(f"place cell (every {args.every} summer frames)")
    f.tight_layout()
    f.savefig(out / "nordland_pr.png", dpi=110)
    plt.close(f)
    print(ev.format_comparison(table, f"Nordland frames {rng_frames[0]}:{rng_frames[1]} (test range; calibration "
                                      f"{cal[0]}:{cal[1]}), summer database (the "
                                      f"{n_places} learned places), winter queries, ±2 frames, dark frames "
                                      f"skipped (model and baselines, one protocol):"))
    calib, test = O.range_report(cal, rng_frames, "Nordland frames",
                                 {"ρ_L": rho_l} if cands else {},
                                 () if cands else TUNED,
                                 "" if cands else "ρ_L fixed (--choose-rho-l with one value, or --set)")
    if cands:
        calib["tuned_before"] = [O.Tuned("the front end's scale (view radius 6 px, 8 focus points)", TUNED[0].range,
                                         TUNED[0].data, TUNED[0].source).to_dict()]
    V.report(out, __file__, claims(res),
             {"summary": res, "precision": P[::max(1, len(P) // 500)], "recall": R[::max(1, len(R) // 500)]},
             args, {"dataset": "nordland", "seasons": {"learned": "summer", "queries": "winter"},
                    "frames": list(rng_frames)},
             f"verdict of lpmp_nordland.py (Nordland frames {rng_frames[0]}:{rng_frames[1]}, a place every "
             f"{args.every} frames{', quick' if args.quick else ''})", calibration=calib, test=test)
    return res


def claims(res: dict) -> list:
    """The LPMP paper has no Nordland experiment; what it claims of outdoor use
    (its abstract: the outdoor extension "confirmed the robustness of the
    vision-based model") is tested here as recognition above chance across the
    seasons, and against the SAD baseline of the same frames (neurosim.eval)."""
    same, sad = res["same_protocol"]["recall_at_1"], res["baselines"]["SAD"]["recall_at_1"]
    return [
        V.Claim("recall@1 (±2 frames), summer places, winter queries", res["recall_at_1_pm2"], "", V.HIGHER,
                V.above(res["chance_recall_at_1"], "chance: 1 / places learned"),
                '"the extension of the paradigm to outdoor environments has confirmed the robustness of the '
                'vision-based model" (Nordland is this project\'s test)', V.PAPERS["lpmp"], "abstract"),
        V.Claim("recall@1, LPMP vs SAD", same, "", V.HIGHER,
                V.better_than(sad, V.HIGHER, "SAD of single images, same protocol"),
                "patch-normalised single images compared by SAD (neurosim.eval), same frames and database"),
        V.Claim("precision-recall AUC", res["pr_auc"], "", V.HIGHER),
    ]


if __name__ == "__main__":
    O.run_main(main)
