"""Deriche and Sobel gradients: kernels against their numpy references, the
normalisation of eq. (8), orientation conventions, wrap-around, the groups."""
import math

import numpy as np
import pytest

from .frontend_a_harness import build, run
from groups.vision import gradient as G
from neurosim import SpecError


def _deriche(img, alpha, wrap, with_orientation=True):
    g = build(G.DericheGradient, {"alpha": alpha, "wrap": wrap, "orientation": with_orientation},
              image=img)
    return run(g)


def _angle_error(a, b):
    d = np.abs(a - b)
    return np.minimum(d, 2 * np.pi - d)


@pytest.mark.parametrize("shape", [(32, 64), (37, 101), (1, 9), (5, 1), (60, 360)])
@pytest.mark.parametrize("alpha", [0.4, 0.8, 1.0])
@pytest.mark.parametrize("wrap", [False, True])
def test_deriche_matches_direct_convolution(shape, alpha, wrap):
    img = np.random.default_rng(hash((shape, alpha)) % 2**32).random(shape, dtype=np.float32)
    out = _deriche(img, alpha, wrap)
    gx, gy, mag, ori = G.deriche_gradient_reference(img, alpha, wrap)
    np.testing.assert_allclose(out["gx"], gx, atol=2e-6)
    np.testing.assert_allclose(out["gy"], gy, atol=2e-6)
    np.testing.assert_allclose(out["magnitude"], mag, atol=2e-6)
    strong = mag > 1e-2
    if strong.any():
        assert _angle_error(out["orientation"][strong], ori[strong]).max() < 1e-4


def test_deriche_step_edge_normalisation_and_orientation():
    # c of eq. (8) normalises h so that a unit step gives a peak derivative of 1
    img = np.zeros((40, 80), np.float32)
    img[:, 40:] = 1.0                      # intensity increases to the right
    out = _deriche(img, 0.8, wrap=False)
    row = out["gx"][20]
    assert row.argmax() in (39, 40)
    assert abs(row.max() - 1.0) < 0.1      # peak between two pixels: ~0.93–1
    assert np.abs(out["gy"][5:-5]).max() < 1e-6
    assert abs(out["orientation"][20, 40]) < 1e-6          # gradient points along +x
    vert = np.ascontiguousarray(img.T)                      # intensity increases downwards
    out = _deriche(vert, 0.8, wrap=False)
    assert abs(out["orientation"][40, 20] - np.pi / 2) < 1e-6
    # a constant image has no gradient at all (exact steady-state edges)
    out = _deriche(np.full((16, 24), 0.7, np.float32), 0.8, wrap=False)
    assert np.abs(out["magnitude"]).max() < 1e-6


def test_deriche_wider_for_smaller_alpha():
    img = np.zeros((20, 120), np.float32)
    img[:, 60:] = 1.0
    widths = [(_deriche(img, a, False)["magnitude"][10] > 0.1).sum() for a in (0.4, 0.8, 1.6)]
    assert widths[0] > widths[1] > widths[2]


@pytest.mark.parametrize("cls", [G.DericheGradient, G.SobelGradient])
def test_gradient_of_rolled_panorama_is_rolled(cls):
    img = np.random.default_rng(3).random((48, 200), dtype=np.float32)
    a = run(build(cls, {"wrap": True}, image=img))
    k = 37
    b = run(build(cls, {"wrap": True}, image=np.roll(img, k, axis=1)))
    for name in ("gx", "gy", "magnitude"):
        np.testing.assert_allclose(b[name], np.roll(a[name], k, axis=1), atol=1e-6)


@pytest.mark.parametrize("shape", [(32, 64), (7, 3), (1, 1), (2, 2)])
@pytest.mark.parametrize("wrap", [False, True])
def test_sobel_matches_reference(shape, wrap):
    img = np.random.default_rng(5).random(shape, dtype=np.float32)
    out = run(build(G.SobelGradient, {"wrap": wrap}, image=img))
    gx, gy, mag, ori = G.sobel_gradient_reference(img, wrap)
    np.testing.assert_allclose(out["gx"], gx, atol=1e-6)
    np.testing.assert_allclose(out["gy"], gy, atol=1e-6)
    np.testing.assert_allclose(out["magnitude"], mag, atol=1e-6)
    strong = mag > 1e-2
    if strong.any():
        assert _angle_error(out["orientation"][strong], ori[strong]).max() < 1e-5


def test_sobel_unit_ramp():
    ramp = np.tile(np.arange(20, dtype=np.float32), (6, 1))
    out = run(build(G.SobelGradient, {"wrap": False}, image=ramp))
    np.testing.assert_allclose(out["gx"][:, 1:-1], 1.0, atol=1e-6)
    np.testing.assert_allclose(out["gy"], 0.0, atol=1e-6)


def test_fast_atan2_against_numpy():
    rng = np.random.default_rng(0)
    y = np.concatenate([rng.normal(size=20000), [0, 0, 1, -1, 0, 0, 1e-30, -1e-30, 3, -3]]).astype(np.float32)
    x = np.concatenate([rng.normal(size=20000), [0, 1, 0, 0, -1, 2, -1, -1, -3, -3]]).astype(np.float32)
    gx = x.reshape(1, -1)
    gy = y.reshape(1, -1)
    mag = np.zeros_like(gx)
    ori = np.zeros_like(gx)
    G._magnitude_orientation(gx, gy, mag, ori, True)
    assert _angle_error(ori[0], np.arctan2(y, x)).max() < 3e-7
    assert np.abs(ori).max() <= np.float32(np.pi)
    np.testing.assert_allclose(mag[0], np.hypot(x, y), rtol=1e-6)


def test_orientation_switch_and_params():
    img = np.random.default_rng(1).random((16, 32), dtype=np.float32)
    out = _deriche(img, 0.8, True, with_orientation=False)
    assert not out["orientation"].any()                  # left untouched
    assert out["magnitude"].any()
    for bad in (0.0, -1.0, "x"):
        with pytest.raises(SpecError, match="alpha"):
            build(G.DericheGradient, {"alpha": bad}, image=img)


@pytest.mark.slow
def test_gradient_accepts_non_contiguous_float64():
    img = np.random.default_rng(2).random((40, 30))
    view = img.T                                            # (30, 40) float64, not contiguous
    out = run(build(G.DericheGradient, {"wrap": False}, image=view))
    ref = G.deriche_gradient_reference(view.astype(np.float32), 0.8, False)
    np.testing.assert_allclose(out["magnitude"], ref[2], atol=2e-6)


@pytest.mark.data
def test_deriche_on_a_kitti_frame(shared_data):
    from PIL import Image

    path = shared_data / "kitti_excerpts" / "kitti_fx718_seq_first51" / "image_l" / "000000.png"
    frame = np.asarray(Image.open(path), np.float32) / 255.0
    assert frame.shape == (376, 1241)
    crop = np.ascontiguousarray(frame[100:228, 300:556])
    out = _deriche(crop, 0.8, wrap=False)
    gx, gy, mag, _ = G.deriche_gradient_reference(crop, 0.8, False)
    np.testing.assert_allclose(out["magnitude"], mag, atol=5e-6)
    # the full frame runs at its real size and gives a plausible edge map
    full = _deriche(frame, 0.8, wrap=False)["magnitude"]
    assert full.shape == (376, 1241) and math.isfinite(float(full.sum()))
    assert 0.05 < full.max() < 2.0
