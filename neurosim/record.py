"""Recordings streamed to ``.npy`` in chunks, so memory stays flat on long runs.

Each recorded output gets one ``.npy`` file of shape (steps, *output_shape). The
file is written chunk by chunk and its header is rewritten after every chunk
with the count so far, so a run that is killed leaves a valid file holding every
flushed step. ``np.load(..., allow_pickle=False)`` reads it; so does
``mmap_mode='r'`` for long runs.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from .errors import BuildError

_HEADER_LEN = 256  # fixed, so the header can be rewritten in place as the count grows
_MAGIC = b"\x93NUMPY\x01\x00"


def _header(dtype: np.dtype, shape: tuple[int, ...]) -> bytes:
    d = {"descr": np.lib.format.dtype_to_descr(dtype), "fortran_order": False, "shape": tuple(shape)}
    text = repr(d).encode("latin1")
    pad = _HEADER_LEN - len(_MAGIC) - 2 - len(text) - 1
    if pad < 0:
        raise BuildError(f"recorded array shape {shape} too large for the header")
    body = text + b" " * pad + b"\n"
    return _MAGIC + len(body).to_bytes(2, "little") + body


class NpyStream:
    """Append-only ``.npy`` file of fixed item shape; buffered by ``chunk`` steps."""

    def __init__(self, path: Path, shape: tuple[int, ...], dtype, chunk: int = 1024):
        self.path = Path(path)
        self.shape = tuple(shape)
        self.dtype = np.dtype(dtype)
        item_bytes = max(1, int(np.prod(self.shape, dtype=np.int64)) * self.dtype.itemsize)
        # at least 1 step, at most ~8 MB of buffer per stream
        self.chunk = int(max(1, min(chunk, 8_000_000 // item_bytes)))
        self.buf = np.zeros((self.chunk, *self.shape), self.dtype)
        self.fill = 0
        self.count = 0
        self.fh = open(self.path, "wb")
        self.fh.write(_header(self.dtype, (0, *self.shape)))

    def append(self, a: np.ndarray) -> None:
        self.buf[self.fill] = a
        self.fill += 1
        if self.fill == self.chunk:
            self.flush()

    def flush(self) -> None:
        if self.fill:
            self.fh.write(self.buf[:self.fill].tobytes())
            self.count += self.fill
            self.fill = 0
            self.fh.seek(0)
            self.fh.write(_header(self.dtype, (self.count, *self.shape)))
            self.fh.seek(0, 2)
            self.fh.flush()

    def close(self) -> None:
        if self.fh is not None:
            self.flush()
            self.fh.close()
            self.fh = None

    @property
    def bytes_written(self) -> int:
        return (self.count + self.fill) * int(np.prod(self.shape, dtype=np.int64)) * self.dtype.itemsize


class Recorder:
    """Records chosen outputs every ``every`` steps into ``out_dir``."""

    def __init__(self, out_dir: Path, items: list[tuple[str, object, int]], chunk: int = 1024):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.items = []
        for key, array, every in items:
            # an array is read as it is at each recorded step; a function is asked
            # for it (a state array that a group may reallocate)
            first = np.asarray(array() if callable(array) else array)
            stream = NpyStream(self.out_dir / f"{key}.npy", first.shape, first.dtype, chunk)
            steps = NpyStream(self.out_dir / f"{key}.steps.npy", (), np.int64, chunk) if every > 1 else None
            self.items.append((key, array, every, stream, steps))

    def record(self, step: int) -> None:
        for _key, array, every, stream, steps in self.items:
            if step % every == 0:
                stream.append(array() if callable(array) else array)
                if steps is not None:
                    steps.append(np.int64(step))

    def close(self) -> dict:
        info = {}
        for key, array, every, stream, steps in self.items:
            stream.close()
            if steps is not None:
                steps.close()
            info[key] = {"file": stream.path.name, "shape": [stream.count, *stream.shape],
                         "dtype": str(stream.dtype), "every": every}
        return info

    @property
    def bytes_written(self) -> int:
        return sum(s.bytes_written for *_x, s, _st in self.items)


def load_recording(run_dir: str | Path, key: str, mmap: bool = False) -> np.ndarray:
    """Load one recorded output of a run directory (never unpickles)."""
    path = Path(run_dir) / f"{key}.npy"
    if not path.exists():
        avail = sorted(p.stem for p in Path(run_dir).glob("*.npy") if not p.stem.endswith(".steps"))
        raise BuildError(f"{path}: no recording '{key}' (recorded: {', '.join(avail) or 'none'})")
    try:
        return np.load(path, mmap_mode="r" if mmap else None, allow_pickle=False)
    except (ValueError, OSError) as e:
        raise BuildError(f"{path}: not a readable recording ({e})") from None


def read_manifest(run_dir: str | Path) -> dict:
    path = Path(run_dir) / "manifest.json"
    try:
        return json.loads(path.read_text())
    except FileNotFoundError:
        raise BuildError(f"{path}: not found (is {run_dir} a run directory of `neurosim run --out`?)") from None
    except json.JSONDecodeError as e:
        raise BuildError(f"{path}:{e.lineno}: not valid JSON ({e.msg})") from None


