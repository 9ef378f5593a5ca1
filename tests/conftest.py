import pytest

from neurosim.data import data_root


@pytest.fixture(scope="session")
def shared_data():
    """The real dataset root; skips (naming the paths tried) when it is absent."""
    root = data_root(required=False)
    if root is None:
        import os
        pytest.skip("real data not found: set NEUROSIM_DATA or put it at ../shared/data "
                    f"(NEUROSIM_DATA={os.environ.get('NEUROSIM_DATA')!r})")
    return root
