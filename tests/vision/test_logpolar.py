"""Log-polar views and rhotheta: the kernel against explicit bilinear sampling,
rotation = shift along θ, wrap-around, normalisations, the groups' shapes."""
import math

import numpy as np
import pytest

from .frontend_a_harness import build, run
from groups.vision import logpolar as LP
from neurosim import BuildError, SpecError


def views(img, points, **params):
    g = build(LP.LogPolarViews, params, image=img, points=np.asarray(points, np.float32))
    return run(g)["out"]


GEOMS = [(6.25, 40.0, 32, 32), (2.0, 20.0, 16, 16), (10.0, 64.0, 18, 3), (1.0, 5.0, 8, 4), (3.0, 30.0, 8, 8)]


@pytest.mark.slow
@pytest.mark.parametrize("geom", GEOMS)
@pytest.mark.parametrize("wrap", [False, True])
def test_kernel_matches_explicit_sampling(geom, wrap):
    rs, rb, nx, ny = geom
    rng = np.random.default_rng(0)
    img = rng.random((150, 400), dtype=np.float32)
    pts = np.array([[200, 75], [3, 70], [398, 10], [120.4, 148.6], [-1, -1]], np.float32)
    if nx * ny > 256:                # the explicit reference is slow: fewer points there
        pts = pts[[1, 2, 4]]
    norms = LP.NORMALISATIONS if nx * ny <= 64 else ("minmax", "none")
    for norm in norms:
        out = views(img, pts, r_small=rs, radius=rb, size=[nx, ny], wrap=wrap, normalise=norm)
        ref = LP.log_polar_reference(img, pts, rs, rb, nx, ny, 1.0, wrap, norm)
        np.testing.assert_allclose(out, ref, atol=5e-6 if norm == "minmax" else 1e-6)
    assert not out[-1].any()                                 # no point → zero view


def test_taps_are_normalised_cell_means():
    ring_ptr, dy, dx, w = LP.log_polar_taps(6.25, 40.0, 32, 32)
    assert dy.shape == (ring_ptr[-1], 32)
    for i in range(32):
        np.testing.assert_allclose(w[ring_ptr[i]:ring_ptr[i + 1]].sum(axis=0), 1.0, atol=1e-5)
    r = np.hypot(dy, dx)[w > 0]
    assert r.max() <= 41.5 and r.min() >= 5.0
    img = np.full((100, 100), 0.3, np.float32)
    v = views(img, [50, 50], normalise="none")
    np.testing.assert_allclose(v, 0.3, atol=1e-6)
    assert not views(img, [50, 50]).any()                    # minmax of a constant view: zeros


@pytest.mark.slow
@pytest.mark.parametrize("size", [[32, 32], [16, 16], [8, 12]])
@pytest.mark.parametrize("turns", [1, 2, 3])
def test_quarter_turn_of_the_patch_rolls_the_view(size, turns):
    """np.rot90 turns the patch counter-clockwise on the screen: every sample
    lands exactly on the sample X/4 sectors further, so the view rolls along θ."""
    nx, ny = size
    rng = np.random.default_rng(turns)
    s = 2 * 42 + 1
    patch = rng.random((s, s), dtype=np.float32)
    c = s // 2
    kw = dict(radius=40.0, r_small=4.0, size=size, wrap=False)
    a = views(patch, [c, c], **kw)
    b = views(np.ascontiguousarray(np.rot90(patch, turns)), [c, c], **kw)
    np.testing.assert_allclose(b, np.roll(a, turns * nx // 4, axis=1), atol=2e-6)
    assert not np.allclose(a, b)


@pytest.mark.parametrize("k", [1, 5, 11])
def test_any_rotation_by_whole_sectors_shifts_along_theta(k):
    """A smooth pattern f(r, θ) drawn around the centre, and the same pattern
    rotated by 2πk/X: the views differ by a roll of k columns (up to the pixel
    grid's interpolation)."""
    nx, ny = 32, 16
    s = 121
    c = s // 2
    yy, xx = np.mgrid[0:s, 0:s].astype(np.float64)
    r = np.hypot(xx - c, yy - c)
    th = np.arctan2(-(yy - c), xx - c)                       # counter-clockwise on the screen

    def pattern(rot):
        t = th - rot
        return ((1 + np.cos(2 * t) + 0.5 * np.sin(t)) * np.exp(-r / 30.0)
                + 0.3 * np.cos(0.2 * r)).astype(np.float32)

    kw = dict(radius=50.0, r_small=8.0, size=[nx, ny], wrap=False)
    a = views(pattern(0.0), [c, c], **kw)
    b = views(pattern(2 * np.pi * k / nx), [c, c], **kw)
    np.testing.assert_allclose(b, np.roll(a, k, axis=1), atol=0.02)
    assert np.abs(b - a).max() > 0.1                         # the rotation did change the view


def test_scaling_by_the_ring_ratio_shifts_along_rho():
    nx, ny = 24, 12
    rs, rb = 4.0, 60.0
    q = (rb / rs) ** (1 / ny)
    s = 161
    c = s // 2
    yy, xx = np.mgrid[0:s, 0:s].astype(np.float64)
    lr = np.log(np.maximum(np.hypot(xx - c, yy - c), 1e-3))
    th = np.arctan2(-(yy - c), xx - c)

    def pattern(shift):                                      # smooth in (log r, θ)
        return (1 + np.sin(1.3 * (lr - shift)) * np.cos(th)).astype(np.float32)

    kw = dict(radius=rb, r_small=rs, size=[nx, ny], wrap=False, normalise="none")
    a = views(pattern(0.0), [c, c], **kw)
    b = views(pattern(math.log(q)), [c, c], **kw)            # scaled up by q
    np.testing.assert_allclose(b[1:], a[:-1], atol=0.03)


def test_views_across_the_seam_of_a_rolled_panorama():
    rng = np.random.default_rng(3)
    pano = rng.random((120, 360), dtype=np.float32)
    pts = np.array([[5, 60], [350, 50], [180, 60]], np.float32)
    k = 100
    a = views(pano, pts, wrap=True)
    b = views(np.roll(pano, k, axis=1), np.c_[(pts[:, 0] + k) % 360, pts[:, 1]], wrap=True)
    np.testing.assert_array_equal(a, b)


def test_single_point_batch_and_rhotheta_shapes():
    img = np.random.default_rng(4).random((140, 300), dtype=np.float32)
    one = views(img, [150, 70])
    assert one.shape == (32, 32)
    many = views(img, [[150, 70], [20, 60], [-1, -1]])
    assert many.shape == (3, 32, 32)
    np.testing.assert_array_equal(many[0], one)
    assert not many[2].any()
    rt = build(LP.RhoTheta, {}, image=img, points=np.array([[150, 70], [40, 66]], np.float32))
    d = run(rt)["out"]
    assert d.shape == (2, 54)                                # N_ρθ = 54 (Tab. II)
    ref = LP.log_polar_reference(img, np.array([[150, 70], [40, 66]]), 10.0, 64.0, 18, 3, 1.0, False, "minmax")
    np.testing.assert_allclose(d, ref.reshape(2, 54), atol=5e-6)
    assert d.min() == 0.0 and d.max() == 1.0


def test_build_errors():
    img = np.zeros((50, 50), np.float32)
    with pytest.raises(SpecError, match=r"r_small=40.0 must be smaller than radius=40.0"):   # a declared rule
        build(LP.LogPolarViews, {"r_small": 40.0, "radius": 40.0}, image=img, points=np.zeros(2, np.float32))
    with pytest.raises(BuildError, match="points"):
        build(LP.LogPolarViews, {}, image=img, points=np.zeros((3, 3), np.float32))
