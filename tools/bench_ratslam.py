"""RatSLAM benchmarks (St Lucia configuration): ms per frame of the local view
cells at 1,000 and 10,000 stored templates (mean prefilter off and on), of the
pose cells (attractor + path integration + best pose) and of the experience map
(relaxation, 20 loops), and frames/s of the whole back end at 10,000 templates.

Targets from the issue (OpenRatSLAM's C++ core on this kind of machine ≈ 0.85 ms
per frame for the pose cells and ≈ 3 µs per template): pose cells ≤ 0.3 ms,
view matching ≤ 1.5 µs per template with the prefilter off, ≥ 200 frames/s at
10,000 templates. ``run(quick)`` returns a flat dict; median over repeats,
after a warm-up (numba compile excluded)."""
from __future__ import annotations

import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def _median_ms(fn, repeats: int) -> float:
    fn()
    ts = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t)
    return statistics.median(ts) * 1e3


def _view_cells(n_templates: int, prefilter: bool, rng):
    from groups.ratslam.view_cells import ViewCells
    from neurosim.testing import drive
    h = drive(ViewCells, {"mean_prefilter": prefilter}, {"view": [rng.random((10, 60), dtype=np.float32)]},
              size=n_templates + 10)
    g = h.group
    # templates of random texture around a common mean (as real views: the prefilter passes most of them)
    g.templates[:n_templates] = rng.random((n_templates, 10, 60), dtype=np.float32)
    g.means[:n_templates] = g.templates[:n_templates].reshape(n_templates, -1).mean(1)
    g.n_templates[...] = n_templates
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
              {"odometry": [np.zeros(2, np.float32)], "pose": [np.zeros(3, np.float32)],
               "template": [np.array([0], np.int64)]})
    g = h.group
    ang = np.linspace(0, 2 * math.pi, n, endpoint=False)
    g.ex[:n] = 100 * np.cos(ang) + rng.normal(0, 1, n)
    g.ey[:n] = 100 * np.sin(ang) + rng.normal(0, 1, n)
    g.eth[:n] = ang + math.pi / 2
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
    return g


def run(quick: bool = False) -> dict:
    import groups  # noqa: F401  (registers the types)
    rng = np.random.default_rng(0)
    rep = 5 if quick else 30
    out: dict = {}
    for n in (1000, 10000):
        for pf in (False, True):
            h = _view_cells(n, pf, rng)
            ms = _median_ms(h.group.step, rep)
            tag = "prefilter" if pf else "noprefilter"
            out[f"view_ms_per_frame_{n}_{tag}"] = round(ms, 4)
            out[f"view_us_per_template_{n}_{tag}"] = round(ms * 1e3 / n, 4)
    out["view_us_per_template"] = out["view_us_per_template_10000_noprefilter"]
    h = _pose_cells(rng)
    g = h.group
    out["posecells_ms_per_frame"] = round(_median_ms(g.step, rep * 10), 4)
    out["posecells_box_cells"] = int(g.out["box"][0])
    b0, b1, b2 = g._bufs
    from groups.ratslam.pose_cells import attractor_kernel, path_integration_kernel
    out["posecells_attractor_ms"] = round(_median_ms(
        lambda: attractor_kernel(g.cells, g._we, g._wi, g.p.global_inhib, b0, b1, b2), rep * 10), 4)
    out["posecells_path_integration_ms"] = round(_median_ms(
        lambda: path_integration_kernel(g.cells, b0, 0.4, 0.03), rep * 10), 4)
    # worst case: activity everywhere (the box is the whole grid)
    full = np.random.default_rng(1).random(g.cells.shape)
    full /= full.sum()

    def dense():
        np.copyto(g.cells, full)
        attractor_kernel(g.cells, g._we, g._wi, 0.0, b0, b1, b2)
    out["posecells_attractor_full_grid_ms"] = round(_median_ms(dense, rep), 4)
    for n in (1000, 10000):
        em = _experience_map(n, rng)
        out[f"expmap_relax_ms_{n}_experiences"] = round(_median_ms(em.relax, max(3, rep // 3)), 4)
    # the whole back end (view cells at 10k templates → pose cells → experience map)
    vh = _view_cells(10000, True, rng)
    ph = _pose_cells(rng)
    em = _experience_map(2000, rng)
    view, pose = vh.group, ph.group
    views = rng.random((64, 10, 60), dtype=np.float32)

    def frame(i=[0]):
        vh.feed("view", views[i[0] % 64])
        i[0] += 1
        view.step()
        vt = int(view.out["id"][0])
        if vt >= 0:
            pose.on_view_template(vt, 0.0)
        pose.on_odo(0.4, 0.03)
        em.on_odo(0.4, 0.03)
        em.get_action(pose.best, max(vt, 0), 0.0)
        em.relax()
    ms = _median_ms(frame, rep)
    out["network_ms_per_frame_10k_templates"] = round(ms, 4)
    out["fps_at_10k_templates"] = round(1e3 / ms, 1)
    # the YAML network on real frames, if the data is there (engine overhead included)
    try:
        from neurosim.data import data_root
        if data_root(required=False) is not None:
            from neurosim.network import build
            from neurosim.spec import load_spec
            root = Path(__file__).resolve().parents[1]
            net = build(load_spec(root / "networks" / "ratslam.yaml", {"range": [0, 400 if not quick else 100]}))
            net.step()
            t = time.perf_counter()
            k = 0
            from neurosim import EndOfData
            try:
                while True:
                    net.step()
                    k += 1
            except EndOfData:
                pass
            out["ratslam_yaml_nordland_steps_per_s"] = round(k / (time.perf_counter() - t), 1)
    except Exception as e:        # pragma: no cover  (a benchmark never fails on missing data)
        out["ratslam_yaml_nordland_error"] = str(e)
    return out


if __name__ == "__main__":
    import json
    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
