"""The live view's command-line parts: ``neurosim run NET --view`` and
``neurosim view RUN_DIR`` (imports stay light: the view loads when used)."""
from __future__ import annotations

import sys
import time
from pathlib import Path


def add_view_args(p) -> None:
    """The ``--view`` options of ``neurosim run``."""
    p.add_argument("--view", action="store_true",
                   help="watch the run in the browser: prints a URL (with its token) to open")
    p.add_argument("--listen", metavar="HOST:PORT",
                   help="the view's address (default 127.0.0.1 and a free port)")
    p.add_argument("--view-paused", action="store_true", help="start paused (press run or step on the page)")
    p.add_argument("--view-keep", action="store_true",
                   help="keep the page open after the run ends, until Ctrl-C")
    p.add_argument("--no-browser", action="store_true", help="print the URL only, do not open a browser")


def view_observers(args, out_dir: Path | None) -> list:
    """The run's observers for its ``--view`` options (none without ``--view``)."""
    if not getattr(args, "view", False):
        for opt in ("listen", "view_paused", "view_keep"):
            if getattr(args, opt, None):
                from ..errors import SpecError
                raise SpecError(f"--{opt.replace('_', '-')} is an option of --view: add --view")
        return []
    from .serve import ServedView, parse_listen
    parse_listen(args.listen)   # (a mistake is refused before the network is built)
    return [ServedView(listen=args.listen, open_browser=not args.no_browser, keep=args.view_keep,
                       paused=args.view_paused, out_dir=out_dir,
                       save_dir=Path(args.save_state) if args.save_state else None)]


def add_view_command(sub) -> None:
    p = sub.add_parser("view", help="watch a finished run, or a running node over Zenoh, in the browser "
                                    "(neurosim run NET --view: a run of this process)")
    p.add_argument("target", metavar="RUN_DIR|NET.yaml",
                   help="a run folder (the --out of neurosim run), or the network of a running node")
    p.add_argument("--listen", metavar="HOST:PORT", help="default 127.0.0.1 and a free port")
    p.add_argument("--rate", type=float, default=30.0, help="steps per second of a replay (default 30)")
    p.add_argument("--no-browser", action="store_true", help="print the URL only, do not open a browser")
    g = p.add_argument_group("a running node (NET.yaml)")
    g.add_argument("--run", help="the run id of the nodes (neurosim launch writes it in OUT/launch.json)")
    g.add_argument("--connect", action="append", metavar="ENDPOINT", help="a node's endpoint; repeatable")
    g.add_argument("--auth", metavar="FILE", help="the viewer's (read only) or the operator's credentials")
    g.add_argument("--zenoh-config", metavar="FILE")
    g.add_argument("--set", action="append", metavar="K=V", help="the --set of the run (its network's name)")
    g.add_argument("--timeout", type=float, default=10.0)
    p.set_defaults(func=cmd_view)


def cmd_view(args) -> int:
    from ..errors import SpecError
    target = Path(args.target)
    if not target.exists():
        raise SpecError(f"{target}: no such run folder or network file")
    if not 0 < args.rate <= 10000:
        raise SpecError(f"--rate {args.rate:g}: expected steps per second in (0, 10000]")
    from .serve import ViewServer, announce, parse_listen
    host, port = parse_listen(args.listen)
    if target.is_dir():
        from .model import Replay
        model = Replay(target, rate=args.rate)
        what = f"replaying {model.length} steps of {model.spec.name} from {target}"
    else:
        if not args.run or not (args.connect or args.zenoh_config):
            raise SpecError(f"{target}: a network file: to watch its running nodes give --run ID and --connect "
                            f"ENDPOINT (and --auth FILE); to watch a run of this process: "
                            f"neurosim run {target} --view")
        from ..auth import read_auth
        from ..cli import _overrides
        from ..spec import load_spec
        from .remote import RemoteView
        spec = load_spec(target, _overrides(args.set))
        model = RemoteView(spec, args.run, args.connect or [], args.zenoh_config,
                           read_auth(args.auth) if args.auth else None, timeout=args.timeout)
        what = f"watching run {args.run} of {spec.name} over Zenoh"
    server = ViewServer(model, host, port).start()
    announce(server, not args.no_browser)
    print(f"neurosim view: {what}; Ctrl-C to stop", file=sys.stderr, flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        model.close()
        server.close()
    return 0
