"""The wire format as the receiving side checks it: the fast header comparison of
``Inbox.parse`` must accept exactly what ``decode`` accepts."""
import struct

import numpy as np
import pytest

from neurosim.transport import Encoder, Inbox, decode


def _box(dtype=np.float32, shape=(2, 4)):
    return Inbox("neurosim/t/run/g/out", dtype, shape)


def test_parse_reads_step_iteration_and_data():
    a = np.arange(8, dtype=np.float32).reshape(2, 4)
    payload = bytes(Encoder(a).encode(41, 3))
    step, it, data = _box().parse(payload)
    assert (step, it) == (41, 3)
    assert data.shape == (2, 4) and np.array_equal(data, a)
    assert decode(payload, np.float32, (2, 4))[:2] == (41, 3)


@pytest.mark.parametrize("what", ["magic", "version", "dtype", "shape", "truncated", "oversized", "empty-ish"])
def test_parse_drops_what_decode_refuses(what):
    a = np.zeros((2, 4), np.float32)
    p = bytearray(Encoder(a).encode(7))
    if what == "magic":
        p[0:4] = b"XXXX"
    elif what == "version":
        p[4] = 2
    elif what == "dtype":            # int32 has the same item size: only the code tells
        p[5] = 4
    elif what == "shape":            # (4, 2): same byte count, other shape
        struct.pack_into("<2q", p, 20, 4, 2)
    elif what == "truncated":
        p = p[:-4]
    elif what == "oversized":
        p = p + b"x" * 100
    elif what == "empty-ish":
        p = p[:10]
    box = _box()
    assert box.parse(bytes(p)) is None
    assert box.dropped == 1 and box.received == 0
    with pytest.raises(ValueError):
        decode(bytes(p), np.float32, (2, 4))


def test_parse_of_a_zero_dimensional_output():
    a = np.array(3.5, dtype=np.float64)
    box = _box(np.float64, ())
    step, it, data = box.parse(bytes(Encoder(a).encode(2)))
    assert step == 2 and data.shape == () and float(data) == 3.5
