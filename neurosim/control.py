"""Control and inspection of a running node over Zenoh queryables.

Keys (under ``neurosim/<network>/<run>/_node/<node>/ctl/``): ``status`` (step,
rate, per-group timings), ``describe`` (the node's groups: outputs with shapes,
parameter declarations and values), ``stop``, ``save`` (a checkpoint, to the node's
``--save-state`` folder only: no path comes from the network; in a synchronous
distributed run, ``stop`` and ``save`` happen on every node at one step, which
the reply gives),
``param?group=G&name=P[&value=V]`` (get, or set a parameter the group declares
runtime-settable), and ``watch?output=ADDRESS`` (an output, ``LINK.w`` or
``G.state.NAME``: the node starts publishing it under
``neurosim/<network>/<run>/_watch/`` every step).

The queryable's callback only queues the query; the node answers at its step
barrier, so control never races the groups. The queue is bounded: a flood of
queries is answered "busy" at once and counted, never stalls a step. Requests and replies are small JSON
objects; a value is read as a YAML scalar and checked by the parameter's
declaration — nothing is evaluated.
"""
from __future__ import annotations

import json
import queue
import time
from pathlib import Path
from urllib.parse import parse_qs

import numpy as np

from . import checkpoint
from .errors import NeurosimError, TransportError
from .transport import Encoder, decode, endpoints_of, open_session, zenoh_config
from .yamlio import parse_scalar

COMMANDS = ("status", "stop", "save", "param", "watch", "describe")
# queries held for the next step barrier; more are refused at once ("busy")
MAX_PENDING = 64


class ControlServer:
    def __init__(self, session, prefix: str, node: str, net, local: set[str], save_dir: Path | None):
        self.session = session
        self.prefix = prefix
        self.node = node
        self.net = net
        self.local = local
        self.save_dir = save_dir
        # a distributed synchronous run: stop and save happen on every node at one
        # step; ``cut(action, reason)`` proposes it and returns the step
        self.cut = None
        self.pending: queue.Queue = queue.Queue(MAX_PENDING)
        self.watched: dict[str, tuple] = {}
        self.stop_requested = False
        self.refused = 0          # queries answered "busy" (a flood)
        self.t0 = time.perf_counter()
        self.q = session.declare_queryable(f"{prefix}/_node/{node}/ctl/*", self._queue)

    def _queue(self, query) -> None:
        """Zenoh's thread: hold the query for the step barrier, or refuse it when full."""
        try:
            self.pending.put_nowait(query)
        except queue.Full:
            self.refused += 1
            try:
                query.reply_err(json.dumps({"error": f"node '{self.node}' is busy: {MAX_PENDING} control "
                                                     f"requests already wait for its next step"}).encode())
            finally:
                query.drop()

    def serve(self) -> None:
        """At the step barrier: answer the queued queries, publish watched outputs."""
        while not self.pending.empty():  # (the common case costs one call, no exception)
            try:
                query = self.pending.get_nowait()
            except queue.Empty:
                break
            try:
                reply = self._answer(query)
                query.reply(query.key_expr, json.dumps(reply, default=str).encode())
            except NeurosimError as e:
                query.reply_err(json.dumps({"error": str(e)}).encode())
            except Exception as e:  # a malformed request never stops the node
                query.reply_err(json.dumps({"error": f"bad request: {type(e).__name__}: {e}"}).encode())
            finally:
                query.drop()
        for pub, enc in self.watched.values():
            pub.put(enc.encode(self.net.step_count - 1))

    def _answer(self, query) -> dict:
        command = str(query.key_expr).rsplit("/", 1)[-1]
        args = {k: v[0] for k, v in parse_qs(str(query.parameters)).items()}
        if command == "status":
            el = time.perf_counter() - self.t0
            return {"node": self.node, "step": self.net.step_count,
                    "rate": round(self.net.step_count / el, 2) if el > 0 else None,
                    "timings_us": {k: v for k, v in self.net.timings().items() if k in self.local}}
        if command == "describe":   # this node's groups: outputs and parameters (the live view)
            from .params import declarations
            groups = {}
            for g in sorted(self.local):
                grp = self.net.groups[g]
                groups[g] = {"outputs": {o: {"shape": list(a.shape), "dtype": str(a.dtype)} for o, a in grp.out.items()},
                             "params": declarations(getattr(type(grp), "params", {}), grp.p)}
            return {"node": self.node, "step": self.net.step_count, "groups": groups}
        if command == "stop":
            if self.cut is not None:
                return {"node": self.node, "stopping_at_step": self.cut("stop", "stopped by request"),
                        "nodes": "all"}
            self.stop_requested = True
            return {"node": self.node, "stopping_after_step": self.net.step_count}
        if command == "save":
            # only to the folder the node was started with: no path from the network
            if "dir" in args:
                raise NeurosimError("save writes to the node's --save-state folder; a folder from the "
                                    "network is refused")
            d = self.save_dir
            if d is None:
                raise NeurosimError("no folder: start the node with --save-state DIR")
            if self.cut is not None:   # every node saves its part at one step: one consistent cut
                return {"node": self.node, "saving_at_step": self.cut("save", "saved by request"),
                        "folder": str(d), "nodes": "all"}
            checkpoint.save(self.net, d, only=self.local)
            return {"node": self.node, "saved": str(d), "step": self.net.step_count}
        if command == "param":
            g = args.get("group")
            if g not in self.local:
                raise NeurosimError(f"group {g!r} does not run on node '{self.node}' "
                                    f"(its groups: {', '.join(sorted(self.local))})")
            p = self.net.groups[g].p
            name = args.get("name", "")
            if "value" in args:
                p.set(name, parse_scalar(args["value"]))
            return {"group": g, "name": name, "value": p[name]}
        if command == "watch":
            addr = args.get("output", "")
            # an output, a link's weights (LINK.w) or a declared state array (G.state.NAME)
            name, owner, arr = self.net.observable(addr, f"watch {addr}")
            if owner not in self.local:
                raise NeurosimError(f"{name}: group {owner!r} does not run on node '{self.node}'")
            arr = arr() if callable(arr) else arr   # (a prefetched source's published copy: as of this step)
            key = f"{self.prefix}/_watch/" + name.replace(".", "/").replace("[", "_").replace("]", "")
            if key not in self.watched:
                self.watched[key] = (self.session.declare_publisher(key), Encoder(arr))
            return {"key": key, "dtype": str(arr.dtype), "shape": list(arr.shape)}
        raise NeurosimError(f"unknown command {command!r} (one of: {', '.join(COMMANDS)})")

    def close(self):
        self.q.undeclare()
        for pub, _ in self.watched.values():
            pub.undeclare()


def client_config(connect=(), config_file=None, auth: dict | None = None):
    """A client session's configuration (it never listens): to one or more nodes'
    endpoints, with the operator's or viewer's credentials when given."""
    conf = zenoh_config(connect=connect, config_file=config_file, auth=auth, mode="client")
    if not endpoints_of(conf)[1]:
        raise NeurosimError("give --connect ENDPOINT (a node's --listen endpoint, e.g. tcp/127.0.0.1:7447), "
                            "or a --zenoh-config that connects")
    return conf


def request(prefix: str, node: str, command: str, params: str = "", connect=(), config_file=None,
            timeout: float = 5.0, auth: dict | None = None, session=None) -> dict:
    """Send one control request to a node and return its JSON reply (through
    ``session`` when given, else a session of its own)."""
    if session is None:
        with open_session(client_config(connect, config_file, auth)) as s:
            return request(prefix, node, command, params, timeout=timeout, session=s)
    sel = f"{prefix}/_node/{node}/ctl/{command}" + (f"?{params}" if params else "")
    deadline = time.monotonic() + timeout
    while True:
        replies = list(session.get(sel, timeout=min(2.0, timeout)))
        for r in replies:
            if r.ok is not None:
                return json.loads(r.ok.payload.to_bytes())
            raise TransportError(_error_text(r.err.payload.to_bytes(), node, command))
        if time.monotonic() > deadline:
            raise TransportError(f"node '{node}' did not answer {command} on {prefix} within {timeout:g} s")


def _error_text(payload: bytes, node: str, command: str) -> str:
    """A node's error reply ({"error": …}), or Zenoh's own (e.g. "Timeout": a
    node on the route did not answer in time)."""
    try:
        return str(json.loads(payload)["error"])
    except (ValueError, KeyError, TypeError):
        return f"node '{node}' did not answer {command}: {payload[:200].decode(errors='replace')}"


def watch(prefix: str, node: str, output: str, connect=(), config_file=None, count: int | None = None,
          timeout: float = 10.0, on_array=None, auth: dict | None = None) -> int:
    """Ask ``node`` to publish ``output`` and print one line per step it sends."""
    info = request(prefix, node, "watch", f"output={output}", connect, config_file, timeout, auth)
    dtype, shape = np.dtype(info["dtype"]), tuple(info["shape"])
    q: queue.SimpleQueue = queue.SimpleQueue()
    n = 0
    with open_session(client_config(connect, config_file, auth)) as s:
        sub = s.declare_subscriber(info["key"], lambda smp: q.put(smp.payload.to_bytes()))
        try:
            while count is None or n < count:
                try:
                    payload = q.get(timeout=timeout)
                except queue.Empty:
                    raise TransportError(f"no {output} from node '{node}' for {timeout:g} s") from None
                try:
                    step, _it, a = decode(payload, dtype, shape)
                except ValueError:
                    continue
                if on_array is not None:
                    on_array(step, a)
                else:
                    f = a.astype(np.float64).ravel()
                    print(f"step {step}: {output} {list(shape)} min {f.min():.4g} mean {f.mean():.4g} "
                          f"max {f.max():.4g} argmax {int(f.argmax())}", flush=True)
                n += 1
        finally:
            sub.undeclare()
    return n
