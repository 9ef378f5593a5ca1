"""Shared machinery of the LPMP experiment scripts (``scripts/place_fields.py``,
``scripts/homing.py``, ``scripts/lpmp_nordland.py``):
the learn-then-sweep protocol of ../shared/papers/000_561db3bc90fe481a.txt
Figs. 9, 11, 12 on the synthetic world, and the place-field measures.

Protocol: the robot drives the line forth (learning pass: a place is learned
at each of the 5 aligned positions), turns in place, and drives it back (the
sweep: place-cell activities recorded at every step). Azimuths are world
azimuths (compass), so the direction of travel does not matter.
"""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

# The vision front end registers on import until the lead wires it into groups.vision.
import groups.vision.focus  # noqa: E402,F401
import groups.vision.gradient  # noqa: E402,F401
import groups.vision.logpolar  # noqa: E402,F401
from groups.io.world import robot as rb  # noqa: E402
from groups.io.world.description import load_world  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402

NETWORK = ROOT / "networks" / "lpmp.yaml"

#: Tab. 1 columns, as network-parameter overrides of networks/lpmp.yaml.
TAB1 = {
    "fig9": dict(width=1500, height=240, alpha=0.8, dog_sigma1=3.0, dog_sigma2=4.0, dog_size=15,
                 view=[32, 32], radius=40.0, interpretations=4, rho1=0.33, rho2=8.0,
                 diffusion="linear", stm=0, rho_l=1.0),
    "fig11": dict(width=1500, height=240, alpha=0.8, dog_sigma1=3.0, dog_sigma2=4.0, dog_size=15,
                  view=[32, 32], radius=40.0, interpretations=4, rho1=0.33, rho2=None,
                  diffusion="linear", stm=4, rho_l=1.0),
    "fig12": dict(width=750, height=120, alpha=1.0, dog_sigma1=1.0, dog_sigma2=2.0, dog_size=5,
                  view=[16, 16], radius=20.0, interpretations=4, rho1=0.2, rho2=1.0,
                  diffusion="gaussian", stm=4, rho_l=0.25),
}

#: The environments of the sweeps: line, places (offsets along it), sweep step.
ENVS = {
    "room": dict(world="room", line=((2.5, 0.6), (2.5, 5.4)), places=[1.2, 1.8, 2.4, 3.0, 3.6], step=0.02),
    "campus": dict(world="campus", line=((2.5, 15.0), (27.5, 15.0)),
                   places=[2.5, 7.5, 12.5, 17.5, 22.5], step=0.10),
}


def protocol(env: dict, step: float | None = None, dt: float = 0.1, turn_rate: float = 90.0):
    """Poses of the forth-turn-back route, the learn steps and the sweep steps."""
    step = env["step"] if step is None else step
    a, b = env["line"]
    tr = rb.route([a, b], step, math.radians(turn_rate) * dt, dt, repeat=2)
    poses = np.asarray(tr.poses)
    a_ = np.asarray(a)
    u = (np.asarray(b) - a_) / np.linalg.norm(np.asarray(b) - a_)
    s = (poses[:, :2] - a_) @ u
    moving_back = np.zeros(len(poses), bool)
    # the sweep: the frames after the turn at b (heading reversed)
    turn_idx = int(np.argmax(s >= s.max() - 1e-9))
    back = np.arange(len(poses)) > turn_idx
    heading_back = np.abs(((poses[:, 2] - math.atan2(-u[1], -u[0]) + math.pi) % (2 * math.pi)) - math.pi) < 1e-6
    moving_back = back & heading_back
    sweep = np.flatnonzero(moving_back)
    learn = [int(np.argmin(np.abs(s[:turn_idx + 1] - d))) for d in env["places"]]
    return poses, s, learn, sweep


def run_sweep(env_name: str, fig: str, *, overrides: dict | None = None, step: float | None = None,
              seed: int = 0, progress: bool = True, desc: str = "", camera: dict | None = None,
              occlude_from_middle: bool = False, occlusion=None):
    """Learn the 5 places, sweep the line back; returns a dict with positions along
    the line (m), place positions, and the (n_sweep, n_places) activities."""
    env = ENVS[env_name]
    poses, s, learn, sweep = protocol(env, step)
    params = dict(TAB1[fig])
    params.update(world=env["world"], learn_steps=learn, step=env["step"] if step is None else step,
                  places=16)
    ov = {k: v for k, v in (overrides or {}).items()}
    net_params = {k: v for k, v in ov.items() if "." not in k}
    params.update(net_params)
    a, b = env["line"]
    spec_ov = dict(params)
    spec_ov.update({"groups.robot.params.trajectory": "route",
                    "groups.robot.params.points": [list(a), list(b)],
                    "groups.robot.params.repeat": 2})
    if occlude_from_middle:
        mid = int(sweep[len(sweep) // 2])
        spec_ov["groups.camera.params.occlusion"] = list(occlusion or [0.0, 180.0])
        spec_ov["groups.camera.params.occlusion_start"] = mid
    for k, v in (camera or {}).items():
        spec_ov[f"groups.camera.params.{k}"] = v
    spec_ov.update({k: v for k, v in ov.items() if "." in k})
    spec = load_spec(NETWORK, spec_ov, record=[])
    net = build(spec, seed=seed)
    n_steps = int(sweep[-1]) + 1
    n_places = len(env["places"])
    act = np.zeros((len(sweep), n_places), np.float32)
    pose_log = np.zeros((n_steps, 3))
    counts = {}
    pos = {int(t): i for i, t in enumerate(sweep)}
    it = range(n_steps)
    if progress:
        from tqdm import tqdm
        it = tqdm(it, desc=desc or f"{env_name}/{fig}", leave=False, mininterval=2.0)
    for t in it:
        net.step()
        pose_log[t] = net.groups["robot"].out["pose"]
        i = pos.get(t)
        if i is not None:
            act[i] = net.groups["ec"].out["out"][:n_places]
    counts["landmarks"] = int(net.groups["pr"].active)
    counts["triplets"] = int(net.groups["prph"].active)
    counts["places"] = int(net.groups["ec"].active)
    timings = {k: v["mean_us"] for k, v in net.timings().items()}
    net.close()
    return {"s": s[sweep], "places": np.asarray(env["places"]), "act": act, "counts": counts,
            "learn_steps": learn, "occlusion_s": (float(s[int(sweep[len(sweep) // 2])])
                                                  if occlude_from_middle else None),
            "timings_us": timings}


def _interval_len(mask: np.ndarray, s: np.ndarray, centre: int) -> float:
    """Length (m) of the contiguous run of ``mask`` containing index ``centre``."""
    if not mask[centre]:
        return 0.0
    lo = centre
    while lo > 0 and mask[lo - 1]:
        lo -= 1
    hi = centre
    while hi < len(mask) - 1 and mask[hi + 1]:
        hi += 1
    return float(abs(s[hi] - s[lo]))


def field_metrics(res: dict) -> dict:
    """Per curve: activity at its learned place, field width at half height (above
    the curve's minimum over the sweep) and at half maximum, the "useful diameter"
    (our reading of the paper's sect. 2.3 phrase: the extent around the place
    where the cell still responds, above its minimum by 10 % of its range), overlap of neighbouring
    fields (length where both are above their half height), and the fraction of
    sweep positions whose winner is the nearest learned place."""
    s, places, act = res["s"], res["places"], res["act"]
    n = len(places)
    idx = [int(np.argmin(np.abs(s - d))) for d in places]
    peak, width_hh, width_hm, above, useful = [], [], [], [], []
    for k in range(n):
        c = act[:, k]
        pk = float(c[idx[k]])
        lo = float(c.min())
        hh = c >= lo + 0.5 * (pk - lo) if pk > lo else np.zeros_like(c, bool)
        peak.append(pk)
        width_hh.append(_interval_len(hh, s, idx[k]))
        useful.append(_interval_len(c >= lo + 0.1 * (pk - lo), s, idx[k]) if pk > lo else 0.0)
        width_hm.append(_interval_len(c >= 0.5 * pk, s, idx[k]) if pk > 0 else 0.0)
        above.append(hh)
    ds = float(np.median(np.abs(np.diff(s)))) if len(s) > 1 else 0.0
    overlap = [float(np.count_nonzero(above[k] & above[k + 1]) * ds) for k in range(n - 1)]
    nearest = np.argmin(np.abs(s[:, None] - places[None, :]), axis=1)
    winner = np.argmax(act, axis=1)
    inside = (s >= places.min() - 0.5 * np.diff(places).mean()) & (s <= places.max() + 0.5 * np.diff(places).mean())
    return {
        "peak_at_place": peak,
        "is_max_at_own_place": [bool(int(np.argmax(act[idx[k]])) == k) for k in range(n)],
        "width_half_height_m": width_hh,
        "width_half_max_m": width_hm,
        "useful_diameter_m": useful,
        "overlap_m": overlap,
        "winner_is_nearest": float(np.mean(winner == nearest)),
        "winner_is_nearest_within_places": float(np.mean((winner == nearest)[inside])),
        "mean_activity": float(act.mean()),
        "min_activity": float(act.min()),
        "roughness": float(np.mean(np.abs(np.diff(act, axis=0)))),
    }


def plot_fields(ax, res: dict, title: str):
    s = res["s"]
    for k in range(res["act"].shape[1]):
        ax.plot(s, res["act"][:, k], lw=1.2, label=f"PC {k}")
    for d in res["places"]:
        ax.axvline(d, color="k", lw=0.5, ls=":")
    if res.get("occlusion_s") is not None:
        ax.axvspan(min(s), res["occlusion_s"], color="0.85", zorder=0, label="occluded")
    ax.set_xlabel("position along the line (m)")
    ax.set_ylabel("place-cell activity")
    ax.set_ylim(0, 1.05)
    ax.set_title(title, fontsize=9)


def out_dir(args_out: str | None, script: str) -> Path:
    d = Path(args_out) if args_out else ROOT / "results" / Path(script).stem
    d.mkdir(parents=True, exist_ok=True)
    return d

