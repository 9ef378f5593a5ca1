"""A headless Chromium for the view's tests and benchmark: Playwright for
Python driving the system's ``chromium`` (Debian's package), never a browser
that Playwright downloads."""
from __future__ import annotations

import os
import shutil

# Without these, Chromium tries the network at start (updates, sync), which a
# closed machine refuses many times over; as root it needs --no-sandbox.
CHROMIUM_ARGS = ["--headless=new", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def chromium_path() -> str | None:
    return os.environ.get("NEUROSIM_CHROMIUM") or shutil.which("chromium") or shutil.which("chromium-browser")


def missing() -> str | None:
    """What is missing to drive a browser (None: nothing)."""
    try:
        import playwright.sync_api  # noqa: F401
    except ImportError:
        return "Playwright for Python is not installed (pip install playwright; no browser download needed)"
    if chromium_path() is None:
        return "no chromium on PATH (Debian: apt-get install chromium; or set NEUROSIM_CHROMIUM)"
    return None


class Browser:
    """``with Browser() as b: page = b.page(url)`` — one headless Chromium."""

    def __enter__(self):
        why = missing()
        if why:
            raise RuntimeError(why)
        from playwright.sync_api import sync_playwright
        self._pw = sync_playwright().start()
        self.browser = self._pw.chromium.launch(executable_path=chromium_path(), args=CHROMIUM_ARGS)
        return self

    def page(self, url: str | None = None, width: int = 1400, height: int = 900):
        # bypass_csp: the driver's own wait_for_function evaluates strings, which the
        # page's policy forbids to everything else
        ctx = self.browser.new_context(viewport={"width": width, "height": height}, bypass_csp=True)
        page = ctx.new_page()
        page.errors = []
        page.on("pageerror", lambda e: page.errors.append(str(e)))
        if url is not None:
            page.goto(url)
        return page

    def __exit__(self, *exc):
        self.browser.close()
        self._pw.stop()
        return False
