import pytest

from neurosim.data import data_root


def pytest_addoption(parser):
    parser.addoption("--run-long", action="store_true",
                     help="also run the tests marked `long` (whole experiment scripts), left out otherwise")


def pytest_collection_modifyitems(config, items):
    """Leave out the `long` tests unless --run-long is given. Done here rather
    than by an `addopts = -m 'not long'`, which a command-line `-m` (such as the
    quick selection's `-m "not slow"`) would replace, bringing them back."""
    if config.getoption("--run-long"):
        return
    long = [item for item in items if item.get_closest_marker("long")]
    if long:
        config.hook.pytest_deselected(items=long)
        items[:] = [item for item in items if not item.get_closest_marker("long")]


@pytest.fixture(scope="session")
def shared_data():
    """The real dataset root; skips (naming the paths tried) when it is absent."""
    root = data_root(required=False)
    if root is None:
        import os
        pytest.skip("real data not found: set NEUROSIM_DATA or put it at ../shared/data "
                    f"(NEUROSIM_DATA={os.environ.get('NEUROSIM_DATA')!r})")
    return root
