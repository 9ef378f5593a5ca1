"""Benchmarks of the minicolumn network and the grid-cell network
(``python tools/bench.py mcn --json`` once wired; or ``python tools/bench_mcn.py``).

MCN: frames/s while learning, measured around frame 100, 700, 1,000, 2,000 and
(full run) 5,000 of one long run on the paper's parameters (k_max 100, k_min 50,
800 connections, 32 cells, θ 0.55) with 8,192-bit sLSBH-like inputs (2,048 bits
set). The inputs are random codes — the worst case: every frame is new and
creates k_min = 50 minicolumns and 50 × 50 PLCs — so the frame count is also
the growth of the network. Memory: bytes of the connection arrays and the
process RSS. GCN: ms per step at 100×100×18 with one packet (sparse path,
moving at 10 Hz odometry speeds) and with several packets (dense FFT path)."""
from __future__ import annotations

import resource
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from groups.entorhinal.attractor import GridCellNetwork  # noqa: E402
from groups.neocortex.mcn import MinicolumnNetwork  # noqa: E402


def _codes(rng, n, bits=8192, active=2048):
    X = np.zeros((n, bits), bool)
    for i in range(n):
        X[i, rng.choice(bits, active, replace=False)] = True
    return X


def bench_mcn(marks, window=20) -> dict:
    rng = np.random.default_rng(0)
    m = MinicolumnNetwork(8192)
    m.compute(_codes(rng, 1)[0], rng)           # compile
    out = {}
    t_frame = 1
    for mark in marks:
        while t_frame < mark - window:
            m.compute(_codes(rng, 1)[0], rng)   # a fresh random code: every frame is new
            t_frame += 1
        times = []
        for _ in range(window):
            x = _codes(rng, 1)[0]
            t0 = time.perf_counter()
            m.compute(x, rng)
            times.append(time.perf_counter() - t0)
            t_frame += 1
        out[f"mcn_fps_at_{mark}"] = 1.0 / float(np.median(times))
        out[f"mcn_columns_at_{mark}"] = m.n_cols
        out[f"mcn_connection_mb_at_{mark}"] = m.connection_bytes() / 2 ** 20
    out["mcn_connections"] = int(m.n_plc)
    out["mcn_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return out


def bench_gcn(repeats=300) -> dict:
    g = GridCellNetwork()
    g.reset((50.0, 50.0, 0.0))
    motion = (0.07, 0.0, 0.01)                  # 0.7 m/s and 0.1 rad/s at 10 Hz
    for _ in range(300):
        g.step(motion)
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        g.step(motion)
        times.append(time.perf_counter() - t0)
    one = float(np.median(times)) * 1e3
    n_one = g.n_act
    # several packets: energy injected into 12 blobs of 5×5×3 cells at random
    # places every step keeps the activity spread (the dense FFT path)
    rng = np.random.default_rng(1)
    gd = GridCellNetwork()
    gd.reset((50.0, 50.0, 0.0))
    centres = rng.integers(0, 100, (12, 3)) % np.array(gd.shape)
    off = np.stack(np.meshgrid(np.arange(-2, 3), np.arange(-2, 3), np.arange(-1, 2), indexing="ij"), -1)
    cells = ((centres[:, None, :] + off.reshape(1, -1, 3)) % np.array(gd.shape)).reshape(-1, 3)
    places = np.ravel_multi_index(cells.T, gd.shape)
    for _ in range(10):
        for c in places:
            gd.inject_energy(0.01, c)
        gd.step(motion)
    times = []
    paths = []
    for _ in range(max(20, repeats // 10)):
        for c in places:
            gd.inject_energy(0.01, c)
        t0 = time.perf_counter()
        gd.step(motion)
        times.append(time.perf_counter() - t0)
        paths.append(gd.last_path)
    return {"gcn_ms_per_step": one, "gcn_active_cells_one_packet": n_one,
            "gcn_dense_ms_per_step": float(np.median(times)) * 1e3,
            "gcn_dense_active_cells": gd.n_act, "gcn_dense_path_share": paths.count("dense") / len(paths)}


def run(quick: bool = False) -> dict:
    marks = [100, 700, 1000, 2000] if quick else [100, 700, 1000, 2000, 5000]
    out = bench_gcn(100 if quick else 300)
    out.update(bench_mcn(marks))
    return out


if __name__ == "__main__":
    import json
    print(json.dumps(run(quick="--quick" in sys.argv), indent=1))
