"""The wire and the fabric: arrays as a small checked header plus raw bytes, and
the Zenoh session of one node (publishers, subscribers, liveliness, progress).

Nothing received is ever unpickled or evaluated: a payload is a fixed binary
header (magic, version, dtype code, ndim, step, iteration, shape) followed by
the array bytes, checked against the output it must be (dtype, shape, length)
before it is used. A malformed or oversized payload is dropped and counted.

Data messages never reach a Python callback: each remote output has a bounded
Zenoh ring channel that the scheduler drains at the step barrier (blocking with
the GIL released). The few Python callbacks (liveliness, progress) only update a
table under a condition variable.
"""
from __future__ import annotations

import json
import logging
import struct
import threading
import time
from contextlib import contextmanager

import numpy as np

from .errors import SpecError, TransportError

log = logging.getLogger(__name__)

MAGIC = b"NSM1"
_HEAD = struct.Struct("<4sBBBxqi")       # magic, version, dtype code, ndim, pad, step, iteration
_STEP = struct.Struct("<qi")              # step, iteration (at offset 8)
_DTYPES = [np.dtype(t) for t in ("float32", "float64", "int8", "int16", "int32", "int64",
                                 "uint8", "uint16", "uint32", "uint64", "bool")]
_CODE = {d: i for i, d in enumerate(_DTYPES)}
MAX_NDIM = 8
CUT_ACTIONS = ("stop", "save")
WAKE_S = 0.05                            # a blocked wait checks its deadline and peers this often
GONE_GRACE_S = 0.5                       # a vanished peer's last progress message may arrive after its token's removal
# Messages a remote output's ring holds before it drops the oldest. A synchronous
# run keeps at most its backpressure window (16) in flight; the rest is room for a
# flood of malformed messages while the scheduler is busy (a first step compiling
# takes a second or two). Rings do not preallocate: a held message costs ~400 bytes
# plus its payload.
RING_CAPACITY = 32768


def _first_difference(a, b, path: str = ""):
    """(path, a's value, b's value) of the first difference of two JSON values, or None."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in [*a, *(k for k in b if k not in a)]:   # in the order of a's fields
            d = _first_difference(a.get(k), b.get(k), f"{path}.{k}" if path else k)
            if d is not None:
                return d
        return None
    return None if a == b else (path or "identity", a, b)


def header_size(ndim: int) -> int:
    return _HEAD.size + 8 * ndim


class Encoder:
    """A preallocated message buffer for one output: ``encode(step, it)`` writes
    the header and copies the array in, ready for ``publisher.put``."""

    def __init__(self, array: np.ndarray):
        self.array = array
        dt = np.dtype(array.dtype)
        if dt not in _CODE:
            raise TransportError(f"cannot send arrays of dtype {dt}")
        self.hsize = header_size(array.ndim)
        self.buf = bytearray(self.hsize + array.nbytes)
        _HEAD.pack_into(self.buf, 0, MAGIC, 1, _CODE[dt], array.ndim, 0, 0)
        struct.pack_into(f"<{array.ndim}q", self.buf, _HEAD.size, *array.shape)
        self.view = np.frombuffer(self.buf, dtype=dt, count=array.size, offset=self.hsize).reshape(array.shape)

    def encode(self, step: int, iteration: int = 0) -> bytearray:
        _STEP.pack_into(self.buf, 8, step, iteration)
        np.copyto(self.view, self.array)
        return self.buf


def decode(payload: bytes, dtype: np.dtype, shape: tuple[int, ...]) -> tuple[int, int, np.ndarray]:
    """Check a payload against the expected dtype/shape; returns (step, iteration,
    a zero-copy view of the array). Raises ValueError on anything unexpected."""
    n = len(payload)
    if n < _HEAD.size:
        raise ValueError("payload shorter than the header")
    magic, version, code, ndim, step, it = _HEAD.unpack_from(payload, 0)
    if magic != MAGIC or version != 1:
        raise ValueError("not a neurosim array message")
    if code >= len(_DTYPES) or _DTYPES[code] != np.dtype(dtype):
        raise ValueError(f"dtype code {code}, expected {np.dtype(dtype)}")
    if ndim > MAX_NDIM or ndim != len(shape):
        raise ValueError(f"ndim {ndim}, expected {len(shape)}")
    if n < header_size(ndim):   # (the shape field itself is cut short)
        raise ValueError(f"{n} bytes, shorter than the header of a {ndim}-D array")
    got = struct.unpack_from(f"<{ndim}q", payload, _HEAD.size)
    if tuple(got) != tuple(shape):
        raise ValueError(f"shape {got}, expected {shape}")
    hs = header_size(ndim)
    expected = hs + int(np.prod(shape, dtype=np.int64)) * np.dtype(dtype).itemsize
    if n != expected:
        raise ValueError(f"{n} bytes, expected {expected}")
    return step, it, np.frombuffer(payload, dtype=dtype, offset=hs).reshape(shape)


def zenoh_config(listen=(), connect=(), config_file: str | None = None, auth: dict | None = None,
                 mode: str = "peer"):
    """A Zenoh configuration: ``config_file`` (Zenoh's own settings: TLS, access
    control), then ``auth`` (an ``--auth`` file: user–password credentials and the
    run's access control, see :mod:`neurosim.auth`), then explicit endpoints.

    Nothing listens unless asked (no ``--listen`` and no ``listen:`` in the file:
    no listener at all, where Zenoh would open every interface); multicast
    scouting is off unless the file turns it on explicitly. ``mode="client"`` is
    for control and watching: a client never listens nor routes for others."""
    import zenoh
    if config_file:
        try:
            conf = zenoh.Config.from_file(config_file)
        except Exception as e:
            raise TransportError(f"{config_file}: not a valid Zenoh configuration ({e})") from None
        if json.loads(conf.get_json("mode")) is None:
            conf.insert_json5("mode", json.dumps(mode))
    else:
        conf = zenoh.Config()
        conf.insert_json5("mode", json.dumps(mode))
    if json.loads(conf.get_json("scouting/multicast/enabled")) is None:  # (None: the file did not say)
        conf.insert_json5("scouting/multicast/enabled", "false")
    if listen:
        conf.insert_json5("listen/endpoints", json.dumps(list(listen)))
    elif isinstance(json.loads(conf.get_json("listen/endpoints")), dict):  # Zenoh's per-mode default
        conf.insert_json5("listen/endpoints", "[]")
    if connect:
        conf.insert_json5("connect/endpoints", json.dumps(list(connect)))
    if auth:
        usrpwd = {k: auth[k] for k in ("user", "password", "dictionary_file") if k in auth}
        conf.insert_json5("transport/auth/usrpwd", json.dumps(usrpwd))
        if "access_control" in auth:
            conf.insert_json5("access_control", json.dumps(auth["access_control"]))
    return conf


def endpoints_of(conf) -> tuple[list[str], list[str], dict]:
    """(listen endpoints, connect endpoints, the whole configuration as JSON)."""
    whole = {k: json.loads(conf.get_json(k)) for k in ("listen", "connect", "transport")}

    def eps(v):
        if isinstance(v, dict):  # per-mode lists
            v = v.get(json.loads(conf.get_json("mode")) or "peer") or []
        return [str(e) for e in v or []]
    return eps(whole.get("listen", {}).get("endpoints")), eps(whole.get("connect", {}).get("endpoints")), whole


class Inbox:
    """Messages of one remote output, held in a bounded Zenoh ring channel (no
    Python callback on Zenoh's threads) and drained by the scheduler.

    The scheduler blocks in ``recv`` with the GIL released; the fabric's waker
    thread puts an empty session-local message on the key of a box that is waited
    on, every ``WAKE_S`` and on any peer event, so that a blocked wait always comes
    back to check its deadline and its peers. The ring keeps the newest
    ``capacity`` messages: a flood can cost a message (which the synchronous wait
    then reports as lost), never memory or a blocked Zenoh thread."""

    def __init__(self, key: str, dtype, shape, capacity: int = RING_CAPACITY):
        self.key = key
        self.dtype = np.dtype(dtype)
        self.shape = tuple(shape)
        self.capacity = capacity
        self.hsize = header_size(len(shape))
        self.count = int(np.prod(shape, dtype=np.int64))
        self.max_bytes = self.hsize + self.count * self.dtype.itemsize
        # the fixed parts of a valid header, compared as bytes on the hot path
        if self.dtype in _CODE:
            self._fixed = _HEAD.pack(MAGIC, 1, _CODE[self.dtype], len(shape), 0, 0)[:8]
        else:
            self._fixed = b""
        self._shape_bytes = struct.pack(f"<{len(shape)}q", *shape)
        self.sub = None           # set by Fabric.inbox
        self.waiting = False      # the scheduler is blocked on this box (the waker looks)
        self.dropped = 0
        self.received = 0
        self.stash: dict[tuple[int, int], np.ndarray] = {}  # messages that came early

    def recv(self) -> bytes:
        """Block until the next payload; ``b""`` is a wake-up, not a message."""
        self.waiting = True
        try:
            return self.sub.recv().payload.to_bytes()
        finally:
            self.waiting = False

    def poll(self) -> bytes | None:
        """The next payload without blocking (``b""`` a wake-up), None when empty."""
        sample = self.sub.try_recv()
        return None if sample is None else sample.payload.to_bytes()

    def _drop(self, why: str) -> None:
        self.dropped += 1
        if self.dropped == 1:  # said once; the count goes to the manifest (a flood must not flood the log)
            log.warning("%s: dropping malformed messages (first: %s)", self.key, why)

    def parse(self, payload: bytes):
        """(step, iteration, zero-copy array view), or None for a dropped message."""
        n = len(payload)
        hs = self.hsize
        if (n == self.max_bytes and payload[:8] == self._fixed
                and payload[_HEAD.size:hs] == self._shape_bytes):
            # the common case: only the step and iteration to read
            step, it = _STEP.unpack_from(payload, 8)
            self.received += 1
            return step, it, np.frombuffer(payload, self.dtype, self.count, hs).reshape(self.shape)
        if n > self.max_bytes:
            self._drop(f"oversized, {n} bytes")
            return None
        try:
            msg = decode(payload, self.dtype, self.shape)  # says what is wrong
        except (ValueError, struct.error) as e:   # nothing from the wire may stop the node
            self._drop(str(e))
            return None
        self.received += 1
        return msg


class Fabric:
    """One node's Zenoh session: publishers, inboxes, liveliness of the peers, and
    the progress messages (step done, or how the node ended) of every node."""

    def __init__(self, session, prefix: str, node: str, peers: list[str]):
        self.session = session
        self.prefix = prefix          # neurosim/<network>/<run>
        self.node = node
        self.peers = list(peers)
        self.alive: set[str] = set()
        self.gone: dict[str, str] = {}
        self.progress: dict[str, int] = {p: -1 for p in peers}
        self.ended: dict[str, dict] = {}
        # coordinated cuts: {action: (step, reason)}, the latest proposal of any node
        # (see distributed._Cuts); each action's step only grows
        self.cuts: dict[str, tuple[int, str]] = {}
        self.cond = threading.Condition()
        self._decls = []
        self.publishers: dict[str, object] = {}
        self.boxes: list[Inbox] = []
        self._poke = threading.Event()    # a peer went or ended: wake the waits now
        self._closing = False
        self._waker: threading.Thread | None = None

    # ------------------------------------------------------------- keys
    def data_key(self, group: str, output: str) -> str:
        return f"{self.prefix}/{group}/{output}"

    def node_key(self, node: str, what: str) -> str:
        return f"{self.prefix}/_node/{node}/{what}"

    # ------------------------------------------------------------ start
    def start(self, duplicate_check: bool = True, identity: dict | None = None) -> None:
        """Join the run; ``identity`` (network hash, params, seed, start step, …) is
        what this node answers the others' handshake with (:meth:`handshake`)."""
        lv = self.session.liveliness()
        if duplicate_check:
            replies = list(lv.get(self.node_key(self.node, "alive"), timeout=1.0))
            if any(getattr(r, "ok", None) is not None for r in replies):
                raise TransportError(f"node '{self.node}' is already running in {self.prefix} "
                                     f"(a node name can be used once per run)")
        self.identity = dict(identity or {})
        hello = json.dumps(self.identity, default=str).encode()
        # declared before the liveliness token: a peer that sees this node alive can
        # ask its identity and tell it how it ended (e.g. it refused the handshake)
        self._decls.append(self.session.declare_queryable(
            self.node_key(self.node, "hello"), lambda q: (q.reply(q.key_expr, hello), q.drop())))
        self._decls.append(self.session.declare_subscriber(f"{self.prefix}/_node/*/progress",
                                                           self._on_progress))
        self._decls.append(lv.declare_subscriber(f"{self.prefix}/_node/*/alive", history=True,
                                                 handler=self._on_alive))
        self._decls.append(lv.declare_token(self.node_key(self.node, "alive")))
        import zenoh
        self.progress_pub = self.session.declare_publisher(
            self.node_key(self.node, "progress"), congestion_control=zenoh.CongestionControl.BLOCK, express=True)
        self._decls.append(self.progress_pub)
        self._waker = threading.Thread(target=self._wake_waits, name=f"neurosim-waker-{self.node}", daemon=True)
        self._waker.start()

    def _wake_waits(self) -> None:
        """Every ``WAKE_S``, and at once on a peer event, send an empty session-local
        message to each box the scheduler is blocked on (see Inbox)."""
        import zenoh
        local = zenoh.Locality.SESSION_LOCAL
        while True:
            self._poke.wait(WAKE_S)
            self._poke.clear()
            if self._closing:
                return
            for box in self.boxes:
                if box.waiting:
                    try:
                        self.session.put(box.key, b"", allowed_destination=local)
                    except Exception:  # the session is closing
                        return

    def _peer_of(self, key) -> str:
        parts = str(key).split("/")
        return parts[-2]

    def _on_alive(self, sample) -> None:
        import zenoh
        peer = self._peer_of(sample.key_expr)
        with self.cond:
            if sample.kind == zenoh.SampleKind.PUT:
                self.alive.add(peer)
            else:
                self.alive.discard(peer)
                if peer in self.peers and peer not in self.ended:
                    self.gone[peer] = "its liveliness token disappeared (the process died or lost the network)"
                    self._poke.set()
            self.cond.notify_all()

    def _on_progress(self, sample) -> None:
        peer = self._peer_of(sample.key_expr)
        try:
            msg = json.loads(sample.payload.to_bytes()[:4096])
            step = int(msg["step"])
        except (ValueError, KeyError, TypeError):
            log.warning("dropped a malformed progress message from %s", peer)
            return
        cut = msg.get("cut")
        if cut is not None and not (isinstance(cut, int) and msg.get("action") in CUT_ACTIONS):
            log.warning("dropped a malformed cut proposal from %s", peer)
            return
        with self.cond:
            if peer in self.progress:
                self.progress[peer] = max(self.progress[peer], step)
            if cut is not None:
                self.propose_cut(msg["action"], cut, str(msg.get("reason", ""))[:200])
            if msg.get("end"):
                self.ended[peer] = msg
                self._poke.set()
            self.cond.notify_all()

    def wait_for_peers(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        with self.cond:
            while not set(self.peers) <= self.alive:
                for peer, end in self.ended.items():   # a peer that left before the run began
                    if end.get("error") and peer not in self.alive:
                        raise TransportError(f"node '{peer}' stopped before the run began: {end['error']}")
                left = deadline - time.monotonic()
                if left <= 0:
                    missing = sorted(set(self.peers) - self.alive)
                    raise TransportError(f"node '{self.node}': peer node(s) {', '.join(missing)} never came "
                                         f"(waited {timeout:g} s on {self.prefix})")
                self.cond.wait(min(left, 0.2))

    def handshake(self, timeout: float) -> None:
        """Ask every peer for its identity and refuse to start when one differs from
        this node's, naming the peer and the first field that differs (a peer run
        with another --set, seed, network file or checkpoint step)."""
        deadline = time.monotonic() + timeout
        for peer in self.peers:
            theirs = None
            while theirs is None:
                for r in self.session.get(self.node_key(peer, "hello"), timeout=min(1.0, timeout)):
                    if getattr(r, "ok", None) is not None:
                        try:
                            theirs = json.loads(r.ok.payload.to_bytes()[:1 << 20])
                        except ValueError:
                            theirs = {}
                end = self.ended.get(peer)
                if theirs is None and end is not None and end.get("error"):   # it refused, and left
                    raise TransportError(f"node '{peer}' stopped before the run began: {end['error']}")
                if theirs is None and time.monotonic() > deadline:
                    raise TransportError(f"node '{peer}' did not answer the handshake of {self.prefix} "
                                         f"within {timeout:g} s")
            mine = json.loads(json.dumps(self.identity, default=str))
            field = _first_difference(mine, theirs if isinstance(theirs, dict) else {})
            if field is not None:
                path, a, b = field
                raise SpecError(f"node '{peer}' is not running the same run as node '{self.node}' "
                                f"({self.prefix}): {path} is {b!r} there, {a!r} here")

    # ---------------------------------------------------------- traffic
    def publisher(self, group: str, output: str):
        key = self.data_key(group, output)
        if key not in self.publishers:
            import zenoh
            # BLOCK: a full queue waits instead of dropping (Zenoh's default for put is
            # DROP, which would lose steps of a synchronous run); express: no batching delay
            self.publishers[key] = self.session.declare_publisher(
                key, congestion_control=zenoh.CongestionControl.BLOCK, express=True)
            self._decls.append(self.publishers[key])
        return self.publishers[key]

    def inbox(self, group: str, output: str, dtype, shape, capacity: int = RING_CAPACITY) -> Inbox:
        import zenoh
        box = Inbox(self.data_key(group, output), dtype, shape, capacity)
        box.sub = self.session.declare_subscriber(box.key, zenoh.handlers.RingChannel(capacity))
        self._decls.append(box.sub)
        self.boxes.append(box)
        return box

    def propose_cut(self, action: str, step: int, reason: str, done: int | None = None) -> None:
        """Take (and, given ``done``, this node's steps done so far, tell the peers)
        that every node does ``action`` before step ``step``; the latest step of
        all proposals wins."""
        with self.cond:
            if step > self.cuts.get(action, (-1, ""))[0]:
                self.cuts[action] = (step, reason)
        if done is not None:   # ("step" is the progress, as in every progress message)
            self.progress_pub.put(json.dumps({"step": done, "cut": step, "action": action, "reason": reason,
                                              "node": self.node}).encode())

    def report(self, step: int, **extra) -> None:
        self.progress_pub.put(json.dumps({"step": step, **extra}).encode())

    def check_peer(self, node: str, step: int) -> None:
        """Raise if ``node`` is gone or ended in error (called while waiting)."""
        if node in self.gone and node not in self.ended:
            # the token's removal and the peer's last word travel separately (they can
            # come in either order): give its end message a moment before calling it gone
            deadline = time.monotonic() + GONE_GRACE_S
            with self.cond:
                while node not in self.ended and time.monotonic() < deadline:
                    self.cond.wait(WAKE_S)
            if node not in self.ended:
                raise TransportError(f"node '{node}' is gone at step {step}: {self.gone[node]}")
        end = self.ended.get(node)
        if end is not None and end.get("error"):
            if str(end["error"]).startswith(f"node '{self.node}' stopped answering"):
                # the peer gave up on this node: the stall is here (a stopped or starved process)
                raise TransportError(f"node '{self.node}' stalled: node '{node}' waited {end['error'].split(' after ')[-1]} "
                                     f"for it and stopped at step {end['step']} (was this process suspended, "
                                     f"or its machine overloaded?)")
            raise TransportError(f"node '{node}' stopped at step {end['step']}: {end['error']}")

    def close(self) -> None:
        self._closing = True
        self._poke.set()
        if self._waker is not None:
            self._waker.join(timeout=5)
        for d in reversed(self._decls):
            try:
                d.undeclare()
            except Exception:  # already gone with the session
                pass
        self._decls.clear()


@contextmanager
def open_session(conf):
    """A Zenoh session opened after the process started and always closed."""
    import zenoh
    try:
        session = zenoh.open(conf)
    except Exception as e:
        raise TransportError(f"cannot open a Zenoh session: {e}") from None
    try:
        yield session
    finally:
        session.close()


