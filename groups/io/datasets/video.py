"""``io.video``: the frames of a video file (anything imageio can read) as a source.

imageio picks the backend from the file: animated GIF/PNG/multi-page TIFF through
Pillow (always installed), MP4/AVI/MKV… through its ``pyav`` or ``ffmpeg``
plugins (``pip install imageio[pyav]``); a file no installed backend can open is
a BuildError saying which extra to install. Frames become float32 in [0, 1]
exactly as in :mod:`.image_folder` (grey = ITU-R 601 luma, optional bilinear
resize). The frame count is read at build time and the first and last selected
frames are decoded then, so a truncated video fails before the run; with
``preload`` every selected frame is decoded at build time.
"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from PIL import Image

from neurosim import BuildError, Output, Param, Port, SimulationError, register_group

from .base import SequenceSource
from .image_folder import IMAGE_PARAMS, _to_float, resize
from .parsing import require_file


def _imageio():
    import imageio.v3 as iio  # imported here: only this loader needs it
    return iio


def _as_float(frame: np.ndarray, color: str, size) -> np.ndarray:
    a = np.asarray(frame)
    if a.dtype == np.uint8:
        f = a.astype(np.float32) / 255.0
    elif a.dtype == np.uint16:
        f = a.astype(np.float32) / 65535.0
    elif a.dtype.kind == "f":
        f = np.clip(a.astype(np.float32), 0.0, 1.0)
    else:
        f = _to_float(Image.fromarray(a))
    if f.ndim == 3 and f.shape[2] == 4:
        f = f[:, :, :3]                   # drop alpha
    if color == "grey" and f.ndim == 3:
        f = f @ np.array([0.299, 0.587, 0.114], np.float32)
    elif color == "rgb" and f.ndim == 2:
        f = np.repeat(f[:, :, None], 3, axis=2)
    if size is not None and f.shape[:2] != tuple(size):
        f = resize(f, size)
    return np.ascontiguousarray(f, np.float32)


class VideoReader:
    """Random access to the frames of a video through one open imageio handle."""

    def __init__(self, path: Path, plugin: str | None):
        iio = _imageio()
        self.path = path
        try:
            with warnings.catch_warnings():  # imageio's probing of legacy plugins is noise here
                warnings.simplefilter("ignore", DeprecationWarning)
                self.handle = iio.imopen(path, "r", plugin=plugin) if plugin else iio.imopen(path, "r")
        except Exception as e:  # imageio raises OSError/ValueError, plugins anything
            msg = (str(e).splitlines() or [type(e).__name__])[0]
            raise BuildError(f"{path}: cannot open the video ({msg}); expected a video imageio can read "
                             f"(MP4 and other codecs need `pip install imageio[pyav]`)") from None
        # decoders raise anything (IndexError, struct.error, …) on a corrupt file: every
        # failure while counting frames is reported as this file's fault
        try:
            props = self.handle.properties(index=None)
            n = props.n_images if props.is_batch else 1
            if not n:          # some backends cannot tell the count without decoding
                n = sum(1 for _ in self.handle.iter())
        except Exception as e:
            raise BuildError(f"{path}: cannot decode the video ({type(e).__name__}: {e}); expected a complete "
                             f"video file (truncated?)") from None
        self.n = int(n)
        try:
            self.meta = dict(self.handle.metadata(index=None) or {})
        except Exception:
            self.meta = {}

    def fps(self) -> float | None:
        if self.meta.get("fps"):
            return float(self.meta["fps"])
        if self.meta.get("duration"):          # GIF/APNG: ms per frame
            return 1000.0 / float(self.meta["duration"])
        return None

    def read(self, k: int) -> np.ndarray:
        try:
            return self.handle.read(index=int(k))
        except Exception as e:  # any decoder failure is the file's (see __init__)
            raise BuildError(f"{self.path}: cannot decode frame {k} of {self.n} ({type(e).__name__}: {e}); "
                             f"expected a complete video (truncated file?)") from None


@register_group("io.video")
class Video(SequenceSource):
    """The frames of a video file, one per step.

        image_k = frame_k / (2^bits − 1), grey L = 0.299 R + 0.587 G + 0.114 B,
        bilinearly resized to ``size``;  timestamp_k = k / fps

    Outputs: ``image`` float32 in [0, 1] ((H, W) grey or (H, W, 3) RGB),
    ``timestamp`` [k / fps] s (fps from the file, the ``fps`` param, or 1),
    ``index`` [k] (frame number in the file)."""

    params = {
        "path": Param(doc="video file (GIF always; MP4/AVI/MKV with imageio[pyav] or imageio[ffmpeg])",
                      type=str),
        "plugin": Param(None, str, nullable=True, doc="imageio plugin to use (null: imageio chooses)"),
        **IMAGE_PARAMS,
        "fps": Param(None, float, low=0, open_low=True, nullable=True, unit="1/s",
                     doc="frame rate for the timestamp (null: from the file)"),
        **SequenceSource.params,
    }
    outputs = {
        "image": Output("frame in [0, 1], (H, W) grey or (H, W, 3) RGB", np.float32),
        "timestamp": Output("k / fps s (fps from the file, the `fps` param, or 1)", np.float64),
        "index": Output("frame number k in the file", np.int64),
    }
    main_output = "image"

    def setup(self, inputs):
        path = require_file(self.p.path, "a video file")
        self.reader = VideoReader(path, self.p.plugin)
        idx = self._select(self.reader.n)
        self._idx = idx
        first = _as_float(self.reader.read(idx[0]), self.p.color, self.p.size)
        last = _as_float(self.reader.read(idx[-1]), self.p.color, self.p.size)
        if first.shape != last.shape:
            raise BuildError(f"{path}: frame {idx[-1]} has shape {last.shape}, frame {idx[0]} {first.shape} "
                             f"(expected one frame size; give `size:`)")
        self.frame_shape = first.shape
        nbytes = len(idx) * first.size * 4
        preload = self.p.preload if self.p.preload is not None else nbytes <= self.p.preload_mb * 2**20
        self.frames = None
        if preload:
            self.frames = np.empty((len(idx),) + first.shape, np.float32)
            for j, i in enumerate(idx):
                self.frames[j] = self._frame(i)
        fps = self.p.fps or self.reader.fps() or 1.0
        self._columns = {"timestamp": (idx / fps)[:, None], "index": idx[:, None]}
        return {"image": Port(first.shape, np.float32),
                "timestamp": Port((1,), np.float64),
                "index": Port((1,), np.int64)}

    def _frame(self, i: int) -> np.ndarray:
        f = _as_float(self.reader.read(i), self.p.color, self.p.size)
        if f.shape != self.frame_shape:
            raise BuildError(f"{self.reader.path}: frame {i} has shape {f.shape}, expected {self.frame_shape}")
        return f

    def emit(self, k):
        if self.frames is not None:
            self.out["image"][...] = self.frames[k]
            return
        try:
            self.out["image"][...] = self._frame(self._idx[k])
        except BuildError as e:
            raise SimulationError(str(e)) from None

    @classmethod
    def example_size(cls):
        return None

    @classmethod
    def example_params(cls, tmp_path) -> dict:
        path = Path(tmp_path) / "example_video.gif"
        frames = (np.random.default_rng(0).random((5, 24, 32, 3)) * 255).astype(np.uint8)
        _imageio().imwrite(path, frames, duration=100, loop=0)
        return {"path": str(path)}
