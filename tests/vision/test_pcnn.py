"""PCNN time matrix (vision.pcnn): kernel vs numpy reference, intensity order,
the low-light claim of the PCNN–CANN paper, never-firing pixels, single pass."""
import numpy as np
import pytest
from PIL import Image
from scipy.stats import spearmanr

from neurosim import BuildError
from neurosim.testing import make_group
from groups.vision.pcnn import (PAPER_W, PCNNTimeMatrix, auto_epsilon, decay_rate,
                                pcnn_time_matrix_kernel, pcnn_time_matrix_reference, stimulus)


def run_pcnn(img, **params):
    g = make_group(PCNNTimeMatrix, params, {"image": [img]})
    g.step()
    return g


def nordland(root, name="summer/images-05000.png"):
    return np.asarray(Image.open(root / "nordland" / name).convert("L"))


def kitti_160x120(root):
    im = Image.open(root / "kitti_excerpts" / "kitti_fx718_seq_first51" / "image_l" / "000010.png")
    return np.asarray(im.convert("L").resize((160, 120), Image.BILINEAR))


def darken(img, factor=10, noise=1.0, seed=0):
    """A low-light version of an 8-bit frame: 1/factor of the light, Gaussian sensor
    noise of ``noise`` grey levels, re-quantised to 8 bits."""
    rng = np.random.default_rng(seed)
    return np.clip(np.rint(img / factor + rng.normal(0, noise, img.shape)), 0, 255).astype(np.uint8)


def rho(a, b):
    return spearmanr(np.ravel(a), np.ravel(b))[0]


# ------------------------------------------------------------ kernel vs reference
def _kernel_T(S, f, w, g, q, eps, h0, n_max):
    T = np.zeros(S.shape, np.int32)
    work = [np.zeros(S.shape, np.float32) for _ in range(3)]
    n = pcnn_time_matrix_kernel(S, f, np.asarray(w, np.float32), np.float32(g), np.float32(q),
                                np.float32(eps), np.float32(h0), n_max, T, work[0], work[1],
                                np.zeros(S.shape, np.uint8), work[2], np.zeros(S.size, np.int64))
    return T, n


@pytest.mark.parametrize("eps,q,n_max", [(None, 2e10, 50), (0.0, 2e10, 50), (0.0, 2e10, 400),
                                         (0.002, 0.5, 80)])   # small q: neurons fire again
def test_kernel_matches_reference(eps, q, n_max):
    rng = np.random.default_rng(3)
    img = rng.random((37, 53)).astype(np.float32) ** 2
    S = stimulus(img, "minmax", 1 / 255, np.zeros(img.shape, np.float32))
    f = decay_rate(S, 0.75, 0.16, 0.05, np.zeros_like(S))
    e = auto_epsilon(0.9811, 1.0, n_max) if eps is None else eps
    T, n = _kernel_T(S, f, PAPER_W, 0.9811, q, e, 1.0, n_max)
    T_ref, n_ref = pcnn_time_matrix_reference(S, f, PAPER_W, 0.9811, q, e, 1.0, n_max)
    assert n == n_ref
    np.testing.assert_array_equal(T, T_ref)


@pytest.mark.data
def test_kernel_matches_reference_on_real_frame(shared_data):
    img = kitti_160x120(shared_data)
    S = stimulus(img, "minmax", 1 / 255, np.zeros(img.shape, np.float32))
    f = decay_rate(S, 0.75, 0.16, 0.05, np.zeros_like(S))
    e = auto_epsilon(0.9811, 1.0, 50)
    T, n = _kernel_T(S, f, PAPER_W, 0.9811, 2e10, e, 1.0, 50)
    T_ref, n_ref = pcnn_time_matrix_reference(S, f, PAPER_W, 0.9811, 2e10, e, 1.0, 50)
    assert n == n_ref
    np.testing.assert_array_equal(T, T_ref)


# ------------------------------------------------------------ what the time matrix is
def test_without_linking_time_is_monotone_in_intensity():
    # W = 0: each neuron is alone and T must be a non-increasing function of S
    rng = np.random.default_rng(0)
    img = rng.random((40, 60)).astype(np.float32)
    T = run_pcnn(img, w=[0.0] * 9, n_max=200, epsilon=0.0).out["time"].ravel()
    order = np.argsort(img.ravel(), kind="stable")
    assert np.all(np.diff(T[order]) <= 0)
    assert len(np.unique(T)) > 30                     # a graded code, not a few levels


def test_output_is_inverted_time_and_brightest_fires_first():
    rng = np.random.default_rng(1)
    img = rng.random((24, 32)).astype(np.float32)
    g = run_pcnn(img)
    T, out = g.out["time"], g.out["out"]
    np.testing.assert_allclose(out, (51 - T) / 50, rtol=0, atol=1e-6)
    iy, ix = np.unravel_index(np.argmax(img), img.shape)
    assert T[iy, ix] == 1 and out[iy, ix] == pytest.approx(1.0)
    assert g.out["time"].dtype == np.int32 and out.dtype == np.float32


@pytest.mark.data
@pytest.mark.parametrize("frame,bound", [("nordland", 0.85), ("kitti", 0.88)])
def test_time_matrix_orders_pixels_by_intensity(shared_data, frame, bound):
    img = nordland(shared_data) if frame == "nordland" else kitti_160x120(shared_data)
    T = run_pcnn(img).out["time"]
    # linking pulls neighbours of a firing pixel forward (capture), so the order is
    # not exact; measured 0.88 (Nordland 05000) and 0.91 (KITTI 000010)
    assert rho(T, -img.astype(float)) > bound


@pytest.mark.data
@pytest.mark.parametrize("frame,bound", [("nordland", 0.88), ("kitti", 0.93)])
def test_low_light_keeps_the_order(shared_data, frame, bound):
    """The paper's claim: the time matrix of a frame darkened ten times with sensor
    noise is (nearly) that of the original frame — as a ranking (Spearman; measured
    0.92 and 0.96) and as the template SAD of eq. 9 sees it."""
    img = nordland(shared_data) if frame == "nordland" else kitti_160x120(shared_data)
    dark = darken(img, 10, noise=1.0)
    a, b = run_pcnn(img), run_pcnn(dark)
    assert rho(a.out["time"], b.out["time"]) > bound
    sad = np.abs(a.out["out"] - b.out["out"]).mean()
    assert sad < 0.08                                 # measured 0.025 / 0.055
    # the normalised stimulus is what buys it: on the raw intensities the dark
    # frame's time matrix is another template altogether (measured SAD 0.47)
    a_raw, b_raw = run_pcnn(img, normalise="none"), run_pcnn(dark, normalise="none")
    assert np.abs(a_raw.out["out"] - b_raw.out["out"]).mean() > 4 * sad


@pytest.mark.data
def test_first_iteration_does_not_fire_every_pixel(shared_data):
    for img in (nordland(shared_data), kitti_160x120(shared_data)):
        T = run_pcnn(img).out["time"]
        assert 0 < np.mean(T == 1) < 0.2              # only the brightest (saturated sky: 11 %)
    # and a uniform (black) frame does not fire at once either
    T = run_pcnn(np.zeros((32, 64), np.uint8)).out["time"]
    assert (T == T[0, 0]).all() and T[0, 0] > 1


def test_never_firing_pixels_get_n_max_plus_one():
    img = np.zeros((30, 40), np.float32)
    img[:, 20:] = np.linspace(0.5, 1.0, 20)[None, :]
    img[:, :20] = 0.0                                 # black half: S = 1/255, needs ~200 iterations
    g = run_pcnn(img, n_max=50, epsilon=0.0)
    T = g.out["time"]
    assert (T[:, :18] == 51).all()                    # (the columns next to the edge are captured)
    assert (T[:, 20:] <= 50).all()
    assert (g.out["out"][:, :18] == 0).all()
    assert g.out["iterations"][0] == 50


def test_single_pass_stops_when_all_have_fired():
    rng = np.random.default_rng(2)
    img = rng.random((20, 30)).astype(np.float32)
    g = run_pcnn(img, n_max=1000, epsilon=0.0)
    T = g.out["time"]
    assert (T <= 1000).all()
    assert g.out["iterations"][0] == T.max() < 1000
    # with the default ε the single pass completes within n_max
    g = run_pcnn(img, n_max=50)
    assert (g.out["time"] <= 50).all()


def test_auto_epsilon_brings_the_threshold_to_zero_at_n_max():
    g, n = 0.9811, 50
    e = auto_epsilon(g, 1.0, n)
    h = 1.0
    for _ in range(n):
        h = g * h - e
    assert abs(h) < 1e-9


def test_decay_rate_is_the_papers():
    S = np.array([0.0, 0.4, 1.0], np.float32)
    f = decay_rate(S, 0.75, 0.16, 0.05, np.zeros_like(S))
    np.testing.assert_allclose(f, 0.75 * np.exp(-S.astype(float) ** 2 / 0.16) + 0.05, rtol=1e-6)


def test_bad_decay_is_a_build_error():
    with pytest.raises(BuildError, match="f_gain"):
        make_group(PCNNTimeMatrix, {"f_gain": 0.9, "f_floor": 0.2}, {"image": [np.zeros((8, 8))]})


def test_colour_input_is_averaged_and_same_seed_same_result():
    rng = np.random.default_rng(4)
    grey = rng.random((16, 16)).astype(np.float32)
    rgb = np.repeat(grey[:, :, None], 3, axis=2)
    np.testing.assert_array_equal(run_pcnn(grey).out["time"], run_pcnn(rgb).out["time"])
