"""Nordland: summer as database, then winter as query, through the minicolumn
network (``../shared/papers/003_f315cfbc06222fac.txt``; MCN of its ref. [2]).

Input: sLSBH code of the downsampled, patch-normalised frame
(``networks/mcn.yaml``). Compared on the same inputs: the pairwise overlap of
the sLSBH codes (no MCN), MCN with PLCs (``networks/mcn.yaml``) and MCN with
PSICs from a grid-cell network driven by the GPS odometry
(``networks/mcn_gcn.yaml``). The MCN learns on summer and keeps learning on
winter (as an online system does); the GCN restarts at its start packet for the
winter ride (both rides start at Trondheim S). S = overlap score (winter × summer),
ground truth: the same frame ±2; precision–recall of the best match per query
and AUC. θ = 0.55 (the paper's, tuned for NetVLAD codes) and 0.40: with a raw
downsampled image the same place in summer and winter shares only ~38 % of its
sLSBH bits (median; 29 % for unrelated frames), below 0.55.

Inputs (``--input``): ``image`` — the sLSBH code of the downsampled,
patch-normalised frame (``networks/mcn.yaml``); ``gist`` — the sLSBH code of
the gist profiles (``vision.profgab``: one column profile per Gabor
orientation, κ = 2, σ_g = 4 px, λ = 8 px: Tab. II of the gist paper scaled from
its 440-px views to these 64-px frames). The Nordland frames are grey, so the
colour profiles (profcol) are constant, and sLSBH takes one descriptor, so the
luminance profile is left out of the gist code (our choice).

    python scripts/mcn_nordland.py [OUT] [--quick] [--frames N] [--input image gist]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from mcn_common import ROOT, out_dir, plot_matrices, plot_pr, run_collect, winners_list, write_results
from neurosim import eval as ev
from groups.neocortex.mcn import descriptors_to_csr, overlap_score


#: overrides of networks/mcn*.yaml per input descriptor
INPUTS = {"image": {},
          "gist": {"groups.template.type": "vision.profgab",
                   "groups.template.params": {"kappa": 2, "sigma": 4.0, "wavelength": 8.0}}}


def run_mode(spec, n, seed, theta, inp="image"):
    """Summer then winter through one network spec; returns (summer, winter) rows."""
    outputs = {"w": "mcn.winners", "n": "mcn.n_winners", "code": "code.out", "stats": "mcn.stats"}
    ov = {"season": "summer", "groups.frames.params.range": [0, n], "groups.mcn.params.theta": theta,
          **INPUTS[inp]}
    net, s = run_collect(spec, ov, outputs, n, seed, desc=f"{spec.stem} summer")
    state = net.groups["mcn"].get_state()
    net.close()
    ov["season"] = "winter"

    def load(net2):
        net2.groups["mcn"].set_state(state)
    net2, w = run_collect(spec, ov, outputs, n, seed, desc=f"{spec.stem} winter", before=load)
    n_cells = net2.groups["mcn"].mcn.n_cells_total
    net2.close()
    return s, w, n_cells


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?", default=None)
    ap.add_argument("--quick", action="store_true", help="the first 300 frames of each season")
    ap.add_argument("--frames", type=int, default=None, help="frames per season (default all 1,788)")
    ap.add_argument("--tolerance", type=int, default=2, help="ground truth: the same frame ± this")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--theta", type=float, nargs="+", default=[0.55, 0.40],
                    help="activation thresholds θ to run (the paper: 0.55)")
    ap.add_argument("--input", nargs="+", default=["image", "gist"], choices=sorted(INPUTS),
                    help="input descriptors coded by sLSBH (default both)")
    a = ap.parse_args(argv)
    d = out_dir(a.out, __file__)
    n = a.frames or (300 if a.quick else 1788)
    G = ev.frame_ground_truth(n, n, a.tolerance)
    res = {"frames_per_season": n, "tolerance_frames": a.tolerance, "quick": a.quick, "methods": {}}
    curves, mats = {}, {}
    runs = [(f"{kind} θ={th:g} [{inp}]", spec, th, inp) for inp in a.input for th in a.theta
            for kind, spec in (("MCN-PLC", ROOT / "networks/mcn.yaml"), ("MCN-PSIC", ROOT / "networks/mcn_gcn.yaml"))]
    res["inputs"] = a.input
    for name, spec, theta, inp in runs:
        t0 = time.perf_counter()
        s, w, n_cells = run_mode(spec, n, a.seed, theta, inp)
        secs = time.perf_counter() - t0
        Ds = descriptors_to_csr(winners_list(s["w"], s["n"]), n_cells)
        Dw = descriptors_to_csr(winners_list(w["w"], w["n"]), n_cells)
        S = overlap_score(Dw, Ds)
        base = f"sLSBH pairwise [{inp}]"
        if base not in curves:
            Sb = overlap_score(np.array(w["code"]), np.array(s["code"]))
            p, r, _ = ev.precision_recall_best_match(Sb, G)
            curves[base] = (p, r)
            mats[base] = Sb
            res["methods"][base] = {"auc": ev.auc(p, r), "max_f1": ev.max_f1(p, r),
                                    "recall_at_1": ev.recall_at_k(Sb, G, 1)}
        p, r, _ = ev.precision_recall_best_match(S, G)
        curves[name] = (p, r)
        mats[name] = S
        st_s, st_w = np.array(s["stats"]), np.array(w["stats"])
        res["methods"][name] = {
            "auc": ev.auc(p, r), "max_f1": ev.max_f1(p, r), "recall_at_1": ev.recall_at_k(S, G, 1),
            "columns": int(st_w[-1, 3]), "connections": int(st_w[-1, 5]),
            "bursting_share_summer": float(st_s[:, 1].sum() / max(st_s[:, 0].sum(), 1)),
            "bursting_share_winter": float(st_w[:, 1].sum() / max(st_w[:, 0].sum(), 1)),
            "seconds": secs, "frames_per_s": 2 * n / secs}
    plot_pr(curves, d / "pr_nordland.png", f"Nordland winter vs summer ({n} frames, ±{a.tolerance})")
    plot_matrices(mats, d / "similarity_nordland.png")
    write_results(d, res)


if __name__ == "__main__":
    main()
