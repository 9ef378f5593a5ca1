"""Local view cells: the numba matcher against the numpy reference, recognition
of a template at a shifted column, novelty, the mean prefilter."""
import re

import numpy as np
import pytest

from groups.ratslam.view_cells import (NOT_COMPARED, ExternalViewCells, ViewCells, exact_kernel, match_kernel,
                                       match_reference, shifted_views)
from neurosim.testing import drive


def _run_kernel(T, view, shift, panoramic=False, prefilter=False, thr=0.0, step=1):
    n, ny, nx = T.shape
    d = np.full(n, NOT_COMPARED, np.float32)
    means = T.reshape(n, -1).mean(1).astype(np.float32)
    n_off = (2 * shift) // step + 1
    count = ny * nx if panoramic else ny * (nx - 2 * shift)
    V = np.zeros((n_off if panoramic else 1, count), np.float32)
    shifted_views(view, shift, step, panoramic, V)
    Tc = np.ascontiguousarray(T.transpose(0, 2, 1)).reshape(n, -1)       # column-major rows
    b, db, q = match_kernel(Tc, means, n, V, n_off, 0 if panoramic else ny * step, count, float(view.mean()),
                            prefilter, thr, np.zeros(n + 4, np.int64), d)
    return d, b, db, (q * step - shift if b >= 0 else 0)


@pytest.mark.parametrize("panoramic", [False, True])
@pytest.mark.parametrize("n,step", [(40, 1), (43, 1), (7, 2), (2, 3)])      # the 4-template blocks and the rest
def test_kernel_matches_reference(panoramic, n, step):
    rng = np.random.default_rng(n)
    T = rng.random((n, 10, 60), dtype=np.float32)
    view = rng.random((10, 60), dtype=np.float32)
    T[n // 2] = np.roll(view, 2, axis=1) + rng.normal(0, 0.01, view.shape).astype(np.float32)   # a clear best
    d, b, db, s = _run_kernel(T, view, 5, panoramic, step=step)
    dr, br, dbr, sr = match_reference(T, view, 5, step, panoramic)
    np.testing.assert_allclose(d, dr, rtol=1e-5)
    assert (b, s) == (br, sr)
    assert db == pytest.approx(dbr, rel=1e-5)


def test_kernel_prefilter_keeps_template_order():
    """With the prefilter, the compared templates are packed in order; rejected ones
    report NOT_COMPARED and the others their exact d(k)."""
    rng = np.random.default_rng(5)
    T = rng.random((23, 10, 60), dtype=np.float32) * 0.6
    T[::3] += 0.35                                    # every third far in mean
    view = T[10].copy()
    d, b, db, s = _run_kernel(T, view, 5, prefilter=True, thr=0.1)
    dr = match_reference(T, view, 5)[0]
    far = np.arange(23) % 3 == 0
    assert (d[far] == NOT_COMPARED).all()
    np.testing.assert_allclose(d[~far], dr[~far], rtol=1e-5)
    assert (b, s, db) == (10, 0, 0.0)


@pytest.mark.slow
def test_kernel_vectorises():
    """The inner sum over a template's pixels compiles to packed (SIMD) float32
    arithmetic without fastmath, through the order-fixed sums of neurosim.kernels (a
    fresh, uncached compile of the kernel: cached code cannot be inspected)."""
    from numba import njit
    fresh = njit(nogil=True)(exact_kernel.py_func)   # as the kernel is compiled: no fastmath
    T = np.zeros((4, 24), np.float32)
    V = np.zeros((1, 16), np.float32)
    fresh(T, np.arange(8, dtype=np.int64) % 4, 4, V, 3, 4, 16, np.zeros(4, np.float32))
    asm = fresh.inspect_asm(fresh.signatures[0])
    assert re.search(r"\b(v?subps|vfmadd\w*ps|v?mulps)\b", asm), "no packed single-precision arithmetic"


@pytest.mark.parametrize("panoramic", [False, True])
def test_template_recognised_at_shifted_column(panoramic):
    rng = np.random.default_rng(1)
    views = [rng.random((10, 60), dtype=np.float32) for _ in range(5)]
    h = drive(ViewCells, {"panoramic": panoramic}, {"view": [views[0].copy()]}, size=20)
    for v in views:                                  # five distinct views: five templates
        h.feed("view", v)
        h.step()
        assert h.out["new"][0]
    assert h.out["count"][0] == 5
    # view 2 seen again with its content moved 3 columns to the right
    shifted = np.roll(views[2], 3, axis=1) if panoramic else np.concatenate(
        [rng.random((10, 3), dtype=np.float32), views[2][:, :-3]], axis=1)
    h.feed("view", shifted)
    h.step()
    assert not h.out["new"][0]
    assert h.out["id"][0] == 2
    assert h.out["shift"][0] == -3          # the template holds the content 3 columns left of the view
    assert h.out["difference"][0] < 1e-6
    assert h.out["out"][2] == 1 and h.out["out"].sum() == 1
    if panoramic:
        assert h.out["rel_rad"][0] == pytest.approx(2 * np.pi * -3 / 60)


def test_threshold_decides_novelty():
    rng = np.random.default_rng(2)
    v = rng.random((10, 60), dtype=np.float32)
    h = drive(ViewCells, {"threshold": 0.085, "mean_prefilter": False}, {"view": [v.copy()]}, size=10)
    h.step()
    # a uniform offset of 0.08 is within the threshold, 0.09 is not
    h.feed("view", np.clip(v + 0.08, 0, 2).astype(np.float32))
    h.step()
    assert not h.out["new"][0] and h.out["id"][0] == 0
    h.feed("view", (v + 0.09).astype(np.float32))
    h.step()
    assert h.out["new"][0] and h.out["id"][0] == 1


def test_mean_prefilter_skips_far_means():
    rng = np.random.default_rng(3)
    T = rng.random((6, 10, 60), dtype=np.float32) * 0.5
    T[3] += 0.4                                      # mean far from the view's
    view = T[0].copy()
    d, b, _, _ = _run_kernel(T, view, 5, prefilter=True, thr=0.09)
    assert d[3] == NOT_COMPARED and b == 0 and d[0] == 0
    d2, _, _, _ = _run_kernel(T, view, 5, prefilter=False)
    assert d2[3] < NOT_COMPARED


def test_capacity_full_keeps_matching():
    rng = np.random.default_rng(4)
    h = drive(ViewCells, {}, {"view": [rng.random((4, 20), dtype=np.float32)]}, size=2)
    for _ in range(4):
        h.feed("view", rng.random((4, 20), dtype=np.float32))
        h.step()
    assert h.out["count"][0] == 2 and 0 <= h.out["id"][0] < 2 and not h.out["new"][0]


def test_external_view_cells_follow_proposals():
    loops = np.full((2, 3), -1.0, np.float32)
    h = drive(ExternalViewCells, {"threshold": 0.5, "gap": 2}, {"loops": [loops]}, size=100)
    for _ in range(6):
        h.step()
    assert h.out["count"][0] == 6 and h.out["new"][0]
    loops[0] = (0.0, 0.9, 1)                         # step 6 is step 1 again
    h.step()
    assert not h.out["new"][0] and h.out["id"][0] == 1
    loops[0] = (0.0, 0.3, 2)                         # too weak: a new view
    h.step()
    assert h.out["new"][0] and h.out["id"][0] == 6
