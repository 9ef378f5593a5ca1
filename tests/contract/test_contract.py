"""The shared contract suite, parametrised over every registered group type,
link type and learning rule (the engine's test types ``test.*`` excepted).

Each group type: builds from its defaults and example inputs; rejects invalid
params generated from its declarations; keeps its output arrays (same objects,
shapes and dtypes) across steps; same seed → same outputs; its state
round-trips through get_state/set_state; ``step_reference`` (numpy), where the
type has one, agrees with ``step``."""
import copy

import numpy as np
import pytest

from neurosim import GROUPS, RULES, TOPOLOGIES, BuildError, SpecError
from neurosim.links import InputLink
from neurosim.params import ParamValues, resolve_params
from neurosim.testing import drive

GROUP_TYPES = [n for n in GROUPS.names() if not n.startswith("test.")]


def _harness(name, tmp_path, seed=0):
    cls = GROUPS.get(name)
    given = cls.example_params(tmp_path)
    params = resolve_params(cls.params, given, lambda k: k)
    rng = np.random.default_rng(1234)
    inputs = cls.example_inputs(params, rng)
    try:
        return drive(cls, given, inputs, seed=seed, links=cls.example_links(), size=cls.example_size())
    except BuildError as e:
        if "pip install" in str(e) or "dataset folder not found" in str(e):
            pytest.skip(str(e))  # an optional extra, or the real data, that this machine lacks
        raise


def _snapshot(h):
    return {k: v.copy() for k, v in h.out.items()}


# The dataset readers parse real recordings in their examples (~1–2.5 s each
# over the three contracts): left to the full suite, out of the quick selection.
SLOW_TYPES = {"io.kitti", "io.tuc_log", "io.nordland", "io.g2o"}


@pytest.fixture(params=[pytest.param(n, marks=pytest.mark.slow) if n in SLOW_TYPES else n for n in GROUP_TYPES])
def group_type(request):
    return request.param


def test_builds_from_defaults_and_keeps_outputs(group_type, tmp_path):
    h = _harness(group_type, tmp_path)
    arrays = dict(h.out)
    shapes = {k: (v.shape, v.dtype) for k, v in arrays.items()}
    h.step(3)
    for k, v in h.out.items():
        assert v is arrays[k], f"{group_type} replaced its output '{k}' (must fill it in place)"
        assert (v.shape, v.dtype) == shapes[k]
        if v.dtype.kind == "f":
            assert np.isfinite(v).all(), f"{group_type}: output '{k}' not finite"


def test_rejects_invalid_params(group_type):
    cls = GROUPS.get(group_type)
    for name, decl in cls.params.items():
        for bad in decl.invalid_examples():
            with pytest.raises(SpecError, match=name):
                resolve_params(cls.params, {name: bad}, lambda k: f"groups.g.params.{k}")
    with pytest.raises(SpecError, match="unknown parameter"):
        resolve_params(cls.params, {"no_such_param_xyz": 1}, lambda k: f"groups.g.params.{k}")


def test_same_seed_same_result(group_type, tmp_path):
    a, b = _harness(group_type, tmp_path, seed=3), _harness(group_type, tmp_path, seed=3)
    a.step(3)
    b.step(3)
    for k in a.out:
        assert np.array_equal(a.out[k], b.out[k], equal_nan=True), k


def test_state_round_trips(group_type, tmp_path):
    a = _harness(group_type, tmp_path, seed=5)
    a.step(2)
    state = copy.deepcopy(a.group.get_state())
    rng_state = copy.deepcopy(a.group.rng.bit_generator.state)
    weights = [l.topology.get_state() for ls in a.links.values() for l in ls]
    outs = _snapshot(a)
    b = _harness(group_type, tmp_path, seed=99)
    b.group.set_state(state)
    b.group.rng.bit_generator.state = rng_state
    for l, w in zip([l for ls in b.links.values() for l in ls], weights):
        if w:
            l.topology.set_state(w)
    for k, v in outs.items():
        np.copyto(b.out[k], v)
    b.group.step_index = a.group.step_index
    a.step()
    b.step()
    for k in a.out:
        assert np.array_equal(a.out[k], b.out[k], equal_nan=True), f"{group_type}: '{k}' differs after reload"


WITH_REFERENCE = [n for n in GROUP_TYPES if hasattr(GROUPS.get(n), "step_reference")]


@pytest.mark.parametrize("group_type", WITH_REFERENCE)
def test_reference_agrees(group_type, tmp_path):
    a, b = _harness(group_type, tmp_path), _harness(group_type, tmp_path)
    a.group.step()
    b.group.step_reference()
    for k in a.out:
        np.testing.assert_allclose(a.out[k], b.out[k], rtol=1e-4, atol=1e-5, err_msg=k)


def test_documented(group_type):
    cls = GROUPS.get(group_type)
    doc = (cls.__doc__ or "").strip()
    assert len(doc) > 20, f"{group_type} needs a docstring with its equations"
    for name, decl in cls.params.items():
        assert decl.doc, f"{group_type}: parameter '{name}' has no doc"
    # outputs are declared on the class, each with its one line of documentation
    assert cls.outputs, f"{group_type} declares no outputs (outputs = {{name: Output(doc, dtype)}})"
    for name, decl in cls.outputs.items():
        assert len(decl.doc) > 3, f"{group_type}: output '{name}' has no doc"
    assert cls.main_output in cls.outputs or len(cls.outputs) == 1, f"{group_type}: main output not declared"


# ------------------------------------------------------------------ links
@pytest.mark.parametrize("name", [n for n in TOPOLOGIES.names() if n not in ("pattern",)])
def test_topology_projects_and_round_trips(name, tmp_path):
    cls = TOPOLOGIES.get(name)
    src_shape = (1,) if name == "modulation" else (12,)
    tgt_shape = (12,)
    p = resolve_params(cls.params, {}, lambda k: k)
    rng = np.random.default_rng(0)
    topo = cls(p, src_shape, tgt_shape, dict(cls.default_weights) or {"init": "uniform", "low": 0, "high": 1},
               rng, "a → b (in)", tmp_path)
    x = np.random.default_rng(1).random(src_shape).astype(np.float32)
    y = topo.project(x)
    if name != "modulation":
        assert y.reshape(-1).shape == (12,)
    st = topo.get_state()
    topo2 = cls(p, src_shape, tgt_shape, {"init": "zeros"} if cls.learnable else dict(cls.default_weights),
                np.random.default_rng(0), "a → b (in)", tmp_path)
    if st:
        topo2.set_state(st)
    assert np.array_equal(np.asarray(topo.project(x)), np.asarray(topo2.project(x)))


def test_pattern_reads_npy(tmp_path):
    w = np.arange(12, dtype=np.float32).reshape(3, 4)
    np.save(tmp_path / "w.npy", w)
    cls = TOPOLOGIES.get("pattern")
    topo = cls(ParamValues({"file": "w.npy"}, cls.params), (4,), (3,), {}, np.random.default_rng(0), "l", tmp_path)
    x = np.ones(4, np.float32)
    assert np.array_equal(topo.project(x), w.sum(1))


def test_neighborhood_is_a_wrapped_stencil(tmp_path):
    cls = TOPOLOGIES.get("one_to_neighborhood")
    p = ParamValues({"radius": 1, "wrap": True, "kernel": "weights", "sigma": 1.0}, cls.params)
    topo = cls(p, (5,), (5,), {"init": "constant", "value": 1.0}, np.random.default_rng(0), "l", tmp_path)
    x = np.array([1, 0, 0, 0, 0], np.float32)
    assert np.array_equal(topo.project(x), [1, 1, 0, 0, 1])
    assert topo.w.shape == (3,)  # a stencil, never a dense matrix
    p2 = ParamValues({"radius": 1, "wrap": False, "kernel": "gaussian", "sigma": 1.0}, cls.params)
    t2 = cls(p2, (4, 6), (4, 6), {}, np.random.default_rng(0), "l", tmp_path)
    img = np.zeros((4, 6), np.float32)
    img[0, 0] = 1
    out = t2.project(img)
    assert out[0, 0] == 1 and out[1, 1] == pytest.approx(np.exp(-1)) and out[3, 5] == 0


def test_random_is_sparse_with_density(tmp_path):
    cls = TOPOLOGIES.get("random")
    p = ParamValues({"density": 0.1, "seed": 1}, cls.params)
    topo = cls(p, (400,), (300,), {"init": "constant", "value": 1.0}, np.random.default_rng(0), "l", tmp_path)
    assert abs(topo.w.size / (400 * 300) - 0.1) < 0.01
    dense = np.zeros((300, 400), np.float32)
    for i in range(300):
        dense[i, topo.indices[topo.indptr[i]:topo.indptr[i + 1]]] = 1
    x = np.random.default_rng(2).random(400).astype(np.float32)
    np.testing.assert_allclose(topo.project(x), dense @ x, rtol=1e-5)


# ------------------------------------------------------------------ rules
@pytest.mark.parametrize("name", RULES.names())
def test_rule_changes_only_what_it_should(name, tmp_path):
    rcls = RULES.get(name)
    tcls = TOPOLOGIES.get("one_to_all")
    topo = tcls(ParamValues({}, {}), (6,), (5,), {"init": "constant", "value": 0.5},
                np.random.default_rng(0), "l", tmp_path)
    src = type("S", (), {"name": "s", "out": {}})()
    tgt = GROUPS.get("basic.leaky")("t", resolve_params(GROUPS.get("basic.leaky").params, {}, lambda k: k),
                                    (5,), np.random.default_rng(0))
    tgt.out = {"out": np.array([0, 1, 0, 0, 0], np.float32)}
    x = np.arange(6, dtype=np.float32) / 6
    link = InputLink(type("L", (), {"role": "in", "delay": 0})(), 0, src, "out", tgt, topo, x)
    rule = rcls(ParamValues(resolve_params(rcls.params, {}, lambda k: k).as_dict(), rcls.params))
    tgt.prepare_learning()
    tgt.recruit_mask[1] = True
    tgt.learn_mask[1] = True
    before = topo.w.copy()
    rule.apply(link, 1.0)
    changed = np.flatnonzero(np.any(topo.w != before, axis=1))
    assert list(changed) == [1], f"{name} changed rows {list(changed)}"
    before = topo.w.copy()
    rule.apply(link, 0.0)  # gate closed
    assert np.array_equal(topo.w, before)
