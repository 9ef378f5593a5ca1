"""RatSLAM benchmarks (St Lucia configuration), all measured in one run: the
local view cells at 1,000 and 10,000 stored templates (mean prefilter off and
on), the pose cells (attractor + path integration + best pose) on a settled
packet and on a full grid, the experience map (a whole step: odometry, action,
20 relaxation loops, outputs) at 1,000 and 10,000 experiences, and frames/s of
the whole back end (view cells at 10,000 templates → pose cells → experience
map at 2,000 experiences) through the groups' ``step``, with the pruning
(``fps_at_10k_templates``) and by brute force, back to back on the same views.

Targets from the issue (OpenRatSLAM's C++ core on this kind of machine ≈ 0.85 ms
per frame for the pose cells and ≈ 3 µs per template): pose cells ≤ 0.3 ms,
view matching ≤ 1.5 µs per template with the prefilter off, ≥ 200 frames/s at
10,000 templates. The machine is shared: every figure is timed in each of
several interleaved rounds (so that a busy spell hits all of them alike) and
the median over rounds is reported; compare figures of the same run.
``run(quick)`` returns a flat dict; numba compile is excluded (warm-up)."""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _view_cells(n_templates: int, prefilter: bool, rng, prune: bool = False, threads: int = 1):
    from groups.ratslam.view_cells import ViewCells
    from neurosim.testing import drive
    h = drive(ViewCells, {"mean_prefilter": prefilter, "prune": prune, "threads": threads},
              {"view": [rng.random((10, 60), dtype=np.float32)]}, size=n_templates + 10)
    g = h.group
    # templates of random texture around a common mean (as real views: the prefilter passes most of them)
    g.templates[:n_templates] = rng.random((n_templates, 600), dtype=np.float32)
    g.means[:n_templates] = g.templates[:n_templates].mean(1)
    g.n_templates[...] = n_templates
    g.templates_changed()                 # written directly: rebuild the pruning's quantised copies
    g.p._values["learn"] = False          # keep the library size fixed while timing
    return h


def _pose_cells(rng):
    from groups.ratslam.pose_cells import PoseCells
    from neurosim.testing import drive
    h = drive(PoseCells, {}, {"odometry": [np.array([0.4, 0.03], np.float32)],
                              "template": [np.array([-1], np.int64)]})
    h.step(50)                            # a settled packet
    return h


def _experience_map(n: int, rng):
    """A map of n experiences along a noisy loop with a loop closure every 50."""
    from groups.ratslam.experience_map import ExperienceMap
    from neurosim.testing import drive
    h = drive(ExperienceMap, {"max_experiences": n + 10, "max_links": 2 * n + 10},
              {"odometry": [np.array([0.4, 0.03], np.float32)], "pose": [np.array([15.0, 15.0, 0.0], np.float32)],
               "template": [np.array([0], np.int64)]})
    g = h.group
    ang = np.linspace(0, 2 * math.pi, n, endpoint=False)
    g.ex[:n] = 100 * np.cos(ang) + rng.normal(0, 1, n)
    g.ey[:n] = 100 * np.sin(ang) + rng.normal(0, 1, n)
    g.eth[:n] = ang + math.pi / 2
    g.epc[:n] = (15.0, 15.0, 0.0)
    g.evt[:n] = np.arange(n)
    g.n_exp[...] = n
    frm = np.r_[np.arange(n - 1), np.arange(50, n, 50)]
    to = np.r_[np.arange(1, n), np.arange(50, n, 50) - 50 + 1]
    m = len(frm)
    g.lfrom[:m], g.lto[:m] = frm, to
    g.ld[:m] = 2 * math.pi * 100 / n
    g.lhead[:m] = 0.0
    g.lface[:m] = 2 * math.pi / n
    g.order[:m] = np.argsort(frm, kind="stable")
    g.n_links[...] = m
    g.cur[...] = 0
    g.prev_vt[...] = 0                    # template 0 at experience 0's pose: no new experience while timing
    return g


def _timed(fn, batch: int) -> tuple[float, float]:
    """(median, min) seconds of one call over a batch (after the caller's warm-up)."""
    ts = []
    for _ in range(batch):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts), min(ts)


def run(quick: bool = False) -> dict:
    import groups  # noqa: F401  (registers the types)
    from groups.ratslam.pose_cells import (attractor_kernel, find_best_kernel, path_integration_kernel,
                                           work_buffer)
    rng = np.random.default_rng(0)
    rounds = 5 if quick else 15
    items: dict[str, tuple] = {}          # name → (callable, batch, scale to report)
    for n in (1000, 10000):
        for pf in (False, True):
            tag = "prefilter" if pf else "noprefilter"
            items[f"view_ms_per_frame_{n}_{tag}"] = (_view_cells(n, pf, rng).group.step, 3)     # brute force
            items[f"view_ms_per_frame_{n}_{tag}_pruned"] = (_view_cells(n, pf, rng, prune=True).group.step, 3)
    ph = _pose_cells(rng)
    pose = ph.group
    items["posecells_ms_per_frame"] = (pose.step, 50)
    # the pieces, on a copy of the settled packet (each call from the same state)
    settled = pose.cells.copy()
    P = settled.copy()
    bufs = [work_buffer(P.shape) for _ in range(3)]
    tmp = np.zeros(P.shape)

    def attractor():
        np.copyto(P, settled)
        attractor_kernel(P, pose._we, pose._wi, pose.p.global_inhib, *bufs)

    def integration():
        np.copyto(P, settled)
        path_integration_kernel(P, tmp, 0.4, 0.03)

    def best():
        find_best_kernel(settled, 3)
    items["posecells_attractor_ms"] = (attractor, 50)
    items["posecells_path_integration_ms"] = (integration, 50)
    items["posecells_find_best_full_grid_ms"] = (best, 50)
    full = np.random.default_rng(1).random(P.shape)
    full /= full.sum()

    def dense():                          # worst case: activity everywhere (the box is the whole grid)
        np.copyto(P, full)
        attractor_kernel(P, pose._we, pose._wi, 0.0, *bufs)
    items["posecells_attractor_full_grid_ms"] = (dense, 5)
    for n in (1000, 10000):
        em = _experience_map(n, rng)
        items[f"expmap_ms_per_frame_{n}_experiences"] = (em.step, 3)
        items[f"expmap_relax_ms_{n}_experiences"] = (em.relax, 3)
    # the whole back end through the groups' steps: view cells at 10k templates (prefilter on, as
    # in the networks) → pose cells → experience map (2,000 experiences); with the exact pruning
    # (the default) and by brute force, on the same random views (the worst case of the pruning:
    # every template is about as far from the view)
    views = rng.random((64, 10, 60), dtype=np.float32)

    def make_frame(prune: bool, threads: int = 1):
        vh = _view_cells(10000, True, np.random.default_rng(7), prune=prune, threads=threads)  # the same library
        view = vh.group
        net_pose = _pose_cells(rng)
        emh_g = _experience_map(2000, rng)
        counter = [0]

        def frame():
            vh.feed("view", views[counter[0] % 64])
            counter[0] += 1
            view.step()
            net_pose.feed("template", view.out["id"])
            net_pose.group.step()
            emh_g.step()                       # reads its own fixed inputs (pose, template 0)
        return frame, vh
    frame, net_view = make_frame(True)
    frame_bf, net_view_bf = make_frame(False)
    items["network_ms_per_frame_10k_templates"] = (frame, 3)
    items["network_ms_per_frame_10k_templates_bruteforce"] = (frame_bf, 3)
    # the bound pass on two threads (param threads: 2; the default is 1, the machine is shared)
    items["network_ms_per_frame_10k_templates_2threads"] = (make_frame(True, threads=2)[0], 3)
    items["view_ms_per_frame_10000_prefilter_pruned_2threads"] = (
        _view_cells(10000, True, rng, prune=True, threads=2).group.step, 3)
    items["expmap_ms_per_frame_2000_experiences"] = (_experience_map(2000, rng).step, 3)
    for fn, _ in items.values():          # warm-up: numba compile, caches
        fn()
    samples = {k: [] for k in items}
    fastest = {k: math.inf for k in items}
    for _ in range(rounds):
        for k, (fn, batch) in items.items():
            med, low = _timed(fn, batch)
            samples[k].append(med)
            fastest[k] = min(fastest[k], low)
    out: dict = {"rounds": rounds}
    for k, v in samples.items():
        out[k] = round(statistics.median(v) * 1e3, 4)
        out[k + "_spread"] = round((max(v) - min(v)) / statistics.median(v), 3)
    for n in (1000, 10000):
        for tag in ("noprefilter", "prefilter"):
            for sfx in ("", "_pruned"):
                out[f"view_us_per_template_{n}_{tag}{sfx}"] = round(out[f"view_ms_per_frame_{n}_{tag}{sfx}"] * 1e3 / n,
                                                                    4)
    out["view_us_per_template"] = out["view_us_per_template_10000_noprefilter"]
    # the exact pruning (the default of the group) with the prefilter off: every template is
    # bounded by the uint8 SIMD pass, the few that the bound cannot rule out compared in float
    out["view_us_per_template_pruned"] = out["view_us_per_template_10000_noprefilter_pruned"]
    out["view_us_per_template_1000"] = out["view_us_per_template_1000_noprefilter"]
    out["view_us_per_template_10000"] = out["view_us_per_template_10000_noprefilter"]
    out["expmap_ms_1000"] = out["expmap_ms_per_frame_1000_experiences"]
    out["expmap_ms_10000"] = out["expmap_ms_per_frame_10000_experiences"]
    out["posecells_box_cells"] = int(pose.out["box"][0])
    ms = out["network_ms_per_frame_10k_templates"]
    out["fps_at_10k_templates"] = round(1e3 / ms, 1)
    # on a loaded machine a frame of a few ms is often preempted for a whole scheduler slice
    # (≈ 4 ms with 5 busy processes on 2 cores: the same input then takes 1.3 or 5.3 ms), so
    # the median of a frame can hold a slice; the fastest frame shows the code's own cost
    out["fps_at_10k_templates_fastest_frame"] = round(1.0 / fastest["network_ms_per_frame_10k_templates"], 1)
    out["fps_at_10k_templates_bruteforce_fastest_frame"] = round(
        1.0 / fastest["network_ms_per_frame_10k_templates_bruteforce"], 1)
    out["fps_at_10k_templates_2threads"] = round(1e3 / out["network_ms_per_frame_10k_templates_2threads"], 1)
    out["fps_at_10k_templates_bruteforce"] = round(1e3 / out["network_ms_per_frame_10k_templates_bruteforce"], 1)
    out["network_pruned_vs_bruteforce_speedup"] = round(out["network_ms_per_frame_10k_templates_bruteforce"] / ms, 2)
    # the pruned and the brute-force network saw the same views and library: the same matches
    out["network_pruned_same_match"] = bool(
        (net_view.out["best"][0], net_view.out["difference"][0]) ==
        (net_view_bf.out["best"][0], net_view_bf.out["difference"][0]))
    out["network_view_templates_compared_in_float"] = int(net_view.group.compared)
    # the same frame assembled from the parts measured in this run (prefilter on passes every template here)
    vpr = out["view_ms_per_frame_10000_prefilter_pruned"]
    parts = vpr + out["posecells_ms_per_frame"]
    out["network_view_share"] = round(vpr / ms, 3)
    out["network_expmap_share"] = round(out["expmap_ms_per_frame_2000_experiences"] / ms, 3)
    # what the frame costs beyond its parts (feeds, group plumbing, a busier pose-cell packet)
    out["network_overhead_ms"] = round(ms - parts - out["expmap_ms_per_frame_2000_experiences"], 4)
    out["fps_at_10k_templates_10k_experiences"] = round(
        1e3 / (vpr + out["posecells_ms_per_frame"] + out["expmap_ms_10000"]), 1)
    out["target_posecells_0.3ms"] = out["posecells_ms_per_frame"] <= 0.3
    out["target_view_1.5us"] = out["view_us_per_template"] <= 1.5
    out["target_200fps"] = out["fps_at_10k_templates"] >= 200
    # the YAML network on real frames, if the data is there (engine overhead included)
    try:
        from neurosim.data import data_root
        if data_root(required=False) is not None:
            from neurosim import EndOfData
            from neurosim.network import build
            from neurosim.spec import load_spec
            root = Path(__file__).resolve().parents[1]
            net = build(load_spec(root / "networks" / "ratslam.yaml", {"range": [0, 400 if not quick else 150]}))
            net.step()
            boxes = []
            t = time.perf_counter()
            k = 0
            try:
                while True:
                    net.step()
                    boxes.append(int(net.groups["pose"].out["box"][0]))
                    k += 1
            except EndOfData:
                pass
            out["ratslam_yaml_nordland_steps_per_s"] = round(k / (time.perf_counter() - t), 1)
            out["ratslam_yaml_nordland_posecell_box_median"] = float(np.median(boxes))
    except Exception as e:        # pragma: no cover  (a benchmark never fails on missing data)
        out["ratslam_yaml_nordland_error"] = str(e)
    return out


if __name__ == "__main__":
    import json
    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
