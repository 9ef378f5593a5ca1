"""The wire format as the receiving side checks it: the fast header comparison of
``Inbox.parse`` must accept exactly what ``decode`` accepts, and no byte string
from the wire makes either raise anything but a counted drop."""
import struct

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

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


def test_a_header_without_its_shape_field_is_a_counted_drop():
    """20 bytes: a valid header that says ndim 1, and no shape field after it (it
    crashed a node with struct.error)."""
    head = struct.pack("<4sBBBxqi", b"NSIM", 1, 0, 1, 5, 0)
    magic = Encoder(np.zeros(1, np.float32)).encode(0)[:4]
    head = bytes(magic) + head[4:]
    box = _box(np.float32, (3,))
    assert box.parse(head) is None and box.dropped == 1
    with pytest.raises(ValueError, match="shorter than the header"):
        decode(head, np.float32, (3,))


@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=200))
def test_no_byte_string_escapes_parse(payload):
    box = _box()
    msg = box.parse(payload)
    assert msg is None or msg[2].shape == (2, 4)
    assert box.dropped + box.received == 1


@pytest.mark.slow
@settings(max_examples=400, deadline=None)
@given(st.lists(st.tuples(st.integers(0, 60), st.integers(0, 255)), max_size=6), st.integers(0, 60))
def test_mutated_messages_are_decoded_or_dropped(flips, cut):
    """A real message with bytes changed and its tail cut: parse returns a message
    of the expected shape or counts a drop; decode raises only ValueError."""
    p = bytearray(Encoder(np.arange(8, dtype=np.float32).reshape(2, 4)).encode(9, 1))
    for i, v in flips:
        p[i % len(p)] = v
    p = bytes(p[:len(p) - cut])
    box = _box()
    msg = box.parse(p)
    assert msg is None or msg[2].shape == (2, 4)
    try:
        decode(p, np.float32, (2, 4))
    except ValueError:
        pass
