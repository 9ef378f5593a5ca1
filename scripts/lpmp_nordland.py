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
variants (RT, ρ_L, view radius, interpretations, g^ρ) on frames 100–400, so the
quick figure is not an independent test — the full traverse mostly is.

The network is networks/lpmp.yaml with the synthetic robot and camera
replaced by io.nordland and the front end scaled to the 64×32 frames (the
variant is written to the output folder as lpmp_nordland.yaml).

Beside the result, on the same frames and in one protocol (``neurosim.eval``:
±2 frames, dark frames — mean ≤ 25 of 255 — skipped as queries and as
database entries): the single patch-normalised image compared by SAD and the
10-frame SeqSLAM-style sequence sum, against the same database (the summer
frames where places were learned; the sequences run over the frames between),
with the place cells scored the same way (``same_protocol``).

    python scripts/lpmp_nordland.py [--out DIR] [--quick] [--every N] [--range A:B] [--frames N]
                                    [--data-root DIR]

``--range`` selects frames A:B of each season (default 100: to the end, which
skips the station; ``--start`` / ``--frames`` as before: the range from
``--start``, its first N frames; ``--quick``: the first 300).
"""
from __future__ import annotations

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


def main(argv=None):
    ap = O.Parser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default results/lpmp_nordland/)")
    ap.add_argument("--quick", action="store_true", help="300 frames instead of the whole traverse")
    ap.add_argument("--every", type=int, default=10, help="learn a place every N summer frames")
    ap.add_argument("--fov", type=float, default=60.0, help="horizontal field of view of the cab camera [deg]")
    ap.add_argument("--start", type=int, default=100, help="first frame index without --range (skips the station)")
    ap.add_argument("--frames", type=int, default=None, help="the first N frames of the range (default: all)")
    O.add_range(ap, "frames of each season", None)
    O.add_data_root(ap)
    ap.add_argument("--set", nargs="*", default=[], metavar="K=V",
                    help="network parameters of the variant, e.g. rt=0.6 rho_l=1.0")
    args = ap.parse_args(argv)
    if args.frames is not None and args.frames < 1:
        raise O.UsageError(f"--frames {args.frames}: expected at least 1")
    if args.every < 1:
        raise O.UsageError(f"--every {args.every}: expected at least 1")
    O.use_data_root(args.data_root)
    n_total = min(O.nordland_count("summer"), O.nordland_count("winter"))
    rng_frames = O.parse_range(args.range if args.range is not None else f"{args.start}:", n_total,
                               option="--range" if args.range is not None else "--start")
    rng_frames = O.first(rng_frames, args.frames or (300 if args.quick else None))
    n = rng_frames[1] - rng_frames[0]
    out = C.out_dir(args.out, __file__)
    t0 = time.perf_counter()
    doc = nordland_network(out / "lpmp_nordland.yaml", args.fov, args.fov / 2)
    cap = n // args.every + 8
    doc["params"].update({"width": 64, "height": 32, "alpha": 1.0, "dog_sigma1": 1.0, "dog_sigma2": 2.0,
                          "dog_size": 5, "view": [8, 8], "radius": 6.0, "n_points": 8,
                          "rho1": 0.2, "rho2": 1.0, "diffusion": "gaussian", "stm": 0, "rho_l": 0.25,
                          "places": cap, "landmarks": cap * 8 + 16, "triplets": cap * 8 + 16})
    doc["groups"]["focus"]["params"]["inhibition_radius"] = 6.0
    for kv in args.set:
        k, v = kv.split("=", 1)
        doc["params"][k] = yaml.safe_load(v)
    path = out / "lpmp_nordland.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    _, snap, counts = run_season(path, "summer", rng_frames, args.every, desc="summer (learning)")
    acts, _, _ = run_season(path, "winter", rng_frames, 0, snap=snap, desc="winter")
    n_places = counts["ec"]
    S = acts[:, :n_places]
    place_frames = np.arange(n_places) * args.every          # learn_signal period from step 0
    q = np.arange(n)
    G = np.abs(q[:, None] - place_frames[None, :]) <= 2
    P, R, _ = ev.precision_recall_best_match(S, G)
    r1 = ev.recall_at_k(S, G, 1)
    nearest = np.argmin(np.abs(q[:, None] - place_frames[None, :]), axis=1)
    lit = S.max(axis=1) > 0
    # the baselines and the place cells in one protocol, on the same frames and database
    _, imgs_s = O.nordland_images("summer", rng_frames)
    _, imgs_w = O.nordland_images("winter", rng_frames)
    base = ev.image_baselines(imgs_w, imgs_s, db_keep=place_frames)
    dark = base.pop("dark")
    same = ev.place_recognition(S, q, place_frames, 2, ~ev.dark_frames(imgs_w), ~ev.dark_frames(imgs_s)[place_frames])
    table = {**base, f"LPMP (a place every {args.every} frames)": same}
    res = {"frames": n, "range": list(rng_frames), "every": args.every, "fov_deg": args.fov,
           "places_learned": n_places, "landmarks": counts["pr"], "triplets": counts["prph"],
           "recall_at_1_pm2": r1, "pr_auc": ev.auc(P, R), "max_f1": ev.max_f1(P, R),
           "recall_at_100_precision": ev.recall_at_precision(P, R, 1.0),
           "winner_is_nearest_place": float(np.mean(np.argmax(S, axis=1)[lit] == nearest[lit])),
           "chance_recall_at_1": 1.0 / max(n_places, 1),
           "settings": {k: doc["params"][k] for k in ("rt", "rho_l", "n_points", "competition", "interpretations",
                                                         "view", "radius", "rho1", "rho2", "diffusion")},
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
    print(ev.format_comparison(table, f"Nordland frames {rng_frames[0]}:{rng_frames[1]}, summer database (the "
                                      f"{n_places} learned places), winter queries, ±2 frames, dark frames "
                                      f"skipped (model and baselines, one protocol):"))
    V.report(out, __file__, claims(res),
             {"summary": res, "precision": P[::max(1, len(P) // 500)], "recall": R[::max(1, len(R) // 500)]},
             args, {"dataset": "nordland", "seasons": {"learned": "summer", "queries": "winter"},
                    "frames": list(rng_frames)},
             f"verdict of lpmp_nordland.py (Nordland frames {rng_frames[0]}:{rng_frames[1]}, a place every "
             f"{args.every} frames{', quick' if args.quick else ''})")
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
