"""A lab's own package adds group types through the `neurosim.groups` entry point
(examples/mylab), with no change to neurosim; a broken plugin names itself."""
import sys
from importlib.metadata import EntryPoint
from pathlib import Path

import numpy as np
import pytest

from neurosim import GROUPS, NeurosimError, registry
from neurosim.network import build
from neurosim.spec import load_spec

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "mylab"


def _fake_entry_points(eps):
    def entry_points(group=None):
        return [e for e in eps if e.group == group]
    return entry_points


def test_lab_plugin_loads_through_entry_point(monkeypatch):
    monkeypatch.syspath_prepend(str(EXAMPLE))
    ep = EntryPoint(name="mylab", value="mylab", group="neurosim.groups")
    std = EntryPoint(name="standard", value="groups", group="neurosim.groups")
    monkeypatch.setattr(registry, "entry_points", _fake_entry_points([std, ep]))
    monkeypatch.setattr(registry, "_plugins_loaded", False)
    assert "mylab.oja" in GROUPS.names()
    with build(load_spec(EXAMPLE / "oja.yaml"), seed=0) as net:
        net.run(3000)
        w = net.groups["pca"].w
    # isotropic unit-variance input: Oja's rule normalises w to unit length
    assert abs(np.linalg.norm(w) - 1.0) < 0.1


def test_broken_plugin_names_itself(monkeypatch):
    ep = EntryPoint(name="broken", value="no_such_module_xyz", group="neurosim.groups")
    monkeypatch.setattr(registry, "entry_points", _fake_entry_points([ep]))
    monkeypatch.setattr(registry, "_plugins_loaded", False)
    with pytest.raises(NeurosimError, match=r"plugin 'broken' \(no_such_module_xyz, entry point neurosim.groups\) failed to import"):
        registry.load_plugins()
    monkeypatch.setattr(registry, "_plugins_loaded", True)


def test_duplicate_registration_is_an_error():
    from neurosim import Group, register_group

    with pytest.raises(NeurosimError, match="'basic.leaky' is already registered by groups.basic.Leaky"):
        @register_group("basic.leaky")
        class Other(Group):
            """another"""


def test_alias_keeps_renamed_type():
    from neurosim import Group, register_group

    @register_group("test.renamed_new", aliases=("test.renamed_old",))
    class Renamed(Group):
        """renamed"""

    assert GROUPS.get("test.renamed_old") is Renamed
    sys.modules.pop("mylab", None)
