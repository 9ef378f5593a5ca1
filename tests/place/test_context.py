"""Context-based place cells (../shared/papers/002_6d8cf0c345f63bc2.txt): each
equation on hand-computed cases, the constant-cost property (work counters), and
a short run of networks/cxt_lp.yaml on the synthetic A/B/C route."""
import math
from pathlib import Path

import numpy as np
import pytest

import groups.place  # noqa: F401
from groups.place import context_kernels as CK
from neurosim.testing import drive

ROOT = Path(__file__).resolve().parents[2]
MOD = {"type": "modulation"}


def _gist(n_views=2, d=4, size=16, **params):
    X = np.zeros((n_views, d), np.float32)
    return drive("place.cxt_gist", {"n_cxt": 2, **params},
                 {"descriptors": [X], "azimuth": [np.zeros(n_views, np.float32)],
                  "learn": [np.zeros(1, np.float32)]}, size=size, links={"learn": MOD})


def test_eq1_eq2_gist_signatures_one_shot_and_recognition():
    h = _gist()
    h.feed("descriptors", np.array([[0, 0, 1, 1], [1, 1, 0, 0]], np.float32))
    h.feed("learn", np.ones(1, np.float32))
    h.step()
    g = h.group
    assert g.active == 2                                   # one signature per image (eq. 2 one shot)
    np.testing.assert_array_equal(g.prototypes[:2], [[0, 0, 1, 1], [1, 1, 0, 0]])
    h.feed("learn", np.zeros(1, np.float32))
    h.feed("descriptors", np.array([[0, 0.5, 1, 1], [0.5, 0.5, 0.5, 0.5]], np.float32))
    h.step()
    # eq. 1: g = 1 − mean|w − d|: image 0 → (1 − 0.5/4, 1 − 3.5/4); image 1 → (0.5, 0.5)
    assert h.out["top"][0].tolist() == [0, 1]
    np.testing.assert_allclose(h.out["top_value"][0], [0.875, 0.125], atol=1e-6)
    np.testing.assert_allclose(h.out["top_value"][1], [0.5, 0.5], atol=1e-6)
    ref = CK.signature_reference(g.prototypes[:2], [0, 0.5, 1, 1])
    np.testing.assert_allclose(ref, [0.875, 0.125])
    assert h.out["evaluated"][0] == 4 and h.out["recruited"][0] == 0


def test_gist_reuse_and_mg_eq5():
    h = _gist(reuse=0.9, n_a=4, sigma_azim=30.0)
    h.feed("descriptors", np.array([[0, 0, 1, 1], [0, 0, 1, 0.9]], np.float32))
    h.feed("azimuth", np.array([0.0, math.pi / 2], np.float32))
    h.feed("learn", np.ones(1, np.float32))
    h.step()
    assert h.group.active == 1                            # image 1 reuses the signature of image 0 (g = 0.975)
    mg = h.out["ww"][0]
    # MG = max over images of g·a: image 0 (g = 1, θ = 0), image 1 (g = 0.975, θ = π/2)
    a0 = CK.azimuth_cells(np.array([0.0]), 4, math.radians(30))[0]
    a1 = CK.azimuth_cells(np.array([math.pi / 2]), 4, math.radians(30))[0]
    np.testing.assert_allclose(mg, np.maximum(a0, 0.975 * a1), atol=1e-6)
    assert a0[0] == pytest.approx(1.0) and a0[1] == pytest.approx(math.exp(-9 / 2), rel=1e-5)
    h.feed("learn", np.zeros(1, np.float32))
    h.feed("descriptors", np.zeros((2, 4), np.float32))
    h.feed("azimuth", np.array([math.pi, math.pi], np.float32))
    h.step()                                               # R: the map of the new panorama only
    np.testing.assert_allclose(h.out["ww"][0], 0.5 * CK.azimuth_cells(np.array([math.pi]), 4,
                                                                         math.radians(30))[0], atol=1e-6)


def _landmarks(p=2, d=3, v=2, k=2, size=32, **params):
    inputs = {"descriptors": [np.zeros((p, d), np.float32)], "azimuth": [np.zeros(p, np.float32)],
              "view": [np.arange(p) % v], "context": [np.full((v, k), -1, np.int64)],
              "context_value": [np.zeros((v, k), np.float32)], "learn": [np.zeros(1, np.float32)]}
    return drive("place.cxt_landmarks", {"n_cxt": k, "n_a": 1, **params}, inputs, size=size,
                 links={"learn": MOD})


def test_eq3_eq4_contextualised_landmarks():
    h = _landmarks(interpretations=2)
    g = h.group
    # learn: PoI 0 in image 0 (read gists 3 (g = 1) and 5 (g = 0.5)), PoI 1 in image 1 (gist 7 only)
    h.feed("descriptors", np.array([[0, 0, 1], [1, 1, 1]], np.float32))
    h.feed("context", np.array([[3, 5], [7, -1]], np.int64))
    h.feed("context_value", np.array([[1.0, 0.5], [1.0, 0.0]], np.float32))
    h.feed("learn", np.ones(1, np.float32))
    h.step()
    assert g.active == 2
    # eq. 4 one shot: w^G_ik = g_k for the read signatures
    assert g.lnk_n[:2].tolist() == [2, 1]
    np.testing.assert_allclose(g.lnk_w[0], [1.0, 0.5])
    # a just-learned landmark has the activity eq. 3 gives it: (1·1 + 0.5·0.5)/2 = 0.625
    assert h.out["ww"][0, 0] == pytest.approx(0.625)
    assert h.out["ww"][1, 0] == pytest.approx(1.0)
    # recognition: one PoI [0, 0.5, 1] in image 0 whose read gists are 5 (g = 0.8) and 9 (g = 0.9)
    h.feed("learn", np.zeros(1, np.float32))
    h.feed("descriptors", np.array([[0, 0.5, 1], [0, 0.5, 1]], np.float32))
    h.feed("context", np.array([[5, 9], [5, 9]], np.int64))
    h.feed("context_value", np.array([[0.8, 0.9], [0.8, 0.9]], np.float32))
    h.step()
    # landmark 0: context (0.5·0.8 + 1·0 [gist 3 not read]) / 2 = 0.2, similarity 1 − 0.5/3
    expect = 0.2 * (1 - 0.5 / 3)
    assert h.out["ww"][0, 0] == pytest.approx(expect, rel=1e-5)
    assert h.out["ww"][1, 0] == 0.0                        # linked to gist 7 only: not computed
    assert h.out["evaluated"][0] == 2                      # 1 landmark × 2 PoIs
    ref = CK.landmark_reference(g.prototypes[:2], np.array([0, 0.5, 1]), [{3: 1.0, 5: 0.5}, {7: 1.0}],
                                {5: 0.8, 9: 0.9})
    np.testing.assert_allclose(ref, [expect, 0.0], rtol=1e-5)


def test_landmarks_without_context_threshold_and_competition():
    h = drive("place.cxt_landmarks", {"n_a": 1, "threshold": 0.5, "interpretations": 1},
              {"descriptors": [np.zeros((1, 2), np.float32)], "learn": [np.ones(1, np.float32)]}, size=8,
              links={"learn": MOD})
    for x in ([0, 0], [1, 1]):
        h.feed("descriptors", np.array([x], np.float32))
        h.step()
    h.feed("learn", np.zeros(1, np.float32))
    h.feed("descriptors", np.array([[0.2, 0.2]], np.float32))
    h.step()
    # similarities 0.8 and 0.2 → f^RT: 0.6 and 0; only the winner enters ML
    np.testing.assert_allclose(h.out["ww"][:2, 0], [0.6, 0.0], atol=1e-6)


def test_eq6_category_kernel_matches_reference():
    rng = np.random.default_rng(0)
    w = np.where(rng.random(40) < 0.4, rng.random(40), 0).astype(np.float32)
    m = rng.random(40).astype(np.float32)
    j = np.flatnonzero(w)
    ptr = np.array([0, j.size], np.int64)
    out = np.zeros(1, np.float32)
    CK.category_kernel(ptr, j.astype(np.int64), w[j], m, 0.33, np.array([0], np.int64), 1,
                       np.zeros(64, np.float32), out)
    assert out[0] == pytest.approx(CK.category_reference(w, m, 0.33), abs=1e-6)
    # hand case: couples |w − m| = 0.1, 0.5, 0.9 → ρ = 1/3 keeps the best one → 0.9
    out2 = np.zeros(1, np.float32)
    CK.category_kernel(np.array([0, 3], np.int64), np.arange(3, dtype=np.int64), np.array([1, 1, 1], np.float32),
                       np.array([0.9, 0.5, 0.1], np.float32), 1 / 3, np.array([0], np.int64), 1,
                       np.zeros(8, np.float32), out2)
    assert out2[0] == pytest.approx(0.9)


def test_eq6_vigilance_recruitment_and_eq7_heaviside_context():
    m = np.zeros((4, 1), np.float32)
    cxt = drive("place.cxt_categories", {"rho_m": 1.0, "n_cxt": 2, "prune": 0.0, "vigilance": 0.8},
                {"in": [m], "learn": [np.zeros(1, np.float32)]}, size=8, links={"learn": MOD})
    assert cxt.step().out["novel"][0] == 1.0               # nothing learned yet
    cxt.feed("in", np.array([[1], [0.5], [0], [0]], np.float32))
    cxt.feed("learn", np.ones(1, np.float32))
    cxt.step()
    assert cxt.group.active == 1 and cxt.out["recruited"][0]
    cxt.feed("learn", np.zeros(1, np.float32))
    cxt.feed("in", np.array([[0.8], [0.5], [0.3], [0]], np.float32))
    cxt.step()
    # eq. 6 over the 2 learned couples: 1 − (0.2 + 0)/2 = 0.9 ≥ v → not novel
    assert cxt.out["out"][0] == pytest.approx(0.9) and cxt.out["novel"][0] == 0.0
    cxt.feed("in", np.array([[0.2], [0.5], [0], [0]], np.float32))
    cxt.step()
    assert cxt.out["out"][0] == pytest.approx(0.6) and cxt.out["novel"][0] == 1.0
    # places (eq. 7): learned with read contexts {0, 1}; then only context 1 read → factor 1/2
    pl = drive("place.cxt_categories", {"rho_m": 1.0, "n_cxt": 2, "prune": 0.0},
               {"in": [np.array([[1.0], [0.0]], np.float32)], "context": [np.array([0, 1], np.int64)],
                "learn": [np.ones(1, np.float32)]}, size=8, links={"learn": MOD})
    pl.step()
    assert pl.group.cl_n[0] == 2
    pl.feed("learn", np.zeros(1, np.float32))
    pl.feed("context", np.array([1, 4], np.int64))
    pl.step()
    assert pl.out["out"][0] == pytest.approx(0.5)          # H·similarity: (1 + 0)/2 × 1
    pl.feed("context", np.array([4, -1], np.int64))
    pl.step()
    assert pl.out["out"][0] == 0.0 and pl.out["evaluated"][0] == 0   # out of context: not computed


def test_constant_cost_landmarks_evaluated_bounded_by_read_contexts():
    """Totals grow (landmarks, gist links) while the landmarks computed per step stay
    bounded: what N_cxt read signatures carry, not N_L (sect. IV, VIII)."""
    rng = np.random.default_rng(1)
    p, v, k = 10, 2, 3
    h = _landmarks(p=p, d=8, v=v, k=k, size=4096)
    evaluated, totals = [], []
    for t in range(120):
        learn = t % 2 == 0
        base = 3 * (t // 2)                                # each place brings its own gist signatures
        top = np.array([[base, base + 1, base + 2], [base + 1, base + 2, base]], np.int64)
        h.feed("descriptors", rng.random((p, 8), dtype=np.float32))
        h.feed("context", top)
        h.feed("context_value", np.full((v, k), 0.9, np.float32))
        h.feed("learn", np.full(1, 1.0 if learn else 0.0, np.float32))
        h.step()
        if not learn:
            evaluated.append(h.out["evaluated"][0])
            totals.append(h.group.active)
    assert totals[-1] > 10 * totals[0]                     # N_L grows …
    assert max(evaluated) <= p * p                         # … the work per step does not
    assert evaluated[-1] == evaluated[5]
    # without context every landmark is computed at every PoI: the work grows with N_L
    h2 = drive("place.cxt_landmarks", {"n_a": 1}, {"descriptors": [rng.random((p, 8), dtype=np.float32)],
                                                    "learn": [np.ones(1, np.float32)]}, size=4096,
               links={"learn": MOD})
    h2.step(5)
    h2.feed("learn", np.zeros(1, np.float32))
    h2.step()
    assert h2.out["evaluated"][0] == p * h2.group.active


def test_views_descriptor_windows():
    img = np.zeros((16, 64, 3), np.float32)
    img[:, 8:24] = 1.0                                     # a bright band
    az = np.mod(-np.arange(64) * 2 * np.pi / 64, 2 * np.pi).astype(np.float32)
    h = drive("place.cxt_views", {"n_views": 4, "max_views": 5, "view_width": 16, "descriptor": "proflum"},
              {"image": [img], "azimuths": [az]})
    h.step()
    o = h.out
    assert o["valid"].tolist() == [1, 1, 1, 1, 0]
    assert o["centre"][:4].tolist() == [0, 48, 32, 16]       # azimuths decrease with the column
    # view 3 (columns 8…23): all bright → flat → 0; view 0 (columns 56…7): dark → 0
    assert o["gist"].shape == (5, 4)
    np.testing.assert_allclose(o["gist"][3], 0.0)
    np.testing.assert_allclose(o["grey"][0, 10], 1.0, atol=1e-6)
    h2 = drive("place.cxt_views", {"n_views": 1, "max_views": 1, "view_width": 32, "descriptor": "proflum",
                                   "heading": -90.0}, {"image": [img], "azimuths": [az]})
    h2.step()
    # centre column 16, window columns 0…31 in κ = 4 blocks: blocks 2…5 bright
    np.testing.assert_allclose(h2.out["gist"][0], [0, 0, 1, 1, 1, 1, 0, 0])


@pytest.mark.parametrize("descriptor, colour", [("allprof", True), ("profcol", True), ("profgab", False),
                                                ("proflum", False)])
def test_gist_views_equal_views_computing_the_descriptors(descriptor, colour):
    """place.cxt_gist_views on place.cxt_views' blocks gives the descriptors that
    cxt_views computes itself, bit for bit (fewer images than max_views, images
    across the wrap), and the cut and the grey image do not change with blocks."""
    rng = np.random.default_rng(11)
    shape = (48, 240, 3) if colour else (48, 240)
    common = {"n_views": 4, "max_views": 6, "view_width": 64, "sigma": 4.0, "wavelength": 8.0, "heading": 7.0}
    for trial in range(3):
        img = rng.random(shape, dtype=np.float32) ** (1 + trial)
        az = np.mod(0.3 * trial - np.arange(240) * 2 * np.pi / 240, 2 * np.pi).astype(np.float32)
        whole = drive("place.cxt_views", {**common, "descriptor": descriptor}, {"image": [img], "azimuths": [az]})
        whole.step()
        cut = drive("place.cxt_views", {**common, "descriptor": "none", "blocks": True},
                    {"image": [img], "azimuths": [az]})
        cut.step()
        for k in ("grey", "centre", "valid", "azimuth", "count"):
            assert np.array_equal(cut.out[k], whole.out[k]), k
        gv = drive("place.cxt_gist_views", {"view_width": 64, "sigma": 4.0, "wavelength": 8.0,
                                            "descriptor": descriptor},
                   {"blocks": [cut.out["blocks"]], "centres": [cut.out["centre"]], "valid": [cut.out["valid"]]})
        gv.step()
        assert gv.out["gist"].shape == whole.out["gist"].shape
        assert np.array_equal(gv.out["gist"].view(np.uint32), whole.out["gist"].view(np.uint32))
        assert gv.out["gist"][:4].std() > 0.1 and not gv.out["gist"][4:].any()


def test_gist_views_reject_grey_blocks_for_colour_descriptors():
    from neurosim import BuildError
    with pytest.raises(BuildError, match="RGB"):
        drive("place.cxt_gist_views", {"descriptor": "profcol", "view_width": 32},
              {"blocks": [np.zeros((12, 60, 1), np.float32)], "centres": [np.zeros(3, np.float32)]})


@pytest.mark.slow
def test_split_descriptors_leave_cxt_lp_unchanged_and_balance_prefetch(tmp_path):
    """networks/cxt_lp.yaml computes the descriptors in place.cxt_gist_views; with
    cxt_views computing them itself (the previous form) every output of a short
    run is the same, bit for bit. The descriptors and the gradient are two
    open-loop chains from the cut, so that prefetch's worker can take camera, cut
    and gradient and leave the descriptors to the main thread."""
    from neurosim.network import build
    from neurosim.prefetch import open_loop_sources
    from neurosim.spec import load_spec
    text = (ROOT / "networks/cxt_lp.yaml").read_text()
    start, end = text.index("  # the descriptors in a group"), text.index("  gist:\n")
    base = ROOT / "networks/cxt_base.yaml"
    single = (text[:start] + text[end:]).replace("include: cxt_base.yaml", f"include: {base}")
    single = single.replace("  - {from: views.blocks, to: gist_views, role: blocks}\n"
                            "  - {from: views.centre, to: gist_views, role: centres}\n"
                            "  - {from: views.valid, to: gist_views, role: valid}\n"
                            "  - {from: gist_views, to: gist, role: descriptors}\n",
                            "  - {from: views.gist, to: gist, role: descriptors}\n")
    assert "gist_views" not in single
    (tmp_path / "single.yaml").write_text(single)
    ov = {"world": str(ROOT / "groups/io/world/cxt_abc.yaml"), "groups.robot.params.start": [0.0, 0.0],
          "groups.robot.params.end": [63.1, 0.0], "step": 2.0, "width": 600, "height": 120,
          "view_width": 176, "n_views": 7, "places": 64, "contexts": 64, "landmarks": 2048, "gists": 512}
    nets = [build(load_spec(path, ov, record=[]), seed=0)
            for path in (ROOT / "networks/cxt_lp.yaml", tmp_path / "single.yaml")]
    split, one = nets
    assert "gist_views" in split.groups and "gist_views" not in one.groups
    for _ in range(8):
        for net in nets:
            net.step()
        assert np.array_equal(split.groups["gist_views"].out["gist"], one.groups["views"].out["gist"])
        for g in ("gist", "contexts", "landmarks", "places", "focus", "rhotheta"):
            for k, a in split.groups[g].out.items():
                assert np.array_equal(a, one.groups[g].out[k]), (g, k)
    assert split.groups["places"].active >= 2 and split.groups["gist_views"].out["gist"].std() > 0.1
    src = open_loop_sources(split)
    assert {"views", "gradient", "gist_views", "focus"} <= set(src)
    assert not any(l.source.name == "gist_views" and l.target.name in ("gradient", "focus", "rhotheta")
                   for l in split.links)
    for net in nets:
        net.close()


def test_cxt_lp_on_the_synthetic_route_quick():
    from neurosim.network import build
    from neurosim.spec import load_spec
    ov = {"world": str(ROOT / "groups/io/world/cxt_abc.yaml"), "groups.robot.params.start": [0.0, 0.0],
          "groups.robot.params.end": [63.1, 0.0], "step": 2.0, "width": 600, "height": 120,
          "view_width": 176, "n_views": 7, "places": 64, "contexts": 64, "landmarks": 2048, "gists": 512}
    net = build(load_spec(ROOT / "networks/cxt_lp.yaml", ov, record=[]), seed=0)
    ev = []
    for _ in range(20):
        net.step()
        ev.append(net.groups["landmarks"].out["evaluated"][0])
    g = net.groups
    assert 2 <= g["places"].active <= 10                   # every other panorama at most
    assert g["contexts"].active == g["places"].active
    assert g["gist"].active == 7 * g["places"].active      # a signature per image learned
    assert max(ev) < 35 * g["landmarks"].active            # never all landmarks at all PoIs
    net.close()


# ----------------------------------------------------------------------------- speed kernels
def _smooth_descriptors(rng, n, d):
    """Rows like min-max normalised column profiles: smooth random walks in [0, 1]."""
    x = np.cumsum(rng.normal(size=(n, d)), axis=1)
    x -= x.min(axis=1, keepdims=True)
    return (x / x.max(axis=1, keepdims=True)).astype(np.float32)


def test_pruned_gist_search_is_exact_and_prunes():
    rng = np.random.default_rng(3)
    n, d, k, cap = 600, 200, 7, 700
    base = _smooth_descriptors(rng, 60, d)
    protos = np.clip(base[rng.integers(0, 60, n)] + rng.normal(0, 0.05, (n, d)), 0, 1).astype(np.float32)
    proto = np.zeros((cap, d), np.float32)
    proto[:n] = protos
    b, c = CK.GIST_BLOCK, CK.GIST_COARSE
    nf = (d + b - 1) // b
    pf = np.zeros((cap, nf), np.float32)
    pc = np.zeros(((nf + c - 1) // c, cap), np.float32)               # transposed
    for i in range(n):
        CK.gist_bounds_kernel(proto[i], b, c, pf[i], pc[:, i].copy())
        sums = np.zeros(pc.shape[0], np.float32)
        CK.gist_bounds_kernel(proto[i], b, c, pf[i], sums)
        pc[:, i] = sums
    X = np.clip(base[:5] + rng.normal(0, 0.05, (5, d)), 0, 1).astype(np.float32)
    top = np.zeros((5, k), np.int64)
    topv = np.zeros((5, k), np.float32)
    cnt = np.zeros(2, np.int64)
    new = CK.gist_panorama_kernel(proto, pf, pc, n, cap, X, np.ones(5, np.float32), False, 1.0, k, b, c,
                                  np.zeros((5, nf), np.float32), np.zeros((5, pc.shape[0]), np.float32),
                                  np.zeros((5, cap), np.float32), np.zeros(2 * k, np.float32),
                                  np.zeros(2 * k, np.int64), top, topv, cnt)
    assert new == n and cnt[1] == 0
    for r in range(5):
        g = CK.signature_reference(protos, X[r])
        ref = np.argsort(-g, kind="stable")[:k]
        assert top[r].tolist() == ref.tolist()                      # the exact N_cxt best, in order
        np.testing.assert_allclose(topv[r], g[ref], atol=1e-5)
    assert cnt[0] < 0.5 * 5 * n                                     # eq. 1 computed for a minority only
    # learning: image 0 recruits (g = 1 first), image 1 identical to image 0 reuses it (reuse 1)
    X2 = np.stack([X[0] * 0.5, X[0] * 0.5, X[1]]).astype(np.float32)
    top2 = np.zeros((3, k), np.int64)
    topv2 = np.zeros((3, k), np.float32)
    new = CK.gist_panorama_kernel(proto, pf, pc, n, cap, X2, np.ones(3, np.float32), True, 1.0, k, b, c,
                                  np.zeros((3, nf), np.float32), np.zeros((3, pc.shape[0]), np.float32),
                                  np.zeros((3, cap), np.float32), np.zeros(2 * k, np.float32),
                                  np.zeros(2 * k, np.int64), top2, topv2, cnt)
    assert new == n + 2 and cnt[1] == 2
    assert top2[0, 0] == n and topv2[0, 0] == 1.0
    assert top2[1, 0] == n and topv2[1, 0] == pytest.approx(1.0)   # reused
    assert top2[2, 0] == n + 1
    np.testing.assert_array_equal(proto[n], X2[0])
    np.testing.assert_allclose(pf[n + 1], [X[1][t * b:(t + 1) * b].sum() for t in range(nf)], rtol=1e-5)
    np.testing.assert_allclose(pc[:, n + 1], [X[1][t * b * c:(t + 1) * b * c].sum() for t in range(pc.shape[0])],
                               rtol=1e-5)


def test_gist_group_pruned_matches_full_scan():
    rng = np.random.default_rng(4)
    h = _gist(n_views=3, d=96, size=256, n_cxt=3)
    base = _smooth_descriptors(rng, 40, 96)
    h.feed("learn", np.ones(1, np.float32))
    for t in range(30):
        h.feed("descriptors", base[rng.integers(0, 40, 3)])
        h.step()
    g = h.group
    assert 20 <= g.active <= 40                                     # one per distinct image (reuse 1)
    h.feed("learn", np.zeros(1, np.float32))
    X = np.clip(base[:3] + rng.normal(0, 0.02, (3, 96)), 0, 1).astype(np.float32)
    h.feed("descriptors", X)
    h.step()
    for r in range(3):
        gg = CK.signature_reference(g.prototypes[:g.active], X[r])
        ref = np.argsort(-gg, kind="stable")[:3]
        assert h.out["top"][r].tolist() == ref.tolist()
    assert h.out["evaluated"][0] < 3 * g.active


def test_fanout_bounds_the_landmarks_a_gist_brings():
    """One gist signature read by every image: without the fan-out its list would hold
    every landmark; with F it keeps the F strongest links, the others pruned on both sides."""
    rng = np.random.default_rng(5)
    p, f = 4, 6
    h = _landmarks(p=p, d=8, v=1, k=2, size=256, fanout=f)
    g = h.group
    h.feed("learn", np.ones(1, np.float32))
    ws = []
    for t in range(10):
        w0 = 0.3 + 0.05 * t                                   # gist 0 read with a growing g
        ws.append(w0)
        h.feed("descriptors", rng.random((p, 8), dtype=np.float32))
        h.feed("view", np.zeros(p, np.int64))
        h.feed("context", np.array([[0, 10 + t]], np.int64))
        h.feed("context_value", np.array([[w0, 1.0]], np.float32))
        h.step()
    assert g.active == 10 * p
    assert g.fan_n[0] == f                                    # bounded …
    kept = sorted(g.fan_w[0].tolist())
    np.testing.assert_allclose(kept, sorted(np.repeat(ws, p)[-f:]), atol=1e-6)   # … by the strongest links
    pruned = [i for i in range(g.active) if i not in set(g.fan_l[0].tolist())]
    assert all(g.lnk_w[i, 0] == 0.0 for i in pruned)          # pruned on the landmark's side too
    assert all(g.lnk_w[i, 0] > 0.0 for i in g.fan_l[0])
    h.feed("learn", np.zeros(1, np.float32))
    h.feed("context", np.array([[0, -1]], np.int64))
    h.feed("context_value", np.array([[0.9, 0.0]], np.float32))
    h.step()
    assert h.out["evaluated"][0] == p * f                      # N_cxt·F bound, not N_L


def test_fused_block_grey_and_quickselect():
    rng = np.random.default_rng(6)
    img = rng.random((20, 36, 3), dtype=np.float32)
    blk = np.zeros((5, 9, 3), np.float32)
    grey = np.zeros((20, 36), np.float32)
    CK.rgb_block_grey_kernel(img, 4, blk, grey)
    np.testing.assert_allclose(grey, img @ np.array([0.299, 0.587, 0.114], np.float32), atol=1e-6)
    np.testing.assert_allclose(blk, img.reshape(5, 4, 9, 4, 3).mean(axis=(1, 3)), atol=1e-6)
    for n, kk in ((1, 1), (7, 3), (50, 17), (50, 50), (64, 1)):
        a = np.round(rng.random(n) * 5).astype(np.float32)    # with ties
        b = a.copy()
        CK._select_smallest(b, n, kk)
        assert np.sort(b[:kk]).tolist() == np.sort(a)[:kk].tolist()


@pytest.mark.slow
def test_decimated_dog_close_to_exact_and_same_points():
    from scipy.ndimage import gaussian_filter
    from groups.vision.focus import dog_kernel, gaussian_window
    rng = np.random.default_rng(7)
    img = gaussian_filter(rng.random((96, 400)), 1.0, mode="wrap").astype(np.float32)
    h, w = img.shape
    g1, g2 = gaussian_window(2.0, 33), gaussian_window(8.0, 33)
    exact = np.zeros_like(img)
    dog_kernel(img, g1, g2, True, exact, np.zeros((33, w), np.float32), np.zeros((33, w), np.float32),
               np.zeros(w + 32, np.float32), 10, 86)
    gs, gh = gaussian_window(2.0, 13), gaussian_window(math.sqrt(64 - 0.25) / 2, 17)
    c0, c1, fx = CK.decimated_columns(w)
    approx = np.full_like(img, 9.0)
    CK.dog_decimated_kernel(img, gs, gh, approx, np.zeros((48, 200), np.float32), np.zeros((48, 200), np.float32),
                            np.zeros((48, w), np.float32), np.zeros(w, np.float32), np.zeros(w, np.float32),
                            np.zeros(w + 40, np.float32), c0, c1, fx, 10, 86)
    assert np.abs(approx[10:86] - exact[10:86]).max() < 0.03 * np.abs(exact[10:86]).max()   # 1.2 % on campus
    assert (approx[:10] == 0).all() and (approx[86:] == 0).all()
    # the focus group: the same points of interest but a few
    cen = np.array([50.0, 150.0, 250.0, 350.0], np.float32)
    pts = {}
    for mode in ("exact", "decimated"):
        hh = drive("place.cxt_focus", {"view_width": 100, "dog": mode, "border": 10},
                   {"image": [img], "centres": [cen]})
        hh.step()
        pts[mode] = {tuple(p) for p in hh.out["points"][hh.out["valid"] > 0].tolist()}
    assert len(pts["exact"] & pts["decimated"]) >= 0.8 * len(pts["exact"])
