"""``io.image_folder``: the images of a folder, in name order, as a source.

Images are decoded with Pillow to float32 in [0, 1]: 8-bit images ÷ 255, 16-bit
÷ 65 535; ``color: grey`` uses Pillow's ITU-R 601 luma (L = 0.299 R + 0.587 G +
0.114 B), ``rgb`` gives (H, W, 3). ``size: [h, w]`` resizes with Pillow's
bilinear filter (its support widens when shrinking, so shrinking is
antialiased). Names are sorted *naturally* (``img2`` before ``img10``).

All selected images are decoded at build time when they fit in ``preload_mb``
(then a truncated or corrupt file is reported before the run starts); otherwise
every header is read at build time (sizes checked), and one image is decoded per
step.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from PIL import Image, UnidentifiedImageError

from neurosim import BuildError, Output, Param, Port, SimulationError, register_group

from .base import SequenceSource
from .parsing import require_dir

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".pgm", ".ppm", ".bmp", ".tif", ".tiff")
#: Pillow modes decoded as one grey channel (8-bit, 16-bit, 32-bit int and float, bilevel)
GREY_MODES = ("L", "I;16", "I;16B", "I;16L", "I;16N", "I", "F", "1")


def natural_key(name: str):
    return [int(t) if t.isdigit() else t.lower() for t in re.split(r"(\d+)", name)]


def list_images(folder: str | Path, pattern: str = "*", what: str = "a folder of PNG/JPEG images") -> list[Path]:
    """The image files of ``folder`` matching ``pattern``, naturally sorted; a
    missing folder or one without images is a BuildError naming it."""
    d = require_dir(folder, what)
    files = [p for p in d.glob(pattern) if p.is_file() and p.suffix.lower() in IMAGE_SUFFIXES]
    if not files:
        raise BuildError(f"{d}: no image matches {pattern!r} (expected {what}; "
                         f"suffixes {', '.join(IMAGE_SUFFIXES)})")
    return sorted(files, key=lambda p: natural_key(p.name))


def _open(path: Path) -> Image.Image:
    try:
        return Image.open(path)
    except (UnidentifiedImageError, OSError, SyntaxError, ValueError) as e:
        raise BuildError(f"{path}: cannot read the image ({e}); expected a PNG/JPEG image") from None


def _to_float(im: Image.Image) -> np.ndarray:
    """Pillow image → float32 array in [0, 1], (H, W) or (H, W, C)."""
    if im.mode in ("I;16", "I;16B", "I;16L", "I;16N"):
        return np.asarray(im, np.float32) / 65535.0
    if im.mode == "I":
        a = np.asarray(im, np.float32)
        return a / (65535.0 if a.max() > 255 else 255.0)
    if im.mode == "F":
        return np.clip(np.asarray(im, np.float32), 0.0, 1.0)
    if im.mode == "1":
        im = im.convert("L")
    return np.asarray(im, np.float32) / 255.0


def decode_image(path: str | Path, color: str = "grey", size: tuple[int, int] | None = None) -> np.ndarray:
    """Decode one image to float32 in [0, 1]: (H, W) for ``grey``, (H, W, 3) for
    ``rgb``; ``size = (h, w)`` resizes. Any decoding failure (truncated file,
    not an image) is a BuildError naming the file."""
    path = Path(path)
    im = _open(path)
    try:
        im.load()
        if im.mode not in GREY_MODES and (color == "grey" or im.mode != "RGB"):
            # colour, palette or alpha images: luma for grey, RGB for rgb
            im = im.convert("L" if color == "grey" else "RGB")
        a = _to_float(im)
    except (OSError, SyntaxError, ValueError) as e:
        raise BuildError(f"{path}: cannot decode the image ({e}); expected a complete PNG/JPEG image "
                         f"(truncated file?)") from None
    if color == "rgb" and a.ndim == 2:
        a = np.repeat(a[:, :, None], 3, axis=2)
    if size is not None and a.shape[:2] != tuple(size):
        a = resize(a, size)
    return np.ascontiguousarray(a, np.float32)


def resize(a: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """Bilinear resize of a float image (each channel through Pillow's mode F)."""
    h, w = int(size[0]), int(size[1])
    if a.ndim == 2:
        im = Image.fromarray(np.ascontiguousarray(a, np.float32))
        return np.asarray(im.resize((w, h), Image.BILINEAR), np.float32)
    return np.stack([resize(a[:, :, c], size) for c in range(a.shape[2])], axis=2)


def header_size(path: Path) -> tuple[int, int]:
    """(height, width) from the image header, without decoding."""
    im = _open(path)
    w, h = im.size
    im.close()
    return h, w


class ImageSequence:
    """A list of image files decoded to one shape: preloaded into one array, or
    decoded on demand. Shared by the folder, KITTI and Nordland sources."""

    def __init__(self, files: list[Path], color: str, size, preload: bool | None, preload_mb: float):
        self.files = list(files)
        self.color = color
        self.size = tuple(size) if size is not None else None
        h0, w0 = header_size(self.files[0])
        if self.size is None:
            for f in self.files[1:]:
                hw = header_size(f)
                if hw != (h0, w0):
                    raise BuildError(f"{f}: image is {hw[1]}×{hw[0]} px but {self.files[0].name} is "
                                     f"{w0}×{h0} (expected one size in the sequence; give `size:` to resize)")
            h, w = h0, w0
        else:
            h, w = self.size
        self.shape = (h, w) if color == "grey" else (h, w, 3)
        nbytes = len(self.files) * int(np.prod(self.shape)) * 4
        self.preloaded = bool(preload) if preload is not None else nbytes <= preload_mb * 2**20
        if self.preloaded:
            self.frames = np.empty((len(self.files),) + self.shape, np.float32)
            for k, f in enumerate(self.files):
                self.frames[k] = self._decode(f)
        else:
            self.frames = None
            # decode the first and the last now so a broken sequence fails at build time
            self._decode(self.files[0])
            self._decode(self.files[-1])

    def _decode(self, f: Path) -> np.ndarray:
        a = decode_image(f, self.color, self.size)
        if a.shape != self.shape:
            raise BuildError(f"{f}: image decodes to shape {a.shape}, expected {self.shape} "
                             f"(the size of the first image; give `size:` to resize)")
        return a

    def __len__(self):
        return len(self.files)

    def read_into(self, k: int, out: np.ndarray) -> None:
        if self.frames is not None:
            out[...] = self.frames[k]
            return
        try:
            out[...] = self._decode(self.files[k])
        except BuildError as e:
            raise SimulationError(str(e)) from None


IMAGE_PARAMS = {
    "color": Param("grey", str, choices=("grey", "rgb"), doc="grey (H, W) or rgb (H, W, 3) output"),
    "size": Param(None, list, item=int, length=2, nullable=True, unit="px",
                  doc="[height, width] to resize every image to (null: native size)"),
    "preload": Param(None, bool, nullable=True,
                     doc="decode every selected image at build time (null: when they fit in preload_mb)"),
    "preload_mb": Param(512.0, float, low=0, unit="MiB", doc="memory budget used when preload is null"),
}


@register_group("io.image_folder")
class ImageFolder(SequenceSource):
    """A folder of images, in natural name order, one per step.

        image_k = decode(file_k) / (2^bits − 1), grey L = 0.299 R + 0.587 G + 0.114 B,
        bilinearly resized to ``size``;  timestamp_k = k / fps

    Outputs: ``image`` float32 in [0, 1] ((H, W) grey or (H, W, 3) RGB),
    ``timestamp`` [k / fps] s (or the index when ``fps`` is null), ``index`` [k].
    Selection by ``range`` (0-based indices in name order, stop exclusive) and
    ``every``."""

    params = {
        "path": Param(doc="folder holding the images", type=str),
        "pattern": Param("*", str, doc="glob pattern of the file names inside the folder"),
        **IMAGE_PARAMS,
        "fps": Param(None, float, low=0, open_low=True, nullable=True, unit="1/s",
                     doc="frame rate for the timestamp output (null: timestamp = index)"),
        **SequenceSource.params,
    }
    outputs = {
        "image": Output("image in [0, 1], (H, W) grey or (H, W, 3) RGB", np.float32),
        "timestamp": Output("s (index / fps; the index when `fps` is null)", np.float64),
        "index": Output("index k of the image in name order", np.int64),
    }
    main_output = "image"

    def setup(self, inputs):
        files = list_images(self.p.path, self.p.pattern)
        idx = self._select(len(files))
        self.images = ImageSequence([files[i] for i in idx], self.p.color, self.p.size,
                                    self.p.preload, self.p.preload_mb)
        self.shape = self.images.shape
        fps = self.p.fps
        self._columns = {
            "timestamp": (idx / fps if fps else idx.astype(np.float64))[:, None],
            "index": idx[:, None],
        }
        return {"image": Port(self.images.shape, np.float32),
                "timestamp": Port((1,), np.float64),
                "index": Port((1,), np.int64)}

    def emit(self, k):
        self.images.read_into(k, self.out["image"])

    @classmethod
    def example_size(cls):
        return None

    @classmethod
    def example_params(cls, tmp_path) -> dict:
        folder = Path(tmp_path) / "example_images"
        folder.mkdir(parents=True, exist_ok=True)
        rng = np.random.default_rng(0)
        for k in range(5):
            Image.fromarray((rng.random((24, 32)) * 255).astype(np.uint8)).save(folder / f"{k:03d}.png")
        return {"path": str(folder)}
