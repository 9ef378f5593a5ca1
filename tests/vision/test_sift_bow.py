"""SIFT bag-of-words landmarks (vision.sift_bow): kernels vs references, the
missing-OpenCV message, and vocabulary → landmark histograms on real KITTI frames."""
import sys

import numpy as np
import pytest
from PIL import Image

from neurosim import BuildError
from neurosim.testing import make_group
from groups.vision.sift_bow import (SiftBagOfWords, assign_words, assign_words_reference, kmeans,
                                    kmeans_2d_kernel, kmeans_2d_reference, kmeans_pp_init,
                                    landmark_histograms_kernel, landmark_histograms_reference)


KITTI = "kitti_excerpts/kitti_fx718_seq_first51/image_l"


def kitti(root, i):
    return np.asarray(Image.open(root / KITTI / f"{i:06d}.png").convert("L"))


# ------------------------------------------------------------ kernels vs references
def test_word_assignment_matches_brute_force():
    rng = np.random.default_rng(0)
    vocab = rng.random((40, 128)).astype(np.float32) * 100
    desc = vocab[rng.integers(40, size=300)] + rng.normal(0, 20, (300, 128)).astype(np.float32)
    np.testing.assert_array_equal(assign_words(desc, vocab), assign_words_reference(desc, vocab))
    assert assign_words(np.zeros((0, 128), np.float32), vocab).shape == (0,)


def test_spatial_kmeans_matches_reference():
    rng = np.random.default_rng(1)
    xy = np.concatenate([rng.normal(c, 15, (50, 2)) for c in ([100, 50], [600, 200], [1000, 80])])
    init = xy[kmeans_pp_init(xy, 5, np.random.default_rng(0))].copy()
    C_ref, lab_ref = kmeans_2d_reference(xy, init, 30)
    C, lab = init.copy(), np.full(len(xy), -1, np.int32)
    kmeans_2d_kernel(xy, C, 30, lab)
    np.testing.assert_array_equal(lab, lab_ref)
    np.testing.assert_allclose(C, C_ref, rtol=1e-12)


def test_landmark_histograms_match_reference():
    rng = np.random.default_rng(2)
    words, clusters = rng.integers(0, 30, 500).astype(np.int32), rng.integers(0, 7, 500).astype(np.int32)
    h, c = np.zeros((7, 30), np.float32), np.zeros(7, np.float32)
    landmark_histograms_kernel(words, clusters, h, c)
    h_ref, c_ref = landmark_histograms_reference(words, clusters, 7, 30)
    np.testing.assert_array_equal(h, h_ref)
    np.testing.assert_array_equal(c, c_ref)


def test_vocabulary_kmeans_finds_the_clusters():
    rng = np.random.default_rng(3)
    centres = rng.random((6, 128)).astype(np.float32) * 200
    X = np.concatenate([c + rng.normal(0, 3, (200, 128)) for c in centres]).astype(np.float32)
    C, labels = kmeans(X, 6, 50, np.random.default_rng(0))
    # each found centre sits on one true centre, and each true centre is found
    d = np.linalg.norm(C[:, None] - centres[None], axis=2)
    assert sorted(np.argmin(d, axis=1).tolist()) == list(range(6))
    assert d.min(axis=1).max() < 5.0                      # vs ~880 between true centres
    assert np.bincount(labels, minlength=6).tolist() == [200] * 6
    # and the centres are the means of their members (Lloyd's fixed point)
    for j in range(6):
        np.testing.assert_allclose(C[j], X[labels == j].mean(axis=0), rtol=1e-4, atol=1e-3)


# ------------------------------------------------------------ without OpenCV
def test_missing_opencv_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "cv2", None)         # makes `import cv2` raise ImportError
    with pytest.raises(BuildError, match=r"pip install neurosim\[vision\]"):
        make_group(SiftBagOfWords, {"vocabulary_file": "v.npy"}, {"image": [np.zeros((120, 160))]})


# ------------------------------------------------------------ with OpenCV, on real frames
@pytest.fixture(scope="module")
def cv2():
    return pytest.importorskip("cv2", reason="OpenCV is the optional extra neurosim[vision]")


@pytest.mark.slow
@pytest.mark.data
def test_vocabulary_and_landmarks_on_kitti(cv2, shared_data, tmp_path):
    vfile = tmp_path / "vocab.npy"
    frame = kitti(shared_data, 40).copy()
    params = {"n_words": 50, "n_landmarks": 8, "templates": str(shared_data / KITTI / "0000[0-3]0.png"),
              "vocabulary_file": str(vfile), "n_features": 600}
    g = make_group(SiftBagOfWords, params, {"image": [frame]})
    assert g.vocabulary.shape == (50, 128) and g.vocabulary.dtype == np.float32
    assert vfile.exists()                                 # saved beside the network for next time
    np.testing.assert_array_equal(np.load(vfile), g.vocabulary)
    g.step()
    hist, x, y, count = (g.out[k] for k in ("histograms", "x", "y", "count"))
    n = int(g.out["n_keypoints"][0])
    assert 300 < n <= 600
    assert hist.shape == (8, 50) and (count > 0).all()
    np.testing.assert_array_equal(hist.sum(axis=1), count)   # every key-point in one bin of one landmark
    assert count.sum() == n
    assert np.all(np.diff(x) >= 0)                        # landmarks from left to right
    assert (0 <= x).all() and (x < 1241).all() and (0 <= y).all() and (y < 376).all()
    # the same outputs from the module's pieces: SIFT → words → spatial k-means → histograms
    sift = cv2.SIFT_create(nfeatures=600)
    kps, desc = sift.detectAndCompute(frame, None)
    xy = np.array([k.pt for k in kps], np.float64)
    words = assign_words_reference(desc, g.vocabulary)
    init = xy[kmeans_pp_init(xy, 8, np.random.default_rng(0))]
    C, lab = kmeans_2d_reference(xy, init, 20)
    h_ref, c_ref = landmark_histograms_reference(words, lab, 8, 50)
    order = np.argsort(C[:, 0])
    np.testing.assert_array_equal(hist, h_ref[order])
    np.testing.assert_allclose(x, C[order, 0], rtol=1e-5)
    # loading the saved vocabulary gives the same group; the state carries it too
    params2 = dict(params, templates=None)
    g2 = make_group(SiftBagOfWords, params2, {"image": [frame]})
    g2.step()
    np.testing.assert_array_equal(g2.out["histograms"], hist)
    other = make_group(SiftBagOfWords, dict(params2, vocabulary_file=None,
                                            templates=str(shared_data / KITTI / "00004[5-9].png")),
                       {"image": [frame]})
    assert not np.array_equal(other.vocabulary, g.vocabulary)
    other.set_state(g.get_state())                        # a checkpoint restores the vocabulary
    other.step()
    np.testing.assert_array_equal(other.out["histograms"], hist)
    np.testing.assert_array_equal(other.out["x"], x)


@pytest.mark.data
def test_vocabulary_errors(cv2, shared_data, tmp_path):
    img = [np.zeros((120, 160), np.uint8)]
    with pytest.raises(BuildError, match="give 'templates'"):
        make_group(SiftBagOfWords, {}, {"image": img})
    with pytest.raises(BuildError, match="not found"):
        make_group(SiftBagOfWords, {"vocabulary_file": str(tmp_path / "none.npy")}, {"image": img})
    with pytest.raises(BuildError, match="matches no image"):
        make_group(SiftBagOfWords, {"templates": str(tmp_path / "*.png")}, {"image": img})
    bad = tmp_path / "bad.npy"
    np.save(bad, np.zeros((10, 128), np.float32))
    with pytest.raises(BuildError, match=r"expected \(100, 128\)"):
        make_group(SiftBagOfWords, {"vocabulary_file": str(bad)}, {"image": img})


def test_blank_image_gives_empty_landmarks(cv2, tmp_path):
    vfile = tmp_path / "v.npy"
    np.save(vfile, np.random.default_rng(0).random((100, 128)).astype(np.float32))
    frame = np.zeros((120, 160), np.uint8)
    g = make_group(SiftBagOfWords, {"vocabulary_file": str(vfile)}, {"image": [frame]})
    g.step()
    assert g.out["n_keypoints"][0] == 0 and (g.out["count"] == 0).all() and (g.out["histograms"] == 0).all()
