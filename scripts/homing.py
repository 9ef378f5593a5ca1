"""Homing by place–action association (PerAc) on LPMP place cells (Figs. 13–14
of ../shared/papers/000_561db3bc90fe481a.txt) in the synthetic room.

Learning: the robot visits the 8 places of the homing ring (1 m around the
goal); at each, a place cell is recruited and associated with the direction
to the goal. Homing: from 20 random starts within 2.5 m of the goal, the
winning place cell's action (or the population vector, ``--readout``) drives
the robot in closed loop (io.robot action mode). Repeated with a third of the
room's landmarks moved after learning. Prints the verdict of the paper's
claims (``verdict.py``) and writes results.json and fig14.png.

    python scripts/homing.py [--out DIR] [--quick] [--readout winner|population]
"""
from __future__ import annotations

import argparse
import copy
import json
import math
import sys
import time

import numpy as np

import lpmp_common as C
import verdict as V
from groups.io.world import robot as rb
from groups.io.world.builtins import BUILTINS
from groups.io.world.description import load_world
from groups.io.world.groups import inside_solids
from neurosim import EndOfData
from neurosim.network import build
from neurosim.spec import load_spec

HOMING = C.ROOT / "networks" / "homing.yaml"
HOMING_LEARN = C.ROOT / "networks" / "homing_learn.yaml"
LEARNED = {"pr", "prph", "ec", "perac", "ph_theta", "ph_phi"}
RING = [f"h{i}" for i in range(8)]
SUCCESS_RADIUS = 0.5        # m: half the radius of the ring of learned places
#: homing "successfully achieved" (Figs. 13–14): our reading, 4 trials in 5 end within SUCCESS_RADIUS
SUCCESS_RATE = 0.8
#: robust to moved landmarks: our reading, at least 80 % of the static success rate
ROBUST_SHARE = 0.8


def moved_world(path, fraction=1 / 3, seed=0):
    """The room with every third landmark (non-wall object) moved: panels slide
    1.2 m along their wall, solids are mirrored across the room's long axis."""
    d = copy.deepcopy(BUILTINS["room"]())
    x0, y0, x1, y1 = d["area"]
    objs = [o for o in d["objects"] if o["type"] != "wall"]
    step = max(1, round(1 / fraction))
    moved = []
    for i, o in enumerate(objs):
        if i % step:
            continue
        if o["type"] == "panel":
            (ax, ay), (bx, by) = o["from"], o["to"]
            along_x = abs(ax - bx) > abs(ay - by)
            lo, hi = (x0, x1) if along_x else (y0, y1)
            a, b = (ax, bx) if along_x else (ay, by)
            shift = 1.2 if max(a, b) + 1.2 < hi else -1.2
            if min(a, b) + shift <= lo:
                shift = 0.5 * (lo + hi) - 0.5 * (a + b)
            if along_x:
                o["from"], o["to"] = [ax + shift, ay], [bx + shift, by]
            else:
                o["from"], o["to"] = [ax, ay + shift], [bx, by + shift]
        else:
            cx, cy = o["centre"]
            o["centre"] = [x0 + x1 - cx, cy]
        moved.append(o.get("material", o["type"]))
    d["world"] = "room_moved"
    with open(path, "w") as f:
        json.dump(d, f)
    return moved, len(objs)


def learn(args, world):
    pts = [world.place(n) for n in RING] + [world.place(RING[0])]
    dt, step = 0.1, 0.05
    tr = rb.route(pts, step, math.radians(90.0) * dt, dt)
    poses = np.asarray(tr.poses)
    steps = []
    for p in pts[:-1]:
        d = np.hypot(poses[:, 0] - p[0], poses[:, 1] - p[1])
        steps.append(int(np.flatnonzero(d < 1e-6)[0]) if np.any(d < 1e-6) else int(np.argmin(d)))
    ov = dict(C.TAB1["fig9"], **args.tab, learn_steps=steps, places=16, readout=args.readout)
    ov.update({"groups.robot.params.trajectory": "route", "groups.robot.params.points": [list(p) for p in pts],
               "groups.robot.params.step": step})
    net = build(load_spec(HOMING_LEARN, ov, record=[]), seed=args.seed)
    for _ in range(max(steps) + 1):
        net.step()
    snap = net.get_state(only=LEARNED)
    info = {"learn_steps": steps, "places_learned": int(net.groups["ec"].active),
            "landmarks": int(net.groups["pr"].active), "triplets": int(net.groups["prph"].active),
            "learned_poses": poses[steps].tolist()}
    net.close()
    return snap, info


def starts(world, n, rng, goal, rmax=2.5, rmin=0.7):
    x0, y0, x1, y1 = world.area
    out = []
    while len(out) < n:
        r = rng.uniform(rmin, rmax)
        a = rng.uniform(0, 2 * np.pi)
        x, y = goal[0] + r * math.cos(a), goal[1] + r * math.sin(a)
        if not (x0 + 0.35 < x < x1 - 0.35 and y0 + 0.35 < y < y1 - 0.35):
            continue
        ring = [(x + 0.35 * math.cos(b), y + 0.35 * math.sin(b)) for b in np.linspace(0, 2 * np.pi, 9)]
        if inside_solids(world, np.array([[x, y]] + ring)).any():     # clear of the body radius
            continue
        out.append((x, y, rng.uniform(0, 2 * np.pi)))
    return out


def home(args, snap, world_arg, start_list, steps, desc):
    from tqdm import tqdm
    ov = dict(C.TAB1["fig9"], **args.tab, learn_steps=[], places=16, readout=args.readout, world=world_arg)
    ov["groups.robot.params.max_steps"] = steps
    net = build(load_spec(HOMING, ov, record=[]), seed=args.seed)
    goal = np.asarray(net.groups["goal"].p.goal)
    trajs = []
    for x, y, th in tqdm(start_list, desc=desc, leave=False):
        net.set_state(*snap, only=LEARNED)
        robot = net.groups["robot"]
        robot.pose_now[:] = (x, y, th)
        robot.cursor = 0
        tr = []
        try:
            for _ in range(steps):
                net.step()
                tr.append(robot.out["pose"][:2].copy())
        except EndOfData:
            pass
        trajs.append(np.asarray(tr))
    net.close()
    res = []
    for tr in trajs:
        d = np.hypot(tr[:, 0] - goal[0], tr[:, 1] - goal[1])
        tail = d[-max(1, len(d) // 5):]
        reach = np.flatnonzero(d < SUCCESS_RADIUS)
        res.append({"start_distance": float(d[0]), "min_distance": float(d.min()),
                    "final_distance": float(tail.mean()), "reached": bool(reach.size),
                    "steps_to_reach": int(reach[0]) if reach.size else None,
                    "success": bool(reach.size and tail.max() < 2 * SUCCESS_RADIUS)})
    return trajs, res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="output folder (default results/homing/)")
    ap.add_argument("--quick", action="store_true", help="5 starts, 750×120 panoramas, shorter trials")
    ap.add_argument("--readout", choices=("winner", "population"), default="winner")
    ap.add_argument("--starts", type=int, default=20)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args(argv)
    out = C.out_dir(args.out, __file__)
    args.tab = {}
    n_starts, steps = args.starts, 220
    if args.quick:
        args.tab = {"width": 750, "height": 120, "dog_sigma1": 1.0, "dog_sigma2": 2.0, "dog_size": 5,
                    "view": [16, 16], "radius": 20.0}
        n_starts, steps = 5, 150
    t0 = time.perf_counter()
    world = load_world("room")
    goal = world.place("goal")
    snap, info = learn(args, world)
    rng = np.random.default_rng(args.seed)
    start_list = starts(world, n_starts, rng, goal)
    moved_path = out / "room_moved.json"
    moved, n_obj = moved_world(moved_path)
    runs = {}
    for name, w in (("static", "room"), ("moved_landmarks", str(moved_path))):
        trajs, res = home(args, snap, w, start_list, steps, name)
        runs[name] = {"trials": res, "trajectories": [t.tolist() for t in trajs],
                      "success_rate": float(np.mean([r["success"] for r in res])),
                      "reach_rate": float(np.mean([r["reached"] for r in res])),
                      "final_distance_mean": float(np.mean([r["final_distance"] for r in res])),
                      "final_distance_median": float(np.median([r["final_distance"] for r in res]))}
        print(f"{name:16s} success {runs[name]['success_rate']:.2f} reached {runs[name]['reach_rate']:.2f} "
              f"final distance {runs[name]['final_distance_mean']:.2f} m (median "
              f"{runs[name]['final_distance_median']:.2f})", file=sys.stderr, flush=True)
    summary = {"readout": args.readout, "starts": n_starts, "steps_per_trial": steps,
               "success_radius_m": SUCCESS_RADIUS, "moved_objects": moved, "objects": n_obj,
               **{f"{k}_success_rate": v["success_rate"] for k, v in runs.items()},
               **{f"{k}_final_distance_m": v["final_distance_mean"] for k, v in runs.items()},
               "learning": info, "seconds": time.perf_counter() - t0, "quick": args.quick}
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from groups.io.world.plan import draw_world
    f, axes = plt.subplots(1, 2, figsize=(11, 6))
    for ax, (name, w) in zip(axes, (("static", world), ("moved_landmarks", load_world(str(moved_path))))):
        draw_world(w, ax=ax, routes=False, places=False)
        for tr in runs[name]["trajectories"]:
            tr = np.asarray(tr)
            ax.plot(tr[:, 0], tr[:, 1], lw=0.9)
            ax.plot(tr[0, 0], tr[0, 1], "k.", ms=4)
        lp = np.asarray(info["learned_poses"])
        ax.plot(lp[:, 0], lp[:, 1], "ko", mfc="none", ms=9, label="learned places")
        ax.plot(*goal, "r*", ms=12, label="goal")
        ax.add_patch(plt.Circle(goal, SUCCESS_RADIUS, fill=False, ls="--", color="r"))
        ax.set_title(f"{name}: success {runs[name]['success_rate']:.0%}, final distance "
                     f"{runs[name]['final_distance_mean']:.2f} m", fontsize=9)
        ax.legend(fontsize=7, loc="lower left")
    f.tight_layout()
    f.savefig(out / "fig14.png", dpi=110)
    plt.close(f)
    V.report(out, __file__, claims(runs), {"summary": summary, "runs": runs}, args,
             {"dataset": "synthetic", "world": "room", "moved_world": str(moved_path), "goal": list(goal),
              "starts": n_starts, "start_radius_m": [0.7, 2.5], "steps_per_trial": steps},
             f"verdict of homing.py ({n_starts} starts, readout {args.readout}{', quick' if args.quick else ''})")
    return summary


def claims(runs: dict) -> list:
    """Figs. 13–14 of ../shared/papers/000_561db3bc90fe481a.txt give trajectories,
    no rates: homing succeeds from around the goal, and stays robust when
    landmarks move (sect. 7) — each tested with a stated threshold."""
    P = V.PAPERS["lpmp"]
    st, mv = runs["static"], runs["moved_landmarks"]
    return [
        V.Claim(f"homing success rate (within {SUCCESS_RADIUS:g} m)", st["success_rate"], "", V.HIGHER,
                V.at_least(SUCCESS_RATE, "4 trials in 5, our reading"),
                '"the behavior of the robot is coherent with the theoretical attraction basin"', P,
                "Fig. 14 (sect. 7)"),
        V.Claim("success rate, a third of the landmarks moved", mv["success_rate"], "", V.HIGHER,
                V.at_least(ROBUST_SHARE * st["success_rate"], "80 % of the static rate"),
                '"a really strong robustness to dynamical aspects of the real environment (... landmark removal '
                'and addition ...)"', P, "sect. 7"),
        V.Claim("final distance to the goal, static", st["final_distance_mean"], "m", V.LOWER),
        V.Claim("final distance to the goal, landmarks moved", mv["final_distance_mean"], "m", V.LOWER),
    ]


if __name__ == "__main__":
    main()
