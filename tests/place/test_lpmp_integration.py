"""networks/lpmp.yaml and networks/homing.yaml on the synthetic world, at quick
settings: the paper's qualitative results (../shared/papers/000_561db3bc90fe481a.txt
Figs. 9, 11, 12, 14) measured, and the inner-scale exploration equal to a batch
computation of the same panorama."""
import math
import sys
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"
sys.path.insert(0, str(SCRIPTS))

import lpmp_common as C  # noqa: E402
from groups.place import kernels as K  # noqa: E402
from neurosim.network import build  # noqa: E402
from neurosim.spec import load_spec  # noqa: E402
from neurosim.testing import drive  # noqa: E402

pytestmark = pytest.mark.slow   # place fields over whole sweeps, ~12 s


def _mean(v):
    return float(np.mean(v))


@pytest.fixture(scope="module")
def room_fields():
    out = {}
    for comp in ("wta", "soft"):
        r = C.run_sweep("room", "fig9", overrides={"competition": comp}, step=0.12, progress=False)
        out[comp] = (r, C.field_metrics(r))
    return out


def test_learned_cell_is_most_active_at_its_place(room_fields):
    r, m = room_fields["soft"]
    assert r["counts"]["places"] == 5 and r["counts"]["landmarks"] >= 50
    assert all(m["is_max_at_own_place"])
    assert min(m["peak_at_place"]) > 0.9
    assert m["winner_is_nearest"] > 0.8


def test_soft_competition_widens_and_overlaps_fields(room_fields):
    ms, mw = room_fields["soft"][1], room_fields["wta"][1]
    assert _mean(ms["width_half_height_m"]) > 1.3 * _mean(mw["width_half_height_m"])
    assert _mean(ms["overlap_m"]) > _mean(mw["overlap_m"])
    assert sum(mw["overlap_m"]) == 0.0           # strict competition: no overlap (Fig. 9 left)


def test_outdoor_fields_wider_and_stm_stabilises(room_fields):
    res = {d: C.field_metrics(C.run_sweep("campus", "fig11", overrides={"stm": d}, step=0.3, progress=False))
           for d in (0, 4)}
    assert _mean(res[4]["width_half_height_m"]) > 1.5 * _mean(room_fields["soft"][1]["width_half_height_m"])
    assert _mean(res[4]["peak_at_place"]) > _mean(res[0]["peak_at_place"])
    assert res[4]["roughness"] < res[0]["roughness"]


def test_rho_l_keeps_fields_under_occlusion():
    import place_fields as O
    ratio = {}
    for rho in (1.0, 0.25):
        r = C.run_sweep("campus", "fig12", overrides={"rho_l": rho}, step=0.3, progress=False,
                        occlude_from_middle=True, occlusion=[0.0, 180.0])
        ratio[rho] = O.occlusion_measures(r)["collapse_ratio"]
    assert ratio[1.0] < 0.8                      # eq. 2: fields collapse under the occlusion
    assert ratio[0.25] > 0.9                     # eq. 5, ρ_L = 0.25: they hold
    assert ratio[0.25] > ratio[1.0] + 0.2


SMALL = {"width": 360, "height": 60, "dog_sigma1": 1.0, "dog_sigma2": 2.0, "dog_size": 5, "view": [8, 8],
         "radius": 10.0, "n_points": 8, "rho1": 0.2, "rho2": 1.0, "diffusion": "gaussian", "stm": 0,
         "rho_l": 0.5, "learn_steps": [0, 3], "step": 0.1, "landmarks": 64, "triplets": 64, "places": 8,
         "groups.focus.params.border": 10, "groups.focus.params.inhibition_radius": 10.0}


def test_inner_scale_exploration_equals_batch_computation():
    """One focus point per inner iteration gives the activities of a batch
    computation of the same panorama (all views at once, numpy references)."""
    net = build(load_spec(C.NETWORK, SMALL, record=[]), seed=0)
    for _ in range(6):
        net.step()
    g = net.groups
    assert g["ec"].active == 2 and g["pr"].active > 4
    fo = g["focus"].out
    count = int(fo["count"][0])
    assert count >= 3
    pts = fo["points"][:count].copy()
    # batch views from the same front end
    h = drive("vision.log_polar_views", {"size": [8, 8], "radius": 10.0},
              {"image": [g["gradient"].out["magnitude"]], "points": [pts]})
    h.step()
    views = h.out["out"].reshape(count, -1)
    pr = g["pr"]
    protos = pr.inputs["view"][0].w[:pr.active]
    ls = np.stack([K.recognition_reference(protos, v, pr.p.threshold, pr.n_keep()) for v in views])
    ls = np.pad(ls, ((0, 0), (0, pr.n - pr.active)))
    ths = np.stack([K.ring_activity(float(a), 90, 0.2, "gaussian", 0, 2 * math.pi, True)
                    for a in fo["point_azimuths"][:count]])
    phs = np.stack([K.ring_activity(float(e), 15, 1.0, "gaussian", math.radians(-30), math.radians(30), False)
                    for e in fo["point_elevations"][:count]])
    pp = g["prph"]
    n = pp.active
    m, _ = K.prph_reference(ls, ths, phs, pp.a[:n], pp.b[:n], pp.c[:n], 0)
    np.testing.assert_allclose(pp.m[:n], m, atol=1e-5)
    ec = g["ec"]
    m_full = np.zeros(pp.n)
    m_full[:n] = m
    ref = K.topk_mean_reference(ec.inputs["in"][0].w[:ec.active], m_full, 0.5)
    np.testing.assert_allclose(ec.out["out"][:ec.active], ref, atol=1e-5)
    assert ref.max() > 0.1
    net.close()


def test_homing_reaches_the_goal_in_closed_loop():
    import homing as H
    from groups.io.world.description import load_world
    args = SimpleNamespace(readout="winner", seed=0,
                           tab={"width": 750, "height": 120, "dog_sigma1": 1.0, "dog_sigma2": 2.0,
                                "dog_size": 5, "view": [16, 16], "radius": 20.0})
    world = load_world("room")
    snap, info = H.learn(args, world)
    assert info["places_learned"] == 8
    starts = [(3.9, 4.3, 0.5), (1.2, 1.4, 2.0)]                 # 1.9 m and 2.1 m from the goal
    trajs, res = H.home(args, snap, "room", starts, 120, "test")
    for r in res:
        assert r["start_distance"] > 1.5
        assert r["reached"] and r["final_distance"] < 0.5, r


def test_vigilance_recruits_places_along_the_line():
    """With novelty fed back into the learn signal, place cells are recruited
    as the robot moves on, and after its learning step each panorama has a cell
    at the vigilance or above (the cells pave the line)."""
    path = C.ROOT / "networks" / "lpmp_vigilance.yaml"
    ov = {k: v for k, v in SMALL.items() if k not in ("learn_steps", "rho_l")}
    ov.update({"vigilance": 0.6, "step": 0.1, "places": 64, "landmarks": 512, "triplets": 512})
    net = build(load_spec(path, ov, record=[]), seed=0)
    best, novel, recruited = [], [], []
    for _ in range(40):                                  # 4 m of the room's line
        net.step()
        ec = net.groups["ec"]
        best.append(float(ec.out["best"][0]))
        novel.append(bool(ec.out["novel"][0]))
        recruited.append(bool(ec.out["recruited"][0]))
    n = net.groups["ec"].active
    net.close()
    assert 3 <= n < 30                                   # recruits, but not at every step
    # recruitment follows novelty by one step, and only then
    assert all(recruited[t] == novel[t - 1] for t in range(1, 40))
    assert not recruited[0]
    # a panorama is novel exactly when no cell reaches the vigilance (and none was just recruited)
    assert all(novel[t] == (best[t] < 0.6) for t in range(40) if not recruited[t])
    assert not any(novel[t] for t in range(40) if recruited[t])


@pytest.mark.parametrize("stm,competition", [(0, "soft"), (4, "wta")])
def test_batch_network_equals_inner_scale_network(stm, competition):
    """networks/lpmp_batch.yaml (all focus points of a panorama in one step)
    gives the place-cell activities of networks/lpmp.yaml (one point per inner
    iteration), step after step, learning included."""
    ov = dict(SMALL, stm=stm, competition=competition, learn_steps=[0, 3, 6])
    inner = build(load_spec(C.NETWORK, ov, record=[]), seed=0)
    batch = build(load_spec(C.ROOT / "networks" / "lpmp_batch.yaml", ov, record=[]), seed=0)
    for t in range(10):
        inner.step()
        batch.step()
        np.testing.assert_allclose(batch.groups["ec"].out["out"], inner.groups["ec"].out["out"], atol=1e-5,
                                   err_msg=f"step {t}")
        assert batch.groups["pr"].active == inner.groups["pr"].active
        assert batch.groups["prph"].active == inner.groups["prph"].active
    assert inner.groups["ec"].active == 3 and inner.groups["ec"].out["out"][:3].max() > 0.2
    n = inner.groups["pr"].active
    np.testing.assert_allclose(batch.groups["pr"].prototypes[:n], inner.groups["pr"].inputs["view"][0].w[:n])
    inner.close()
    batch.close()
