"""What the live view shows and what its buttons do: a running network seen
through the run loop's observer interface (:class:`LiveView`), or a finished
run replayed from its recordings (:class:`Replay`).

Every array the page sees is a copy taken at the step barrier, in the run's
own thread (a snapshot): the server's threads never touch the network's
arrays, and nothing the page does runs during a step. Parameter changes,
saves and weight reads are queued for the barrier and answered there; while
paused, the loop waits at the barrier and answers them at once.

Snapshots are taken when a page is ready for a frame, at most ``snapshot_hz``
times a second (every step when paused and stepped), of what the pages show;
the last ones are kept in a ring — the time slider's range — of at most
``ring`` snapshots and ``ring_bytes``.
"""
from __future__ import annotations

import collections
import queue
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import NeurosimError
from ..loop import Observer
from ..params import declarations
from ..yamlio import parse_scalar

REPLY_TIMEOUT_S = 10.0       # a command waits this long for the step barrier


@dataclass
class Snapshot:
    seq: int                 # increases with every snapshot taken
    step: int                # the step whose outputs these are
    t_ms: float              # wall clock at the step's end (ms since the epoch)
    arrays: dict             # key ("group.output") → array
    past: bool = False       # a snapshot of the history, not the newest


class ViewModel:
    """The interface the server uses (both live runs and replays)."""

    mode = "live"

    def describe(self) -> dict:
        raise NotImplementedError

    def status(self) -> dict:
        raise NotImplementedError

    def shown(self) -> Snapshot | None:
        """The snapshot the page should show (the newest, or the one sought)."""
        raise NotImplementedError

    def command(self, msg: dict) -> dict:
        raise NotImplementedError

    def want(self, page: int, keys) -> None:
        """A page is ready for a frame of ``keys`` (a live run snapshots on demand)."""

    def forget(self, page: int) -> None:
        """A page closed."""

    def close(self) -> None:
        """The server is done with it."""


def network_info(spec, net=None, shapes: dict | None = None) -> dict:
    """The page's description of the network: its graph (Graphviz SVG, the
    layout of ``neurosim graph``), groups with outputs, parameters and family,
    and links."""
    from ..describe import graph_svg, FAMILY_COLOURS
    groups = {}
    for name, g in spec.groups.items():
        outs = {}
        for key, shape in (shapes or {}).items():
            gname, _, out = key.partition(".")
            if gname == name:
                outs[out] = list(shape)
        params = []
        if net is not None and name in net.groups:
            grp = net.groups[name]
            params = declarations(getattr(type(grp), "params", {}), grp.p)
        groups[name] = {"type": g.type, "family": g.type.split(".")[0],
                        "colour": FAMILY_COLOURS.get(g.type.split(".")[0], "#ffffff"),
                        "scale": g.scale, "outputs": outs, "params": params}
    links = [{"index": i, "source": l.source, "output": l.output, "target": l.target, "role": l.role,
              "type": l.type, "learned": bool(l.learning), "delay": l.delay} for i, l in enumerate(spec.links)]
    return {"network": spec.name, "doc": spec.doc, "svg": graph_svg(spec), "groups": groups, "links": links}


def _plain(v):
    if isinstance(v, np.generic):
        return v.item()
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    return v if isinstance(v, (int, float, str, bool, type(None))) else str(v)


class _Ring:
    """The last snapshots, bounded in count and bytes."""

    def __init__(self, length: int, max_bytes: int):
        self.length, self.max_bytes = max(1, length), max_bytes
        self.items: collections.deque[Snapshot] = collections.deque()

    def add(self, snap: Snapshot, nbytes: int) -> None:
        keep = max(1, min(self.length, self.max_bytes // max(1, nbytes)))
        self.items.append(snap)
        while len(self.items) > keep:
            self.items.popleft()


class LiveView(Observer, ViewModel):
    """The view of a network run in this process: an observer of its run loop.

    A snapshot is taken only when a page is ready for a frame (it asked, see
    :meth:`want`), at most ``snapshot_hz`` times a second, and holds only what
    the pages show: with no page open the run pays one clock read per step.
    ``save_dir``: where the page's *save* writes (the run's ``--save-state``);
    else ``out_dir/checkpoints/step-N``; neither: save is refused."""

    def __init__(self, *, ring: int = 300, ring_bytes: int = 256 << 20, snapshot_hz: float = 40.0,
                 save_dir: Path | None = None, out_dir: Path | None = None, paused: bool = False):
        self.save_dir, self.out_dir = save_dir, out_dir
        self.period = 1.0 / snapshot_hz
        self.ring = _Ring(ring, ring_bytes)
        self.lock = threading.Condition()
        self.requests: queue.Queue = queue.Queue(64)
        self.paused, self.step_budget = paused, 0
        self.viewing: int | None = None       # the ring's index the page looks at (None: the newest)
        self.seq = 0
        self.last_snap = -1.0
        self.shown_keys: dict[int, frozenset] = {}   # page → the keys it draws
        self.asked = False                    # a page is ready for a new frame
        self.rate = 0.0
        self.ended: str | None = None
        self.loop = self.net = None
        self._info = None

    def bind(self, net) -> None:
        """Look at ``net`` (done by :meth:`start` with the loop's network)."""
        self.net, self.spec = net, net.spec
        self.keys = {f"{g}.{o}": (g, o) for g, grp in net.groups.items() for o in grp.out}
        self.rate_mark = (time.perf_counter(), net.step_count)

    def want(self, page: int, keys) -> None:
        """A page (the server's id of it) is ready for a frame of ``keys``."""
        with self.lock:
            self.shown_keys[page] = frozenset(k for k in keys if k in self.keys)
            self.asked = True

    def forget(self, page: int) -> None:
        with self.lock:
            self.shown_keys.pop(page, None)

    # -------------------------------------------------------- the run's thread
    def start(self, loop):
        self.loop = loop
        if self.net is not loop.net:
            self.bind(loop.net)

    def before_step(self, loop, step):
        self._serve()
        while True:   # paused: wait here, answering the page, until run or step
            with self.lock:
                if self.net.stop_requested:    # (Ctrl-C while paused: stop here, not after a step)
                    loop.request_stop(self.net.stop_requested)
                if not self.paused or loop.stop_reason is not None:
                    break
                if self.step_budget > 0:
                    self.step_budget -= 1
                    break
                # a page that opened, or asks for outputs the paused state was not taken of
                asked = self.asked and not self._has_shown_keys()
                if not asked:
                    self.lock.wait(0.05)
            if asked:
                self._snapshot(time.perf_counter(), self.net.step_count - 1)
            self._serve()

    def after_step(self, loop, step):
        now = time.perf_counter()
        if now - self.rate_mark[0] >= 1.0:
            self.rate = (self.net.step_count - self.rate_mark[1]) / (now - self.rate_mark[0])
            self.rate_mark = (now, self.net.step_count)
        if self.paused or (self.asked and now - self.last_snap >= self.period):
            self._snapshot(now, step)

    def end(self, loop, outcome):
        if outcome.steps:
            self._snapshot(time.perf_counter(), self.net.step_count - 1)
        with self.lock:
            self.ended = outcome.stopped
            self.lock.notify_all()
        self._serve()   # (refuse what is left: the run is over)

    def _has_shown_keys(self) -> bool:
        items = self.ring.items
        return bool(items) and frozenset().union(*self.shown_keys.values()) <= items[-1].arrays.keys()

    def _snapshot(self, now: float, step: int) -> None:
        with self.lock:
            keys = frozenset().union(*self.shown_keys.values())
            self.asked = False
        arrays = {k: self.net.read(*self.keys[k]).copy() for k in keys}
        with self.lock:
            self.seq += 1
            self.ring.add(Snapshot(self.seq, step, time.time() * 1000.0, arrays),
                          sum(a.nbytes for a in arrays.values()))
            self.last_snap = now
            self.lock.notify_all()

    def _serve(self) -> None:
        while True:
            try:
                msg, box = self.requests.get_nowait()
            except queue.Empty:
                return
            try:
                box["reply"] = self._at_barrier(msg)
            except NeurosimError as e:
                box["reply"] = {"ok": False, "error": str(e)}
            except Exception as e:   # a malformed command never stops the run
                box["reply"] = {"ok": False, "error": f"bad command: {type(e).__name__}: {e}"}
            box["done"].set()

    def _at_barrier(self, msg: dict) -> dict:
        op = msg.get("op")
        if self.ended is not None and op != "weights":
            raise NeurosimError(f"the run has ended ({self.ended})")
        if op == "param":
            g, name = str(msg.get("group")), str(msg.get("name"))
            grp = self.net.groups.get(g)
            if grp is None:
                raise NeurosimError(f"no group {g!r}")
            grp.p.set(name, parse_scalar(str(msg.get("value"))))
            self._info = None
            return {"ok": True, "group": g, "name": name, "value": _plain(grp.p[name]),
                    "from_step": self.net.step_count}
        if op == "save":
            from .. import checkpoint
            if self.save_dir is not None:
                d = self.save_dir
            elif self.out_dir is not None:
                d = self.out_dir / "checkpoints" / f"step-{self.net.step_count}"
            else:
                raise NeurosimError("no folder to save to: start the run with --save-state DIR or --out DIR")
            checkpoint.save(self.net, d)
            return {"ok": True, "saved": str(d), "step": self.net.step_count}
        if op == "weights":
            return {"ok": True, **incoming_weights(self.net, str(msg.get("group")), msg.get("neuron"))}
        raise NeurosimError(f"unknown command {op!r}")

    # ----------------------------------------------------- the server's threads
    def describe(self) -> dict:
        if self._info is None:
            shapes = {k: self.net.read(g, o).shape for k, (g, o) in self.keys.items()}
            self._info = network_info(self.spec, self.net, shapes)
        return {**self._info, "mode": self.mode, "steps": self.loop.steps if self.loop else None}

    def status(self) -> dict:
        with self.lock:
            items = self.ring.items
            newest = items[-1].step if items else None
            return {"step": self.net.step_count, "rate": round(self.rate, 2), "paused": self.paused,
                    "ended": self.ended, "viewing": self.viewing, "ring": len(items),
                    "history": [items[0].step, newest] if items else None,
                    "steps": self.loop.steps if self.loop else None,
                    "timings_us": {k: v["mean_us"] for k, v in self.net.timings().items()}}

    def shown(self) -> Snapshot | None:
        with self.lock:
            items = self.ring.items
            if not items:
                return None
            if self.viewing is None:
                return items[-1]
            s = items[max(0, min(self.viewing, len(items) - 1))]
            return Snapshot(s.seq, s.step, s.t_ms, s.arrays, past=True)

    def command(self, msg: dict) -> dict:
        op = msg.get("op")
        with self.lock:
            if op == "pause":
                self.paused = True
                return {"ok": True, "paused": True, "step": self.net.step_count}
            if op == "run":
                self.paused, self.step_budget, self.viewing = False, 0, None
                self.lock.notify_all()
                return {"ok": True, "paused": False}
            if op == "step":
                self.paused = True
                self.step_budget += 1
                self.lock.notify_all()
                return {"ok": True, "paused": True, "step": self.net.step_count}
            if op == "seek":
                i = msg.get("index")
                if not isinstance(i, int) or not 0 <= i < len(self.ring.items):
                    return {"ok": False, "error": f"no snapshot {i!r} (the history holds "
                                                  f"{len(self.ring.items)})"}
                self.viewing = i
                return {"ok": True, "step": self.ring.items[i].step}
            if op == "live":
                self.viewing = None
                return {"ok": True}
        if op in ("param", "save", "weights"):
            return self._queue(msg)
        return {"ok": False, "error": f"unknown command {op!r}"}

    def _queue(self, msg: dict) -> dict:
        if self.ended is not None:
            if msg.get("op") == "weights":   # (nothing changes the network any more)
                return {"ok": True, **incoming_weights(self.net, str(msg.get("group")), msg.get("neuron"))}
            return {"ok": False, "error": f"the run has ended ({self.ended})"}
        box = {"done": threading.Event()}
        try:
            self.requests.put_nowait((msg, box))
        except queue.Full:
            return {"ok": False, "error": "busy: 64 commands already wait for the next step"}
        if not box["done"].wait(REPLY_TIMEOUT_S):
            return {"ok": False, "error": f"the run did not reach its next step within {REPLY_TIMEOUT_S:g} s"}
        return box["reply"]


def incoming_weights(net, group: str, neuron) -> dict:
    """The weights onto neuron ``neuron`` (flat index) of ``group``: one row per
    incoming link that has a weight matrix (``one_to_all``: shaped as its
    source's output), for the page to draw as images."""
    grp = net.groups.get(group)
    if grp is None:
        raise NeurosimError(f"no group {group!r}")
    n = int(np.prod(next(iter(grp.out.values())).shape)) if grp.out else 0
    if not isinstance(neuron, int) or not 0 <= neuron < max(n, 1):
        raise NeurosimError(f"group {group!r}: no neuron {neuron!r} (it has {n})")
    arrays, links = {}, []
    for link in net.links:
        w = link.topology.w
        if link.target is not grp or w is None or w.ndim != 2 or neuron >= w.shape[0]:
            continue
        row = np.asarray(w[neuron], np.float32).copy()
        src = link.source.out[link.output]
        if row.size == src.size:
            row = row.reshape(src.shape)
        key = f"links[{link.index}]"
        arrays[key] = row
        links.append({"key": key, "label": link.label, "shape": list(row.shape)})
    return {"group": group, "neuron": neuron, "links": links, "arrays": arrays}


class Replay(ViewModel):
    """A finished run played back from its folder (``manifest.json`` and the
    recordings): play, pause, step and the time slider over every recorded step."""

    mode = "replay"

    def __init__(self, run_dir: Path, rate: float = 30.0):
        import json
        from ..errors import BuildError
        run_dir = Path(run_dir)
        mpath = run_dir / "manifest.json"
        if not mpath.is_file():
            raise BuildError(f"{run_dir}: not a run folder (no manifest.json; a run's --out folder has one)")
        try:
            self.manifest = json.loads(mpath.read_text())
        except ValueError as e:
            raise BuildError(f"{mpath}: not a readable manifest ({e})") from None
        self.spec = _spec_of(self.manifest, mpath)
        self.arrays, self.every = {}, {}
        for key, rec in (self.manifest.get("recordings") or {}).items():
            f = run_dir / Path(str(rec.get("file", ""))).name   # (only files in the folder itself)
            try:
                a = np.load(f, mmap_mode="r", allow_pickle=False)
            except (OSError, ValueError) as e:
                raise BuildError(f"{f}: cannot read this recording ({e})") from None
            if a.ndim >= 1 and len(a):
                self.arrays[key] = a
                self.every[key] = int(rec.get("every", 1))
        if not self.arrays:
            raise BuildError(f"{run_dir}: the run recorded nothing to replay (give the network a record: list)")
        self.start = int(self.manifest.get("start_step") or 0)
        self.length = max(len(a) * self.every[k] for k, a in self.arrays.items())
        self.rate = rate
        self.pos, self.seq, self.paused = 0, 0, False
        self.lock = threading.Condition()
        self.closed = False
        self._clock = threading.Thread(target=self._play, name="neurosim-replay", daemon=True)
        self._clock.start()

    def _play(self) -> None:
        while not self.closed:
            time.sleep(1.0 / self.rate)
            with self.lock:
                if not self.paused and self.pos < self.length - 1:
                    self.pos += 1
                    self.seq += 1
                    self.lock.notify_all()

    def close(self) -> None:
        self.closed = True

    def describe(self) -> dict:
        shapes = {k: a.shape[1:] for k, a in self.arrays.items()}
        return {**network_info(self.spec, None, shapes), "mode": self.mode, "steps": self.length,
                "stopped": self.manifest.get("stopped")}

    def status(self) -> dict:
        with self.lock:
            return {"step": self.start + self.pos, "rate": self.rate, "paused": self.paused, "ended": None,
                    "viewing": self.pos, "ring": self.length,
                    "history": [self.start, self.start + self.length - 1], "steps": self.length,
                    "timings_us": {k: v.get("mean_us") for k, v in (self.manifest.get("timings_us") or {}).items()}}

    def shown(self) -> Snapshot:
        with self.lock:
            pos, seq = self.pos, self.seq
        arrays = {}
        for k, a in self.arrays.items():
            i = min(pos // self.every[k], len(a) - 1)
            arrays[k] = np.asarray(a[i])
        return Snapshot(seq, self.start + pos, time.time() * 1000.0, arrays, past=True)

    def command(self, msg: dict) -> dict:
        op = msg.get("op")
        with self.lock:
            if op == "pause":
                self.paused = True
            elif op == "run":
                self.paused = False
                if self.pos >= self.length - 1:
                    self.pos = 0
            elif op == "step":
                self.paused = True
                self.pos = min(self.pos + 1, self.length - 1)
            elif op == "seek":
                i = msg.get("index")
                if not isinstance(i, int) or not 0 <= i < self.length:
                    return {"ok": False, "error": f"no step {i!r} (the run recorded {self.length})"}
                self.pos, self.paused = i, True
            elif op == "live":
                self.paused = False
            elif op in ("param", "save"):
                return {"ok": False, "error": f"a replay cannot {op}: it shows a finished run"}
            elif op == "weights":
                return {"ok": False, "error": "a replay has only the recorded outputs (record LINK.w to see weights)"}
            else:
                return {"ok": False, "error": f"unknown command {op!r}"}
            self.seq += 1
            return {"ok": True, "step": self.start + self.pos, "paused": self.paused}


def _spec_of(manifest: dict, where: Path):
    """The network of a run, from the resolved copy its manifest keeps."""
    import json
    import tempfile
    from ..errors import BuildError
    from ..spec import load_spec
    data = manifest.get("spec")
    if not isinstance(data, dict):
        raise BuildError(f"{where}: the manifest holds no network (written by an older neurosim?)")
    data = _loadable(data)
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / f"{manifest.get('network', 'run')}.yaml"
        p.write_text(json.dumps(data))   # (JSON is YAML)
        try:
            return load_spec(p)
        except NeurosimError as e:
            raise BuildError(f"{where}: the network in this manifest does not load: {e}") from None


def _loadable(data: dict) -> dict:
    """A manifest's resolved network (``NetworkSpec.to_data``) as a network file:
    a link's topology parameters at the link's level, no null entries."""
    def clean(d):
        return {k: v for k, v in d.items() if v is not None} if isinstance(d, dict) else d
    out = clean(data)
    out["groups"] = {n: clean(g) for n, g in (data.get("groups") or {}).items()}
    links = []
    for l in data.get("links") or []:
        l = clean(l)
        l.update(l.pop("params", None) or {})
        if isinstance(l.get("learning"), dict):
            l["learning"] = clean(l["learning"])
        links.append(l)
    out["links"] = links
    out["scales"] = {n: clean(sc) for n, sc in (data.get("scales") or {}).items()}
    return out
