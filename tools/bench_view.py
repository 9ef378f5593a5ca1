"""The live view, measured in headless Chromium (``python tools/bench.py view``).

- ``view_updates_per_s``, ``view_latency_ms`` (median step-to-screen): a fast
  network with a 100×100 field (its detail open on the page: a 100×100 heatmap)
  and 8 other groups (their thumbnails), so that the view, not the network, is
  the limit.
- ``view_slowdown``: the LPMP network (``networks/lpmp.yaml``) without the view
  and with the page open on its camera, in this one process (steady steps/s,
  the first steps — compilation — left out), alternated three times to share the
  machine's noise (medians; each run's figure is listed too);
  ``view_lpmp_updates_per_s``, ``view_lpmp_latency_ms`` and the cores Chromium
  used meanwhile beside it.
"""
from __future__ import annotations

import statistics
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

FAST = """\
network: view_bench
doc: a 100×100 field and 8 other groups, for the view's benchmark
groups:
  points: {type: basic.clusters, size: 8}
  field:  {type: basic.leaky, size: [100, 100], params: {tau: 2.0}}
  a1: {type: basic.leaky, size: 64}
  a2: {type: basic.leaky, size: 64}
  a3: {type: basic.leaky, size: 64}
  a4: {type: basic.leaky, size: 64}
  a5: {type: basic.leaky, size: 64}
  a6: {type: basic.leaky, size: 64}
  a7: {type: basic.leaky, size: 64}
links:
  - {from: points, to: field, type: one_to_all, weights: {init: uniform, low: 0, high: 1}}
  - {from: points, to: a1, type: one_to_all, weights: {init: uniform, low: 0, high: 1}}
  - {from: a1, to: a2, type: one_to_one}
  - {from: a2, to: a3, type: one_to_one}
  - {from: a3, to: a4, type: one_to_one}
  - {from: a4, to: a5, type: one_to_one}
  - {from: a5, to: a6, type: one_to_one}
  - {from: a6, to: a7, type: one_to_one}
"""


def _served_run(spec, steps, view, *more):
    """``spec`` run in a thread with ``view`` (and ``more`` observers), once its page is served."""
    from neurosim import session
    out = {}
    th = threading.Thread(target=lambda: out.update(r=session.run(spec, steps=steps, observers=[view, *more])),
                          daemon=True)
    th.start()
    while view.server is None and th.is_alive():
        time.sleep(0.01)
    return th, out


def _page_figures(page, seconds: float) -> tuple[float, float | None]:
    """Updates drawn per second over ``seconds``, and the median latency of them."""
    n0 = page.evaluate("window.neurosimView.drawn")
    page.evaluate("window.neurosimView.latencies.length = 0")
    t0 = time.perf_counter()
    page.wait_for_timeout(seconds * 1000)
    n1 = page.evaluate("window.neurosimView.drawn")
    lat = page.evaluate("window.neurosimView.latencies.slice()")
    return (n1 - n0) / (time.perf_counter() - t0), (round(statistics.median(lat), 1) if lat else None)


def _fast(b, quick: bool) -> dict:
    from neurosim.spec import load_spec
    from neurosim.view.serve import ServedView
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "view_bench.yaml"
        p.write_text(FAST)
        spec = load_spec(p)
    view = ServedView(open_browser=False)
    th, _ = _served_run(spec, 10 ** 9, view)
    try:
        page = b.page(view.server.url)
        page.wait_for_function("window.neurosimView && window.neurosimView.drawn > 0", timeout=60_000)
        page.click("#graph g.node[data-group=field]")
        page.wait_for_function("document.getElementById('output-field.out') && "
                               "document.getElementById('output-field.out').dataset.step !== undefined",
                               timeout=60_000)
        thumbs = page.locator("canvas.thumb").count()
        ups, lat = _page_figures(page, 2.0 if quick else 6.0)
        rate = view.status()["rate"]
        frames = page.evaluate("window.neurosimView.frames")
        return {"view_updates_per_s": round(ups, 1), "view_latency_ms": lat, "view_thumbnails": thumbs,
                "view_fast_steps_per_s": rate, "view_frames_received": frames}
    finally:
        view.loop.request_stop("bench over")
        th.join(30)


def _chromium_cpu_s() -> float:
    """CPU seconds used so far by this machine's chromium processes (Linux /proc)."""
    import os
    total = 0
    for pid in os.listdir("/proc"):
        if not pid.isdigit():
            continue
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                if b"chrom" not in f.read().split(b"\0")[0]:
                    continue
            with open(f"/proc/{pid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            total += int(fields[11]) + int(fields[12])
        except OSError:
            continue
    return total / os.sysconf("SC_CLK_TCK")


def _lpmp(b, quick: bool) -> dict:
    """Steady steps/s of LPMP without, then with the page, alternated."""
    from neurosim import session
    from neurosim.loop import Observer
    from neurosim.spec import load_spec
    from neurosim.view.serve import ServedView
    spec = load_spec(ROOT / "networks" / "lpmp.yaml")
    steps = 40 if quick else 120
    session.run(spec, steps=3)            # (compile the kernels once, out of every measure)

    class Rate(Observer):
        def end(self, loop, outcome):
            self.rate = outcome.steady_steps_per_s

    plain, viewed, ups, lats, cpu = [], [], [], [], []
    for _ in range(1 if quick else 3):
        r = Rate()
        session.run(spec, steps=steps, observers=[r])
        plain.append(r.rate)
        view, r = ServedView(open_browser=False, paused=True), Rate()
        th, _ = _served_run(spec, steps, view, r)
        page = b.page(view.server.url)
        page.wait_for_function("window.neurosimView && window.neurosimView.drawn > 0", timeout=60_000)
        page.click("#graph g.node[data-group=camera]")
        page.wait_for_selector("#output-camera\\.image")
        c0, t0 = _chromium_cpu_s(), time.perf_counter()
        view.command({"op": "run"})      # the page is open: now the run goes
        u, lat = _page_figures(page, min(3.0, steps / 60))
        ups.append(u)
        if lat is not None:
            lats.append(lat)
        th.join(120)
        cpu.append((_chromium_cpu_s() - c0) / (time.perf_counter() - t0))
        page.context.close()
        viewed.append(r.rate)
    base, with_view = statistics.median(plain), statistics.median(viewed)
    return {"view_lpmp_steps_per_s": base, "view_lpmp_steps_per_s_viewed": with_view,
            "view_slowdown": round(base / with_view, 3) if with_view else None,
            "view_lpmp_updates_per_s": round(statistics.median(ups), 1),
            "view_lpmp_latency_ms": statistics.median(lats) if lats else None,
            # the cores Chromium used meanwhile (of this machine's os.cpu_count()): what
            # the page costs a run that has the other core to itself
            "view_chromium_cores": round(statistics.median(cpu), 2), "cpu_count": __import__("os").cpu_count(),
            "view_lpmp_plain_runs": plain, "view_lpmp_viewed_runs": viewed}


def run(quick: bool = False) -> dict:
    from neurosim.view import browser
    why = browser.missing()
    if why:
        return {"view_error": why}
    with browser.Browser() as b:
        out = _fast(b, quick)
        out.update(_lpmp(b, quick))
    out["view_targets"] = {"view_updates_per_s": ">= 30", "view_latency_ms": "<= 100", "view_slowdown": "<= 1.05"}
    return out
