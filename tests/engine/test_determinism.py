"""Results do not depend on numba's cache: a reference network run in a fresh
process on an empty NUMBA_CACHE_DIR (every kernel compiled there: a cold cache)
and again on the cache it left (every kernel loaded: a warm one), then warm on
2 threads with prefetch, records the same bits.

Kernels compiled with ``fastmath`` broke this: LLVM chose the order of a sum
(and where to fuse multiply–adds) anew in each compile, and an njit function
called from another one exists twice — compiled on its own and as a copy in its
caller's module — so which copy ran depended on the cache (RatSLAM's
``view.difference`` moved by 1 ulp at a few steps; the context model's gist
activities from the first panorama). The kernels now sum in an order written in
the code (``neurosim.kernels``): the primitives are checked against that order
here, and no kernel may be compiled with fastmath again."""
import ast
import hashlib
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from neurosim.data import data_root
from neurosim.kernels import dot_f32, fma, l1_sum4_f32, l1_sum_f32

pytestmark = pytest.mark.slow   # fresh-cache subprocess runs, ~1 min

ROOT = Path(__file__).resolve().parents[2]


def _env(cache: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    root = data_root(required=False)
    if root is not None:
        env["NEUROSIM_DATA"] = str(root)          # the subprocesses read the same data
    return env


def _run(network: str, out: Path, cache: Path, steps: int, record: str, sets=(), extra=()) -> dict:
    cmd = [sys.executable, "-m", "neurosim.cli", "run", str(ROOT / "networks" / network), "--steps", str(steps),
           "--record", record, "--out", str(out), "--no-progress", *extra]
    for s in sets:
        cmd += ["--set", s]
    r = subprocess.run(cmd, env=_env(cache), capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, f"{' '.join(cmd)}\n{r.stdout}\n{r.stderr}"
    files = sorted(out.glob("*.npy"))
    assert files, f"nothing recorded in {out}"
    return {f.stem: hashlib.sha256(f.read_bytes()).hexdigest() for f in files}


def _cold_then_warm(tmp_path, network, steps, record, sets=()):
    cache = tmp_path / "numba-cache"            # one fresh cache for the three runs
    cache.mkdir()
    cold = _run(network, tmp_path / "cold", cache, steps, record, sets)
    assert any(cache.rglob("*.nbi")), "the cold run left no numba cache: the warm run would not be warm"
    warm = _run(network, tmp_path / "warm", cache, steps, record, sets)
    warm2 = _run(network, tmp_path / "warm-2threads-prefetch", cache, steps, record, sets,
                 extra=("--threads", "2", "--prefetch"))
    assert set(record.split(",")) <= set(cold)
    for name, got in (("warm", warm), ("warm, 2 threads, prefetch", warm2)):
        differ = sorted(k for k in cold if cold[k] != got.get(k))
        assert not differ, f"{network}: {', '.join(differ)} differ between the cold run and the {name} one"


def test_ratslam_same_bits_on_cold_and_warm_numba_cache(tmp_path):
    """RatSLAM on Nordland frames (vision.template → ratslam.view_cells with its
    float32 template sums → pose cells → experience map)."""
    root = data_root(required=False)
    nordland = root / "nordland" if root is not None else Path(
        os.environ.get("NEUROSIM_DATA") or ROOT.parent / "shared" / "data") / "nordland"
    if not nordland.is_dir():
        pytest.skip(f"Nordland frames not found at {nordland} (set NEUROSIM_DATA)")
    _cold_then_warm(tmp_path, "ratslam.yaml", 30,
                    "view.difference,view.id,view.shift,template.out,pose.pose,pose.energy,map.current,map.pose",
                    sets=("range=[0, 30]", "templates=500"))


def test_synthetic_world_network_same_bits_on_cold_and_warm_numba_cache(tmp_path):
    """The global pathway of the context-based place cells on the synthetic campus
    (networks/cxt_gist.yaml, no data needed): the gist descriptors, the pruned
    gist scan (float32 L1 sums in kernels called from other kernels: it moved by
    1 ulp from the first panorama on a warm cache) and the place cells."""
    _cold_then_warm(tmp_path, "cxt_gist.yaml", 6,
                    "views.grey,views.gist,gist.top,gist.top_value,gist.ww,places.out,places.top_value")


# ------------------------------------------------------------------ the order-fixed primitives

@njit(cache=False)
def _l1_and_dot(a, b):
    return l1_sum_f32(a, b), dot_f32(a, b)


@njit(cache=False)
def _l1_four(a, b0, b1, b2, b3):
    return l1_sum4_f32(a, b0, b1, b2, b3), (l1_sum_f32(a, b0), l1_sum_f32(a, b1), l1_sum_f32(a, b2),
                                            l1_sum_f32(a, b3))


@njit(cache=False)
def _l1_in_a_loop(w, x, out):           # another caller, another context: the same bits
    for k in range(w.shape[0]):
        out[k] = l1_sum_f32(w[k], x)


@njit(cache=False)
def _fma(a, b, c):
    return fma(a, b, c)


def _documented_l1(t):
    """The order of l1_sum_f32's docstring, in numpy float32."""
    n = t.size
    n8 = n // 8 * 8
    s = np.zeros(32, np.float32)
    for i in range(n8):
        s[i % 32] = np.float32(s[i % 32] + t[i])
    u = (s[:16] + s[16:]).astype(np.float32)
    while u.size > 1:
        u = (u[:u.size // 2] + u[u.size // 2:]).astype(np.float32)
    tail = np.float32(0.0)
    for i in range(n8, n):
        tail = np.float32(tail + t[i])
    return np.float32(u[0] + tail)


@pytest.mark.parametrize("n", [0, 1, 7, 8, 9, 15, 16, 17, 24, 25, 31, 32, 33, 47, 48, 56, 57, 63, 64, 65, 97, 500,
                               1024])
def test_l1_sum_takes_its_documented_order(n):
    rng = np.random.default_rng(n)
    a = rng.random(n, dtype=np.float32)
    b = rng.random(n + 3, dtype=np.float32)          # b may be longer: the length is a's
    l1, dot = _l1_and_dot(a, b)
    assert l1 == _documented_l1(np.abs(a - b[:n]))
    assert dot == pytest.approx(float(np.dot(a.astype(np.float64), b[:n])), rel=1e-5, abs=1e-6)
    out = np.zeros(3, np.float32)
    _l1_in_a_loop(np.stack([b[:n]] * 3), a, out)
    assert (out == l1).all()


def test_l1_sum4_is_four_l1_sums_bit_for_bit():
    rng = np.random.default_rng(0)
    for n in (3, 16, 25, 40, 500, 1031):
        a = rng.random(n, dtype=np.float32)
        bs = [rng.random(n, dtype=np.float32) for _ in range(4)]
        four, one = _l1_four(a, *bs)
        assert four == one


def test_fma_rounds_once():
    x = np.float32(1.0 + 2.0 ** -12)
    c = -np.float32(1.0 + 2.0 ** -11)
    # x·x = 1 + 2⁻¹¹ + 2⁻²⁴: fused, the 2⁻²⁴ survives; rounded first, it is lost
    assert _fma(x, x, c) == np.float32(2.0 ** -24)
    assert np.float32(x * x) + c == 0.0
    y = 1.0 + 2.0 ** -27                            # the same in float64
    assert _fma(y, y, -(1.0 + 2.0 ** -26)) == 2.0 ** -54
    assert y * y - (1.0 + 2.0 ** -26) == 0.0


def test_no_kernel_is_compiled_with_fastmath():
    """fastmath lets LLVM reorder sums and fuse multiply–adds differently in each
    compile (see the module docstring); the kernels use neurosim.kernels instead."""
    found = []
    for path in sorted((ROOT / "groups").rglob("*.py")) + sorted((ROOT / "neurosim").rglob("*.py")):
        tree = ast.parse(path.read_text(), str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Call) and any(k.arg == "fastmath" for k in node.keywords):
                found.append(f"{path.relative_to(ROOT)}:{node.lineno}")
    assert not found, "fastmath in: " + ", ".join(found)
