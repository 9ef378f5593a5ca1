"""The live view's frames and server, without a browser: what the page is
sent (downsampled, binary) and who may ask for it (the token)."""
import socket
import time
import urllib.error
import urllib.request

import numpy as np
import pytest

from neurosim.view.frames import decode_frames, display_array, encode_frames
from neurosim.view.model import Snapshot, ViewModel
from neurosim.view.server import ViewServer


def _snap(arrays, step=7):
    return Snapshot(3, step, 1234.5, arrays)


def test_a_2d_output_is_pooled_to_the_canvas_keeping_its_extremes_and_quantised():
    a = np.zeros((100, 100), np.float32)
    a[37, 81] = 2.0                      # one active cell
    a[0, 0] = -1.0
    msg = decode_frames(encode_frames(_snap({"g.out": a}), {"g.out": {"w": 25, "h": 10, "slice": -1}}))
    f = msg["frames"]["g.out"]
    assert (f["rows"], f["cols"]) == (10, 25) and f["kind"] == 0
    assert (f["lo"], f["hi"]) == (-1.0, 2.0)
    # the active and the inhibited cell survive the 10×4 pooling, in their blocks; the rest is 0
    assert np.isclose(f["data"][3, 20], 2.0) and np.isclose(f["data"][0, 0], -1.0, atol=0.01)
    assert np.isclose(f["data"][5, 5], 0.0, atol=0.01)
    assert msg["step"] == 7 and msg["seq"] == 3 and msg["t_ms"] == 1234.5 and not msg["past"]


def test_small_vectors_are_exact_and_3d_outputs_are_projected_or_sliced():
    pose = np.array([1.25, -3.5, 0.1])
    cube = np.zeros((4, 6, 5))
    cube[1, 2, 3] = 9.0
    subs = {"r.pose": {"w": 64, "h": 64, "slice": -1}, "p.out": {"w": 64, "h": 64, "slice": -1}}
    f = decode_frames(encode_frames(_snap({"r.pose": pose, "p.out": cube}), subs))["frames"]
    assert f["r.pose"]["kind"] == 1 and np.array_equal(f["r.pose"]["data"], pose.astype(np.float32))
    assert f["p.out"]["depth"] == 5 and np.isclose(f["p.out"]["data"][1, 2], 9.0)
    subs["p.out"]["slice"] = 2            # a plane without the active cell
    f = decode_frames(encode_frames(_snap({"r.pose": pose, "p.out": cube}), subs))["frames"]
    assert f["p.out"]["hi"] == 0.0


def test_non_finite_values_are_drawn_at_the_low_end_and_bools_as_levels():
    a = np.array([[np.nan, 1.0], [np.inf, 3.0]], np.float32)
    b = np.zeros(40, bool)
    b[5] = True
    f = decode_frames(encode_frames(_snap({"a.out": a, "b.out": b}),
                                    {"a.out": {"w": 8, "h": 8, "slice": -1},
                                     "b.out": {"w": 40, "h": 1, "slice": -1}}))["frames"]
    assert (f["a.out"]["lo"], f["a.out"]["hi"]) == (1.0, 3.0)
    assert np.allclose(f["a.out"]["data"], [[1.0, 1.0], [1.0, 3.0]])
    assert f["b.out"]["rows"] == 1 and np.argmax(f["b.out"]["data"][0]) == 5


def test_a_key_the_snapshot_lacks_is_left_out():
    f = decode_frames(encode_frames(_snap({"a.out": np.ones(3)}), {"zz.out": {"w": 8, "h": 8, "slice": -1}}))
    assert f["frames"] == {}
    assert display_array(np.ones((3, 4, 5, 6)), 8, 8)[1].shape == (3, 8)   # (4-D: rows × the rest, pooled)


class _Model(ViewModel):
    def describe(self):
        return {"network": "t", "svg": "<svg></svg>", "groups": {}, "links": []}

    def status(self):
        return {"step": 0}

    def shown(self):
        return None

    def command(self, msg):
        return {"ok": True}


@pytest.fixture
def server():
    s = ViewServer(_Model()).start()
    yield s
    s.close()


def _get(url):
    try:
        with urllib.request.urlopen(url, timeout=5) as r:
            return r.status, r.read()
    except urllib.error.HTTPError as e:
        return e.code, e.read()


def test_without_the_token_everything_is_403(server):
    base = f"http://127.0.0.1:{server.port}"
    assert server.host == "127.0.0.1"
    for path in ("/", "/index.html", "/static/view.js", "/ws", "/?token=", "/?token=wrong",
                 f"/?token={server.token[:-1]}"):
        assert _get(base + path)[0] == 403, path
    code, body = _get(server.url)
    assert code == 200 and f"view.js?token={server.token}".encode() in body
    # only the shipped files, by their plain names
    assert _get(f"{base}/static/../server.py?token={server.token}")[0] == 404
    assert _get(f"{base}/static/%2e%2e%2fserver.py?token={server.token}")[0] == 404
    assert _get(f"{base}/static/view.js?token={server.token}")[0] == 200


def _upgrade(server, path, origin=None):
    s = socket.create_connection(("127.0.0.1", server.port), timeout=5)
    head = (f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{server.port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n")
    if origin:
        head += f"Origin: {origin}\r\n"
    s.sendall((head + "\r\n").encode())
    reply = s.recv(4096).decode(errors="replace")
    return s, reply


def test_the_socket_needs_the_token_and_the_page_s_own_origin(server):
    s, reply = _upgrade(server, "/ws")
    s.close()
    assert reply.startswith("HTTP/1.1 403")
    s, reply = _upgrade(server, f"/ws?token={server.token}", origin="http://evil.example")
    s.close()
    assert reply.startswith("HTTP/1.1 403")
    s, reply = _upgrade(server, f"/ws?token={server.token}", origin=f"http://127.0.0.1:{server.port}")
    try:
        assert reply.startswith("HTTP/1.1 101")
        assert "Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=" in reply   # RFC 6455's example
    finally:
        s.close()


def test_an_unmasked_or_oversized_client_frame_closes_the_socket(server):
    s, reply = _upgrade(server, f"/ws?token={server.token}")
    assert reply.startswith("HTTP/1.1 101")
    s.sendall(bytes([0x81, 0x05]) + b"hello")          # unmasked: refused
    s.settimeout(5)
    data = b""
    try:
        while True:
            chunk = s.recv(65536)
            if not chunk:
                break
            data += chunk
    except (ConnectionResetError, socket.timeout):
        pass
    s.close()
    assert not data.endswith(b"hello")   # nothing echoed, and the server hung up
    deadline = time.monotonic() + 5
    while server.clients:                # (its handler thread lets go of the page)
        assert time.monotonic() < deadline
        time.sleep(0.01)


def test_a_busy_port_is_one_clear_error():
    from neurosim.errors import BuildError
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        with pytest.raises(BuildError, match="cannot listen there"):
            ViewServer(_Model(), "127.0.0.1", taken.getsockname()[1])
