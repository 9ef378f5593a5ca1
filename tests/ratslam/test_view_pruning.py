"""Exact pruning of the local view cells (``prune``): the uint8 SIMD sums, the
quantised lower bound, and the pruned matcher against the brute force — the same
best template, difference and shift, and the same template creation, on random
views, on near-duplicate libraries with ties, on values outside [0, 1], and on
real Nordland templates."""
import zlib

import numpy as np
import pytest
from numba import njit

from groups.ratslam.view_cells import (NOT_COMPARED, QUANT, ViewCells, _sad4_plain, _sad4_simd, bound_kernel,
                                       match_kernel, match_pruned, match_reference, quant_stride, quantise_rows,
                                       shifted_views)
from neurosim.testing import drive


@njit
def _simd(v, vo, t, to, n):
    return _sad4_simd(v, vo, t, 1, 3, 5, 6, to, n)


@njit
def _plain(v, vo, t, to, n):
    return _sad4_plain(v, vo, t, 1, 3, 5, 6, to, n)


@pytest.mark.parametrize("n", [1, 15, 16, 17, 31, 250, 500, 600])
def test_sad4_is_the_sum_of_absolute_differences(n):
    rng = np.random.default_rng(n)
    qs = quant_stride(600)
    T = rng.integers(0, 256, (8, qs), dtype=np.uint8)
    v = rng.integers(0, 256, 2 * qs, dtype=np.uint8)
    for to in (0, 3, 600 - n):
        for vo in (0, 5):
            ref = tuple(int(np.abs(v[vo:vo + n].astype(int) - T[k, to:to + n].astype(int)).sum()) for k in (1, 3, 5, 6))
            assert _simd(v, vo, T, to, n) == ref        # the masked tail reads past n, counts nothing there
            assert _plain(v, vo, T, to, n) == ref


def _setup(T, view, shift, panoramic, step=1):
    n, ny, nx = T.shape
    n_off = (2 * shift) // step + 1
    count = ny * nx if panoramic else ny * (nx - 2 * shift)
    V = np.zeros((n_off if panoramic else 1, count), np.float32)
    shifted_views(view, shift, step, panoramic, V)
    Tc = np.ascontiguousarray(T.transpose(0, 2, 1)).reshape(n, -1)
    qs = quant_stride(ny * nx)
    Tq = np.zeros((n, qs), np.uint8)
    terr = np.zeros(n)
    quantise_rows(Tc, Tq, terr)
    Vq = np.zeros((V.shape[0], qs), np.uint8)
    verr = np.zeros(V.shape[0])
    quantise_rows(V, Vq, verr)
    means = Tc.mean(1).astype(np.float32)
    return dict(Tc=Tc, Tq=Tq, terr=terr, V=V, Vq=Vq, verr=verr, means=means, n_off=n_off, count=count,
                t_step=0 if panoramic else ny * step, v_stride=qs if panoramic else 0)


def _both(T, view, shift=5, panoramic=False, step=1, prefilter=False, thr=0.09):
    s = _setup(T, view, shift, panoramic, step)
    n = T.shape[0]
    d_bf = np.full(n, NOT_COMPARED, np.float32)
    bf = match_kernel(s["Tc"], s["means"], n, s["V"], s["n_off"], s["t_step"], s["count"], float(view.mean()),
                      prefilter, thr, np.zeros(n + 4, np.int64), d_bf)
    d_pr = np.full(n, NOT_COMPARED, np.float32)
    *pr, kept = match_pruned(s["Tc"], s["Tq"], s["terr"], s["means"], n, s["V"], s["Vq"].reshape(-1), s["v_stride"],
                             float(s["verr"].max()), s["n_off"], s["t_step"], s["count"], float(view.mean()),
                             prefilter, thr, np.zeros(n + 4, np.int64), np.zeros(n + 4, np.int64), d_pr)
    return tuple(bf), d_bf, tuple(pr), d_pr, kept


@pytest.mark.parametrize("panoramic", [False, True])
def test_bound_is_a_lower_bound_and_upper_bound(panoramic):
    """LB(k) ≤ D(k) ≤ UB(k) for the exact (float64) summed difference D(k) of every
    template, and the bound is tight (within the rounding error of the quantisation)."""
    rng = np.random.default_rng(11)
    n = 203
    T = rng.random((n, 10, 60), dtype=np.float32)
    T[::7] *= 1.3                                  # some values above 1 (clipped by the quantisation)
    view = rng.random((10, 60), dtype=np.float32)
    T[50] = np.roll(view, 1, axis=1)
    s = _setup(T, view, 5, panoramic)
    cand = np.zeros(n + 4, np.int64)
    cand[:n] = np.arange(n)
    sq = np.zeros(n + 4, np.int64)
    ub = bound_kernel(s["Tq"], s["terr"], cand, n, s["Vq"].reshape(-1), s["v_stride"], float(s["verr"].max()),
                      s["n_off"], s["t_step"], s["count"], sq)
    D = match_reference(T, view, 5, 1, panoramic)[0] * s["count"]
    lb = sq[:n] / QUANT - s["verr"].max() - s["terr"]
    upper = sq[:n] / QUANT + s["verr"].max() + s["terr"]
    assert (lb <= D + 1e-9).all() and (D <= upper + 1e-9).all()
    assert ub == pytest.approx(upper.min())
    assert np.median((D - lb) / s["count"]) < 4 / QUANT    # tight: a few quantisation steps per pixel


@pytest.mark.parametrize("panoramic", [False, True])
@pytest.mark.parametrize("prefilter", [False, True])
@pytest.mark.parametrize("case", ["random", "near", "subquant", "ties", "bright"])
def test_pruned_is_brute_force(panoramic, prefilter, case):
    """The pruned matcher returns exactly (bit for bit) the brute force's (b, d(b), q*),
    compares far fewer templates in float, and the d(k) it does compute are exactly
    the brute force's."""
    rng = np.random.default_rng(zlib.crc32(f"{panoramic}{prefilter}{case}".encode()))
    n = 997
    view = rng.random((10, 60), dtype=np.float32)
    T = rng.random((n, 10, 60), dtype=np.float32)
    if case == "near":                             # many templates close to the view, one closest
        base = np.roll(view, 2, axis=1)
        T = np.clip(base + rng.normal(0, 0.03, (n, 10, 60)), 0, 1).astype(np.float32)
        T[400] = np.clip(base + rng.normal(0, 0.01, (10, 60)), 0, 1)
    elif case == "subquant":                       # differences below one quantisation step (1/255):
        base = np.roll(view, 2, axis=1)            # the uint8 sums cannot order these, the float must
        T = np.clip(base + rng.normal(0, 0.3 / QUANT, (n, 10, 60)), 0, 1).astype(np.float32)
        T[n // 2 + 1:] = rng.random((n - n // 2 - 1, 10, 60), dtype=np.float32)
    elif case == "ties":                           # exact duplicates of the best, at several indices
        T[[100, 37, 900]] = np.roll(view, -1, axis=1) + np.float32(0.01)
        T[[5, 600]] = T[100]
    elif case == "bright":                         # values beyond [0, 1] (clipped by the quantisation)
        T = T * 1.6 - 0.3
        view = view * 1.6 - 0.3
        T[321] = np.roll(view, 3, axis=1) + rng.normal(0, 0.05, (10, 60)).astype(np.float32)
    bf, d_bf, pr, d_pr, kept = _both(T, view, panoramic=panoramic, prefilter=prefilter, thr=0.2)
    assert pr == bf
    comp = d_pr < NOT_COMPARED
    np.testing.assert_array_equal(d_pr[comp], d_bf[comp])
    assert kept == comp.sum() and kept < (n // 2 + 2 if case == "subquant" else n // 4)
    if case == "ties":
        assert bf[0] == 5                          # the lowest of the tied templates


def _real_like_sequence(rng, n_places=60, ny=10, nx=60):
    """Smooth views of places seen twice (the second pass shifted, dimmer and noisy),
    plus novel ones: as patch-normalised real frames, most templates are far, a few near."""
    base = rng.random((n_places, ny // 2, nx // 4))
    places = np.stack([np.kron(b, np.ones((2, 4))) for b in base]).astype(np.float32)
    places = (places + 0.3 * rng.random(places.shape)).astype(np.float32) / 1.3
    seq = list(places)
    for k in rng.permutation(n_places)[: n_places // 2]:
        v = 0.8 * np.roll(places[k], int(rng.integers(-3, 4)), axis=1) + 0.05 + rng.normal(0, 0.03, (ny, nx))
        seq.append(v.astype(np.float32))
    seq += list(rng.random((10, ny, nx), dtype=np.float32))
    return seq


def _run_pair(seq, params, size=None):
    hs = [drive(ViewCells, {**params, "prune": pr}, {"view": [seq[0].copy()]}, size=size or len(seq) + 1)
          for pr in (False, True)]
    keys = ("id", "new", "best", "difference", "shift", "count")
    compared = []
    for v in seq:
        outs = []
        for h in hs:
            h.feed("view", v)
            h.step()
            outs.append(tuple(h.out[k][0].item() for k in keys))
        assert outs[0] == outs[1]
        compared.append(hs[1].group.compared)
    a, b = (h.group for h in hs)
    n = int(a.n_templates)
    np.testing.assert_array_equal(a.templates[:n], b.templates[:n])
    return n, compared


@pytest.mark.parametrize("panoramic", [False, True])
def test_pruned_group_creates_the_same_templates(panoramic):
    seq = _real_like_sequence(np.random.default_rng(3))
    n, compared = _run_pair(seq, {"panoramic": panoramic, "threshold": 0.085})
    assert 60 <= n < len(seq)                      # novel views stored, revisits recognised
    assert np.mean(compared[60:]) < 0.2 * n


def test_threaded_bound_pass_is_the_same():
    """threads = 2 and 3 (runs of candidates bounded in parallel) give the brute force's steps."""
    seq = _real_like_sequence(np.random.default_rng(5))
    for threads in (2, 3):
        hs = [drive(ViewCells, {"prune": pr, "threads": threads}, {"view": [seq[0].copy()]}, size=len(seq) + 1)
              for pr in (False, True)]
        for v in seq:
            outs = []
            for h in hs:
                h.feed("view", v)
                h.step()
                outs.append(tuple(h.out[k][0].item() for k in ("id", "new", "best", "difference", "shift")))
            assert outs[0] == outs[1]
        assert 0 < hs[1].group.compared < int(hs[1].group.n_templates)


def test_pruning_follows_state_changes():
    """Templates written through set_state (a checkpoint) are re-quantised: the pruned
    match stays the brute force's."""
    rng = np.random.default_rng(8)
    seq = [rng.random((10, 60), dtype=np.float32) for _ in range(30)]
    hs = [drive(ViewCells, {"prune": pr}, {"view": [seq[0].copy()]}, size=40) for pr in (False, True)]
    for v in seq[:20]:
        for h in hs:
            h.feed("view", v)
            h.step()
    other = hs[0].group.get_state()
    other["templates"][:20] = rng.random((20, 600), dtype=np.float32)
    for h in hs:
        h.group.set_state(other)
    probe = other["templates"][7].reshape(60, 10).T.copy()
    for v in [probe] + seq[20:]:
        outs = []
        for h in hs:
            h.feed("view", v)
            h.step()
            outs.append((int(h.out["best"][0]), float(h.out["difference"][0]), bool(h.out["new"][0])))
        assert outs[0] == outs[1]
    assert hs[1].group.templates is not None


@pytest.mark.slow
@pytest.mark.data
def test_pruned_is_brute_force_on_nordland(shared_data):
    """Real templates (networks/ratslam.yaml's vision.template on 150 summer, then the
    same 150 winter Nordland frames): the same matches and templates both ways."""
    from pathlib import Path

    from neurosim import EndOfData
    from neurosim.network import build
    from neurosim.spec import load_spec
    root = Path(__file__).resolve().parents[2]
    seq = []
    for season in ("summer", "winter"):
        net = build(load_spec(root / "networks" / "ratslam.yaml", {"range": [300, 450], "season": season}), seed=0)
        while True:
            try:
                net.step()
            except EndOfData:
                break
            seq.append(np.array(net.groups["template"].out["out"], np.float32))
    for thr in (0.05, 0.085, 0.12):
        n, compared = _run_pair(seq, {"threshold": thr})
        assert n >= 20
