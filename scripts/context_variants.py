"""Experiments 1 and 2 of the context-based place-cell paper
(../shared/papers/002_6d8cf0c345f63bc2.txt sect. VI–VII) on the synthetic route
``groups/io/world/cxt_abc.yaml`` (three visually different areas A, B, C, sect. V-A).

Protocol (sect. V-A): learning panoramas every d_learn = 0.93 m along the 63.1 m
path, 15 images each (the robot stopped); exploration panoramas every
d_explo = 0.71 m (offset by 0.35 m), 7 images each (moving), learning off. A place
is learned whenever no place cell reaches the vigilance v (then the next panorama
learns: at most every other one).

- Experiment 1: places recruited on the learning panoramas vs v ∈ {0.6, 0.7, 0.8,
  0.9, 0.98}, one pathway at a time: rhotheta (networks/cxt_base.yaml) and the
  global descriptors proflum, profcol, profgab, allprof (networks/cxt_gist.yaml).
- Experiment 2: the six models at v = 0.8 (Cxt_LP, Cxt_L, Cxt_P, Stack_L, Stack_P,
  LPMP = the local pathway cxt_base.yaml): 3WD, MAP, WNR (neurosim.eval, sect.
  VII-B) on the exploration panoramas, and the framerate (images/s) over time.
  Beside them (issue 19; not in the paper), two measures that cannot be won by
  learning few places: the places learned, and the coverage
  (``neurosim.eval.coverage``) — the fraction of exploration panoramas whose
  winning place cell was recruited within ``coverage_radius`` of the panorama's
  position (no winner: not covered), the radius 2 learning steps, the finest
  spacing of places the protocol allows (a place at most every other learning
  panorama): 2 · d_learn = 1.86 m (3.72 m with ``--quick``), 2 frames on
  Nordland. A model with few places gets 3WD and MAP near their best (one place:
  both exactly 1) but a low coverage. The verdict lists both per model, the
  coverage of each combined model tested against LPMP's.

- Experiment 2 on Nordland (``nordland_experiment2``): learn on the summer
  traverse, explore the winter one (the test frames ``--test C:D``, default
  400:700, ``--quick`` 400:550; ``--range`` is its alias, ``--nordland-start S``
  / ``--nordland-frames N`` the older form of ``--test S:S+N``; the same frame
  numbers: frame k of summer is frame k of winter). The networks are
  the six model files with the synthetic robot and camera replaced by
  ``io.nordland`` (64×32 grey frames of a forward cab camera): one image per frame
  (view_W = 64, the frame), its columns spread over the azimuth code as a panorama's
  (the same mapping in both seasons), gist = profgab (the frames are grey: no
  profcol / allprof), κ = 2 and the Gabor, DoG and rhotheta scaled to the frame
  (σ_g 2 px, λ 4 px; σ_DoG 2 / 1 px; r_big 6 px, r_small 1 px, 8 PoIs 6 px apart).
  Positions are frame numbers (3WD in units of the ideal, MAP's 3 relevant places
  the 3 learned nearest in frames). Skipped with a message when the data is absent
  (``neurosim.data.data_root()/nordland``).

Calibration and test (issue 19, item 2): nothing is chosen on Nordland frames
in this run. RT = 0.8 and RT_g = 0.5 were calibrated on the synthetic route
cxt_abc (below); the Nordland front end's scale (r_big 6 px, 8 PoIs 6 px
apart) is the one lpmp_nordland.py chose on frames 100:400, which are
therefore this script's calibration range (``--calibrate``, default 100:400,
``--quick`` 100:250) and the test frames may not overlap them (a one-line
error, exit 2). Both are printed and written to results.json.

``python scripts/context_variants.py --out DIR [--quick] [--no-nordland] [--test C:D]`` prints
the verdict of the paper's claims (``verdict.py``; progress and the table of places
learned, coverage, 3WD, MAP and WNR per model go to stderr) and writes results.json, exp1.png, exp2_scores.png, exp2_framerate.png. ``--quick``: 600×120
panoramas, 176-px images, twice the spacings, 150 Nordland frames (300 full).

Calibration (not in the paper): the gist recognition threshold RT_g = 0.5
(``gist_rt`` of networks/cxt_base.yaml and cxt_gist.yaml) — profile similarities of
unrelated images sit near 0.8, so without it MG is the same everywhere (every
global descriptor learns 1 place at v ≤ 0.9), and the previous 0.85 left MG empty
away from the learned images (the ceiling at every v); with 0.5 the count grows
with v for all four descriptors and stays below rhotheta's (Fig. 4).
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for _p in (ROOT, Path(__file__).resolve().parent):      # the project, and verdict.py beside this script
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))

import groups  # noqa: E402,F401
from neurosim import eval as ev  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402
import verdict as V  # noqa: E402
import data_options as O  # noqa: E402

WORLD = ROOT / "groups" / "io" / "world" / "cxt_abc.yaml"
NETS = ROOT / "networks"
LENGTH = 63.1
MODELS = {"Cxt_LP": "cxt_lp", "Cxt_L": "cxt_l", "Cxt_P": "cxt_p", "Stack_L": "stack_l",
          "Stack_P": "stack_p", "LPMP": "cxt_base"}
STATEFUL = ("gist", "landmarks", "contexts", "places")


def settings(quick: bool) -> dict:
    if quick:
        return dict(width=600, height=120, view_width=176, d_learn=1.86, d_explo=1.42, offset=0.7)
    return dict(width=1500, height=240, view_width=440, d_learn=0.93, d_explo=0.71, offset=0.35)


def overrides(s: dict, phase: str, **params) -> dict:
    ov = {"world": str(WORLD), "width": s["width"], "height": s["height"], "view_width": s["view_width"]}
    if phase == "learn":
        ov.update({"step": s["d_learn"], "n_views": 15, "groups.robot.params.start": [0.0, 0.0],
                   "groups.robot.params.end": [LENGTH, 0.0]})
    else:
        ov.update({"step": s["d_explo"], "n_views": 7, "groups.robot.params.start": [s["offset"], 0.0],
                   "groups.robot.params.end": [LENGTH - s["offset"], 0.0]})
    ov.update(params)
    return ov


def learn_phase(net_name: str, s: dict, **params):
    net = build(load_spec(NETS / f"{net_name}.yaml", overrides(s, "learn", **params), record=[]), seed=0)
    xs, dts, counts, learned_at, recruited = [], [], [], [], []
    while True:
        t = time.perf_counter()
        try:
            net.step()
        except Exception as e:                       # EndOfData ends the route
            if type(e).__name__ != "EndOfData":
                raise
            break
        if net.stopped_by_signal:
            break
        dts.append(time.perf_counter() - t)
        pl = net.groups["places"]
        x = float(net.groups["robot"].out["pose"][0])
        xs.append(x)
        recruited.append(bool(pl.out["recruited"][0]))
        if recruited[-1]:
            learned_at.append(x)
        counts.append(int(pl.active))
        if len(xs) >= net.groups["robot"].length():
            break
    return net, {"x": xs, "dt": dts, "places": counts, "learned_at": learned_at, "recruited": recruited}


def explore_phase(net_name: str, learned, s: dict, **params):
    ov = overrides(s, "explore", **params)
    ov["groups.places.params.learning"] = False
    if "contexts" in learned.groups:
        ov["groups.contexts.params.learning"] = False
    net = build(load_spec(NETS / f"{net_name}.yaml", ov, record=[]), seed=0)
    only = {g for g in STATEFUL if g in net.groups}
    arrays, meta = learned.get_state(only)
    meta = dict(meta, step=0)
    net.set_state(arrays, meta, only=only)
    n_places = learned.groups["places"].active
    learned.close()
    xs, dts, act = [], [], []
    for _ in range(net.groups["robot"].length()):
        t = time.perf_counter()
        net.step()
        dts.append(time.perf_counter() - t)
        xs.append(float(net.groups["robot"].out["pose"][0]))
        act.append(net.groups["places"].out["out"][:n_places].copy())
    ev_l = float(net.groups["landmarks"].out["evaluated"][0])
    net.close()
    return {"x": xs, "dt": dts, "act": np.array(act), "landmarks_evaluated_last": ev_l}


# ----------------------------------------------------------------------------- Nordland
NORDLAND_PARAMS = {"view_width": 64, "n_views": 1, "kappa": 2, "gist": "profgab", "alpha": 1.0,
                   "dog_sigma1": 2.0, "dog_sigma2": 1.0, "n_poi": 8, "r_small": 1.0, "r_big": 6.0,
                   "rhotheta": [8, 2], "places": 256, "contexts": 256, "gists": 1024, "landmarks": 4096}
#: coverage radius on Nordland (frames): 2 learning steps as on the route (a place at most every
#: other frame), which is also the ± tolerance of the project's place-recognition protocol
NORDLAND_RADIUS = float(ev.TOLERANCE)
#: the Nordland calibration and test frames (issue 19, item 2): the test after the frames the front end was tuned on
SPLIT = O.Split(calibrate="100:400", test="400:700", quick=150)
#: the fixed values tuned before on Nordland frames: the front end's scale, lpmp_nordland.py's
TUNED = (O.Tuned("the Nordland front end's scale (r_big 6 px, 8 PoIs 6 px apart), lpmp_nordland.py's",
                 (100, 400), "Nordland frames", "lpmp_nordland.py: chosen among six variants"),)


def _resolved(name: str) -> dict:
    """The model file with its one-level ``include`` merged (params, groups key by key,
    links appended, record union), as a plain dict."""
    import yaml
    doc = yaml.safe_load((NETS / f"{name}.yaml").read_text())
    inc = doc.pop("include", None)
    if not inc:
        return doc
    base = yaml.safe_load((NETS / inc).read_text())
    out = dict(base)
    out["params"] = {**base.get("params", {}), **doc.get("params", {})}
    groups = {k: dict(v) for k, v in base["groups"].items()}
    for k, v in doc.get("groups", {}).items():
        if k in groups:
            g = dict(groups[k])
            g.update({kk: vv for kk, vv in v.items() if kk != "params"})
            g["params"] = {**groups[k].get("params", {}), **v.get("params", {})}
            groups[k] = g
        else:
            groups[k] = v
    out["groups"] = groups
    out["links"] = list(base.get("links", [])) + list(doc.get("links", []))
    out["record"] = []
    for k in ("network", "doc"):
        out[k] = doc.get(k, base.get(k))
    return out


def nordland_network(name: str, folder: Path) -> Path:
    """``name``.yaml fed by io.nordland frames instead of io.robot + io.panorama."""
    import yaml
    doc = _resolved(name)
    g = doc["groups"]
    del g["robot"], g["camera"]
    g["frames"] = {"type": "io.nordland", "params": {"season": "${season}", "range": "${range}", "gps": False}}
    g["focus"]["params"].update({"size": 9, "border": 3, "inhibition_radius": 6.0})
    for k in ("views", "gist_views"):          # the Gabor of profgab, wherever the descriptors are computed
        if k in g:
            g[k]["params"].update({"sigma": 2.0, "wavelength": 4.0})
    doc["links"] = ([{"from": "frames.image", "to": "views", "role": "image"}]
                    + [l for l in doc["links"] if l["from"] not in ("robot.pose", "robot.time", "camera.image",
                                                                   "camera.azimuth")])
    doc["params"].update(NORDLAND_PARAMS, season="summer", range=None)
    doc["network"] = f"{name}_nordland"
    doc["record"] = []
    path = folder / f"{name}_nordland.yaml"
    path.write_text(yaml.safe_dump(doc, sort_keys=False))
    return path


def nordland_available():
    from neurosim.data import data_root
    root = Path(data_root()) / "nordland"
    ok = (root / "summer").is_dir() and (root / "winter").is_dir()
    return root, ok


def nordland_experiment2(folder: Path, start: int, frames: int, vigilance: float = 0.8) -> dict:
    root, ok = nordland_available()
    if not ok:
        msg = f"skipped: Nordland data not found under {root} (summer/ and winter/)"
        print("  " + msg, file=sys.stderr, flush=True)
        return {"skipped": msg}
    rng = [start, start + frames]
    res = {"frames": rng, "settings": dict(NORDLAND_PARAMS)}
    for label, name in MODELS.items():
        path = nordland_network(name, folder)
        net = build(load_spec(path, {"season": "summer", "range": rng, "vigilance": vigilance}, record=[]), seed=0)
        learned_at, dts, recruited = [], [], []
        for f in range(frames):
            t = time.perf_counter()
            net.step()
            dts.append(time.perf_counter() - t)
            recruited.append(bool(net.groups["places"].out["recruited"][0]))
            if recruited[-1]:
                learned_at.append(f)
        only = {g for g in STATEFUL if g in net.groups}
        arrays, meta = net.get_state(only)
        n_places = net.groups["places"].active
        net.close()
        ov = {"season": "winter", "range": rng, "vigilance": vigilance, "groups.places.params.learning": False}
        if "contexts" in only:
            ov["groups.contexts.params.learning"] = False
        net = build(load_spec(path, ov, record=[]), seed=0)
        net.set_state(arrays, dict(meta, step=0), only=only)
        act = []
        for _ in range(frames):
            t = time.perf_counter()
            net.step()
            dts.append(time.perf_counter() - t)
            act.append(net.groups["places"].out["out"][:n_places].copy())
        net.close()
        A = np.array(act)
        q = np.c_[np.arange(frames, dtype=float), np.zeros(frames)]
        P = np.c_[np.array(learned_at, float), np.zeros(len(learned_at))]
        sc = {"places": ev.places_learned(recruited), **coverage_scores(A, q, P, NORDLAND_RADIUS)}
        if n_places > 3:
            sc["3WD"] = ev.three_winners_distance(A, q, P)
            sc["MAP"] = ev.mean_average_precision(A, q, P)
            sc["WNR"] = ev.winners_to_noise_ratio(A)
            near = np.argmin(np.abs(q[:, :1] - P[None, :, 0]), axis=1)
            sc["winner_is_nearest_place"] = float(np.mean(np.argmax(A, axis=1) == near))
        sc["frames_per_s"] = float(len(dts) / sum(dts))
        res[label] = sc
        print(f"  nordland {label:8s}: " + ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                                                     for k, v in sc.items()), file=sys.stderr, flush=True)
    print(score_table(res, f"experiment 2, Nordland frames {rng[0]}–{rng[1]}", " fr"), file=sys.stderr,
          flush=True)
    res["ordering"] = ordering({k: v for k, v in res.items() if k in MODELS}, framerate=False)
    return res


def experiment1(s, vigilances):
    out = {}
    for desc in ("rhotheta", "proflum", "profcol", "profgab", "allprof"):
        out[desc] = {}
        for v in vigilances:
            if desc == "rhotheta":
                net, r = learn_phase("cxt_base", s, vigilance=v)
            else:
                net, r = learn_phase("cxt_gist", s, vigilance=v, gist=desc)
            out[desc][str(v)] = r["places"][-1]
            net.close()
            print(f"  exp1 {desc:8s} v={v}: {r['places'][-1]} places / {len(r['x'])} learning panoramas",
                  file=sys.stderr, flush=True)
    return out


def experiment2(s):
    res = {}
    for label, name in MODELS.items():
        net, lr = learn_phase(name, s, vigilance=0.8)
        pos = np.array(lr["learned_at"])
        ex = explore_phase(name, net, s, vigilance=0.8)
        A = ex["act"]
        q = np.c_[ex["x"], np.zeros(len(ex["x"]))]
        P = np.c_[pos, np.zeros(len(pos))]
        sc = {"places": ev.places_learned(lr["recruited"]),
              **coverage_scores(A, q, P, 2 * s["d_learn"])}
        if len(pos) > 3:
            sc["3WD"] = ev.three_winners_distance(A, q, P)
            sc["MAP"] = ev.mean_average_precision(A, q, P)
            sc["WNR"] = ev.winners_to_noise_ratio(A)
        n_img_l, n_img_e = 15, 7
        fr_l = [n_img_l / d for d in lr["dt"][2:]]          # the first steps compile numba kernels
        fr_e = [n_img_e / d for d in ex["dt"][1:]]
        sc["framerate_learn_start"] = float(np.median(fr_l[:5])) if fr_l else None
        sc["framerate_learn_end"] = float(np.median(fr_l[-5:])) if fr_l else None
        sc["framerate_explore"] = float(np.median(fr_e)) if fr_e else None
        sc["framerate_over_time"] = fr_l + fr_e
        sc["landmarks_evaluated_last"] = ex["landmarks_evaluated_last"]
        res[label] = sc
        print(f"  exp2 {label:8s}: " + ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                                                 for k, v in sc.items() if k != "framerate_over_time"),
              file=sys.stderr, flush=True)
    print(score_table(res, "experiment 2, synthetic route", "m"), file=sys.stderr, flush=True)
    return res


def coverage_scores(A, q, P, radius: float) -> dict:
    """The coverage of a model's answers (``neurosim.eval.coverage``: the winner's
    recruitment position within ``radius`` of the query's), the radius and the
    queries no place won (a silent layer or a tie at the top)."""
    W = ev.winner_positions(A, P) if len(P) else np.full((len(q), 2), np.nan)
    return {"coverage": ev.coverage(W, q, radius), "coverage_radius": float(radius),
            "queries": int(len(q)), "queries_without_winner": int(np.isnan(W[:, 0]).sum())}


def score_table(res: dict, title: str, unit: str) -> str:
    """Places learned and coverage beside 3WD / MAP / WNR, one line per model."""
    rows = [k for k in MODELS if k in res]
    r = next((res[k]["coverage_radius"] for k in rows if "coverage_radius" in res[k]), None)
    cov = f"cover≤{r:g}{unit}" if r is not None else "coverage"
    lines = [f"  {title}", f"    {'model':8s} {'places':>6s} {cov:>12s} {'3WD':>7s} {'MAP':>6s} {'WNR':>6s}"]

    def f(v, w, d):
        return f"{v:{w}.{d}f}" if isinstance(v, (int, float)) else f"{'n/a':>{w}s}"
    for k in rows:
        sc = res[k]
        lines.append(f"    {k:8s} {sc['places']:6d} {f(sc.get('coverage'), 12, 3)} {f(sc.get('3WD'), 7, 3)} "
                     f"{f(sc.get('MAP'), 6, 3)} {f(sc.get('WNR'), 6, 3)}")
    return "\n".join(lines)


def ordering(res: dict, framerate: bool = True) -> dict:
    ok = {k: v for k, v in res.items() if "3WD" in v}
    if len(ok) < 6:
        return {"checked": False, "why": "a model learned too few places for the scores"}
    cxt = ("Cxt_LP", "Cxt_L", "Cxt_P")
    best3 = min(ok, key=lambda k: ok[k]["3WD"])
    bestw = max(ok, key=lambda k: ok[k]["WNR"])
    out = {
        "checked": True,
        "context_best_on_3WD": best3 in cxt, "best_3WD": best3,
        "context_best_on_WNR": bestw in cxt, "best_WNR": bestw,
        "LPMP_lowest_on_3WD": max(ok, key=lambda k: ok[k]["3WD"]) == "LPMP",
        "stacking_lower_MAP": max(ok[k]["MAP"] for k in ("Stack_L", "Stack_P"))
        < min(ok[k]["MAP"] for k in cxt),
        "cxt_lp_first_or_second_on_3WD_and_WNR": (
            sorted(ok, key=lambda k: ok[k]["3WD"]).index("Cxt_LP") <= 1
            and sorted(ok, key=lambda k: -ok[k]["WNR"]).index("Cxt_LP") <= 1),
    }
    if framerate:
        out["cxt_lp_framerate_end_over_start"] = (ok["Cxt_LP"]["framerate_learn_end"]
                                                  / ok["Cxt_LP"]["framerate_learn_start"])
    return out


def plots(out: Path, e1: dict, e2: dict, vig):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6, 4))
    for d, r in e1.items():
        ax.plot(vig, [r[str(v)] for v in vig], "o-", label=d)
    ax.set_xlabel("vigilance v")
    ax.set_ylabel("places recruited")
    ax.legend()
    ax.set_title("Experiment 1 (cf. Fig. 4)")
    fig.tight_layout()
    fig.savefig(out / "exp1.png", dpi=110)
    plt.close(fig)
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.5))
    names = [k for k in e2 if "3WD" in e2[k]]
    for ax, m in zip(axs, ("3WD", "MAP", "WNR")):
        ax.bar(names, [e2[k][m] for k in names])
        ax.set_title(m)
        ax.tick_params(axis="x", rotation=45)
    fig.suptitle("Experiment 2 (cf. Fig. 5)")
    fig.tight_layout()
    fig.savefig(out / "exp2_scores.png", dpi=110)
    plt.close(fig)
    fig, ax = plt.subplots(figsize=(7, 4))
    for k, r in e2.items():
        ax.plot(r["framerate_over_time"], label=k, lw=1)
    ax.set_yscale("log")
    ax.set_xlabel("panorama (learning, then exploration)")
    ax.set_ylabel("images / s")
    ax.legend(fontsize=8)
    ax.set_title("Framerate over time (cf. Fig. 6)")
    fig.tight_layout()
    fig.savefig(out / "exp2_framerate.png", dpi=110)
    plt.close(fig)


def nordland_split(args):
    """(calibration, test) Nordland frames of the run, None when the part is skipped
    or the data absent (the part then says so)."""
    legacy = args.nordland_start is not None or args.nordland_frames is not None
    if legacy and (args.test is not None or args.range is not None):
        raise O.UsageError("--nordland-start / --nordland-frames: the older form of --test; give one of them")
    if args.no_nordland or not nordland_available()[1]:
        return None
    n = min(O.nordland_count("summer"), O.nordland_count("winter"))
    if args.nordland_start is not None:
        a = args.nordland_start
        args.test = f"{a}:{a + (args.nordland_frames or (SPLIT.quick if args.quick else 300))}"
    cal, test = O.split_ranges(args, n, SPLIT, args.quick, args.nordland_frames)
    O.check_tuned(test, TUNED, "Nordland frames", "--nordland-start" if args.nordland_start is not None else
                  "--range" if args.range is not None else "--test")
    return cal, test


def main(argv=None) -> int:
    ap = O.Parser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=str(ROOT / "results" / "context_variants"))
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--no-nordland", action="store_true", help="skip the Nordland part")
    O.add_split(ap, SPLIT, "Nordland frames of each season", "nothing in this run: the front end's scale was "
                                                            "chosen on 100:400 by lpmp_nordland.py")
    ap.add_argument("--nordland-start", type=int, default=None, help="the older form of --test: the first frame")
    ap.add_argument("--nordland-frames", type=int, default=None,
                    help="the first N frames of the test range (default 150 quick, 300 full)")
    args = ap.parse_args(argv)
    split = nordland_split(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    s = settings(args.quick)
    vig = [0.6, 0.7, 0.8, 0.9, 0.98]
    t0 = time.perf_counter()
    print("experiment 1", file=sys.stderr, flush=True)
    e1 = experiment1(s, vig)
    print("experiment 2", file=sys.stderr, flush=True)
    e2 = experiment2(s)
    order = ordering(e2)
    if args.no_nordland:
        nord = {"skipped": "--no-nordland"}
    else:
        print("experiment 2 on Nordland (learn summer, explore winter)", file=sys.stderr, flush=True)
        if split is None:
            nord = nordland_experiment2(out, 0, 0)              # says the data is absent
        else:
            nord = nordland_experiment2(out, split[1][0], split[1][1] - split[1][0])
            nord["calibration_range"] = list(split[0])
    res = {"quick": args.quick, "settings": s, "experiment1": e1, "experiment2": e2, "ordering": order,
           "nordland": nord, "coverage": COVERAGE_DOC, "seconds": time.perf_counter() - t0}
    try:
        plots(out, e1, e2, vig)
    except ImportError:
        print("matplotlib missing: no figures", file=sys.stderr)
    data = {"synthetic": {"world": str(WORLD.relative_to(ROOT)), "route_m": [0.0, LENGTH],
                          "learning_every_m": s["d_learn"], "exploration_every_m": s["d_explo"],
                          "exploration_offset_m": s["offset"]},
            "nordland": ({"frames": nord["frames"], "learned": "summer", "explored": "winter"} if "frames" in nord
                         else {"skipped": nord.get("skipped")})}
    calib = test = None
    if split is not None and "frames" in nord:
        calib, test = O.range_report(split[0], split[1], "Nordland frames", {}, TUNED,
                                     "RT = 0.8 and RT_g = 0.5 were calibrated on the synthetic route cxt_abc")
    V.report(out, __file__, claims(e1, e2, nord), res, args, data,
             f"verdict of context_variants.py (route cxt_abc{', Nordland' if 'frames' in nord else ''}"
             f"{', quick' if args.quick else ''})", calibration=calib, test=test)
    return 0


#: Exp. 1: global descriptors recruit fewer places "for almost all of the vigilance values" —
#: our reading, in at least 80 % of the (descriptor, v) runs
ALMOST_ALL = 0.8
#: Exp. 2: the framerate of Cxt_LP "stays almost constant" — our reading, the end of learning
#: within 20 % of its start
ALMOST_CONSTANT = 0.8
#: sect. VIII: "a framerate of 2.5 images/sec" is acceptable on a robot
FRAMERATE_OK = 2.5
#: what the coverage of results.json is (issue 19; not in the paper)
COVERAGE_DOC = {
    "definition": "fraction of the exploration queries whose winning place cell (argmax of the activities; "
                  "none when the top activity is 0 or tied) was recruited within coverage_radius of the query's "
                  "position; a query without a winner is not covered (neurosim.eval.coverage)",
    "radius": "2 learning steps, the finest spacing of places the protocol allows: 2 d_learn on the route "
              "(1.86 m full, 3.72 m quick), 2 frames on Nordland",
}


def _ratio(sc: dict):
    a, b = sc.get("framerate_learn_start"), sc.get("framerate_learn_end")
    return b / a if a and b is not None else None


def _ordering_claims(sc: dict, prefix: str, where: str) -> list:
    """The Fig. 5 orderings on the scores of the six models (None where a model
    learned too few places to be scored: "not measured")."""
    P = V.PAPERS["context"]
    ok = {k: v for k, v in sc.items() if k in MODELS and "3WD" in v}
    full = len(ok) == len(MODELS)
    combined = [k for k in MODELS if k != "LPMP"]
    others = [k for k in MODELS if k != "Cxt_LP"]

    def pick(f):
        return f() if full else None
    return [
        V.Claim(f"{prefix}3WD, worst of the 5 combined models vs LPMP",
                pick(lambda: max(ok[k]["3WD"] for k in combined)), "", V.LOWER, V.better_than(pick(lambda: ok["LPMP"]["3WD"]), V.LOWER, "LPMP, the local pathway alone"),
                '"all models combining local and global visual information outperform the LPMP model in the 3WD '
                'test"', P, where),
        V.Claim(f"{prefix}3WD, Cxt_LP vs the best other model", pick(lambda: ok["Cxt_LP"]["3WD"]), "", V.LOWER,
                V.better_than(pick(lambda: min(ok[k]["3WD"] for k in others)), V.LOWER, "best of the other 5"),
                '"the best results are obtained by Cxt_LP then Cxt_P"', P, where),
        V.Claim(f"{prefix}MAP, worst context model vs best stacking", pick(lambda: min(ok[k]["MAP"] for k in
                                                                                     ("Cxt_LP", "Cxt_L", "Cxt_P"))),
                "", V.HIGHER, V.better_than(pick(lambda: max(ok[k]["MAP"] for k in ("Stack_L", "Stack_P"))),
                                            V.HIGHER, "best of Stack_L, Stack_P"),
                '"context-based model get higher MAP score than stacking versions"', P, where),
        V.Claim(f"{prefix}WNR, Cxt_LP vs the best other model", pick(lambda: ok["Cxt_LP"]["WNR"]), "", V.HIGHER,
                V.better_than(pick(lambda: max(ok[k]["WNR"] for k in others)), V.HIGHER, "best of the other 5"),
                '"Cxt_LP obtaining the highest score"', P, where),
    ]


def _coverage_claims(sc: dict, prefix: str, unit: str) -> list:
    """Per model, the places learned and the coverage (issue 19, not in the paper):
    the places without a test; the coverage of each combined model tested ≥ LPMP's
    (a 3WD / MAP better than LPMP's that covers fewer positions is won by answering
    from few, far places), LPMP's without a test."""
    out = []
    ref = sc.get("LPMP", {}).get("coverage")
    basis = ("not in the paper (issue 19): a model that beats LPMP on 3WD / MAP must answer from places "
             "learned near the query at least as often as LPMP")
    for k in MODELS:
        m = sc.get(k)
        if not m:
            continue
        r = m.get("coverage_radius")
        out.append(V.Claim(f"{prefix}{k} places learned", m.get("places"), "places", V.NEUTRAL,
                           says="3WD and MAP rank the learned places only: read them beside this count"))
        name = f"{prefix}{k} coverage (winner within {r:g} {unit})" if r is not None else f"{prefix}{k} coverage"
        if k == "LPMP":
            out.append(V.Claim(name, m.get("coverage"), "", V.HIGHER,
                               says="the reference of the combined models' coverage"))
        else:
            out.append(V.Claim(name, m.get("coverage"), "", V.HIGHER,
                               V.at_least(ref, "LPMP, the local pathway alone"), basis))
    return out


def claims(e1: dict, e2: dict, nord: dict) -> list:
    """The claims of experiments 1 and 2 of ../shared/papers/002_6d8cf0c345f63bc2.txt
    (sect. VI-B, VII-C, VIII) on the synthetic route, and the Fig. 5 orderings
    again on the Nordland frames (not in the paper). Fig. 5 gives bars, no
    numbers: each claim is the ordering the text states."""
    P = V.PAPERS["context"]
    glob = ("proflum", "profcol", "profgab", "allprof")
    runs = [(d, v) for d in glob for v in e1[d]]
    fewer = sum(e1[d][v] < e1["rhotheta"][v] for d, v in runs)
    out = [
        V.Claim("Exp. 1 runs where a global descriptor recruits fewer places", fewer / len(runs), "", V.HIGHER,
                V.at_least(ALMOST_ALL, "almost all: 80 % of the (descriptor, v) runs, our reading"),
                '"the difference in terms of discrimination granularity can be seen for almost all of the '
                'vigilance values"', P, "sect. VI-B, Fig. 4"),
        V.Claim("Exp. 1 places at v = 0.8, the most of any global descriptor", max(e1[d]["0.8"] for d in glob), "",
                V.NEUTRAL, V.below(e1["rhotheta"]["0.8"], "rhotheta"),
                '"global descriptors recruit less place cells than the local descriptor rhotheta"', P,
                "sect. VI-B, Fig. 4"),
    ]
    out += _ordering_claims(e2, "Exp. 2 ", "sect. VII-C, Fig. 5")
    out += _coverage_claims(e2, "Exp. 2 ", "m")
    r_lp = _ratio(e2["Cxt_LP"])
    falling = [r for r in (_ratio(e2[k]) for k in ("Cxt_P", "Stack_L", "Stack_P", "LPMP")) if r is not None]
    out += [
        V.Claim("Exp. 2 Cxt_LP framerate, end of learning / start", r_lp, "", V.HIGHER,
                V.at_least(ALMOST_CONSTANT, "almost constant: within 20 %, our reading"),
                '"the framerate stays almost constant in the case of Cxt_LP and Cxt_L"', P, "sect. VII-C, Fig. 6"),
        V.Claim("Exp. 2 framerate end/start, best of Cxt_P, Stack_L, Stack_P, LPMP", max(falling) if falling else None,
                "", V.HIGHER, V.below(r_lp, "Cxt_LP's"), '"while it decreases over time for all the other models"', P,
                "sect. VII-C, Fig. 6"),
        V.Claim("Exp. 2 Cxt_LP framerate while exploring", e2["Cxt_LP"].get("framerate_explore"), "images/s",
                V.HIGHER, V.at_least(FRAMERATE_OK, "paper: acceptable on a robot"),
                '"a framerate of 2.5 images/sec ... we consider it is an acceptable framerate"', P, "sect. VIII"),
    ]
    if "frames" in nord:
        out += [c for c in _ordering_claims(nord, "Nordland: ", "Fig. 5 claims, on Nordland (not in the paper)")
                if "3WD, worst" in c.name or "WNR" in c.name]
        out += _coverage_claims(nord, "Nordland: ", "frames")
    return out


if __name__ == "__main__":
    sys.exit(O.run_main(main))
