"""Benchmarks of the second half of the vision front end: PCNN time matrix,
RatSLAM template / scanline odometry, sLSBH, SIFT bag of words.

``run(quick=False) -> dict`` of ms/frame per group at realistic sizes (Nordland
64×32, 160×120, KITTI 1241×376), on real frames when the shared data is there
(synthetic frames otherwise, reported under ``data``), with the key
``pcnn_fps_160x120`` (50 iterations; target ≥ 300; the PCNN also at 640×480,
where the issue quotes ~1 s/frame for the PyPI implementations). Each figure is the median
over repeats of one group ``step()`` after a warm-up call (numba compile
excluded). Run: ``python tools/bench_vision_b.py [--quick]``.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from neurosim.data import data_root  # noqa: E402
from neurosim.testing import make_group  # noqa: E402


def _group(cls, params, inputs):
    """A group built and bound to ``inputs`` outside the runtime."""
    return make_group(cls, params, inputs)


def _ms(fn, repeats: int) -> float:
    fn()                                               # warm-up: numba compile, caches
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times) * 1e3)


def _frames() -> tuple[dict[str, np.ndarray], str]:
    """Nordland 64×32, 160×120 (a KITTI frame resized) and KITTI 1241×376, uint8."""
    root = data_root(required=False)
    nord = root / "nordland" / "summer" / "images-05000.png" if root else None
    kit = root / "kitti_excerpts" / "kitti_fx718_seq_first51" / "image_l" / "000010.png" if root else None
    if nord is not None and nord.exists() and kit.exists():
        from PIL import Image
        with Image.open(nord) as im:
            n = np.asarray(im.convert("L"))
        with Image.open(kit) as im:
            k = np.asarray(im.convert("L"))
            s = np.asarray(im.convert("L").resize((160, 120), Image.BILINEAR))
            v = np.asarray(im.convert("L").resize((640, 480), Image.BILINEAR))
        return {"64x32": n, "160x120": s, "640x480": v, "1241x376": k}, "real"
    rng = np.random.default_rng(0)
    return ({"64x32": rng.integers(0, 256, (32, 64), np.uint8),
             "160x120": rng.integers(0, 256, (120, 160), np.uint8),
             "640x480": rng.integers(0, 256, (480, 640), np.uint8),
             "1241x376": rng.integers(0, 256, (376, 1241), np.uint8)}, "synthetic")


def run(quick: bool = False) -> dict:
    from groups.vision.pcnn import PCNNTimeMatrix
    from groups.vision.slsbh import SLSBH
    from groups.vision.templates import ScanlineOdometry, ViewTemplate

    frames, kind = _frames()
    rep = 5 if quick else 30
    res: dict = {"data": kind}

    for size, img in frames.items():
        g = _group(PCNNTimeMatrix, {"n_max": 50}, {"image": [img]})
        r = max(3, rep // 5) if size in ("640x480", "1241x376") else rep
        res[f"pcnn_ms_{size}"] = _ms(g.step, r)
        res[f"pcnn_iterations_{size}"] = int(g.out["iterations"][0])
    res["pcnn_fps_160x120"] = 1e3 / res["pcnn_ms_160x120"]

    for size, img in frames.items():
        if size == "640x480":
            continue
        g = _group(ViewTemplate, {}, {"image": [img]})      # 60×10 template, patch radius 2
        res[f"template_ms_{size}"] = _ms(g.step, rep)
        g = _group(ScanlineOdometry, {}, {"image": [img]})
        g.step()
        res[f"scanline_odometry_ms_{size}"] = _ms(g.step, rep)

    desc = frames["64x32"].astype(np.float32)               # the raw Nordland frame, d = 2048
    g = _group(SLSBH, {"m": 1024}, {"descriptor": [desc]})
    res["slsbh_ms_2048d_m1024"] = _ms(g.step, rep)
    tmpl = np.random.default_rng(0).random((10, 60)).astype(np.float32)
    g = _group(SLSBH, {"m": 1024}, {"descriptor": [tmpl]})
    res["slsbh_ms_600d_m1024"] = _ms(g.step, rep)

    try:
        import cv2  # noqa: F401
    except ImportError:
        res["sift_bow"] = "skipped: OpenCV missing (pip install neurosim[vision])"
        return res
    import tempfile

    from groups.vision.sift_bow import SiftBagOfWords, build_vocabulary
    sift = cv2.SIFT_create()
    t0 = time.perf_counter()
    vocab = build_vocabulary([frames["1241x376"], frames["160x120"]], 100, sift, seed=0)
    res["sift_vocabulary_s_2_frames_100_words"] = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as tmp:
        vfile = Path(tmp) / "vocab.npy"
        np.save(vfile, vocab)
        for size in ("160x120", "1241x376"):
            g = _group(SiftBagOfWords, {"vocabulary_file": str(vfile)}, {"image": [frames[size]]})
            res[f"sift_bow_ms_{size}"] = _ms(g.step, max(3, rep // 5))
            res[f"sift_bow_keypoints_{size}"] = int(g.out["n_keypoints"][0])
    return res


if __name__ == "__main__":
    print(json.dumps(run(quick="--quick" in sys.argv), indent=2))
