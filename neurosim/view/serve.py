"""Serving a view: the address, the announcement of its URL, and the run
loop observer that serves a live run's page while it runs."""
from __future__ import annotations

import os
import sys
import time

from .model import LiveView
from .server import ViewServer


def parse_listen(text: str | None) -> tuple[str, int]:
    """``HOST:PORT``, ``:PORT`` or ``PORT`` (default host 127.0.0.1, port 0: a free one)."""
    from ..errors import SpecError
    if not text:
        return "127.0.0.1", 0
    host, sep, port = text.rpartition(":")
    if not sep:
        host, port = "", text
    host = host.strip("[]") or "127.0.0.1"
    try:
        p = int(port)
    except ValueError:
        p = -1
    if not 0 <= p < 65536:
        raise SpecError(f"--listen {text}: expected HOST:PORT with a port from 0 to 65535 (0: a free one)")
    return host, p


def announce(server: ViewServer, open_browser: bool) -> None:
    """Print the page's URL (with its token) and open it where there is a screen."""
    print(f"neurosim view: {server.url}", file=sys.stderr, flush=True)
    if server.host not in ("127.0.0.1", "::1", "localhost"):
        print(f"neurosim view: listening on {server.host}, off loopback: anyone who has the URL "
              f"(its token) can watch and change the run", file=sys.stderr, flush=True)
    has_screen = sys.platform in ("darwin", "win32") or os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    if open_browser and has_screen:   # (without a screen, a text browser would take over the terminal)
        import webbrowser
        webbrowser.open(server.url)


class ServedView(LiveView):
    """A :class:`LiveView` that serves its page while the loop runs: the server
    starts with the run (once the network is built) and closes at its end, or,
    with ``keep``, when the user presses Ctrl-C after it."""

    def __init__(self, *, listen: str | None = None, open_browser: bool = True, keep: bool = False,
                 token: str | None = None, **kw):
        super().__init__(**kw)
        self.host, self.port = parse_listen(listen)
        self.open_browser, self.keep, self.token = open_browser, keep, token
        self.server: ViewServer | None = None

    def start(self, loop):
        super().start(loop)
        self.server = ViewServer(self, self.host, self.port, self.token).start()
        announce(self.server, self.open_browser)

    def end(self, loop, outcome):
        super().end(loop, outcome)
        if self.server is None:
            return
        if self.keep:
            print(f"neurosim view: the run has ended ({outcome.stopped}); the page stays at "
                  f"{self.server.url} until Ctrl-C", file=sys.stderr, flush=True)
            try:
                while True:
                    time.sleep(0.5)
            except KeyboardInterrupt:
                pass
        self.server.close()
