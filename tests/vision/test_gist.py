"""Gist profiles: the kernels against their numpy references, Lab of known
colours, the Gabor bank against direct convolution, orientation selectivity,
rolled panoramas give rolled profiles, allprof = the concatenation."""
import math

import numpy as np
import pytest

from .frontend_a_harness import build, run
from groups.vision import gist as GI
from neurosim import BuildError


def profile(cls, img, **params):
    return run(build(cls, params, image=img))["out"]


def test_luminance_and_lab_match_references():
    rgb = np.random.default_rng(0).random((30, 50, 3), dtype=np.float32)
    rgb[0, :4] = [[0, 0, 0], [1, 1, 1], [0.01, 0.02, 0.03], [1, 0, 0]]
    y = np.zeros((30, 50), np.float32)
    GI.luminance_kernel(rgb, y)
    np.testing.assert_allclose(y, GI.luminance_reference(rgb), atol=1e-6)
    a = np.zeros((30, 50), np.float32)
    b = np.zeros((30, 50), np.float32)
    GI.lab_ab_kernel(rgb, GI._SRGB_LUT, GI._CBRT_LUT, a, b)
    ra, rb = GI.lab_ab_reference(rgb)
    np.testing.assert_allclose(a, ra, atol=2e-4)
    np.testing.assert_allclose(b, rb, atol=2e-4)
    # known colours (sRGB, D65): white and black are neutral; pure red is (a, b) ≈ (80.1, 67.2)
    assert abs(a[0, 0]) < 1e-3 and abs(b[0, 0]) < 1e-3 and abs(a[0, 1]) < 1e-3 and abs(b[0, 1]) < 1e-3
    assert abs(a[0, 3] - 80.09) < 0.05 and abs(b[0, 3] - 67.20) < 0.05


@pytest.mark.parametrize("shape", [(32, 64), (33, 67), (4, 4), (7, 13)])
@pytest.mark.parametrize("kappa", [1, 2, 4])
def test_column_profile_matches_reference(shape, kappa):
    chan = np.random.default_rng(1).random(shape, dtype=np.float32)
    out = np.zeros(shape[1] // kappa, np.float32)
    for mode, name in enumerate(GI.NORMALISATIONS):
        GI.column_profile_kernel(chan, kappa, mode, out)
        np.testing.assert_allclose(out, GI.column_profile_reference(chan, kappa, name), atol=3e-6)


def test_proflum_values():
    img = np.zeros((8, 16), np.float32)
    img[:, 4:8] = 1.0
    img[:4, 12:] = 0.5
    p = profile(GI.ProfLum, img, kappa=4, normalise="none")
    np.testing.assert_allclose(p, [0.0, 1.0, 0.0, 0.25], atol=1e-7)
    np.testing.assert_allclose(profile(GI.ProfLum, img, kappa=4), [0.0, 1.0, 0.0, 0.25])
    rgb = np.repeat(img[:, :, None], 3, axis=2)             # grey RGB = the same profile
    np.testing.assert_allclose(profile(GI.ProfLum, rgb, kappa=4, normalise="none"), p, atol=1e-6)
    assert not profile(GI.ProfLum, np.full((8, 16), 0.4, np.float32)).any()


@pytest.mark.slow
@pytest.mark.parametrize("response", ["real", "magnitude"])
@pytest.mark.parametrize("wrap", [False, True])
def test_gabor_bank_matches_direct_convolution(response, wrap):
    grey = np.random.default_rng(2).random((20, 36), dtype=np.float32)
    thetas = [k * math.pi / 4 for k in range(4)]
    bank = GI.GaborBank(20, 36, thetas, 3.0, 0.7, 6.0, 0.4, response, wrap)
    out = np.zeros((4, 20, 36), np.float32)
    bank.responses(grey, out)
    np.testing.assert_allclose(out, GI.gabor_reference(grey, bank), atol=1e-6)


def test_gabor_kernel_is_eq9():
    k = GI.gabor_kernel((64, 64), math.pi / 4, 5.0, 0.7, 12.0, 0.3, complex_=True)
    x, y = 3.0, 2.0                                          # offset (dy = −2 rows up, dx = 3)
    xr = x * math.cos(math.pi / 4) + y * math.sin(math.pi / 4)
    yr = y * math.cos(math.pi / 4) - x * math.sin(math.pi / 4)
    env = math.exp(-(xr ** 2 + 0.49 * yr ** 2) / 50.0)
    dy = np.fft.fftfreq(64) * 64
    yy, xx = np.meshgrid(-dy, dy, indexing="ij")
    xa = xx * math.cos(math.pi / 4) + yy * math.sin(math.pi / 4)
    ya = yy * math.cos(math.pi / 4) - xx * math.sin(math.pi / 4)
    norm = np.exp(-(xa ** 2 + 0.49 * ya ** 2) / 50.0).sum()
    want = env * complex(math.cos(2 * math.pi * xr / 12 + 0.3), math.sin(2 * math.pi * xr / 12 + 0.3)) / norm
    assert abs(k[-2, 3] - want) < 1e-12


def test_profgab_is_orientation_selective():
    h, w = 96, 192
    xx = np.arange(w)[None, :].repeat(h, 0)
    yy = np.arange(h)[:, None].repeat(w, 1)
    stripes_x = (0.5 + 0.5 * np.cos(2 * np.pi * xx / 16.0)).astype(np.float32)   # wave along x
    stripes_y = (0.5 + 0.5 * np.cos(2 * np.pi * yy / 16.0)).astype(np.float32)   # wave along y
    kw = dict(sigma=6.0, wavelength=16.0, gamma=0.7, normalise="none", wrap=True)
    px = profile(GI.ProfGab, stripes_x, **kw)
    py = profile(GI.ProfGab, stripes_y, **kw)
    assert px.shape == (4, w // 4)
    ex, ey = px.mean(axis=1), py.mean(axis=1)
    assert ex.argmax() == 0 and ex[0] > 5 * ex[2]            # θ = 0: x' = x
    assert ey.argmax() == 2 and ey[2] > 5 * ey[0]            # θ = π/2: x' = y


@pytest.mark.parametrize("cls", [GI.ProfLum, GI.ProfCol, GI.ProfGab, GI.AllProf])
def test_rolled_panorama_gives_rolled_profiles(cls):
    rng = np.random.default_rng(3)
    h, w, kappa = 48, 160, 4
    pano = np.kron(rng.random((6, 40, 3)), np.ones((8, 4, 1))).astype(np.float32)
    pano += 0.05 * rng.random((h, w, 3), dtype=np.float32)
    kw = dict(kappa=kappa, sigma=4.0, wavelength=8.0, wrap=True) if cls in (GI.ProfGab, GI.AllProf) else {}
    a = profile(cls, pano, **kw)
    for k in (1, 7, 39):
        b = profile(cls, np.roll(pano, k * kappa, axis=1), **kw)
        if cls is GI.AllProf:
            want = np.roll(a.reshape(7, w // kappa), k, axis=1).ravel()
        else:
            want = np.roll(a, k, axis=-1)
        np.testing.assert_allclose(b, want, atol=2e-5)


def test_allprof_is_the_concatenation():
    rgb = np.random.default_rng(4).random((40, 80, 3), dtype=np.float32)
    kw = dict(sigma=4.0, wavelength=8.0, kappa=4)
    allp = profile(GI.AllProf, rgb, **kw)
    assert allp.shape == (7 * 20,)
    lum = profile(GI.ProfLum, rgb, kappa=4)
    col = profile(GI.ProfCol, rgb, kappa=4)
    gab = profile(GI.ProfGab, rgb, **kw)
    np.testing.assert_allclose(allp, np.concatenate([lum, col.ravel(), gab.ravel()]), atol=1e-6)
    # each profile keeps its own minmax normalisation
    for part in allp.reshape(7, 20):
        assert part.min() == 0.0 and abs(part.max() - 1.0) < 1e-6


def test_profcol_needs_colour_and_sizes_are_checked():
    with pytest.raises(BuildError, match="RGB"):
        build(GI.ProfCol, {}, image=np.zeros((10, 20), np.float32))
    with pytest.raises(BuildError, match="RGB"):
        build(GI.AllProf, {}, image=np.zeros((10, 20), np.float32))
    with pytest.raises(BuildError, match="smaller"):
        build(GI.ProfLum, {"kappa": 8}, image=np.zeros((4, 20), np.float32))
    out = profile(GI.ProfCol, np.random.default_rng(5).random((12, 24, 3), dtype=np.float32), kappa=4)
    assert out.shape == (2, 6)


@pytest.mark.data
def test_proflum_and_profgab_on_nordland_frames(shared_data):
    from PIL import Image

    summer = shared_data / "nordland" / "summer" / "images-01000.png"
    frame = np.asarray(Image.open(summer).convert("L"), np.float32) / 255.0
    assert frame.shape == (32, 64)
    lum = profile(GI.ProfLum, frame, kappa=2)
    np.testing.assert_allclose(lum, GI.column_profile_reference(frame, 2, "minmax"), atol=3e-6)
    gab = profile(GI.ProfGab, frame, kappa=2, sigma=4.0, wavelength=8.0)
    assert gab.shape == (4, 32) and np.isfinite(gab).all() and gab.max() == 1.0
