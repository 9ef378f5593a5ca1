"""The grid-cell network on the real TUC corridor odometry
(``../shared/papers/003_f315cfbc06222fac.txt`` section IV-B; data
``tuc_corridor``: 10 Hz wheel odometry, the visual front end's loop proposals,
ground truth). The GCN (100×100×18 cells of 0.5 m × 0.5 m × 20°, wrapping every
50 m) is moved by the odometry (Δs, Δθ) alone, and then again with energy
injected at the recorded loop proposals: at a proposal (t1 now, t2 earlier,
similarity σ) every cell of the GCN's binary code at t2 (top 10 %) gets
``energy`` · σ — the role the MCN's PSIC energy (eq. 3) plays in the full
system, with the front end's proposals standing in for the minicolumns (the log
has no images). A third run injects only the proposals that are true (≤ 5 m).

Reported: the decoded packet position against the ground truth, both on the
50 m torus (the GCN's own frame: error = wrapped distance) and as a tracked
trajectory (consecutive decoded positions unwrapped), plus plain dead
reckoning of the same odometry.

    python scripts/mcn_tuc_corridor.py [OUT] [--quick] [--every N] [--energy E] [--rotate DEG]
                                       [--environment Corridor|Lecture_Hall] [--range A:B] [--data-root DIR]

``--environment`` picks the TUC recording (its two files must be in the data
root: a one-line error naming them otherwise), ``--range`` its odometry rows
A:B (default: all; ``--quick``: the first 4,000 of the range). ``--rotate DEG``
turns the recording's frame by DEG° (the ground truth about its first pose and
the start heading; the odometry is the same): path integration must not depend
on the route's angle to the GCN's axes (issue 19).
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from tqdm import tqdm

import data_options as O
import verdict as V
from mcn_common import out_dir, run_collect
from groups.entorhinal.attractor import GridCellNetwork

SPEC = """network: tuc_source
groups:
  log: {type: io.tuc_log, params: {environment: ENVIRONMENT, every: EVERY, range: RANGE}}
links: []
"""


def load(every, rng, d, environment="Corridor"):
    """The log's outputs over rows rng = (A, B) (None: all of it)."""
    p = d / "tuc_source.yaml"
    p.write_text(SPEC.replace("ENVIRONMENT", environment).replace("EVERY", str(every))
                 .replace("RANGE", "null" if rng is None else f"[{rng[0]}, {rng[1]}]"))
    net, got = run_collect(p, {}, {"delta": "log.delta", "pose": "log.pose", "loops": "log.loops",
                                   "n": "log.n_loops", "t": "log.timestamp"}, None, desc="read log")
    net.close()
    return {k: np.array(v) for k, v in got.items()}


def run_gcn(data, mode, energy, radius=5.0):
    shape = (100, 100, 18)
    g = GridCellNetwork(shape, (0.5, 0.5))
    gt = data["pose"]
    l0 = (gt[0, 2] % (2 * np.pi)) / (2 * np.pi / 18)
    g.reset((50.0, 50.0, l0))
    codes = []
    dec = np.zeros((len(gt), 3))
    injected = 0
    n = len(gt)
    for k in tqdm(range(n), desc=f"gcn {mode}", mininterval=1.0):
        ds, dth = data["delta"][k]
        g.move(float(ds), 0.0, float(dth))
        if mode != "none":
            for r in range(int(data["n"][k][0])):
                t2, sim, j = data["loops"][k, r]
                j = int(j)
                if j < 0 or j >= k:
                    continue
                if mode == "true" and np.hypot(*(gt[k, :2] - gt[j, :2])) > radius:
                    continue
                for c in codes[j]:
                    g.inject_energy(energy * sim, c)
                injected += 1
        g.run_dynamics()
        codes.append(g.code_indices(10.0))
        dec[k] = g.decode()
    return dec, injected, {"kept_strongest": g.kept_strongest, "reseeds": g.reseeds}


def errors(dec, gt):
    """Wrapped (torus) error and tracked-trajectory error of the decoded positions."""
    L = 50.0
    ref = (gt[:, :2] - gt[0, :2] + 25.0) % L
    dw = (dec[:, :2] - ref + L / 2) % L - L / 2
    wrapped = np.hypot(*dw.T)
    steps = (np.diff(dec[:, :2], axis=0) + L / 2) % L - L / 2
    track = np.concatenate([[gt[0, :2]], gt[0, :2] + np.cumsum(steps, axis=0)])
    tracked = np.hypot(*(track - gt[:, :2]).T)
    return wrapped, tracked, track


def rotate_frame(gt, deg):
    """The ground truth (x, y, yaw) with its frame turned by ``deg``° about its first position."""
    a = np.deg2rad(deg)
    rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    out = gt.astype(np.float64).copy()
    out[:, :2] = gt[0, :2] + (gt[:, :2] - gt[0, :2]) @ rot.T
    out[:, 2] = gt[:, 2] + a
    return out


def dead_reckoning(delta, gt):
    th = gt[0, 2] + np.cumsum(delta[:, 1])
    xy = gt[0, :2] + np.cumsum(np.stack([delta[:, 0] * np.cos(th), delta[:, 0] * np.sin(th)], 1), axis=0)
    return xy


def main(argv=None):
    ap = O.Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?", default=None)
    ap.add_argument("--quick", action="store_true", help="the first 4,000 odometry rows of the range")
    ap.add_argument("--every", type=int, default=1, help="use every N-th odometry row (10 Hz / N)")
    ap.add_argument("--energy", type=float, default=0.01, help="energy per code cell and unit similarity")
    ap.add_argument("--rotate", type=float, default=0.0,
                    help="turn the recording's frame (ground truth and start heading) by this many degrees")
    O.add_environment(ap)
    O.add_range(ap, "odometry rows of the log")
    O.add_data_root(ap)
    a = ap.parse_args(argv)
    if a.every < 1:
        raise O.UsageError(f"--every {a.every}: expected at least 1")
    O.use_data_root(a.data_root)
    O.tuc_files(a.environment)
    rng = O.first(O.parse_range(a.range, O.tuc_rows(a.environment), "odometry rows"), 4000 if a.quick else None)
    d = out_dir(a.out, __file__)
    data = load(a.every, rng, d, a.environment)
    if a.rotate:
        data["pose"] = rotate_frame(data["pose"], a.rotate)
    gt = data["pose"]
    res = {"environment": a.environment, "range": list(rng), "steps": int(len(gt)), "every": a.every,
           "energy": a.energy, "quick": a.quick, "rotate_deg": a.rotate, "proposals": int(data["n"].sum()),
           "runs": {}}
    dr = dead_reckoning(data["delta"], gt)
    e_dr = np.hypot(*(dr - gt[:, :2]).T)
    res["dead_reckoning"] = {"final_m": float(e_dr[-1]), "mean_m": float(e_dr.mean()), "max_m": float(e_dr.max())}
    curves = {}
    for mode in ("none", "all", "true"):
        t0 = time.perf_counter()
        dec, injected, collapses = run_gcn(data, mode, a.energy)
        secs = time.perf_counter() - t0
        wrapped, tracked, track = errors(dec, gt)
        res["runs"][mode] = {"injections": injected, "ms_per_step": 1e3 * secs / len(gt),
                             "gcn_collapses": collapses,
                             "wrapped_error_mean_m": float(wrapped.mean()),
                             "wrapped_error_median_m": float(np.median(wrapped)),
                             "wrapped_error_final_m": float(wrapped[-1]),
                             "tracked_error_mean_m": float(tracked.mean()),
                             "tracked_error_final_m": float(tracked[-1]),
                             "tracked_error_max_m": float(tracked.max()),
                             "tracked_vs_dead_reckoning_mean_m": float(np.hypot(*(track - dr).T).mean())}
        curves[mode] = (wrapped, tracked, track)
    _plot(curves, gt, dr, e_dr, data["t"].ravel(), d)
    V.report(d, __file__, claims(res), res, a,
             {"dataset": "tuc_corridor", "environment": a.environment, "rows": list(rng), "every": a.every,
              "steps": res["steps"], "rotate_deg": a.rotate},
             f"verdict of mcn_tuc_corridor.py (TUC {a.environment}, odometry rows {rng[0]}:{rng[1]}"
             f"{f', frame rotated {a.rotate:g}°' if a.rotate else ''}{', quick' if a.quick else ''})")
    return res


def claims(res: dict) -> list:
    """Paper 003 reports no drift figures: its GCN claim tested here is that energy
    injected at a revisit brings the packet back to the cells of the earlier
    visit (sect. V-C), so injecting at the true loop proposals should lower the
    error on the GCN's torus below odometry alone. The rest is reported without
    a claim."""
    r = res["runs"]
    none = r["none"]["wrapped_error_mean_m"]
    return [
        V.Claim("GCN torus error, injection at true proposals vs none", r["true"]["wrapped_error_mean_m"], "m",
                V.LOWER, V.better_than(none, V.LOWER, "odometry only"),
                '"a (revisited) place should always come along with the same activation pattern in a specific '
                'area of the GCN"', V.PAPERS["mcn"], "sect. V-C"),
        V.Claim("GCN torus error, odometry only", none, "m", V.LOWER),
        V.Claim("GCN torus error, injection at all proposals", r["all"]["wrapped_error_mean_m"], "m", V.LOWER),
        V.Claim("GCN track vs dead reckoning, odometry only", r["none"]["tracked_vs_dead_reckoning_mean_m"], "m",
                V.LOWER),
        V.Claim("dead-reckoning error (mean)", res["dead_reckoning"]["mean_m"], "m", V.LOWER),
    ]


def _plot(curves, gt, dr, e_dr, t, d):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = {"none": "odometry only", "all": "+ injection at all proposals", "true": "+ injection at true proposals"}
    fig, axs = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    for mode, (w, tr, _) in curves.items():
        axs[0].plot(t, w, lw=0.8, label=names[mode])
        axs[1].plot(t, tr, lw=0.8, label=names[mode])
    axs[1].plot(t, e_dr, "k--", lw=0.8, label="dead reckoning")
    axs[0].set_ylabel("error on the 50 m torus (m)")
    axs[1].set_ylabel("tracked error (m)")
    axs[1].set_xlabel("time (s)")
    axs[0].legend(fontsize=8)
    axs[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(d / "drift_tuc.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(9, 3))
    ax.plot(gt[:, 0], gt[:, 1], "k", lw=0.8, label="ground truth")
    ax.plot(dr[:, 0], dr[:, 1], "k--", lw=0.6, label="dead reckoning")
    for mode, (_, _, tr) in curves.items():
        ax.plot(tr[:, 0], tr[:, 1], lw=0.6, label=names[mode])
    ax.set_aspect("equal", adjustable="datalim")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(d / "trajectories_tuc.png", dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    O.run_main(main)
