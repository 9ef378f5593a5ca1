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

Beside every result, on the same frames and in one protocol (``neurosim.eval``:
±2 frames, dark frames — mean ≤ 25 of 255 — skipped as queries and as
database entries): the single patch-normalised image compared by SAD and the
10-frame SeqSLAM-style sequence sum (centred as SeqSLAM, and trailing), with
each MCN's overlap score scored the same way (``same_protocol``).

    python scripts/mcn_nordland.py [OUT] [--quick] [--range A:B] [--frames N] [--input image gist]
                                   [--data-root DIR]

``--range`` selects frames A:B of each season (default: all the data root
holds; ``--quick``: the first 300 of the range; ``--frames N``: the first N).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

import data_options as O
import verdict as V
from mcn_common import ROOT, out_dir, plot_matrices, plot_pr, psic_vs_plc_auc, run_collect, winners_list
from neurosim import eval as ev
from groups.neocortex.mcn import descriptors_to_csr, overlap_score


#: overrides of networks/mcn*.yaml per input descriptor
INPUTS = {"image": {},
          "gist": {"groups.template.type": "vision.profgab",
                   "groups.template.params": {"kappa": 2, "sigma": 4.0, "wavelength": 8.0}}}


def run_mode(spec, rng, seed, theta, inp="image", gcn=None):
    """Summer then winter (frames rng = (A, B) of each) through one network spec;
    returns (summer, winter) rows and the cell count. ``gcn``: a dict that gets
    the grid cells' collapse counts, per season."""
    outputs = {"w": "mcn.winners", "n": "mcn.n_winners", "code": "code.out", "stats": "mcn.stats"}
    n = rng[1] - rng[0]
    ov = {"season": "summer", "groups.frames.params.range": list(rng), "groups.mcn.params.theta": theta,
          **INPUTS[inp]}
    net, s = run_collect(spec, ov, outputs, n, seed, desc=f"{spec.stem} summer")
    state = net.groups["mcn"].get_state()
    _gcn_counts(net, gcn, "summer")
    net.close()
    ov["season"] = "winter"

    def load(net2):
        net2.groups["mcn"].set_state(state)
    net2, w = run_collect(spec, ov, outputs, n, seed, desc=f"{spec.stem} winter", before=load)
    n_cells = net2.groups["mcn"].mcn.n_cells_total
    _gcn_counts(net2, gcn, "winter")
    net2.close()
    return s, w, n_cells


def _gcn_counts(net, into, season):
    if into is not None and "gcn" in net.groups:
        g = net.groups["gcn"].net
        into[season] = {"kept_strongest": g.kept_strongest, "reseeds": g.reseeds}


def main(argv=None):
    ap = O.Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?", default=None)
    ap.add_argument("--quick", action="store_true", help="the first 300 frames of the range")
    O.add_range(ap, "frames of each season")
    ap.add_argument("--frames", type=int, default=None, help="the first N frames of the range")
    ap.add_argument("--tolerance", type=int, default=2, help="ground truth: the same frame ± this")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--theta", type=float, nargs="+", default=[0.55, 0.40],
                    help="activation thresholds θ to run (the paper: 0.55)")
    ap.add_argument("--input", nargs="+", default=["image", "gist"], choices=sorted(INPUTS),
                    help="input descriptors coded by sLSBH (default both)")
    ap.add_argument("--models", nargs="+", default=["MCN-PLC", "MCN-PSIC"], choices=("MCN-PLC", "MCN-PSIC"),
                    help="which networks to run (default both)")
    O.add_data_root(ap)
    a = ap.parse_args(argv)
    if a.frames is not None and a.frames < 1:
        raise O.UsageError(f"--frames {a.frames}: expected at least 1")
    O.use_data_root(a.data_root)
    n_data = min(O.nordland_count("summer"), O.nordland_count("winter"))
    rng = O.first(O.parse_range(a.range, n_data), a.frames or (300 if a.quick else None))
    n = rng[1] - rng[0]
    d = out_dir(a.out, __file__)
    frames = np.arange(*rng)
    G = ev.frame_ground_truth(n, n, a.tolerance)
    _, imgs_s = O.nordland_images("summer", rng)
    _, imgs_w = O.nordland_images("winter", rng)
    valid_w, valid_s = ~ev.dark_frames(imgs_w), ~ev.dark_frames(imgs_s)
    base = ev.image_baselines(imgs_w, imgs_s, frames, frames, a.tolerance)
    res = {"range": list(rng), "frames_per_season": n, "tolerance_frames": a.tolerance, "quick": a.quick,
           "protocol": {"database": "summer", "queries": "winter", "dark_mean_max": ev.DARK_MEAN,
                        "dark_skipped": base.pop("dark"), "sequence_length": ev.SEQUENCE_LENGTH},
           "baselines": {k: ev.summary_row(v) for k, v in base.items()}, "methods": {}}
    curves = {k: (v["precision"], v["recall"]) for k, v in base.items()}
    mats, table = {}, {k: v for k, v in base.items()}
    specs = {"MCN-PLC": ROOT / "networks/mcn.yaml", "MCN-PSIC": ROOT / "networks/mcn_gcn.yaml"}
    runs = [(f"{kind} θ={th:g} [{inp}]", specs[kind], th, inp) for inp in a.input for th in a.theta
            for kind in a.models]
    res["inputs"] = a.input
    for name, spec, theta, inp in runs:
        t0 = time.perf_counter()
        gcn = {}
        s, w, n_cells = run_mode(spec, rng, a.seed, theta, inp, gcn)
        secs = time.perf_counter() - t0
        Ds = descriptors_to_csr(winners_list(s["w"], s["n"]), n_cells)
        Dw = descriptors_to_csr(winners_list(w["w"], w["n"]), n_cells)
        S = overlap_score(Dw, Ds)
        bname = f"sLSBH pairwise [{inp}]"
        if bname not in res["methods"]:
            Sb = overlap_score(np.array(w["code"]), np.array(s["code"]))
            p, r, _ = ev.precision_recall_best_match(Sb, G)
            curves[bname] = (p, r)
            mats[bname] = Sb
            same = ev.place_recognition(Sb, frames, frames, a.tolerance, valid_w, valid_s)
            table[bname] = same
            res["methods"][bname] = {"auc": ev.auc(p, r), "max_f1": ev.max_f1(p, r),
                                     "recall_at_1": ev.recall_at_k(Sb, G, 1), "same_protocol": ev.summary_row(same)}
        p, r, _ = ev.precision_recall_best_match(S, G)
        curves[name] = (p, r)
        mats[name] = S
        same = ev.place_recognition(S, frames, frames, a.tolerance, valid_w, valid_s)
        table[name] = same
        st_s, st_w = np.array(s["stats"]), np.array(w["stats"])
        res["methods"][name] = {
            "auc": ev.auc(p, r), "max_f1": ev.max_f1(p, r), "recall_at_1": ev.recall_at_k(S, G, 1),
            "same_protocol": ev.summary_row(same),
            "columns": int(st_w[-1, 3]), "connections": int(st_w[-1, 5]),
            "bursting_share_summer": float(st_s[:, 1].sum() / max(st_s[:, 0].sum(), 1)),
            "bursting_share_winter": float(st_w[:, 1].sum() / max(st_w[:, 0].sum(), 1)),
            "seconds": secs, "frames_per_s": 2 * n / secs}
        if gcn:
            res["methods"][name]["gcn_collapses"] = gcn
    plot_pr(curves, d / "pr_nordland.png", f"Nordland winter vs summer (frames {rng[0]}:{rng[1]}, ±{a.tolerance})")
    plot_matrices(mats, d / "similarity_nordland.png")
    print(ev.format_comparison(table, f"Nordland frames {rng[0]}:{rng[1]}, summer database, winter queries, "
                                      f"±{a.tolerance} frames, dark frames skipped (model and baselines, "
                                      f"one protocol):"))
    V.report(d, __file__, claims(res, a), res, a,
             {"dataset": "nordland", "seasons": {"database": "summer", "queries": "winter"},
              "frames": list(rng), "frames_per_season": n},
             f"verdict of mcn_nordland.py (Nordland frames {rng[0]}:{rng[1]}{', quick' if a.quick else ''})")
    return res


def claims(res: dict, a) -> list:
    """Paper 003 has no Nordland experiment: its claim that the MCN benefits from
    the odometry (PSIC above PLC, Fig. 5) is tested per θ and input here, and
    the MCN is compared with the baselines of the same run — the SAD of single
    images (neurosim.eval) and the pairwise overlap of its own sLSBH input.
    Every score is the one protocol of the printed table (dark frames skipped)."""
    m = res["methods"]

    def auc(name):
        return m[name]["same_protocol"]["auc"]
    out = []
    for inp in a.input:
        for th in a.theta:
            plc, psic = f"MCN-PLC θ={th:g} [{inp}]", f"MCN-PSIC θ={th:g} [{inp}]"
            if plc in m and psic in m:
                out.append(psic_vs_plc_auc(auc(plc), auc(psic), f" (θ={th:g}, {inp})"))
    runs = {k: v for k, v in m.items() if k.startswith("MCN-")}
    best = max(runs, key=lambda k: runs[k]["same_protocol"]["recall_at_1"])
    out.append(V.Claim(f"recall@1, best MCN ({best}) vs SAD", runs[best]["same_protocol"]["recall_at_1"], "",
                       V.HIGHER, V.better_than(res["baselines"]["SAD"]["recall_at_1"], V.HIGHER,
                                               "SAD of single images, same protocol"),
                       "patch-normalised single images compared by SAD (neurosim.eval), same frames and rule"))
    for inp in a.input:
        mine = [k for k in runs if k.endswith(f"[{inp}]")]
        if not mine:
            continue
        top = max(mine, key=auc)
        out.append(V.Claim(f"AUC, best MCN on {inp} ({top.split(' [')[0]}) vs pairwise sLSBH", auc(top),
                           "", V.HIGHER, V.better_than(auc(f"sLSBH pairwise [{inp}]"), V.HIGHER,
                                                       "pairwise sLSBH overlap, no MCN"),
                           "the same sLSBH codes compared pairwise, without the minicolumns"))
    return out


if __name__ == "__main__":
    O.run_main(main)
