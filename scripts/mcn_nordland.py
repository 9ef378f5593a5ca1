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

    python scripts/mcn_nordland.py [OUT] [--quick] [--calibrate A:B] [--test C:D] [--frames N]
                                   [--input image gist] [--data-root DIR]

Calibration and test (issue 19, item 2): which MCN run the verdict compares
with the baselines — the one of highest recall@1 against SAD, the one of
highest AUC per input against the pairwise sLSBH — is chosen on the
calibration range (``--calibrate``, default frames 100:400) and its figures are
reported on the disjoint test range (``--test``, default 400: to the end;
``--range`` is its alias; ``--quick``: the first 300 of each, 100:400 and
400:700; ``--frames N``: the first N of the test range). The MCNs are run on
both. θ: 0.55 is the paper's (NetVLAD codes, not these frames); 0.40 was set
from the bit overlap above, on frames not recorded — the run measures that
overlap again on the calibration range (``theta_basis``) and prints it.
"""
from __future__ import annotations

import argparse
import sys
import time

import numpy as np

import data_options as O
import verdict as V
from mcn_common import ROOT, out_dir, plot_matrices, plot_pr, psic_vs_plc_auc, run_collect, winners_list
from neurosim import eval as ev
from groups.neocortex.mcn import descriptors_to_csr, overlap_score


#: calibration before the test frames, disjoint (issue 19, item 2)
SPLIT = O.Split(calibrate="100:400", test="400:", quick=300)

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


def score_runs(rng, a, runs, valid, G, label=""):
    """Every MCN run of ``runs`` over frames ``rng`` (summer, then winter), scored in
    the one protocol; returns ({name: result}, {name: S}, {input: sLSBH S}, codes)."""
    frames = np.arange(*rng)
    valid_w, valid_s = valid
    out, mats, pairwise, codes = {}, {}, {}, {}
    for name, spec, theta, inp in runs:
        t0 = time.perf_counter()
        gcn = {}
        s, w, n_cells = run_mode(spec, rng, a.seed, theta, inp, gcn)
        secs = time.perf_counter() - t0
        Ds = descriptors_to_csr(winners_list(s["w"], s["n"]), n_cells)
        Dw = descriptors_to_csr(winners_list(w["w"], w["n"]), n_cells)
        S = overlap_score(Dw, Ds)
        if inp not in pairwise:
            pairwise[inp] = overlap_score(np.array(w["code"]), np.array(s["code"]))
            codes[inp] = (np.array(s["code"]), np.array(w["code"]))
        p, r, _ = ev.precision_recall_best_match(S, G)
        mats[name] = S
        same = ev.place_recognition(S, frames, frames, a.tolerance, valid_w, valid_s)
        st_s, st_w = np.array(s["stats"]), np.array(w["stats"])
        out[name] = {
            "auc": ev.auc(p, r), "max_f1": ev.max_f1(p, r), "recall_at_1": ev.recall_at_k(S, G, 1),
            "same_protocol": ev.summary_row(same), "_same": same, "_pr": (p, r),
            "columns": int(st_w[-1, 3]), "connections": int(st_w[-1, 5]),
            "bursting_share_summer": float(st_s[:, 1].sum() / max(st_s[:, 0].sum(), 1)),
            "bursting_share_winter": float(st_w[:, 1].sum() / max(st_w[:, 0].sum(), 1)),
            "seconds": secs, "frames_per_s": 2 * (rng[1] - rng[0]) / secs}
        if gcn:
            out[name]["gcn_collapses"] = gcn
    return out, mats, pairwise, codes


def theta_basis(pairwise: dict, tolerance: int) -> dict:
    """Per input: the median share of sLSBH bits a winter frame shares with the same
    summer frame, and with unrelated ones (more than ``tolerance`` frames away) —
    the figures θ = 0.40 was set from, measured on the calibration range."""
    out = {}
    for inp, Sb in pairwise.items():
        Sb = np.asarray(Sb, float)
        i, j = np.indices(Sb.shape)
        far = np.abs(i - j) > tolerance
        out[inp] = {"same_place_median": float(np.median(np.diag(Sb))),
                    "unrelated_median": float(np.median(Sb[far])) if far.any() else None}
    return out


def _strip(m: dict) -> dict:
    return {k: v for k, v in m.items() if not k.startswith("_")}


def main(argv=None):
    ap = O.Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("out", nargs="?", default=None)
    ap.add_argument("--quick", action="store_true", help="the first 300 frames of each range")
    O.add_split(ap, SPLIT, "frames of each season", "which MCN run the verdict compares with the baselines")
    ap.add_argument("--frames", type=int, default=None, help="the first N frames of the test range")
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
    cal, rng = O.split_ranges(a, n_data, SPLIT, a.quick, a.frames)
    n = rng[1] - rng[0]
    d = out_dir(a.out, __file__)
    frames = np.arange(*rng)
    specs = {"MCN-PLC": ROOT / "networks/mcn.yaml", "MCN-PSIC": ROOT / "networks/mcn_gcn.yaml"}
    runs = [(f"{kind} θ={th:g} [{inp}]", specs[kind], th, inp) for inp in a.input for th in a.theta
            for kind in a.models]
    # calibration: every run on the calibration frames, to choose the runs the verdict compares
    n_cal = cal[1] - cal[0]
    _, imgs_cs = O.nordland_images("summer", cal)
    _, imgs_cw = O.nordland_images("winter", cal)
    cal_runs, _, cal_pairwise, _ = score_runs(cal, a, runs, (~ev.dark_frames(imgs_cw), ~ev.dark_frames(imgs_cs)),
                                              ev.frame_ground_truth(n_cal, n_cal, a.tolerance))
    chosen = choose(cal_runs, a.input)
    basis = theta_basis(cal_pairwise, a.tolerance)
    for inp, b in basis.items():
        print(f"calibration {O.format_range(cal)} [{inp}]: a winter frame shares {b['same_place_median']:.2f} of its "
              f"sLSBH bits with the same summer frame (median), {b['unrelated_median']:.2f} with unrelated ones",
              file=sys.stderr, flush=True)
    # test
    G = ev.frame_ground_truth(n, n, a.tolerance)
    _, imgs_s = O.nordland_images("summer", rng)
    _, imgs_w = O.nordland_images("winter", rng)
    valid_w, valid_s = ~ev.dark_frames(imgs_w), ~ev.dark_frames(imgs_s)
    base = ev.image_baselines(imgs_w, imgs_s, frames, frames, a.tolerance)
    res = {"range": list(rng), "calibration_range": list(cal), "frames_per_season": n,
           "tolerance_frames": a.tolerance, "quick": a.quick,
           "protocol": {"database": "summer", "queries": "winter", "dark_mean_max": ev.DARK_MEAN,
                        "dark_skipped": base.pop("dark"), "sequence_length": ev.SEQUENCE_LENGTH},
           "baselines": {k: ev.summary_row(v) for k, v in base.items()}, "methods": {}}
    curves = {k: (v["precision"], v["recall"]) for k, v in base.items()}
    mats, table = {}, {k: v for k, v in base.items()}
    res["inputs"] = a.input
    test_runs, test_mats, pairwise, _ = score_runs(rng, a, runs, (valid_w, valid_s), G)
    for inp, Sb in pairwise.items():
        bname = f"sLSBH pairwise [{inp}]"
        p, r, _ = ev.precision_recall_best_match(Sb, G)
        curves[bname] = (p, r)
        mats[bname] = Sb
        same = ev.place_recognition(Sb, frames, frames, a.tolerance, valid_w, valid_s)
        table[bname] = same
        res["methods"][bname] = {"auc": ev.auc(p, r), "max_f1": ev.max_f1(p, r),
                                 "recall_at_1": ev.recall_at_k(Sb, G, 1), "same_protocol": ev.summary_row(same)}
        for name, m in test_runs.items():
            if name.endswith(f"[{inp}]"):
                curves[name] = m["_pr"]
                mats[name] = test_mats[name]
                table[name] = m["_same"]
                res["methods"][name] = _strip(m)
    res["calibration"] = {"range": list(cal), "chosen": chosen, "theta_basis": basis,
                          "methods": {k: _strip(v) for k, v in cal_runs.items()},
                          "best_on_test": choose({k: v for k, v in res["methods"].items() if k.startswith("MCN-")},
                                                 a.input)}
    plot_pr(curves, d / "pr_nordland.png", f"Nordland winter vs summer (frames {rng[0]}:{rng[1]}, ±{a.tolerance})")
    plot_matrices(mats, d / "similarity_nordland.png")
    print(ev.format_comparison(table, f"Nordland frames {rng[0]}:{rng[1]} (test range; calibration "
                                      f"{cal[0]}:{cal[1]}), summer database, winter queries, "
                                      f"±{a.tolerance} frames, dark frames skipped (model and baselines, "
                                      f"one protocol):"))
    calib, test = O.range_report(cal, rng, "Nordland frames",
                                 {f"MCN run {k.replace('_', ' ')}": v for k, v in _flat(chosen).items()},
                                 note="θ = 0.55 is the paper's (NetVLAD codes), 0.40 set from the bit overlap, "
                                      "measured here on the calibration range (theta_basis)")
    calib["theta_basis"] = basis
    measured = dict(res)
    measured["calibration_runs"] = measured.pop("calibration")
    V.report(d, __file__, claims(res, a), measured, a,
             {"dataset": "nordland", "seasons": {"database": "summer", "queries": "winter"},
              "frames": list(rng), "frames_per_season": n},
             f"verdict of mcn_nordland.py (Nordland frames {rng[0]}:{rng[1]}{', quick' if a.quick else ''})",
             calibration=calib, test=test)
    return res


def choose(runs: dict, inputs) -> dict:
    """The runs the verdict compares with the baselines, chosen on ``runs`` (the
    calibration range): the highest recall@1 of all, the highest AUC per input."""
    mcn = {k: v for k, v in runs.items() if k.startswith("MCN-")}
    out = {"recall_at_1": max(mcn, key=lambda k: mcn[k]["same_protocol"]["recall_at_1"]), "auc": {}}
    for inp in inputs:
        mine = [k for k in mcn if k.endswith(f"[{inp}]")]
        if mine:
            out["auc"][inp] = max(mine, key=lambda k: mcn[k]["same_protocol"]["auc"])
    return out


def _flat(chosen: dict) -> dict:
    return {"by recall@1": chosen["recall_at_1"], **{f"by AUC [{k}]": v for k, v in chosen["auc"].items()}}


def claims(res: dict, a) -> list:
    """Paper 003 has no Nordland experiment: its claim that the MCN benefits from
    the odometry (PSIC above PLC, Fig. 5) is tested per θ and input here, and
    the MCN is compared with the baselines of the same run — the SAD of single
    images (neurosim.eval) and the pairwise overlap of its own sLSBH input.
    Every score is the one protocol of the printed table (dark frames skipped);
    the MCN runs compared with the baselines are those chosen on the calibration
    range (``res["calibration"]["chosen"]``), their scores those of the test range."""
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
    chosen = res["calibration"]["chosen"] if "calibration" in res else choose(runs, a.input)
    cal = res.get("calibration", {}).get("range")
    on = f"chosen on frames {cal[0]}:{cal[1]}" if cal else "best"
    best = chosen["recall_at_1"]
    out.append(V.Claim(f"recall@1, MCN {on} ({best}) vs SAD", runs[best]["same_protocol"]["recall_at_1"], "",
                       V.HIGHER, V.better_than(res["baselines"]["SAD"]["recall_at_1"], V.HIGHER,
                                               "SAD of single images, same protocol"),
                       "patch-normalised single images compared by SAD (neurosim.eval), same frames and rule"))
    for inp in a.input:
        top = chosen["auc"].get(inp)
        if top is None:
            continue
        out.append(V.Claim(f"AUC, MCN on {inp} {on} ({top.split(' [')[0]}) vs pairwise sLSBH", auc(top),
                           "", V.HIGHER, V.better_than(auc(f"sLSBH pairwise [{inp}]"), V.HIGHER,
                                                       "pairwise sLSBH overlap, no MCN"),
                           "the same sLSBH codes compared pairwise, without the minicolumns"))
    return out


if __name__ == "__main__":
    O.run_main(main)
