"""Distribute one network over processes and machines (Zenoh), by its
``placement:`` section, with no other change to the YAML.

Every node builds the whole graph (so that it knows every shape) but steps only
its own groups. A remote group becomes a *receive* task that waits, in
synchronous mode, for step t of each of its outputs this node reads, and copies
it into the group's output array; a local group whose outputs another node reads
publishes them right after it ran. Everything else — order, delays, learning,
inner scales — is the single-process plan, so synchronous results are the same
bit for bit. Asynchronous mode takes the latest value instead and records its age.

A node tells the others its progress after each step (which also bounds how far
a producer runs ahead of its consumers: ``window`` steps) and how it ended;
liveliness tokens tell when a node is gone. Waiting is bounded: a peer that dies
or stops answering for ``timeout`` seconds stops this node with a message naming
the peer and the step.
"""
from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from . import checkpoint
from .errors import NeurosimError, SpecError, TransportError
from .group import EndOfData
from .network import Network, build
from .record import NpyStream, Recorder
from .runtime import GroupTask, ScaleTask
from .spec import NetworkSpec
from .transport import Encoder, Fabric, open_session, zenoh_config


def placement_of(spec: NetworkSpec) -> dict[str, tuple[str, ...]]:
    """The network's placement; without one, the whole network is one node ``main``
    (so that a single process can be watched and controlled too)."""
    return spec.placement or {"main": tuple(spec.groups)}


def node_of(spec: NetworkSpec) -> dict[str, str]:
    return {g: n for n, groups in placement_of(spec).items() for g in groups}


def exchanges(net: Network) -> dict[str, set[tuple[str, str]]]:
    """For every node, the (group, output) pairs it must receive from other nodes."""
    where = node_of(net.spec)
    need: dict[str, set[tuple[str, str]]] = {n: set() for n in placement_of(net.spec)}

    def want(node, group, output):
        if where[group] != node:
            need[node].add((group, output))

    for link in net.links:
        tnode = where[link.target.name]
        want(tnode, link.source.name, link.output)
        gate = link.spec.learning and link.spec.learning.get("gate")
        if gate:
            g, _, o = gate.partition(".")
            want(tnode, g, o or net.groups[g].main_output)
    for scale in net.spec.scales.values():
        if scale.until:
            g, o = scale.until
            members = {n for n, gs in net.spec.groups.items() if gs.scale == scale.name}
            for node in {where[m] for m in members}:
                want(node, g, o or net.groups[g].main_output)
    return need


class _Receive:
    """A remote group, as seen by this node: wait for its outputs of step t."""

    parallel_safe = False

    def __init__(self, node, group, boxes, every, inner):
        self.inner = inner        # in an inner scale: messages carry the iteration
        self.node = node          # the _NodeRunner
        self.remote = node.where[group.name]
        self.group_obj = group
        self.boxes = boxes        # [(output name, Inbox, out array)]
        self.every = every
        self.name = f"{group.name} (from {self.remote})"
        self.time_s = 0.0
        self.calls = 0
        self.ages = {}

    @property
    def group(self):
        return None

    @property
    def mean_us(self):
        return 1e6 * self.time_s / self.calls if self.calls else 0.0

    def run(self, step, tick, check):
        if tick % self.every:
            return
        t0 = time.perf_counter()
        it = tick if self.inner else 0
        for out_name, box, array in self.boxes:
            if self.node.mode == "sync":
                self.node.wait_message(box, array, step, it, self.remote)
            else:
                self.node.latest_message(box, array, step, self.group_obj.name, out_name, self.remote)
        self.time_s += time.perf_counter() - t0
        self.calls += 1


class _Publish:
    """A local group whose outputs other nodes read: run it, then publish."""

    def __init__(self, task: GroupTask, pubs, inner):
        self.inner = inner
        self.task = task
        self.pubs = pubs          # [(publisher, Encoder)]
        self.name = task.name
        self.every = task.every

    @property
    def group(self):
        return self.task.group

    @property
    def mean_us(self):
        return self.task.mean_us

    @property
    def time_s(self):
        return self.task.time_s

    @property
    def calls(self):
        return self.task.calls

    def check(self, step, where=""):
        self.task.check(step, where)

    def run(self, step, tick, check):
        if tick % self.every:
            return
        self.task.run(step, tick, check)
        it = tick if self.inner else 0
        for pub, enc in self.pubs:
            pub.put(enc.encode(step, it))


@dataclass
class NodeOptions:
    node: str
    mode: str = "sync"
    timeout: float = 5.0
    wait_peers: float = 30.0
    window: int = 16
    run_id: str = "main"
    listen: list[str] = field(default_factory=list)
    connect: list[str] = field(default_factory=list)
    zenoh_config: str | None = None


class _NodeRunner:
    def __init__(self, net: Network, fabric: Fabric, opts: NodeOptions, out_dir: Path | None):
        self.net = net
        self.fabric = fabric
        self.mode = opts.mode
        self.timeout = opts.timeout
        self.window = opts.window
        # a bound on the messages kept for later steps: well above what the
        # backpressure window lets through
        self.stash_limit = 4 * self.window + 64
        self.node = opts.node
        self.where = node_of(net.spec)
        self.local = {g for g, n in self.where.items() if n == self.node}
        need = exchanges(net)
        self.producers = sorted({self.where[g] for g, _ in need[self.node]})
        self.consumers = sorted(n for n, pairs in need.items()
                                if n != self.node and any(self.where[g] == self.node for g, _ in pairs))
        mine = {}
        for n, pairs in need.items():
            for g, o in pairs:
                if self.where[g] == self.node:
                    mine.setdefault(g, set()).add(o)
        self.age_streams = {}
        self.source_step: dict[str, int] = {}
        self.out_dir = out_dir
        boxes = {}
        for g, o in sorted(need[self.node]):
            arr = net.groups[g].out[o]
            boxes.setdefault(g, []).append((o, fabric.inbox(g, o, arr.dtype, arr.shape), arr))
        pubs = {g: [(fabric.publisher(g, o), Encoder(net.groups[g].out[o])) for o in sorted(outs)]
                for g, outs in mine.items()}
        self._rewrite(boxes, pubs)

    def _rewrite(self, boxes, pubs):
        for block in self.net.scheduler.blocks:
            gens = []
            for gen in block.generations:
                new = []
                for task in gen:
                    if isinstance(task, ScaleTask):
                        new.append(task)
                    elif task.group.name not in self.local:
                        if task.group.name in boxes:
                            new.append(_Receive(self, task.group, boxes[task.group.name], task.every,
                                                block.name is not None))
                    elif task.group.name in pubs:
                        new.append(_Publish(task, pubs[task.group.name], block.name is not None))
                    else:
                        new.append(task)
                if new:
                    gens.append(new)
            block.generations = gens
            block.parallel = [False] * len(gens)
            block.learning = [l for l in block.learning if l.target.name in self.local]
            block.delayed = [l for l in block.delayed if l.target.name in self.local]
            block.members = [g for g in block.members if g.name in self.local]

    # -------------------------------------------------------------- waiting
    def wait_message(self, box, array, step, it, peer):
        early = box.stash.pop((step, it), None)
        if early is not None:
            np.copyto(array, early)
            return
        deadline = None
        while True:
            payload = box.recv()  # blocks with the GIL released; b"" is the waker's tick
            if payload:
                msg = box.parse(payload)
                if msg is None:
                    continue
                s, i, data = msg
                if s == step and i == it:
                    np.copyto(array, data)
                    return
                if (s, i) > (step, it):
                    # arrived before ours (routes can change while the peers connect):
                    # keep it for its step, boundedly
                    if len(box.stash) >= self.stash_limit:
                        raise TransportError(f"{box.key}: step {step}.{it} never came while "
                                             f"{len(box.stash)} later ones did (a message was lost)")
                    box.stash[(s, i)] = data.copy()
                continue  # (s, i) < (step, it): a stale duplicate
            now = time.monotonic()
            if deadline is None:
                deadline = now + self.timeout
            self.fabric.check_peer(peer, step)
            end = self.fabric.ended.get(peer)
            if end is not None and not end.get("error") and step >= int(end["step"]):
                payload = box.poll()
                while payload == b"":
                    payload = box.poll()
                if payload is None:
                    raise EndOfData
                # a last message was still queued: handle it like any other
                msg = box.parse(payload)
                if msg is not None and msg[:2] == (step, it):
                    np.copyto(array, msg[2])
                    return
                if msg is not None and msg[:2] > (step, it):
                    box.stash[msg[:2]] = msg[2].copy()
                continue
            if now > deadline:
                raise TransportError(f"node '{peer}' stopped answering: no {box.key.split('/', 3)[-1]} "
                                     f"for step {step} after {self.timeout:g} s")

    def latest_message(self, box, array, step, group, output, peer):
        """Async mode: take the newest message, and record which step of the remote
        output was used at this step (the input's age in steps is
        ``step − source_step``, negative when the producer runs ahead).

        The first step waits (up to the timeout) for a first value of every remote
        input, so that a node never starts on zeros just because Zenoh had not yet
        matched the producer's publisher with its subscriber."""
        key = f"{group}.{output}"
        latest = None
        while True:
            payload = box.poll()
            if payload is None:
                break
            if not payload:
                continue  # the waker's tick
            msg = box.parse(payload)
            if msg is not None:
                latest = msg
        if latest is None and key not in self.source_step:
            deadline = time.monotonic() + self.timeout
            while latest is None:
                payload = box.recv()
                if payload:
                    latest = box.parse(payload)
                    continue
                self.fabric.check_peer(peer, step)
                end = self.fabric.ended.get(peer)
                if end is not None and not end.get("error"):
                    raise EndOfData
                if time.monotonic() > deadline:
                    raise TransportError(f"node '{peer}' sent no {box.key.split('/', 3)[-1]} in "
                                         f"{self.timeout:g} s (an asynchronous node starts on the first "
                                         f"value of every remote input)")
        if latest is not None:
            np.copyto(array, latest[2])
            self.source_step[key] = latest[0]
        if self.out_dir is not None:
            stream = self.age_streams.get(key)
            if stream is None:
                stream = self.age_streams[key] = NpyStream(self.out_dir / f"{key}.source_step.npy", (), np.int64)
            stream.append(np.int64(self.source_step.get(key, -1)))

    def wait_consumers(self, step):
        """Backpressure: do not run more than ``window`` steps ahead of a consumer."""
        if not self.consumers or self.mode != "sync":
            return
        f = self.fabric
        limit = step - self.window
        # fast path without the lock: progress values only grow, a stale read only delays
        if all(f.progress[c] >= limit for c in self.consumers):
            return
        deadline = time.monotonic() + self.timeout
        with f.cond:
            while True:
                behind = [c for c in self.consumers if f.progress[c] < limit and c not in f.ended]
                if not behind:
                    return
                for c in behind:
                    f.check_peer(c, step)
                if time.monotonic() > deadline:
                    raise TransportError(f"node '{behind[0]}' stopped answering: it has not finished step "
                                         f"{limit} after {self.timeout:g} s")
                f.cond.wait(0.05)

    def linger(self):
        """Before closing: give the peers the time to take our last messages."""
        f = self.fabric
        deadline = time.monotonic() + self.timeout
        with f.cond:
            while time.monotonic() < deadline:
                if all(p in f.ended or p in f.gone for p in f.peers):
                    return
                f.cond.wait(0.05)

    def close(self):
        for s in self.age_streams.values():
            s.close()


def run_node(spec: NetworkSpec, opts: NodeOptions, *, steps: int | None, seed: int = 0,
             out_dir: Path | None = None, save_state: Path | None = None, load_state: Path | None = None,
             threads: int = 1, progress: bool = False) -> dict:
    where = node_of(spec)
    placement = placement_of(spec)
    if opts.node not in placement:
        from .errors import did_you_mean
        raise SpecError(f"{spec.source}: no node '{opts.node}' in placement{did_you_mean(opts.node, placement)}"
                        f" (nodes: {', '.join(placement)})")
    if opts.mode not in ("sync", "async"):
        raise SpecError(f"--mode {opts.mode}: expected sync or async")
    local = {g for g, n in where.items() if n == opts.node}
    peers = [n for n in placement if n != opts.node]
    net = build(spec, seed=seed, threads=threads)
    stop = {"flag": False}
    old = {s: signal.signal(s, lambda *a: stop.update(flag=True)) for s in (signal.SIGINT, signal.SIGTERM)}
    prefix = f"neurosim/{spec.name}/{opts.run_id}"
    result = {"node": opts.node, "groups": sorted(local), "steps": 0, "stopped": None, "error": None}
    try:
        if load_state is not None:
            checkpoint.load(net, load_state, only=local)
        conf = zenoh_config(opts.listen, opts.connect, opts.zenoh_config)
        with open_session(conf) as session:
            fabric = Fabric(session, prefix, opts.node, peers)
            try:
                runner = _NodeRunner(net, fabric, opts, out_dir)
                from .control import ControlServer
                control = ControlServer(session, prefix, opts.node, net, local, save_state)
                fabric.start()
                fabric.wait_for_peers(opts.wait_peers)
                if steps is None:
                    steps = net.default_steps()
                    if steps is None:
                        raise SpecError("the network has no finite source: give --steps N")
                items = [it for it in net.record_items if it[0].split(".")[0] in local]
                recorder = Recorder(out_dir, items) if out_dir is not None and items else None
                # progress every few steps: enough for the backpressure window, and each
                # report is a message the peers' callbacks must handle on the hot path
                report_every = max(1, opts.window // 2)
                t0 = time.perf_counter()
                error = None
                bar = None
                if progress:
                    from tqdm import tqdm
                    bar = tqdm(total=steps, unit="step", leave=False, desc=opts.node)
                try:
                    for _ in range(steps):
                        control.serve()
                        if stop["flag"] or control.stop_requested:
                            result["stopped"] = "signal" if stop["flag"] else "stopped by request"
                            break
                        runner.wait_consumers(net.step_count)
                        try:
                            net.step()
                        except EndOfData:
                            result["stopped"] = "end of data"
                            break
                        if recorder is not None:
                            recorder.record(net.step_count - 1)
                        if net.step_count % report_every == 0:
                            fabric.report(net.step_count)
                        result["steps"] += 1
                        if result["steps"] == 1:
                            t1 = time.perf_counter()  # after the first step (numba compilation, peers' first)
                        if bar is not None:
                            bar.update(1)
                    else:
                        result["stopped"] = "completed"
                except NeurosimError as e:
                    error = e
                    result["stopped"] = "error"
                    result["error"] = str(e)
                finally:
                    if bar is not None:
                        bar.close()
                fabric.report(net.step_count, end=result["stopped"], error=result["error"], node=opts.node)
                result["run_s"] = round(time.perf_counter() - t0, 4)
                result["steps_per_s"] = round(result["steps"] / result["run_s"], 2) if result["run_s"] else None
                if result["steps"] > 1:
                    result["steady_steps_per_s"] = round((result["steps"] - 1) / (time.perf_counter() - t1), 2)
                result["recordings"] = recorder.close() if recorder is not None else {}
                result["received_messages"] = sum(b.received for gen in _receives(net) for _o, b, _a in gen.boxes)
                result["dropped_messages"] = sum(b.dropped for gen in _receives(net) for _o, b, _a in gen.boxes)
                result["timings_us"] = net.timings()
                result["wait_us"] = {t.name: round(t.mean_us, 2) for t in _receives(net)}
                control.serve()
                runner.linger()
                runner.close()
                control.close()
            finally:
                fabric.close()
        if save_state is not None:
            checkpoint.save(net, save_state, only=local)
        result["end_step"] = net.step_count
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            (out_dir / f"manifest-{opts.node}.json").write_text(json.dumps(
                {**result, "network": spec.name, "network_hash": spec.hash, "seed": seed, "mode": opts.mode,
                 "run_id": opts.run_id, "params": spec.params}, indent=1, default=str))
        if error is not None:
            raise error
        return result
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        net.close()


def _receives(net):
    for block in net.scheduler.blocks:
        for task in block.tasks():
            if isinstance(task, _Receive):
                yield task


# ------------------------------------------------------------------ launch
def free_ports(n: int) -> list[int]:
    socks, ports = [], []
    for _ in range(n):
        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        socks.append(s)
        ports.append(s.getsockname()[1])
    for s in socks:
        s.close()
    return ports


def launch(network_file: Path, spec: NetworkSpec, *, steps: int | None, out_dir: Path, seed: int = 0,
           mode: str = "sync", timeout: float = 5.0, save_state: Path | None = None,
           load_state: Path | None = None, overrides: list[str] | None = None,
           extra: list[str] | None = None) -> dict:
    """Start one OS process per node on this machine (loopback, a full mesh of
    explicit endpoints), wait for all, gather their results in ``out_dir``."""
    if not spec.placement:
        raise SpecError(f"{spec.source}: the network has no placement: section (which node runs which groups)")
    nodes = list(spec.placement)
    ports = free_ports(len(nodes))
    run_id = f"r{os.getpid()}x{time.time_ns() % 10**9}"
    out_dir.mkdir(parents=True, exist_ok=True)
    procs = {}
    for i, node in enumerate(nodes):
        cmd = [sys.executable, "-m", "neurosim.cli", "node", str(network_file), "--node", node,
               "--run", run_id, "--listen", f"tcp/127.0.0.1:{ports[i]}", "--mode", mode,
               "--timeout", str(timeout), "--seed", str(seed), "--out", str(out_dir), "--no-progress"]
        for j, other in enumerate(nodes):
            if j != i:  # a full mesh of explicit endpoints
                cmd += ["--connect", f"tcp/127.0.0.1:{ports[j]}"]
        if steps is not None:
            cmd += ["--steps", str(steps)]
        if save_state is not None:
            cmd += ["--save-state", str(save_state / node)]
        if load_state is not None:
            cmd += ["--load-state", str(load_state / node)]
        for o in overrides or []:
            cmd += ["--set", o]
        cmd += extra or []
        log_path = out_dir / f"node-{node}.log"
        procs[node] = (subprocess.Popen(cmd, stdout=open(log_path, "w"), stderr=subprocess.STDOUT,
                                        start_new_session=True), log_path)
    codes = {}
    deadline = None
    try:
        while len(codes) < len(procs):
            for node, (p, _log) in procs.items():
                if node not in codes and p.poll() is not None:
                    codes[node] = p.returncode
                    if p.returncode and deadline is None:
                        deadline = time.monotonic() + timeout + 10  # the others stop by themselves
            if deadline is not None and time.monotonic() > deadline:
                for node, (p, _log) in procs.items():
                    if node not in codes:
                        p.kill()
                        codes[node] = p.wait()
            time.sleep(0.02)
    except KeyboardInterrupt:
        for p, _log in procs.values():
            p.send_signal(signal.SIGTERM)
        for node, (p, _log) in procs.items():
            codes[node] = p.wait(timeout=timeout + 10)
    manifests = {}
    for node in nodes:
        m = out_dir / f"manifest-{node}.json"
        if m.exists():
            manifests[node] = json.loads(m.read_text())
    summary = {"network": spec.name, "network_hash": spec.hash, "run_id": run_id, "mode": mode, "seed": seed,
               "nodes": {n: {"exit_code": codes[n], **{k: manifests.get(n, {}).get(k) for k in
                                                       ("groups", "steps", "stopped", "error", "steps_per_s",
                                                        "steady_steps_per_s", "wait_us")}}
                         for n in nodes},
               "recordings": {k: v for m in manifests.values() for k, v in m.get("recordings", {}).items()},
               "timings_us": {k: v for m in manifests.values() for k, v in m.get("timings_us", {}).items()
                              if k in m.get("groups", [])}}
    (out_dir / "manifest.json").write_text(json.dumps(summary, indent=1, default=str))
    failed = {n: c for n, c in codes.items() if c}
    if failed:
        first = min(failed, key=lambda n: manifests.get(n, {}).get("end_step", 1 << 62))
        tail = procs[first][1].read_text().strip().splitlines()[-1:] or ["(no output)"]
        raise TransportError(f"node '{first}' exited with status {failed[first]}: {tail[0]}"
                             + (f" (also failed: {', '.join(n for n in failed if n != first)})" if len(failed) > 1 else ""))
    return summary
