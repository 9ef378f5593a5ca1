"""Prefetching the open-loop sources one step ahead gives the same numbers, bit for
bit — recordings, learned state, checkpoints — and ends runs cleanly: on a
signal, at the end of data, and on an error (whose state is then not saved)."""
import hashlib

import numpy as np
import pytest

from neurosim import BuildError, SimulationError, checkpoint, session
from neurosim.prefetch import open_loop_sources
from neurosim.spec import load_spec

from .helpers import net_from, write

NET = """
network: pf
groups:
  src:    {type: basic.noise, size: 50}
  heavy:  {type: test.busy, size: 50, params: {reps: 5}}
  gate:   {type: basic.counter, params: {period: 3}}
  protos: {type: basic.prototypes, size: 30, params: {vigilance: 0.97}}
  trace:  {type: basic.leaky, size: 30, params: {tau: 3.0}}
  loop:   {type: basic.leaky, size: 50, params: {tau: 2.0}}
links:
  - {from: src, to: heavy}
  - {from: heavy, to: protos, type: one_to_all, weights: zeros, learning: {rule: one_shot, gate: gate}}
  - {from: protos, to: trace, type: one_to_one}
  - {from: trace, to: trace, type: one_to_one, delay: 1, weights: 0.1}
  - {from: src, to: loop, type: one_to_one, delay: 2}
  - {from: loop, to: loop, type: one_to_one, delay: 1, weights: 0.5}
record: [src, heavy, gate, protos, trace, loop]
"""


def _digests(run_dir, keys):
    return {k: hashlib.sha256(np.load(run_dir / f"{k}.npy").tobytes()).hexdigest() for k in keys}


def test_sources_are_the_groups_fed_only_by_sources(tmp_path):
    net = net_from(tmp_path, NET)
    # loop reads src with a delay: not a source; protos learns: not a source
    assert open_loop_sources(net) == ["src", "gate", "heavy"]
    net.close()
    net = net_from(tmp_path, NET, prefetch=True)
    assert net.prefetcher.sources == ["src", "gate", "heavy"]
    assert set(net.timings()) == {"src", "heavy", "gate", "protos", "trace", "loop"}
    net.close()


def test_prefetched_run_is_bit_identical(tmp_path):
    spec = load_spec(write(tmp_path, NET))
    ref = session.run(spec, steps=40, seed=3, out_dir=tmp_path / "ref", save_state=tmp_path / "s_ref")
    got = session.run(spec, steps=40, seed=3, out_dir=tmp_path / "pf", save_state=tmp_path / "s_pf", prefetch=True)
    staged = got.manifest["prefetched"]   # the worker's stage, by cost, in topological order
    assert staged and set(staged) <= {"src", "gate", "heavy"} and ("heavy" not in staged or "src" in staged)
    keys = sorted(ref.manifest["recordings"])
    assert len(keys) == 6
    assert _digests(tmp_path / "pf", keys) == _digests(tmp_path / "ref", keys)
    a, ma = checkpoint.read(tmp_path / "s_ref")
    b, mb = checkpoint.read(tmp_path / "s_pf")
    assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    assert ma["rng"] == mb["rng"] and ma["step"] == mb["step"] == 40
    # resuming a prefetched run from its checkpoint continues the same sequence
    with net_from(tmp_path, NET, seed=3) as plain:
        plain.run(55)
        want = plain.groups["trace"].out["out"].copy()
    with net_from(tmp_path, NET, seed=3, prefetch=True) as resumed:
        checkpoint.load(resumed, tmp_path / "s_pf")
        resumed.run(15)
        assert np.array_equal(resumed.groups["trace"].out["out"], want)
        assert resumed.prefetcher.stage   # calibrated on the resumed run's own first steps


def test_split_balances_the_two_threads_and_stays_exact(tmp_path):
    """The worker's stage is the set of sources that balances the threads;
    the sources left on the main thread read the stage's published outputs."""
    with net_from(tmp_path, NET, seed=5, prefetch=True) as a, net_from(tmp_path, NET, seed=5) as b:
        pf = a.prefetcher
        pf._src_s, pf._rest_s = [3.0, 0.0, 3.0], 0.5      # src, gate, heavy; the rest of the network
        pf._split()
        assert [t.group.name for t in pf.stage] == ["src"]
        assert [t.group.name for t in pf.on_main] == ["gate", "heavy"]
        heavy_in = next(l for l in a.links if l.target.name == "heavy")
        assert heavy_in.x is not a.groups["src"].out["out"]   # a published copy
        a.run(30)
        b.run(30)
        for name in ("src", "heavy", "protos", "trace", "loop"):
            assert np.array_equal(pf.output(name, "out"), b.groups[name].out["out"]), name
    with net_from(tmp_path, NET, prefetch=True) as c:
        pf = c.prefetcher
        pf._src_s, pf._rest_s = [1.0, 0.0, 5.0], 6.0      # the network outweighs the sources: all that
        pf._split()                                        # costs anything is staged (a tie: the smaller stage)
        assert [t.group.name for t in pf.stage] == ["src", "heavy"] and [t.group.name for t in pf.on_main] == ["gate"]


def test_stage_may_be_any_upstream_closed_set_of_sources(tmp_path):
    """With src (1), gate (4), heavy (1, reads src) and 2 for the network, the
    best prefix of the order src, gate, heavy is {src, gate} (5 against 3); the
    stage {gate} balances better (4 against 4), and {heavy} alone is never
    staged without its source src."""
    with net_from(tmp_path, NET, seed=5, prefetch=True) as a, net_from(tmp_path, NET, seed=5) as b:
        pf = a.prefetcher
        # {heavy} alone would tie with {src, heavy} (slower thread 10 both) and win as the smaller stage
        assert pf._balanced_stage([1.0, 0.0, 9.0], 9.0) == {0, 2}     # but heavy needs src on the worker
        pf._src_s, pf._rest_s = [1.0, 4.0, 1.0], 2.0
        pf._split()
        assert [t.group.name for t in pf.stage] == ["gate"]
        assert [t.group.name for t in pf.on_main] == ["src", "heavy"]
        a.run(30)
        b.run(30)
        for name in ("src", "gate", "heavy", "protos", "trace", "loop"):
            assert np.array_equal(pf.output(name, "out"), b.groups[name].out["out"]), name


def test_step_by_step_and_run_agree(tmp_path):
    with net_from(tmp_path, NET, seed=1, prefetch=True) as a, net_from(tmp_path, NET, seed=1) as b:
        for _ in range(7):
            a.step()
        a.run(5)
        b.run(12)
        assert np.array_equal(a.groups["protos"].out["out"], b.groups["protos"].out["out"])
        assert np.array_equal(a.prefetcher.output("src", "out"), b.groups["src"].out["out"])


def test_stop_request_finishes_the_step_already_started(tmp_path):
    def stop_at_8(net):
        if net.step_count == 8:
            net.request_stop()

    with net_from(tmp_path, NET, seed=2, prefetch=True) as a, net_from(tmp_path, NET, seed=2) as b:
        assert a.run(20, on_step=stop_at_8) == 9   # step 8 was already computing in the sources
        assert a.prefetcher.stage                  # (the worker took over after calibration)
        b.run(9)
        sa, _ = a.get_state()
        sb, _ = b.get_state()
        assert all(np.array_equal(sa[k], sb[k]) for k in sa)


def test_end_of_data_in_a_source(tmp_path):
    text = """
    network: eod
    groups:
      s: {type: test.finite_source, params: {length: 7}}
      t: {type: basic.leaky, size: 1, params: {tau: 2.0}}
    links:
      - {from: s, to: t, type: one_to_one}
    """
    with net_from(tmp_path, text, prefetch=True) as net:
        assert net.run(None) == 7
        assert net.run(5) == 0
        assert float(net.groups["t"].out["out"][0]) > 0
        net.get_state()   # consistent: the sources did not run ahead


def test_error_after_a_prefetch_refuses_to_save(tmp_path):
    spec_text = NET.replace("links:", "  bad:    {type: test.raises, params: {at: 8}}\nlinks:\n"
                                      "  - {from: trace, to: bad}")
    with net_from(tmp_path, spec_text, prefetch=True) as net:
        with pytest.raises(SimulationError, match="group 'bad'.*step 8"):
            net.run(10)
        with pytest.raises(BuildError, match="ran one step ahead"):
            checkpoint.save(net, tmp_path / "ck")
    assert not (tmp_path / "ck" / "manifest.json").exists()
