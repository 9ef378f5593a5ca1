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
    p = sub.add_parser("view", help="watch a finished run in the browser (neurosim run NET --view: a live one)")
    p.add_argument("target", metavar="RUN_DIR", help="a run folder (the --out of neurosim run)")
    p.add_argument("--listen", metavar="HOST:PORT", help="default 127.0.0.1 and a free port")
    p.add_argument("--rate", type=float, default=30.0, help="steps per second of the replay (default 30)")
    p.add_argument("--no-browser", action="store_true", help="print the URL only, do not open a browser")
    p.set_defaults(func=cmd_view)


def cmd_view(args) -> int:
    from ..errors import SpecError
    target = Path(args.target)
    if not target.exists():
        raise SpecError(f"{target}: no such run folder")
    if not target.is_dir():
        raise SpecError(f"{target}: expected a run folder (the --out of neurosim run); to watch a network "
                        f"as it runs: neurosim run {target} --view")
    if not 0 < args.rate <= 10000:
        raise SpecError(f"--rate {args.rate:g}: expected steps per second in (0, 10000]")
    from .model import Replay
    from .serve import ViewServer, announce, parse_listen
    host, port = parse_listen(args.listen)
    replay = Replay(target, rate=args.rate)
    server = ViewServer(replay, host, port).start()
    announce(server, not args.no_browser)
    print(f"neurosim view: replaying {replay.length} steps of {replay.spec.name} from {target}; Ctrl-C to stop",
          file=sys.stderr, flush=True)
    try:
        while True:
            time.sleep(0.5)
    except KeyboardInterrupt:
        pass
    finally:
        replay.close()
        server.close()
    return 0
