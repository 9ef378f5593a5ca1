"""Numba kernels behind the engine's link helpers (``nogil`` so that groups of one
generation can run them on parallel threads), and the order-fixed float
primitives the group kernels use instead of ``fastmath``.

No kernel is compiled with ``fastmath``. Its "reassoc" and "contract" let LLVM
choose the order of a sum and where to fuse a multiply and an add, anew each
time it optimises a function; an njit function called from another one is
compiled twice — in its own module, and as a copy linked into its caller's and
optimised again there — and which copy a call reached depended on what the
process had compiled itself and what it had loaded from numba's cache, so the
bits of a run depended on the cache. The primitives below keep the speed with
an order written in the code: :func:`l1_sum_f32`, :func:`l1_sum4_f32` and
:func:`dot_f32` vectorise a float32 reduction over a fixed set of 32 partial
sums, and :func:`fma` is one fused multiply–add where the code writes it (one
rounding, ``llvm.fma``: the same bits in every context and on every machine; a
library call, slow but exact, on a CPU without FMA).

They are ``@intrinsic``: their IR is generated inside each caller, and numba's
cache of a caller does not see edits to this file — after changing one, clear
the callers' caches (``__pycache__/*.nbc``, or a fresh ``NUMBA_CACHE_DIR``).
"""
from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

# ------------------------------------------------------------------ order-fixed primitives
_W = 16                     # float32 lanes of one vector (two 8-lane registers where there is no AVX-512)
_F32 = ir.FloatType()
_I32 = ir.IntType(32)
_I64 = ir.IntType(64)
_V = ir.VectorType(_F32, _W)
_V8 = ir.VectorType(_F32, 8)


def _f32_c_1d(t) -> bool:
    return isinstance(t, types.Array) and t.ndim == 1 and t.dtype == types.float32 and t.layout == "C"


def _shuffle(builder, x, y, lanes):
    return builder.shuffle_vector(x, y, ir.Constant(ir.VectorType(_I32, len(lanes)), lanes))


def _load(builder, base, off, vt):
    return builder.load(builder.bitcast(builder.gep(base, [off]), vt.as_pointer()), align=4)


def _load8_padded(builder, base, off):
    """Eight floats from base[off] in lanes 0…7 of a 16-lane vector, +0 in lanes 8…15."""
    return _shuffle(builder, _load(builder, base, off, _V8), ir.Constant(_V8, [0.0] * 8), list(range(16)))


def _hsum(builder, v):
    """The 16 lanes of v summed by halving: u_l = v_l + v_{l+8}, then + 4, + 2, + 1."""
    w = _W
    while w > 1:
        w //= 2
        v = builder.fadd(_shuffle(builder, v, v, list(range(w))), _shuffle(builder, v, v, list(range(w, 2 * w))))
    return builder.extract_element(v, ir.Constant(_I32, 0))


def _reduce_codegen(kind, n_b=1, nv=2):
    """IR of (Σ_i t(a_i, b_i) for b in the n_b arrays after a) over i < len(a),
    t = |a − b| ('l1') or a·b ('dot', fused), each sum over L = 16·nv partial
    sums in the order of :func:`l1_sum_f32` (a's vectors loaded once for all the b's)."""
    def codegen(context, builder, signature, args):
        arrs = [cgutils.create_struct_proxy(ty)(context, builder, value=v) for ty, v in zip(signature.args, args)]
        pa = arrs[0].data
        pbs = [x.data for x in arrs[1:]]
        n = cgutils.unpack_tuple(builder, arrs[0].shape, 1)[0]
        mod = builder.module
        v_fabs = mod.declare_intrinsic("llvm.fabs.v16f32", (), ir.FunctionType(_V, [_V]))
        s_fabs = mod.declare_intrinsic("llvm.fabs.f32", (), ir.FunctionType(_F32, [_F32]))
        v_fma = mod.declare_intrinsic("llvm.fma.v16f32", (), ir.FunctionType(_V, [_V] * 3))
        s_fma = mod.declare_intrinsic("llvm.fma.f32", (), ir.FunctionType(_F32, [_F32] * 3))

        def const(v):
            return ir.Constant(_I64, v)

        def add_term(s, x, y, vec):
            """s + t(x, y): s + |x − y| ('l1'), fma(x, y, s) ('dot'). A +0 lane of
            x and y adds +0 (l1) or +0·+0 (dot): s unchanged, as no partial sum is −0."""
            if kind == "l1":
                return builder.fadd(s, builder.call(v_fabs if vec else s_fabs, [builder.fsub(x, y)]))
            return builder.call(v_fma if vec else s_fma, [x, y, s])

        def add_vectors(q, load):
            x = load(pa)
            for acc, pb in zip(accs, pbs):
                builder.store(add_term(builder.load(acc[q]), x, load(pb), True), acc[q])

        zero = ir.Constant(_V, [0.0] * _W)
        accs = [[cgutils.alloca_once_value(builder, zero) for _ in range(nv)] for _ in pbs]
        width = _W * nv
        nch = builder.udiv(n, const(width))
        with cgutils.for_range(builder, nch) as loop:              # lane l: the i ≡ l (mod L)
            off = builder.mul(loop.index, const(width))
            for q in range(nv):
                o = builder.add(off, const(_W * q))
                add_vectors(q, lambda p, o=o: _load(builder, p, o, _V))
        base = builder.mul(nch, const(width))                      # the rest (< L): lanes 0… in turn
        k16 = builder.udiv(builder.sub(n, base), const(_W))        # whole 16-vectors left (< nv)
        for q in range(nv - 1):
            with builder.if_then(builder.icmp_unsigned(">", k16, const(q))):
                o = builder.add(base, const(_W * q))
                add_vectors(q, lambda p, o=o: _load(builder, p, o, _V))
        o8 = builder.add(base, builder.mul(k16, const(_W)))
        with builder.if_then(builder.icmp_unsigned("<=", builder.add(o8, const(8)), n)):
            for q in range(nv):                                     # eight more: lanes 16·k16 … + 7
                with builder.if_then(builder.icmp_unsigned("==", k16, const(q))):
                    add_vectors(q, lambda p: _load8_padded(builder, p, o8))
        start = builder.mul(builder.udiv(n, const(8)), const(8))
        tails = [cgutils.alloca_once_value(builder, ir.Constant(_F32, 0.0)) for _ in pbs]
        with cgutils.for_range(builder, builder.sub(n, start)) as loop:     # the last len % 8, in order
            i = builder.add(start, loop.index)
            x = builder.load(builder.gep(pa, [i]))
            for tail, pb in zip(tails, pbs):
                builder.store(add_term(builder.load(tail), x, builder.load(builder.gep(pb, [i])), False), tail)
        sums = []
        for acc, tail in zip(accs, tails):
            vs = [builder.load(a) for a in acc]
            while len(vs) > 1:                                      # (s_0…15 + s_16…31) + (s_32…47 + s_48…63)
                vs = [builder.fadd(vs[j], vs[j + 1]) for j in range(0, len(vs), 2)]
            sums.append(builder.fadd(_hsum(builder, vs[0]), builder.load(tail)))
        if n_b == 1:
            return sums[0]
        return context.make_tuple(builder, signature.return_type, sums)
    return codegen


@intrinsic
def l1_sum_f32(typingctx, a, b):
    """Σ_{i < len(a)} |a_i − b_i| over float32 C-contiguous 1-D arrays (``b`` at
    least as long), in float32, in a fixed order: the elements below
    n₈ = 8⌊n/8⌋ go to 32 partial sums s_l by l = i mod 32 (each in ascending i),
    combined as u_l = s_l + s_{l+16} (l < 16) and then by halving,
    u_l + u_{l+8}, + 4, + 2, + 1; the last n − n₈ terms are added in order into
    one more sum, added last. Vectorised by construction (16-wide vectors, no
    fastmath): the same bits in every caller, compiled fresh or loaded from the
    cache, on any CPU."""
    if not (_f32_c_1d(a) and _f32_c_1d(b)):
        return None
    return types.float32(a, b), _reduce_codegen("l1")


@intrinsic
def l1_sum4_f32(typingctx, a, b0, b1, b2, b3):
    """(l1_sum_f32(a, b0), …, l1_sum_f32(a, b3)), bit for bit, with each vector of
    ``a`` loaded once for the four."""
    if not all(_f32_c_1d(t) for t in (a, b0, b1, b2, b3)):
        return None
    return types.UniTuple(types.float32, 4)(a, b0, b1, b2, b3), _reduce_codegen("l1", 4)


@intrinsic
def dot_f32(typingctx, a, b):
    """Σ_{i < len(a)} a_i·b_i in float32, in the order of :func:`l1_sum_f32`, each
    product fused into its partial sum (s ← fma(a_i, b_i, s), one rounding)."""
    if not (_f32_c_1d(a) and _f32_c_1d(b)):
        return None
    return types.float32(a, b), _reduce_codegen("dot")


@intrinsic
def fma(typingctx, a, b, c):
    """a·b + c rounded once (``llvm.fma``), for float32 or float64 operands of one
    type. Vectorises like any arithmetic; unlike fastmath's "contract", the
    fusion is where the code writes it, so the bits do not depend on how LLVM
    compiled the caller."""
    if not (isinstance(a, types.Float) and a == b == c):
        return None

    def codegen(context, builder, signature, args):
        t = args[0].type
        name = "llvm.fma.f32" if t == _F32 else "llvm.fma.f64"
        return builder.call(builder.module.declare_intrinsic(name, (), ir.FunctionType(t, [t, t, t])), args)
    return a(a, b, c), codegen


# ------------------------------------------------------------------ engine kernels
@njit(nogil=True, cache=True)
def all_finite(a):
    # x − x is 0 exactly when x is finite (NaN for NaN and ±inf): a test per
    # element and an and-reduction, which vectorises without fastmath (no float
    # sum to reorder).
    ok = True
    for i in range(a.size):
        ok &= (a[i] - a[i]) == 0.0
    return ok


@njit(nogil=True, cache=True)
def csr_matvec(indptr, indices, data, x, out):
    for i in range(out.size):
        s = 0.0
        for k in range(indptr[i], indptr[i + 1]):
            s += data[k] * x[indices[k]]
        out[i] = s


@njit(nogil=True, cache=True)
def stencil_1d(x, k, wrap, out):
    n = x.size
    r = (k.size - 1) // 2
    for i in range(n):
        s = 0.0
        for d in range(-r, r + 1):
            j = i + d
            if wrap:
                j %= n
            elif j < 0 or j >= n:
                continue
            s += k[d + r] * x[j]
        out[i] = s


@njit(nogil=True, cache=True)
def stencil_2d(x, k, wrap0, wrap1, out):
    h, w = x.shape
    r0 = (k.shape[0] - 1) // 2
    r1 = (k.shape[1] - 1) // 2
    for i in range(h):
        for j in range(w):
            s = 0.0
            for a in range(-r0, r0 + 1):
                ii = i + a
                if wrap0:
                    ii %= h
                elif ii < 0 or ii >= h:
                    continue
                for b in range(-r1, r1 + 1):
                    jj = j + b
                    if wrap1:
                        jj %= w
                    elif jj < 0 or jj >= w:
                        continue
                    s += k[a + r0, b + r1] * x[ii, jj]
            out[i, j] = s


@njit(nogil=True, cache=True)
def prototype_distance(w, x, active, out):
    """out[k] = mean_j |w[k, j] − x[j]| for the ``active`` first prototypes."""
    m = w.shape[1]
    for k in range(active):
        s = 0.0
        for j in range(m):
            s += abs(w[k, j] - x[j])
        out[k] = s / m


@njit(nogil=True, cache=True)
def max_product(w, x, active, out):
    """out[k] = max_j w[k, j]·x[j] for the ``active`` first rows."""
    m = w.shape[1]
    for k in range(active):
        best = -np.inf
        for j in range(m):
            v = w[k, j] * x[j]
            if v > best:
                best = v
        out[k] = best
