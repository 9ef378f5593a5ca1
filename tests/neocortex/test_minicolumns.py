"""Minicolumn network (groups/neocortex): spatial pooler against numpy, column
creation, bursting, PLC and PSIC learning, energy with cooldown, memory; the
grouped layout (pruned overlap) against the bitset layout on seeded sequences."""
import numpy as np
import pytest

from numba import njit

from groups.neocortex.mcn import (PEXT_LUT, MinicolumnNetwork, _pext64, descriptors_to_csr, min_count,
                                  overlap_kernel, overlap_reference, overlap_score, pack_bits)
from groups.neocortex.minicolumns import Minicolumns
from neurosim.testing import drive

N_IN = 1000


def _code(rng, n=N_IN, k=250):
    x = np.zeros(n, bool)
    x[rng.choice(n, k, replace=False)] = True
    return x


def _columns_as_sets(m):
    sets = []
    ff_bits = m.column_bits()
    for j in range(m.n_cols):
        bits = np.unpackbits(ff_bits[j].view(np.uint8), bitorder="little")[:m.n_input]
        sets.append(np.flatnonzero(bits))
    return sets


def test_overlap_kernel_matches_numpy_reference():
    rng = np.random.default_rng(0)
    m = MinicolumnNetwork(N_IN, k_max=100, k_min=20, n_conn=100, n_cells=4)
    for _ in range(5):
        m.compute(_code(rng), rng)
    sets = _columns_as_sets(m)
    assert all(s.size == 100 for s in sets) and m.n_cols == 100
    x = _code(rng)
    x[sets[3][:80]] = True                      # column 3 well above θ
    words = np.zeros(m.n_words, np.uint64)
    pack_bits(x, words)
    cand = np.zeros(m.n_cols, np.int64)
    score = np.zeros(m.n_cols)
    n = overlap_kernel(m.column_bits(), m.ff_count, m.n_cols, words, 0.55, cand, score)
    o, active = overlap_reference(sets, x, 0.55)
    assert set(cand[:n]) == set(np.flatnonzero(active)) and 3 in cand[:n]
    np.testing.assert_allclose(score[:n], o[cand[:n]])
    n2 = m._overlap(words)                      # the grouped (pruned) kernel the network uses
    assert np.array_equal(m._cand[:n2], cand[:n]) and np.array_equal(m._score[:n2], score[:n])


@njit
def _pext_all(v, u, lut, out):
    for i in range(v.shape[0]):
        out[i] = _pext64(v[i], u[i], lut)


def test_software_pext_matches_the_bit_by_bit_definition():
    """The bits of v at the set positions of u, packed low, on masks from empty
    to full (every byte pattern of u and v occurs) against a bit loop."""
    rng = np.random.default_rng(5)
    n = 400
    dens = np.linspace(0.0, 1.0, n)[:, None]
    u = np.packbits(rng.random((n, 64)) < dens, axis=1, bitorder="little").view(np.uint64).ravel()
    v = rng.integers(0, 2 ** 63, n, dtype=np.int64).view(np.uint64) ^ np.uint64(1 << 63)
    out = np.zeros(n, np.uint64)
    _pext_all(v, u, PEXT_LUT, out)
    for a, b, r in zip(v.tolist(), u.tolist(), out.tolist()):
        want, k = 0, 0
        for i in range(64):
            if b >> i & 1:
                want |= (a >> i & 1) << k
                k += 1
        assert r == want, (hex(a), hex(b))
    assert u[0] == 0 and out[0] == 0 and u[-1] == np.uint64(2 ** 64 - 1) and out[-1] == v[-1]


def test_min_count_is_the_exact_integer_threshold():
    for theta in (0.0, 0.1, 0.3, 0.55, 0.7, 1 / 3, 0.999, 1.0):
        for count in range(1, 900, 7):
            c = min_count(count, theta)
            assert c / count >= theta and (c == 0 or (c - 1) / count < theta), (theta, count, c)


def _grouped_vs_bitset(n_in, steps, seed, threads=1, **kw):
    """Both layouts (and the grouped one on ``threads``) through one seeded
    sequence mixing revisits with noise (overlaps near θ), new places and
    sparse frames (fewer active bits than connections); returns per-layout
    lists of (winners, active columns, created, predicted) and the networks."""
    nets = {"bitset": MinicolumnNetwork(n_in, layout="bitset", **kw),
            "grouped": MinicolumnNetwork(n_in, threads=threads, **kw)}
    runs = {k: [] for k in nets}
    rngs = {k: np.random.default_rng(seed) for k in nets}
    src = np.random.default_rng(seed + 1)
    places = [_code(src, n_in, n_in // 4) for _ in range(6)]
    for t in range(steps):
        kind = t % 4
        if kind == 3:
            x = _code(src, n_in, n_in // 4)                 # new place
        elif kind == 2:
            x = _code(src, n_in, int(src.integers(5, 60)))   # sparse: fewer bits than n_conn
        else:
            x = places[int(src.integers(6))].copy()
            flip = src.choice(n_in, int(src.integers(0, n_in // 3)), replace=False)
            x[flip] = ~x[flip]                              # noisy revisit
        for k, m in nets.items():
            w = m.compute(x, rngs[k]).copy()
            runs[k].append((w, m.cols[:m.n_active_cols].copy(), m.n_new, m.n_pred))
    return runs, nets


@pytest.mark.parametrize("threads", [1, 2])
def test_grouped_layout_is_identical_to_bitset_layout(threads):
    runs, nets = _grouped_vs_bitset(1024, 240, 11, threads=threads, k_max=20, k_min=8, n_conn=90, n_cells=4)
    a, b = runs["bitset"], runs["grouped"]
    assert nets["grouped"].n_groups > 20 and nets["grouped"].n_cols == nets["bitset"].n_cols
    assert sum(r[2] == 0 for r in a) > 30 and sum(r[3] > 0 for r in a) > 30   # reuse and predictions happen
    for t, (ra, rb) in enumerate(zip(a, b)):
        assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1]) and ra[2:] == rb[2:], t
    assert np.array_equal(nets["grouped"].column_bits(), nets["bitset"].column_bits())
    n_cells = nets["bitset"].n_cells_total
    S = {k: overlap_score(descriptors_to_csr([r[0] for r in v], n_cells)) for k, v in runs.items()}
    assert np.array_equal(S["bitset"], S["grouped"]) and (S["bitset"][~np.eye(240, dtype=bool)] > 0).any()


def test_grouped_layout_identical_on_the_paper_parameters():
    """k_max 100, k_min 50, 800 connections, 32 cells, θ 0.55: masks of several
    512-bit lines per column (unions of ~2,000 bits)."""
    runs, nets = _grouped_vs_bitset(4096, 40, 12, k_max=100, k_min=50, n_conn=800, n_cells=32, theta=0.55)
    assert nets["grouped"].g_lines[:nets["grouped"].n_groups].max() >= 3
    for ra, rb in zip(runs["bitset"], runs["grouped"]):
        assert np.array_equal(ra[0], rb[0]) and np.array_equal(ra[1], rb[1]) and ra[2:] == rb[2:]


def test_grouped_overlap_exact_at_the_threshold():
    """A column with exactly t − 1, t and t + 1 of its connections active (t the
    least count with o ≥ θ) next to 40 random columns: a candidate iff ≥ t."""
    rng = np.random.default_rng(13)
    m = MinicolumnNetwork(2048, k_max=50, k_min=41, n_conn=200, n_cells=2)
    m.compute(_code(rng, 2048, 512), rng)
    sets = _columns_as_sets(m)
    t = min_count(200, 0.55)
    words = np.zeros(m.n_words, np.uint64)
    for extra, expect in ((-1, False), (0, True), (1, True)):
        x = _code(rng, 2048, 300)
        x[sets[17]] = False
        x[sets[17][:t + extra]] = True
        pack_bits(x, words)
        n = m._overlap(words)
        assert (17 in m._cand[:n]) == expect, extra
        ref = np.zeros(m.n_cols, np.int64)
        nr = overlap_kernel(m.column_bits(), m.ff_count, m.n_cols, words, m.theta, ref, np.zeros(m.n_cols))
        assert np.array_equal(m._cand[:n], ref[:nr])


def test_grouped_state_round_trip_continues_identically():
    rng = np.random.default_rng(14)
    m = MinicolumnNetwork(1024, k_max=12, k_min=6, n_conn=80, n_cells=4)
    codes = [_code(rng, 1024, 256) for _ in range(30)]
    for x in codes[:15]:
        m.compute(x, rng)
    m2 = MinicolumnNetwork(1024, k_max=12, k_min=6, n_conn=80, n_cells=4, initial_columns=8)
    m2.set_state(m.get_state())
    r1, r2 = np.random.default_rng(3), np.random.default_rng(3)
    for x in codes[15:] + codes[:10]:
        assert np.array_equal(m.compute(x, r1), m2.compute(x, r2))
    assert m2.n_groups == m.n_groups and np.array_equal(m.column_bits(), m2.column_bits())
    with pytest.raises(ValueError, match="other layout"):
        MinicolumnNetwork(1024, k_max=12, k_min=6, n_conn=80, n_cells=4, layout="bitset").set_state(m.get_state())


def test_new_columns_when_too_few_are_active():
    rng = np.random.default_rng(1)
    m = MinicolumnNetwork(N_IN, k_max=10, k_min=6, n_conn=40, n_cells=4, theta=0.55)
    a = _code(rng)
    m.compute(a, rng)
    assert (m.n_new, m.n_cols, m.n_active_cols, m.n_burst) == (6, 6, 6, 6)
    for s in _columns_as_sets(m):               # one-shot: a subset of the active bits
        assert s.size == 40 and a[s].all()
    m.compute(a, rng)                           # the same input: all 6 active again, nothing new
    assert (m.n_new, m.n_cols, m.n_active_cols) == (0, 6, 6)
    # keep the bits of two columns only: 2 active (< k_min = 6) → 4 new ones
    sets = _columns_as_sets(m)
    b = np.zeros(N_IN, bool)
    b[np.union1d(sets[0], sets[1])] = True
    m.compute(b, rng)
    active_old = set(m.cols[:m.n_active_cols]) & set(range(6))
    assert {0, 1} <= active_old
    assert m.n_active_cols == 6 and m.n_new == 6 - len(active_old) and m.n_cols == 6 + m.n_new


def test_threshold_and_k_max():
    rng = np.random.default_rng(2)
    m = MinicolumnNetwork(N_IN, k_max=3, k_min=1, n_conn=20, n_cells=2, theta=0.55)
    codes = [_code(rng) for _ in range(8)]
    for c in codes:
        m.compute(c, rng)
    sets = _columns_as_sets(m)
    x = np.zeros(N_IN, bool)
    for j, frac in enumerate([1.0, 0.9, 0.8, 0.7, 0.5]):    # overlaps of columns 0..4 (set 4 below θ)
        x[sets[j][:int(frac * 20)]] = True
    m.compute(x, rng, learn=False)
    o, _ = overlap_reference(sets, x, 0.55)
    expect = np.argsort(-o, kind="stable")[:3]
    assert list(m.cols[:m.n_active_cols]) == list(expect) and o[expect].min() >= 0.55


def test_bursting_picks_the_cell_with_fewest_forward_predictions():
    rng = np.random.default_rng(3)
    m = MinicolumnNetwork(N_IN, k_max=1, k_min=1, n_conn=30, n_cells=4)
    a = _code(rng)
    m.compute(a, rng)
    assert m.n_burst == 1 and m.winners[0] == 0           # all cells equal: the lowest index
    m.out_deg[:4] = [3, 1, 0, 2]
    m.n_prev_act = 0                                       # nothing predicted
    m.compute(a, rng, learn=False)
    assert m.n_burst == 1 and m.n_active_cells == 4 and list(m.winners[:m.n_win]) == [2]
    m.out_deg[:4] = [1, 0, 0, 5]
    m.n_prev_act = 0
    m.compute(a, rng, learn=False)
    assert list(m.winners[:m.n_win]) == [1]               # tie → lowest index


def test_plc_learning_predicts_a_repeated_sequence():
    rng = np.random.default_rng(4)
    m = MinicolumnNetwork(N_IN, k_max=20, k_min=10, n_conn=60, n_cells=8)
    seq = [_code(rng) for _ in range(12)]
    first = []
    for x in seq:
        m.compute(x, rng)
        first.append((m.n_burst, m.n_pred))
    assert all(b == 10 for b, _ in first)                 # novel: every column bursts
    assert all(p == 0 for _, p in first)
    w_first = []
    m.n_prev_act = 0
    second = []
    for x in seq:
        w = m.compute(x, rng).copy()
        second.append(m.n_burst)
        w_first.append(w)
    assert second[0] == 10 and all(b == 0 for b in second[1:]), second
    # every winner of the predicted steps is a predicted cell, one per column here
    assert all(len(w) == 10 for w in w_first[1:])
    # PLCs are one-shot: winners(t−1) × winners(t), 10 × 10 per step of the first pass
    assert m.n_plc >= 11 * 100


def test_psic_prediction_learning_and_energy_cooldown():
    rng = np.random.default_rng(5)
    n_gcn = 500
    m = MinicolumnNetwork(N_IN, k_max=10, k_min=5, n_conn=40, n_cells=4, prediction="sensory",
                          n_gcn=n_gcn, energy_scale=1e-3, cooldown=3)
    seq = [_code(rng) for _ in range(6)]
    gcn = [rng.choice(n_gcn, 20, replace=False) for _ in range(6)]
    for x, g in zip(seq, gcn):
        m.compute(x, rng, g)
        assert m.n_burst == 5 and m.n_plc == 0
    assert m.n_ps == 6 * 5 * 20                            # eq. 2: bursting winners × active bits
    # revisit frame 0 at the same GCN code: predicted (eq. 1), no burst, no new PSICs
    n_ps = m.n_ps
    m.compute(seq[0], rng, gcn[0])
    assert m.n_burst == 0 and m.n_pred >= 5 and m.n_ps == n_ps
    # energy (eq. 3): the active (winner) cells inject s per PSIC into their bits
    assert set(np.flatnonzero(m.energy)) == set(gcn[0])
    np.testing.assert_allclose(m.energy[gcn[0]], 5 * 1e-3, rtol=1e-6)
    # revisit frame 1 with a wrong GCN code: bursts, all 4 cells of each column active,
    # the old winners inject into frame 1's bits; new PSICs (age 0 < cooldown) do not
    wrong = np.setdiff1d(np.arange(n_gcn), np.concatenate(gcn))[:20]
    m.compute(seq[1], rng, wrong)
    assert m.n_burst == 5
    assert set(np.flatnonzero(m.energy)) == set(gcn[1])


def test_overlap_score_matches_definition():
    rows = [np.array([1, 2, 3]), np.array([2, 3, 4, 5]), np.array([], int)]
    S = overlap_score(descriptors_to_csr(rows, 8))
    assert S[0, 1] == pytest.approx(2 * 2 / 7) and S[0, 0] == 1.0 and S[2, 2] == 0.0


def _used_bytes(m):
    return sum(v.nbytes for v in m.get_state().values())


def test_connection_memory_is_linear_in_columns():
    rng = np.random.default_rng(6)
    m = MinicolumnNetwork(2048, k_max=20, k_min=10, n_conn=100, n_cells=8)
    sizes = {}
    for t in range(1, 401):
        m.compute(_code(rng, 2048, 512), rng)
        if t in (100, 200, 400):
            sizes[t] = (m.n_cols, _used_bytes(m), m.connection_bytes())
    (c1, u1, _), (c2, u2, _), (c4, u4, a4) = sizes[100], sizes[200], sizes[400]
    assert (c1, c2, c4) == (1000, 2000, 4000)
    per_col = [(u2 - u1) / (c2 - c1), (u4 - u2) / (c4 - c2)]
    assert per_col[1] == pytest.approx(per_col[0], rel=0.05)  # constant bytes per column: linear
    assert a4 <= 2.2 * u4                                     # doubling growth wastes at most 2×


def test_group_runs_both_modes_and_round_trips():
    rng = np.random.default_rng(7)
    x = _code(rng, 512, 128)
    h = drive(Minicolumns, {"k_max": 8, "k_min": 4, "connections": 50, "cells": 4}, {"in": [x]})
    h.step(2)                                             # step 2 bursts too: no PLC learnt at step 1
    assert h.out["n_winners"][0] == 4 and (h.out["winners"][4:] == -1).all()
    assert list(h.out["stats"][:4]) == [4, 4, 0, 4]
    h.step(1)
    assert list(h.out["stats"][:4]) == [4, 0, 0, 4]       # predicted by the PLCs learnt at step 2
    g = np.zeros(300, bool)
    g[:10] = True
    hs = drive(Minicolumns, {"k_max": 8, "k_min": 4, "connections": 50, "cells": 4, "prediction": "sensory"},
               {"in": [x], "gcn": [g]})
    hs.step(1)
    assert hs.out["stats"][1] == 4 and hs.out["energy"].sum() == 0
    st = hs.group.get_state()
    hs.step(1)
    assert hs.out["stats"][1] == 0                        # predicted through the PSICs of step 0
    hs2 = drive(Minicolumns, {"k_max": 8, "k_min": 4, "connections": 50, "cells": 4, "prediction": "sensory"},
                {"in": [x], "gcn": [g]})
    hs2.group.set_state(st)
    hs2.step(1)
    assert np.array_equal(hs2.out["winners"], hs.out["winners"])
