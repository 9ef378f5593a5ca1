"""The view of a distributed run over Zenoh, in headless Chromium: a launch of
two authenticated nodes, watched with the operator's credentials (thumbnails
that move, a parameter changed on the page reaches the node) and with the
viewer's (the same parameter is refused)."""
import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from neurosim.auth import read_auth
from neurosim.control import request
from neurosim.errors import TransportError
from neurosim.spec import load_spec
from neurosim.view.remote import RemoteView
from neurosim.view.server import ViewServer

from .conftest import WAIT_MS

pytestmark = pytest.mark.slow   # two node processes and a browser
ROOT = Path(__file__).resolve().parents[2]
SPLIT = ROOT / "networks" / "demo_split.yaml"


@pytest.fixture
def launch(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "neurosim.cli", "launch", str(SPLIT), "--steps", "100000000",
                             "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=ROOT, start_new_session=True)
    try:
        deadline = time.monotonic() + 60
        while not (out / "launch.json").exists():
            assert proc.poll() is None and time.monotonic() < deadline, proc.stderr.read() if proc.poll() else ""
            time.sleep(0.05)
        info = json.loads((out / "launch.json").read_text())
        eps = list(info["endpoints"].values())
        op = read_auth(info["operator"])
        while True:   # until the brain is under way
            try:
                if request(f"neurosim/demo_split/{info['run_id']}", "brain", "status", connect=eps, auth=op,
                           timeout=5)["step"] > 10:
                    break
            except TransportError:
                pass
            assert time.monotonic() < deadline
            time.sleep(0.05)
        yield info, eps
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.communicate(timeout=60)
        except subprocess.TimeoutExpired:
            proc.kill()


def _page(browser, model):
    server = ViewServer(model).start()
    page = browser.page(server.url)
    page.wait_for_function("window.neurosimView && window.neurosimView.drawn > 2", timeout=WAIT_MS)
    return server, page


def test_a_distributed_run_watched_and_tuned_by_the_operator_read_only_for_the_viewer(browser, launch, tmp_path):
    info, eps = launch
    spec = load_spec(SPLIT)
    prefix = f"neurosim/demo_split/{info['run_id']}"
    op = read_auth(info["operator"])
    model = RemoteView(spec, info["run_id"], eps, auth=op)
    server, page = _page(browser, model)
    try:
        assert page.inner_text("#title") == "demo_split (remote)"
        assert page.locator("canvas.thumb").count() == 4
        s0 = page.evaluate("window.neurosimView.lastStep")
        page.wait_for_function(f"window.neurosimView.lastStep > {s0 + 20}", timeout=WAIT_MS)   # it moves
        page.click("#graph g.node[data-group=protos]")
        page.wait_for_selector("#param-protos-vigilance")
        page.eval_on_selector("#param-protos-vigilance",
                              "s => { s.value = 0.5; s.dispatchEvent(new Event('change')); }")
        page.wait_for_function("document.querySelector('#param-protos-vigilance ~ output').textContent.includes('from step')",
                               timeout=WAIT_MS)
        assert request(prefix, "brain", "param", "group=protos&name=vigilance", connect=eps, auth=op)["value"] == 0.5
        page.screenshot(path=str(tmp_path / "remote-operator.png"))
        assert not page.errors, page.errors
    finally:
        server.close()
        model.close()
    viewer = RemoteView(spec, info["run_id"], eps, auth=read_auth(info["viewer"]))
    server, page = _page(browser, viewer)
    try:
        page.click("#graph g.node[data-group=protos]")
        page.wait_for_selector("#param-protos-vigilance")
        page.eval_on_selector("#param-protos-vigilance",
                              "s => { s.value = 0.9; s.dispatchEvent(new Event('change')); }")
        page.wait_for_function("document.querySelector('#param-protos-vigilance ~ .refused').textContent !== ''",
                               timeout=WAIT_MS)
        assert "the viewer's credentials only watch" in page.inner_text("#param-protos-vigilance ~ .refused")
        assert request(prefix, "brain", "param", "group=protos&name=vigilance", connect=eps, auth=op)["value"] == 0.5
        page.screenshot(path=str(tmp_path / "remote-viewer.png"))
    finally:
        server.close()
        viewer.close()
