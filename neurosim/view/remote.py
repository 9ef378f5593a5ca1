"""The view of a run on other processes or machines, over Zenoh
(``neurosim view NET --run ID --connect E [--auth FILE]``).

It asks each node for its groups (``ctl/describe``), and for each output a
page shows it asks the owning node to publish it (``ctl/watch``), then keeps the
newest value of each. Parameters and save go to the node as ``neurosim ctl``
sends them, so the run's credentials decide: the viewer's may read, the
operator's may change. A run over Zenoh is not paused or stepped from the page
(its nodes step together; ``ctl stop`` stops them), and has no history here.
"""
from __future__ import annotations

import contextlib
import queue
import threading
import time
from urllib.parse import quote

import numpy as np

from ..errors import NeurosimError
from .model import Snapshot, ViewModel, network_info


class RemoteView(ViewModel):
    mode = "remote"

    def __init__(self, spec, run_id: str, connect=(), config_file=None, auth: dict | None = None,
                 timeout: float = 10.0):
        from ..control import client_config, request
        from ..distributed import node_of, placement_of
        from ..transport import open_session
        from ..auth import VIEWER
        self.spec, self.timeout = spec, timeout
        self.read_only = auth is not None and auth.get("user") == VIEWER
        self.prefix = f"neurosim/{spec.name}/{run_id}"
        self.node_of, self.nodes = node_of(spec), list(placement_of(spec))
        self._stack = contextlib.ExitStack()
        self.session = self._stack.enter_context(open_session(client_config(connect, config_file, auth)))
        self._request = request
        try:
            self.described = {n: self.ask(n, "describe") for n in self.nodes}
        except NeurosimError:
            self.close()
            raise
        self.outputs = {f"{g}.{o}": (np.dtype(d["dtype"]), tuple(d["shape"]))
                        for desc in self.described.values() for g, info in desc["groups"].items()
                        for o, d in info["outputs"].items()}
        self.lock = threading.Lock()
        self.latest: dict[str, tuple[int, np.ndarray]] = {}
        self.seq, self.t_ms = 0, 0.0
        self.watched: set[str] = set()
        self.errors: dict[str, str] = {}
        self._todo: queue.SimpleQueue = queue.SimpleQueue()
        self._status = {"step": 0}
        self._closed = False
        self._worker = threading.Thread(target=self._work, name="neurosim-view-remote", daemon=True)
        self._worker.start()

    def ask(self, node: str, command: str, params: str = "") -> dict:
        return self._request(self.prefix, node, command, params, timeout=self.timeout, session=self.session)

    def close(self) -> None:
        self._closed = True
        self._stack.close()

    # ------------------------------------------------------------ the server's side
    def describe(self) -> dict:
        shapes = {k: shape for k, (_dt, shape) in self.outputs.items()}
        info = network_info(self.spec, None, shapes)
        for desc in self.described.values():
            for g, ginfo in desc["groups"].items():
                if g in info["groups"]:
                    info["groups"][g]["params"] = ginfo["params"]
        return {**info, "mode": self.mode, "steps": None}

    def status(self) -> dict:
        with self.lock:
            st = dict(self._status)
        return {"step": st.get("step", 0), "rate": st.get("rate") or 0, "paused": False, "ended": st.get("ended"),
                "viewing": None, "ring": 0, "history": None, "steps": None,
                "timings_us": {k: v.get("mean_us") for k, v in (st.get("timings_us") or {}).items()}}

    def want(self, page: int, keys) -> None:
        for k in keys:
            if k in self.outputs and k not in self.watched:
                self.watched.add(k)
                self._todo.put(k)

    def shown(self) -> Snapshot | None:
        with self.lock:
            if not self.latest:
                return None
            step = max(s for s, _a in self.latest.values())
            return Snapshot(self.seq, step, self.t_ms, {k: a for k, (_s, a) in self.latest.items()})

    def command(self, msg: dict) -> dict:
        op = msg.get("op")
        if op in ("param", "save") and self.read_only:   # (the nodes would not answer it: say why at once)
            return {"ok": False, "error": f"{op}: the viewer's credentials only watch; give the operator's "
                                          f"--auth file to change the run"}
        try:
            if op == "param":
                g = str(msg.get("group"))
                if g not in self.node_of:
                    return {"ok": False, "error": f"no group {g!r}"}
                r = self.ask(self.node_of[g], "param", f"group={quote(g)}&name={quote(str(msg.get('name')))}"
                                                       f"&value={quote(str(msg.get('value')))}")
                return {"ok": True, "group": g, "name": r["name"], "value": r["value"],
                        "from_step": self.status()["step"]}
            if op == "save":
                r = self.ask(self.nodes[0], "save")
                step = r.get("saving_at_step", r.get("step"))
                return {"ok": True, "step": step, "saved": r.get("folder", r.get("saved"))}
        except NeurosimError as e:
            return {"ok": False, "error": str(e)}
        if op in ("pause", "step", "run", "seek", "live"):
            return {"ok": False, "error": "a run over Zenoh is not paused, stepped or rewound from the view "
                                          "(neurosim ctl NET stop --run ID stops it)"}
        if op == "weights":
            return {"ok": False, "error": "weights are not read over Zenoh yet (neurosim watch NET LINK.w shows them)"}
        return {"ok": False, "error": f"unknown command {op!r}"}

    # ------------------------------------------------------------ its own thread
    def _work(self) -> None:
        """Asks for the outputs pages want and the nodes' status (never in the
        server's threads: a request can wait for a node's step)."""
        last_status = 0.0
        while not self._closed:
            try:
                key = self._todo.get(timeout=0.2)
            except queue.Empty:
                key = None
            try:
                if key is not None:
                    self._watch(key)
                if time.monotonic() - last_status > 0.5:
                    last_status = time.monotonic()
                    st = {}
                    for n in self.nodes:
                        s = self.ask(n, "status")
                        st["step"] = min(st.get("step", s["step"]), s["step"])
                        st["rate"] = s.get("rate")
                        st.setdefault("timings_us", {}).update(s.get("timings_us") or {})
                    with self.lock:
                        self._status = st
            except NeurosimError as e:
                with self.lock:
                    self._status = {**self._status, "ended": f"unreachable: {e}"}
            except Exception:   # the session closed under us
                if self._closed:
                    return
                raise

    def _watch(self, key: str) -> None:
        from ..transport import decode
        group = key.partition(".")[0]
        info = self.ask(self.node_of[group], "watch", f"output={quote(key)}")
        dtype, shape = np.dtype(info["dtype"]), tuple(info["shape"])

        def on_sample(sample):
            try:
                step, _it, a = decode(sample.payload.to_bytes(), dtype, shape)
            except ValueError:     # (a malformed message is dropped)
                return
            with self.lock:
                self.latest[key] = (step, a.copy())
                self.seq += 1
                self.t_ms = time.time() * 1000.0

        self._stack.enter_context(_undeclaring(self.session.declare_subscriber(info["key"], on_sample)))


@contextlib.contextmanager
def _undeclaring(sub):
    try:
        yield sub
    finally:
        with contextlib.suppress(Exception):
            sub.undeclare()
