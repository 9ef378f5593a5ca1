"""DoG focus points: kernels against their numpy references, wrap-around of a
rolled panorama, the inhibition radius, borders, the inner time scale (one point
per iteration, "done"), azimuth/elevation conventions."""
import math

import numpy as np
import pytest

from .frontend_a_harness import build, feed, run
from groups.vision import focus as F
from groups.vision import gradient as G
from neurosim import BuildError


def blobs(h, w, n, seed, sigma=3.0, noise=0.02):
    """A synthetic 'gradient magnitude' panorama: n Gaussian blobs of random
    height, placed with periodic columns (a 360° panorama)."""
    rng = np.random.default_rng(seed)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    img = np.zeros((h, w))
    for _ in range(n):
        cy, cx = rng.uniform(0, h), rng.uniform(0, w)
        dx = np.abs(xx - cx)
        dx = np.minimum(dx, w - dx)
        img += rng.uniform(0.3, 1.0) * np.exp(-((yy - cy) ** 2 + dx ** 2) / (2 * sigma ** 2))
    return (img + noise * rng.random((h, w))).astype(np.float32)


def focus(img, **params):
    return build(F.DogFocusPoints, params, image=img)


def batch(out):
    n = int(out["count"][0])
    return out["points"][:n].astype(int), out["saliencies"][:n].copy()


@pytest.mark.parametrize("shape", [(32, 64), (41, 97), (3, 5), (60, 360)])
@pytest.mark.parametrize("wrap", [False, True])
@pytest.mark.parametrize("sigmas", [(3.0, 4.0, 15), (1.0, 2.0, 5), (2.0, 8.0, 14)])
def test_dog_matches_reference(shape, wrap, sigmas):
    s1, s2, size = sigmas
    img = np.random.default_rng(0).random(shape, dtype=np.float32)
    g1, g2 = F.gaussian_window(s1, size), F.gaussian_window(s2, size)
    assert g1.size % 2 == 1 and abs(float(g1.sum()) - 1) < 1e-6
    out = np.zeros(shape, np.float32)
    r = g1.size // 2
    ring = (2 * r + 1, shape[1])
    scratch = (np.zeros(ring, np.float32), np.zeros(ring, np.float32), np.zeros(shape[1] + 2 * r, np.float32))
    ref = F.dog_reference(img, g1, g2, wrap)
    F.dog_kernel(img, g1, g2, wrap, out, *scratch, 0, shape[0])
    np.testing.assert_allclose(out, ref, atol=2e-7)
    i0, i1 = shape[0] // 3, shape[0] - shape[0] // 4         # only some rows
    out[:] = 7.0
    F.dog_kernel(img, g1, g2, wrap, out, *scratch, i0, i1)
    np.testing.assert_allclose(out[i0:i1], ref[i0:i1], atol=2e-7)
    assert not out[:i0].any() and not out[i1:].any()


@pytest.mark.parametrize("shape", [(240, 1500), (41, 97), (3, 5), (16, 9)])
@pytest.mark.parametrize("wrap", [False, True])
@pytest.mark.parametrize("sigmas", [(3.0, 4.0, 15), (1.0, 2.0, 5)])
def test_dog_kernel_is_bit_identical_to_the_previous_kernel(shape, wrap, sigmas):
    """The 15-tap fast path (one sweep per row, taps accumulated in registers)
    gives exactly the values of the generic loops it replaced, whole image and
    a band of rows (the LPMP 1500×240 case included); other sizes keep the
    generic path."""
    s1, s2, size = sigmas
    rng = np.random.default_rng(3)
    img = (rng.random(shape, dtype=np.float32) ** 3).astype(np.float32)
    g1, g2 = F.gaussian_window(s1, size), F.gaussian_window(s2, size)
    r = g1.size // 2
    ring = (2 * r + 1, shape[1])
    for i0, i1 in ((0, shape[0]), (min(19, shape[0] // 3), max(shape[0] - 19, shape[0] - shape[0] // 4))):
        got, want = np.full(shape, 7.0, np.float32), np.full(shape, -7.0, np.float32)
        for fast, out in ((True, got), (False, want)):
            scratch = (np.zeros(ring, np.float32), np.zeros(ring, np.float32),
                       np.zeros(shape[1] + 2 * r, np.float32))
            F.dog_kernel(img, g1, g2, wrap, out, *scratch, i0, i1, fast)
        assert np.array_equal(got, want), (i0, i1, float(np.abs(got - want).max()))


@pytest.mark.parametrize("wrap", [False, True])
@pytest.mark.parametrize("border", [0, 3, 10])
@pytest.mark.parametrize("radius", [0.0, 5.0, 12.5])
def test_selection_matches_reference(wrap, border, radius):
    img = blobs(48, 160, 40, seed=1, sigma=2.0)
    g = run(focus(img, wrap=wrap, border=border, inhibition_radius=radius, n_points=25,
                  sigma1=1.0, sigma2=2.0, size=7))
    ys, xs, vs = F.focus_points_reference(g["dog"], 0.0, border, wrap, 25, radius)
    pts, sal = batch(g)
    np.testing.assert_array_equal(pts[:, 0], xs)
    np.testing.assert_array_equal(pts[:, 1], ys)
    np.testing.assert_allclose(sal, vs, rtol=1e-6)
    assert np.all(np.diff(sal) <= 0)                      # saliency order


def test_plateau_gives_one_point_and_noise_many():
    img = np.zeros((20, 40), np.float32)
    img[8:11, 18:22] = 1.0                                  # flat-topped blob
    d = np.zeros_like(img)
    d[9:11, 19:21] = 1.0                                    # DoG plateau of 2×2
    cap = 21 * 41 // 4 + 4
    cy, cx, cv = np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros(cap, np.float32)
    n = F.local_maxima_kernel(d, np.float32(0.0), 0, False, np.zeros((3, 42), np.float32),
                              np.zeros((3, 40), np.float32), np.zeros(48, np.uint8), cy, cx, cv)
    assert n == 1 and (cy[0], cx[0]) == (9, 19)
    noise = np.random.default_rng(0).random((50, 90), dtype=np.float32)
    cap = 51 * 91 // 4 + 4
    cy, cx, cv = np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros(cap, np.float32)
    n = F.local_maxima_kernel(noise, np.float32(-1.0), 0, True, np.zeros((3, 92), np.float32),
                              np.zeros((3, 90), np.float32), np.zeros(96, np.uint8), cy, cx, cv)
    ys, xs, _ = F.focus_points_reference(noise, -1.0, 0, True, 10**6, 0.0)
    assert n == ys.size and set(zip(cy[:n], cx[:n])) == set(zip(ys, xs))


@pytest.mark.parametrize("k", [1, 37, 200, 255])
def test_rolled_panorama_gives_shifted_points(k):
    h, w = 64, 256
    img = blobs(h, w, 30, seed=2)
    params = dict(n_points=20, inhibition_radius=10.0, border=6, sigma1=3.0, sigma2=4.0, size=15)
    a = run(focus(img, **params))
    b = run(focus(np.roll(img, k, axis=1), **params))
    pa, sa = batch(a)
    pb, sb = batch(b)
    assert len(pa) >= 10
    np.testing.assert_array_equal(pb[:, 0], (pa[:, 0] + k) % w)
    np.testing.assert_array_equal(pb[:, 1], pa[:, 1])
    np.testing.assert_array_equal(sb, sa)                 # same order, same saliency, bit for bit
    np.testing.assert_array_equal(b["dog"], np.roll(a["dog"], k, axis=1))
    ref = F.dog_reference(img, F.gaussian_window(3.0, 15), F.gaussian_window(4.0, 15), True)
    np.testing.assert_allclose(a["dog"][5:h - 5], ref[5:h - 5], atol=2e-7)
    assert not a["dog"][:5].any() and not a["dog"][h - 5:].any()   # rows outside border − 1


def test_rolled_panorama_through_the_deriche_gradient():
    h, w = 60, 300
    rng = np.random.default_rng(4)
    pano = np.kron(rng.random((6, 30)), np.ones((10, 10))).astype(np.float32)   # blocky scene
    pano += 0.05 * rng.random((h, w), dtype=np.float32)
    k = 123
    pts = []
    for img in (pano, np.roll(pano, k, axis=1)):
        mag = run(build(G.DericheGradient, {"wrap": True, "orientation": False}, image=img))["magnitude"]
        pts.append(batch(run(focus(mag.copy(), n_points=25, inhibition_radius=8.0, border=5)))[0])
    a, b = pts
    assert len(a) == 25
    shifted = {((x + k) % w, y) for x, y in a}
    assert len(shifted & {(x, y) for x, y in b}) >= 24     # float rounding may swap a near-tie


@pytest.mark.parametrize("radius", [0.0, 7.0, 20.0, 33.3])
def test_inhibition_radius_respected(radius):
    h, w = 80, 240
    img = blobs(h, w, 80, seed=5, sigma=2.0)
    g = run(focus(img, n_points=60, inhibition_radius=radius, border=0, sigma1=1.0, sigma2=2.0, size=7))
    pts, _ = batch(g)
    assert len(pts) >= 5
    x = pts[:, 0][:, None] - pts[:, 0][None, :]
    dx = np.minimum(np.abs(x), w - np.abs(x))
    dy = pts[:, 1][:, None] - pts[:, 1][None, :]
    d = np.sqrt(dx ** 2 + dy ** 2) + np.eye(len(pts)) * 1e9
    assert d.min() >= radius
    if radius == 0.0:                                       # no inhibition: the best maxima
        assert len(pts) == 60


def test_inhibition_wraps_around_the_seam():
    img = np.zeros((40, 200), np.float32)
    img[20, 1] = 1.0                                        # two blobs 4 px apart across the seam
    img[20, 197] = 0.9
    kw = dict(n_points=5, inhibition_radius=10.0, border=2, sigma1=1.0, sigma2=2.0, size=7)
    pts, _ = batch(run(focus(img, wrap=True, **kw)))
    assert [tuple(p) for p in pts] == [(1, 20)]
    flat = np.zeros((40, 200), np.float32)
    flat[20, 50] = 1.0
    flat[20, 146] = 0.9                                     # 96 px apart in the image, far anyway
    assert len(batch(run(focus(flat, wrap=True, **kw)))[0]) == 2


def test_border_points_dropped():
    img = blobs(50, 120, 60, seed=6, sigma=1.5)
    for wrap in (True, False):
        pts, _ = batch(run(focus(img, wrap=wrap, border=9, n_points=100, inhibition_radius=0.0,
                                 sigma1=1.0, sigma2=2.0, size=5)))
        assert len(pts) > 0
        assert pts[:, 1].min() >= 9 and pts[:, 1].max() < 50 - 9
        if not wrap:
            assert pts[:, 0].min() >= 9 and pts[:, 0].max() < 120 - 9
        else:
            assert pts[:, 0].min() < 9 or pts[:, 0].max() >= 120 - 9


def test_blob_centre_is_first_point_and_sigma_order_irrelevant():
    img = np.zeros((60, 200), np.float32)
    yy, xx = np.mgrid[0:60, 0:200]
    img += np.exp(-((yy - 30) ** 2 + (xx - 77) ** 2) / 18.0).astype(np.float32)
    img += 0.5 * np.exp(-((yy - 25) ** 2 + (xx - 150) ** 2) / 18.0).astype(np.float32)
    a = run(focus(img, sigma1=3.0, sigma2=4.0))
    b = run(focus(img, sigma1=4.0, sigma2=3.0))
    assert tuple(a["point"]) == (77.0, 30.0)
    np.testing.assert_array_equal(a["points"], b["points"])
    assert a["dog"][30, 77] > 0                             # centre-surround: positive on blobs


def test_inner_time_scale_explores_one_point_per_iteration():
    img = blobs(64, 256, 12, seed=7, noise=0.0)
    g = focus(img, n_points=20, inhibition_radius=15.0, border=5)
    out = run(g, step_index=0)
    n = int(out["count"][0])
    assert 2 <= n < 20
    allp = out["points"].copy()
    seen = []
    for it in range(n + 2):
        if it:
            out = run(g, step_index=0, iteration=it)        # same outer step: next point
        seen.append((tuple(out["point"]), float(out["done"][0]), float(out["point_valid"][0])))
    for it in range(n):
        assert seen[it][0] == tuple(allp[it]) and seen[it][2] == 1.0
        assert seen[it][1] == (1.0 if it == n - 1 else 0.0)
    assert seen[n] == ((-1.0, -1.0), 1.0, 0.0)             # past the end: no point, still done
    np.testing.assert_array_equal(out["valid"], np.r_[np.ones(n), np.zeros(20 - n)])
    assert np.all(out["points"][n:] == -1)
    # a new outer step recomputes and restarts at the most salient point
    feed(g, image=np.roll(img, 10, axis=1))
    out = run(g, step_index=1)
    assert out["point"][0] == (allp[0][0] + 10) % 256 and out["done"][0] == 0.0


def test_no_point_is_done_at_once():
    out = run(focus(np.zeros((48, 80), np.float32)))
    assert out["count"][0] == 0 and out["done"][0] == 1.0 and out["point_valid"][0] == 0.0
    assert tuple(out["point"]) == (-1.0, -1.0)


def test_azimuth_convention_and_compass():
    h, w = 64, 256
    img = blobs(h, w, 25, seed=8)
    kw = dict(n_points=15, inhibition_radius=10.0, border=6)
    a = run(focus(img, **kw))
    pts, _ = batch(a)
    n = len(pts)
    np.testing.assert_allclose(a["point_azimuths"][:n], 2 * np.pi * pts[:, 0] / w, atol=1e-6)
    np.testing.assert_allclose(a["point_elevations"][:n],
                               np.radians(60.0) * (0.5 - (pts[:, 1] + 0.5) / h), atol=1e-6)
    # the robot turns by Δ: the compass reads ψ + Δ and the panorama rolls by −Δ·W/2π;
    # the landmarks keep their world azimuths
    k = 40
    delta = -2 * np.pi * k / w
    psi = 1.0
    b = run(build(F.DogFocusPoints, kw, image=img, compass=np.array([psi], np.float32)))
    c = run(build(F.DogFocusPoints, kw, image=np.roll(img, k, axis=1),
                  compass=np.array([psi + delta], np.float32)))
    np.testing.assert_allclose(np.mod(b["point_azimuths"][:n] - a["point_azimuths"][:n], 2 * np.pi),
                               psi, atol=1e-5)
    err = np.mod(c["point_azimuths"][:n] - b["point_azimuths"][:n] + np.pi, 2 * np.pi) - np.pi
    assert np.abs(err).max() < 1e-5
    # explicit column bearings and row elevations override the defaults
    bearing = np.linspace(-1.0, 1.0, w).astype(np.float32)
    elev = np.linspace(0.5, -0.5, h).astype(np.float32)
    d = run(build(F.DogFocusPoints, kw, image=img, azimuths=bearing, elevations=elev,
                  compass=np.array([0.25], np.float32)))
    np.testing.assert_allclose(d["point_azimuths"][:n], np.mod(bearing[pts[:, 0]] + 0.25, 2 * np.pi), atol=1e-6)
    np.testing.assert_allclose(d["point_elevations"][:n], elev[pts[:, 1]], atol=1e-7)
    assert math.isclose(float(d["azimuth"][0]), float(d["point_azimuths"][0]))
    # a camera with a 90° field of view centred on the heading
    e = run(focus(img, fov=90.0, azimuth0=-45.0, **kw))
    np.testing.assert_allclose(e["point_azimuths"][:n],
                               np.mod(np.radians(-45.0 + 90.0 * pts[:, 0] / w), 2 * np.pi), atol=1e-6)


def test_build_errors():
    img = np.zeros((30, 60), np.float32)
    with pytest.raises(BuildError, match="border"):
        focus(img, border=15)
    with pytest.raises(BuildError, match="column"):
        focus(np.zeros((60, 30), np.float32), border=15, wrap=False)
    with pytest.raises(BuildError, match="azimuths"):
        build(F.DogFocusPoints, {"border": 2}, image=img, azimuths=np.zeros(59, np.float32))
    with pytest.raises(BuildError, match="elevations"):
        build(F.DogFocusPoints, {"border": 2}, image=img, elevations=np.zeros(31, np.float32))


@pytest.mark.data
def test_focus_points_on_a_kitti_frame(shared_data):
    from PIL import Image

    path = shared_data / "kitti_excerpts" / "kitti_fx707_seq_first51" / "image_l" / "000010.png"
    frame = np.asarray(Image.open(path), np.float32) / 255.0
    mag = run(build(G.DericheGradient, {"wrap": False, "orientation": False}, image=frame))["magnitude"]
    out = run(focus(mag.copy(), wrap=False, n_points=30, fov=90.0, azimuth0=-45.0))
    pts, sal = batch(out)
    assert len(pts) == 30 and np.all(np.diff(sal) <= 0)
    ys, xs, _ = F.focus_points_reference(out["dog"], 0.0, 20, False, 30, 20.0)
    np.testing.assert_array_equal(pts[:, 0], xs)
    np.testing.assert_array_equal(pts[:, 1], ys)
