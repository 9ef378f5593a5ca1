import pytest

from neurosim.view import browser as chromium

WAIT_MS = 30_000   # what a page is given to show a step (bounded: a test never hangs)


@pytest.fixture(scope="module")
def browser():
    """One headless Chromium per test module; the test skips, naming what is
    missing, where there is none."""
    why = chromium.missing()
    if why:
        pytest.skip(f"the browser tests need a headless Chromium: {why}")
    with chromium.Browser() as b:
        yield b
