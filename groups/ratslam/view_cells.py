"""RatSLAM local view cells: a library of view templates, matched by the mean
absolute difference over column shifts (PCNN–CANN paper
``../shared/papers/004_2e60a4223700f367.txt``, eqs. 9–11).

Lineage: OpenRatSLAM (Ball et al., "OpenRatSLAM: an open source brain-based
SLAM system", Autonomous Robots 34, 2013), ``LocalViewMatch::compare`` and
``on_image``, with its St Lucia configuration as the defaults (60×10 templates
come from ``vision.template``; match threshold 0.085, shift ±5 columns, step 1).

Also ``ratslam.external_view_cells``: view cells whose matches are given by an
external place-recognition front end (the TUC loop proposals), so that the
RatSLAM back end can be run on a dataset without images.
"""
from __future__ import annotations

import math
import platform

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group
from neurosim.kernels import l1_sum4_f32

#: d(k) reported for templates not compared (not yet stored, or rejected by the
#: mean prefilter): larger than any mean absolute difference of [0, 1] images.
NOT_COMPARED = np.float32(1e9)


# ----------------------------------------------------------------- kernels
@njit(nogil=True, cache=True)
def shifted_views(view, shift, step, panoramic, V):
    """The view as flat copies for the comparison (built once per frame), in the
    templates' column-major layout (pixel (r, c) at c·ny + r, so that a column
    shift is a contiguous run).

    Non-panoramic (OpenRatSLAM): the view's central columns [shift, X − shift)
    are compared with the template's columns [o, o + X − 2·shift), o = q·step —
    one copy V[0] of those columns, met by the template's flat run starting at
    o·ny. Panoramic: V[q] is the view rotated by s = q·step − shift columns,
    V[q][((c + s) mod X)·ny + r] = view[r, c], compared with the whole template.
    Either way each comparison is one contiguous flat sum, so the inner loop
    vectorises."""
    ny, nx = view.shape
    n_q = V.shape[0]
    if panoramic:
        for q in range(n_q):
            s = q * step - shift
            for c in range(nx):
                d = ((c + s) % nx) * ny
                for r in range(ny):
                    V[q, d + r] = view[r, c]
    else:
        w = nx - 2 * shift
        for j in range(w):
            for r in range(ny):
                V[0, j * ny + r] = view[r, shift + j]


@njit(nogil=True, cache=True)
def exact_kernel(T, cand, nc, V, n_off, t_step, count, d_out):
    """Eqs. 9–10 in float32 over the candidate templates ``cand[:nc]`` (in
    template order; ``cand`` holds at least ⌈nc/4⌉·4 entries, the tail is
    overwritten with padding):

        d(k, q) = (1/count) Σ_{i < count} |V[q·u, i] − T[k, q·t_step + i]|,   d(k) = min_q d(k, q)

    with V from :func:`shifted_views` (u = 1 when it holds one copy per shift
    (panoramic, t_step = 0), else u = 0 and t_step = ny·step: the template run
    moves with the shift). Each sum is one contiguous float32 run taken by
    :func:`neurosim.kernels.l1_sum4_f32` — SIMD, in an order fixed by the code
    (no fastmath), so d(k) has the same bits in every caller and process — four
    templates per load of V (templates are taken four at a time, the last block
    padded with the last candidate, whose results are dropped); d(k) does not
    depend on which other templates are compared with it, and identical
    templates get identical sums. Every term is the one of the plain per-column
    comparison, only summed in another order (d agrees to float32 rounding; a
    shift tie may fall either way). ``d_out[k]`` = d(k) for the candidates.
    Ties go to the lowest shift, then the lowest template. Returns (b, d(b), q*),
    b = −1 when nc = 0."""
    if nc == 0:
        return -1, 1e300, 0
    per_shift = V.shape[0] > 1
    inv = 1.0 / count
    big = np.float32(3.4e38)
    nb = (nc + 3) // 4 * 4
    for g in range(nc, nb):
        cand[g] = cand[nc - 1]
    best_k = -1
    best_d = 1e300
    best_q = 0
    for g in range(0, nb, 4):
        k0 = cand[g]
        k1 = cand[g + 1]
        k2 = cand[g + 2]
        k3 = cand[g + 3]
        m0 = big
        m1 = big
        m2 = big
        m3 = big
        q0 = 0
        q1 = 0
        q2 = 0
        q3 = 0
        for q in range(n_off):
            vq = (V[q] if per_shift else V[0])[:count]
            o = q * t_step
            a0, a1, a2, a3 = l1_sum4_f32(vq, T[k0, o:], T[k1, o:], T[k2, o:], T[k3, o:])
            if a0 < m0:
                m0 = a0
                q0 = q
            if a1 < m1:
                m1 = a1
                q1 = q
            if a2 < m2:
                m2 = a2
                q2 = q
            if a3 < m3:
                m3 = a3
                q3 = q
        for j, (kk, mk, qk) in enumerate(((k0, m0, q0), (k1, m1, q1), (k2, m2, q2), (k3, m3, q3))):
            if g + j >= nc:
                break
            dk = mk * inv
            d_out[kk] = dk
            if dk < best_d:
                best_d = dk
                best_k = kk
                best_q = qk
    return best_k, best_d, best_q


@njit(nogil=True, cache=True)
def _prefilter(means, n, view_mean, prefilter, prefilter_threshold, cand, d_out):
    """The candidates of the mean prefilter, in template order: k with
    |mean_k − mean| ≤ prefilter_threshold (all k < n when ``prefilter`` is off);
    the others get d_out[k] = NOT_COMPARED. Returns their number."""
    nc = 0
    for k in range(n):
        if prefilter and abs(means[k] - view_mean) > prefilter_threshold:
            d_out[k] = NOT_COMPARED
        else:
            cand[nc] = k
            nc += 1
    return nc


@njit(nogil=True, cache=True)
def match_kernel(T, means, n, V, n_off, t_step, count, view_mean, prefilter, prefilter_threshold, cand, d_out):
    """Brute force: eqs. 9–10 (:func:`exact_kernel`) over every stored template
    k < n (rows of the 2-D template array ``T`` (capacity, ny·nx), column-major)
    that passes the mean prefilter (|mean_k − mean| ≤ prefilter_threshold when
    ``prefilter``). No early exit, no pruning: every compared d(k) is exact
    (``differences``); rejected templates report NOT_COMPARED. ``cand`` is an
    int64 work array (capacity + 4,). Returns (b, d(b), q*), b = −1 when nothing
    was compared."""
    nc = _prefilter(means, n, view_mean, prefilter, prefilter_threshold, cand, d_out)
    return exact_kernel(T, cand, nc, V, n_off, t_step, count, d_out)


# ------------------------------------------------- exact pruning (uint8 bound)
#: quantisation of the lower bound: p̂ = clip(round(p·Q), 0, Q) / Q stored as uint8
QUANT = 255.0
#: bytes per SIMD chunk of the quantised sums (one SSE2 psadbw)
_CHUNK = 16
_X86 = platform.machine().lower() in ("x86_64", "amd64", "i686", "x86")


def quant_stride(n_pixels: int) -> int:
    """Row stride (bytes) of the quantised arrays: the pixels plus a readable pad
    of at least one SIMD chunk (the masked tail chunk may read past the run)."""
    return (n_pixels + 2 * _CHUNK - 1) // _CHUNK * _CHUNK


@intrinsic
def _sad4_simd(typingctx, v, vo, t, k0, k1, k2, k3, to, n):
    """(Σ_{i<n} |v[vo+i] − t[k_j, to+i]|)_{j<4} over uint8 (v 1-D, t 2-D, both C
    contiguous and readable up to one chunk past the run): SSE2 ``psadbw`` on
    16-byte chunks, four templates per load of v, the last chunk masked."""
    sig = types.UniTuple(types.int64, 4)(v, vo, t, k0, k1, k2, k3, to, n)

    def codegen(context, builder, signature, args):
        va, vo_, ta, r0, r1, r2, r3, to_, n_ = args
        i8, i32, i64 = ir.IntType(8), ir.IntType(32), ir.IntType(64)
        vt = ir.VectorType(i8, _CHUNK)
        acc_t = ir.VectorType(i64, _CHUNK // 8)
        varr = cgutils.create_struct_proxy(signature.args[0])(context, builder, value=va)
        tarr = cgutils.create_struct_proxy(signature.args[2])(context, builder, value=ta)
        stride = cgutils.unpack_tuple(builder, tarr.strides, 2)[0]
        pv = builder.gep(varr.data, [vo_])
        pt = [builder.gep(tarr.data, [builder.add(builder.mul(r, stride), to_)]) for r in (r0, r1, r2, r3)]
        psad = builder.module.declare_intrinsic("llvm.x86.sse2.psad.bw", (), ir.FunctionType(acc_t, [vt, vt]))
        zero = ir.Constant(acc_t, [0] * (_CHUNK // 8))
        accs = [cgutils.alloca_once_value(builder, zero) for _ in range(4)]
        nch = builder.udiv(n_, ir.Constant(i64, _CHUNK))

        def load(p, off):
            return builder.load(builder.bitcast(builder.gep(p, [off]), vt.as_pointer()), align=1)

        with cgutils.for_range(builder, nch) as loop:
            off = builder.mul(loop.index, ir.Constant(i64, _CHUNK))
            x = load(pv, off)
            for a, p in zip(accs, pt):
                builder.store(builder.add(builder.load(a), builder.call(psad, [x, load(p, off)])), a)
        # the tail: a chunk with the bytes past n masked to zero on both sides
        off = builder.mul(nch, ir.Constant(i64, _CHUNK))
        rem = builder.trunc(builder.sub(n_, off), i8)
        lanes = ir.Constant(vt, list(range(_CHUNK)))
        splat = builder.insert_element(ir.Constant(vt, ir.Undefined), rem, ir.Constant(i32, 0))
        splat = builder.shuffle_vector(splat, ir.Constant(vt, ir.Undefined), ir.Constant(ir.VectorType(i32, _CHUNK),
                                                                                        [0] * _CHUNK))
        mask = builder.sext(builder.icmp_unsigned("<", lanes, splat), vt)
        x = builder.and_(load(pv, off), mask)
        sums = []
        for a, p in zip(accs, pt):
            s = builder.add(builder.load(a), builder.call(psad, [x, builder.and_(load(p, off), mask)]))
            tot = builder.extract_element(s, ir.Constant(i32, 0))
            for j in range(1, _CHUNK // 8):
                tot = builder.add(tot, builder.extract_element(s, ir.Constant(i32, j)))
            sums.append(tot)
        return context.make_tuple(builder, signature.return_type, sums)
    return sig, codegen


@njit(nogil=True, cache=True)
def _sad4_plain(v, vo, t, k0, k1, k2, k3, to, n):
    """:func:`_sad4_simd` in plain numba (machines without SSE2)."""
    a0 = 0
    a1 = 0
    a2 = 0
    a3 = 0
    for i in range(n):
        x = np.int64(v[vo + i])
        a0 += abs(x - np.int64(t[k0, to + i]))
        a1 += abs(x - np.int64(t[k1, to + i]))
        a2 += abs(x - np.int64(t[k2, to + i]))
        a3 += abs(x - np.int64(t[k3, to + i]))
    return a0, a1, a2, a3


_sad4 = _sad4_simd if _X86 else _sad4_plain


@njit(nogil=True, cache=True)
def quantise_rows(X, Xq, err):
    """Xq[k, i] = clip(round(Q·X[k, i]), 0, Q) (uint8) and err[k] = Σ_i |X[k, i] − Xq[k, i]/Q|
    (float64, rounded up by a relative 1e-12), for the rows of X (m, P); Xq (m, ≥P)."""
    m, P = X.shape
    for k in range(m):
        e = 0.0
        for i in range(P):
            x = np.float64(X[k, i])
            u = min(max(math.floor(x * QUANT + 0.5), 0.0), QUANT)
            Xq[k, i] = np.uint8(u)
            e += abs(x - u / QUANT)
        err[k] = e * (1.0 + 1e-12)


@njit(nogil=True, cache=True)
def bound_kernel(Tq, t_err, cand, nc, Vq, v_stride, v_err, n_off, t_step, count, sq):
    """The quantised lower bound of every candidate's summed difference: with
    p̂ = clip(round(Q·p), 0, Q)/Q, |v − t| ≥ |v̂ − t̂| − |v − v̂| − |t − t̂| per pixel, so

        D(k) = min_q Σ_i |v_i − t_{k,q,i}| ≥ min_q S(k, q)/Q − E_v − E_t(k) = LB(k),
        D(k) ≤ min_q S(k, q)/Q + E_v + E_t(k) = UB(k),

    S(k, q) the integer sum of |v̂ − t̂| (uint8 SIMD), E_v the view's rounding
    error over the compared pixels, E_t(k) the template's over all its pixels
    (≥ over any window). ``sq[g]`` = min_q S(cand[g], q). Returns min_k UB(k)."""
    nb = (nc + 3) // 4 * 4
    for g in range(nc, nb):
        cand[g] = cand[nc - 1]
    per_shift = v_stride > 0
    ub = 1e300
    for g in range(0, nb, 4):
        k0 = cand[g]
        k1 = cand[g + 1]
        k2 = cand[g + 2]
        k3 = cand[g + 3]
        m0 = 1 << 62
        m1 = 1 << 62
        m2 = 1 << 62
        m3 = 1 << 62
        for q in range(n_off):
            a0, a1, a2, a3 = _sad4(Vq, q * v_stride if per_shift else 0, Tq, k0, k1, k2, k3, q * t_step, count)
            m0 = min(m0, a0)
            m1 = min(m1, a1)
            m2 = min(m2, a2)
            m3 = min(m3, a3)
        sq[g] = m0
        sq[g + 1] = m1
        sq[g + 2] = m2
        sq[g + 3] = m3
        for j, (kk, mk) in enumerate(((k0, m0), (k1, m1), (k2, m2), (k3, m3))):
            if g + j < nc:
                ub = min(ub, mk / QUANT + v_err + t_err[kk])
    return ub


@njit(nogil=True, cache=True)
def match_pruned(T, Tq, t_err, means, n, V, Vq, v_stride, v_err, n_off, t_step, count, view_mean, prefilter,
                 prefilter_threshold, cand, sq, d_out):
    """Exact pruning: the best match of :func:`match_kernel`, bit for bit, from
    fewer float comparisons. The mean prefilter first, then the quantised bound
    (:func:`bound_kernel`) of every candidate; a candidate whose LB(k) exceeds

        τ = min_k UB(k) · (1 + count·2⁻²⁰) + 10⁻⁶·count

    is pruned (its float d(k) is certainly larger than the float d of the one
    that reaches min UB: the float32 sums are within count·2⁻²³ relative of the
    exact ones, τ leaves eight times that), the rest go through
    :func:`exact_kernel` in template order — the same code, so the same d(k),
    the same ties and the same (b, d(b), q*). Pruned templates report
    NOT_COMPARED in ``d_out``. ``sq`` is an int64 work array (capacity + 4,).
    Returns (b, d(b), q*, templates compared in float)."""
    nc = _prefilter(means, n, view_mean, prefilter, prefilter_threshold, cand, d_out)
    if nc == 0:
        return -1, 1e300, 0, 0
    ub = bound_kernel(Tq, t_err, cand, nc, Vq, v_stride, v_err, n_off, t_step, count, sq)
    nk = prune_select(cand, nc, sq, t_err, v_err, ub, count, d_out)
    b, db, q = exact_kernel(T, cand, nk, V, n_off, t_step, count, d_out)
    return b, db, q, nk


@njit(nogil=True, cache=True)
def prune_select(cand, nc, sq, t_err, v_err, ub, count, d_out):
    """Keep (in place, in template order) the candidates whose LB(k) ≤ τ (see
    :func:`match_pruned`); the others get d_out[k] = NOT_COMPARED. Returns how many are kept."""
    tau = ub * (1.0 + count * 2.0 ** -20) + 1e-6 * count
    nk = 0
    for g in range(nc):
        k = cand[g]
        if sq[g] / QUANT - v_err - t_err[k] <= tau:
            cand[nk] = k                  # nk ≤ g: in place, still in template order
            nk += 1
        else:
            d_out[k] = NOT_COMPARED
    return nk


def match_reference(T, view, shift, step=1, panoramic=False, means=None, prefilter_threshold=None):
    """Plain-numpy eqs. 9–10 (vectorised over templates and shifts), for the tests:
    returns (d (n,), b, d(b), s*)."""
    T = np.asarray(T, np.float64)
    v = np.asarray(view, np.float64)
    ny, nx = v.shape
    offsets = np.arange(0, 2 * shift + 1, step)
    if panoramic:
        # T[k, r, (c + s) mod X] for each shift s
        cols = (np.arange(nx)[None, :] + (offsets - shift)[:, None]) % nx        # (S, X)
        shifted = T[:, :, cols]                                                   # (n, ny, S, X)
        d = np.abs(shifted - v[None, :, None, :]).mean(axis=(1, 3))              # (n, S)
    else:
        w = nx - 2 * shift
        win = np.lib.stride_tricks.sliding_window_view(T, w, axis=2)[:, :, offsets, :]   # (n, ny, S, w)
        d = np.abs(win - v[None, :, None, shift:shift + w]).mean(axis=(1, 3))
    dk = d.min(axis=1)
    sk = offsets[np.argmin(d, axis=1)] - shift
    if means is not None and prefilter_threshold is not None:
        rej = np.abs(np.asarray(means) - v.mean()) > prefilter_threshold
        dk = np.where(rej, float(NOT_COMPARED), dk)
    if len(dk) == 0 or np.all(dk >= NOT_COMPARED):
        return dk, -1, math.inf, 0
    b = int(np.argmin(dk))
    return dk, b, float(dk[b]), int(sk[b])


# ------------------------------------------------------------------ groups
VIEW_OUTPUTS = {
    "out": Output("local view cell activity L_i: 1 for the active template, 0 elsewhere (capacity,)", np.float32),
    "id": Output("index of the active template (the match b, or the template just created)", np.int64),
    "new": Output("true when the view was novel (m = 0, eq. 11) and a template was created", np.bool_),
    "best": Output("best-matching stored template b, even when the view is novel (−1: none)", np.int64),
    "difference": Output("d(b) of the best match (eq. 9), 1e9 when nothing was compared", np.float32),
    "shift": Output("column shift s* of the best match (view content moved by s* columns in the template)",
                    np.int32),
    "rel_rad": Output("heading offset of the match (panoramic: 2π s*/X, rad; 0 otherwise, as OpenRatSLAM)",
                      np.float32),
    "count": Output("templates stored", np.int64),
}


def _view_ports(capacity: int) -> dict[str, Port]:
    return {k: Port((capacity,) if k == "out" else (1,), o.dtype) for k, o in VIEW_OUTPUTS.items()}


@register_group("ratslam.view_cells")
class ViewCells(Group):
    """RatSLAM local view cells (OpenRatSLAM ``LocalViewMatch``, St Lucia settings).

        d(k) = (1/w) Σ_n |p_n − p_n^k|, minimised over the column shifts s ∈ [−shift, shift]  (eq. 9)
        b = argmin_k d(k)                                                               (eq. 10)
        m = 1 if d(b) ≤ σ_th else 0                                                     (eq. 11)
        m = 1: the active template is b;  m = 0: the view is stored as template n (one-shot)
        L_i = [i = active]

    ``../shared/papers/004_2e60a4223700f367.txt``, template comparison section;
    p is the current view (the ``vision.template`` output, or the PCNN time
    matrix reduced by it) and w the number of pixels compared. Comparison as in
    OpenRatSLAM's ``compare``: non-panoramic views compare their central columns
    [shift, X − shift) with the template's columns shifted by −shift … shift;
    panoramic views (360° images, e.g. the synthetic world) compare every column
    with the template rotated circularly. The mean prefilter (OpenRatSLAM's fast
    rejection) skips template k when |mean(p^k) − mean(p)| > σ_th + ε, ε = 0.005.
    All templates and shifts are compared in one numba kernel: the view is copied
    once per frame into flat copies in the templates' column-major layout (one
    per shift when panoramic, else the compared window, which a shift meets as
    a contiguous run of the template), and each template (a row of one
    preallocated 2-D array) is compared with them over contiguous float32
    (SIMD) sums.

    Exact pruning (``prune``, on by default): every template is also kept as
    uint8, p̂ = clip(round(255 p), 0, 255), with its rounding error
    E_t = Σ|p − p̂/255|. Per frame the view is quantised too, the integer sums
    S(k, q) = Σ|v̂ − t̂| of every template and shift are taken with SSE2
    ``psadbw`` (16 pixels per instruction, four templates per load of the view),
    and since |v − t| ≥ |v̂ − t̂|/255 − |v − v̂| − |t − t̂|,

        w·d(k) ≥ LB(k) = min_q S(k, q)/255 − E_v − E_t(k),   w·d(k) ≤ UB(k) = LB(k) + 2(E_v + E_t(k)).

    Templates with LB(k) > min UB (plus a margin above the float32 rounding of
    the sums) cannot be the best and are skipped; the others (a handful: those
    within about two quantisation steps per pixel of the best) are compared in
    float32 by the same code as the brute force, so b, d(b), s* and the
    template creation are those of the brute force bit for bit
    (``tests/ratslam/test_view_pruning.py``). The d(k) of pruned templates read
    NOT_COMPARED in ``differences``; ``compared`` counts the float comparisons
    of the last step. On other machines than x86 the integer sums are a plain
    loop (same results). Code that writes ``templates`` directly calls
    :meth:`templates_changed` (``set_state`` does).

    Size: the capacity (templates that can be stored, default 10,000). When it is
    full the view cells keep matching and report the best template as active.
    Params: ``threshold`` σ_th (mean absolute intensity difference, 0.085 in the
    St Lucia configuration; the PCNN–CANN paper uses 0.07), ``shift`` (columns, 5),
    ``step`` (columns, 1), ``prune`` (exact pruning, true; false: brute force),
    ``threads`` (threads sharing the uint8 bound pass, 1; any number gives the same results).
    """

    params = {
        "threshold": Param(0.085, float, low=0, doc="match threshold σ_th on d(b) (vt_match_threshold)",
                           unit="intensity"),
        "shift": Param(5, int, low=0, doc="columns searched each way (vt_shift_match)", unit="columns"),
        "step": Param(1, int, low=1, doc="column step of the search (vt_step_match)", unit="columns"),
        "panoramic": Param(False, bool, doc="360° views: shifts wrap around (vt_panoramic)"),
        "mean_prefilter": Param(True, bool, doc="skip templates whose mean differs by more than σ_th + ε"),
        "prune": Param(True, bool, doc="exact pruning by the uint8 lower bound (same match as brute force; "
                                       "d(k) of pruned templates reads NOT_COMPARED)"),
        "prefilter_epsilon": Param(0.005, float, low=0, doc="ε of the mean prefilter (OpenRatSLAM's epsilon)",
                                   unit="intensity"),
        "threads": Param(1, int, low=1, high=64, doc="threads sharing the uint8 bound pass of the pruning "
                                                       "(its kernels release the GIL; same results for any number)"),
        "learn": Param(True, bool, runtime=True, doc="store novel views (false: only match)"),
    }
    roles = {"view": Input(required=True, dtype="float", ndim=(1, 2),
                           doc="current view template p (ny, nx) or a 1-D profile, values in [0, 1]")}
    state = ("templates", "means", "n_templates")
    default_size = 10000
    recruits = False
    main_output = "out"
    outputs = VIEW_OUTPUTS

    def setup(self, inputs):
        shape = inputs["view"][0].shape
        self._view_shape = (1, shape[0]) if len(shape) == 1 else tuple(shape)
        ny, nx = self._view_shape
        if not self.p.panoramic and nx - 2 * self.p.shift < 1:
            raise BuildError(f"group '{self.name}' (ratslam.view_cells): shift = {self.p.shift} leaves no "
                             f"column to compare in a view {nx} columns wide (need 2·shift < {nx})")
        if self.p.panoramic and 2 * self.p.shift + 1 > nx:
            raise BuildError(f"group '{self.name}' (ratslam.view_cells): shift = {self.p.shift} exceeds half "
                             f"the width of the panoramic view ({nx} columns)")
        cap = self.n
        # one preallocated 2-D array: template k is the flat row templates[k] (ny·nx), column-major
        # (pixel (r, c) at c·ny + r) so that a column shift is a contiguous run
        self.templates = np.zeros((cap, ny * nx), np.float32)
        self.means = np.zeros(cap, np.float32)
        self.n_templates = np.zeros((), np.int64)
        self._d = np.full(cap, NOT_COMPARED, np.float32)
        n_off = (2 * self.p.shift) // self.p.step + 1
        self._n_off = n_off
        # the view in the templates' layout: one copy per shift (panoramic) or one window
        self._shifted = np.zeros((n_off, ny * nx) if self.p.panoramic else (1, ny * (nx - 2 * self.p.shift)),
                                 np.float32)
        self._t_step = 0 if self.p.panoramic else ny * self.p.step
        self._count = ny * nx if self.p.panoramic else ny * (nx - 2 * self.p.shift)
        self._cand = np.zeros(cap + 4, np.int64)
        # exact pruning: the templates and the view quantised to uint8 (derived from the
        # state, rebuilt on set_state), their rounding errors, the bound's work array
        qs = quant_stride(ny * nx)
        self._tq = np.zeros((cap, qs), np.uint8)
        self._terr = np.zeros(cap, np.float64)
        self._nq = 0                              # templates quantised so far
        self._vq = np.zeros((self._shifted.shape[0], qs), np.uint8)
        self._verr = np.zeros(self._shifted.shape[0], np.float64)
        self._sq = np.zeros(cap + 4, np.int64)
        self.compared = 0          # templates compared in float at the last step (brute force: all n)
        return _view_ports(cap)

    def templates_changed(self) -> None:
        """Call after writing ``templates`` directly (not through ``step``): the
        quantised copies the pruning reads are rebuilt before the next match."""
        self._nq = 0

    def set_state(self, state):
        super().set_state(state)
        self.templates_changed()

    def _sync_quantised(self, n: int) -> None:
        if self._nq > n:
            self._nq = 0
        if self._nq < n:
            quantise_rows(self.templates[self._nq:n], self._tq[self._nq:n], self._terr[self._nq:n])
            self._nq = n

    @property
    def differences(self) -> np.ndarray:
        """d(k) of the last step for every stored template (NOT_COMPARED where skipped)."""
        return self._d[: int(self.n_templates)]

    def template_images(self) -> np.ndarray:
        """The stored templates as images (n, ny, nx) (a view of the column-major 2-D array)."""
        ny, nx = self._view_shape
        return self.templates[: int(self.n_templates)].reshape(-1, nx, ny).transpose(0, 2, 1)

    def step(self):
        p = self.p
        view = self.x("view")
        if view.dtype != np.float32 or not view.flags.c_contiguous:
            view = np.ascontiguousarray(view, dtype=np.float32)
        view = view.reshape(self._view_shape)
        vmean = float(view.mean())
        shifted_views(view, p.shift, p.step, p.panoramic, self._shifted)
        n = int(self.n_templates)
        if p.prune and p.threads > 1:
            self._sync_quantised(n)
            quantise_rows(self._shifted, self._vq, self._verr)
            b, db, q = self._match_threaded(n, vmean)
        elif p.prune:
            self._sync_quantised(n)
            quantise_rows(self._shifted, self._vq, self._verr)
            b, db, q, self.compared = match_pruned(
                self.templates, self._tq, self._terr, self.means, n, self._shifted, self._vq.reshape(-1),
                self._vq.shape[1] if p.panoramic else 0, float(self._verr.max()), self._n_off, self._t_step,
                self._count, vmean, p.mean_prefilter, p.threshold + p.prefilter_epsilon, self._cand, self._sq,
                self._d)
        else:
            b, db, q = match_kernel(self.templates, self.means, n, self._shifted, self._n_off,
                                    self._t_step, self._count, vmean, p.mean_prefilter,
                                    p.threshold + p.prefilter_epsilon, self._cand, self._d)
            self.compared = n
        self._decide(view, vmean, b, db, q * p.step - p.shift if b >= 0 else 0)

    def _match_threaded(self, n: int, vmean: float):
        """:func:`match_pruned` with the bound pass split over ``threads`` threads
        (contiguous runs of candidates, whole blocks of four; the main thread takes
        the last run). min UB is the min of the runs' — the same selection."""
        p = self.p
        cand, sq = self._cand, self._sq
        nc = _prefilter(self.means, n, vmean, p.mean_prefilter, p.threshold + p.prefilter_epsilon, cand, self._d)
        if nc == 0:
            self.compared = 0
            return -1, 1e300, 0
        vq = self._vq.reshape(-1)
        v_stride = self._vq.shape[1] if p.panoramic else 0
        v_err = float(self._verr.max())
        per = (nc + 4 * p.threads - 1) // (4 * p.threads) * 4
        bounds = [(lo, min(lo + per, nc)) for lo in range(0, nc, per)]

        def run(lo, hi):
            return bound_kernel(self._tq, self._terr, cand[lo:], hi - lo, vq, v_stride, v_err, self._n_off,
                                self._t_step, self._count, sq[lo:])
        if getattr(self, "_pool", None) is None:
            from concurrent.futures import ThreadPoolExecutor
            self._pool = ThreadPoolExecutor(p.threads - 1, thread_name_prefix=f"{self.name}-bound")
        futs = [self._pool.submit(run, lo, hi) for lo, hi in bounds[:-1]]
        ub = run(*bounds[-1])
        for f in futs:
            ub = min(ub, f.result())
        nk = prune_select(cand, nc, sq, self._terr, v_err, ub, self._count, self._d)
        self.compared = nk
        b, db, q = exact_kernel(self.templates, cand, nk, self._shifted, self._n_off, self._t_step, self._count,
                                self._d)
        return b, db, q

    def _decide(self, view, vmean, b, db, s):
        """Eq. 11 and the one-shot storage of a novel view; fills the outputs."""
        p = self.p
        n = int(self.n_templates)
        out = self.out
        novel = b < 0 or db > p.threshold
        if novel and p.learn and n < self.n:
            self.templates[n] = view.T.reshape(-1)     # column-major
            self.means[n] = vmean
            self.n_templates[...] = n + 1
            if self._nq == n:
                quantise_rows(self.templates[n:n + 1], self._tq[n:n + 1], self._terr[n:n + 1])
                self._nq = n + 1
            active, s_act, is_new = n, 0, True
        elif b >= 0:
            active, s_act, is_new = b, s, False
        else:              # nothing stored and nothing may be stored
            active, s_act, is_new = -1, 0, False
        out["out"][:] = 0.0
        if active >= 0:
            out["out"][active] = 1.0
        out["id"][0] = active
        out["new"][0] = is_new
        out["best"][0] = b
        out["difference"][0] = db if b >= 0 else NOT_COMPARED
        out["shift"][0] = s_act
        out["rel_rad"][0] = 2 * math.pi * s_act / self._view_shape[1] if p.panoramic else 0.0
        out["count"][0] = int(self.n_templates)

    def step_reference(self):
        """The same step with :func:`match_reference` (numpy) in place of the kernel."""
        p = self.p
        view = np.asarray(self.x("view"), np.float32).reshape(self._view_shape)
        n = int(self.n_templates)
        _, b, db, s = match_reference(self.template_images(), view, p.shift, p.step, p.panoramic,
                                      self.means[:n] if p.mean_prefilter else None,
                                      p.threshold + p.prefilter_epsilon if p.mean_prefilter else None)
        self._decide(view, float(view.mean()), b, db, s)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"view": [rng.random((10, 60), dtype=np.float32)]}

    @classmethod
    def example_size(cls):
        return 50


@register_group("ratslam.external_view_cells")
class ExternalViewCells(Group):
    """View cells driven by an external place-recognition front end (no images).

        a(t) = template active at step j  if the best proposal (t → j) has similarity ≥ σ and j ≤ t − gap
        a(t) = a new template             otherwise
        L_i = [i = a(t)]

    For datasets that come with loop-closure proposals instead of images (the
    TUC corridor: ``io.tuc_log.loops`` rows [t2 s, similarity, step of t2],
    best first): every step is a new view unless a proposal points back to an
    earlier step, in which case that step's template is recognised — the
    RatSLAM back end (pose cells, experience map) of
    ``../shared/papers/004_2e60a4223700f367.txt`` then decides whether the
    recognition closes a loop (OpenRatSLAM lineage). ``threshold`` > 1 turns
    every proposal down (odometry only). Outputs as ``ratslam.view_cells``.
    Size: the capacity (templates = steps without a match).
    """

    params = {
        "threshold": Param(0.0, float, low=0, doc="minimum similarity σ of a proposal to be taken as a match"),
        "gap": Param(10, int, low=0, doc="a proposal must point at least this many steps back", unit="steps"),
    }
    roles = {"loops": Input(required=True, ndim=2, dtype="float",
                            doc="proposals (K, ≥3): [time, similarity, step index], best first, step −1 = none"),
             "n_loops": Input(required=False, doc="number of valid proposal rows (default: rows with step ≥ 0)")}
    state = ("step_template", "n_templates", "t")
    default_size = 10000
    main_output = "out"
    outputs = VIEW_OUTPUTS

    def setup(self, inputs):
        cap = self.n
        self.step_template = np.full(max(cap * 4, 1024), -1, np.int64)     # template active at each step
        self.n_templates = np.zeros((), np.int64)
        self.t = np.zeros((), np.int64)
        return _view_ports(cap)

    def step(self):
        loops = self.x("loops")
        k = int(loops.shape[0])
        if self.has_input("n_loops"):
            k = min(k, int(np.asarray(self.x("n_loops")).reshape(-1)[0]))
        t = int(self.t)
        if t >= self.step_template.size:        # grow the step → template table (not a state shape change
            grown = np.full(self.step_template.size * 2, -1, np.int64)   # visible to checkpoints of
            grown[: self.step_template.size] = self.step_template        # earlier runs: it only grows)
            self.step_template = grown
        rows = loops[:k]
        ok = (rows[:, 2] >= 0) & (rows[:, 2] <= t - self.p.gap) & (rows[:, 1] >= self.p.threshold)
        out = self.out
        best, sim = -1, 0.0
        if ok.any():
            r = int(np.flatnonzero(ok)[np.argmax(rows[ok, 1])])
            best = int(self.step_template[int(rows[r, 2])])
            sim = float(rows[r, 1])
        n = int(self.n_templates)
        if best >= 0:
            active, is_new = best, False
        elif n < self.n:
            active, is_new = n, True
            self.n_templates[...] = n + 1
        else:
            active, is_new = n - 1, False
        self.step_template[t] = active
        self.t[...] = t + 1
        out["out"][:] = 0.0
        out["out"][active] = 1.0
        out["id"][0] = active
        out["new"][0] = is_new
        out["best"][0] = best
        out["difference"][0] = 1.0 - sim if best >= 0 else NOT_COMPARED
        out["shift"][0] = 0
        out["rel_rad"][0] = 0.0
        out["count"][0] = int(self.n_templates)

    def set_state(self, state):
        # the step table only grows: adopt the checkpoint's length
        self.step_template = np.array(state["step_template"], np.int64)
        self.n_templates[...] = state["n_templates"]
        self.t[...] = state["t"]

    @classmethod
    def example_inputs(cls, params, rng):
        loops = np.array([[3.0, 0.9, 0.0], [-1.0, 0.0, -1.0]], np.float32)
        return {"loops": [loops]}

    @classmethod
    def example_size(cls):
        return 50


__all__ = ["ViewCells", "ExternalViewCells", "match_kernel", "match_pruned", "exact_kernel", "bound_kernel",
           "prune_select", "quantise_rows", "quant_stride", "match_reference", "shifted_views", "NOT_COMPARED"]
