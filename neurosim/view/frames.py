"""Binary frames of the live view: what the page draws, downsampled to its
canvas on the server, as bytes (never JSON arrays of floats).

One WebSocket message holds one snapshot's frames (little-endian)::

    message: "NSV1", i32 step (−1: before the first), f64 t_ms (wall clock of the step's end, ms since
             the epoch), u32 seq, u16 frames, u16 flags (1: a step of the
             history, not the newest; 2: the weights onto one neuron)
    frame:   u16 key bytes, u8 kind, u8 reserved, u16 rows, u16 cols,
             u32 depth (the third axis' length, 0 if none), f32 lo, f32 hi,
             key (UTF-8, padded to 4 bytes), data (padded to 4 bytes)

``kind`` 0: ``rows × cols`` u8 levels, value = lo + level/255 · (hi − lo);
``kind`` 1: ``cols`` f32 values (a small vector, drawn as lines over time).

Downsampling keeps each block's value of largest magnitude (a single active,
or inhibited, cell stays visible at any zoom); a 3-D output is shown as its maximum over the last axis, or as one slice
of it; a 1-D output of more than ``SMALL`` values as one row of bars; values
that are not finite are drawn at ``lo``.
"""
from __future__ import annotations

import struct

import numpy as np
from numba import njit

MAGIC = b"NSV1"
SMALL = 16            # a vector this short is sent exactly (a pose, a few motor values)
_MSG = struct.Struct("<4sidIHH")
_FRAME = struct.Struct("<HBBHHIff")


def _pad(b: bytes) -> bytes:
    return b + b"\0" * (-len(b) % 4)


@njit(nogil=True, cache=True)
def _pool_kernel(a, fy, fx, out):
    """out[r, c] = the value of largest magnitude in block (r, c) of ``a`` (fy × fx
    cells; NaN cells ignored, NaN where a block has only them)."""
    H, W = a.shape
    R, C = out.shape
    for r in range(R):
        y1 = min(H, (r + 1) * fy)
        for c in range(C):
            x1 = min(W, (c + 1) * fx)
            hi, lo = -np.inf, np.inf
            for y in range(r * fy, y1):
                for x in range(c * fx, x1):
                    v = a[y, x]
                    if v > hi:
                        hi = v
                    if v < lo:
                        lo = v
            if hi < lo:
                out[r, c] = np.nan
            elif hi >= -lo:
                out[r, c] = hi
            else:
                out[r, c] = lo


@njit(nogil=True, cache=True)
def _levels_kernel(a, q):
    """(lo, hi) over the finite values of ``a`` (2-D float32), and ``q`` the
    levels 0…255 of every value between them (not finite: 0)."""
    lo, hi = np.inf, -np.inf
    for v in a.ravel():
        if np.isfinite(v):
            if v < lo:
                lo = v
            if v > hi:
                hi = v
    if not hi >= lo:
        lo = hi = 0.0
    scale = 255.0 / (hi - lo) if hi > lo else 0.0
    flat = q.ravel()
    i = 0
    for v in a.ravel():
        flat[i] = np.uint8(min(255.0, (v - lo) * scale + 0.5)) if np.isfinite(v) and v > lo else 0
        i += 1
    return lo, hi


def _pool(a: np.ndarray, rows: int, cols: int) -> np.ndarray:
    """``a`` (2-D float32) reduced to at most ``rows × cols``: each block by its
    value of largest magnitude (a single active — or inhibited — cell stays visible)."""
    fy, fx = -(-a.shape[0] // rows), -(-a.shape[1] // cols)
    if fy == 1 and fx == 1:
        return a
    out = np.empty((-(-a.shape[0] // fy), -(-a.shape[1] // fx)), np.float32)
    _pool_kernel(a, fy, fx, out)
    return out


def display_array(a: np.ndarray, rows: int, cols: int, slice_: int = -1) -> tuple[int, np.ndarray, int]:
    """(kind, 2-D or 1-D float32 array to send, depth) of an output for a canvas
    of ``rows × cols``; ``slice_`` picks a plane of a 3-D output (−1: the max)."""
    a = np.asarray(a)
    if a.dtype == bool:
        a = a.view(np.uint8)
    if a.ndim == 0 or (a.ndim == 1 and a.size <= SMALL):
        return 1, a.astype(np.float32).reshape(-1), 0
    depth = 0
    if a.ndim == 1:
        a = a.reshape(1, -1)
    elif a.ndim == 3:
        depth = a.shape[2]
        a = a[:, :, slice_] if 0 <= slice_ < depth else a.max(axis=2)
    elif a.ndim > 3:
        a = a.reshape(a.shape[0], -1)
    return 0, _pool(a.astype(np.float32, copy=False), rows, cols), depth


def _levels(a: np.ndarray) -> tuple[float, float, bytes]:
    q = np.empty(a.shape, np.uint8)
    lo, hi = _levels_kernel(np.ascontiguousarray(a, np.float32), q)
    return float(lo), float(hi), q.tobytes()


def encode_frames(snap, subscriptions: dict[str, dict], flags: int | None = None) -> bytes:
    """One message of ``snap``'s arrays for the keys the page shows (``{key:
    {"w", "h", "slice"}}``); keys the snapshot does not hold are left out.
    ``flags``: 1 a step of the history, 2 the weights onto a neuron (default:
    from ``snap.past``)."""
    parts = []
    for key, want in subscriptions.items():
        a = snap.arrays.get(key)
        if a is None:
            continue
        kind, d, depth = display_array(a, want["h"], want["w"], want.get("slice", -1))
        if kind == 1:
            ok = np.isfinite(d)
            lo = float(d[ok].min()) if ok.any() else 0.0
            hi = float(d[ok].max()) if ok.any() else 0.0
            data, rows, cols = np.where(ok, d, lo).astype("<f4").tobytes(), 1, d.size
        else:
            lo, hi, data = _levels(d)
            rows, cols = d.shape
        k = key.encode()
        parts.append(_FRAME.pack(len(k), kind, 0, rows, cols, depth, lo, hi) + _pad(k) + _pad(data))
    head = _MSG.pack(MAGIC, snap.step, snap.t_ms, snap.seq & 0xFFFFFFFF, len(parts),
                     (1 if snap.past else 0) if flags is None else flags)
    return head + b"".join(parts)


def decode_frames(buf: bytes) -> dict:
    """The inverse of :func:`encode_frames` (tests and the benchmark)."""
    magic, step, t_ms, seq, n, flags = _MSG.unpack_from(buf, 0)
    if magic != MAGIC:
        raise ValueError("not a view message")
    off, frames = _MSG.size, {}
    for _ in range(n):
        klen, kind, _r, rows, cols, depth, lo, hi = _FRAME.unpack_from(buf, off)
        off += _FRAME.size
        key = buf[off:off + klen].decode()
        off += klen + (-klen % 4)
        if kind == 1:
            nbytes = 4 * cols
            data = np.frombuffer(buf, "<f4", cols, off).copy()
        else:
            nbytes = rows * cols
            levels = np.frombuffer(buf, np.uint8, nbytes, off).reshape(rows, cols)
            data = lo + levels.astype(np.float32) * ((hi - lo) / 255.0)
        off += nbytes + (-nbytes % 4)
        frames[key] = {"kind": kind, "rows": rows, "cols": cols, "depth": depth, "lo": lo, "hi": hi,
                       "data": data}
    return {"step": step, "t_ms": t_ms, "seq": seq, "past": bool(flags & 1), "weights": bool(flags & 2),
            "frames": frames}
