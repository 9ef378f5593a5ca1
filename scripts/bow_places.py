"""Tests #1-#3 of the bag-of-words place cells
(../shared/papers/001_396ed065013e9bba.txt section V) in the synthetic grid9 room
(9 places on a 3 x 3 grid, 12 overlapping snapshots per panorama, landmarks only
in the central 60 % of each image, positions from a north reference), with
networks/bow_places.yaml and its variants.

- vocabulary: k-means of the SIFT descriptors of grid9 snapshots taken from
  random poses (the template images, section IV-B1);
- test #1: place p6 learned, then the robot at every node of a grid covering the
  room: P6 at p6 (paper: 1) and its fall with the distance (activity map);
- test #2: the nine places learned, then the robot back at each (recognition
  rate; the activity of all place cells with the robot at p6, Fig. 6.2), and at
  positions displaced by d from each place in several directions: the paper's
  stated weakness, "the recognition of the place dropped drastically when the
  robot's position was slightly modified";
- test #3: incremental learning while moving along a serpentine route, a place
  learned whenever the best place cell is below the place vigilance
  (ec.novel -> learn, Fig. 6.3).

Every test runs all the variants at once on the same frames (one camera and one
landmark front end, one what/where/merge/EC-DG branch per variant): ``strict``
(the paper, networks/bow_places.yaml), ``soft`` (soft competition in the what
group, networks/bow_places_soft.yaml), ``diffusion`` (a 3-spacing where
diffusion, networks/bow_places_diffusion.yaml), soft + ρ_L = 0.5 (the place
cells average the best half of their learned entries, LPMP's eq. 5;
networks/bow_places_soft_rho.yaml), and in
the full run a 2-spacing diffusion, soft + diffusion, soft with W = 8 and the
strict model with ρ_L = 0.5. For tests #1 and #2 the
robot is placed at each position (io.robot static, its pose set between steps),
as the paper places the robot; for test #3 it drives the route.

Prints the verdict of results #1-#3 on the strict model (``verdict.py``) and
writes results.json, test1_maps.png, test2_places.png, displacement.png and
test3_incremental.png into the output folder.
Usage: python scripts/bow_places.py --out results/bow_places [--quick]
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, Path(__file__).resolve().parent):      # the project, and verdict.py beside this script
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import groups  # noqa: E402,F401  (registers the built-in groups)
from groups.io.world.description import load_world  # noqa: E402
from groups.place.bow import snapshot_images  # noqa: E402
from neurosim import GROUPS  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402
from neurosim.testing import make_group  # noqa: E402
import verdict as V  # noqa: E402

NETWORKS = ROOT / "networks"
BASE = NETWORKS / "bow_places.yaml"
DT = 0.1
TURN_RATE = 3600.0          # deg/s: any turn in place is a single frame (test #3)
BRANCH_GROUPS = ("what", "where", "merge", "ec")

# name -> (network file, parameter overrides); "strict" is the paper
VARIANTS_QUICK = {
    "strict": ("bow_places.yaml", {}),
    "soft": ("bow_places_soft.yaml", {}),
    "diffusion": ("bow_places_diffusion.yaml", {}),
    "soft_rho_l_0.5": ("bow_places_soft_rho.yaml", {}),
}
VARIANTS_FULL = {
    **VARIANTS_QUICK,
    "diffusion_2sp": ("bow_places.yaml", {"where_sigma": 80.0}),
    "soft_diffusion": ("bow_places_soft.yaml", {"where_sigma": 120.0}),
    "soft_w8": ("bow_places_soft.yaml", {"interpretations": 8}),
    "strict_rho_l_0.5": ("bow_places.yaml", {"rho_l": 0.5}),
}


# ------------------------------------------------------------ vocabulary
def render_templates(folder: Path, n: int, params: dict, seed: int = 1) -> None:
    """Template images of the vocabulary: the snapshots of grid9 panoramas taken
    from random poses inside the enclosure."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    cam = GROUPS.get("io.panorama")
    for i in range(n):
        x, y = rng.uniform(0.2, 2.3, 2)
        g = make_group(cam, {"world": "grid9", "width": params["width"], "height": params["height"],
                             "frame": "world", "pose": [float(x), float(y), float(rng.uniform(0, 360))]}, {})
        g.step()
        ims = snapshot_images(g.out["image"], params["snapshots"], params["fov"], params["image_size"])
        for s, im in enumerate(ims):
            Image.fromarray((np.clip(im, 0, 1) * 255).astype(np.uint8)).save(folder / f"t{i:03d}_{s:02d}.png")


# ------------------------------------------------------------- networks
def branch_yaml(common: dict, variants: dict, overrides: dict, place_vigilance: float, novelty: bool) -> dict:
    """The sweep network: bow_places.yaml (branch "strict" is its own what/where/
    merge/ec) plus one what/where/merge/ec branch per other variant, each with
    the group params of its own network file. With ``novelty`` each branch
    learns on its own novelty (ec_v.novel -> learn_v, delay 1)."""
    groups_, links = {}, []
    for name, (file, over) in variants.items():
        spec = load_spec(NETWORKS / file, {**common, **overrides, **over, "place_vigilance": place_vigilance},
                         record=[])
        sfx = "" if name == "strict" else f"_{_tag(name)}"
        if name == "strict":
            base_over = {k: spec.groups[k].params for k in BRANCH_GROUPS}
            if over or file != "bow_places.yaml":
                raise ValueError("variant 'strict' must be bow_places.yaml without overrides")
            if novelty:
                links.append({"from": "ec.novel", "to": "learn", "role": "novel", "type": "modulation",
                              "delay": 1})
            continue
        for g in BRANCH_GROUPS:
            gs = spec.groups[g]
            groups_[g + sfx] = {"type": gs.type, "params": dict(gs.params),
                                **({"size": list(gs.size)} if gs.size else {})}
        groups_["learn" + sfx] = {"type": "place.learn_signal", "params": dict(spec.groups["learn"].params)}
        w, wh, m, e, lr = ("what" + sfx, "where" + sfx, "merge" + sfx, "ec" + sfx, "learn" + sfx)
        links += [
            {"from": "bow.histograms", "to": w, "role": "histograms"},
            {"from": "bow.count", "to": w, "role": "count"},
            {"from": "bow.x", "to": wh, "role": "x"},
            {"from": "bow.count", "to": wh, "role": "count"},
            {"from": w, "to": m, "role": "what"},
            {"from": wh, "to": m, "role": "where"},
            {"from": lr, "to": e, "role": "learn", "type": "modulation"},
            {"from": lr, "to": w, "role": "learn", "type": "modulation"},
            {"from": m, "to": e, "role": "in", "type": "one_to_all", "weights": "zeros",
             "learning": {"rule": "binary_one_shot", "threshold": 0.999}},
        ]
        if novelty:
            links.append({"from": f"{e}.novel", "to": lr, "role": "novel", "type": "modulation", "delay": 1})
    return {"network": "bow_places_sweep", "include": str(BASE), "groups": groups_, "links": links}


def _tag(name: str) -> str:
    return name.replace(".", "").replace("-", "_")


def build_sweep(common: dict, variants: dict, overrides: dict, place_vigilance=0.0, novelty=False):
    doc = branch_yaml(common, variants, overrides, place_vigilance, novelty)
    ov = {**common, "place_vigilance": place_vigilance, **overrides}
    with tempfile.TemporaryDirectory(prefix="bow_places_") as d:
        tmp = Path(d) / "sweep.yaml"
        tmp.write_text(json.dumps(doc, indent=1))      # JSON is YAML
        return build(load_spec(tmp, ov, record=[]), seed=0)


def ec_of(name: str) -> str:
    return "ec" if name == "strict" else f"ec_{_tag(name)}"


def run_placed(common, variants, positions, learn_steps, n_places):
    """The robot placed at each (x, y) in turn (one frame each); places learned
    at ``learn_steps``. Returns {variant: P (frames, n_places)} and info."""
    net = build_sweep(common, variants, {"learn_steps": [int(s) for s in learn_steps],
                                         "groups.robot.params.trajectory": "static",
                                         "groups.robot.params.max_steps": len(positions)})
    robot = net.groups["robot"]
    P = {v: np.zeros((len(positions), n_places), np.float32) for v in variants}
    t0 = time.perf_counter()
    for t, (x, y) in enumerate(positions):
        st = robot.get_state()
        st["pose_now"] = np.array([x, y, math.pi / 2])
        robot.set_state(st)
        net.step()
        for v in variants:
            P[v][t] = net.groups[ec_of(v)].out["out"][:n_places]
    info = {"frames": len(positions), "s_per_frame": (time.perf_counter() - t0) / len(positions),
            "landmark_neurons": {v: int(net.groups["what" + ec_of(v)[2:]].active) for v in variants},
            "landmarks_last_panorama": int((net.groups["bow"].out["count"] > 0).sum())}
    net.close()
    return P, info


# ---------------------------------------------------------------- tests
def test1(common, variants, places, grid_n):
    learn_place = places["p6"]
    xs = np.linspace(0.5, 2.0, grid_n) if grid_n == 5 else np.linspace(0.125, 2.375, grid_n)
    nodes = [(float(x), float(y)) for y in xs for x in xs]
    P, info = run_placed(common, variants, [tuple(learn_place)] + nodes, [0], 1)
    dist = np.array([math.hypot(x - learn_place[0], y - learn_place[1]) for x, y in nodes])
    far = dist > 1e-6
    res = {"learned_at": list(learn_place), "grid": xs.tolist(), "variants": {}, **info}
    maps = {}
    for v in variants:
        act = P[v][1:, 0]
        maps[v] = act.reshape(grid_n, grid_n)                  # [row y, column x]
        bins = {}
        for lo, hi in ((0.0, 0.3), (0.3, 0.6), (0.6, 1.0), (1.0, 1.5), (1.5, 2.5)):
            sel = (dist > lo + 1e-9) & (dist <= hi)
            if sel.any():
                bins[f"{lo:.1f}-{hi:.1f}"] = float(act[sel].mean())
        res["variants"][v] = {
            "activity_at_learned": float(act[~far][0]),
            "max_elsewhere": float(act[far].max()), "mean_elsewhere": float(act[far].mean()),
            "corr_activity_distance": float(np.corrcoef(dist[far], act[far])[0, 1]),
            "mean_activity_by_distance_m": bins, "map": maps[v].tolist()}
    return res, (xs, maps, dist, {v: P[v][1:, 0] for v in variants})


def test2(common, variants, places, offsets, n_dirs, threshold):
    names = list(places)
    pts = [tuple(places[k]) for k in names]
    n = len(pts)
    tests, disp = list(pts), []
    for d in offsets:
        for i, p in enumerate(pts):
            for k in range(n_dirs):
                a = 2 * math.pi * (k + 0.5 * (i % 2)) / n_dirs + 0.3 * i   # directions vary with the place
                tests.append((p[0] + d * math.cos(a), p[1] + d * math.sin(a)))
                disp.append((d, i))
    P, info = run_placed(common, variants, pts + tests, list(range(n)), n)
    res = {"places": names, "offsets_m": list(offsets), "directions": n_dirs, "threshold": threshold,
           "variants": {}, **info}
    mats = {}
    truth_d = np.array([i for _, i in disp])
    dd = np.array([d for d, _ in disp])
    for v in variants:
        A = P[v][n:]                                   # after learning
        exact = A[:n]
        mats[v] = exact
        r = {"recognition_rate_exact": float(np.mean(np.argmax(exact, axis=1) == np.arange(n))),
             "activity_own_exact": exact.diagonal().tolist(),
             "activity_matrix_exact": exact.tolist(),
             "activity_at_p6": exact[names.index("p6")].tolist() if "p6" in names else None,
             "displacement": {}}
        Ad = A[n:]
        for d in offsets:
            sel = np.flatnonzero(dd == d)
            a, tr = Ad[sel], truth_d[sel]
            own = a[np.arange(len(sel)), tr]
            other = np.array([np.max(np.delete(row, t)) for row, t in zip(a, tr)])
            r["displacement"][f"{d:.3f}"] = {
                "recognition_rate": float(np.mean(np.argmax(a, axis=1) == tr)),
                "above_threshold_rate": float(np.mean(own >= threshold)),
                "mean_own_activity": float(own.mean()), "min_own_activity": float(own.min()),
                "mean_best_other": float(other.mean()),
                "mean_margin": float(np.mean(own - other))}
        res["variants"][v] = r
    return res, mats


def serpentine(step):
    rows = [0.5, 1.25, 2.0]
    pts = []
    for j, y in enumerate(rows):
        xs = (0.5, 2.0) if j % 2 == 0 else (2.0, 0.5)
        pts += [(xs[0], y), (xs[1], y)]
    return pts, step


def test3(common, variants, step, place_vigilance):
    pts, step = serpentine(step)
    net = build_sweep(common, variants, {"learn_steps": [0],
                                         "groups.robot.params.trajectory": "route",
                                         "groups.robot.params.points": [list(p) for p in pts],
                                         "groups.robot.params.step": step,
                                         "groups.robot.params.turn_rate": TURN_RATE,
                                         "groups.robot.params.dt": DT},
                      place_vigilance=place_vigilance, novelty=True)
    n = net.default_steps()
    cap = 64
    P = {v: np.zeros((n, cap), np.float32) for v in variants}
    rec = {v: np.zeros(n, bool) for v in variants}
    poses = np.zeros((n, 3))
    t0 = time.perf_counter()
    for t in range(n):
        net.step()
        poses[t] = net.groups["robot"].out["pose"]
        for v in variants:
            ec = net.groups[ec_of(v)]
            P[v][t] = ec.out["out"][:cap]
            rec[v][t] = ec.out["recruited"][0]
    info = {"frames": int(n), "s_per_frame": (time.perf_counter() - t0) / n}
    net.close()
    res = {"place_vigilance": place_vigilance, "step_m": step, "route": [list(p) for p in pts],
           "variants": {}, **info}
    for v in variants:
        learned = np.flatnonzero(rec[v])
        where = poses[learned, :2]
        # a frame is recognised when its winning cell is the one learned nearest to it
        ok, tot = 0, 0
        for t in range(n):
            k = int(np.sum(learned <= t))
            if k == 0 or rec[v][t]:
                continue
            near = int(np.argmin(np.hypot(*(where[:k] - poses[t, :2]).T)))
            ok += int(np.argmax(P[v][t, :k]) == near)
            tot += 1
        res["variants"][v] = {"n_places": int(len(learned)),
                              "recruited_at": [[round(float(x), 3), round(float(y), 3)] for x, y in where],
                              "recruited_frames": learned.tolist(),
                              "nearest_place_rate": float(ok / tot) if tot else None}
    return res, (poses, P, rec)


# ----------------------------------------------------------------- main
def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids, few displacements, 3 variants (< 2 min)")
    ap.add_argument("--out", default=str(ROOT / "results" / "bow_places"))
    ap.add_argument("--place-vigilance", type=float, default=0.5,
                    help="test #3: a place is learned when the best place cell is below this; test #2: "
                         "a displaced position counts as recognised when its place cell is at or above it")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    base = load_spec(BASE, record=[]).params
    # the template images live only until the vocabulary is built (saved in DIR)
    tpl_dir = tempfile.TemporaryDirectory(prefix="bow_templates_")
    tpl = Path(tpl_dir.name)
    common = {"vocabulary": str(out / "vocabulary.npy"), "templates": str(tpl)}
    if not (out / "vocabulary.npy").exists():
        render_templates(tpl, 6 if args.quick else 20, base)
    world = load_world("grid9")
    places = {k: tuple(v) for k, v in world.places.items()}
    variants = VARIANTS_QUICK if args.quick else VARIANTS_FULL
    results = {"paper": "001_396ed065013e9bba.txt", "quick": args.quick, "network": "networks/bow_places.yaml",
               "variants": {k: {"network": f"networks/{f}", "overrides": o} for k, (f, o) in variants.items()},
               "params": {**{k: base[k] for k in ("width", "height", "snapshots", "fov", "image_size", "centre",
                                                  "n_words", "n_landmarks", "what_vigilance", "where_size",
                                                  "where_sigma")}, "vocabulary": common["vocabulary"],
                          "vocabulary_templates": f"{6 if args.quick else 20} grid9 panoramas from random poses x "
                                                  f"{base['snapshots']} snapshots"}}
    r1, fig1 = test1(common, variants, places, 5 if args.quick else 13)
    results["test1"] = r1
    offsets = [0.005, 0.05, 0.2] if args.quick else [0.005, 0.025, 0.05, 0.1, 0.15, 0.2, 0.3]
    r2, mats = test2(common, variants, places, offsets, 1 if args.quick else 8, args.place_vigilance)
    results["test2"] = r2
    r3, fig3 = test3(common, variants, 0.375 if args.quick else 0.125, args.place_vigilance)
    results["test3"] = r3
    tpl_dir.cleanup()
    results["seconds"] = time.perf_counter() - t_start
    plots(out, fig1, mats, r2, fig3, places, variants)
    for v in variants:
        a, b, c = r1["variants"][v], r2["variants"][v], r3["variants"][v]
        print(f"{v:>17}: #1 P6 at p6 {a['activity_at_learned']:.2f}, max elsewhere {a['max_elsewhere']:.2f}, "
              f"corr(P, d) {a['corr_activity_distance']:.2f} | #2 exact {b['recognition_rate_exact']:.2f}, "
              "displaced " + " ".join(f"{d}:{x['recognition_rate']:.2f}/{x['mean_own_activity']:.2f}"
                                      for d, x in b["displacement"].items())
              + f" | #3 {c['n_places']} places, nearest {c['nearest_place_rate']}", file=sys.stderr, flush=True)
    V.report(out, __file__, claims(results, args.place_vigilance), results, args,
             {"dataset": "synthetic", "world": "grid9", "places": list(places),
              "test1_grid": r1["grid"], "test2_offsets_m": offsets, "test3_route": r3["route"],
              "test3_step_m": r3["step_m"]},
             f"verdict of bow_places.py (grid9, the paper's strict model{', quick' if args.quick else ''})")
    return results


#: test #1: the place cell's activity "decreased proportionally to the distance" — our reading,
#: a Pearson correlation of activity and distance at most −0.5 over the grid
CORRELATION_MAX = -0.5
#: the paper's stated weakness: recognition "dropped drastically" when the robot moved
#: slightly — our reading, at 5 cm at most half the positions keep their cell at the vigilance
SLIGHT_M, DROPPED = 0.05, 0.5


def claims(results: dict, vigilance: float) -> list:
    """The results #1–#3 of ../shared/papers/001_396ed065013e9bba.txt sect. V-B on
    the paper's (strict) model; the other variants are this project's and are
    in results.json, not in the verdict."""
    P, w = V.PAPERS["bow"], "sect. V-B"
    t1, t2, t3 = (results[k]["variants"]["strict"] for k in ("test1", "test2", "test3"))
    out = [
        V.Claim("#1 P6 with the robot back at p6", t1["activity_at_learned"], "", V.HIGHER,
                V.within(1.0, 0.01, "paper"),
                '"the corresponding place cell was activated with the higher possible value: 1"', P,
                f"{w}, result #1, Fig. 6.1"),
        V.Claim("#1 correlation of P6 with the distance to p6", t1["corr_activity_distance"], "", V.LOWER,
                V.at_most(CORRELATION_MAX, "a clear fall with the distance, our reading"),
                '"the recognition value decreased proportionally to the distance"', P, f"{w}, result #1, Fig. 6.1"),
        V.Claim("#2 places recognised back at the 9 learned places", t2["recognition_rate_exact"], "", V.HIGHER,
                V.at_least(1.0, "paper: 100 %"),
                '"when the robot was placed at the exact same location of any of the learned places, the '
                'recognition rate was of 100 %"', P, f"{w}, result #2, Fig. 6.2"),
    ]
    d = t2["displacement"].get(f"{SLIGHT_M:.3f}")
    out.append(V.Claim(f"#2 displaced {SLIGHT_M * 100:g} cm: own cell at the vigilance {vigilance:g}",
                       d["above_threshold_rate"] if d else None, "", V.HIGHER,
                       V.at_most(DROPPED, "dropped: half or fewer, our reading"),
                       '"the recognition of the place dropped drastically when the robot\'s position was slightly '
                       'modified"', P, w))
    out.append(V.Claim("#3 places learned along the route", t3["n_places"], "", V.NEUTRAL,
                       V.at_least(2, "more than the first place"),
                       '"whenever, a place was not recognized the robot would automatically learn it as a new one"',
                       P, f"{w}, result #3, Fig. 6.3"))
    return out


def plots(out, fig1, mats, r2, fig3, places, variants):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(variants)
    xs, maps, dist, acts = fig1
    step = xs[1] - xs[0]
    fig, ax = plt.subplots(1, len(names) + 1, figsize=(4.2 * (len(names) + 1), 3.8))
    for a, v in zip(ax, names):
        im = a.imshow(maps[v], origin="lower", extent=[xs[0] - step / 2, xs[-1] + step / 2] * 2, vmin=0, vmax=1)
        a.plot(*zip(*places.values()), "w+")
        a.set_title(f"test #1 ({v}): P6 over grid9")
    fig.colorbar(im, ax=ax[len(names) - 1])
    for v in names:
        ax[-1].plot(dist, acts[v], ".", label=v)
    ax[-1].set_xlabel("distance to p6 (m)")
    ax[-1].set_ylabel("P6")
    ax[-1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "test1_maps.png", dpi=80)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    im = ax[0].imshow(mats["strict"], vmin=0, vmax=1)
    ax[0].set_xlabel("place cell")
    ax[0].set_ylabel("robot at place")
    ax[0].set_title("test #2 (strict): nine places learned")
    fig.colorbar(im, ax=ax[0])
    pn = list(places)
    i6 = pn.index("p6")
    w = 0.8 / len(names)
    for k, v in enumerate(names):
        ax[1].bar(np.arange(len(pn)) + k * w, mats[v][i6], w, label=v)
    ax[1].set_xticks(np.arange(len(pn)) + 0.4 - w / 2, pn)
    ax[1].set_title("test #2: place cells with the robot at p6 (Fig. 6.2)")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "test2_places.png", dpi=80)
    plt.close(fig)

    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    offs = [0.0] + list(r2["offsets_m"])
    for v in names:
        r = r2["variants"][v]
        rate = [r["recognition_rate_exact"]] + [r["displacement"][f"{d:.3f}"]["recognition_rate"]
                                                for d in r2["offsets_m"]]
        own = [float(np.mean(r["activity_own_exact"]))] + [r["displacement"][f"{d:.3f}"]["mean_own_activity"]
                                                           for d in r2["offsets_m"]]
        ax[0].plot(offs, rate, "o-", label=v)
        ax[1].plot(offs, own, "o-", label=v)
    ax[0].set_xlabel("displacement from the learned place (m)")
    ax[0].set_ylabel("recognition rate (argmax P = own place)")
    ax[1].set_xlabel("displacement from the learned place (m)")
    ax[1].set_ylabel("mean activity of the own place cell")
    ax[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "displacement.png", dpi=80)
    plt.close(fig)

    poses, P, rec = fig3
    fig, ax = plt.subplots(1, 2, figsize=(12, 4))
    n = int(rec["strict"].sum())
    for k in range(max(n, 1)):
        ax[0].plot(P["strict"][:, k], label=f"cell {k}")
    for t in np.flatnonzero(rec["strict"]):
        ax[0].axvline(t, color="k", lw=0.5, ls=":")
    ax[0].set_xlabel("frame")
    ax[0].set_title("test #3 (strict): incremental learning (Fig. 6.3)")
    ax[0].legend(fontsize=6, ncol=2)
    ax[1].plot(poses[:, 0], poses[:, 1], "k-", lw=0.5)
    for m, v in zip("os^vDx", names):
        t = np.flatnonzero(rec[v])
        ax[1].plot(poses[t, 0], poses[t, 1], m, mfc="none", label=f"{v} ({len(t)})")
    ax[1].set_aspect("equal")
    ax[1].set_title("places recruited along the route")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "test3_incremental.png", dpi=80)
    plt.close(fig)


if __name__ == "__main__":
    main()
