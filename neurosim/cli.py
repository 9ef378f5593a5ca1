"""The ``neurosim`` command line.

A user's mistake (bad YAML, unknown type, missing data, incompatible checkpoint)
prints one message and exits 2; a failure while running exits 1; neither prints
a Python traceback unless ``--debug`` is given."""
from __future__ import annotations

import argparse
import json
import logging
import sys
import time
from importlib.metadata import entry_points
from pathlib import Path

from .errors import NeurosimError, SpecError
from .view.cli import add_view_args, add_view_command, view_observers
from .yamlio import parse_scalar

PROJECT_ROOT = Path(__file__).resolve().parents[1]
DEFAULT_NETWORK = "world_views.yaml"


def default_network() -> Path:
    for base in (Path.cwd() / "networks", PROJECT_ROOT / "networks"):
        if (base / DEFAULT_NETWORK).exists():
            return base / DEFAULT_NETWORK
    raise SpecError(f"no network given and the default networks/{DEFAULT_NETWORK} was not found "
                    f"(looked in {Path.cwd() / 'networks'} and {PROJECT_ROOT / 'networks'})")


def _overrides(items) -> dict:
    out = {}
    for item in items or []:
        if "=" not in item:
            raise SpecError(f"--set {item}: expected name=value (e.g. --set vigilance=0.9)")
        k, v = item.split("=", 1)
        out[k.strip()] = parse_scalar(v)
    return out


def _records(text) -> list[str]:
    return [r.strip() for r in (text or "").split(",") if r.strip()]


def _load(args):
    from .spec import load_spec
    path = Path(args.network) if getattr(args, "network", None) else default_network()
    return load_spec(path, _overrides(getattr(args, "set", None)), record=_records(getattr(args, "record", None)))


# ------------------------------------------------------------------ commands
def cmd_run(args):
    from . import session
    from .profiling import CompileNotice, Profiler
    if args.steps is not None and args.steps < 1:   # 0 steps would leave an empty run folder
        raise SpecError(f"--steps {args.steps}: expected a number of steps ≥ 1 (or leave --steps out to "
                        f"run until the sources end)")
    spec = _load(args)
    out = Path(args.out) if args.out else Path("runs") / f"{spec.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    profiler = Profiler() if args.profile else None   # (first: it times the observers after it)
    observers = ([profiler] if profiler is not None else []) + list(view_observers(args, out))
    with CompileNotice() as notice:   # (from the build on: a few groups call kernels when they set up)
        res = session.run(spec, steps=args.steps, seed=args.seed, out_dir=out, threads=args.threads,
                          load_state=Path(args.load_state) if args.load_state else None,
                          save_state=Path(args.save_state) if args.save_state else None,
                          check_finite=not args.no_check_finite, prefetch=args.prefetch,
                          progress=not args.no_progress, handle_signals=True,
                          observers=observers + [notice])
    m = res.manifest
    print(f"{spec.name}: {m['steps']} steps in {m['run_s']:.2f} s ({_rate(m['steps_per_s'], m['run_s'], notice)}), "
          f"{m['stopped']}; results in {out}")
    if profiler is not None:
        print(_profile_table(profiler.report))
    if args.save_state and m["stopped"] != "error":
        print(f"state saved to {args.save_state}")
    return 0


def _rate(steps_per_s, run_s: float, notice) -> str:
    """The rate of a run without its first step, where the kernels compile (or
    load from the cache: ~0.5 s), and what that step took when it matters:
    "1.31 s compiling 3 kernels, then 2311.2 steps/s"."""
    steady = notice.steady_steps_per_s
    if steady is None:
        return f"{steps_per_s} steps/s"
    if notice.kernels:
        return (f"{notice.seconds:.2f} s compiling {notice.kernels} kernel{'s' * (notice.kernels > 1)}, "
                f"then {steady} steps/s")
    if notice.first_s is not None and notice.first_s >= max(0.1, 0.1 * run_s):
        return f"first step {notice.first_s:.2f} s, then {steady} steps/s"
    return f"{steady} steps/s"


_LINES = (("links_s", "links (projections, delay buffers)"), ("learning_s", "learning (rules)"),
          ("recording_s", "recording"), ("scheduler_s", "scheduler (plan, NaN checks, hand-offs)"),
          ("waiting_s", "waiting (remote inputs, backpressure)"))


def _profile_table(r: dict) -> str:
    """The whole run time of ``r`` (a :class:`~neurosim.profiling.Profiler` report),
    line by line: what was set apart (the first step, later compilations), then
    the shares of the other steps."""
    def k(n):
        return f"{n} kernel{'s' * (n != 1)}"
    first = (f"first step, compiling {k(r['first_step_kernels'])}" if r["first_step_kernels"] else
             "first step (kernels loaded from the cache)")
    if r.get("waits_for_peers"):
        first += " and the peers' first messages"
    apart = [(first, r["first_step_s"])]
    apart += [(f"step {c['step']}, compiling {k(c['kernels'])}", c["seconds"]) for c in r["compiling"]]
    steady = r["steady_s"]
    groups = sorted(r["groups"].items(), key=lambda kv: -kv[1]["total_s"])
    rows = [("groups (compute)", sum(g["total_s"] for g in r["groups"].values()))]
    rows += [(label, r[key]) for key, label in _LINES]
    if abs(r["overlap_s"]) > 5e-5:
        rows.append(("overlapped on worker threads (−)", -r["overlap_s"]))
    rows.append(("other (run loop, progress bar, observers)", r["other_s"]))
    w = max([len(a) + 2 for a, _ in apart] + [len(a) + 2 for a, _ in rows] + [len(n) + 4 for n in r["groups"]])

    def line(label, total, calls="", mean="", share=True):
        pct = f"{100 * total / steady:>5.1f}%" if share and steady > 0 else ""
        return f"{label:<{w}}  {calls:>8}  {mean:>10}  {total:>9.4f}  {pct:>6}".rstrip()

    out = [f"{'':<{w}}  {'calls':>8}  {'mean µs':>10}  {'total s':>9}  {'share':>6}",
           "set apart (not in the shares):"]
    out += [line("  " + a, s, share=False) for a, s in apart]
    out.append(line(f"the other {r['steady_steps']} steps:", steady))
    for label, total in rows:
        out.append(line("  " + label, total))
        if label == "groups (compute)":
            out += [line(f"    {n}", g["total_s"], str(g["calls"]), f"{g['mean_us']:.2f}") for n, g in groups]
    out.append(line("total", sum(s for _a, s in apart) + sum(t for _l, t in rows), share=False)
               + f"  (the run: {r['steps']} steps, {r['run_s']:.4f} s)")
    return "\n".join(out)


def cmd_check(args):
    from .network import build
    spec = _load(args)
    net = build(spec, seed=args.seed)
    net.close()
    print(f"{spec.source}: network '{spec.name}' is valid: {len(spec.groups)} groups, {len(spec.links)} links"
          + (f", {len(spec.scales)} inner scale(s)" if spec.scales else "")
          + (f", {len(spec.placement)} nodes" if spec.placement else ""))
    return 0


def cmd_plan(args):
    from .describe import plan_text
    from .network import build
    spec = _load(args)
    net = build(spec, seed=args.seed, threads=args.threads, prefetch=args.prefetch and not args.node)
    try:
        if args.node:
            from .distributed import node_plan, placement_of
            if args.node not in placement_of(spec):
                from .errors import did_you_mean
                nodes = placement_of(spec)
                raise SpecError(f"--node {args.node}: no such node{did_you_mean(args.node, nodes)} "
                                f"(nodes: {', '.join(nodes)})")
            net.use_plan(node_plan(net, args.node, prefetch=args.prefetch))
        elif args.measure:
            from .loop import RunLoop
            steps = RunLoop.WARMUP + RunLoop.MEASURE
            if args.prefetch:
                from .prefetch import Prefetcher
                steps = max(steps, Prefetcher.CALIBRATION[1] + 1)
            net.run(steps)
        print(plan_text(net))
    finally:
        net.close()
    return 0


def cmd_graph(args):
    from .describe import graph_dot, write_graph
    spec = _load(args)
    if args.output:
        write_graph(spec, args.output)
        print(f"wrote {args.output}")
    else:
        sys.stdout.write(graph_dot(spec))
    return 0


def cmd_list(args):
    from .describe import _describe, list_text
    from .registry import GROUPS, RULES, TOPOLOGIES
    name = args.type
    if name is not None and not any(name in reg for reg in (GROUPS, TOPOLOGIES, RULES)):
        # a family (`basic`, `io.`): its types, as the whole list shows them
        family = [(n, cls) for n, cls in GROUPS.items() if n.startswith(name.rstrip(".") + ".")]
        if family:
            print(f"Group types of the {name.rstrip('.')} family:")
            print("\n".join(_describe(GROUPS, cls, full=False) for _n, cls in family))
            print("\n`neurosim list TYPE` shows the whole documentation of one type.")
            return 0
    print(list_text(name))
    return 0


def cmd_schema(args):
    from .schema import json_schema
    text = json.dumps(json_schema(), indent=1)
    if args.output:
        Path(args.output).write_text(text)
        print(f"wrote {args.output}")
    else:
        print(text)
    return 0


def cmd_plot(args):
    from .plot import plot_run
    out = plot_run(args.run_dir, args.output, outputs=_records(args.outputs), log=args.log)
    print(f"wrote {out}")
    return 0


def _node_options(args, node):
    from .distributed import NodeOptions
    return NodeOptions(node=node, mode=args.mode, timeout=args.timeout, wait_peers=args.wait_peers,
                       window=args.window, run_id=args.run, listen=args.listen or [],
                       connect=args.connect or [], zenoh_config=args.zenoh_config, prefetch=args.prefetch,
                       auth=_auth(args), insecure=args.insecure)


def _auth(args):
    from .auth import read_auth
    return read_auth(args.auth) if getattr(args, "auth", None) else None


def cmd_node(args):
    from .distributed import run_node
    from .profiling import CompileNotice, Profiler
    spec = _load(args)
    profiler = Profiler() if args.profile else None
    with CompileNotice(prefix=f"node {args.node}: ") as notice:
        res = run_node(spec, _node_options(args, args.node), steps=args.steps, seed=args.seed,
                       out_dir=Path(args.out) if args.out else None,
                       save_state=Path(args.save_state) if args.save_state else None,
                       load_state=Path(args.load_state) if args.load_state else None,
                       threads=args.threads, progress=not args.no_progress,
                       check_finite=not args.no_check_finite,
                       observers=[ob for ob in (profiler, notice) if ob is not None])
    print(f"node {args.node}: {res['steps']} steps ({_rate(res['steps_per_s'], res.get('run_s') or 0.0, notice)}), "
          f"{res['stopped']}")
    if profiler is not None and profiler.report is not None:
        print(_profile_table(profiler.report))
    return 0


def cmd_warmup(args):
    from .warmup import summary, warmup

    def say(text, end="\n"):
        print(text, end=end, flush=True)
    done = warmup([Path(n) for n in args.networks], steps=args.steps, say=say, first=DEFAULT_NETWORK)
    print(summary(done))
    return 0


def cmd_launch(args):
    from .distributed import launch
    spec = _load(args)
    out = Path(args.out) if args.out else Path("runs") / f"{spec.name}-{time.strftime('%Y%m%d-%H%M%S')}"
    res = launch(Path(args.network), spec, steps=args.steps, out_dir=out, seed=args.seed, mode=args.mode,
                 timeout=args.timeout, save_state=Path(args.save_state) if args.save_state else None,
                 load_state=Path(args.load_state) if args.load_state else None, overrides=args.set,
                 extra=["--record", args.record] if args.record else None, on_start=_announce(args.network))
    for n, info in res["nodes"].items():
        print(f"node {n}: {info['steps']} steps ({info['steps_per_s']} steps/s), {info['stopped']}")
    print(f"results in {out}")
    return 0


def _announce(network):
    def say(info):
        first = next(iter(info["endpoints"].values()))
        print(f"run {info['run_id']}: nodes on loopback, authenticated with credentials made for this run.\n"
              f"  control: neurosim ctl {network} status --run {info['run_id']} --connect {first} "
              f"--auth {info['operator']}\n"
              f"  (the viewer's read-only credentials: {info['viewer']}; both are deleted when the run ends)",
              flush=True)
    return say


def cmd_auth(args):
    from .auth import write_credentials
    from .distributed import placement_of
    spec = _load(args)
    files = write_credentials(Path(args.output), placement_of(spec), _prefix(spec, args.run or "*"))
    for user, f in files.items():
        role = "node" if user in placement_of(spec) else user
        print(f"{role:8s} {user}: --auth {f}")
    print(f"copy each node's file and {Path(args.output) / 'users.txt'} to its machine only (they are secrets)")
    return 0


def _prefix(spec, run):
    return f"neurosim/{spec.name}/{run}"


def _node_for(spec, group, node):
    from .distributed import node_of
    where = node_of(spec)
    if node:
        return node
    if group not in where:
        from .errors import did_you_mean
        raise SpecError(f"no group '{group}' in {spec.source}{did_you_mean(group, where)}")
    return where[group]


def cmd_ctl(args):
    from .control import request
    spec = _load(args)
    params = ""
    if args.command_name == "param":
        target, _, value = (args.arg or "").partition("=")
        group, _, name = target.partition(".")
        params = f"group={group}&name={name}" + (f"&value={value}" if value else "")
        node = _node_for(spec, group, args.node)
    else:
        from .distributed import placement_of
        nodes = list(placement_of(spec))
        if not args.node and len(nodes) > 1:
            raise SpecError(f"--node NAME is required for this command (nodes: {', '.join(nodes)})")
        node = args.node or nodes[0]   # one node (a network without placement: main)
        if args.command_name == "save" and args.arg:
            raise SpecError(f"ctl save {args.arg}: a node saves only to the --save-state folder it was "
                            f"started with (no folder is taken from the network)")
    auth = _auth(args)
    from .auth import VIEWER, VIEWER_COMMANDS
    if auth is not None and auth["user"] == VIEWER and args.command_name not in VIEWER_COMMANDS:
        raise SpecError(f"ctl {args.command_name}: the viewer's credentials may only ask "
                        f"{' and '.join(VIEWER_COMMANDS)}; give the operator's --auth file")
    reply = request(_prefix(spec, args.run), node, args.command_name, params, args.connect or [],
                    args.zenoh_config, args.timeout, auth=auth)
    print(json.dumps(reply, indent=1))
    return 0


def cmd_watch(args):
    from .control import watch
    from .spec import parse_address
    spec = _load(args)
    r = parse_address(args.output, spec, f"watch {args.output}")   # an output, LINK.w or G.state.NAME
    group = spec.links[r.link].target if r.kind == "weights" else r.group
    node = _node_for(spec, group, args.node)
    watch(_prefix(spec, args.run), node, args.output, args.connect or [], args.zenoh_config,
          count=args.count, timeout=args.timeout, auth=_auth(args))
    return 0


def _net_args(p, network_optional=True):
    p.add_argument("network", nargs="?" if network_optional else None,
                   help=f"the network YAML file (default: networks/{DEFAULT_NETWORK})" if network_optional
                   else "the network YAML file")
    p.add_argument("--set", action="append", metavar="K=V",
                   help="override a network param (vigilance=0.9) or any field by dotted path "
                        "(groups.pr.params.threshold=0.8); repeatable")


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="neurosim", description="Neural architectures of robot "
                                     "navigation as YAML graphs of groups and links.")
    parser.add_argument("--debug", action="store_true", help="show Python tracebacks")
    parser.add_argument("-v", "--verbose", action="store_true", help="log what happens")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("run", help="run a network headless")
    _net_args(p)
    p.add_argument("--steps", type=int, help="outer steps to run (default: until the sources end)")
    p.add_argument("--seed", type=int, default=0, help="root seed (default 0)")
    p.add_argument("--record", metavar="G[.OUT],...", help="outputs to record, added to the file's record:")
    p.add_argument("--out", metavar="DIR", help="run directory (default runs/NETWORK-TIME)")
    p.add_argument("--threads", type=int, default=1, help="worker threads (default 1)")
    p.add_argument("--prefetch", action="store_true",
                   help="compute the open-loop sources (robot, camera, dataset) one step ahead on a thread")
    p.add_argument("--profile", action="store_true",
                   help="print where the run's time went: each group, links, learning, recording, "
                        "scheduler, waiting, other (the first step, which compiles, set apart)")
    p.add_argument("--load-state", metavar="DIR", help="start from a checkpoint")
    p.add_argument("--save-state", metavar="DIR", help="save a checkpoint at the end (or on Ctrl-C)")
    p.add_argument("--no-check-finite", action="store_true", help="do not check outputs for NaN/inf")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_view_args(p)
    p.set_defaults(func=cmd_run)

    p = sub.add_parser("check", help="validate a network (spec and build) without running it")
    _net_args(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--record", metavar="G[.OUT],...", help="also check these record addresses (as run --record)")
    p.set_defaults(func=cmd_check)

    p = sub.add_parser("plan", help="print the step plan the run options produce: passes, generations, "
                                    "scales, learning, delays")
    _net_args(p)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--threads", type=int, default=1, help="worker threads (as run --threads)")
    p.add_argument("--prefetch", action="store_true", help="as run --prefetch")
    p.add_argument("--node", metavar="NAME", help="the plan of one node of placement: (as neurosim node)")
    p.add_argument("--measure", action="store_true",
                   help="run the first steps, as a run does, and print the plan they choose "
                        "(generations in parallel, the prefetch worker's share)")
    p.set_defaults(func=cmd_plan)

    p = sub.add_parser("graph", help="draw the network (-o net.png|.svg|.dot; DOT on stdout otherwise)")
    _net_args(p)
    p.add_argument("-o", "--output", metavar="FILE")
    p.set_defaults(func=cmd_graph)

    p = sub.add_parser("list", help="list group types, link types and learning rules with their params")
    p.add_argument("type", nargs="?", help="one type to document in full")
    p.set_defaults(func=cmd_list)

    p = sub.add_parser("schema", help="print the JSON Schema of network files (for editors)")
    p.add_argument("-o", "--output", metavar="FILE")
    p.set_defaults(func=cmd_schema)

    p = sub.add_parser("plot", help="plot a run directory: small outputs as lines, others as heatmaps "
                                    "of the neurons ever active, over steps; timings")
    p.add_argument("run_dir")
    p.add_argument("-o", "--output", metavar="FILE.png", help="default RUN_DIR/activity.png")
    p.add_argument("--outputs", metavar="G.OUT,...",
                   help="only these recordings, in this order (G for G.out; default all, with the timings)")
    p.add_argument("--log", action="store_true", help="logarithmic colour scale and y axis")
    p.set_defaults(func=cmd_plot)

    def dist_args(p):
        p.add_argument("--steps", type=int, help="outer steps (default: until the sources end)")
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--out", metavar="DIR", help="run directory (recordings, manifests)")
        p.add_argument("--mode", default="sync", choices=("sync", "async"),
                       help="sync: bit-identical to one process; async: latest value (live robots)")
        p.add_argument("--timeout", type=float, default=5.0,
                       help="seconds without an answer before a peer counts as gone (default 5)")
        p.add_argument("--record", metavar="G[.OUT],...", help="outputs to record, added to the file's record:")
        p.add_argument("--save-state", metavar="DIR", help="save each node's state (DIR/NODE with launch)")
        p.add_argument("--load-state", metavar="DIR", help="start each node from its saved state")

    p = sub.add_parser("node", help="run one node of a distributed network (see placement:)")
    _net_args(p, network_optional=False)
    p.add_argument("--node", required=True, help="the node to run (a key of placement:)")
    dist_args(p)
    p.add_argument("--run", default="main", help="run id: nodes of one run share it (default main)")
    p.add_argument("--listen", action="append", metavar="ENDPOINT", help="e.g. tcp/0.0.0.0:7447; repeatable")
    p.add_argument("--connect", action="append", metavar="ENDPOINT", help="e.g. tcp/HOST:7447; repeatable")
    p.add_argument("--zenoh-config", metavar="FILE", help="a Zenoh JSON5 config (TLS, access control, ...)")
    p.add_argument("--auth", metavar="FILE", help="this node's credentials and the run's access control "
                                                  "(made by neurosim auth)")
    p.add_argument("--insecure", action="store_true",
                   help="accept endpoints off loopback on which nobody has to authenticate")
    p.add_argument("--wait-peers", type=float, default=30.0, help="seconds to wait for the other nodes")
    p.add_argument("--window", type=int, default=16, help="max steps a producer runs ahead (sync; default 16)")
    p.add_argument("--threads", type=int, default=1, help="worker threads (default 1)")
    p.add_argument("--prefetch", action="store_true",
                   help="compute this node's open-loop sources one step ahead on a thread")
    p.add_argument("--no-check-finite", action="store_true", help="do not check outputs for NaN/inf")
    p.add_argument("--no-progress", action="store_true")
    p.add_argument("--profile", action="store_true", help="as run --profile (waiting: for the other nodes)")
    p.set_defaults(func=cmd_node)

    p = sub.add_parser("warmup", help="compile the numba kernels of networks ahead of their first run "
                                      "(fills numba's cache; later runs load them)")
    p.add_argument("networks", nargs="*", metavar="NET.yaml",
                   help="networks to warm (default: every network of networks/ and examples/ that builds here)")
    p.add_argument("--steps", type=int,
                   help="steps run per network (default: 3, and up to 50 when they compiled something)")
    p.set_defaults(func=cmd_warmup)

    p = sub.add_parser("launch", help="run every node of a distributed network on this machine")
    _net_args(p, network_optional=False)
    dist_args(p)
    p.set_defaults(func=cmd_launch)

    p = sub.add_parser("auth", help="make credentials for the nodes, operator and viewer of a distributed "
                                    "network (for neurosim node/ctl/watch --auth)")
    _net_args(p, network_optional=False)
    p.add_argument("-o", "--output", required=True, metavar="DIR", help="a new folder (owner-only)")
    p.add_argument("--run", help="only for this run id (default: any run of the network)")
    p.set_defaults(func=cmd_auth)

    def fabric_args(p):
        p.add_argument("--run", default="main", help="run id of the nodes (default main)")
        p.add_argument("--node", help="the node (default: the one that runs the group)")
        p.add_argument("--connect", action="append", metavar="ENDPOINT", help="a node's endpoint; repeatable")
        p.add_argument("--zenoh-config", metavar="FILE")
        p.add_argument("--auth", metavar="FILE", help="the operator's or viewer's credentials (neurosim auth, "
                                                      "or the files neurosim launch prints)")
        p.add_argument("--timeout", type=float, default=10.0)

    p = sub.add_parser("ctl", help="control a running node: status, stop, save, param G.P[=V]")
    _net_args(p, network_optional=False)
    p.add_argument("command_name", choices=("status", "stop", "save", "param"), metavar="COMMAND",
                   help="status | stop | save (to the node's --save-state folder) | param GROUP.PARAM[=VALUE]")
    p.add_argument("arg", nargs="?", help="GROUP.PARAM[=VALUE] for param")
    fabric_args(p)
    p.set_defaults(func=cmd_ctl)

    p = sub.add_parser("watch", help="print a running group's output live, from another process")
    _net_args(p, network_optional=False)
    p.add_argument("output", metavar="GROUP[.OUTPUT]")
    fabric_args(p)
    p.add_argument("--count", type=int, help="stop after this many steps")
    p.set_defaults(func=cmd_watch)

    add_view_command(sub)

    # Commands contributed by packages (e.g. `neurosim world` from groups.io.world).
    for ep in entry_points(group="neurosim.commands"):
        try:
            ep.load()(sub)
        except Exception as e:  # a broken plugin must not break the whole CLI
            logging.getLogger(__name__).warning("command plugin %s failed to load: %s", ep.name, e)
    return parser


def main(argv=None) -> int:
    parser = make_parser()
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO if args.verbose else logging.WARNING,
                        format="%(levelname)s %(name)s: %(message)s")
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except NeurosimError as e:
        if args.debug:
            raise
        print(f"neurosim: error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("neurosim: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
