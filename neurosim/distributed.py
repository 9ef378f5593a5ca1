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
import logging
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from . import checkpoint
from .auth import check_exposure, write_credentials
from .errors import SpecError, TransportError
from .group import EndOfData
from .loop import Observer, Progress, Recording, RunLoop
from .network import Network, build
from .plan import Block, GroupTask, Plan, ScaleTask, Task, with_prefetch, with_threads
from .record import NpyStream
from .spec import NetworkSpec
from .transport import Encoder, Fabric, endpoints_of, open_session, zenoh_config

log = logging.getLogger(__name__)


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


class _Receive(Task):
    """A remote group, as seen by this node: wait for its outputs of step t."""

    worker_ok = False

    def __init__(self, node, remote, group, boxes, every, scale):
        super().__init__()
        self.scale = scale        # in an inner scale: messages carry the iteration
        self.node = node          # the _NodeRunner (None: a plan for printing)
        self.remote = remote
        self.group_obj = group
        self.boxes = boxes        # [(output name, Inbox, out array)]
        self.every = every
        self.name = f"{group.name} (from {self.remote})"
        self.writes = frozenset((group.name,))

    def run(self, step, tick, check):
        if tick % self.every:
            return
        t0 = time.perf_counter()
        it = tick if self.scale is not None else 0
        for out_name, box, array in self.boxes:
            if self.node.mode == "sync":
                self.node.wait_message(box, array, step, it, self.remote)
            else:
                self.node.latest_message(box, array, step, self.group_obj.name, out_name, self.remote)
        self.time_s += time.perf_counter() - t0
        self.calls += 1


class _Publish(Task):
    """A local group whose outputs other nodes read: run it, then publish."""

    worker_ok = False

    def __init__(self, task: GroupTask, pubs):
        self.task = task
        self.pubs = pubs          # [(publisher, Encoder)]
        self.name = task.name
        self.every = task.every
        self.scale = task.scale
        self.reads, self.writes = task.reads, task.writes

    @property
    def group(self):
        return self.task.group

    # the wrapped task keeps the timing
    time_s = property(lambda self: self.task.time_s, lambda self, v: setattr(self.task, "time_s", v))
    calls = property(lambda self: self.task.calls, lambda self, v: setattr(self.task, "calls", v))

    def check(self, step, where=""):
        self.task.check(step, where)

    def run(self, step, tick, check):
        if tick % self.every:
            return
        self.task.run(step, tick, check)
        it = tick if self.scale is not None else 0
        for pub, enc in self.pubs:
            pub.put(enc.encode(step, it))


def node_plan(net: Network, node: str, *, prefetch: bool = False, fabric: Fabric | None = None,
              runner=None) -> Plan:
    """The plan node ``node`` runs: the distribution pass over the network's plan
    (receiving and publishing through ``fabric``; without one, for printing only),
    then the prefetch pass if asked, then the threads pass (measured during the run)."""
    where = node_of(net.spec)
    local = {g for g, n in where.items() if n == node}
    need = exchanges(net)
    mine: dict[str, set] = {}
    for n, pairs in need.items():
        for g, o in pairs:
            if where[g] == node:
                mine.setdefault(g, set()).add(o)
    boxes: dict[str, list] = {}
    for g, o in sorted(need[node]):
        arr = net.groups[g].out[o]
        boxes.setdefault(g, []).append((o, fabric.inbox(g, o, arr.dtype, arr.shape) if fabric else None, arr))
    pubs = {g: [(fabric.publisher(g, o), Encoder(net.groups[g].out[o])) if fabric else (None, None)
                for o in sorted(outs)] for g, outs in mine.items()}

    def receive(task, scale):
        if task.name in boxes:
            return _Receive(runner, where[task.name], task.group, boxes[task.name], task.every, scale)
        return None

    def publish(task):
        return _Publish(task, pubs[task.name]) if task.name in pubs else None

    plan = distribute(net.base_plan, node, local, receive, publish)
    if prefetch:
        plan = with_prefetch(plan, net.links, net.spec.groups)
    return with_threads(plan, net.scheduler.threads)


def distribute(plan: Plan, node: str, local: set[str], receive, publish) -> Plan:
    """The distribution pass: the plan of node ``node``. A remote group becomes
    ``receive(task, scale)`` (or nothing, when this node reads none of its
    outputs); a local group that other nodes read becomes ``publish(task)``; the
    learning, delays and learn masks are those of the local groups."""
    def cut(b: Block) -> Block:
        gens = []
        for gen in b.generations:
            new = []
            for task in gen:
                if isinstance(task, ScaleTask):
                    new.append(task)
                elif task.name not in local:
                    r = receive(task, b.name)
                    if r is not None:
                        new.append(r)
                else:
                    new.append(publish(task) or task)
            if new:
                gens.append(tuple(new))
        return replace(b, generations=tuple(gens), parallel=(False,) * len(gens),
                       learning=tuple(l for l in b.learning if l.target.name in local),
                       delayed=tuple(l for l in b.delayed if l.target.name in local),
                       members=tuple(g for g in b.members if g.name in local))
    return plan.with_blocks(cut, f"distribute (node {node})", node=node)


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
    prefetch: bool = False
    auth: dict | None = None      # an --auth file (neurosim.auth): credentials and access control
    insecure: bool = False        # accept unauthenticated endpoints off loopback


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
        where = node_of(net.spec)
        # the nodes that read this node's outputs (backpressure waits for them)
        self.consumers = sorted(n for n, pairs in exchanges(net).items()
                                if n != self.node and any(where[g] == self.node for g, _ in pairs))
        self.age_streams = {}
        self.source_step: dict[str, int] = {}
        self.out_dir = out_dir
        self.plan = node_plan(net, self.node, prefetch=opts.prefetch, fabric=fabric, runner=self)
        self.start_step = net.step_count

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
        # a producer that died or failed stops this node too (async never waits, so
        # this is the only place it would be seen: a frozen input is not a run)
        self.fabric.check_peer(peer, step)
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
        """Backpressure: do not run more than ``window`` steps ahead of a consumer
        (sync); in both modes, stop when a consumer died or failed, or all ended."""
        if not self.consumers:
            return
        f = self.fabric
        if self.mode != "sync":   # async: no waiting, but a consumer that died or failed stops this node too
            for c in self.consumers:
                f.check_peer(c, step)
            if all(c in f.ended for c in self.consumers):
                raise EndOfData
            return
        limit = step - self.window
        # the peers start where this node starts (a resumed run: at the checkpoint's
        # step), and have not reported yet: the first window needs no wait
        if limit < self.start_step:
            return
        # fast path without the lock: progress values only grow, a stale read only delays
        if all(f.progress[c] >= limit for c in self.consumers):
            return
        deadline = time.monotonic() + self.timeout
        with f.cond:
            while True:
                for c in self.consumers:   # a consumer that failed stops its producers with its message
                    f.check_peer(c, step)
                if all(c in f.ended for c in self.consumers):
                    raise EndOfData        # nobody is left to read what this node computes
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


class _Control(Observer):
    """The node's control server, answered at the step barrier; a ``stop`` request
    stops the run after the current step."""

    def __init__(self, control):
        self.control = control

    def before_step(self, loop, step):
        self.control.serve()
        if self.control.stop_requested:
            loop.request_stop("stopped by request")


class _Cuts(Observer):
    """Synchronous runs of several nodes: a stop or a save asked of one node (by
    ``ctl``, or a signal) happens on every node before the same step, so that the
    saved states are one consistent cut and the recordings end together.

    The asking node proposes step ``S = now + 3 × nodes × window + 1`` and tells
    the others on its progress key, before any of its later messages. Nodes stay
    within ``K = (nodes − 1) × 1.5 window`` steps of each other (a consumer waits
    for its producers' data; a producer runs at most ``window`` steps ahead of its
    consumers' progress, reported every ``window / 2``), so no node is at ``S``
    yet, and since ``S − now > 2K`` any node that proposes too before it has heard
    of this proposal does so early enough that its proposal reaches every node
    before ``S``. Each node takes the latest step proposed (a node that has heard
    of a pending proposal does not make another). A second signal stops this
    node at once."""

    def __init__(self, runner, control, save_dir, local):
        self.runner, self.control, self.save_dir, self.local = runner, control, save_dir, local
        self.fabric = runner.fabric
        self.signals = 0
        self.done: dict[str, int] = {}      # action → the step it was last done at
        self.loop = None
        control.cut = self.propose

    def start(self, loop):
        self.loop = loop

    def on_signal(self, signum):
        self.signals += 1
        if self.signals > 1:               # (a second Ctrl-C: do not wait for the others)
            self.runner.net.request_stop("signal")

    def propose(self, action: str, reason: str) -> int:
        net = self.runner.net
        step = net.step_count + 3 * (len(self.fabric.peers) + 1) * self.runner.window + 1
        pending = self.fabric.cuts.get(action)
        if pending is not None and pending[0] >= net.step_count:
            return pending[0]              # one is already on its way
        self.fabric.propose_cut(action, step, reason, done=net.step_count)
        return self.fabric.cuts[action][0]

    def before_step(self, loop, step):
        if self.signals == 1 and "stop" not in self.fabric.cuts:
            self.propose("stop", "signal")
        for action, (at, reason) in list(self.fabric.cuts.items()):
            if step > at and self.done.get(action) != at:
                raise TransportError(f"node '{self.runner.node}' was at step {step} when the others agreed to "
                                     f"{action} before step {at} (a proposal came too late)")
            if action == "stop":      # the loop stops there (and prefetches nothing past it)
                loop.stop_before(at, reason)
                self.done[action] = at
                if step >= at:        # now, with this reason (before the backpressure sees the others end)
                    loop.request_stop(reason)
                continue
            if self.done.get(action) == at:
                continue
            loop.clear_before(at)
            if step == at:
                self.done[action] = at
                if self.save_dir is not None:
                    checkpoint.save(self.runner.net, self.save_dir, only=self.local)
                else:
                    log.warning("node '%s': the run saved its state at step %d, but this node has no "
                                "--save-state folder: its part is not saved", self.runner.node, at)


class _Backpressure(Observer):
    """Sync mode: do not start a step more than ``window`` steps ahead of a consumer."""

    def __init__(self, runner):
        self.runner = runner

    def before_step(self, loop, step):
        if loop.stop_reason is None:
            try:
                self.runner.wait_consumers(step)
            except EndOfData:      # every consumer has ended: this node's work is read by nobody
                loop.request_stop("end of data")


class _Report(Observer):
    """Tells the peers this node's progress every ``every`` steps: enough for the
    backpressure window, and each report is a message the peers' callbacks handle
    on their hot path."""

    def __init__(self, fabric, every):
        self.fabric, self.every = fabric, every

    def after_step(self, loop, step):
        if (step + 1) % self.every == 0:
            self.fabric.report(step + 1)


LAUNCH_PID = "NEUROSIM_LAUNCH_PID"   # set by launch for its nodes
# Set when the launch that started this node died. The kernel sends the
# parent-death signal once per exiting thread of the parent as it hands the
# orphan from thread to thread, so it can come several times, and at any time
# (after the run loop, even): it only sets this flag, which the loop reads at its
# barrier — a repeat is not a second Ctrl-C, and none kills the node mid-write.
_launch_gone = threading.Event()


def _stop_with_launch() -> None:
    """A node started by ``launch`` gets SIGHUP when launch dies, even by
    ``kill -9`` (Linux ``PR_SET_PDEATHSIG``): it then stops with the others at
    one step instead of running on as an orphan (:class:`_StopWithLaunch`)."""
    parent = os.environ.get(LAUNCH_PID)
    if not parent or not sys.platform.startswith("linux"):
        return
    import ctypes
    signal.signal(signal.SIGHUP, lambda signum, frame: _launch_gone.set())
    try:
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGHUP)   # 1: PR_SET_PDEATHSIG
    except (OSError, AttributeError):   # (no prctl: the node then outlives a killed launch)
        return
    if os.getppid() != int(parent):     # launch died before the call above
        raise TransportError("the launch that started this node is gone")


class _StopWithLaunch(Observer):
    """A node of a launch that died stops as on one signal: with the others at
    one agreed step (a synchronous run's cut), or after this step."""

    def __init__(self, cuts: "_Cuts | None"):
        self.cuts, self.seen = cuts, False

    def before_step(self, loop, step):
        if _launch_gone.is_set() and not self.seen:
            self.seen = True
            if self.cuts is not None:
                self.cuts.on_signal(signal.SIGHUP)
            else:
                loop.request_stop("signal")


def run_node(spec: NetworkSpec, opts: NodeOptions, *, steps: int | None, seed: int = 0,
             out_dir: Path | None = None, save_state: Path | None = None, load_state: Path | None = None,
             threads: int = 1, progress: bool = False, check_finite: bool = True, observers=()) -> dict:
    """Run node ``opts.node`` of a distributed run through the run loop: the
    network's plan cut for this node (the distribution pass), then prefetch and
    threads as asked; recording, progress, control and the NaN check as in one
    process."""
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
    _stop_with_launch()
    net = build(spec, seed=seed, threads=threads, check_finite=check_finite)
    prefix = f"neurosim/{spec.name}/{opts.run_id}"
    result = {"node": opts.node, "groups": sorted(local), "steps": 0, "stopped": None, "error": None}
    try:
        if load_state is not None:
            checkpoint.load(net, load_state, only=local)
        if out_dir is not None:   # (an async node's source_step streams open during the run)
            out_dir.mkdir(parents=True, exist_ok=True)
        conf = _node_config(opts, peers)
        with open_session(conf) as session:
            fabric = Fabric(session, prefix, opts.node, peers)
            try:
                runner = _NodeRunner(net, fabric, opts, out_dir)
                net.use_plan(runner.plan)
                from .control import ControlServer
                control = ControlServer(session, prefix, opts.node, net, local, save_state)
                # what every node of one run must share: the network as resolved (its hash
                # and parameters), the seed, the mode and the step it starts at
                # (compared in this order: the hash last, for differences the params do not show)
                fabric.start(identity={"params": spec.params, "seed": seed, "mode": opts.mode,
                                       "start_step": net.step_count, "network_hash": spec.hash})
                fabric.wait_for_peers(opts.wait_peers)
                try:
                    fabric.handshake(max(opts.timeout, 5.0))
                except SpecError as e:   # tell the peers why before leaving (they may not have asked yet)
                    fabric.report(net.step_count, end="error", error=str(e), node=opts.node)
                    raise
                obs = [_Control(control)]
                handle_signals = True
                cuts = None
                if peers and opts.mode == "sync":
                    cuts = _Cuts(runner, control, save_state, local)
                    handle_signals = cuts.on_signal
                obs.append(_StopWithLaunch(cuts))
                if cuts is not None:
                    obs.append(cuts)
                obs += [_Backpressure(runner), _Report(fabric, max(1, opts.window // 2)), *observers]
                items = net.record_items(only=local)
                recording = Recording(out_dir, items) if out_dir is not None and items else None
                if recording is not None:
                    obs.append(recording)
                if progress:
                    obs.append(Progress(desc=opts.node))
                outcome = RunLoop(net, steps, obs, handle_signals=handle_signals).run()
                error = outcome.error
                result.update(steps=outcome.steps, stopped=outcome.stopped, error=str(error) if error else None)
                fabric.report(net.step_count, end=result["stopped"], error=result["error"], node=opts.node)
                result["run_s"] = outcome.run_s
                result["steps_per_s"] = outcome.steps_per_s
                if outcome.steady_steps_per_s is not None:
                    result["steady_steps_per_s"] = outcome.steady_steps_per_s
                result["plan"] = list(net.plan.passes)
                result["parallel_generations"] = outcome.parallel
                result["prefetched"] = [t.group.name for t in net.prefetcher.stage] if net.prefetcher else []
                result["recordings"] = recording.recorded if recording is not None else {}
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
        net.close()


def _node_config(opts: NodeOptions, peers: list[str]):
    """The node's Zenoh configuration, refused when it would expose the run:
    an endpoint off loopback on which nobody has to authenticate (unless
    ``--insecure``), or credentials of another node."""
    auth = opts.auth
    if auth is not None and "access_control" in auth and auth["user"] != opts.node:
        raise SpecError(f"--auth: these are the credentials of '{auth['user']}', not of node '{opts.node}'")
    conf = zenoh_config(opts.listen, opts.connect, opts.zenoh_config, auth=auth)
    listen, connect, whole = endpoints_of(conf)
    if peers and not listen and not connect:
        raise SpecError(f"node '{opts.node}' has no endpoint to meet {', '.join(peers)}: give --listen "
                        f"ENDPOINT (e.g. tcp/127.0.0.1:7447) and/or --connect ENDPOINT")
    open_eps = check_exposure(listen, connect, whole, opts.insecure)
    if open_eps and auth is None:
        log.warning("node '%s': %s unauthenticated (any local user can join the run; give --auth FILE)",
                    opts.node, ", ".join(open_eps))
    return conf


def _receives(net):
    for task in net.plan.tasks():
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


def _wait_nodes(procs: dict, codes: dict, timeout: float) -> None:
    """Wait for every node; when one fails, give the others the time to stop by
    themselves, then kill them. SIGTERM or Ctrl-C to this process is passed on to
    every node (they stop at one common step), and the wait goes on."""
    deadline = None
    stopping = []

    def on_term(signum, frame):
        stopping.append(signum)
    main_thread = threading.current_thread() is threading.main_thread()   # (only it may set handlers)
    old = {sig: signal.signal(sig, on_term) for sig in (signal.SIGINT, signal.SIGTERM)} if main_thread else {}
    try:
        while len(codes) < len(procs):
            if stopping:
                for node, (p, _log) in procs.items():
                    if node not in codes:
                        p.send_signal(signal.SIGTERM)
                if deadline is None or len(stopping) > 1:   # a second signal: do not wait long
                    deadline = time.monotonic() + (timeout + 10 if len(stopping) == 1 else 2)
                stopping.clear()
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
    finally:
        for sig, h in old.items():
            signal.signal(sig, h)


def launch(network_file: Path, spec: NetworkSpec, *, steps: int | None, out_dir: Path, seed: int = 0,
           mode: str = "sync", timeout: float = 5.0, save_state: Path | None = None,
           load_state: Path | None = None, overrides: list[str] | None = None,
           extra: list[str] | None = None, on_start=None, authenticate: bool = True) -> dict:
    """Start one OS process per node on this machine, wait for all, gather their
    results in ``out_dir``.

    The nodes meet on loopback only (a full mesh of explicit endpoints, each
    node connecting to those started before it) and
    authenticate with credentials made for this run alone (:mod:`neurosim.auth`;
    the operator's and viewer's ``--auth`` files are in ``out_dir/auth-RUN`` while
    it runs, and deleted after). ``on_start(info)`` is told the run id, the
    endpoints and those files once the nodes are started (and
    ``out_dir/launch.json`` holds them). ``SIGTERM`` or Ctrl-C
    stops every node at one common step (and saves their state when asked).
    ``authenticate=False`` (for measuring what authentication costs) starts the
    nodes on loopback without credentials."""
    if not spec.placement:
        raise SpecError(f"{spec.source}: the network has no placement: section (which node runs which groups)")
    if steps is None:
        # known before any process starts (the nodes would find it only after meeting)
        with build(spec, seed=seed) as net:
            steps = net.default_steps()
        if steps is None:
            raise SpecError(f"{spec.source}: the network has no finite source: give --steps N")
    elif steps < 1:
        raise SpecError(f"--steps {steps}: expected a number of steps ≥ 1")
    nodes = list(spec.placement)
    ports = free_ports(len(nodes))
    run_id = f"r{secrets.token_hex(6)}"
    out_dir.mkdir(parents=True, exist_ok=True)
    auth_dir = out_dir / f"auth-{run_id}"
    creds = write_credentials(auth_dir, placement_of(spec), f"neurosim/{spec.name}/{run_id}") if authenticate else {}
    endpoints = {node: f"tcp/127.0.0.1:{ports[i]}" for i, node in enumerate(nodes)}
    procs = {}
    codes = {}
    try:
        for node in nodes:
            cmd = [sys.executable, "-m", "neurosim.cli", "node", str(network_file), "--node", node,
                   "--run", run_id, "--listen", endpoints[node], "--mode", mode,
                   *(["--auth", str(creds[node])] if creds else []), "--timeout", str(timeout), "--seed", str(seed), "--out", str(out_dir), "--no-progress"]
            # a full mesh in which each pair has one opener (the later node): two
            # authenticated links opened at once between a pair can leave it with
            # no working route (a subscription lost with the link that lost the race)
            for other in nodes[:nodes.index(node)]:
                cmd += ["--connect", endpoints[other]]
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
                                            start_new_session=True,
                                            env={**os.environ, LAUNCH_PID: str(os.getpid())}), log_path)
        info = {"run_id": run_id, "endpoints": endpoints, "operator": creds.get("operator"),
                "viewer": creds.get("viewer"), "pids": {n: p.pid for n, (p, _log) in procs.items()}}
        # how to reach the run while it runs (ctl, watch); no secret in it
        (out_dir / "launch.json").write_text(json.dumps(info, indent=1, default=str))
        if on_start is not None:
            on_start(info)
        _wait_nodes(procs, codes, timeout)
    finally:
        for node, (p, _log) in procs.items():   # (an error in this process: no node outlives it)
            if p.poll() is None:
                p.kill()
                codes.setdefault(node, p.wait())
        shutil.rmtree(auth_dir, ignore_errors=True)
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
                              if k in m.get("groups", [])},
               "start_step": min((m.get("end_step", 0) - m.get("steps", 0) for m in manifests.values()), default=0),
               "spec": spec.to_data()}   # (the resolved network: `neurosim view OUT` replays from it)
    (out_dir / "manifest.json").write_text(json.dumps(summary, indent=1, default=str))
    failed = {n: c for n, c in codes.items() if c}
    if failed:
        first = min(failed, key=lambda n: manifests.get(n, {}).get("end_step", 1 << 62))
        tail = procs[first][1].read_text().strip().splitlines()[-1:] or ["(no output)"]
        raise TransportError(f"node '{first}' exited with status {failed[first]}: {tail[0]}"
                             + (f" (also failed: {', '.join(n for n in failed if n != first)})" if len(failed) > 1 else ""))
    return summary
