"""RatSLAM view templates (vision.template) and scanline odometry
(vision.scanline_odometry), OpenRatSLAM lineage."""
import math

import numpy as np
import pytest
from PIL import Image

from neurosim import BuildError
from neurosim.testing import make_group
from groups.vision.templates import (ScanlineOdometry, ViewTemplate, block_mean_kernel,
                                     block_mean_reference, patch_normalise_kernel,
                                     patch_normalise_reference, profile_shift_kernel,
                                     profile_shift_reference)


def nordland(root, name="summer/images-05000.png"):
    return np.asarray(Image.open(root / "nordland" / name).convert("L"))


# ------------------------------------------------------------ kernels vs references
def test_block_mean_matches_reference():
    rng = np.random.default_rng(0)
    img = rng.random((47, 71)).astype(np.float32)
    out = np.zeros((9, 12), np.float32)
    block_mean_kernel(img, 3, 2, 5, 4, out)
    np.testing.assert_allclose(out, block_mean_reference(img, 3, 2, 5, 4, 12, 9), rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("radius,min_std", [(1, 0.0), (2, 0.0), (3, 0.2)])
def test_patch_normalise_matches_reference(radius, min_std):
    rng = np.random.default_rng(radius)
    src = rng.random((10, 60)).astype(np.float32)
    src[:, :8] = 0.3                                  # flat patches: std 0 → 0.5
    out = np.zeros_like(src)
    patch_normalise_kernel(src, radius, min_std, out)
    np.testing.assert_allclose(out, patch_normalise_reference(src, radius, min_std), atol=1e-5)
    assert (out[:, :8 - radius] == 0.5).all()


def test_profile_shift_matches_reference():
    rng = np.random.default_rng(5)
    for _ in range(20):
        a = rng.random(80)
        b = np.roll(a, rng.integers(-10, 10)) + rng.normal(0, 0.05, 80)
        s, d = profile_shift_kernel(a, b, 30)
        s_ref, d_ref = profile_shift_reference(a, b, 30)
        assert s == s_ref and d == pytest.approx(d_ref, rel=1e-12)


# ------------------------------------------------------------ view template
@pytest.mark.data
def test_template_of_a_real_nordland_frame(shared_data):
    img = nordland(shared_data)                       # 32×64 uint8
    g = make_group(ViewTemplate, {}, {"image": [img]})
    g.step()
    v, prof = g.out["out"], g.out["profile"]
    assert v.shape == (10, 60) and prof.shape == (60,) and v.dtype == np.float32
    # blocks of 1×3 pixels from the top-left, intensities /255, then the 5×5 patch normalisation
    raw = block_mean_reference(img.astype(np.float32) / 255, 0, 0, 1, 3, 60, 10)
    np.testing.assert_allclose(v, patch_normalise_reference(raw, 2, 0.0), atol=1e-5)
    assert v.min() >= 0 and v.max() <= 1
    assert abs(v.mean() - 0.5) < 0.05                 # patch-normalised: centred on 0.5
    assert v.std() > 0.1                              # … and not flat
    np.testing.assert_allclose(prof, v.mean(axis=0), atol=1e-6)
    assert g.out["mean"][0] == pytest.approx(v.mean(), abs=1e-6)


@pytest.mark.data
def test_template_crop_downsample_and_global_normalisation(shared_data):
    img = nordland(shared_data)
    g = make_group(ViewTemplate, {"crop": [4, 60, 8, -1], "size": [28, 6], "patch_normalise": 0,
                                  "normalisation": 0.4}, {"image": [img]})
    g.step()
    v = g.out["out"]
    assert v.shape == (6, 28)
    raw = block_mean_reference(img.astype(np.float32) / 255, 4, 8, 2, 4, 28, 6)
    expect = np.clip(raw * 0.4 / raw.mean(), 0, 1)
    np.testing.assert_allclose(v, expect, atol=1e-5)
    # the profile of a one-row template is the template (OpenRatSLAM's scanline case)
    g1 = make_group(ViewTemplate, {"size": [64, 1], "patch_normalise": 0}, {"image": [img]})
    g1.step()
    np.testing.assert_allclose(g1.out["profile"], img.mean(axis=0) / 255, atol=1e-5)


def test_template_errors_name_the_problem():
    img = np.zeros((32, 64), np.uint8)
    with pytest.raises(BuildError, match="crop"):
        make_group(ViewTemplate, {"crop": [0, 80, 0, -1]}, {"image": [img]})
    with pytest.raises(BuildError, match="larger than the crop"):
        make_group(ViewTemplate, {"size": [100, 10]}, {"image": [img]})


# ------------------------------------------------------------ scanline odometry
@pytest.mark.data
@pytest.mark.parametrize("s", [-6, -1, 3, 9])
def test_odometry_recovers_a_known_column_shift(shared_data, s):
    img = nordland(shared_data).astype(np.float32) / 255
    w = 44
    prev, cur = img[:, 10:10 + w], img[:, 10 + s:10 + s + w]     # the camera panned by s columns
    frame = prev.copy()
    g = make_group(ScanlineOdometry, {"max_shift": 20, "camera_fov_deg": 50, "camera_hz": 10},
                   {"image": [frame]})
    g.step()                                           # first frame: nothing to compare with
    assert (g.out["out"] == 0).all()
    frame[...] = cur
    g.step()
    # content moved to smaller x when the view moves to larger x: OpenRatSLAM's sign
    assert g.out["shift"][0] == -s
    assert g.out["out"][1] == pytest.approx(-s * 50 / w * 10 * math.pi / 180, rel=1e-6)
    # the overlapping parts are the same pixels: no translation residual
    assert g.out["residual"][0] == pytest.approx(0.0, abs=1e-6)


@pytest.mark.data
def test_odometry_translation_from_the_residual(shared_data):
    img = nordland(shared_data).astype(np.float32) / 255 * 0.5
    frame = img.copy()
    # max_shift = 1: only the unshifted comparison, so the residual is the change itself
    g = make_group(ScanlineOdometry, {"vtrans_scaling": 100.0, "vtrans_max": 20.0, "max_shift": 1},
                   {"image": [frame]})
    g.step()
    frame += 0.05                                      # same view, brighter: profile difference 0.05
    g.step()
    assert g.out["shift"][0] == 0
    assert g.out["residual"][0] == pytest.approx(0.05, abs=1e-5)
    assert g.out["out"][0] == pytest.approx(5.0, abs=1e-3)
    frame += 0.3                                       # a large difference is clipped at vtrans_max
    g.step()
    assert g.out["out"][0] == pytest.approx(20.0)
    # with the default search the residual is the best-aligned difference (OpenRatSLAM:
    # a brightness change is partly explained by a shift, hence a separate ground crop)
    frame[...] = img
    g = make_group(ScanlineOdometry, {}, {"image": [frame]})
    g.step()
    frame += 0.05
    g.step()
    prof = img.mean(axis=0)
    shift, diff = profile_shift_reference(prof + 0.05, prof, 40)
    assert g.out["residual"][0] == pytest.approx(diff, abs=1e-6) and diff < 0.05
    assert g.out["out"][0] == pytest.approx(100 * diff, rel=1e-5)


def test_odometry_separate_crops_and_state_round_trip():
    rng = np.random.default_rng(1)
    a = rng.random((40, 80)).astype(np.float32)
    frame = a.copy()
    g = make_group(ScanlineOdometry, {"vrot_crop": [0, -1, 0, 20], "vtrans_crop": [10, 70, 20, -1],
                                      "max_shift": 10}, {"image": [frame]})
    g.step()
    state = g.get_state()
    frame[:, :-4] = a[:, 4:]                           # pan by 4 columns
    g.step()
    first = g.out["out"].copy()
    assert g.out["shift"][0] == -4
    g.set_state(state)                                 # back to after frame 1: same result again
    g.step()
    np.testing.assert_array_equal(g.out["out"], first)
    with pytest.raises(BuildError, match="max_shift"):
        make_group(ScanlineOdometry, {"max_shift": 80}, {"image": [frame]})
