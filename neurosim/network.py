"""Build: a validated :class:`NetworkSpec` → a runnable :class:`Network` of groups
and links (arrays allocated, kernels bound, step plan made)."""
from __future__ import annotations

import zlib
from pathlib import Path

import numpy as np

from .errors import BuildError, NeurosimError, SpecError, did_you_mean
from .group import Group, InputInfo, Port
from .links import InputLink
from .loop import Observer, Progress, RunLoop, _Call
from .profiling import CompileNotice
from .params import ParamValues, resolve_params
from .registry import GROUPS, RULES, TOPOLOGIES
from .plan import Plan, with_prefetch, with_threads
from .runtime import Scheduler, make_plan
from .spec import NetworkSpec

_KIND = {"float": "f", "bool": "b", "int": "iu", "number": "fiub"}


def _without_own_name(text: str, name: str, type_name: str) -> str:
    """A group's own error text without its leading "group 'name' (type): " or
    "group 'name': " (the location prefix names the group already)."""
    for lead in (f"group '{name}' ({type_name}): ", f"group '{name}': "):
        if text.startswith(lead):
            return text[len(lead):]
    return text


def group_rng(seed: int, name: str) -> np.random.Generator:
    """The generator of one group: keyed by its name, so adding a group does not
    perturb the others."""
    key = zlib.crc32(name.encode("utf-8"))
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed, spawn_key=(key,))))


def build(spec: NetworkSpec, *, seed: int = 0, threads: int = 1, check_finite: bool = True,
          min_parallel_us: float = 150.0, prefetch: bool = False) -> "Network":
    """``prefetch``: compute the open-loop source groups one step ahead on a worker
    thread (same results; see :mod:`neurosim.prefetch`)."""
    return Network(spec, seed=seed, threads=threads, check_finite=check_finite,
                   min_parallel_us=min_parallel_us, prefetch=prefetch)


class Network:
    """Groups, links and the step plan of one network, ready to step."""

    def __init__(self, spec: NetworkSpec, *, seed: int = 0, threads: int = 1,
                 check_finite: bool = True, min_parallel_us: float = 150.0, prefetch: bool = False):
        # refused before anything is built (numpy's own errors name neither option)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise BuildError(f"--seed {seed}: expected an integer ≥ 0 (the root of every group's random "
                             f"generator)")
        if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
            raise BuildError(f"--threads {threads}: expected an integer ≥ 1 (1: no worker thread)")
        self.spec = spec
        self.seed = int(seed)
        self.check_finite = check_finite
        self.step_count = 0
        self.groups: dict[str, Group] = {}
        self.links: list[InputLink] = []
        self._stop_requested: str | None = None
        self.scheduler = Scheduler(threads, min_parallel_us=min_parallel_us)
        self.scheduler.read = self.read
        self.prefetcher = None
        self.steps_taken = 0          # steps computed since the build (a resumed run counts from 0)
        self.calibration = None       # task timings at the end of the run loop's warm-up
        self._first: dict | None = None       # task timings after the first step (see timings())
        self._apart: dict[str, tuple[float, int]] = {}   # later calls that compiled, by task
        try:
            self._build()
            plan = self.base_plan
            if prefetch:
                plan = with_prefetch(plan, self.links, spec.groups)
            self.use_plan(with_threads(plan, threads))
        except BaseException:
            self.close()
            raise

    def use_plan(self, plan: Plan) -> None:
        """Execute ``plan`` from the next step on (a pass's result over this
        network's plan). The prefetched sources are fixed once they started."""
        if self.prefetcher is not None and plan.prefetch != self.scheduler.plan.prefetch:
            raise BuildError("the prefetched sources of a network cannot change once it has run")
        if plan.prefetch and self.prefetcher is None:
            from .prefetch import Prefetcher
            self.prefetcher = Prefetcher(self, plan.prefetch)
        self.scheduler.set_plan(plan)

    def read(self, group: str, output: str) -> np.ndarray:
        """The array through which observers (recorder, watch, viewer) and the
        plan's readers see ``group.output`` as of the current step: the group's own
        output, or its published copy when the group is prefetched."""
        pf = self.prefetcher
        if pf is not None and group in pf.sources:
            return pf.output(group, output)
        return self.groups[group].out[output]

    # ------------------------------------------------------------------ build
    def _build(self):
        spec = self.spec
        order = _setup_order(spec)
        ports: dict[str, dict[str, Port]] = {}
        for name in order:
            gs = spec.groups[name]
            cls = GROUPS.get(gs.type)
            p = resolve_params(cls.params, gs.params, lambda k, n=name: f"groups.{n}.params.{k}")
            size = gs.size
            if size is None and cls.default_size is not None:
                size = (cls.default_size,) if isinstance(cls.default_size, int) else tuple(cls.default_size)
            g = cls(name, p, size, group_rng(self.seed, name))
            infos = {role: [] for role in cls.roles}
            for l in spec.links:
                if l.target != name:
                    continue
                src_ports = ports.get(l.source)
                port = None
                if src_ports is not None:
                    port = _resolve_port(l, src_ports, GROUPS.get(spec.groups[l.source].type))
                infos[l.role].append(InputInfo(l.source + (f".{l.output}" if l.output else ""),
                                               port.shape if port else None,
                                               port.dtype if port else None, l.type))
            try:
                out = g.setup(infos)
            except MemoryError as e:
                raise self._too_big(e, f"setting up groups.{name}", [name, *(l.source for l in spec.links
                                                                          if l.target == name)]) from None
            except NeurosimError as e:
                raise type(e)(f"{gs.mark} groups.{name} ({gs.type}): {_without_own_name(str(e), name, gs.type)}") from None
            except Exception as e:
                raise BuildError(f"{gs.mark} groups.{name} ({gs.type}): setup failed: "
                                 f"{type(e).__name__}: {e}") from e
            if not isinstance(out, dict) or not out or not all(isinstance(v, Port) for v in out.values()):
                raise BuildError(f"groups.{name} ({gs.type}): setup() must return a non-empty "
                                 f"dict of output name → Port, got {out!r}")
            problem = cls.check_ports(out)
            if problem:   # the type's own bug, not the user's: say so
                raise BuildError(f"groups.{name} ({gs.type}): setup() disagrees with the type's declared "
                                 f"outputs: {problem}")
            if g.shape is None:
                main = out.get(cls.main_output) or next(iter(out.values()))
                g.shape = main.shape
            if gs.size is not None and not cls.takes_size(tuple(gs.size), tuple(g.shape)):
                raise BuildError(f"{gs.mark} groups.{name}.size: {gs.type} does not take this size: it "
                                 f"gave {list(gs.size)}, the group's shape is {list(g.shape)} (derived "
                                 f"from its params and inputs; remove `size:` or see `neurosim list {gs.type}`)")
            ports[name] = out
            self.groups[name] = g
            try:
                g.out = {k: np.zeros(v.shape, v.dtype) for k, v in out.items()}
            except (MemoryError, ValueError) as e:   # (ValueError: larger than any array can be)
                raise self._too_big(e, f"the outputs of groups.{name}", [name]) from None
        # Links, in YAML order, bound to their target's roles.
        bound: dict[str, dict[str, list[InputLink]]] = {n: {r: [] for r in GROUPS.get(spec.groups[n].type).roles}
                                                        for n in spec.groups}
        base_dirs = {}
        for i, l in enumerate(spec.links):
            src, tgt = self.groups[l.source], self.groups[l.target]
            port_name = _resolve_port_name(l, ports[l.source], type(src))
            port = ports[l.source][port_name]
            label = f"{l.source}.{port_name} → {l.target} ({l.role})"
            _check_role(l, label, port, tgt)
            topo_cls = TOPOLOGIES.get(l.type)
            base_dir = base_dirs.setdefault(l.mark.file if l.mark else "", Path(l.mark.file).parent
                                            if l.mark else Path.cwd())
            try:
                topo = topo_cls(ParamValues(l.params, topo_cls.params), port.shape, tgt.shape,
                                l.weights, group_rng(self.seed, f"link:{i}:{label}"), label, base_dir)
            except MemoryError as e:
                raise self._too_big(e, f"the weights of links[{i}] ({label}, {l.type})",
                                    [l.target, l.source]) from None
            except NeurosimError as e:
                raise BuildError(f"{l.mark} links[{i}]: {e}") from None
            link = InputLink(l, i, src, port_name, tgt, topo, src.out[port_name])
            if l.learning is not None:
                rule_cls = RULES.get(l.learning["rule"])
                rparams = {k: v for k, v in l.learning.items() if k not in ("rule", "gate")}
                link.rule = rule_cls(ParamValues(rparams, rule_cls.params))
                try:
                    link.rule.check(link)
                except NeurosimError as e:
                    raise BuildError(f"{l.mark} links[{i}]: {e}") from None
                if l.learning["gate"]:
                    gname, _, gout = l.learning["gate"].partition(".")
                    gate_port = _resolve_port_name(l, ports[gname], type(self.groups[gname]), gout or None)
                    link.gate = self.groups[gname].out[gate_port]
            self.links.append(link)
            bound[l.target][l.role].append(link)
        for name, g in self.groups.items():
            g.inputs = {role: tuple(ls) for role, ls in bound[name].items()}
            if any(l.rule is not None for ls in g.inputs.values() for l in ls):
                g.prepare_learning()
        for name, g in self.groups.items():
            try:
                g.init()
            except MemoryError as e:
                raise self._too_big(e, f"initialising groups.{name}", [name]) from None
            except NeurosimError as e:
                raise type(e)(f"groups.{name} ({g.type_name}): {e}") from None
            except Exception as e:
                raise BuildError(f"groups.{name} ({g.type_name}): init failed: {type(e).__name__}: {e}") from e
        finite = {n: [(k, a.reshape(-1)) for k, a in g.out.items() if a.dtype.kind == "f"]
                  for n, g in self.groups.items()}
        self.base_plan = make_plan(self.groups, spec.groups, self.links, spec.scales, self.scheduler, finite,
                                   spec.name)
        # Record targets resolved here, so `neurosim check` catches a bad output name.
        self.record_targets = [self._record_target(r, ports) for r in spec.record]

    def _too_big(self, e: BaseException, what: str, candidates: list[str]) -> BuildError:
        """Memory ran out while building ``what``: blame the largest of the groups
        involved (the one whose size asks for it, usually a huge ``size:``), with
        its file:line, rather than the group that happened to allocate."""
        def neurons(n):
            g = self.groups.get(n)
            shape = g.shape if g is not None and g.shape is not None else self.spec.groups[n].size
            return int(np.prod(shape, dtype=np.float64)) if shape else 0
        name = max(candidates, key=neurons)
        gs = self.spec.groups[name]
        size = f"{neurons(name):,} neurons" + (f" (size: {list(gs.size)})" if gs.size else "")
        return BuildError(f"{gs.mark} groups.{name}: {size} is more than this machine's memory holds "
                          f"({what}: {e}); give it a smaller size")

    def _record_target(self, r, ports) -> tuple[str, str, str, int]:
        """(key, owning group, what, every) of a record entry; ``what`` is the
        output's name, ``state:NAME`` or ``weights:INDEX``."""
        if r.kind == "weights":
            link = self.links[r.link]
            if link.topology.w is None:
                raise BuildError(f"{_record_place(r)}: link {link.label} ({link.topology.type_name}) "
                                 f"has no weights")
            return r.key, link.target.name, f"weights:{r.link}", r.every
        g = self.groups[r.group]
        if r.kind == "state":
            if r.output in type(g).growing:
                raise BuildError(f"{_record_place(r)}: this state array grows as the run goes (its "
                                 f"used part changes size), so it cannot be one recording of fixed shape; "
                                 f"save it with --save-state")
            return r.key, g.name, f"state:{r.output}", r.every
        out = _resolve_port_name(r, ports[r.group], type(g), r.output,
                                 what="record" if r.mark is not None else f"--record {r.key}")
        return f"{r.group}.{out}", g.name, out, r.every

    def record_items(self, only: set[str] | None = None) -> list[tuple[str, object, int]]:
        """(key, array or function giving it, every) of what the spec records, for
        :class:`~neurosim.record.Recorder`; ``only``: of these groups (a node's). A
        learned memory (a link's weights, a recruiting group's state) also records
        its used size over time, as ``KEY.used``."""
        items = []
        for key, owner, what, every in self.record_targets:
            if only is not None and owner not in only:
                continue
            items.append((key, self._reader(owner, what), every))
            g = self.groups[owner]
            if what.partition(":")[0] in ("weights", "state") and type(g).recruits:
                items.append((f"{key}.used", lambda g=g: np.asarray(g.active, np.int64), every))
        return items

    def _reader(self, owner: str, what: str):
        """The array (or the function giving it) of one record target."""
        kind, _, name = what.partition(":")
        if kind == "weights":
            return self.links[int(name)].topology.w
        if kind == "state":
            g = self.groups[owner]
            return lambda: g.state_array(name)
        return self.read(owner, what)

    def observable(self, address: str, where: str = "") -> tuple[str, str, object]:
        """(key, owning group, array or function giving it) of a record address, for
        watching a running network (``neurosim watch``): outputs, ``LINK.w``,
        ``G.state.NAME``. A mistake raises with ``where`` as its place."""
        from .spec import parse_address
        r = parse_address(address, self.spec, where)
        ports = {n: {k: Port(a.shape, a.dtype) for k, a in g.out.items()} for n, g in self.groups.items()}
        key, owner, what, _every = self._record_target(r, ports)
        return key, owner, self._reader(owner, what)

    # ------------------------------------------------------------------- run
    def step(self, *, _ahead: bool = False) -> None:
        """Compute one outer step (raises EndOfData when a source is exhausted)."""
        if self.check_finite:
            # every output is checked after its step and a NaN/inf stops the run naming
            # the group: numpy's overflow/invalid warnings would only print before it
            # (worker threads take this thread's setting with their jobs)
            with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
                self._step(_ahead)
        else:
            self._step(_ahead)
        self.step_count += 1
        self.steps_taken += 1

    def _step(self, ahead: bool) -> None:
        if self.prefetcher is not None:
            self.prefetcher.begin(self.step_count, ahead=ahead)
        self.scheduler.run_step(self.step_count, self.check_finite)

    def default_steps(self) -> int | None:
        lengths = [g.length() for g in self.groups.values()]
        lengths = [n for n in lengths if n is not None]
        return min(lengths) if lengths else None

    def run(self, steps: int | None, *, recorder=None, progress: bool = False,
            handle_signals: bool = False, on_step=None, observers=()) -> int:
        """Run ``steps`` outer steps (``None``: until the sources end) through the
        run loop (:mod:`neurosim.loop`). Returns the number of steps run; raises
        the error that stopped the run. Ctrl-C / SIGTERM (with ``handle_signals``)
        stop cleanly after the current step."""
        obs = list(observers)
        if recorder is not None:
            obs.append(_RecorderCall(recorder))
        if on_step is not None:
            obs.append(_Call(on_step))
        if progress:   # (the bar, and a line saying when its first step compiles kernels)
            obs += [CompileNotice(), Progress()]
        outcome = RunLoop(self, steps, obs, handle_signals=handle_signals).run()
        if outcome.error is not None:
            raise outcome.error
        return outcome.steps

    def request_stop(self, reason: str = "stopped by request") -> None:
        """Stop the run after the step being computed (from a callback, another
        thread or a signal handler); the first reason is kept."""
        if self._stop_requested is None:
            self._stop_requested = reason

    @property
    def stop_requested(self) -> str | None:
        """Why a stop was requested (None: it was not)."""
        return self._stop_requested

    @property
    def stopped_by_signal(self) -> bool:
        return self._stop_requested == "signal"

    @property
    def plan(self) -> Plan | None:
        """The plan the next step runs."""
        return self.scheduler.plan

    @property
    def plan_fixed(self) -> bool:
        """Whether the threads were decided by hand (the run loop then does not measure)."""
        return self.scheduler.fixed

    def close(self) -> None:
        if self.prefetcher is not None:
            self.prefetcher.close()
        self.scheduler.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # ---------------------------------------------------------------- timing
    def reset_timings(self) -> None:
        for task in self.plan.tasks():
            task.time_s, task.calls = 0.0, 0
        self._first = None
        self._apart.clear()

    def mark_first_step(self) -> None:
        """Keep the first step out of :meth:`timings` (the run loop calls this
        after the network's first step, in which the numba kernels load from their
        cache or compile: seconds, against µs for the steps after)."""
        if self._first is None:
            self._first = {t.name: (t.time_s, t.calls) for t in self.plan.tasks()}

    def set_apart(self, task: str, seconds: float, calls: int) -> None:
        """Keep ``calls`` calls of task ``task`` taking ``seconds`` out of
        :meth:`timings`: calls after the first step that compiled a kernel (the run
        loop's compile watch)."""
        s, c = self._apart.get(task, (0.0, 0))
        self._apart[task] = (s + seconds, c + calls)

    def timings(self) -> dict[str, dict]:
        """Per local group: mean µs per call, calls, total seconds — without the
        first step and the calls that compiled a numba kernel after it, when they
        ran through the run loop (``first_s``: the group's time in the first step,
        where its kernels loaded or compiled; ``compile_s``: the calls that compiled
        after it). A group that ran only in such calls shows them."""
        out = {}
        first = self._first or {}
        for task in self.plan.tasks():
            if task.group is None:
                continue
            s0, c0 = first.get(task.name, (0.0, 0))
            s1, c1 = self._apart.get(task.name, (0.0, 0))
            if task.calls <= c0 + c1:
                s0 = c0 = s1 = c1 = 0
            total, calls = task.time_s - s0 - s1, task.calls - c0 - c1
            d = {"mean_us": round(1e6 * total / calls if calls else 0.0, 3), "calls": calls,
                 "total_s": round(total, 6)}
            if c0:
                d["first_s"] = round(s0, 6)
            if c1:
                d["compile_s"] = round(s1, 6)
            out[task.name] = d
        return out

    # ----------------------------------------------------------------- state
    def get_state(self, only: set[str] | None = None, *,
                  _consistent: bool = True) -> tuple[dict[str, np.ndarray], dict]:
        """All learned and dynamic state: group state, outputs, link weights,
        delay buffers (arrays) and RNG states + step counter (JSON). ``only``
        restricts it to some groups and the links that feed them (one node of a
        distributed run)."""
        if self.prefetcher is not None and _consistent:
            self.prefetcher.check_saveable()
        arrays: dict[str, np.ndarray] = {}
        meta: dict = {"step": self.step_count, "rng": {}, "groups": {}, "links": []}
        for name, g in self.groups.items():
            if only is not None and name not in only:
                continue
            st = g.get_state()
            for k, v in st.items():
                arrays[f"group/{name}/{k}"] = np.asarray(v)
            for k, v in g.out.items():
                arrays[f"out/{name}/{k}"] = v.copy()
            meta["rng"][name] = g.rng.bit_generator.state
            meta["groups"][name] = {"type": g.type_name, "state": sorted(st), "version": g.state_version}
        for link in self.links:
            if only is not None and link.target.name not in only:
                continue
            for k, v in link.topology.get_state().items():
                arrays[f"link/{link.index}/{k}"] = v
            for j, h in enumerate(link.history_state()):
                arrays[f"hist/{link.index}/{j}"] = h
            meta["links"].append(link.label)
        return arrays, meta

    def set_state(self, arrays: dict[str, np.ndarray], meta: dict, where: str = "checkpoint",
                  only: set[str] | None = None) -> None:
        """Load what :meth:`get_state` gave; refuses anything incompatible before
        changing a single value (never a partial load)."""
        problems = []
        mine = {n: g.type_name for n, g in self.groups.items() if only is None or n in only}
        theirs = {n: d["type"] for n, d in meta.get("groups", {}).items()}
        if mine != theirs:
            missing = sorted(set(mine) - set(theirs))
            extra = sorted(set(theirs) - set(mine))
            changed = sorted(n for n in set(mine) & set(theirs) if mine[n] != theirs[n])
            if missing:
                problems.append(f"groups not in the checkpoint: {', '.join(missing)}")
            if extra:
                problems.append(f"groups in the checkpoint but not in the network: {', '.join(extra)}")
            for n in changed:
                problems.append(f"group '{n}' is {mine[n]} in the network, {theirs[n]} in the checkpoint")
        for n, d in meta.get("groups", {}).items():
            g = self.groups.get(n)
            if g is not None and n in mine and mine[n] == d["type"] and d.get("version", 1) != g.state_version:
                problems.append(f"group '{n}' ({g.type_name}) has state version {d.get('version', 1)} in the "
                                f"checkpoint, {g.state_version} in this build (its state changed meaning: "
                                f"the checkpoint cannot be resumed; start a new run)")
        links = [l for l in self.links if only is None or l.target.name in only]
        labels = [l.label for l in links]
        if labels != meta.get("links"):
            problems.append("the links differ (checkpoint: " + "; ".join(meta.get("links", [])) +
                            " — network: " + "; ".join(labels) + ")")
        if not problems:
            current, _ = self.get_state(only, _consistent=False)  # (shapes only)
            for k, v in current.items():
                if k not in arrays:
                    problems.append(f"missing array '{k}'")
                elif not _fits(arrays[k], v, self._grows(k)):
                    problems.append(f"'{k}' is {np.asarray(arrays[k]).dtype}{list(np.shape(arrays[k]))} in "
                                    f"the checkpoint, {np.asarray(v).dtype}{list(np.shape(v))} in the network")
            for k in arrays:
                if k not in current:
                    problems.append(f"unexpected array '{k}'")
        if problems:
            raise BuildError(f"{where}: incompatible with network '{self.spec.name}': " + "; ".join(problems[:8])
                             + (f" (and {len(problems) - 8} more)" if len(problems) > 8 else ""))
        for name, g in self.groups.items():
            if only is not None and name not in only:
                continue
            prefix = f"group/{name}/"
            g.set_state({k[len(prefix):]: v for k, v in arrays.items() if k.startswith(prefix)})
            for k, a in g.out.items():
                np.copyto(a, arrays[f"out/{name}/{k}"])
            g.rng.bit_generator.state = meta["rng"][name]
        for link in links:
            st = {k.split("/", 2)[2]: v for k, v in arrays.items() if k.startswith(f"link/{link.index}/")}
            if st:
                link.topology.set_state(st)
            link.set_history([arrays[f"hist/{link.index}/{j}"] for j in range(link.delay)])
        self.step_count = int(meta["step"])
        if self.prefetcher is not None:
            self.prefetcher.refresh()


    def _grows(self, key: str) -> bool:
        """Whether checkpoint array ``key`` is a group's growing state (any length)."""
        kind, name, rest = (key.split("/", 2) + ["", ""])[:3]
        return kind == "group" and name in self.groups and rest in type(self.groups[name]).growing


def _fits(saved, current, grows: bool) -> bool:
    """A checkpoint array fits the network's: same dtype, and the same shape (only
    the trailing axes for a growing array, whose length is its used count)."""
    saved, current = np.asarray(saved), np.asarray(current)
    if saved.dtype != current.dtype or saved.ndim != current.ndim:
        return False
    return saved.shape[1:] == current.shape[1:] if grows and saved.ndim else saved.shape == current.shape


class _RecorderCall(Observer):
    """A :class:`~neurosim.record.Recorder` the caller opened and closes, as an observer."""

    profile_as = "recording"

    def __init__(self, recorder):
        self.recorder = recorder

    def after_step(self, loop, step):
        self.recorder.record(step)


def _setup_order(spec: NetworkSpec) -> list[str]:
    """Groups in dataflow order (delay-0 DAG), ties in YAML order."""
    import networkx as nx
    g = spec.delay0_graph()
    pos = {n: i for i, n in enumerate(spec.groups)}
    return list(nx.lexicographical_topological_sort(g, key=pos.get))


def _record_place(r) -> str:
    """Where a record entry was asked for: its file:line, or the --record option."""
    return f"{r.mark} record: {r.key}" if r.mark is not None else f"--record {r.key}"


def _resolve_port_name(l, ports: dict[str, Port], cls, output: str | None = "__link__",
                       what: str = "links") -> str:
    out = l.output if output == "__link__" else output
    where = f"{l.mark} {what}" if l.mark is not None else what
    if out is None:
        if cls.main_output in ports:
            return cls.main_output
        if len(ports) == 1:
            return next(iter(ports))
        raise SpecError(f"{where}: group '{getattr(l, 'source', getattr(l, 'group', '?'))}' has "
                        f"several outputs ({', '.join(ports)}); name one as group.output")
    if out not in ports:
        gname = getattr(l, "source", None) or getattr(l, "group", "?")
        raise SpecError(f"{where}: group '{gname}' has no output '{out}'"
                        f"{did_you_mean(out, ports)} (outputs: {', '.join(ports)})")
    return out


def _resolve_port(l, ports, cls) -> Port:
    return ports[_resolve_port_name(l, ports, cls)]


def _check_role(l, label: str, port: Port, tgt: Group) -> None:
    decl = type(tgt).roles[l.role]
    where = f"{l.mark} links: {label}"
    if decl.dtype is not None and port.dtype.kind not in _KIND[decl.dtype]:
        raise BuildError(f"{where}: role '{l.role}' of {tgt.type_name} expects {decl.dtype} values, "
                         f"the source output is {port.dtype}")
    if decl.ndim is not None:
        ok = (len(port.shape) in decl.ndim) if isinstance(decl.ndim, tuple) else len(port.shape) == decl.ndim
        if not ok:
            raise BuildError(f"{where}: role '{l.role}' of {tgt.type_name} expects a {decl.ndim}-D input, "
                             f"the source output has shape {port.shape}")
    if decl.size is not None and port.size != decl.size:
        raise BuildError(f"{where}: role '{l.role}' of {tgt.type_name} expects {decl.size} value(s), "
                         f"the source output has shape {port.shape}")


