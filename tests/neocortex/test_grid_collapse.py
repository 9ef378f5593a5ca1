"""The grid-cell attractor never empties (issue 19): driven into the collapse that
stopped the Nordland run of MCN-PSIC θ = 0.4 — more energy than the packet's
injected over thousands of scattered cells, so that the cut-off (0.001 of the
total) leaves no cell — the group keeps its strongest cell, and when nothing is
positive at all it re-seeds at the last decoded pose moved by the motion; its
``pose`` stays finite. Before the fix both cases emptied the network and
``decode()`` returned NaN."""
import logging
import math

import numpy as np
import pytest

from groups.entorhinal.attractor import GridCellNetwork, Kernels, dynamics_reference
from groups.entorhinal.grid_cells import GridCells
from neurosim.testing import drive

SHAPE = (40, 40, 12)


def _scattered_energy(seed=3, cells=5000):
    """Energy U(0.5, 1.5) at 5,000 random cells of the 19,200: ~5,000 units against
    the packet's 1, each cell a share of ~1/5,000 after normalisation."""
    rng = np.random.default_rng(seed)
    e = np.zeros(int(np.prod(SHAPE)), np.float32)
    e[rng.choice(e.size, cells, replace=False)] = rng.uniform(0.5, 1.5, cells)
    return e


@pytest.mark.parametrize("params", [{}, {"sparse_work": 0}, {"sparse_work": 0, "dense_method": "fft"}],
                         ids=["sparse", "dense-separable", "dense-fft"])
def test_group_keeps_its_strongest_cell_when_the_cutoff_would_empty_it(params, caplog):
    e = _scattered_energy()
    start = [20.0, 20.0, 0.0]
    h = drive(GridCells, {"start": start, **params}, {"energy": [e.copy()]}, size=SHAPE)   # (fed in place)
    # the situation: after [b − K_i ⊛ b]⁺ and normalisation no cell reaches 0.001
    b = e.astype(np.float64).copy()
    b[np.ravel_multi_index((20, 20, 0), SHAPE)] += 1.0
    k = Kernels(SHAPE, [0.001] * 3, [7.0, 7.0, 2.5])
    a = dynamics_reference(b.reshape(SHAPE), k, 1.0, 0.0).reshape(-1)      # no cut-off
    assert a.max() < 0.001 and a.sum() == pytest.approx(1.0)               # the paper's rule empties it
    with caplog.at_level(logging.WARNING, logger="groups.entorhinal.grid_cells"):
        h.step()
        h.feed("energy", np.zeros_like(e))
        h.step(3)                                    # later steps: an ordinary single packet again
    g = h.group
    assert g.net.kept_strongest == 1 and g.net.reseeds == 0
    assert np.isfinite(h.out["pose"]).all()
    assert h.out["n_active"][0] >= 1 and h.out["out"].sum() == pytest.approx(1.0, abs=1e-6)
    # reported once (per group), naming the group and the step
    msgs = [r.getMessage() for r in caplog.records if "vanished" in r.getMessage()]
    assert len(msgs) == 1 and "group 'g'" in msgs[0] and "step 0" in msgs[0]
    # the first step kept exactly the reference's strongest cell (ties within float32 of the dense path)
    h2 = drive(GridCells, {"start": start, **params}, {"energy": [e]}, size=SHAPE)
    h2.step()
    kept = np.flatnonzero(h2.out["out"].reshape(-1))
    assert kept.size == 1 and h2.out["out"].reshape(-1)[kept[0]] == 1.0
    assert a[kept[0]] >= a.max() * (1 - 1e-5)
    i, j, l = np.unravel_index(kept[0], SHAPE)
    np.testing.assert_allclose(h2.out["pose"], [i * 0.5, j * 0.5, l * 2 * np.pi / 12], atol=1e-5)


def test_dynamics_reference_keeps_the_strongest_cell():
    """The float64 reference follows the same rule (the kernels are tested against it)."""
    e = _scattered_energy(seed=5).astype(np.float64)
    k = Kernels(SHAPE, [0.001] * 3, [7.0, 7.0, 2.5])
    a = dynamics_reference(e.reshape(SHAPE), k, 1.0, 0.001)
    assert np.count_nonzero(a) == 1 and a.max() == 1.0
    assert np.argmax(a) == np.argmax(dynamics_reference(e.reshape(SHAPE), k, 1.0, 0.0))


def test_group_reseeds_at_the_last_decoded_pose_when_nothing_is_positive(caplog):
    """λ = 10⁶: the inhibition removes every cell, every step. The packet is re-seeded
    where the last decoded pose has moved: (Δs = 0.5 m, 0) in layer 1 (φ = 60°) of
    0.5-m cells is (cos 60°, sin 60°) cells, from (5, 5, 1) to (5.5, 5.866, 1), then
    (6, 6.732, 1)."""
    with caplog.at_level(logging.WARNING, logger="groups.entorhinal.grid_cells"):
        h = drive(GridCells, {"start": [5.0, 5.0, 1.0], "inhibition": 1.0e6, "cell_size": [0.5, 0.5]},
                  {"motion": [np.array([0.5, 0.0], np.float32)]}, size=(20, 20, 6))
        h.step()
        c, s = math.cos(math.pi / 3), math.sin(math.pi / 3)
        np.testing.assert_allclose(h.out["pose"], [(5 + c) * 0.5, (5 + s) * 0.5, math.pi / 3], atol=1e-5)
        # the re-seeded packet: one cell, its sub-cell remainder carried (issue 19; the
        # trilinear split this replaces put it over 2 × 2 cells)
        assert h.out["n_active"][0] == 1
        h.step()
        np.testing.assert_allclose(h.out["pose"], [(5 + 2 * c) * 0.5, (5 + 2 * s) * 0.5, math.pi / 3],
                                   atol=1e-5)
    assert h.group.net.reseeds == 2 and h.group.net.kept_strongest == 0
    assert h.out["out"].sum() == pytest.approx(1.0, abs=1e-6)
    msgs = [r.getMessage() for r in caplog.records if "vanished" in r.getMessage()]
    assert len(msgs) == 1 and "re-seeded at the last decoded pose" in msgs[0]


def test_network_decode_is_never_nan():
    """An empty network (its state cleared by hand) reads its anchor, not NaN; the
    next dynamics re-seed there."""
    g = GridCellNetwork((20, 20, 6), (0.5, 0.5))
    g.reset((3.0, 4.0, 2.0))
    g.act[g.idx[:g.n_act]] = 0.0
    g.n_act = 0
    np.testing.assert_allclose(g.decode(), [1.5, 2.0, 2 * 2 * np.pi / 6])
    g.run_dynamics()
    assert g.n_act >= 1 and g.reseeds == 1
    np.testing.assert_allclose(g.decode(), [1.5, 2.0, 2 * 2 * np.pi / 6], atol=1e-6)
