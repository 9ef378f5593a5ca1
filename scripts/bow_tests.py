"""Tests #1-#3 of the bag-of-words place cells
(../shared/papers/001_396ed065013e9bba.txt section V) on the synthetic grid9 room,
with networks/bow.yaml.

- vocabulary: grid9 panoramas from random poses (the template images), k-means;
- test #1: place p6 learned, then the robot at every node of a grid covering the
  room: P_6 at p6 (paper: 1) and its fall with the distance (activity map);
- test #2: the nine places learned, then the robot back at each: recognition
  rate (argmax P = the place), and at positions displaced by a few cm (the
  paper's stated weakness), for several where-group diffusions σ and for the
  printed Gaussian profile (eq. 3) instead of winner + diffusion;
- test #3: incremental learning along a route across the room, a place learned
  whenever the best place cell is below the place vigilance (ec.novel -> learn).

Writes results.json and bow_tests.png into the output folder.
Usage: python scripts/bow_tests.py [--quick] [--out results/bow]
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
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import groups  # noqa: E402,F401  (registers the built-in groups)
import groups.place.bow  # noqa: E402,F401  (until groups/place/__init__.py imports it)
from groups.io.world import robot as rb  # noqa: E402
from groups.io.world.description import load_world  # noqa: E402
from neurosim import GROUPS  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402
from neurosim.testing import make_group  # noqa: E402

NETWORK = ROOT / "networks" / "bow.yaml"
DT = 0.1
TURN_RATE = 3600.0          # deg/s: any turn in place is a single frame


def render_templates(folder: Path, n: int, width: int, height: int, seed: int = 1) -> None:
    """Template images of the vocabulary: grid9 panoramas from random poses."""
    from PIL import Image

    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    cam = GROUPS.get("io.panorama")
    for i in range(n):
        x, y = rng.uniform(0.2, 2.3, 2)
        g = make_group(cam, {"world": "grid9", "width": width, "height": height, "frame": "world",
                             "pose": [float(x), float(y), float(rng.uniform(0, 360))]}, {})
        g.step()
        Image.fromarray((np.clip(g.out["image"], 0, 1) * 255).astype(np.uint8)).save(folder / f"t{i:03d}.png")


def route_poses(points):
    tr = rb.route(points, 10.0, math.radians(TURN_RATE) * DT, DT)
    return np.asarray(tr.poses)


def frames_at(poses, pts, start=0):
    """For each point, the last frame index ≥ start at that position."""
    out = []
    for p in pts:
        d = np.hypot(poses[start:, 0] - p[0], poses[start:, 1] - p[1])
        idx = np.flatnonzero(d < 1e-6)
        out.append(int(start + idx[-1]) if idx.size else -1)
    return out


def run_network(points, learn_steps, params, extra_yaml: str = "", n_places: int = 9):
    """Drive networks/bow.yaml along ``points``; per frame: pose, P (n_places), recruited."""
    poses = route_poses(points)
    ov = dict(params)
    ov.update({"learn_steps": [int(s) for s in learn_steps],
               "groups.robot.params.trajectory": "route", "groups.robot.params.points": [list(p) for p in points],
               "groups.robot.params.step": 10.0, "groups.robot.params.turn_rate": TURN_RATE,
               "groups.robot.params.dt": DT})
    path = NETWORK
    if extra_yaml:
        tmp = Path(tempfile.mkdtemp()) / "bow_variant.yaml"
        tmp.write_text(f"network: bow_variant\ninclude: {NETWORK}\n{extra_yaml}")
        path = tmp
    net = build(load_spec(path, ov, record=[]), seed=0)
    n = len(poses)
    P = np.zeros((n, n_places), np.float32)
    rec = np.zeros(n, bool)
    pose_log = np.zeros((n, 3))
    t0 = time.perf_counter()
    for t in range(n):
        net.step()
        pose_log[t] = net.groups["robot"].out["pose"]
        P[t] = net.groups["ec"].out["out"][:n_places]
        rec[t] = net.groups["ec"].out["recruited"][0]
    dt = time.perf_counter() - t0
    info = {"frames": n, "s_per_frame": dt / n, "landmark_neurons": int(net.groups["what"].active),
            "places": int(net.groups["ec"].active)}
    net.close()
    return pose_log, P, rec, info


def test1(params, grid_n, learn_place):
    xs = np.linspace(0.5, 2.0, grid_n) if grid_n == 5 else np.linspace(0.125, 2.375, grid_n)
    nodes = [(float(x), float(y)) for j, y in enumerate(xs)
             for x in (xs if j % 2 == 0 else xs[::-1])]
    points = [tuple(learn_place)] + nodes
    poses, P, rec, info = run_network(points, [0], params, n_places=1)
    idx = frames_at(poses, nodes, start=1)
    act = np.array([P[i, 0] for i in idx])
    dist = np.array([math.hypot(x - learn_place[0], y - learn_place[1]) for x, y in nodes])
    at = act[dist < 1e-6]
    amap = np.zeros((grid_n, grid_n))
    for (x, y), a in zip(nodes, act):
        amap[int(np.argmin(np.abs(xs - y))), int(np.argmin(np.abs(xs - x)))] = a
    far = dist > 1e-6
    corr = float(np.corrcoef(dist[far], act[far])[0, 1]) if far.sum() > 2 else float("nan")
    return {"learned_at": list(learn_place), "activity_at_learned": float(at[0]) if at.size else None,
            "max_elsewhere": float(act[far].max()), "mean_elsewhere": float(act[far].mean()),
            "corr_activity_distance": corr, "grid": xs.tolist(), "map": amap.tolist(), **info}, (xs, amap, dist, act)


def test2(params, places, offsets, n_dirs):
    names = list(places)
    pts = [tuple(places[k]) for k in names]
    tests = list(pts)
    disp = []
    for d in offsets:
        for i, p in enumerate(pts):
            for k in range(n_dirs):
                a = 2 * math.pi * (k + 0.5 * i) / n_dirs     # directions vary with the place
                q = (p[0] + d * math.cos(a), p[1] + d * math.sin(a))
                tests.append(q)
                disp.append((d, i))
    # the learning pass through the nine places, then every test position
    points = pts + tests
    poses = route_poses(points)
    learn = []
    for p in pts:                                      # first arrival at each place
        d = np.hypot(poses[:, 0] - p[0], poses[:, 1] - p[1])
        learn.append(int(np.flatnonzero(d < 1e-6)[0]))
    start = max(learn) + 1
    poses2, P, rec, info = run_network(points, learn, params, n_places=len(pts))
    assert np.allclose(poses2[:, :2], poses[:, :2], atol=1e-6), "robot route differs from the planned one"
    poses = poses2
    idx = frames_at(poses, tests, start=start)
    acts = P[idx]
    exact = acts[:len(pts)]
    rate = float(np.mean(np.argmax(exact, axis=1) == np.arange(len(pts))))
    res = {"recognition_rate_exact": rate, "activity_own_exact": exact[np.arange(len(pts)), np.arange(len(pts))].tolist(),
           "activity_matrix_exact": exact.tolist(), "displaced": {}, **info}
    dacts = acts[len(pts):]
    for d in offsets:
        sel = [j for j, (dd, _) in enumerate(disp) if dd == d]
        truth = np.array([disp[j][1] for j in sel])
        a = dacts[sel]
        res["displaced"][f"{d:.2f}"] = {
            "recognition_rate": float(np.mean(np.argmax(a, axis=1) == truth)),
            "mean_own_activity": float(np.mean(a[np.arange(len(sel)), truth])),
            "mean_best_other": float(np.mean([np.max(np.delete(r, t)) for r, t in zip(a, truth)]))}
    return res, exact


def test3(params, step, place_vigilance):
    xs = [0.5, 1.25, 2.0]
    pts = []
    for j, y in enumerate(xs):                         # serpentine through the 9 places, every `step` m
        row = xs if j % 2 == 0 else xs[::-1]
        for a, b in zip(row[:-1], row[1:]):
            n = int(round(abs(b - a) / step))
            pts += [(a + (b - a) * i / n, y) for i in range(n)]
        pts.append((row[-1], y))
    extra = ("links:\n  - {from: ec.novel, to: learn, role: novel, type: modulation, delay: 1}\n")
    ov = dict(params)
    ov["place_vigilance"] = place_vigilance
    poses, P, rec, info = run_network(pts, [0], ov, extra_yaml=extra, n_places=32)
    learned = np.flatnonzero(rec)
    return {"place_vigilance": place_vigilance, "step_m": step, "frames": int(len(poses)),
            "recruited_at": [[float(poses[t, 0]), float(poses[t, 1])] for t in learned],
            "n_places": int(len(learned)), **info}, (poses, P, rec)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small grids and few variants (< 2 min)")
    ap.add_argument("--out", default=str(ROOT / "results" / "bow"))
    ap.add_argument("--place-vigilance", type=float, default=0.3,
                    help="test #3: a place is learned when the best place cell is below this")
    args = ap.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    width, height = 1080, 180
    tpl = out / "templates"
    if not tpl.exists() or not any(tpl.iterdir()):
        render_templates(tpl, 8 if args.quick else 20, width, height)
    base = {"vocabulary": str(out / "vocabulary.npy"), "templates": str(tpl), "width": width, "height": height}
    world = load_world("grid9")
    places = {k: tuple(v) for k, v in world.places.items()} if hasattr(world, "places") else None
    results = {"paper": "001_396ed065013e9bba.txt", "quick": args.quick, "network": "networks/bow.yaml",
               "params": base}
    r1, fig1 = test1(base, 5 if args.quick else 13, places["p6"])
    results["test1"] = r1
    variants = {"winner_sigma30": {}}
    if not args.quick:
        variants.update({"winner_sigma60": {"where_sigma": 60.0}, "winner_sigma90": {"where_sigma": 90.0},
                         "gaussian_sigma30": {"where_profile": "gaussian"},
                         "winner_sigma30_rho_l_0.5": {"rho_l": 0.5}})
    offsets = [0.1] if args.quick else [0.05, 0.1, 0.2]
    results["test2"] = {}
    exact = None
    for name, v in variants.items():
        r2, ex = test2({**base, **v}, places, offsets, 1 if args.quick else 4)
        results["test2"][name] = r2
        exact = ex if exact is None else exact
    r3, fig3 = test3(base, 0.375 if args.quick else 0.25, args.place_vigilance)
    results["test3"] = r3
    results["seconds"] = time.perf_counter() - t_start
    (out / "results.json").write_text(json.dumps(results, indent=1))
    plot(out / "bow_tests.png", fig1, exact, fig3, places)
    r2 = results["test2"]["winner_sigma30"]
    print(f"test #1: P6 at p6 = {r1['activity_at_learned']:.3f}, max elsewhere {r1['max_elsewhere']:.3f}, "
          f"corr(P, distance) = {r1['corr_activity_distance']:.2f}")
    print(f"test #2: recognition at the places {r2['recognition_rate_exact']:.2f}; displaced "
          + ", ".join(f"{d} m: {v['recognition_rate']:.2f}" for d, v in r2["displaced"].items()))
    for name, r in results["test2"].items():
        print(f"   {name}: " + ", ".join(f"{d} m {v['recognition_rate']:.2f} (own {v['mean_own_activity']:.2f})"
                                        for d, v in r["displaced"].items()))
    print(f"test #3: {r3['n_places']} places learned incrementally over {r3['frames']} frames")
    print(f"{results['seconds']:.1f} s; results in {out}")
    return results


def plot(path, fig1, exact, fig3, places):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    xs, amap, dist, act = fig1
    poses, P, rec = fig3
    fig, ax = plt.subplots(1, 4, figsize=(18, 4.2))
    step = xs[1] - xs[0]
    im = ax[0].imshow(amap, origin="lower", extent=[xs[0] - step / 2, xs[-1] + step / 2] * 2, vmin=0, vmax=1)
    ax[0].plot(*zip(*places.values()), "w+")
    ax[0].set_title("test #1: place p6 activity over grid9")
    fig.colorbar(im, ax=ax[0])
    ax[1].plot(dist, act, "o")
    ax[1].set_xlabel("distance to p6 (m)")
    ax[1].set_ylabel("P6")
    ax[1].set_title("test #1: activity vs distance")
    im = ax[2].imshow(exact, vmin=0, vmax=1)
    ax[2].set_xlabel("place cell")
    ax[2].set_ylabel("robot at place")
    ax[2].set_title("test #2: 9 places learned")
    fig.colorbar(im, ax=ax[2])
    n = int(rec.sum())
    for k in range(max(n, 1)):
        ax[3].plot(P[:, k], label=f"cell {k}")
    for t in np.flatnonzero(rec):
        ax[3].axvline(t, color="k", lw=0.5, ls=":")
    ax[3].set_xlabel("frame")
    ax[3].set_title("test #3: incremental learning")
    ax[3].legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
