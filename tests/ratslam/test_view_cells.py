"""Local view cells: the numba matcher against the numpy reference, recognition
of a template at a shifted column, novelty, the mean prefilter."""
import numpy as np
import pytest

from groups.ratslam.view_cells import NOT_COMPARED, ExternalViewCells, ViewCells, match_kernel, match_reference
from neurosim.testing import drive


def _run_kernel(T, view, shift, panoramic=False, prefilter=False, thr=0.0):
    d = np.full(len(T), NOT_COMPARED, np.float32)
    means = T.reshape(len(T), -1).mean(1).astype(np.float32)
    b, db, s = match_kernel(T, means, len(T), view, float(view.mean()), shift, 1, panoramic, prefilter, thr, d)
    return d, b, db, s


@pytest.mark.parametrize("panoramic", [False, True])
def test_kernel_matches_reference(panoramic):
    rng = np.random.default_rng(0)
    T = rng.random((40, 10, 60), dtype=np.float32)
    view = rng.random((10, 60), dtype=np.float32)
    d, b, db, s = _run_kernel(T, view, 5, panoramic)
    dr, br, dbr, sr = match_reference(T, view, 5, 1, panoramic)
    np.testing.assert_allclose(d, dr, rtol=1e-5)
    assert (b, s) == (br, sr)
    assert db == pytest.approx(dbr, rel=1e-5)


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
