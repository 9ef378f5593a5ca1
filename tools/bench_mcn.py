"""Benchmarks of the minicolumn network and the grid-cell network
(``python tools/bench.py mcn --json [--quick]``, or ``python tools/bench_mcn.py``).

MCN, worst case (``mcn_fps_at_N``): frames/s while learning, measured around
frame 100, 700, 1,000, 2,000 and (full run) 5,000 of one long run on the
paper's parameters (k_max 100, k_min 50, 800 connections, 32 cells, θ 0.55)
with 8,192-bit sLSBH-like inputs (2,048 bits set). These inputs are *random*
codes — the worst case: every frame is new and creates k_min = 50 minicolumns
and 50 × 50 PLCs — so the frame count is also the growth of the network
(250,000 columns at 5,000 frames).

MCN, real data (``mcn_real_fps_at_N``, ``mcn_real_columns_at_N``): the same
network learning on the input of the Nordland evaluation (``networks/mcn.yaml``:
frame → 32×16 patch-normalised template → sLSBH, m = 4,096: 8,192 bits, 2,048
set). Only summer and winter exist (1,788 frames each), so the sequence is
summer, winter, then summer again (a second lap of the route, which the MCN
mostly recognises) up to 5,000 frames (2,000 with ``--quick``). The codes are
computed before timing (the timed part is ``MinicolumnNetwork.compute`` only);
``mcn_real_created_<phase>`` counts the columns created in each lap. At the last
mark the overlap step is also timed in the other layouts on the real network
(``mcn_real_overlap_ms_<layout>_at_N``). Without the data folder the real keys
are absent and ``mcn_real_skipped`` names the path looked for. Memory: bytes of
the connection arrays and the process RSS (``mcn_rss_mb`` resident with the
network at its last mark, before the layout comparisons; ``mcn_peak_rss_mb``
the peak, which includes the input-space bitsets and inverted index built for
them).

Old vs new in the same run: the network uses the grouped layout (masks over the
union of each creation group, pruned overlap; ``groups/neocortex/mcn.py``). At
1,000 and at the last mark the overlap step is timed on the same network and
input in the previous layouts too — packed input-space bitsets
(``mcn_overlap_ms_bitset_at_N``, the layout before) and, at 1,000, an inverted
index by input bit — and with the grouped kernel on 2 threads; candidates are
checked identical. ``mcn_bitset_fps_at_1000`` runs the previous layout
(``layout='bitset'``) from frame 0 on the same inputs, whose winners are
checked identical to the grouped run's at every frame up to 1,000.
``mcn_2threads_fps_at_N`` and ``mcn_real_2threads_fps_at_N`` repeat the two runs
with ``threads: 2`` (the overlap split over both cores; the same winners).

GCN: ms per step at 100×100×18 with one packet (sparse path, moving at 10 Hz
odometry speeds) and with several packets (the dense fallback:
``gcn_dense_ms_per_step`` the default separable method,
``gcn_dense_fft_ms_per_step`` the float32 FFT, interleaved in the same run),
and the convolution alone on the whole torus. Timings are medians (GCN: the
median of 3 rounds of per-step medians; MCN: the median over 30 frames around
each mark) — the machine is shared and noisy.
"""
from __future__ import annotations

import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from groups.entorhinal.attractor import GridCellNetwork, _fft, separable_convolve  # noqa: E402
from groups.neocortex.mcn import MinicolumnNetwork, overlap_kernel, pack_bits  # noqa: E402
from numba import njit  # noqa: E402
from neurosim.data import data_root  # noqa: E402


def _rss_mb() -> float:
    """Resident set size of this process now (MiB), from /proc (peak RSS if absent)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * resource.getpagesize() / 2 ** 20
    except OSError:
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def _codes(rng, n, bits=8192, active=2048):
    X = np.zeros((n, bits), bool)
    for i in range(n):
        X[i, rng.choice(bits, active, replace=False)] = True
    return X


@njit(nogil=True, cache=True)
def _inverted_index(ff_bits, n_cols, n_input):
    """CSR inverted index of the feed-forward connections: for each input bit,
    the columns connected to it (ascending)."""
    deg = np.zeros(n_input + 1, np.int64)
    for j in range(n_cols):
        for w in range(ff_bits.shape[1]):
            v = ff_bits[j, w]
            for b in range(64):
                if (v >> np.uint64(b)) & np.uint64(1):
                    deg[w * 64 + b + 1] += 1
    ptr = np.cumsum(deg)
    fill = ptr[:-1].copy()
    cols = np.zeros(ptr[-1], np.int32)
    for j in range(n_cols):
        for w in range(ff_bits.shape[1]):
            v = ff_bits[j, w]
            for b in range(64):
                if (v >> np.uint64(b)) & np.uint64(1):
                    cols[fill[w * 64 + b]] = j
                    fill[w * 64 + b] += 1
    return ptr, cols


@njit(nogil=True, cache=True)
def _overlap_inverted(ptr, cols, active, acc, touched, ff_count, theta, cand, score):
    """The overlap accumulated over the columns of the active bits only (the
    inverted-index alternative to :func:`overlap_kernel`); candidates ascending."""
    nt = 0
    for a in range(active.shape[0]):
        b = active[a]
        for e in range(ptr[b], ptr[b + 1]):
            c = cols[e]
            if acc[c] == 0:
                touched[nt] = c
                nt += 1
            acc[c] += 1
    touched[:nt].sort()
    n = 0
    for k in range(nt):
        j = touched[k]
        o = np.float64(acc[j]) / ff_count[j]
        acc[j] = 0
        if o >= theta:
            cand[n] = j
            score[n] = o
            n += 1
    return n


def _overlap_grouped(m, words, threads, cand, score):
    """The grouped overlap of MCN ``m`` with the given thread count (its own setting restored)."""
    keep, m.threads = m.threads, threads
    try:
        n = m._overlap(words)
        cand[:n], score[:n] = m._cand[:n], m._score[:n]
        return n
    finally:
        m.threads = keep


def bench_overlap_layouts(m, x, inverted=True) -> dict:
    """Overlap step of the MCN ``m`` (grouped layout) on input ``x``, against
    the same connections as packed input-space bitsets (the layout before) and
    as an inverted index by input bit; same input, identical candidates."""
    words = np.zeros(m.n_words, np.uint64)
    pack_bits(x, words)
    ff_bits = m.column_bits()
    active = np.flatnonzero(x).astype(np.int64)
    res = {}
    c0, s0 = np.zeros(m.n_cols, np.int64), np.zeros(m.n_cols)
    runs = {"grouped": lambda c, s: _overlap_grouped(m, words, 1, c, s),
            "grouped_2threads": lambda c, s: _overlap_grouped(m, words, 2, c, s),
            "bitset": lambda c, s: overlap_kernel(ff_bits, m.ff_count, m.n_cols, words, m.theta, c, s)}
    if inverted:
        ptr, cols = _inverted_index(ff_bits, m.n_cols, m.n_input)
        acc, touched = np.zeros(m.n_cols, np.int32), np.zeros(m.n_cols, np.int64)
        runs["inverted_index"] = lambda c, s: _overlap_inverted(ptr, cols, active, acc, touched, m.ff_count,
                                                                m.theta, c, s)
        res["fanout"] = float(np.mean(np.diff(ptr)[active]))
    n0 = runs["bitset"](c0, s0)
    bufs = {}
    for k, f in runs.items():
        c, s = np.zeros(m.n_cols, np.int64), np.zeros(m.n_cols)
        n = f(c, s)
        assert n == n0 and np.array_equal(c[:n], c0[:n0]) and np.array_equal(s[:n], s0[:n0]), k
        bufs[k] = (c, s)
    meds = {k: [] for k in runs}
    for _ in range(3):                          # interleaved rounds: load changes hit all alike
        for k, f in runs.items():
            meds[k].append(_median_ms(lambda: f(*bufs[k]), 5, rounds=1))
    res.update({k: float(np.median(v)) for k, v in meds.items()})
    res["candidates"] = int(n0)
    return res


def _run_marks(m, marks, window, seed=0, record=None, on_mark=None):
    """Frames/s of ``m`` around each mark on the bench's random codes (seeded);
    ``record`` collects the winners of every frame; ``on_mark(mark, rng)`` after each."""
    rng = np.random.default_rng(seed)
    x = _codes(rng, 1)[0]
    w = m.compute(x, rng)                       # compile
    if record is not None:
        record.append(w.copy())
    out = {}
    t_frame = 1
    for mark in marks:
        while t_frame < mark - window:
            w = m.compute(_codes(rng, 1)[0], rng)   # a fresh random code: every frame is new
            if record is not None:
                record.append(w.copy())
            t_frame += 1
        times = []
        for _ in range(window):
            x = _codes(rng, 1)[0]
            t0 = time.perf_counter()
            w = m.compute(x, rng)
            times.append(time.perf_counter() - t0)
            if record is not None:
                record.append(w.copy())
            t_frame += 1
        out[mark] = 1.0 / float(np.median(times))
        if on_mark is not None:
            on_mark(mark, rng)
    return out


def bench_mcn(marks, window=30, layouts_at=1000) -> dict:
    out = {}
    # the previous layout up to 1,000 frames, its winners kept to check the new one
    old_w = []
    old_marks = [k for k in marks if k <= layouts_at]
    old = _run_marks(MinicolumnNetwork(8192, layout="bitset"), old_marks, window, record=old_w)
    out[f"mcn_bitset_fps_at_{old_marks[-1]}"] = old[old_marks[-1]]
    m = MinicolumnNetwork(8192)
    new_w = []

    def on_mark(mark, rng):
        out[f"mcn_columns_at_{mark}"] = m.n_cols
        out[f"mcn_connection_mb_at_{mark}"] = m.connection_bytes() / 2 ** 20
        if mark == old_marks[-1]:
            out["mcn_winners_identical_to_bitset"] = len(new_w) == len(old_w) and all(
                np.array_equal(a, b) for a, b in zip(new_w, old_w))
            new_w.clear()
            old_w.clear()
        if mark == marks[-1]:
            out["mcn_rss_mb"] = _rss_mb()       # resident now, with the network at its last mark
        if mark in (layouts_at, marks[-1]):
            lay = bench_overlap_layouts(m, _codes(rng, 1)[0], inverted=mark == layouts_at)
            for k in ("grouped", "grouped_2threads", "bitset", "inverted_index"):
                if k in lay:
                    out[f"mcn_overlap_ms_{k}_at_{mark}"] = lay[k]
            if "fanout" in lay:
                out[f"mcn_inverted_index_fanout_at_{mark}"] = lay["fanout"]

    fps = _run_marks(m, marks, window, record=new_w, on_mark=on_mark)
    for mark, v in fps.items():
        out[f"mcn_fps_at_{mark}"] = v
    out["mcn_connections"] = int(m.n_plc)
    out["mcn_peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def nordland_codes(season: str, span: tuple[int, int] | None = None) -> np.ndarray:
    """The sLSBH codes (frames × 8,192 bool) of one Nordland season (all its
    frames, or those of ``span`` = (start, stop)) exactly as the evaluation feeds the MCN
    (``networks/mcn.yaml``; the MCN group there is kept idle with k_min = 0, so
    this costs only the front end)."""
    from neurosim.network import build
    from neurosim.spec import load_spec
    root = Path(__file__).resolve().parents[1]
    ov = {"season": season, "groups.mcn.params.k_min": 0}
    if span is not None:
        ov["groups.frames.params.range"] = [int(span[0]), int(span[1])]
    net = build(load_spec(root / "networks/mcn.yaml", ov), seed=0)
    codes = []
    try:
        net.run(net.default_steps(), on_step=lambda _: codes.append(net.groups["code"].out["out"].reshape(-1).copy()))
    finally:
        net.close()
    return np.array(codes, bool)


def bench_mcn_real(marks, window=30, threads=1) -> dict:
    """Frames/s and columns of the MCN learning on Nordland sLSBH codes
    (summer, winter, summer again), codes precomputed; see the module docstring."""
    root = data_root(required=False)
    if root is None or not (root / "nordland" / "summer").is_dir() or not (root / "nordland" / "winter").is_dir():
        where = root / "nordland" if root is not None else "$NEUROSIM_DATA or ../shared/data"
        return {"mcn_real_skipped": f"Nordland frames not found under {where}"}
    seasons = {s: nordland_codes(s) for s in ("summer", "winter")}
    laps = [("summer", seasons["summer"]), ("winter", seasons["winter"]), ("summer_again", seasons["summer"])]
    n = marks[-1]
    X = np.concatenate([c for _, c in laps])
    while X.shape[0] < n + 1:                  # more laps if the marks ask for them
        X = np.concatenate([X, seasons["summer"]])
    X = X[:n + 1]
    bounds = np.cumsum([0] + [c.shape[0] for _, c in laps])
    out = {"mcn_real_frames": n, "mcn_real_laps": "summer, winter, summer again",
           "mcn_real_code_bits_set": int(np.median(X.sum(1)))}
    m = MinicolumnNetwork(X.shape[1], threads=threads)
    rng = np.random.default_rng(0)
    times = np.zeros(n)
    created = np.zeros(n, np.int64)
    for t in range(n):
        t0 = time.perf_counter()
        m.compute(X[t], rng)
        times[t] = time.perf_counter() - t0
        created[t] = m.n_new
        if t + 1 in marks:
            out[f"mcn_real_fps_at_{t + 1}"] = 1.0 / float(np.median(times[max(1, t + 1 - window):t + 1]))
            out[f"mcn_real_columns_at_{t + 1}"] = int(m.n_cols)
    if threads != 1:   # the same run on more threads: only its rates
        return {k.replace("mcn_real_", f"mcn_real_{threads}threads_"): v for k, v in out.items() if "_fps_at_" in k}
    for k, (name, _) in enumerate(laps):
        a, b = min(bounds[k], n), min(bounds[k + 1], n)
        if b > a:
            out[f"mcn_real_created_{name}"] = int(created[a:b].sum())
            out[f"mcn_real_frames_creating_share_{name}"] = float((created[a:b] > 0).mean())
    lay = bench_overlap_layouts(m, X[n], inverted=False)
    for k in ("grouped", "grouped_2threads", "bitset"):
        out[f"mcn_real_overlap_ms_{k}_at_{n}"] = lay[k]
    out[f"mcn_real_candidates_at_{n}"] = lay["candidates"]
    return out


def _median_ms(fn, repeats, rounds=3):
    """Median over ``rounds`` of the per-call median of ``repeats`` calls (ms):
    the machine is shared, single timings are noisy."""
    meds = []
    for _ in range(rounds):
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            fn()
            times.append(time.perf_counter() - t0)
        meds.append(float(np.median(times)))
    return 1e3 * float(np.median(meds))


def _spread_network(method, rng):
    """A 100×100×18 network whose activity stays spread over 12 packets: energy
    injected into 12 blobs of 5×5×3 cells at random places before every step."""
    g = GridCellNetwork(dense_method=method)
    g.reset((50.0, 50.0, 0.0))
    centres = rng.integers(0, 100, (12, 3)) % np.array(g.shape)
    off = np.stack(np.meshgrid(np.arange(-2, 3), np.arange(-2, 3), np.arange(-1, 2), indexing="ij"), -1)
    cells = ((centres[:, None, :] + off.reshape(1, -1, 3)) % np.array(g.shape)).reshape(-1, 3)
    return g, np.ravel_multi_index(cells.T, g.shape)


def _timed_steps(g, places, motion, n):
    """Per-step times (s) of n steps, the injection before each step untimed."""
    times, paths = [], []
    for _ in range(n):
        for c in places:
            g.inject_energy(0.01, c)
        t0 = time.perf_counter()
        g.step(motion)
        times.append(time.perf_counter() - t0)
        paths.append(g.last_path)
    return times, paths


def bench_gcn(repeats=300) -> dict:
    motion = (0.07, 0.0, 0.01)                  # 0.7 m/s and 0.1 rad/s at 10 Hz
    g = GridCellNetwork()
    g.reset((50.0, 50.0, 0.0))
    for _ in range(300):
        g.step(motion)
    out = {"gcn_ms_per_step": _median_ms(lambda: g.step(motion), repeats),
           "gcn_active_cells_one_packet": g.n_act, "gcn_one_packet_path": g.last_path}
    # several packets (the dense fallback): both dense methods in the same run,
    # interleaved in rounds so that load changes of the machine hit both alike
    nets = {m: _spread_network(m, np.random.default_rng(1)) for m in ("separable", "fft")}
    for gd, places in nets.values():
        _timed_steps(gd, places, motion, 10)
    meds = {m: [] for m in nets}
    paths = []
    for _ in range(3):
        for m, (gd, places) in nets.items():
            t, p = _timed_steps(gd, places, motion, max(20, repeats // 10))
            meds[m].append(float(np.median(t)))
            paths += p if m == "separable" else []
    out["gcn_dense_ms_per_step"] = 1e3 * float(np.median(meds["separable"]))
    out["gcn_dense_fft_ms_per_step"] = 1e3 * float(np.median(meds["fft"]))
    out["gcn_dense_active_cells"] = nets["separable"][0].n_act
    out["gcn_dense_path_share"] = paths.count("dense") / len(paths)
    out["gcn_dense_methods_max_abs_diff"] = float(np.abs(nets["separable"][0].act - nets["fft"][0].act).max())
    # the convolution alone on the whole torus (every row and column occupied)
    gs = GridCellNetwork()
    b3 = np.random.default_rng(2).random(gs.shape).astype(np.float32)
    f = gs.k.separable("inh")
    allx, ally = gs._all_x, gs._all_y
    out["gcn_full_torus_conv_separable_ms"] = _median_ms(
        lambda: separable_convolve(b3, allx, gs.shape[0], ally, gs.shape[1], f.fwd_x, f.back_x, f.fwd_y,
                                   f.back_y, f.circ_t, gs._sep_work, gs._dense_out), 20)
    fft, spec = _fft(), gs.k.fft_inh
    out["gcn_full_torus_conv_fft_ms"] = _median_ms(
        lambda: fft.irfftn(fft.rfftn(b3, workers=1) * spec, s=gs.shape, workers=1, overwrite_x=True), 20)
    return out


def run(quick: bool = False) -> dict:
    marks = [100, 700, 1000, 2000] if quick else [100, 700, 1000, 2000, 5000]
    out = bench_gcn(100 if quick else 300)
    out.update(bench_mcn(marks))
    real_marks = [1000, 2000] if quick else [1000, 2000, 3000, 4000, 5000]
    out.update(bench_mcn_real(real_marks))
    # the `threads: 2` option of neocortex.minicolumns (prange over the column groups), same runs
    if "mcn_real_skipped" not in out:
        out.update(bench_mcn_real(real_marks, threads=2))
    fps2 = _run_marks(MinicolumnNetwork(8192, threads=2), marks, 30)
    out.update({f"mcn_2threads_fps_at_{k}": v for k, v in fps2.items()})
    return out


if __name__ == "__main__":
    import json
    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
