"""Every reference network in networks/ validates and builds (`neurosim check`)."""
from pathlib import Path

import pytest

from neurosim import BuildError
from neurosim.data import data_root
from neurosim.network import build
from neurosim.spec import load_spec

NETWORKS = sorted((Path(__file__).resolve().parents[2] / "networks").glob("*.yaml"))


@pytest.mark.parametrize("path", NETWORKS, ids=[p.stem for p in NETWORKS])
def test_network_checks(path):
    spec = load_spec(path)
    try:
        net = build(spec, seed=0)
    except BuildError as e:
        if "dataset folder not found" in str(e) or data_root(required=False) is None:
            pytest.skip(f"needs the shared data: {e}")
        raise
    net.close()
    assert net.groups and spec.name
