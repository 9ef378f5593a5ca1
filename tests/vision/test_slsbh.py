"""sLSBH binarisation (vision.slsbh): exact sparsity, reference agreement, and the
locality property: closer descriptors share more bits."""
import numpy as np
import pytest
from PIL import Image
from scipy.stats import spearmanr

from neurosim import BuildError
from neurosim.testing import make_group
from groups.vision.slsbh import (SLSBH, n_active, project_kernel, projection_matrix, slsbh_reference,
                                 sparsify_kernel, sparsify_reference)


class Coder:
    """One sLSBH group fed by a buffer: code(x) → the 2m-bit code of x."""

    def __init__(self, d, **params):
        self.buf = np.zeros(d, np.float32)
        self.g = make_group(SLSBH, params, {"descriptor": [self.buf]})

    def code(self, x):
        self.buf[...] = np.ravel(x)
        self.g.step()
        return self.g.out["out"].copy()


def overlap(a, b):
    return int(np.count_nonzero(a & b))


# ------------------------------------------------------------ kernel vs reference
def test_sparsify_matches_reference():
    rng = np.random.default_rng(0)
    for m, k in [(8, 2), (100, 25), (1024, 256), (33, 8)]:
        y = rng.standard_normal(m).astype(np.float32)
        out = np.zeros(2 * m, bool)
        np.testing.assert_array_equal(sparsify_kernel(y, k, out), sparsify_reference(y, k))
    y = np.zeros(64, np.float32)                       # all tied (a blank frame): still k + k bits
    out = sparsify_kernel(y, 16, np.zeros(128, bool))
    np.testing.assert_array_equal(out, sparsify_reference(y, 16))
    assert out.sum() == 32


def test_projection_matches_numpy():
    rng = np.random.default_rng(6)
    P = projection_matrix(300, 777, 1)
    x = rng.standard_normal(777).astype(np.float32)
    y = np.zeros(300, np.float32)
    project_kernel(P, x, y)
    np.testing.assert_allclose(y, P.astype(np.float64) @ x, rtol=1e-4, atol=1e-5)
    # unit-norm Gaussian rows, reproducible from the seed
    np.testing.assert_allclose(np.linalg.norm(P, axis=1), 1.0, rtol=1e-5)
    np.testing.assert_array_equal(P, projection_matrix(300, 777, 1))


def test_group_matches_reference_chain():
    rng = np.random.default_rng(1)
    c = Coder(300, m=512)
    P = projection_matrix(512, 300, 0)
    diffs = []
    for _ in range(10):
        x = rng.random(300)
        diffs.append(np.count_nonzero(c.code(x) != slsbh_reference(x, P, 128)))
    # float32 BLAS vs float64: a swap at the 128th rank is possible, never more than a few bits
    assert max(diffs) <= 4 and np.median(diffs) == 0


# ------------------------------------------------------------ the code's properties
@pytest.mark.parametrize("m", [7, 100, 1024])
def test_exactly_a_quarter_of_each_half_is_set(m):
    rng = np.random.default_rng(m)
    c = Coder(64, m=m)
    k = n_active(m, 0.25)
    assert k == max(1, round(0.25 * m))
    for x in (rng.random(64), np.zeros(64), np.ones(64)):
        code = c.code(x)
        assert code.shape == (2 * m,) and code.dtype == np.bool_
        assert code[:m].sum() == k and code[m:].sum() == k   # top and bottom 25 %
        assert not (code[:m] & code[m:]).any()                # a dimension is never both


def test_closer_descriptors_overlap_more():
    rng = np.random.default_rng(2)
    d = 512
    c = Coder(d, m=1024)
    levels = [0.05, 0.2, 0.5, 1.0, 3.0]
    mean_overlap = []
    for lv in levels:
        ov = []
        for _ in range(8):
            x = rng.standard_normal(d)
            y = x + lv * rng.standard_normal(d)
            ov.append(overlap(c.code(x), c.code(y)))
        mean_overlap.append(np.mean(ov))
    assert all(a > b for a, b in zip(mean_overlap, mean_overlap[1:])), mean_overlap
    # near-identical → nearly all 512 set bits shared; unrelated → chance level 2·k²/m = 128
    assert mean_overlap[0] > 450
    chance = np.mean([overlap(c.code(rng.standard_normal(d)), c.code(rng.standard_normal(d)))
                      for _ in range(8)])
    assert abs(chance - 2 * 256 ** 2 / 1024) < 25 and chance < mean_overlap[-1]
    # over random pairs, the overlap ranks the pairs like their cosine similarity
    cos, ov = [], []
    base = rng.standard_normal(d)
    for _ in range(40):
        y = base + rng.uniform(0.05, 3.0) * rng.standard_normal(d)
        cos.append(np.dot(base, y) / np.linalg.norm(base) / np.linalg.norm(y))
        ov.append(overlap(c.code(base), c.code(y)))
    assert spearmanr(cos, ov)[0] > 0.9


@pytest.mark.data
def test_real_frame_codes_degrade_gracefully(shared_data):
    img = np.asarray(Image.open(shared_data / "nordland" / "summer" / "images-05000.png").convert("L"),
                     np.float32)
    other = np.asarray(Image.open(shared_data / "nordland" / "summer" / "images-12000.png").convert("L"),
                       np.float32)
    c = Coder(img.size)                                 # the raw 64×32 frame as the descriptor
    rng = np.random.default_rng(3)
    a = c.code(img)
    noisy = [overlap(a, c.code(img + rng.normal(0, s, img.shape))) for s in (2.0, 10.0, 30.0)]
    far = overlap(a, c.code(other))
    assert noisy[0] > noisy[1] > noisy[2] > far, (noisy, far)


def test_fixed_seed_and_batch_rows():
    rng = np.random.default_rng(4)
    x = rng.random(128)
    a, b = Coder(128, seed=7), Coder(128, seed=7)
    np.testing.assert_array_equal(a.code(x), b.code(x))
    assert (Coder(128, seed=8).code(x) != a.code(x)).any()
    rows = rng.random((5, 128)).astype(np.float32)
    g = make_group(SLSBH, {"batch": True, "seed": 7}, {"descriptor": [rows]})
    g.step()
    assert g.out["out"].shape == (5, 2048)
    for r in range(5):
        np.testing.assert_array_equal(g.out["out"][r], a.code(rows[r]))


def test_build_errors():
    with pytest.raises(BuildError, match="batch"):
        make_group(SLSBH, {"batch": True}, {"descriptor": [np.zeros(10)]})
    with pytest.raises(BuildError, match="GiB"):
        make_group(SLSBH, {"m": 4096}, {"descriptor": [np.zeros((376, 1241))]})
