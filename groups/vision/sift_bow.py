"""SIFT bag-of-words landmarks of the humanoid place-cell paper
(``../shared/papers/001_396ed065013e9bba.txt`` section IV-B, "Natural Landmarks
detection and extraction", and IV-C, the landmark histogram group).

1. Vocabulary (once, before navigation): SIFT descriptors of a set of template
   images, grouped by k-means into n_words words; the centroids are stored.
2. Landmarks (each query image): its SIFT descriptors are assigned to their
   nearest word; its key-points are grouped by k-means on their (x, y)
   positions into k spatial clusters, the "natural landmarks".
3. Each landmark is a histogram over the words (bin w counts the landmark's
   key-points assigned to word w) plus the x and y of its cluster centre.

SIFT itself is OpenCV's (the optional extra ``neurosim[vision]``); the module
imports without it and the group says how to install it when it is built.
"""
from __future__ import annotations

import glob
import importlib
from pathlib import Path

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group

INSTALL_HINT = "pip install neurosim[vision]"


def require_cv2(what: str):
    """The ``cv2`` module, or a BuildError telling how to install the extra."""
    try:
        return importlib.import_module("cv2")
    except ImportError:
        raise BuildError(f"{what} needs OpenCV for SIFT, which is not installed: "
                         f"{INSTALL_HINT}  (or: pip install opencv-python-headless)") from None


def to_uint8(image: np.ndarray) -> np.ndarray:
    """Grey uint8 image for OpenCV from (H, W) / (H, W, 3), uint8 or float in [0, 1]."""
    img = image.mean(axis=2) if image.ndim == 3 else image
    if img.dtype == np.uint8:
        return np.ascontiguousarray(img)
    return np.clip(np.rint(np.asarray(img, np.float32) * 255.0), 0, 255).astype(np.uint8)


def sift_features(sift, image: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Key-point positions (n, 2) [x, y] in pixels and SIFT descriptors (n, 128), float32."""
    kps, desc = sift.detectAndCompute(to_uint8(image), None)
    if desc is None or len(kps) == 0:
        return np.zeros((0, 2), np.float32), np.zeros((0, 128), np.float32)
    xy = np.array([kp.pt for kp in kps], np.float32).reshape(-1, 2)
    return xy, np.asarray(desc, np.float32)


# ------------------------------------------------------- word assignment
def assign_words(desc: np.ndarray, vocab: np.ndarray, vocab_sq: np.ndarray | None = None) -> np.ndarray:
    """Index of the nearest word (Euclidean) of each descriptor, through one BLAS
    product: argmin_w ‖c_w‖² − 2·d·c_w (the ‖d‖² term does not change the argmin)."""
    if desc.shape[0] == 0:
        return np.zeros(0, np.int32)
    if vocab_sq is None:
        vocab_sq = np.einsum("ij,ij->i", vocab, vocab)
    scores = desc @ vocab.T
    scores *= -2.0
    scores += vocab_sq
    return np.argmin(scores, axis=1).astype(np.int32)


def assign_words_reference(desc, vocab):
    d = np.asarray(desc, np.float64)[:, None, :] - np.asarray(vocab, np.float64)[None, :, :]
    return np.argmin((d * d).sum(axis=2), axis=1).astype(np.int32)


# --------------------------------------------------------------- k-means
def kmeans_pp_init(X: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding (Arthur & Vassilvitskii 2007): indices of k rows of X."""
    n = X.shape[0]
    X64 = np.asarray(X, np.float64)
    idx = np.empty(k, np.int64)
    idx[0] = rng.integers(n)
    d2 = ((X64 - X64[idx[0]]) ** 2).sum(axis=1)
    for c in range(1, k):
        total = d2.sum()
        if total > 0:
            idx[c] = int(np.searchsorted(np.cumsum(d2), rng.random() * total, side="right"))
            idx[c] = min(idx[c], n - 1)
        else:                                   # fewer distinct points than k
            idx[c] = rng.integers(n)
        d2 = np.minimum(d2, ((X64 - X64[idx[c]]) ** 2).sum(axis=1))
    return idx


def kmeans(X: np.ndarray, k: int, n_iter: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Lloyd's k-means with k-means++ seeding, distances by BLAS (vocabulary sizes:
    10⁵ descriptors × 100 words × 128 dims). An empty cluster is re-seeded at the
    point farthest from its centre. Returns (centres (k, d) float32, labels)."""
    X = np.asarray(X, np.float32)
    C = X[kmeans_pp_init(X, k, rng)].copy()
    labels = np.full(X.shape[0], -1, np.int32)
    for _ in range(n_iter):
        new = assign_words(X, C)
        if np.array_equal(new, labels):
            break
        labels = new
        counts = np.bincount(labels, minlength=k)
        sums = np.zeros((k, X.shape[1]), np.float64)
        np.add.at(sums, labels, X)
        nonempty = counts > 0
        C[nonempty] = (sums[nonempty] / counts[nonempty, None]).astype(np.float32)
        for c in np.flatnonzero(~nonempty):
            d = ((X - C[labels]) ** 2).sum(axis=1)
            far = int(np.argmax(d))
            C[c] = X[far]
            labels[far] = c
    return C, labels


@njit(nogil=True, cache=True)
def kmeans_2d_kernel(xy, centres, n_iter, labels):
    """Lloyd's iterations on 2-D key-point positions, in place on ``centres`` (k, 2)
    float64 and ``labels`` (n,) int32; an emptied cluster keeps its centre.
    Returns the iterations run."""
    n = xy.shape[0]
    k = centres.shape[0]
    sums = np.zeros((k, 2))
    counts = np.zeros(k, np.int64)
    it = 0
    for it in range(1, n_iter + 1):
        changed = False
        for i in range(n):
            best = 1e300
            bj = 0
            for j in range(k):
                dx = xy[i, 0] - centres[j, 0]
                dy = xy[i, 1] - centres[j, 1]
                d = dx * dx + dy * dy
                if d < best:
                    best = d
                    bj = j
            if labels[i] != bj:
                labels[i] = bj
                changed = True
        if not changed:
            break
        sums[:] = 0.0
        counts[:] = 0
        for i in range(n):
            sums[labels[i], 0] += xy[i, 0]
            sums[labels[i], 1] += xy[i, 1]
            counts[labels[i]] += 1
        for j in range(k):
            if counts[j] > 0:
                centres[j, 0] = sums[j, 0] / counts[j]
                centres[j, 1] = sums[j, 1] / counts[j]
    return it


def kmeans_2d_reference(xy, centres, n_iter):
    xy = np.asarray(xy, np.float64)
    C = np.array(centres, np.float64)
    labels = np.full(xy.shape[0], -1, np.int32)
    for _ in range(n_iter):
        d = ((xy[:, None, :] - C[None, :, :]) ** 2).sum(axis=2)
        new = np.argmin(d, axis=1).astype(np.int32)
        if np.array_equal(new, labels):
            break
        labels = new
        for j in range(C.shape[0]):
            m = labels == j
            if m.any():
                C[j] = xy[m].mean(axis=0)
    return C, labels


# ------------------------------------------------------------ histograms
@njit(nogil=True, cache=True)
def landmark_histograms_kernel(words, clusters, hist, counts):
    """hist[c, w] = number of key-points of landmark c assigned to word w; counts[c]
    = key-points of landmark c. ``hist`` and ``counts`` are zeroed first."""
    hist[:] = 0.0
    counts[:] = 0.0
    for i in range(words.shape[0]):
        c = clusters[i]
        hist[c, words[i]] += 1.0
        counts[c] += 1.0


def landmark_histograms_reference(words, clusters, k, n_words):
    hist = np.zeros((k, n_words), np.float32)
    np.add.at(hist, (np.asarray(clusters), np.asarray(words)), 1.0)
    return hist, hist.sum(axis=1)


# ------------------------------------------------------------ vocabulary
def find_images(pattern: str, what: str) -> list[Path]:
    """Image files of a glob pattern or a folder (relative paths are tried from
    the working directory, then from the data root)."""
    from neurosim.data import data_root

    cands = [pattern]
    root = data_root(required=False)
    if root is not None and not Path(pattern).is_absolute():
        cands.append(str(root / pattern))
    for c in cands:
        p = Path(c)
        if p.is_dir():
            files = sorted(f for f in p.iterdir() if f.suffix.lower() in (".png", ".jpg", ".jpeg", ".bmp",
                                                                          ".pgm", ".tif", ".tiff"))
        else:
            files = sorted(Path(f) for f in glob.glob(c))
        if files:
            return files
    raise BuildError(f"{what}: templates '{pattern}' matches no image file (tried {', '.join(cands)}); "
                     f"give a folder or a glob pattern such as 'kitti_excerpts/*/image_l/00000*.png'")


def load_grey(path: Path, what: str) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("L"))
    except (OSError, UnidentifiedImageError) as e:
        raise BuildError(f"{path}: cannot read the template image for {what} ({e})") from None


def build_vocabulary(images, n_words: int, sift, seed: int = 0, n_iter: int = 30,
                     max_descriptors: int = 100_000, what: str = "vocabulary") -> np.ndarray:
    """The (n_words, 128) float32 vocabulary: k-means of the SIFT descriptors of
    ``images`` (arrays), subsampled to ``max_descriptors`` with the seed."""
    descs = [sift_features(sift, im)[1] for im in images]
    D = np.concatenate(descs) if descs else np.zeros((0, 128), np.float32)
    if D.shape[0] < n_words:
        raise BuildError(f"{what}: the template images give {D.shape[0]} SIFT descriptors, fewer "
                         f"than the {n_words} words asked for; add images or lower n_words")
    rng = np.random.default_rng(seed)
    if D.shape[0] > max_descriptors:
        D = D[np.sort(rng.choice(D.shape[0], max_descriptors, replace=False))]
    C, _ = kmeans(D, n_words, n_iter, rng)
    return C


# ----------------------------------------------------------------- group
@register_group("vision.sift_bow")
class SiftBagOfWords(Group):
    """SIFT bag-of-words natural landmarks (paper 001, section IV-B, IV-C).

    vocabulary  V = k-means_{n_words}(SIFT descriptors of the template images)
    word        w_i = argmin_w ‖d_i − V_w‖ for each key-point i of the image
    landmarks   C_1…C_k = k-means_k of the key-point positions (x_i, y_i)
    histogram   h_c[w] = #{i ∈ C_c : w_i = w},  centre (x̄_c, ȳ_c) of C_c

    ``../shared/papers/001_396ed065013e9bba.txt`` (vocabulary of 100 words, Fig. 3b;
    the number k of landmarks per image is not given: 10 is our default).
    Landmarks are output in increasing x (empty slots last, with count 0, when
    the image has fewer than k key-points). The vocabulary is built at build time
    from ``templates`` (a folder or glob; saved to ``vocabulary_file`` when that
    is given and does not exist yet) or loaded from ``vocabulary_file`` (.npy,
    (n_words, 128)); it is the group's state, so checkpoints carry it. k-means
    seeds (vocabulary and the per-image spatial clustering) come from ``seed``,
    so one image always gives the same landmarks. ``histogram`` "count" is the
    paper's; "l1" divides by the landmark's key-points, "max" by its largest bin.
    Needs OpenCV (``pip install neurosim[vision]``).
    """

    params = {
        "n_words": Param(100, int, low=2, doc="vocabulary size (k-means clusters of descriptors)"),
        "n_landmarks": Param(10, int, low=1, doc="spatial clusters (landmarks) per image"),
        "templates": Param(None, str, nullable=True,
                           doc="template images for the vocabulary: folder or glob (relative: cwd, then data root)"),
        "vocabulary_file": Param(None, str, nullable=True,
                                 doc=".npy vocabulary to load (or to save when built from templates)"),
        "n_features": Param(0, int, low=0, doc="SIFT key-points kept per image, strongest first (0 = all)"),
        "contrast_threshold": Param(0.04, float, low=0, doc="SIFT contrast threshold (Lowe/OpenCV default)"),
        "edge_threshold": Param(10.0, float, low=0, doc="SIFT edge threshold"),
        "sigma": Param(1.6, float, low=0, open_low=True, unit="px", doc="SIFT σ of the first octave"),
        "kmeans_iterations": Param(30, int, low=1, doc="Lloyd iterations of the vocabulary k-means"),
        "spatial_iterations": Param(20, int, low=1, doc="Lloyd iterations of the landmark clustering"),
        "max_descriptors": Param(100_000, int, low=1, doc="descriptors sampled for the vocabulary k-means"),
        "seed": Param(0, int, low=0, doc="seed of the k-means initialisations"),
        "histogram": Param("count", str, choices=("count", "l1", "max"), doc="landmark histogram normalisation"),
    }
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="number",
                            doc="grey image (H, W) or (H, W, 3); uint8 or float in [0, 1]")}
    outputs = {
        "histograms": Output("word histogram h_c of each landmark (k, n_words)", np.float32),
        "x": Output("x̄_c of each landmark's centre [px]", np.float32),
        "y": Output("ȳ_c of each landmark's centre [px]", np.float32),
        "count": Output("key-points of each landmark (0 = empty slot)", np.float32),
        "n_keypoints": Output("SIFT key-points in the image", np.int32),
    }
    state = ("vocabulary",)
    memory = "the visual vocabulary (k-means centres of SIFT descriptors), learned from images at build time"
    main_output = "histograms"
    parallel_safe = True      # OpenCV releases the GIL in detectAndCompute

    def setup(self, inputs):
        what = f"group '{self.name}' (vision.sift_bow)"
        cv2 = require_cv2(what)
        p = self.p
        self._sift = cv2.SIFT_create(nfeatures=p.n_features, contrastThreshold=p.contrast_threshold,
                                     edgeThreshold=p.edge_threshold, sigma=p.sigma)
        self.vocabulary = self._vocabulary(what)
        self._vocab_sq = np.einsum("ij,ij->i", self.vocabulary, self.vocabulary)
        k, n = p.n_landmarks, p.n_words
        self.shape = (k, n)
        return {"histograms": Port((k, n), np.float32), "x": Port((k,), np.float32),
                "y": Port((k,), np.float32), "count": Port((k,), np.float32),
                "n_keypoints": Port((1,), np.int32)}

    def _vocabulary(self, what) -> np.ndarray:
        p = self.p
        vfile = Path(p.vocabulary_file) if p.vocabulary_file else None
        if vfile is not None and vfile.exists():
            try:
                V = np.load(vfile, allow_pickle=False)
            except (OSError, ValueError) as e:
                raise BuildError(f"{vfile}: cannot read the vocabulary of {what} ({e})") from None
            if V.ndim != 2 or V.shape != (p.n_words, 128):
                raise BuildError(f"{vfile}: vocabulary of shape {V.shape}, expected ({p.n_words}, 128) "
                                 f"for n_words = {p.n_words} SIFT words")
            return np.ascontiguousarray(V, np.float32)
        if p.templates is None:
            if vfile is not None:
                raise BuildError(f"{vfile}: vocabulary file not found, and {what} has no 'templates' "
                                 f"to build it from")
            raise BuildError(f"{what}: give 'templates' (images to build the vocabulary from) or "
                             f"'vocabulary_file' (a saved (n_words, 128) .npy vocabulary)")
        images = [load_grey(f, what) for f in find_images(p.templates, what)]
        V = build_vocabulary(images, p.n_words, self._sift, p.seed, p.kmeans_iterations,
                             p.max_descriptors, what)
        if vfile is not None:
            vfile.parent.mkdir(parents=True, exist_ok=True)
            np.save(vfile, V)
        return V

    def set_state(self, state):
        super().set_state(state)
        self._vocab_sq = np.einsum("ij,ij->i", self.vocabulary, self.vocabulary)

    def step(self):
        xy, desc = sift_features(self._sift, self.x("image"))
        self.out["n_keypoints"][0] = xy.shape[0]
        landmarks(xy, desc, self.vocabulary, self.p.n_landmarks, self.p.spatial_iterations, self.p.seed,
                  self.out["histograms"], self.out["x"], self.out["y"], self.out["count"],
                  self._vocab_sq)
        self._normalise_histograms()

    def _normalise_histograms(self) -> None:
        """The ``histogram`` param: counts, or each landmark's histogram over its sum (l1) or max."""
        if self.p.histogram != "count":
            h = self.out["histograms"]
            den = h.sum(axis=1, keepdims=True) if self.p.histogram == "l1" else h.max(axis=1, keepdims=True)
            np.divide(h, den, out=h, where=den > 0)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((120, 160), dtype=np.float32)]}

    @classmethod
    def example_params(cls, tmp_path):
        # a random (n_words, 128) vocabulary: enough to exercise the contract
        vocab = np.random.default_rng(0).random((100, 128), dtype=np.float32) * 255
        path = Path(tmp_path) / "vocabulary.npy"
        np.save(path, vocab)
        return {"vocabulary_file": str(path)}


def landmarks(xy, desc, vocab, k, n_iter, seed, hist, x, y, count, vocab_sq=None, words=None) -> None:
    """Fill the landmark outputs of one image (see :class:`SiftBagOfWords`);
    ``words``: the key-points' words when already known (``desc``, ``vocab`` unused)."""
    hist[:] = 0.0
    x[:] = 0.0
    y[:] = 0.0
    count[:] = 0.0
    n = xy.shape[0]
    if n == 0:
        return
    if words is None:
        words = assign_words(desc, vocab, vocab_sq)
    kk = min(k, n)
    xy64 = np.asarray(xy, np.float64)
    centres = xy64[kmeans_pp_init(xy64, kk, np.random.default_rng(seed))].copy()
    labels = np.full(n, -1, np.int32)
    kmeans_2d_kernel(xy64, centres, n_iter, labels)
    h = np.zeros((kk, hist.shape[1]), np.float32)
    c = np.zeros(kk, np.float32)
    landmark_histograms_kernel(words, labels, h, c)
    sx = np.bincount(labels, weights=xy64[:, 0], minlength=kk)
    sy = np.bincount(labels, weights=xy64[:, 1], minlength=kk)
    cx = np.divide(sx, c, out=np.zeros(kk), where=c > 0)
    cy = np.divide(sy, c, out=np.zeros(kk), where=c > 0)
    # left to right, empty clusters last
    order = np.lexsort((cx, c == 0))
    hist[:kk] = h[order]
    x[:kk] = cx[order]
    y[:kk] = cy[order]
    count[:kk] = c[order]


__all__ = ["SiftBagOfWords", "require_cv2", "sift_features", "assign_words", "assign_words_reference",
           "kmeans", "kmeans_pp_init", "kmeans_2d_kernel", "kmeans_2d_reference",
           "landmark_histograms_kernel", "landmark_histograms_reference", "build_vocabulary",
           "landmarks", "to_uint8", "INSTALL_HINT"]
