"""The repetitive corridor (``../shared/papers/003_f315cfbc06222fac.txt`` section VI,
Figs. 5 and 7): MCN with PLCs vs MCN with PSICs from a grid-cell network, in
the project's synthetic ``corridor`` world (160 m, two nearly identical
elevator areas at x = 40 m and 120 m), driven back and forth with noisy odometry.

Each frame: 360° panorama → template (64×16, patch-normalised) → sLSBH (8,192
bits) → MCN (the paper's parameters). The PSIC variant moves a 100×100×18 GCN
(0.5 m × 0.5 m × 20°) with the robot's odometry. S = overlap score of the winner
cells; loop matches: pairs at least 20 frames apart, true if the ground-truth
positions are within 5 m; TP/FP at the paper's threshold t = 0.42 and the
precision–recall curves over all pairs.

    python scripts/mcn_world_corridor.py [OUT] [--quick] [--traversals N] [--step M]
"""
from __future__ import annotations

import argparse
import time

import numpy as np
import yaml

import verdict as V
from mcn_common import (loop_pairs, out_dir, plot_matrices, plot_pr, pr_all, psic_vs_plc_auc, run_collect, summary,
                        winners_list)
from neurosim import eval as ev
from groups.neocortex.mcn import descriptors_to_csr, overlap_score


def network(prediction: str, traversals: int, step: float, noise, dt: float) -> dict:
    groups = {
        "robot": {"type": "io.robot", "params": {"world": "corridor", "trajectory": "route", "route": "line",
                                                 "repeat": traversals, "step": step, "dt": dt,
                                                 "turn_rate": 90.0, "odometry_noise": list(noise)}},
        "camera": {"type": "io.panorama", "params": {"world": "corridor", "width": 256, "height": 48}},
        "template": {"type": "vision.template", "params": {"size": [64, 16], "patch_normalise": 2}},
        "code": {"type": "vision.slsbh", "params": {"m": 4096}},
        "mcn": {"type": "neocortex.minicolumns",
                "params": {"k_max": 100, "k_min": 50, "connections": 800, "cells": 32, "theta": 0.55,
                           "prediction": prediction}},
    }
    links = [{"from": "robot.pose", "to": "camera", "role": "pose"},
             {"from": "robot.time", "to": "camera", "role": "time"},
             {"from": "camera.image", "to": "template"},
             {"from": "template", "to": "code"},
             {"from": "code", "to": "mcn", "role": "in"}]
    if prediction == "sensory":
        groups["gcn"] = {"type": "entorhinal.grid_cells", "size": [100, 100, 18],
                         "params": {"cell_size": [0.5, 0.5], "motion_dt": dt, "start": [50.0, 50.0, 0.0]}}
        links += [{"from": "robot.odometry", "to": "gcn", "role": "motion"},
                  {"from": "gcn.code", "to": "mcn", "role": "gcn"},
                  {"from": "mcn.energy", "to": "gcn", "role": "energy", "delay": 1}]
    return {"network": f"corridor_mcn_{prediction}", "doc": "MCN in the synthetic corridor",
            "groups": groups, "links": links}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?", default=None)
    ap.add_argument("--quick", action="store_true", help="2 traversals at 2 m per frame")
    ap.add_argument("--traversals", type=int, default=5, help="drives along the corridor (back and forth)")
    ap.add_argument("--step", type=float, default=1.0, help="metres between frames (paper: ~1 m)")
    ap.add_argument("--threshold", type=float, default=0.42, help="loop-match threshold t (paper: 0.42)")
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args(argv)
    if a.quick:
        a.traversals, a.step = 2, 2.0
    d = out_dir(a.out, __file__)
    dt = 1.0
    noise = (0.02, 1.0)            # σ_v m/s, σ_ω deg/s of the odometry (1 frame per s)
    res = {"traversals": a.traversals, "step_m": a.step, "threshold": a.threshold, "odometry_noise": noise,
           "radius_m": 5.0, "min_separation": 20, "methods": {}}
    curves, mats, matches = {}, {}, {}
    for name, pred in (("MCN-PLC", "lateral"), ("MCN-PSIC", "sensory")):
        spec_path = d / f"corridor_{pred}.yaml"
        spec_path.write_text(yaml.safe_dump(network(pred, a.traversals, a.step, noise, dt), sort_keys=False))
        t0 = time.perf_counter()
        net, got = run_collect(spec_path, {}, {"w": "mcn.winners", "n": "mcn.n_winners", "pose": "robot.pose",
                                              "code": "code.out"}, None, a.seed, desc=name)
        secs = time.perf_counter() - t0
        n_cells = net.groups["mcn"].mcn.n_cells_total
        net.close()
        D = descriptors_to_csr(winners_list(got["w"], got["n"]), n_cells)
        S = overlap_score(D)
        pose = np.array(got["pose"])
        scores, truth, (i, j) = loop_pairs(S, pose, 5.0, 20)
        p, r = pr_all(scores, truth)
        curves[name] = (p, r)
        mats[name] = S
        c = ev.confusion_at(scores, truth, a.threshold)
        res["methods"][name] = {**summary(p, r), "tp_at_t": c["tp"], "fp_at_t": c["fp"],
                                "precision_at_t": c["precision"], "recall_at_t": c["recall"],
                                "frames": int(S.shape[0]), "seconds": secs}
        det = scores >= a.threshold
        matches[name] = (pose, i[det], j[det], truth[det])
        if "sLSBH pairwise" not in curves:
            Sb = overlap_score(np.array(got["code"]))
            sb, tb, _ = loop_pairs(Sb, pose, 5.0, 20)
            pb, rb = pr_all(sb, tb)
            curves["sLSBH pairwise"] = (pb, rb)
            res["methods"]["sLSBH pairwise"] = summary(pb, rb)
            res["true_pairs"] = int(truth.sum())
            res["candidate_pairs"] = int(truth.size)
    plot_pr(curves, d / "pr_corridor.png", "Synthetic corridor: loop closures (≤ 5 m, ≥ 20 frames)")
    plot_matrices(mats, d / "similarity_corridor.png")
    _plot_matches(matches, d / "matches_corridor.png")
    V.report(d, __file__, claims(res["methods"], a.threshold), res, a,
             {"dataset": "synthetic", "world": "corridor", "traversals": a.traversals, "step_m": a.step,
              "frames": res["methods"]["MCN-PLC"]["frames"]},
             f"verdict of mcn_world_corridor.py (synthetic corridor, {a.traversals} traversals, {a.step:g} m "
             f"per frame{', quick' if a.quick else ''})")
    return res


def claims(m: dict, threshold: float) -> list:
    """The corridor claims of sect. VI (Fig. 7: at t = 0.42 PLC 640 true / 277
    false matches, PSIC 642 / 188) on this run: fewer false matches with PSICs
    for about as many true ones (at least 80 % of PLC's: our reading of 642 vs
    640), hence a higher precision; and the PR curves (Fig. 5)."""
    plc, psic = m["MCN-PLC"], m["MCN-PSIC"]
    paper, where = V.PAPERS["mcn"], "sect. VI, Fig. 7 (corridor)"
    return [
        V.Claim(f"false matches at t={threshold:g}, MCN-PSIC vs MCN-PLC", psic["fp_at_t"], "", V.LOWER,
                V.better_than(plc["fp_at_t"], V.LOWER, "MCN-PLC, same pairs"),
                "PLCs 640 true and 277 false, PSICs 642 true and 188 false matchings", paper, where),
        V.Claim(f"true matches at t={threshold:g}, MCN-PSIC vs MCN-PLC", psic["tp_at_t"], "", V.HIGHER,
                V.at_least(0.8 * plc["tp_at_t"], "80 % of MCN-PLC's"),
                "PSICs keep the true matchings: 642 vs 640 with PLCs", paper, where),
        V.Claim(f"precision at t={threshold:g}, MCN-PSIC vs MCN-PLC", psic["precision_at_t"], "", V.HIGHER,
                V.better_than(plc["precision_at_t"], V.HIGHER, "MCN-PLC"),
                "precision 642/830 = 0.77 with PSICs vs 640/917 = 0.70 with PLCs", paper, where),
        psic_vs_plc_auc(plc["auc"], psic["auc"]),
        V.Claim("AUC, best MCN vs pairwise sLSBH", max(plc["auc"], psic["auc"]), "", V.HIGHER,
                V.better_than(m["sLSBH pairwise"]["auc"], V.HIGHER, "pairwise sLSBH overlap, no MCN"),
                "the same sLSBH codes compared pairwise, without the minicolumns"),
    ]


def _plot_matches(matches, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axs = plt.subplots(len(matches), 1, figsize=(10, 2.2 * len(matches)))
    for ax, (name, (pose, i, j, ok)) in zip(np.atleast_1d(axs), matches.items()):
        t = np.arange(len(pose))
        ax.plot(pose[:, 0], t, color="0.7", lw=0.8)
        for a_, b_, good in zip(i, j, ok):
            ax.plot([pose[a_, 0], pose[b_, 0]], [a_, b_], color="g" if good else "r", lw=0.3, alpha=0.5)
        ax.set_title(f"{name}: {int(ok.sum())} true (green), {int((~ok).sum())} false (red)")
        ax.set_xlabel("x (m)")
        ax.set_ylabel("frame")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
