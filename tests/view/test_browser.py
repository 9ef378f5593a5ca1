"""The live view in a real headless Chromium: the page of a running network
(thumbnails that change, a group's outputs, a neuron's weights, a parameter
moved from the page and seen in the recording from that step on, pause and
one step, save), the replay of a run folder, and the token. A screenshot of
each is written under the test's tmp folder."""
import re
import threading
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
import pytest

from neurosim import checkpoint, session
from neurosim.network import build
from neurosim.spec import load_spec
from neurosim.view.model import Replay
from neurosim.view.serve import ServedView
from neurosim.view.server import ViewServer

from .conftest import WAIT_MS

pytestmark = pytest.mark.slow   # a browser and a network per test
ROOT = Path(__file__).resolve().parents[2]
WORLD = ROOT / "networks" / "world_views.yaml"
DEMO = ROOT / "networks" / "demo.yaml"


@contextmanager
def live(tmp_path, net=WORLD, steps=100_000, record=None, overrides=None, **kw):
    """A run of ``net`` in a thread, served by a view; stopped at the end."""
    spec = load_spec(net, overrides, record=record)
    out = tmp_path / "run"
    view = ServedView(open_browser=False, out_dir=out, **kw)
    result = {}

    def target():
        try:
            result["run"] = session.run(spec, steps=steps, out_dir=out, observers=[view])
        except Exception as e:   # (the test reports it)
            result["error"] = e

    th = threading.Thread(target=target, daemon=True)
    th.start()
    deadline = time.monotonic() + 60
    while view.server is None:
        assert th.is_alive() and time.monotonic() < deadline, result
        time.sleep(0.01)
    try:
        yield view, result
    finally:
        if view.loop is not None:
            view.loop.request_stop("test over")
            view.command({"op": "run"})
        th.join(60)
        assert not th.is_alive()
        assert "error" not in result, result.get("error")


def _open(browser, url):
    page = browser.page(url)
    page.wait_for_function("window.neurosimView && window.neurosimView.drawn > 0", timeout=WAIT_MS)
    return page


def _pixels(page, selector):
    return page.eval_on_selector(selector, "c => c.toDataURL()")


def _wait_step(view, step):
    """Until the run has done ``step`` steps (bounded)."""
    deadline = time.monotonic() + 30
    while view.net.step_count < step:
        assert time.monotonic() < deadline, f"the run did not reach step {step}"
        time.sleep(0.01)


def _paused_at(page, view):
    """Until the run waits at its barrier, paused; its step count."""
    page.wait_for_function("document.getElementById('status').dataset.paused === '1'", timeout=WAIT_MS)
    n = view.net.step_count
    deadline = time.monotonic() + 10
    while True:   # the step under way when pause was pressed finishes first
        time.sleep(0.05)
        if view.net.step_count == n:
            return n
        n = view.net.step_count
        assert time.monotonic() < deadline


def test_the_page_shows_the_graph_with_moving_thumbnails(browser, tmp_path):
    with live(tmp_path, paused=True, overrides={"step": 0.002}) as (view, _):
        page = _open(browser, view.server.url)
        groups = page.eval_on_selector_all("#graph g.node", "ns => ns.map(n => n.dataset.group)")
        assert set(groups) == {"robot", "camera", "template", "views"}
        assert page.locator("canvas.thumb").count() == 4
        before, s0 = _pixels(page, "#thumb-camera"), view.net.step_count
        page.click("#run")
        _wait_step(view, s0 + 5)
        page.wait_for_function(f"window.neurosimView.lastStep >= {s0 + 4}", timeout=WAIT_MS)
        assert _pixels(page, "#thumb-camera") != before      # the panorama moved with the robot
        page.screenshot(path=str(tmp_path / "graph.png"))
        assert not page.errors, page.errors


def test_a_group_s_outputs_and_a_neuron_s_weights(browser, tmp_path):
    with live(tmp_path, paused=True) as (view, _):
        page = _open(browser, view.server.url)
        page.click("#graph g.node[data-group=views]")
        page.wait_for_selector("#output-views\\.out")
        for _ in range(6):                        # six steps: six views recruited
            s = view.net.step_count
            page.click("#step")
            _wait_step(view, s + 1)
        _paused_at(page, view)
        box = page.locator("#output-views\\.out").bounding_box()
        # neuron 0: the first of the 200 bars
        page.mouse.click(box["x"] + 0.5 * box["width"] / 200, box["y"] + box["height"] / 2)
        page.wait_for_function("window.neurosimView.weights && window.neurosimView.weights.drawn === 1",
                               timeout=WAIT_MS)
        label = page.inner_text("#weights")
        w0 = view.net.links[3].w[0]                # template → views: the first view learned
        assert "weights onto views[0]" in label and "[12×72]" in label, label
        lo, hi = map(float, re.search(r"min (\S+) max (\S+)", label).groups())
        assert np.isclose(lo, w0.min(), rtol=1e-3) and np.isclose(hi, w0.max(), rtol=1e-3) and hi > lo
        assert page.locator("#weights canvas").count() == 1
        page.screenshot(path=str(tmp_path / "weights.png"))
        assert not page.errors, page.errors


def test_a_parameter_moved_on_the_page_changes_the_recording_from_that_step(browser, tmp_path):
    steps = 12
    with live(tmp_path, paused=True, steps=steps, record=["camera.image"]) as (view, result):
        page = _open(browser, view.server.url)
        page.click("#graph g.node[data-group=camera]")
        for _ in range(4):
            s = view.net.step_count
            page.click("#step")
            _wait_step(view, s + 1)
        at = _paused_at(page, view)
        field = page.locator("#param-camera-gain")
        field.fill("-1")                                # refused, as the CLI refuses it
        field.dispatch_event("change")
        page.wait_for_function("document.querySelector('#param-camera-gain ~ .refused').textContent !== ''",
                               timeout=WAIT_MS)
        refused = page.inner_text("#param-camera-gain ~ .refused")
        assert "parameter 'gain'" in refused and "expected" in refused, refused
        field.fill("0.5")
        field.dispatch_event("change")
        page.wait_for_function("document.querySelector('#param-camera-gain ~ output').textContent.includes('from step')",
                               timeout=WAIT_MS)
        assert f"from step {at}" in page.inner_text("#param-camera-gain ~ output")
        page.screenshot(path=str(tmp_path / "param.png"))
        page.click("#run")
        _wait_step(view, steps)                                    # to its end
    rec = np.load(tmp_path / "run" / "camera.image.npy")
    ref_net = build(load_spec(WORLD))
    ref = []
    for _ in range(steps):
        ref_net.step()
        ref.append(ref_net.read("camera", "image").copy())
    ref_net.close()
    ref = np.array(ref)
    assert rec.shape == ref.shape
    assert np.array_equal(rec[:at], ref[:at])                    # before: untouched
    assert np.allclose(rec[at:], 0.5 * ref[at:], atol=1e-6)       # from that step on: half the gain
    assert not np.allclose(rec[at:], ref[at:])


def test_pause_step_once_and_save(browser, tmp_path):
    with live(tmp_path, paused=True, overrides={"step": 0.002}) as (view, _):   # (2400 steps: it runs on)
        page = _open(browser, view.server.url)
        page.click("#run")
        _wait_step(view, 3)
        page.click("#pause")
        n = _paused_at(page, view)
        page.click("#step")
        _wait_step(view, n + 1)
        assert _paused_at(page, view) == n + 1            # one step, then paused again
        page.wait_for_function(f"document.getElementById('status').dataset.run_step === '{n + 1}'",
                               timeout=WAIT_MS)
        page.click("#save")
        page.wait_for_function("document.getElementById('message').textContent.startsWith('saved')",
                               timeout=WAIT_MS)
        saved = tmp_path / "run" / "checkpoints" / f"step-{n + 1}"
        assert f"saved at step {n + 1} to {saved}" == page.inner_text("#message")
        net = build(load_spec(WORLD, {"step": 0.002}))
        checkpoint.load(net, saved)
        assert net.step_count == n + 1
        assert np.array_equal(net.links[3].w, view.net.links[3].w)
        net.close()
        page.screenshot(path=str(tmp_path / "paused.png"))
        page.click("#run")
        _wait_step(view, n + 3)                          # and it runs on


def test_a_run_folder_replays_with_its_time_slider(browser, tmp_path):
    out = tmp_path / "done"
    session.run(load_spec(DEMO), steps=300, out_dir=out)
    replay = Replay(out, rate=20)
    server = ViewServer(replay).start()
    try:
        page = _open(browser, server.url)
        assert "demo (replay)" == page.inner_text("#title")
        page.click("#pause")
        page.eval_on_selector("#time", "s => { s.value = 150; s.dispatchEvent(new Event('input')); }")
        page.wait_for_function("window.neurosimView.lastStep === 150", timeout=WAIT_MS)
        page.click("#graph g.node[data-group=trace]")
        page.wait_for_function("document.getElementById('output-trace.out') && "
                               "document.getElementById('output-trace.out').dataset.step === '150'",
                               timeout=WAIT_MS)
        lo, hi = page.eval_on_selector("#output-trace\\.out", "c => [+c.dataset.lo, +c.dataset.hi]")
        row = np.load(out / "trace.out.npy")[150]
        assert np.isclose(lo, row.min(), atol=1e-6) and np.isclose(hi, row.max(), atol=1e-6)
        page.screenshot(path=str(tmp_path / "replay.png"))
        assert not page.errors, page.errors
    finally:
        replay.close()
        server.close()


def test_without_the_token_the_browser_gets_403_and_no_socket(browser, tmp_path):
    out = tmp_path / "done"
    session.run(load_spec(DEMO), steps=20, out_dir=out)
    replay = Replay(out)
    server = ViewServer(replay).start()
    try:
        page = browser.page()
        base = f"http://127.0.0.1:{server.port}/"
        assert page.goto(base).status == 403
        assert page.goto(base + "?token=guess").status == 403
        page.screenshot(path=str(tmp_path / "forbidden.png"))
        opened = page.evaluate("""host => new Promise(done => {
            const ws = new WebSocket(`ws://${host}/ws?token=guess`);
            ws.onopen = () => done(true); ws.onerror = () => done(false); })""", f"127.0.0.1:{server.port}")
        assert opened is False
        assert page.goto(server.url).status == 200
    finally:
        replay.close()
        server.close()
