"""Scheduling semantics: dataflow order, delays, inner time scales, every: N,
threads (bit-identical), errors that stop the run, NaN detection, end of data."""
import hashlib

import numpy as np
import pytest

from neurosim import SimulationError
from neurosim.network import build
from neurosim.spec import load_spec

from .helpers import net_from, write

DEMO = "networks/demo.yaml"


def test_demo_recruits_one_prototype_per_cluster():
    with build(load_spec(DEMO), seed=3) as net:
        net.run(400)
        # six well-separated clusters, vigilance 0.85: one prototype each
        assert net.groups["protos"].active == 6
        w = net.links[0].w[:6]
        centres = net.groups["points"].centres
        d = np.abs(w[:, None, :] - centres[None, :, :]).mean(-1)
        assert np.all(d.min(axis=1) < 0.05)  # every prototype sits on a cluster centre
        assert len(set(d.argmin(axis=1))) == 6


def test_delay_reads_past_steps(tmp_path):
    net = net_from(tmp_path, """
    network: t
    groups:
      c: {type: basic.counter}
      d1: {type: test.copy}
      d3: {type: test.copy}
      now: {type: test.copy}
    links:
      - {from: c, to: d1, delay: 1}
      - {from: c, to: d3, delay: 3}
      - {from: c, to: now}
    """)
    seen = []
    net.run(6, on_step=lambda n: seen.append([float(n.groups[g].out["out"][0]) for g in ("now", "d1", "d3")]))
    assert seen[-1] == [5.0, 4.0, 2.0]
    assert seen[0] == [0.0, 0.0, 0.0]  # before any history, delayed links read zeros


def test_feedback_through_delay_integrates(tmp_path):
    # y(t) = 1 + y(t−1): a constant plus its own delayed output, through a leaky (τ=1) group
    net = net_from(tmp_path, """
    network: t
    groups:
      one: {type: basic.constant, params: {value: 1.0}}
      acc: {type: basic.leaky, size: 1}
    links:
      - {from: one, to: acc, type: one_to_one}
      - {from: acc, to: acc, type: one_to_one, delay: 1}
    """)
    net.run(10)
    assert net.groups["acc"].out["out"][0] == 10.0


def test_inner_scale_until_and_repeat(tmp_path):
    text = """
    network: t
    scales: {explore: {repeat: 10, until: points.done}}
    groups:
      points: {type: basic.counter, scale: explore, params: {period: 4}}
      iters: {type: basic.counter, scale: explore}
      outer: {type: basic.counter}
      after: {type: test.copy}
    links:
      - {from: iters, to: after}
    """
    net = net_from(tmp_path, text)
    net.run(3)
    # the inner loop ends when points.done is true: 4 iterations per outer step
    assert int(net.groups["iters"].count) == 12
    assert int(net.groups["outer"].count) == 3
    assert net.groups["after"].out["out"][0] == 11.0  # reads the last iteration
    net = net_from(tmp_path, text.replace(", until: points.done", "").replace("repeat: 10", "repeat: 5"))
    net.run(3)
    assert int(net.groups["iters"].count) == 15


def test_inner_scale_learning_each_iteration(tmp_path):
    # one focus point per inner iteration: each iteration's input must be learned
    net = net_from(tmp_path, """
    network: t
    scales: {explore: {repeat: 5}}
    groups:
      points: {type: basic.clusters, size: 4, scale: explore, params: {clusters: 50, sigma: 0.0}}
      protos: {type: basic.prototypes, size: 100, scale: explore, params: {vigilance: 0.999}}
    links:
      - {from: points, to: protos, type: one_to_all, learning: one_shot}
    """, seed=1)
    net.run(2)
    g = net.groups["protos"]
    assert 5 <= g.active <= 10
    # every learned prototype equals one of the cluster centres exactly
    w = net.links[0].w[:g.active]
    c = net.groups["points"].centres
    assert np.all(np.abs(w[:, None, :] - c[None]).max(-1).min(1) < 1e-6)


def test_every_n(tmp_path):
    net = net_from(tmp_path, """
    network: t
    groups:
      slow: {type: basic.counter, every: 3}
    """)
    net.run(10)
    assert int(net.groups["slow"].count) == 4  # steps 0, 3, 6, 9


def _two_branches(tmp_path, threads):
    return net_from(tmp_path, """
    network: t
    groups:
      src: {type: basic.noise, size: 1000}
      a: {type: test.busy, params: {reps: 20}}
      b: {type: test.busy, params: {reps: 30}}
      c: {type: test.busy, params: {reps: 10}}
      sum: {type: basic.leaky, size: 1000}
    links:
      - {from: src, to: a}
      - {from: src, to: b}
      - {from: src, to: c}
      - {from: [a, b, c], to: sum, type: one_to_one}
    record: [sum]
    """, seed=5, threads=threads)


def test_threads_bit_identical(tmp_path):
    digests = []
    for threads, parallel in ((1, False), (2, True), (3, True)):
        with _two_branches(tmp_path, threads) as net:
            if parallel:
                net.scheduler.force_parallel()
                assert any(any(b.parallel) for b in net.scheduler.blocks)
            h = hashlib.sha256()
            net.run(20, on_step=lambda n: h.update(n.groups["sum"].out["out"].tobytes()))
            digests.append(h.hexdigest())
    assert digests[0] == digests[1] == digests[2]


def test_calibration_parallelises_only_heavy_generations(tmp_path):
    with _two_branches(tmp_path, 2) as net:
        net.scheduler.min_parallel_us = 0.0
        net.run(5)
        assert net.scheduler.outer.parallel == (False, True, False)
        net.scheduler.min_parallel_us = 1e9
        net.scheduler.calibrate()
        assert not any(net.scheduler.outer.parallel)


@pytest.mark.parametrize("threads", [1, 2])
def test_raising_group_stops_with_name_and_step(tmp_path, threads):
    net = net_from(tmp_path, """
    network: t
    groups:
      src: {type: basic.noise, size: 1000}
      bad: {type: test.raises, params: {at: 4}}
      ok: {type: test.busy, params: {reps: 5}}
    links:
      - {from: src, to: bad}
      - {from: src, to: ok}
    """, threads=threads)
    if threads > 1:
        net.scheduler.force_parallel()
    with pytest.raises(SimulationError, match=r"group 'bad' \(test.raises\) failed at step 4: RuntimeError: boom"):
        net.run(10)
    assert net.step_count == 4
    net.close()


def test_nan_reported(tmp_path):
    text = """
    network: t
    groups:
      n: {type: test.nan, params: {at: 2}}
    """
    net = net_from(tmp_path, text)
    with pytest.raises(SimulationError, match=r"group 'n' \(test.nan\): output 'out' has 4 NaN/infinite value\(s\) at step 2"):
        net.run(5)
    net = net_from(tmp_path, text, check_finite=False)
    assert net.run(5) == 5


def test_nan_in_an_inner_scale_reported_when_its_loop_ends(tmp_path):
    """Inner scales check their groups once, at the end of the loop."""
    text = """
    network: t
    scales:
      inner_loop: {repeat: 2}
    groups:
      ok: {type: test.nan, params: {at: 99}}
      n: {type: test.nan, scale: inner_loop, params: {at: 2}}
    """
    net = net_from(tmp_path, text)
    with pytest.raises(SimulationError, match=r"group 'n' \(test.nan\): output 'out' has 4 NaN/infinite value\(s\) "
                                              r"at step 2 \(end of inner scale 'inner_loop', iteration 1\)"):
        net.run(5)
    assert net.step_count == 2
    net = net_from(tmp_path, text, check_finite=False)
    assert net.run(5) == 5


def test_end_of_data_stops_cleanly(tmp_path):
    net = net_from(tmp_path, """
    network: t
    groups:
      s: {type: test.finite_source, params: {length: 7}}
    """)
    assert net.default_steps() == 7
    assert net.run(None) == 7
    assert net.run(5) == 0  # exhausted


def test_seeds_keyed_by_group_name(tmp_path):
    base = """
    network: t
    groups:
      a: {type: basic.noise, size: 5}
    """
    n1 = net_from(tmp_path, base, seed=2)
    n2 = net_from(tmp_path, base.replace("groups:", "groups:\n      z: {type: basic.noise, size: 3}"), seed=2)
    n3 = net_from(tmp_path, base, seed=3)
    for n in (n1, n2, n3):
        n.run(3)
    a1, a2, a3 = (n.groups["a"].out["out"] for n in (n1, n2, n3))
    assert np.array_equal(a1, a2)      # adding a group does not perturb the others
    assert not np.array_equal(a1, a3)  # another seed, another stream


def test_gated_learning(tmp_path):
    text = """
    network: t
    groups:
      points: {type: basic.clusters, size: 4}
      gate: {type: basic.constant, params: {value: GATE}}
      protos: {type: basic.prototypes, size: 10}
    links:
      - {from: points, to: protos, type: one_to_all, weights: zeros, learning: {rule: one_shot, gate: gate}}
    """
    net = net_from(tmp_path, text.replace("GATE", "0.0"))
    net.run(3)
    assert not net.links[0].w.any()   # gate closed: nothing copied
    net = net_from(tmp_path, text.replace("GATE", "1.0"))
    net.run(3)
    assert net.links[0].w[0].any()


def test_leaky_prototype_moves_winner_only(tmp_path):
    net = net_from(tmp_path, """
    network: t
    groups:
      points: {type: basic.clusters, size: 4, params: {clusters: 1, sigma: 0.05}}
      protos: {type: basic.prototypes, size: 10, params: {vigilance: 0.5}}
      slow: {type: basic.prototypes, size: 10, params: {vigilance: 0.5}}
    links:
      - {from: points, to: protos, type: one_to_all, learning: one_shot}
      - {from: points, to: slow, type: one_to_all, learning: {rule: leaky_prototype, rate: 0.1}}
    """, seed=4)
    net.run(200)
    g = net.groups["protos"]
    assert g.active == 1
    c = net.groups["points"].centres[0]
    # one_shot keeps the first sample; the leaky rule averages towards the centre
    slow_w = net.links[1].w[0]
    assert np.abs(slow_w - c).mean() < np.abs(net.links[0].w[0] - c).mean() + 1e-6
    assert np.abs(slow_w - c).mean() < 0.03
    assert np.all(net.links[1].w[1:] == 1.0)  # the initial weights: only the winner moved
