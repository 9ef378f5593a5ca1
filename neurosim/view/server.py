"""The live view's web server: one page, its scripts and one WebSocket, on
loopback, behind a token.

Standard library only (``http.server`` and RFC 6455 framing), so the view needs
nothing at run time beyond the package: no CDN, no JavaScript build. Every
request — the page, its scripts and the socket — must carry the token (as
``?token=…``, compared in constant time); without it the answer is 403. The
socket also refuses a foreign ``Origin`` (another site's page in the same
browser). What the page sends is a small JSON command, checked by the model
(:mod:`neurosim.view.model`); nothing from the page names a file.

Each open page gets a sender thread: it sends the newest snapshot's frames when
the page has acknowledged the previous ones (at most ``IN_FLIGHT`` unacknowledged),
so a slow or hidden page gets fewer frames, never a growing queue, and the run
never waits for it.
"""
from __future__ import annotations

import base64
import hashlib
import hmac
import json
import secrets
import socket
import struct
import threading
import time
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlsplit

import numpy as np

from .frames import encode_frames
from .model import Snapshot

STATIC = Path(__file__).parent / "static"
_WS_GUID = b"258EAFA5-E914-47DA-95CA-C5AB0DC85B11"
MAX_CLIENT_MESSAGE = 1 << 16    # the page sends commands of a few hundred bytes
IN_FLIGHT = 2                   # frame sets sent and not yet acknowledged by the page
MAX_FPS = 40.0                  # frame sets a page gets per second, at most
_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".css": "text/css; charset=utf-8"}


class ViewServer:
    """Serves ``model`` (a :class:`~neurosim.view.model.ViewModel`) at
    ``http://HOST:PORT/?token=TOKEN``; ``port=0`` takes a free port."""

    def __init__(self, model, host: str = "127.0.0.1", port: int = 0, token: str | None = None):
        self.model = model
        self.token = token or secrets.token_urlsafe(24)
        self.clients: set[_Client] = set()
        self.lock = threading.Lock()
        self.frames_sent = 0
        self.latencies_ms: list[float] = []   # step-to-screen, as the pages report them
        handler = type("Handler", (_Handler,), {"view": self})
        try:
            self.httpd = ThreadingHTTPServer((host, port), handler)
        except OSError as e:
            from ..errors import BuildError
            raise BuildError(f"--listen {host}:{port}: cannot listen there ({e.strerror or e})") from None
        self.httpd.daemon_threads = True
        self.host, self.port = self.httpd.server_address[:2]
        self._thread = threading.Thread(target=self.httpd.serve_forever, kwargs={"poll_interval": 0.2},
                                        name="neurosim-view", daemon=True)

    @property
    def url(self) -> str:
        host = f"[{self.host}]" if ":" in self.host else self.host
        return f"http://{host}:{self.port}/?token={self.token}"

    def start(self) -> "ViewServer":
        self._thread.start()
        return self

    def close(self) -> None:
        with self.lock:
            clients = list(self.clients)
        for c in clients:
            c.close()
        self.httpd.shutdown()
        self.httpd.server_close()

    def authorised(self, query: dict) -> bool:
        given = (query.get("token") or [""])[0]
        return hmac.compare_digest(given.encode(), self.token.encode())


class _Handler(BaseHTTPRequestHandler):
    view: ViewServer
    protocol_version = "HTTP/1.1"
    server_version = "neurosim-view"

    def log_message(self, fmt, *args):   # (no access log on the terminal of the run)
        pass

    def _refuse(self, code: int, text: str) -> None:
        body = text.encode()
        self.send_response(code)
        self.send_header("Content-Type", "text/plain; charset=utf-8")
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        self.wfile.write(body)

    def do_GET(self):
        url = urlsplit(self.path)
        query = parse_qs(url.query)
        if not self.view.authorised(query):
            return self._refuse(403, "forbidden: open the URL with its token, as the run printed it\n")
        if url.path == "/ws":
            return self._websocket()
        if url.path in ("/", "/index.html"):
            return self._static("index.html")
        if url.path.startswith("/static/"):
            return self._static(url.path[len("/static/"):])
        return self._refuse(404, "not found\n")

    def _static(self, name: str) -> None:
        # only the files shipped beside this module, by their plain names
        files = {p.name: p for p in STATIC.iterdir() if p.is_file()}
        path = files.get(name)
        if path is None:
            return self._refuse(404, "not found\n")
        body = path.read_bytes()
        if name == "index.html":   # the page's scripts and socket carry the token
            body = body.replace(b"{{TOKEN}}", self.view.token.encode())
        self.send_response(200)
        self.send_header("Content-Type", _TYPES.get(path.suffix, "application/octet-stream"))
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("Referrer-Policy", "no-referrer")
        self.send_header("Content-Security-Policy",
                         "default-src 'self'; img-src 'self' data:; style-src 'self' 'unsafe-inline'; "
                         "connect-src 'self' ws: ; object-src 'none'; base-uri 'none'")
        self.end_headers()
        self.wfile.write(body)

    def _websocket(self) -> None:
        key = self.headers.get("Sec-WebSocket-Key")
        if self.headers.get("Upgrade", "").lower() != "websocket" or not key:
            return self._refuse(400, "expected a WebSocket upgrade\n")
        origin = self.headers.get("Origin")
        if origin is not None and urlsplit(origin).netloc != self.headers.get("Host"):
            return self._refuse(403, "forbidden: a page of another origin\n")
        accept = base64.b64encode(hashlib.sha1(key.encode() + _WS_GUID).digest()).decode()
        self.send_response(101)
        self.send_header("Upgrade", "websocket")
        self.send_header("Connection", "Upgrade")
        self.send_header("Sec-WebSocket-Accept", accept)
        self.end_headers()
        self.wfile.flush()
        client = _Client(self.view, self.connection)
        with self.view.lock:
            self.view.clients.add(client)
        try:
            client.run()
        finally:
            with self.view.lock:
                self.view.clients.discard(client)
            self.close_connection = True


class _Client:
    """One open page: its reader (this thread) and its sender thread."""

    def __init__(self, view: ViewServer, sock: socket.socket):
        self.view, self.model, self.sock = view, view.model, sock
        self.send_lock = threading.Lock()
        self.cond = threading.Condition()
        self.closed = False
        self.in_flight = 0
        self.subscriptions: dict[str, dict] = {}   # key → {"w", "h", "slice"} as the page asks
        self.seq = -1
        self.force = True                           # send the current frames even if not new

    # ---------------------------------------------------------------- framing
    def _send(self, opcode: int, payload: bytes) -> None:
        n = len(payload)
        if n < 126:
            head = struct.pack("!BB", 0x80 | opcode, n)
        elif n < 1 << 16:
            head = struct.pack("!BBH", 0x80 | opcode, 126, n)
        else:
            head = struct.pack("!BBQ", 0x80 | opcode, 127, n)
        with self.send_lock:
            self.sock.sendall(head + payload)

    def send_json(self, obj) -> None:
        self._send(0x1, json.dumps(obj, default=str, allow_nan=False).encode())

    def _read_exact(self, n: int) -> bytes:
        buf = bytearray()
        while len(buf) < n:
            chunk = self.sock.recv(n - len(buf))
            if not chunk:
                raise ConnectionError("closed")
            buf += chunk
        return bytes(buf)

    def _read_message(self) -> tuple[int, bytes]:
        """One whole message (fragments joined); control frames answered here."""
        parts, first_op = [], None
        while True:
            b0, b1 = self._read_exact(2)
            op, fin, masked, n = b0 & 0x0F, b0 & 0x80, b1 & 0x80, b1 & 0x7F
            if n == 126:
                n = struct.unpack("!H", self._read_exact(2))[0]
            elif n == 127:
                n = struct.unpack("!Q", self._read_exact(8))[0]
            if not masked or n > MAX_CLIENT_MESSAGE:   # (RFC 6455: a client masks every frame)
                raise ConnectionError("a malformed or oversized frame")
            mask = np.frombuffer(self._read_exact(4), np.uint8)
            data = (np.frombuffer(self._read_exact(n), np.uint8) ^ np.resize(mask, n)).tobytes()
            if op == 0x8:
                raise ConnectionError("closed by the page")
            if op == 0x9:
                self._send(0xA, data)
                continue
            if op == 0xA:
                continue
            if op != 0x0:
                first_op = op
            parts.append(data)
            if sum(map(len, parts)) > MAX_CLIENT_MESSAGE:
                raise ConnectionError("an oversized message")
            if fin:
                return first_op or 0x1, b"".join(parts)

    # ---------------------------------------------------------------- threads
    def run(self) -> None:
        sender = threading.Thread(target=self._sender, name="neurosim-view-send", daemon=True)
        try:
            try:
                info = self.model.describe()
            except Exception as e:   # (e.g. no Graphviz to draw the network: the page says so)
                self.send_json({"type": "error", "error": str(e)})
                return
            self.send_json({"type": "info", **info})
            sender.start()
            while not self.closed:
                op, data = self._read_message()
                if op != 0x1:
                    continue
                try:
                    msg = json.loads(data)
                except ValueError:
                    self.send_json({"type": "error", "error": "not a JSON command"})
                    continue
                if isinstance(msg, dict):
                    self._handle(msg)
        except (ConnectionError, OSError):
            pass
        finally:
            self.close()
            if sender.is_alive():
                sender.join(timeout=2)

    def _handle(self, msg: dict) -> None:
        op = msg.get("op")
        if op == "ack":
            with self.cond:
                self.in_flight = max(0, self.in_flight - 1)
                lat = msg.get("latency_ms")
                if isinstance(lat, (int, float)) and 0 <= lat < 1e6:
                    with self.view.lock:
                        self.view.latencies_ms.append(float(lat))
                        del self.view.latencies_ms[:-1000]
                self.cond.notify_all()
            return
        if op == "subscribe":
            subs = {}
            for key, want in (msg.get("keys") or {}).items():
                if isinstance(key, str) and isinstance(want, dict):
                    subs[key] = {"w": _clamp(want.get("w"), 1, 2048, 64), "h": _clamp(want.get("h"), 1, 2048, 64),
                                 "slice": _clamp(want.get("slice"), -1, 1 << 20, -1)}
            with self.cond:
                self.subscriptions = subs
                self.force = True
                self.cond.notify_all()
            return
        reply = self.model.command(msg)
        arrays = reply.pop("arrays", None)
        if msg.get("op") in ("seek", "live"):
            with self.cond:
                self.force = True
                self.cond.notify_all()
        self.send_json({"type": "reply", "op": op, "id": msg.get("id"), **reply})
        if arrays:   # (the weights onto a neuron: images, after the reply that names them)
            snap = Snapshot(0, int(self.model.status()["step"] or 0), time.time() * 1000.0, arrays)
            self._send(0x2, encode_frames(snap, {k: {"w": 256, "h": 256, "slice": -1} for k in arrays}, flags=2))

    def _sender(self) -> None:
        last_status = 0.0
        try:
            while not self.closed:
                with self.cond:
                    self.cond.wait(1.0 / MAX_FPS)
                    if self.closed:
                        return
                    ready = self.in_flight < IN_FLIGHT
                now = time.monotonic()
                if now - last_status > 0.5:
                    last_status = now
                    self.send_json({"type": "status", **self.model.status()})
                if not ready:
                    continue
                with self.cond:
                    keys = list(self.subscriptions)
                if keys:
                    self.model.want(id(self), keys)
                snap = self.model.shown()
                if snap is None or (snap.seq == self.seq and not self.force):
                    continue
                with self.cond:
                    subs = dict(self.subscriptions)
                    self.force = False
                if not subs:
                    continue
                self.seq = snap.seq
                payload = encode_frames(snap, subs)
                with self.cond:
                    self.in_flight += 1
                self._send(0x2, payload)
                with self.view.lock:
                    self.view.frames_sent += 1
        except (ConnectionError, OSError, ValueError):
            self.close()

    def close(self) -> None:
        with self.cond:
            if self.closed:
                return
            self.closed = True
            self.cond.notify_all()
        self.model.forget(id(self))
        try:
            self.sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass


def _clamp(v, lo: int, hi: int, default: int) -> int:
    return int(min(hi, max(lo, v))) if isinstance(v, (int, float)) and v == v else default
