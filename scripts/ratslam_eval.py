"""RatSLAM vs PCNN–RatSLAM (../shared/papers/004_2e60a4223700f367.txt, Table 1 metrics
and the template-activity / experience-map figures) on real and synthetic data.

    python scripts/ratslam_eval.py --dataset nordland [--quick] [--calibrate A:B] [--test C:D] [--out DIR]
                                   [--data-root DIR]
    python scripts/ratslam_eval.py --dataset world-night [--quick]
    python scripts/ratslam_eval.py --dataset tuc-corridor [--quick] [--environment Corridor|Lecture_Hall]
                                   [--calibrate A:B] [--test C:D] [--data-root DIR]

Calibration and test (issue 19, item 2): ``--test`` selects the Nordland frames
of each season, or the TUC odometry rows, every figure is reported on
(``--range`` is its alias); ``--calibrate`` the disjoint ones the tuned values
are chosen on; both are printed and written to results.json. Nordland: the
view-cell threshold σ_th of the sweep is chosen per network on the calibration
frames (highest F1; default 100:400) and its F1 reported on the test frames
(default 400: to the end; ``--quick``: the first 300 of each, 100:400 and
400:700); the networks' own σ_th = 0.085 is OpenRatSLAM's St Lucia value, not
tuned on these frames. TUC: the threshold on the proposals' similarity is
chosen on the calibration rows (default the second half of the log, where it
was first tried: rows 11,346: of the Corridor) among ``--proposal-thresholds``
(the lowest mean error of the map among those that close a loop) and the
test rows are the first half (``--quick``: the first 6,000 rows of each).
``--environment`` the TUC recording (its two files must be in the data root: a
one-line error naming them otherwise).

- nordland: networks/ratslam.yaml and networks/pcnn_ratslam.yaml on the summer
  traverse, then (state carried over, no odometry between the two: a kidnap)
  the winter traverse of the same frames. A winter match is a TP when the
  matched template was created within ±2 frames of the same frame number in
  summer, FP otherwise; a winter frame without a match is a FN (every winter
  frame has its summer place). Relocalisation time: winter frames until the
  current experience is a summer experience within ±2 frames. Also the
  threshold-free ``place_recognition`` recall@1 (each winter frame's nearest
  summer frame by the view cells' d, a hit within ±2 frames). Beside it, on
  the same frames and in one protocol (``neurosim.eval``: ±2 frames, dark
  frames — mean ≤ 25 of 255 — skipped as queries and as database entries): the
  single patch-normalised image compared by SAD, the 10-frame SeqSLAM-style
  sequence sum, and the templates' d scored the same way (``same_protocol``).
- world-night: the campus loop driven three times in the synthetic world with
  dim, fluctuating light and shot/read noise; laps 2–3 are scored with the
  exact poses (TP: the matched template was created within ``radius`` m).
- tuc-corridor: the back end alone (pose cells + experience map) on the wheel
  odometry with the recorded loop proposals as view-cell matches; trajectory
  error of the experience map after a rigid alignment (rotation + translation:
  the map's origin and frame are arbitrary), with and without loops, and a
  diagnostic run fed only the proposals the ground truth says are right (ends
  within 3 m, passed in the same direction). Every loop closure made is
  classified the same way (``tuc_closures.png``). Why loops make the map worse
  here: the proposals, not the back end. In the quick window (rows 0:6,000)
  51 % of the proposals join places more than 3 m apart (the corridor repeats
  itself; 42 of the 68 closures are false, a run of them 86 m off), and the
  only returns to a place there are passes in the *opposite* direction (15
  closures; the 11 same-direction ones join experiences seconds apart, the
  robot standing at the start) — it goes down the corridor and back, and a
  proposal carries no relative heading, so RatSLAM links them as if the robot
  faced the same way: a 180° facing error that folds the map into a few
  metres, which the rigid alignment then centres on the ground truth's
  centroid (x ≈ −20 m). Either kind alone does it (measured: only the true
  proposals, opposite ones included, RMSE 41.7 m; only the same-direction
  ones, false included, 32.5 m); with the true same-direction ones alone it is
  9.61 m against 9.65 m without loops, because the quick window holds no
  return to a place passed the same way. Over the whole log (RMSE): 48.2 m
  with the proposals, 59.6 m of odometry alone, 13.4 m (8.9 m on the final
  map) with the true same-direction ones (the claim holds there, mean 42.0 m
  against 50.8 m, with 39 opposite-direction and 122 false closures among
  478). These figures keep every proposal (σ = 0, ``--proposal-thresholds 0``).
  A threshold on the proposals' similarity, tried on rows 11,346: as a
  calibration range, did not make the loops beat the odometry there (σ = 0.7:
  RMSE 35.8 m against 33.3 m; σ ≥ 0.8 leaves no closure); the threshold is now
  chosen on the calibration rows in each run (issue 19, item 2: in the quick
  windows σ = 0.6, chosen on rows 11,346:17,346, gives a mean error of 12.8 m on
  rows 0:6,000 against 32.7 m with σ = 0 and 7.34 m without loops). Odometry
  scale (Σ link lengths 223.7 m against 219.4 m of ground-truth path in the
  quick window), time step (every 5th row of the 10 Hz log, dt = 0.5 s), the
  relaxation (OpenRatSLAM's γ = 0.5, 20 sweeps) and the feeding of the proposals
  (t1 now, t2 earlier; the GT of both ends agrees with the closures made) were
  checked and are not the cause.

Prints the verdict of the paper's claims (``verdict.py``) and writes
``results.json`` and PNG figures into the output folder (default
``results/ratslam_eval/<dataset>``).
"""
from __future__ import annotations

import copy
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

import data_options as O  # noqa: E402
import verdict as V  # noqa: E402
from neurosim import EndOfData  # noqa: E402
from neurosim import eval as ev  # noqa: E402
from neurosim.eval import trajectory_error  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402

NETWORKS = {"ratslam": ROOT / "networks" / "ratslam.yaml", "pcnn_ratslam": ROOT / "networks" / "pcnn_ratslam.yaml"}
RATSLAM_GROUPS = ("view", "pose", "map")
TRACE = {"view": ("id", "new", "best", "difference"), "map": ("current", "action"), "pose": ("energy",)}


def _tqdm(it, **kw):
    try:
        from tqdm import tqdm
        return tqdm(it, **kw)
    except ImportError:      # pragma: no cover
        return it


def run_net(net, steps, label, extra=(), on_step=None) -> dict:
    """Step ``net`` up to ``steps`` times (or to the end of its data) and trace the
    RatSLAM outputs and ``extra`` (group, output) pairs per step."""
    keys = [(g, o) for g, outs in TRACE.items() for o in outs] + [("map", "pose"), ("pose", "pose")] + list(extra)
    trace = {f"{g}.{o}": [] for g, o in keys}
    n = steps if steps is not None else (net.default_steps() or 10 ** 9)
    t0 = time.perf_counter()
    done = 0
    for k in _tqdm(range(n), desc=label, leave=False, mininterval=1.0):
        if on_step is not None:
            on_step(net, k)
        try:
            net.step()
        except EndOfData:
            break
        done += 1
        for g, o in keys:
            trace[f"{g}.{o}"].append(np.array(net.groups[g].out[o]).copy())
    dt = time.perf_counter() - t0
    out = {k: np.array(v).reshape(len(v), -1).squeeze(-1) if np.array(v).size == len(v) else np.array(v)
           for k, v in trace.items()}
    out["steps"] = done
    out["seconds"] = dt
    return out


def carry_state(src, dst):
    for g in RATSLAM_GROUPS:
        dst.groups[g].set_state(copy.deepcopy(src.groups[g].get_state()))


def confusion(tp, fp, fn) -> dict:
    p = tp / (tp + fp) if tp + fp else 0.0
    r = tp / (tp + fn) if tp + fn else 0.0
    return {"tp": int(tp), "fp": int(fp), "fn": int(fn), "precision": p, "recall": r,
            "f1": 2 * p * r / (p + r) if p + r else 0.0}


#: view-cell thresholds σ_th swept on Nordland: two looser ones, the St Lucia 0.085, the paper's
#: 0.07 and tighter ones
SWEEP = (0.12, 0.10, 0.085, 0.07, 0.06, 0.05, 0.04, 0.03, 0.02)


def score_winter(new, vid, frames, created_frame, tol) -> dict:
    """TP/FP/FN of the winter matches: TP when the matched template was created in
    summer within ±tol of the same frame number; a winter frame without a match is a FN."""
    tp = fp = fn = fp_winter = 0
    for k in range(len(vid)):
        if new[k] or vid[k] < 0:
            fn += 1
            continue
        season, f = created_frame.get(int(vid[k]), ("?", -10 ** 9))
        if season == "summer" and abs(f - int(frames[k])) <= tol:
            tp += 1
        else:
            fp += 1
            fp_winter += season == "winter"
    return {**confusion(tp, fp, fn), "fp_to_winter_templates": fp_winter}


def sweep_view_cells(views: dict, frames: dict, params: dict, thresholds, tol: int) -> list[dict]:
    """Re-run ``ratslam.view_cells`` (``params`` as in the network but σ_th) on the
    recorded template sequences (summer, then winter) for each threshold."""
    from groups.ratslam.view_cells import ViewCells
    from neurosim.testing import drive
    rows = []
    for thr in thresholds:
        seq = np.concatenate([views["summer"], views["winter"]])
        h = drive(ViewCells, {**params, "threshold": float(thr)}, {"view": [seq[0].copy()]}, size=len(seq) + 1)
        new = np.zeros(len(seq), bool)
        vid = np.zeros(len(seq), np.int64)
        for k in range(len(seq)):
            h.feed("view", seq[k])
            h.step()
            new[k] = h.out["new"][0]
            vid[k] = h.out["id"][0]
        n_s = len(views["summer"])
        fr = np.concatenate([frames["summer"], frames["winter"]])
        created = {}
        for k in np.flatnonzero(new):
            created[int(vid[k])] = ("summer" if k < n_s else "winter", int(fr[k]))
        m = score_winter(new[n_s:], vid[n_s:], frames["winter"], created, tol)
        rows.append({"threshold": float(thr), **m, "templates_summer": int(new[:n_s].sum()),
                     "templates_winter": int(new[n_s:].sum())})
    return rows


def recall_at_1(summer, winter, f_summer, f_winter, tol: int, shift: int, step: int = 1) -> dict:
    """Threshold-free place recognition on the recorded templates: each winter frame's
    nearest summer frame (every summer frame's template, not only the stored ones) by
    d of eqs. 9–10 (the view cells' brute-force kernel); a hit when it is within ±tol
    frame numbers. Separates the template's discriminability from the threshold and
    from template creation."""
    from groups.ratslam.view_cells import NOT_COMPARED, match_kernel, shifted_views
    S = np.asarray(summer, np.float32)
    if S.ndim == 2:
        S = S[:, None, :]
    n, ny, nx = S.shape
    T = np.ascontiguousarray(S.transpose(0, 2, 1)).reshape(n, -1)
    n_off = (2 * shift) // step + 1
    V = np.zeros((1, ny * (nx - 2 * shift)), np.float32)
    d = np.full(n, NOT_COMPARED, np.float32)
    cand = np.zeros(n + 4, np.int64)
    hits = []
    W = np.asarray(winter, np.float32)
    Dm = np.zeros((len(W), n))
    for k, w in enumerate(W):
        w = np.ascontiguousarray(w.reshape(ny, nx))
        shifted_views(w, shift, step, False, V)
        b, _, _ = match_kernel(T, np.zeros(n, np.float32), n, V, n_off, ny * step, V.shape[1], 0.0, False, 0.0,
                               cand, d)
        hits.append(abs(int(f_summer[b]) - int(f_winter[k])) <= tol)
        Dm[k] = d
    hits = np.array(hits, bool)
    return {"recall_at_1": float(hits.mean()) if len(hits) else 0.0, "frames": int(len(hits)),
            "chance": float(min(1.0, (2 * tol / max(1, np.median(np.diff(np.sort(f_summer)))) + 1) / max(1, n))),
            "differences": Dm}


def compare_sweeps(sweeps: dict) -> dict:
    """Per threshold: does PCNN beat the plain template (F1; TP and FP)?"""
    a, b = sweeps.get("ratslam"), sweeps.get("pcnn_ratslam")
    if not a or not b:
        return {}
    per = []
    for ra, rb in zip(a, b):
        per.append({"threshold": ra["threshold"], "f1_plain": ra["f1"], "f1_pcnn": rb["f1"],
                    "pcnn_higher_f1": rb["f1"] > ra["f1"],
                    "pcnn_more_tp_fewer_fp": rb["tp"] > ra["tp"] and rb["fp"] < ra["fp"],
                    "pcnn_higher_precision": rb["precision"] > ra["precision"]})
    return {"per_threshold": per, "pcnn_beats_plain_f1_at_any": any(r["pcnn_higher_f1"] for r in per),
            "pcnn_more_tp_fewer_fp_at_any": any(r["pcnn_more_tp_fewer_fp"] for r in per),
            "best_f1_plain": max(r["f1"] for r in a), "best_f1_pcnn": max(r["f1"] for r in b)}


def plot_sweep(path: Path, sweeps: dict):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    for name, rows in sweeps.items():
        thr = [r["threshold"] for r in rows]
        ax[0].plot(thr, [r["precision"] for r in rows], "o-", label=f"{name} precision")
        ax[0].plot(thr, [r["recall"] for r in rows], "s--", label=f"{name} recall")
        ax[1].plot(thr, [r["f1"] for r in rows], "o-", label=name)
    for a in ax:
        a.axvline(0.07, color="0.5", lw=0.8, ls=":")
        a.axvline(0.085, color="0.5", lw=0.8, ls="--")
        a.set_xlabel("view-cell threshold σ_th")
        a.legend(fontsize=8)
    ax[0].set_title("Nordland winter vs summer: precision / recall")
    ax[1].set_title("F1 (dotted: paper 0.07, dashed: St Lucia 0.085)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ------------------------------------------------------------------ figures
def plot_run(path: Path, title: str, traces: list[dict], gt_xy: np.ndarray, map_state: dict, boundaries=()):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(13, 5))
    vt = np.concatenate([t["view.id"] for t in traces])
    ex = np.concatenate([t["map.current"] for t in traces])
    steps = np.arange(len(vt))
    ax[0].plot(steps, ex, ".", ms=1.5, color="tab:blue", label="active experience")
    ax[0].plot(steps, vt, ".", ms=1.5, color="tab:red", label="active view template")
    for b in boundaries:
        ax[0].axvline(b, color="k", lw=0.8, ls="--")
    ax[0].set_xlabel("step")
    ax[0].set_ylabel("id")
    ax[0].legend(loc="upper left", markerscale=6)
    ax[0].set_title(f"{title}: template and experience activity")
    # experience map, rigidly aligned to the ground truth through the per-step poses
    est = np.concatenate([t["map.pose"][:, :2] for t in traces])
    ok = np.isfinite(gt_xy).all(1)
    R, tvec = _rigid(est[ok], gt_xy[ok])
    nodes = np.c_[map_state["x"], map_state["y"]] @ R.T + tvec
    ax[1].plot(gt_xy[:, 0], gt_xy[:, 1], "-", color="0.6", lw=2, label="ground truth")
    for a, b in zip(map_state["from"], map_state["to"]):
        ax[1].plot(nodes[[a, b], 0], nodes[[a, b], 1], "-", color="tab:blue", lw=0.6)
    ax[1].plot(nodes[:, 0], nodes[:, 1], ".", ms=2, color="tab:blue", label="experience map")
    ax[1].set_aspect("equal", adjustable="datalim")
    ax[1].legend(loc="best")
    ax[1].set_title("experience map over the ground truth (rigid alignment)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _rigid(est, ref):
    me, mr = est.mean(0), ref.mean(0)
    H = (est - me).T @ (ref - mr)
    U, _, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(Vt.T @ U.T))
    R = Vt.T @ np.diag([1.0, d]) @ U.T
    return R, mr - me @ R.T


def plot_metrics(path: Path, results: dict, title: str):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    names = list(results)
    fig, ax = plt.subplots(1, 3, figsize=(11, 3.5))
    for i, key in enumerate(("tp", "fp", "f1")):
        ax[i].bar(names, [results[n]["metrics"][key] for n in names], color=["tab:blue", "tab:red"][:len(names)])
        ax[i].set_title(key.upper())
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------- nordland
def nordland_baselines(rng) -> tuple[dict, dict]:
    """SAD and SeqSLAM-style baselines on frames A:B (summer database, winter
    queries, frame numbers ±20 s = ±2 frames), and the dark masks."""
    f_s, imgs_s = O.nordland_images("summer", rng)
    f_w, imgs_w = O.nordland_images("winter", rng)
    base = ev.image_baselines(imgs_w, imgs_s, f_w, f_s, tolerance=20)
    return base, {"summer": f_s, "winter": f_w, "valid_summer": ~ev.dark_frames(imgs_s),
                  "valid_winter": ~ev.dark_frames(imgs_w)}


def nordland_traces(name: str, path: Path, frames, extra=(("camera", "frame"), ("camera", "pose"),
                                                          ("camera", "gt_valid"), ("template", "out"))):
    """One network on the summer then (state carried over) the winter frames A:B."""
    nets, traces = {}, {}
    for season in ("summer", "winter"):
        net = build(load_spec(path, {"range": list(frames), "season": season}), seed=0)
        if season == "winter":
            carry_state(nets["summer"], net)
        traces[season] = run_net(net, None, f"{name} {season}", extra=list(extra))
        nets[season] = net
    return nets, traces


def calibrate_threshold(name: str, path: Path, cal, tol: int = 20) -> dict:
    """σ_th of the highest F1 of the view-cell sweep on the calibration frames."""
    nets, tr = nordland_traces(f"{name} calibration", path, cal, (("camera", "frame"), ("template", "out")))
    vp = nets["summer"].groups["view"].p
    params = {k: vp[k] for k in ("shift", "step", "panoramic", "mean_prefilter", "prefilter_epsilon")}
    rows = sweep_view_cells({"summer": tr["summer"]["template.out"], "winter": tr["winter"]["template.out"]},
                            {"summer": tr["summer"]["camera.frame"], "winter": tr["winter"]["camera.frame"]},
                            params, SWEEP, tol)
    best = max(rows, key=lambda r: r["f1"])          # the first of the highest F1 in SWEEP's order
    return {"threshold": best["threshold"], "f1": best["f1"], "range": list(cal), "sweep": rows}


def eval_nordland(out: Path, quick: bool, rng=None, cal=None) -> dict:
    if rng is None:
        rng = (0, min(O.nordland_count("summer"), O.nordland_count("winter")))
    rng = O.first(rng, 300 if quick else None)
    frames = list(rng)
    results, sweeps, calib = {}, {}, {}
    base, masks = nordland_baselines(rng)
    dark = base.pop("dark")
    table = dict(base)
    for name, path in NETWORKS.items():
        if cal is not None:
            calib[name] = calibrate_threshold(name, path, cal)
            print(f"{name}: σ_th = {calib[name]['threshold']:g} chosen on frames {O.format_range(cal)} "
                  f"(F1 {calib[name]['f1']:.3f} there)", file=sys.stderr, flush=True)
        nets, traces = nordland_traces(name, path, frames)
        s, w = traces["summer"], traces["winter"]
        n_s = s["steps"]
        # template → (season, frame) of its creation
        created_frame = {}
        for tr, season in ((s, "summer"), (w, "winter")):
            for k in np.flatnonzero(tr["view.new"]):
                created_frame[int(tr["view.id"][k])] = (season, int(tr["camera.frame"][k]))
        exp_created = {}
        for tr, season in ((s, "summer"), (w, "winter")):
            for k in np.flatnonzero(tr["map.action"] == 1):
                exp_created[int(tr["map.current"][k])] = (season, int(tr["camera.frame"][k]))
        tol = 20          # ±2 frames = ±20 s of video (frames are 10 s apart)
        scored = score_winter(w["view.new"], w["view.id"], w["camera.frame"], created_frame, tol)
        fp_winter = scored.pop("fp_to_winter_templates")
        # the view cells alone at each threshold of SWEEP, on this network's templates
        vp = nets["summer"].groups["view"].p
        params = {k: vp[k] for k in ("shift", "step", "panoramic", "mean_prefilter", "prefilter_epsilon")}
        t_sw = time.perf_counter()
        sweeps[name] = sweep_view_cells({"summer": s["template.out"], "winter": w["template.out"]},
                                        {"summer": s["camera.frame"], "winter": w["camera.frame"]},
                                        params, SWEEP, tol)
        sweep_s = time.perf_counter() - t_sw
        r_at_1 = recall_at_1(s["template.out"], w["template.out"], s["camera.frame"], w["camera.frame"], tol,
                             int(vp.shift), int(vp.step))
        Dm = r_at_1.pop("differences")
        if not (np.array_equal(s["camera.frame"], masks["summer"]) and np.array_equal(w["camera.frame"], masks["winter"])):
            raise RuntimeError("the traced frames are not the frames of the baselines")
        same = ev.place_recognition(Dm, w["camera.frame"], s["camera.frame"], tol, masks["valid_winter"],
                                    masks["valid_summer"], lower_is_better=True)
        table[f"{name} templates (d)"] = same
        r_at_1["same_protocol"] = ev.summary_row(same)
        own = [r for r in sweeps[name] if abs(r["threshold"] - vp.threshold) < 1e-12]
        sweep_consistent = bool(own) and all(own[0][k] == scored[k] for k in ("tp", "fp", "fn"))
        summer_matches = int(np.sum(~s["view.new"].astype(bool)))
        summer_true = 0
        for k in np.flatnonzero(~s["view.new"].astype(bool)):
            f = created_frame.get(int(s["view.id"][k]), ("?", -10 ** 9))[1]
            summer_true += abs(f - int(s["camera.frame"][k])) <= tol
        reloc = None
        for k in range(w["steps"]):
            season, f = exp_created.get(int(w["map.current"][k]), ("?", -10 ** 9))
            if season == "summer" and abs(f - int(w["camera.frame"][k])) <= tol:
                reloc = k
                break
        correct_exp = np.array([exp_created.get(int(c), ("?", -10 ** 9))[0] == "summer"
                                and abs(exp_created[int(c)][1] - int(fr)) <= tol
                                for c, fr in zip(w["map.current"], w["camera.frame"])])
        gt = np.concatenate([s["camera.pose"][:, :2], w["camera.pose"][:, :2]])
        est = np.concatenate([s["map.pose"][:, :2], w["map.pose"][:, :2]])
        net = nets["winter"]
        m = net.groups["map"].map()
        results[name] = {
            "metrics": scored, "winter_fp_to_winter_templates": fp_winter,
            "place_recognition": r_at_1,
            "threshold": float(vp.threshold), "sweep_reproduces_run": sweep_consistent, "sweep_s": sweep_s,
            "summer_matches": summer_matches, "summer_matches_within_2_frames": int(summer_true),
            "templates": int(net.groups["view"].out["count"][0]),
            "templates_summer": int(s["view.new"].sum()), "templates_winter": int(w["view.new"].sum()),
            "experiences": int(len(m["x"])), "links": int(len(m["from"])),
            "loop_closures_winter": int(np.sum(w["map.action"] == 2)),
            "relocalisation_frames": reloc,
            "winter_frames_on_correct_summer_experience": int(correct_exp.sum()),
            "ate_summer_m": trajectory_error(s["map.pose"][:, :2], s["camera.pose"][:, :2]),
            "ate_winter_m": trajectory_error(w["map.pose"][:, :2], w["camera.pose"][:, :2]),
            "ate_both_m": trajectory_error(est, gt),
            "steps": {"summer": n_s, "winter": w["steps"]},
            "steps_per_s": (n_s + w["steps"]) / (s["seconds"] + w["seconds"]),
        }
        plot_run(out / f"nordland_{name}.png", f"Nordland {name}", [s, w], gt, m, boundaries=[n_s])
        print(f"{name}: {_confusion_text(scored)}, relocalised after {reloc} winter frames", file=sys.stderr,
              flush=True)
    plot_metrics(out / "nordland_metrics.png", results, "Nordland winter vs summer")
    plot_sweep(out / "nordland_threshold_sweep.png", sweeps)
    for name, rows in sweeps.items():
        for r in rows:
            print(f"{name:13s} σ_th={r['threshold']:.3f}  TP {r['tp']:4d}  FP {r['fp']:4d}  FN {r['fn']:4d}  "
                  f"P {r['precision']:.3f}  R {r['recall']:.3f}  F1 {r['f1']:.3f}  "
                  f"(FP to winter templates {r['fp_to_winter_templates']})", file=sys.stderr, flush=True)
    print(ev.format_comparison(table, f"Nordland frames {rng[0]}:{rng[1]}, summer database, winter queries, "
                                      f"±2 frames, dark frames skipped (templates and baselines, one protocol):"),
          flush=True)
    return {"dataset": "nordland", "frames": frames, "tolerance_frames": 2, "networks": results,
            "baselines": {k: ev.summary_row(v) for k, v in base.items()},
            "protocol": {"database": "summer", "queries": "winter", "tolerance_frames": 2,
                         "dark_mean_max": ev.DARK_MEAN, "dark_skipped": dark},
            "threshold_sweep": {"thresholds": list(SWEEP), "note": "view cells re-run on each network's recorded "
                                "templates (summer then winter); the pose cells and map do not affect matches; "
                                "best_f1_* of pcnn_vs_plain is the best on the test frames themselves (not a "
                                "test: the claim uses the σ_th chosen on the calibration frames)",
                                "networks": sweeps, "pcnn_vs_plain": compare_sweeps(sweeps),
                                "calibrated": at_calibrated(sweeps, calib)}}


def at_calibrated(sweeps: dict, calib: dict) -> dict:
    """Per network: σ_th chosen on the calibration frames and the test row of the
    sweep at it (TP, FP, FN, F1 on the test frames)."""
    out = {}
    for name, c in calib.items():
        row = next(r for r in sweeps[name] if abs(r["threshold"] - c["threshold"]) < 1e-12)
        out[name] = {"threshold": c["threshold"], "calibration_range": c["range"], "calibration_f1": c["f1"],
                     "calibration_sweep": c["sweep"], "test": row}
    return out


# ------------------------------------------------------------- world-night
def _world_spec(base: Path, out: Path, quick: bool, name: str) -> Path:
    """The network's RatSLAM part with the synthetic world as its source."""
    doc = yaml.safe_load(base.read_text())
    inc = doc.pop("include", None)
    if inc:                                    # merge the variant over its base by hand
        parent = yaml.safe_load((base.parent / inc).read_text())
        parent["params"].update(doc.get("params", {}))
        parent["groups"].update(doc.get("groups", {}))
        parent["links"] += doc.get("links", [])
        parent["network"] = doc["network"]
        doc = parent
    p = doc["params"]
    p.pop("season")
    p.pop("range")
    p.update({"cell_size": 1.0, "threshold": 0.085, "shift": 5})
    doc["groups"].pop("camera")
    doc["groups"]["robot"] = {"type": "io.robot", "params": {
        "world": "campus", "trajectory": "route", "route": "loop", "closed": True, "repeat": 3,
        "step": 0.5 if quick else 0.25, "odometry_noise": [0.02, 2.0], "dt": 0.1}}
    doc["groups"]["camera"] = {"type": "io.panorama", "params": {
        "world": "campus", "width": 240, "height": 40, "illumination": 0.2, "photons": 1000.0,
        "read_noise": 0.005, "bits": 8}}
    doc["groups"]["view"]["params"]["panoramic"] = True
    doc["groups"]["pose"]["params"]["dt"] = 0.1
    doc["groups"]["map"]["params"]["dt"] = 0.1
    links = [l for l in doc["links"] if not str(l["from"]).startswith("camera.delta")]
    links += [{"from": "robot.pose", "to": "camera", "role": "pose"},
              {"from": "robot.time", "to": "camera", "role": "time"},
              {"from": "robot.odometry", "to": "pose", "role": "odometry"},
              {"from": "robot.odometry", "to": "map", "role": "odometry"}]
    doc["links"] = links
    doc["record"] = []
    doc["network"] = f"{name}_world_night"
    path = out / f"{name}_world_night.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def eval_world_night(out: Path, quick: bool, radius: float = 1.0) -> dict:
    results = {}
    for name, base in NETWORKS.items():
        spec_path = _world_spec(base, out, quick, name)
        net = build(load_spec(spec_path), seed=0)
        rng = np.random.default_rng(7)
        level = {"v": 0.2}

        def flicker(net, k):
            # dim light: a slow drift between 10 % and 30 % of daylight, ±20 % frame-to-frame flicker
            level["v"] = float(np.clip(level["v"] + rng.normal(0, 0.01), 0.1, 0.3))
            net.groups["camera"].p.set("illumination", level["v"] * float(rng.uniform(0.8, 1.2)))

        tr = run_net(net, None, f"{name} world-night", extra=[("robot", "pose")], on_step=flicker)
        n = tr["steps"]
        lap = n // 3
        pos = tr["robot.pose"][:, :2]
        created = {}
        for k in np.flatnonzero(tr["view.new"]):
            created[int(tr["view.id"][k])] = k
        tp = fp = fn = 0
        for k in range(lap, n):
            if tr["view.new"][k] or tr["view.id"][k] < 0:
                fn += 1
                continue
            c = created.get(int(tr["view.id"][k]))
            if c is not None and np.hypot(*(pos[c] - pos[k])) <= radius and k - c >= lap // 2:
                tp += 1
            else:
                fp += 1
        m = net.groups["map"].map()
        results[name] = {"metrics": confusion(tp, fp, fn), "templates": int(net.groups["view"].out["count"][0]),
                         "experiences": len(m["x"]), "links": len(m["from"]),
                         "loop_closures": int(np.sum(tr["map.action"] == 2)),
                         "ate_m": trajectory_error(tr["map.pose"][:, :2], pos),
                         "steps": n, "steps_per_s": n / tr["seconds"]}
        plot_run(out / f"world_night_{name}.png", f"world-night {name}", [tr], pos, m, boundaries=[lap, 2 * lap])
        print(f"{name}: {_confusion_text(results[name]['metrics'])}", file=sys.stderr, flush=True)
    plot_metrics(out / "world_night_metrics.png", results, "synthetic campus at night, laps 2–3")
    return {"dataset": "world-night", "radius_m": radius, "networks": results}


# ------------------------------------------------------------ tuc-corridor
def _tuc_spec(out: Path, rng, threshold: float, label: str, environment: str = "Corridor") -> Path:
    base = yaml.safe_load(NETWORKS["ratslam"].read_text())
    p = base["params"]
    doc = {"schema_version": 1, "network": f"ratslam_tuc_{label}",
           "doc": f"RatSLAM back end on the TUC {environment} odometry with the recorded loop proposals",
           "groups": {
               "log": {"type": "io.tuc_log", "params": {"every": 5, "environment": environment,
                                                        "range": list(rng)}},
               "view": {"type": "ratslam.external_view_cells", "size": 10000,
                        "params": {"threshold": threshold, "gap": 20}},
               "pose": {"type": "ratslam.pose_cells", "params": {
                   "dim_xy": p["dim_xy"], "dim_th": p["dim_th"], "cell_size": 1.0, "dt": 0.5,
                   "inject_energy": p["inject_energy"]}},
               "map": {"type": "ratslam.experience_map", "params": {
                   "threshold": p["exp_threshold"], "correction": p["correction"], "loops": p["loops"],
                   "dim_xy": p["dim_xy"], "dim_th": p["dim_th"], "dt": 0.5}}},
           "links": [{"from": "log.loops", "to": "view", "role": "loops"},
                     {"from": "log.n_loops", "to": "view", "role": "n_loops"},
                     {"from": "log.odometry", "to": "pose", "role": "odometry"},
                     {"from": "view.id", "to": "pose", "role": "template"},
                     {"from": "log.odometry", "to": "map", "role": "odometry"},
                     {"from": "pose.pose", "to": "map", "role": "pose"},
                     {"from": "view.id", "to": "map", "role": "template"}]}
    path = out / f"ratslam_tuc_{label}.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


#: a proposal or a loop closure is true when the ground-truth positions of its two ends lie within this
#: radius (tuc_corridor/SOURCE.txt: "e.g. 1-3 m"); its two passes go the same way when the ground-truth
#: headings differ by less than 90°
TUC_RADIUS = 3.0
#: a revisit is a return to a place (within TUC_RADIUS, same direction) after at least this much ground-truth
#: path, so that standing still is not one
TUC_RETURN_PATH = 10.0
#: kinds of a proposal or closure, by the ground truth of its two ends
TRUE_SAME, TRUE_OPPOSITE, FALSE = "true_same_direction", "true_opposite_direction", "false"
KINDS = (TRUE_SAME, TRUE_OPPOSITE, FALSE)


def pair_kinds(gt_a, gt_b, radius: float = TUC_RADIUS) -> np.ndarray:
    """Per pair of ground-truth poses (x, y, yaw) rows: 0 = true and the same direction,
    1 = true but opposite directions (|Δyaw| ≥ 90°), 2 = false (farther than ``radius``)."""
    a, b = np.atleast_2d(np.asarray(gt_a, float)), np.atleast_2d(np.asarray(gt_b, float))
    near = np.hypot(a[:, 0] - b[:, 0], a[:, 1] - b[:, 1]) <= radius
    dyaw = np.abs((a[:, 2] - b[:, 2] + np.pi) % (2 * np.pi) - np.pi)
    return np.where(near, np.where(dyaw < np.pi / 2, 0, 1), 2)


def _kind_counts(k: np.ndarray) -> dict:
    return {name: int(np.sum(k == i)) for i, name in enumerate(KINDS)}


def proposal_kinds(log) -> np.ndarray:
    """Kind (:func:`pair_kinds`) of every row of a built ``io.tuc_log``'s loops table
    (steps × rows; −1 for padding and for proposals pointing before the range)."""
    loops = log._columns["loops"]
    here = np.repeat(log._columns["pose"][:, None, :], loops.shape[1], axis=1)
    valid = loops[:, :, 2] >= 0
    kinds = np.full(loops.shape[:2], -1, np.int64)
    if valid.any():
        then = log.log.gt_pose_at(loops[:, :, 0][valid].astype(np.float64))
        kinds[valid] = pair_kinds(here[valid], then)
    return kinds


def keep_proposals(log, keep: np.ndarray) -> None:
    """Turn down the proposals of a built ``io.tuc_log`` where ``keep`` (steps × rows)
    is False (their step of t2 becomes −1: the view cells skip them)."""
    log._columns["loops"][:, :, 2][~keep] = -1.0


def closure_kinds(tr: dict) -> np.ndarray:
    """Kind of each loop closure of a traced run (``map.action`` 2): the ground truth
    now against the ground truth when the experience it closes on was created."""
    act, cur, gt = tr["map.action"], tr["map.current"], tr["log.pose"]
    created = {}
    for k in np.flatnonzero(act == 1):
        created.setdefault(int(cur[k]), int(k))
    ks = np.flatnonzero(act == 2)
    if not ks.size:
        return np.zeros(0, np.int64)
    then = np.array([created.get(int(cur[k]), int(k)) for k in ks])
    return pair_kinds(gt[ks], gt[then])


def same_direction_revisits(gt, radius: float = TUC_RADIUS, min_path: float = TUC_RETURN_PATH) -> int:
    """Steps whose ground-truth place was passed before in the same direction, at
    least ``min_path`` metres of ground-truth path earlier: the steps where a
    correct (RatSLAM-directional) loop closure can happen at all."""
    gt = np.asarray(gt, float)
    s = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(gt[:, :2], axis=0).T))])
    n = 0
    for k in range(len(gt)):
        j = np.flatnonzero(s <= s[k] - min_path)
        if j.size and (pair_kinds(np.repeat(gt[k:k + 1], j.size, 0), gt[j], radius) == 0).any():
            n += 1
    return n


def _tuc_run(out, rng, thr, label, environment, keep=None) -> dict:
    """One back-end run on the log; ``keep(kinds)`` (optional) selects the proposals
    it may use from their ground-truth kinds (:func:`proposal_kinds`)."""
    net = build(load_spec(_tuc_spec(out, rng, thr, label, environment)), seed=0)
    log = net.groups["log"]
    kinds = proposal_kinds(log)
    if keep is not None:
        keep_proposals(log, keep(kinds))
    tr = run_net(net, None, f"tuc {label}", extra=[("log", "pose")])
    gt = tr["log.pose"][:, :2]
    m = net.groups["map"].map()
    final = np.c_[m["x"], m["y"]][np.maximum(tr["map.current"], 0)]
    res = {"ate_m": trajectory_error(tr["map.pose"][:, :2], gt),
           "final_map_ate_m": trajectory_error(final, gt),
           "experiences": len(m["x"]), "links": len(m["from"]),
           "loop_closures": int(np.sum(tr["map.action"] == 2)),
           "loop_closure_kinds": _kind_counts(closure_kinds(tr)),
           "view_matches": int(np.sum(~tr["view.new"].astype(bool))),
           "steps": tr["steps"], "steps_per_s": tr["steps"] / tr["seconds"]}
    return {"result": res, "trace": tr, "map": m, "kinds": kinds, "log": log}


def plot_tuc_closures(path: Path, title: str, tr: dict, radius: float):
    """Ground-truth x over the steps, and each loop closure as a segment from the
    step that made it to the step its experience was created, coloured by kind."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    act, cur, gt = tr["map.action"], tr["map.current"], tr["log.pose"]
    created = {}
    for k in np.flatnonzero(act == 1):
        created.setdefault(int(cur[k]), int(k))
    ks = np.flatnonzero(act == 2)
    then = np.array([created.get(int(cur[k]), int(k)) for k in ks], np.int64)
    kinds = pair_kinds(gt[ks], gt[then], radius) if ks.size else np.zeros(0, np.int64)
    fig, ax = plt.subplots(figsize=(11, 4))
    ax.plot(np.arange(len(gt)), gt[:, 0], "-", color="0.6", lw=1.5, label="ground-truth x")
    colours = ("tab:green", "tab:orange", "tab:red")
    for i, name in enumerate(KINDS):
        sel = kinds == i
        for k, c in zip(ks[sel], then[sel]):
            ax.plot([c, k], [gt[c, 0], gt[k, 0]], "-", color=colours[i], lw=0.8, alpha=0.8)
        ax.plot([], [], "-", color=colours[i], label=f"{name.replace('_', ' ')} ({int(sel.sum())})")
    ax.set_xlabel("step")
    ax.set_ylabel("x (m)")
    ax.legend(fontsize=8, loc="best")
    ax.set_title(f"{title}: loop closures (true: ends within {radius:g} m)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def tuc_explanation(res: dict) -> str:
    """What the TUC numbers mean, from the run's own counts (two or three sentences)."""
    r, p = res["runs"], res["proposals"]
    w, n, o = r["with_loops"], r["without_loops"], r["true_loops_only"]
    c = w["loop_closure_kinds"]
    tot = max(1, sum(p.values()))
    text = (f"Of the {w['loop_closures']} loop closures made with the recorded proposals, {c[TRUE_SAME]} join one place "
            f"passed the same way, {c[TRUE_OPPOSITE]} two passes in opposite directions (a "
            f"proposal carries no relative heading, so RatSLAM links them with a ~180° facing error that folds the "
            f"corridor's map) and {c[FALSE]} places more than {res['radius_m']:g} m apart (of the proposals in the "
            f"range {100 * p[FALSE] / tot:.0f} % are false and {100 * p[TRUE_OPPOSITE] / tot:.0f} % "
            f"opposite-direction)")
    worse = w["ate_m"]["rmse"] > n["ate_m"]["rmse"]
    text += (f": hence RMSE {w['ate_m']['rmse']:.1f} m with loops, worse than the {n['ate_m']['rmse']:.1f} m of "
             f"odometry alone. " if worse else
             f"; RMSE {w['ate_m']['rmse']:.1f} m with loops against {n['ate_m']['rmse']:.1f} m of odometry alone. ")
    text += (f"With only the true same-direction proposals (a ground-truth filter, diagnostic) it is "
             f"{o['ate_m']['rmse']:.1f} m ({o['final_map_ate_m']['rmse']:.1f} m on the final map), "
             f"{o['loop_closures']} closures; the range holds {res['same_direction_revisit_steps']} of "
             f"{n['steps']} steps where the robot is back at a place it passed the same way")
    if res["same_direction_revisit_steps"] == 0:
        text += " — none, so no correct loop closure can lower the error here"
    return text + "."


#: thresholds on the proposals' similarity tried on the calibration rows (σ ≥ 0.8 left no closure on rows
#: 11,346: of the Corridor)
PROPOSAL_THRESHOLDS = (0.0, 0.6, 0.7)


def calibrate_proposals(out: Path, cal, environment: str, candidates) -> dict:
    """The threshold on the proposals' similarity chosen on the calibration rows:
    of the candidates that close at least one loop there, the one of the lowest
    mean error of the map (the lowest candidate when none closes a loop)."""
    rows = []
    odo = _tuc_run(out, cal, 2.0, "calibration_no_loops", environment)["result"]
    for thr in candidates:
        r = _tuc_run(out, cal, float(thr), f"calibration_{int(round(thr * 100)):03d}", environment)["result"]
        rows.append({"threshold": float(thr), "ate_mean_m": r["ate_m"]["mean"], "ate_rmse_m": r["ate_m"]["rmse"],
                     "loop_closures": r["loop_closures"]})
    closing = [r for r in rows if r["loop_closures"] > 0]
    best = min(closing, key=lambda r: r["ate_mean_m"]) if closing else min(rows, key=lambda r: r["threshold"])
    return {"threshold": best["threshold"], "range": list(cal), "runs": rows,
            "without_loops_ate_mean_m": odo["ate_m"]["mean"], "without_loops_ate_rmse_m": odo["ate_m"]["rmse"]}


def eval_tuc(out: Path, quick: bool, threshold: float = 0.0, environment: str = "Corridor", rng=None,
             cal=None, candidates=PROPOSAL_THRESHOLDS) -> dict:
    O.tuc_files(environment)
    if rng is None:
        rng = (0, O.tuc_rows(environment))
    rng = O.first(rng, 6000 if quick else None)
    calibration = None
    if cal is not None and candidates:
        calibration = calibrate_proposals(out, cal, environment, candidates)
        threshold = calibration["threshold"]
        print(f"proposal threshold σ = {threshold:g} chosen on rows {O.format_range(cal)} ("
              + ", ".join(f"σ {r['threshold']:g}: mean {r['ate_mean_m']:.1f} m, {r['loop_closures']} closures"
                          for r in calibration["runs"])
              + f"; no loops {calibration['without_loops_ate_mean_m']:.1f} m)", file=sys.stderr, flush=True)
    results = {}
    runs = (("with_loops", threshold, None), ("without_loops", 2.0, None),
            ("true_loops_only", threshold, lambda k: k == 0))
    for label, thr, keep in runs:
        got = _tuc_run(out, rng, thr, label, environment, keep)
        results[label] = got["result"]
        tr = got["trace"]
        if label == "with_loops":
            k = got["kinds"]
            sims = got["log"]._columns["loops"][:, :, 1]
            proposals = _kind_counts(k[(k >= 0) & (sims >= threshold)])
            revisits = same_direction_revisits(tr["log.pose"])
            plot_tuc_closures(out / "tuc_closures.png", f"TUC {environment}", tr, TUC_RADIUS)
        plot_run(out / f"tuc_{label}.png", f"TUC {environment} {label}", [tr], tr["log.pose"][:, :2], got["map"])
        print(f"{label}: experience-map error (rigid alignment) mean {results[label]['ate_m']['mean']:.2f} m, "
              f"RMSE {results[label]['ate_m']['rmse']:.2f} m (final map: RMSE "
              f"{results[label]['final_map_ate_m']['rmse']:.2f} m); loop closures {results[label]['loop_closures']} "
              f"{results[label]['loop_closure_kinds']}", file=sys.stderr, flush=True)
    res = {"dataset": "tuc-corridor", "environment": environment, "range": list(rng), "every": 5,
           "proposal_threshold": threshold, "proposal_threshold_calibration": calibration,
           "radius_m": TUC_RADIUS, "proposals": proposals,
           "same_direction_revisit_steps": revisits, "runs": results}
    res["explanation"] = tuc_explanation(res)
    print(res["explanation"], file=sys.stderr, flush=True)
    return res


#: calibration and test ranges (issue 19, item 2): Nordland frames, the TUC log's odometry rows
SPLIT_NORDLAND = O.Split(calibrate="100:400", test="400:", quick=300)


def _tuc_second_half(n):
    """the second half of the log's rows (11,346: of the Corridor, where the proposal threshold was first tried)"""
    return f"{n // 2}:"


def _tuc_first_half(n):
    """the first half of the log's rows (:11,346 of the Corridor)"""
    return f":{n // 2}"


SPLIT_TUC = O.Split(calibrate=_tuc_second_half, test=_tuc_first_half, quick=6000, what="odometry rows")


def main(argv=None):
    ap = O.Parser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--dataset", choices=("nordland", "world-night", "tuc-corridor"), default="nordland")
    ap.add_argument("--out", type=Path, default=None, help="output folder (default results/ratslam_eval/<dataset>)")
    ap.add_argument("--quick", action="store_true", help="a short run (the first 300 Nordland frames of each "
                                                          "range, coarse world, the first 6,000 TUC rows of each)")
    O.add_split(ap, SPLIT_NORDLAND, "Nordland frames of each season, or TUC odometry rows",
                "Nordland: σ_th of the sweep; TUC: the threshold on the proposals' similarity; Nordland default "
                "100:400, TUC the second half of the log, test the first half")
    ap.add_argument("--proposal-thresholds", type=float, nargs="+", default=list(PROPOSAL_THRESHOLDS), metavar="S",
                    help="tuc-corridor: thresholds on the proposals' similarity tried on the calibration rows "
                         f"(default {' '.join(f'{x:g}' for x in PROPOSAL_THRESHOLDS)})")
    O.add_environment(ap)
    O.add_data_root(ap)
    a = ap.parse_args(argv)
    if a.dataset == "world-night":
        given = [o for o, v in (("--range", a.range), ("--test", a.test), ("--calibrate", a.calibrate)) if v]
        if given:
            raise O.UsageError(f"{given[0]}: the world-night run is synthetic (campus loop driven three times); "
                               f"{given[0]} applies to nordland and tuc-corridor")
    if a.dataset != "world-night":
        O.use_data_root(a.data_root)
    out = a.out or ROOT / "results" / "ratslam_eval" / a.dataset
    t0 = time.perf_counter()
    calib = test = None
    if a.dataset == "nordland":
        n = min(O.nordland_count("summer"), O.nordland_count("winter"))
        cal, rng = O.split_ranges(a, n, SPLIT_NORDLAND, a.quick)
        out.mkdir(parents=True, exist_ok=True)
        res = eval_nordland(out, a.quick, rng, cal)
        chosen = {f"σ_th {k}": v["threshold"] for k, v in res["threshold_sweep"]["calibrated"].items()}
        calib, test = O.range_report(cal, rng, "Nordland frames", chosen,
                                     note="the networks' own σ_th = 0.085 is OpenRatSLAM's St Lucia value, "
                                          "not tuned on these frames")
    elif a.dataset == "tuc-corridor":
        O.tuc_files(a.environment)
        cal, rng = O.split_ranges(a, O.tuc_rows(a.environment), SPLIT_TUC, a.quick)
        out.mkdir(parents=True, exist_ok=True)
        res = eval_tuc(out, a.quick, environment=a.environment, rng=rng, cal=cal, candidates=a.proposal_thresholds)
        calib, test = O.range_report(cal, rng, f"TUC {a.environment} odometry rows",
                                     {"proposal threshold σ": res["proposal_threshold"]})
    else:
        out.mkdir(parents=True, exist_ok=True)
        res = eval_world_night(out, a.quick)
    res["quick"] = a.quick
    res["wall_s"] = round(time.perf_counter() - t0, 1)
    if a.dataset == "nordland":
        data = {"dataset": "nordland", "seasons": {"database": "summer", "queries": "winter"},
                "frames": res["frames"]}
    elif a.dataset == "tuc-corridor":
        data = {"dataset": "tuc_corridor", "environment": a.environment, "rows": res["range"], "every": res["every"]}
    else:
        data = {"dataset": "synthetic", "world": "campus", "laps": 3, "scored": "laps 2-3"}
    V.report(out, __file__, claims(res), res, a, data,
             f"verdict of ratslam_eval.py --dataset {a.dataset}{' (quick)' if a.quick else ''}",
             calibration=calib, test=test)
    return res


def _confusion_text(m: dict) -> str:
    return f"TP {m['tp']}, FP {m['fp']}, FN {m['fn']}, precision {m['precision']:.3f}, recall {m['recall']:.3f}, " \
           f"F1 {m['f1']:.3f}"


#: the smallest F1 gain of PCNN–RatSLAM over RatSLAM in Table 1 of the paper (four low-light scenes)
PAPER_MIN_F1_GAIN = 0.019


def _f1_gain(f1_plain: float, label: str):
    """F1 above the plain one by the paper's smallest gain; where that would pass
    1 (an F1 cannot), a perfect F1."""
    target = f1_plain * (1 + PAPER_MIN_F1_GAIN)
    if target < 1.0:
        return V.above(target, f"{label} + 1.9 %, the paper's smallest gain")
    return V.at_least(1.0, f"a perfect F1: {label} + 1.9 % would pass 1")


def claims(res: dict) -> list:
    """The claims of ../shared/papers/004_2e60a4223700f367.txt tested on this run:
    with the PCNN template, template matching gets more true and fewer false
    matches and an F1 higher by at least the paper's smallest gain (Table 1:
    +10.5 %, +35.8 %, +61.7 %, +1.9 %), and a more accurate experience map
    (Figs. 6–9, qualitative); on TUC, loop closures reduce the odometry's error
    (tested with the recorded proposals as they are; the counts of wrong closures
    and the ground-truth-filtered run beside it say why it fails, see
    :func:`tuc_explanation`).
    On Nordland the templates are also compared with the SAD baseline of the
    same frames (neurosim.eval)."""
    paper = V.PAPERS["pcnn"]
    if res["dataset"] == "tuc-corridor":
        r = res["runs"]
        return [V.Claim("experience-map error, recorded loop proposals vs none", r["with_loops"]["ate_m"]["mean"],
                        "m", V.LOWER, V.better_than(r["without_loops"]["ate_m"]["mean"], V.LOWER, "no loops"),
                        '"loop closure detection ... reduces accumulative error induced by the odometry"', paper,
                        "sect. 1"),
                V.Claim("loop closures made", r["with_loops"]["loop_closures"], "", V.NEUTRAL),
                V.Claim("closures joining opposite-direction passes (no relative heading: ~180° facing error)",
                        r["with_loops"]["loop_closure_kinds"][TRUE_OPPOSITE], "", V.LOWER),
                V.Claim(f"false closures (ends > {res['radius_m']:g} m apart by the ground truth)",
                        r["with_loops"]["loop_closure_kinds"][FALSE], "", V.LOWER),
                V.Claim("steps back at a place passed the same way (where a correct closure can help)",
                        res["same_direction_revisit_steps"], "", V.NEUTRAL),
                V.Claim("experience-map error, true same-direction proposals only (ground-truth filter)",
                        r["true_loops_only"]["ate_m"]["mean"], "m", V.LOWER)]
    nets = res["networks"]
    a, b = nets["ratslam"]["metrics"], nets["pcnn_ratslam"]["metrics"]
    where = "Table 1, Fig. 10"
    out = [
        V.Claim("F1, PCNN–RatSLAM vs RatSLAM", b["f1"], "", V.HIGHER, _f1_gain(a["f1"], "RatSLAM's F1"),
                "F1 up by nearly 10.5 %, 35.8 %, 61.7 % and 1.9 % in the four scenes", paper, where),
        V.Claim("true matches, PCNN–RatSLAM vs RatSLAM", b["tp"], "", V.HIGHER,
                V.better_than(a["tp"], V.HIGHER, "RatSLAM"),
                '"the counting number of TP in each dataset increases significantly"', paper, where),
        V.Claim("false matches, PCNN–RatSLAM vs RatSLAM", b["fp"], "", V.LOWER,
                V.better_than(a["fp"], V.LOWER, "RatSLAM"),
                "FP down from 8 to 0, 6 to 0 and 73 to 29", paper, where),
    ]
    if res["dataset"] == "world-night":
        out.append(V.Claim("experience-map error, PCNN–RatSLAM vs RatSLAM", nets["pcnn_ratslam"]["ate_m"]["mean"],
                           "m", V.LOWER, V.better_than(nets["ratslam"]["ate_m"]["mean"], V.LOWER, "RatSLAM"),
                           '"the accuracy of the experience map is improved by utilizing PCNN"', paper,
                           "Figs. 6–9 (qualitative)"))
        return out
    cal = res["threshold_sweep"].get("calibrated") or {}
    if "ratslam" in cal and "pcnn_ratslam" in cal:
        ca, cb = cal["ratslam"], cal["pcnn_ratslam"]
        r = ca["calibration_range"]
        out.append(V.Claim(f"F1 at the σ_th chosen on frames {r[0]}:{r[1]} (RatSLAM {ca['threshold']:g}, PCNN "
                           f"{cb['threshold']:g}), PCNN–RatSLAM vs RatSLAM", cb["test"]["f1"], "", V.HIGHER,
                           _f1_gain(ca["test"]["f1"], "RatSLAM's F1 at its σ_th"),
                           "the F1 gain, with each network's σ_th chosen on the calibration frames", paper, where))
    sad = res["baselines"]["SAD"]["recall_at_1"]
    for name, label in (("ratslam", "RatSLAM"), ("pcnn_ratslam", "PCNN–RatSLAM")):
        out.append(V.Claim(f"recall@1, {label} templates vs SAD",
                           nets[name]["place_recognition"]["same_protocol"]["recall_at_1"], "", V.HIGHER,
                           V.better_than(sad, V.HIGHER, "SAD of single images, same protocol"),
                           "patch-normalised single images compared by SAD (neurosim.eval), same frames and rule"))
    return out


if __name__ == "__main__":
    O.run_main(main)
