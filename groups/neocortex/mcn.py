"""The minicolumn network (MCN) of ``../shared/papers/003_f315cfbc06222fac.txt``
sections III and V, as array kernels.

Spatial pooler (one-shot feed-forward connections):
    o_j = |F_j ∩ I| / |F_j|,  column j active iff o_j ≥ θ; at most k_max active (highest o_j)
    if fewer than k_min are active: k_min − #active new columns, each with F_j a random
    subset of (at most) n_conn of the currently active input bits (then active)
Temporal memory (cells c_{i,j}, i < n_cells):
    predicted p_{i,j}: PLC — ∃ active cell a of t−1 with (a, c_{i,j}) ∈ P_L ("a cell becomes
                       predicted if at least one of its predictive connections becomes active");
                       PSIC (eq. 1) — ∃ m: I_GCN,m ∧ (I_GCN,m, c_{i,j}) ∈ P
    active column with predicted cells: those cells are active and winners;
    without: bursting — all cells active, one winner, the cell with the fewest
    forward predictions (out-going PLCs; with PSICs: the fewest PSICs), lowest index on ties
    PLC learning: P_L ∪= {(w, w′) : w winner at t−1, w′ winner at t}
    PSIC learning (eq. 2): P ∪= {(I_GCN,m, w) : I_GCN,m ∧ w winner of a bursting column}
    energy (eq. 3): E_m = s · Σ_{i,j} a_{i,j} ∧ (I_GCN,m, c_{i,j}) ∈ P, counting only
    connections older than t_cooldown steps
Place descriptor: the winner cells; overlap score(D¹, D²) = 2⟨D¹, D²⟩ / (ΣD¹ + ΣD²).

Storage (arrays, never Python lists; everything grows by doubling, so memory is
linear in the columns and connections learned):
- feed-forward connections (``layout='grouped'``, the default): the columns
  created in one step form a group g; F_j ⊆ U_g, the union of the group's
  connections (≤ the active bits of that step), stored once as an input-space
  bitset ``g_bits[g]``; each column stores its mask over U_g in U-relative
  coordinates (bit p = the p-th bit of U_g), in rows of 8 uint64 = 512 bits
  (``ff_rel``, line-major within the group): 256 B per column for 2,048-bit
  unions instead of 1 KiB. The overlap is exact with pruning: with
  q = |U_g ∩ I| (128 AND+popcount words per group) and t_j the least count
  with c/|F_j| ≥ θ (``ff_thr``), |F_j ∩ I| ≤ q − |(U_g ∩ I) − F_j|_seen (set difference), so a
  column is dropped as soon as the bits of U_g ∩ I already read outside F_j
  exceed q − t_j. U_g ∩ I is compressed to U-relative coordinates line by line
  (software PEXT, a byte table, rather than the PEXT instruction, which AMD
  CPUs before Zen 3 microcode) only as far as some column of the group still
  needs (the table indices of four bytes are built at once in one word);
  line 0 is read for all the group's columns from their contiguous rows,
  later lines for the survivors; survivors are counted to the end. On dense
  random codes most columns are ruled out within their first lines instead of
  after all 128 words of a bitset row, which makes the scan cheaper than the
  bitsets' popcounts even though it stays linear in the columns (identical
  candidates). With ``threads`` > 1 the groups are split into chunks scanned
  in parallel and joined in order (same candidates). The kernels index with
  uint64 (flat views of the 2-D arrays): numba tests every signed index for
  wrap-around. The software PEXT is bound by its ALU work (~70 operations a
  word). ``layout='bitset'`` keeps the
  previous storage (``ff_bits``, one packed input-space row per column; popcount
  of AND-ed words) for comparison. No inverted index (for each input bit, the
  columns connected to it): with 25 %-dense codes every active bit reaches
  ~n_conn/|I| ≈ 10 % of all columns (Σ fan-out ≈ 200 scattered increments per
  column per frame), and a fixed-width uint16 index array would be 1,600 B per
  column, more than the bitset. No exact layout is
  flat in the column count on dense random codes: every column must be read
  far enough to rule it out, so the step stays linear in the columns (the
  speeds of the layouts, and of the variants measured and not kept, are in
  README.md, Benchmarks: ``python tools/bench.py mcn``);
- PLCs: an edge pool ``plc_dst``/``plc_next`` chained from ``plc_head[cell]``
  (adjacency lists in arrays), plus ``out_deg[cell]``;
- PSICs: an edge pool (``ps_src`` bit, ``ps_dst`` cell, ``ps_t`` creation step)
  chained both from the GCN bit (prediction) and from the cell (energy).
"""
from __future__ import annotations

import numpy as np
from llvmlite import ir
from numba import njit, prange, types
from numba.extending import intrinsic

_M1 = np.uint64(0x5555555555555555)
_M2 = np.uint64(0x3333333333333333)
_M4 = np.uint64(0x0F0F0F0F0F0F0F0F)
_H01 = np.uint64(0x0101010101010101)


@njit(nogil=True, cache=True, inline="always")
def _popcount(x):
    x = x - ((x >> np.uint64(1)) & _M1)
    x = (x & _M2) + ((x >> np.uint64(2)) & _M2)
    x = (x + (x >> np.uint64(4))) & _M4
    return (x * _H01) >> np.uint64(56)


@njit(nogil=True, cache=True)
def pack_bits(x, words):
    """Pack a bool vector into uint64 words (bit b of word w = x[64w + b])."""
    for w in range(words.shape[0]):
        words[w] = np.uint64(0)
    for b in range(x.shape[0]):
        if x[b]:
            words[b >> 6] |= np.uint64(1) << np.uint64(b & 63)


@njit(nogil=True, cache=True)
def overlap_kernel(ff_bits, ff_count, n_cols, words, theta, cand, score):
    """Candidates o_j ≥ θ: their indices in cand, o_j in score; returns the count."""
    n = 0
    nw = words.shape[0]
    for j in range(n_cols):
        c = np.uint64(0)
        for w in range(nw):
            c += _popcount(ff_bits[j, w] & words[w])
        o = np.float64(c) / ff_count[j]
        if o >= theta:
            cand[n] = j
            score[n] = o
            n += 1
    return n


@intrinsic
def _ctpop(typingctx, x):
    """Population count of a uint64 (LLVM's ctpop: the POPCNT instruction where there is one)."""
    def codegen(context, builder, signature, args):
        return builder.call(builder.module.declare_intrinsic("llvm.ctpop", [ir.IntType(64)]), args)
    return types.uint64(types.uint64), codegen


def _pext_table():
    """PEXT_LUT[u·256 + v]: the bits of byte v at the set positions of byte u, packed low."""
    lut = np.zeros(65536, np.uint8)
    v = np.arange(256)
    for u in range(256):
        r = np.zeros(256, np.int64)
        for i, b in enumerate(b for b in range(8) if u >> b & 1):
            r |= ((v >> b) & 1) << i
        lut[u * 256:(u + 1) * 256] = r
    return lut


PEXT_LUT = _pext_table()


_M8 = np.uint64(0x00FF00FF00FF00FF)
_M16 = np.uint64(0xFFFF)


@njit(nogil=True, cache=True, inline="always")
def _pext64(v, u, lut):
    """The bits of v at the set positions of u, packed low (software PEXT by
    bytes: the PEXT instruction is microcoded on AMD CPUs before Zen 3). Byte i of u
    and of v form the 16-bit index u_i·256 + v_i of the table; the indices of
    the even and of the odd bytes are built four at a time in two words."""
    x = u - ((u >> np.uint64(1)) & _M1)
    x = (x & _M2) + ((x >> np.uint64(2)) & _M2)
    x = (x + (x >> np.uint64(4))) & _M4
    offs = (x * _H01) << np.uint64(8)          # byte i: set bits of u in bytes < i
    ev = ((u & _M8) << np.uint64(8)) | (v & _M8)
    od = (u & ~_M8) | ((v >> np.uint64(8)) & _M8)
    r = np.uint64(0)
    for k in range(4):
        s = np.uint64(16 * k)
        r |= np.uint64(lut[(ev >> s) & _M16]) << ((offs >> s) & np.uint64(255))
        r |= np.uint64(lut[(od >> s) & _M16]) << ((offs >> (s + np.uint64(8))) & np.uint64(255))
    return r


_U1 = np.uint64(1)
_U6 = np.uint64(6)
_U8 = np.uint64(8)
_U63 = np.uint64(63)


@njit(nogil=True, cache=True, inline="always")
def _compress_to(gb, gbase, nw, words, lut, wc, pos, stop, qb):
    """Append U_g ∩ I in U-relative bits (PEXT of words[wc…] by the union's
    words gb[gbase + wc…]) to the bit buffer qb from bit pos, until pos ≥ stop
    or the words end; returns (wc, pos). qb must be zero beyond pos. All
    indices are uint64 (numba adds a wrap-around test to every signed index)."""
    while pos < stop and wc < nw:
        uw = gb[gbase + wc]
        r = _pext64(words[wc], uw, lut)
        sh = pos & _U63
        k = pos >> _U6
        qb[k] |= r << sh
        qb[k + _U1] |= (r >> _U1) >> (_U63 - sh)    # the high part (r >> 64 is undefined)
        pos += _ctpop(uw)
        wc += _U1
    return wc, pos


@njit(nogil=True, cache=True)
def min_count(count, theta):
    """The least overlap count c with float64(c) / count ≥ θ (count + 1 if none):
    the exact integer form of the test o_j ≥ θ."""
    c = int(np.ceil(theta * count))
    while c > 0 and np.float64(c - 1) / count >= theta:
        c -= 1
    while c <= count and np.float64(c) / count < theta:
        c += 1
    return c


@njit(nogil=True, cache=True, inline="always")
def _draw(pool, k, n_act, u_rk):
    """Step k of the partial Fisher–Yates draw of the active bits in ``pool``
    with the uniform ``u_rk``: swaps a random remaining bit into place k, returns it."""
    s = k + int(u_rk * (n_act - k))
    if s >= n_act:
        s = n_act - 1
    t = pool[k]
    pool[k] = pool[s]
    pool[s] = t
    return pool[k]


@njit(nogil=True, cache=True)
def new_columns_grouped(g_bits, g_start, g_off, g_lines, n_groups, ff_rel, n_lines, ff_count, ff_thr, n_cols,
                        active_bits, n_conn, u, theta, rank):
    """Columns n_cols … n_cols+len(u)−1 as one group: the same draws as
    :func:`new_columns`, stored as masks over the group's union U (its bits in
    ascending order). Line l (bits 512l … 512l+511 of the mask) of column
    n_cols+r is row g_off + l·len(u) + r of ``ff_rel``. Returns n_lines."""
    n_new = u.shape[0]
    n_act = active_bits.shape[0]
    pool = active_bits.copy()
    conn = np.empty((n_new, n_conn), np.int64)
    g = n_groups
    for w in range(g_bits.shape[1]):
        g_bits[g, w] = np.uint64(0)
    for r in range(n_new):
        for k in range(n_conn):
            b = _draw(pool, k, n_act, u[r, k])
            conn[r, k] = b
            g_bits[g, b >> 6] |= np.uint64(1) << np.uint64(b & 63)
        ff_count[n_cols + r] = n_conn
        ff_thr[n_cols + r] = min_count(n_conn, theta)
    size = 0                                   # rank of each bit of U
    for w in range(g_bits.shape[1]):
        v = g_bits[g, w]
        while v != np.uint64(0):
            low = v & (~v + np.uint64(1))
            rank[w * 64 + np.int64(_ctpop(low - np.uint64(1)))] = size
            size += 1
            v ^= low
    nl = max(1, (size + 511) >> 9)
    for i in range(n_lines, n_lines + nl * n_new):
        for w in range(8):
            ff_rel[i, w] = np.uint64(0)
    for r in range(n_new):
        for k in range(n_conn):
            p = rank[conn[r, k]]
            ff_rel[n_lines + (p >> 9) * n_new + r, (p >> 6) & 7] |= np.uint64(1) << np.uint64(p & 63)
    g_start[g] = n_cols
    g_start[g + 1] = n_cols + n_new
    g_off[g] = n_lines
    g_lines[g] = nl
    return n_lines + nl * n_new


@njit(nogil=True, cache=True, inline="always")
def _line_hits(ff, b, q0, q1, q2, q3, q4, q5, q6, q7):
    """|mask line ∩ line of U ∩ I|: the 8 words ff[b … b+7] (b uint64) of one
    mask line against one line of the compressed U ∩ I (in locals: loads from
    the buffer could alias the stores of the column loop and would be repeated
    for every column)."""
    return np.int64(_ctpop(ff[b] & q0) + _ctpop(ff[b + _U1] & q1) + _ctpop(ff[b + np.uint64(2)] & q2)
                    + _ctpop(ff[b + np.uint64(3)] & q3) + _ctpop(ff[b + np.uint64(4)] & q4)
                    + _ctpop(ff[b + np.uint64(5)] & q5) + _ctpop(ff[b + np.uint64(6)] & q6)
                    + _ctpop(ff[b + np.uint64(7)] & q7))


@njit(nogil=True, cache=True)
def overlap_grouped(g_bits, g_start, g_off, g_lines, g0, g1, ff_rel, ff_count, ff_thr, words, theta, lut,
                    qb, surv, hits, lim, cand, score, n):
    """Candidates o_j ≥ θ of the columns of groups g0 … g1−1, ascending, appended
    to cand/score from n; returns the new count. Exact, with pruning: F_j ⊆ U_g,
    so |F_j ∩ I| ≤ |U_g ∩ I| − (bits of U_g ∩ I seen so far outside F_j); the
    masks are read line by line (512 bits of U_g, in U-relative coordinates:
    U_g ∩ I compressed by a software PEXT into qb, ≥ 8·max lines + 2 words) and
    a column is dropped as soon as that bound falls below its least count.
    Line 0 is read for every column of the group straight from its contiguous
    rows; later lines only for the survivors. Random columns are dropped after
    one or two lines."""
    nw = np.uint64(words.shape[0])
    gb = g_bits.reshape(-1)                   # flat, indexed by uint64 (no wrap-around tests)
    ff = ff_rel.reshape(-1)
    for g in range(g0, g1):
        gbase = np.uint64(g) * nw
        qu = np.uint64(0)
        for w in range(nw):
            qu += _ctpop(gb[gbase + w] & words[w])
        qn = np.int64(qu)
        j0 = g_start[g]
        j1 = g_start[g + 1]
        t_min = qn + 1
        for j in range(j0, j1):
            t_min = min(t_min, ff_thr[j])
        if t_min > qn:                         # no column of the group can reach θ
            continue
        n_g = np.uint64(j1 - j0)
        nl = np.uint64(g_lines[g])
        for i in range(_U8 * nl + np.uint64(2)):   # the words this group can touch
            qb[i] = np.uint64(0)
        wc, pos = _compress_to(gb, gbase, nw, words, lut, np.uint64(0), np.uint64(0), np.uint64(512), qb)
        q0, q1, q2, q3, q4, q5, q6, q7 = qb[0], qb[1], qb[2], qb[3], qb[4], qb[5], qb[6], qb[7]
        run = np.int64(_ctpop(q0) + _ctpop(q1) + _ctpop(q2) + _ctpop(q3) + _ctpop(q4) + _ctpop(q5)
                       + _ctpop(q6) + _ctpop(q7))
        ns = 0
        b = np.uint64(g_off[g]) * _U8
        for j in range(j0, j1):                # line 0, every column (its rows are contiguous)
            lk = qn - ff_thr[j]
            h = _line_hits(ff, b, q0, q1, q2, q3, q4, q5, q6, q7)
            b += _U8
            surv[ns] = j
            hits[ns] = h
            lim[ns] = lk
            ns += 1 if (lk >= 0 and run - h <= lk) else 0
        for ln in range(_U1, nl):
            if ns == 0:
                break
            wc, pos = _compress_to(gb, gbase, nw, words, lut, wc, pos, np.uint64(512) * (ln + _U1), qb)
            bq = _U8 * ln
            q0, q1, q2, q3 = qb[bq], qb[bq + _U1], qb[bq + np.uint64(2)], qb[bq + np.uint64(3)]
            q4, q5, q6, q7 = qb[bq + np.uint64(4)], qb[bq + np.uint64(5)], qb[bq + np.uint64(6)], qb[bq + np.uint64(7)]
            run += np.int64(_ctpop(q0) + _ctpop(q1) + _ctpop(q2) + _ctpop(q3) + _ctpop(q4) + _ctpop(q5)
                            + _ctpop(q6) + _ctpop(q7))
            row0 = (np.uint64(g_off[g]) + ln * n_g - np.uint64(j0)) * _U8   # line ln of column j: row0 + 8j
            k2 = 0
            for k in range(ns):
                j = surv[k]
                lk = lim[k]
                h = hits[k] + _line_hits(ff, row0 + np.uint64(j) * _U8, q0, q1, q2, q3, q4, q5, q6, q7)
                surv[k2] = j
                hits[k2] = h
                lim[k2] = lk
                k2 += 1 if run - h <= lk else 0
            ns = k2
        for k in range(ns):
            j = surv[k]
            o = np.float64(hits[k]) / ff_count[j]
            if o >= theta:
                cand[n] = j
                score[n] = o
                n += 1
    return n


@njit(nogil=True, cache=True, parallel=True)
def overlap_grouped_parallel(g_bits, g_start, g_off, g_lines, n_groups, ff_rel, ff_count, ff_thr, words, theta,
                             lut, q, surv, hits, lim, cand, score, n_cand):
    """:func:`overlap_grouped` over len(n_cand) chunks of groups in parallel
    (prange); chunk c writes from cand[g_start[first group of c]], then the
    chunks are joined in order (same result as the serial kernel)."""
    n_chunks = n_cand.shape[0]
    for c in prange(n_chunks):
        a = c * n_groups // n_chunks
        b = (c + 1) * n_groups // n_chunks
        base = g_start[a]
        n_cand[c] = overlap_grouped(g_bits, g_start, g_off, g_lines, a, b, ff_rel, ff_count, ff_thr, words, theta,
                                    lut, q[c], surv[c], hits[c], lim[c], cand, score, base) - base
    n = n_cand[0]
    for c in range(1, n_chunks):
        base = g_start[c * n_groups // n_chunks]
        for k in range(n_cand[c]):
            cand[n + k] = cand[base + k]
            score[n + k] = score[base + k]
        n += n_cand[c]
    return n


@njit(nogil=True, cache=True)
def grouped_to_bitsets(g_bits, g_start, g_off, g_lines, n_groups, ff_rel, out):
    """The feed-forward connections as input-space bitsets (one row per column)."""
    nw = g_bits.shape[1]
    idx = np.empty(nw * 64, np.int64)
    for g in range(n_groups):
        size = 0
        for w in range(nw):
            v = g_bits[g, w]
            while v != np.uint64(0):
                low = v & (~v + np.uint64(1))
                idx[size] = w * 64 + np.int64(_ctpop(low - np.uint64(1)))
                size += 1
                v ^= low
        j0 = g_start[g]
        n_g = g_start[g + 1] - j0
        for j in range(j0, g_start[g + 1]):
            for w in range(nw):
                out[j, w] = np.uint64(0)
            for p in range(size):
                row = g_off[g] + (p >> 9) * n_g + (j - j0)
                if (ff_rel[row, (p >> 6) & 7] >> np.uint64(p & 63)) & np.uint64(1):
                    b = idx[p]
                    out[j, b >> 6] |= np.uint64(1) << np.uint64(b & 63)


def overlap_reference(ff_index_sets, x, theta):
    """numpy reference: o_j for each column given as an index array, and the active mask."""
    o = np.array([x[s].sum() / s.size for s in ff_index_sets])
    return o, o >= theta


@njit(nogil=True, cache=True)
def new_columns(ff_bits, ff_count, n_cols, active_bits, n_conn, u):
    """Columns n_cols … n_cols+len(u)−1, each from n_conn of the active bits
    drawn without replacement (partial Fisher–Yates with the uniforms u)."""
    n_act = active_bits.shape[0]
    pool = active_bits.copy()
    for r in range(u.shape[0]):
        j = n_cols + r
        for w in range(ff_bits.shape[1]):
            ff_bits[j, w] = np.uint64(0)
        for k in range(n_conn):
            b = _draw(pool, k, n_act, u[r, k])
            ff_bits[j, b >> 6] |= np.uint64(1) << np.uint64(b & 63)
        ff_count[j] = n_conn
    return n_cols + u.shape[0]


@njit(nogil=True, cache=True)
def predict_plc(prev_act, n_prev, plc_head, plc_next, plc_dst, pred, pred_list):
    """Mark the cells predicted by the active cells of t−1; returns the count."""
    n = 0
    for k in range(n_prev):
        e = plc_head[prev_act[k]]
        while e >= 0:
            c = plc_dst[e]
            if not pred[c]:
                pred[c] = True
                pred_list[n] = c
                n += 1
            e = plc_next[e]
    return n


@njit(nogil=True, cache=True)
def predict_psic(code_idx, ps_head_fwd, ps_next_fwd, ps_dst, pred, pred_list):
    """Eq. 1: mark the cells with a PSIC from an active GCN bit; returns the count."""
    n = 0
    for k in range(code_idx.shape[0]):
        e = ps_head_fwd[code_idx[k]]
        while e >= 0:
            c = ps_dst[e]
            if not pred[c]:
                pred[c] = True
                pred_list[n] = c
                n += 1
            e = ps_next_fwd[e]
    return n


@njit(nogil=True, cache=True)
def activate(cols, n_active_cols, n_cells, pred, fewest, winners, burst_win, active_cells):
    """Cell states of the active columns. Returns (n_winners, n_bursting,
    n_active_cells); winners of bursting columns are flagged in burst_win."""
    nw = 0
    nb = 0
    na = 0
    for k in range(n_active_cols):
        base = cols[k] * n_cells
        any_pred = False
        for i in range(n_cells):
            if pred[base + i]:
                any_pred = True
                winners[nw] = base + i
                burst_win[nw] = False
                nw += 1
                active_cells[na] = base + i
                na += 1
        if not any_pred:
            nb += 1
            best = base
            for i in range(n_cells):
                c = base + i
                active_cells[na] = c
                na += 1
                if fewest[c] < fewest[best]:
                    best = c
            winners[nw] = best
            burst_win[nw] = True
            nw += 1
    return nw, nb, na


@njit(nogil=True, cache=True)
def learn_plc(prev_win, n_prev, winners, burst_win, n_win, only_bursting,
              plc_head, plc_next, plc_dst, out_deg, n_edges, seen):
    """PLCs from every winner of t−1 to every winner of t (or only those of
    bursting columns), skipping existing ones. Returns the new edge count."""
    for k in range(n_prev):
        u = prev_win[k]
        e = plc_head[u]
        while e >= 0:
            seen[plc_dst[e]] = True
            e = plc_next[e]
        for m in range(n_win):
            v = winners[m]
            if only_bursting and not burst_win[m]:
                continue
            if not seen[v]:
                plc_dst[n_edges] = v
                plc_next[n_edges] = plc_head[u]
                plc_head[u] = n_edges
                out_deg[u] += 1
                n_edges += 1
                seen[v] = True
        e = plc_head[u]
        while e >= 0:
            seen[plc_dst[e]] = False
            e = plc_next[e]
    return n_edges


@njit(nogil=True, cache=True)
def learn_psic(code_idx, winners, burst_win, n_win, step, ps_src, ps_dst, ps_t, ps_next_fwd, ps_next_rev,
               ps_head_fwd, ps_head_rev, ps_deg, n_edges, seen_bit):
    """Eq. 2: PSICs from every active GCN bit to each winner of a bursting
    column (existing pairs skipped). Returns the new edge count."""
    for m in range(n_win):
        if not burst_win[m]:
            continue
        w = winners[m]
        e = ps_head_rev[w]
        while e >= 0:
            seen_bit[ps_src[e]] = True
            e = ps_next_rev[e]
        for k in range(code_idx.shape[0]):
            b = code_idx[k]
            if seen_bit[b]:
                continue
            ps_src[n_edges] = b
            ps_dst[n_edges] = w
            ps_t[n_edges] = step
            ps_next_fwd[n_edges] = ps_head_fwd[b]
            ps_head_fwd[b] = n_edges
            ps_next_rev[n_edges] = ps_head_rev[w]
            ps_head_rev[w] = n_edges
            ps_deg[w] += 1
            n_edges += 1
        e = ps_head_rev[w]
        while e >= 0:
            seen_bit[ps_src[e]] = False
            e = ps_next_rev[e]
    return n_edges


@njit(nogil=True, cache=True)
def energy_kernel(active_cells, n_act, ps_head_rev, ps_next_rev, ps_src, ps_t, step, cooldown, s,
                  energy, touched, n_touched):
    """Eq. 3 with the cooldown: energy[m] += s for every PSIC (m → a) of an
    active cell a created at least ``cooldown`` steps ago."""
    for k in range(n_act):
        e = ps_head_rev[active_cells[k]]
        while e >= 0:
            if step - ps_t[e] >= cooldown:
                m = ps_src[e]
                if energy[m] == 0.0:
                    touched[n_touched] = m
                    n_touched += 1
                energy[m] += s
            e = ps_next_rev[e]
    return n_touched


def overlap_score(A, B=None):
    """S_ij = 2 |D_i ∩ D_j| / (|D_i| + |D_j|) for binary descriptors given as
    scipy.sparse CSR rows (or dense bool arrays)."""
    import scipy.sparse as sp
    A = sp.csr_matrix(A, dtype=np.float32)
    B = A if B is None else sp.csr_matrix(B, dtype=np.float32)
    inter = (A @ B.T).toarray()
    na = np.asarray(A.sum(1)).ravel()
    nb = np.asarray(B.sum(1)).ravel()
    den = na[:, None] + nb[None, :]
    return np.where(den > 0, 2 * inter / np.maximum(den, 1), 0.0)


def descriptors_to_csr(winner_rows, n_cells_total):
    """CSR binary matrix from a list of winner-cell index arrays (one per step)."""
    import scipy.sparse as sp
    indptr = np.zeros(len(winner_rows) + 1, np.int64)
    indptr[1:] = np.cumsum([len(r) for r in winner_rows])
    idx = np.concatenate([np.asarray(r, np.int64) for r in winner_rows]) if winner_rows else np.zeros(0, np.int64)
    return sp.csr_matrix((np.ones(idx.size, np.float32), idx, indptr), shape=(len(winner_rows), n_cells_total))


def _grow(a, n, fill=0):
    """a with its first axis grown to at least n (doubling), new entries = fill."""
    if a.shape[0] >= n:
        return a
    cap = max(n, 2 * a.shape[0], 16)
    out = np.full((cap,) + a.shape[1:], fill, a.dtype)
    out[:a.shape[0]] = a
    return out


class MinicolumnNetwork:
    """One MCN (``prediction`` = 'lateral' for PLCs, 'sensory' for PSICs from a
    binary GCN code, 'none'): call :meth:`compute` once per frame."""

    STATE = ("n_cols", "ff_bits", "ff_count", "ff_thr", "n_groups", "g_bits", "g_start", "g_off", "g_lines",
             "n_lines", "ff_rel", "n_plc", "plc_head", "plc_next", "plc_dst", "out_deg",
             "n_ps", "ps_src", "ps_dst", "ps_t", "ps_next_fwd", "ps_next_rev", "ps_head_fwd", "ps_head_rev",
             "ps_deg", "prev_win", "n_prev", "prev_act", "n_prev_act", "t")

    def __init__(self, n_input, k_max=100, k_min=50, n_conn=800, n_cells=32, theta=0.55,
                 prediction="lateral", plc_learning="all", n_gcn=0, energy_scale=1e-4, cooldown=5,
                 initial_columns=1024, layout="grouped", threads=1):
        if layout not in ("grouped", "bitset"):
            raise ValueError(f"layout must be 'grouped' or 'bitset', got {layout!r}")
        self.layout = layout
        self.threads = max(1, int(threads))
        self.n_input = int(n_input)
        self.k_max, self.k_min, self.n_conn, self.n_cells = int(k_max), int(k_min), int(n_conn), int(n_cells)
        self.theta = float(theta)
        self.prediction = prediction
        self.only_bursting = plc_learning == "bursting"
        self.n_gcn = int(n_gcn)
        self.energy_scale = float(energy_scale)
        self.cooldown = int(cooldown)
        self.n_words = (self.n_input + 63) // 64
        cap = int(initial_columns)
        self.n_cols = 0
        grouped = layout == "grouped"
        # 'bitset': one packed input-space row per column; 'grouped': masks over
        # the union of each creation group (ff_rel rows of 8 words) + the unions
        self.ff_bits = np.zeros((1 if grouped else cap, self.n_words), np.uint64)
        self.ff_count = np.zeros(cap, np.int32)
        self.ff_thr = np.zeros(cap, np.int32)
        self.n_groups = 0
        gcap = 64 if grouped else 1
        self.g_bits = np.zeros((gcap, self.n_words), np.uint64)
        self.g_start = np.zeros(gcap + 1, np.int64)
        self.g_off = np.zeros(gcap, np.int64)
        self.g_lines = np.zeros(gcap, np.int32)
        self.n_lines = 0
        self.ff_rel = np.zeros((cap * 4 if grouped else 1, 8), np.uint64)
        self._gmax = max(self.k_min, 1)        # largest group (scratch of the kernel)
        self._rank = np.zeros(self.n_input, np.int64) if grouped else np.zeros(1, np.int64)
        cc = cap * self.n_cells
        # per-cell arrays of the other prediction mode are not allocated (1 entry)
        cl, cs = (cc, 1) if prediction != "sensory" else (1, cc)
        self.n_plc = 0
        self.plc_head = np.full(cl, -1, np.int32)
        self.plc_next = np.zeros(0, np.int32)
        self.plc_dst = np.zeros(0, np.int32)
        self.out_deg = np.zeros(cl, np.int32)
        self.n_ps = 0
        self.ps_src = np.zeros(0, np.int32)
        self.ps_dst = np.zeros(0, np.int32)
        self.ps_t = np.zeros(0, np.int32)
        self.ps_next_fwd = np.zeros(0, np.int32)
        self.ps_next_rev = np.zeros(0, np.int32)
        self.ps_head_fwd = np.full(max(self.n_gcn, 1), -1, np.int32)
        self.ps_head_rev = np.full(cs, -1, np.int32)
        self.ps_deg = np.zeros(cs, np.int32)
        w_max = self.k_max * self.n_cells
        self.prev_win = np.zeros(w_max, np.int32)
        self.n_prev = 0
        self.prev_act = np.zeros(w_max, np.int32)
        self.n_prev_act = 0
        self.t = 0
        # scratch
        self._words = np.zeros(self.n_words, np.uint64)
        self._scratch = None
        self._cand = np.zeros(cap, np.int64)
        self._score = np.zeros(cap, np.float64)
        self._pred = np.zeros(cc, np.bool_)
        self._seen = np.zeros(cc, np.bool_)
        self._seen_bit = np.zeros(max(self.n_gcn, 1), np.bool_)
        self._pred_list = np.zeros(cc, np.int32)
        self.winners = np.zeros(w_max, np.int32)
        self.burst_win = np.zeros(w_max, np.bool_)
        self.active_cells = np.zeros(w_max, np.int32)
        self.energy = np.zeros(max(self.n_gcn, 1), np.float32)
        self._energy_idx = np.zeros(max(self.n_gcn, 1), np.int64)
        self._n_energy = 0
        # results of the last step
        self.cols = np.zeros(self.k_max, np.int64)
        self.n_active_cols = self.n_win = self.n_burst = self.n_active_cells = self.n_new = self.n_pred = 0

    # ------------------------------------------------------------ capacity
    def _ensure_columns(self, n):
        if n <= self.ff_count.shape[0]:
            return
        self.ff_count = _grow(self.ff_count, n)
        cap = self.ff_count.shape[0]
        if self.layout == "bitset":
            self.ff_bits = _grow(self.ff_bits, cap)
        self.ff_thr = _grow(self.ff_thr, cap)
        self._cand = _grow(self._cand, cap)
        self._score = _grow(self._score, cap)
        cc = cap * self.n_cells
        if self.prediction == "sensory":
            self.ps_head_rev = _grow(self.ps_head_rev, cc, -1)
            self.ps_deg = _grow(self.ps_deg, cc)
        else:
            self.plc_head = _grow(self.plc_head, cc, -1)
            self.out_deg = _grow(self.out_deg, cc)
        self._pred = _grow(self._pred, cc)
        self._seen = _grow(self._seen, cc)
        self._pred_list = _grow(self._pred_list, cc)

    def _ensure_groups(self, n_groups, n_lines):
        if n_groups > self.g_bits.shape[0]:
            self.g_bits = _grow(self.g_bits, n_groups)
            gcap = self.g_bits.shape[0]
            self.g_start = _grow(self.g_start, gcap + 1)
            self.g_off = _grow(self.g_off, gcap)
            self.g_lines = _grow(self.g_lines, gcap)
        if n_lines > self.ff_rel.shape[0]:
            self.ff_rel = _grow(self.ff_rel, n_lines)

    def _overlap(self, words):
        """Candidate columns (o_j ≥ θ, ascending) into self._cand/_score; returns their count."""
        if self.layout == "bitset":
            return overlap_kernel(self.ff_bits, self.ff_count, self.n_cols, words, self.theta, self._cand,
                                  self._score)
        if self.n_groups == 0:
            return 0
        # 4 chunks per thread: the groups' costs differ (a lap's groups resemble the
        # current frame, another's do not), and halves by group index left one
        # thread idle (the figures: README.md, Benchmarks)
        chunks = min(self.threads if self.threads == 1 else 4 * self.threads, self.n_groups)
        if self._scratch is None or self._scratch[0].shape[0] < chunks or self._scratch[1].shape[1] < self._gmax:
            self._scratch = (np.zeros((chunks, 8 * ((self.n_input + 511) // 512) + 2), np.uint64), np.zeros((chunks, self._gmax), np.int64),
                             np.zeros((chunks, self._gmax), np.int64), np.zeros((chunks, self._gmax), np.int64))
        q, surv, hits, lim = self._scratch
        if chunks == 1:
            return overlap_grouped(self.g_bits, self.g_start, self.g_off, self.g_lines, 0, self.n_groups,
                                   self.ff_rel, self.ff_count, self.ff_thr, words, self.theta, PEXT_LUT, q[0],
                                   surv[0], hits[0], lim[0], self._cand, self._score, 0)
        return overlap_grouped_parallel(self.g_bits, self.g_start, self.g_off, self.g_lines, self.n_groups,
                                        self.ff_rel, self.ff_count, self.ff_thr, words, self.theta, PEXT_LUT,
                                        q[:chunks], surv[:chunks], hits[:chunks], lim[:chunks], self._cand,
                                        self._score, np.zeros(chunks, np.int64))

    def _create(self, active_bits, n_new, n_conn, u):
        """Create n_new columns from the active bits (uniforms u); returns their indices."""
        self._ensure_columns(self.n_cols + n_new)
        start = self.n_cols
        if self.layout == "bitset":
            self.n_cols = new_columns(self.ff_bits, self.ff_count, self.n_cols, active_bits, n_conn, u)
            self.ff_thr[start:self.n_cols] = min_count(n_conn, self.theta)
        else:
            size = min(active_bits.size, n_new * n_conn)
            self._ensure_groups(self.n_groups + 1, self.n_lines + max(1, (size + 511) // 512) * n_new)
            self.n_lines = new_columns_grouped(self.g_bits, self.g_start, self.g_off, self.g_lines, self.n_groups,
                                               self.ff_rel, self.n_lines, self.ff_count, self.ff_thr, self.n_cols,
                                               active_bits, n_conn, u, self.theta, self._rank)
            self.n_groups += 1
            self.n_cols += n_new
            self._gmax = max(self._gmax, n_new)
        return np.arange(start, self.n_cols)

    def column_bits(self) -> np.ndarray:
        """The feed-forward connections F_j as input-space bitsets (n_cols × ⌈|I|/64⌉ uint64, a copy)."""
        if self.layout == "bitset":
            return self.ff_bits[:self.n_cols].copy()
        out = np.zeros((self.n_cols, self.n_words), np.uint64)
        grouped_to_bitsets(self.g_bits, self.g_start, self.g_off, self.g_lines, self.n_groups, self.ff_rel, out)
        return out

    def _ensure_plc(self, n):
        if n > self.plc_dst.shape[0]:
            self.plc_dst = _grow(self.plc_dst, n)
            self.plc_next = _grow(self.plc_next, n)

    def _ensure_ps(self, n):
        if n > self.ps_src.shape[0]:
            for name in ("ps_src", "ps_dst", "ps_t", "ps_next_fwd", "ps_next_rev"):
                setattr(self, name, _grow(getattr(self, name), n))

    # ---------------------------------------------------------------- step
    def compute(self, x, rng, code_idx=None, learn=True):
        """One frame: binary input ``x`` (bool, n_input), the active GCN bits
        ``code_idx`` (int array, PSIC mode). Returns the winner cells (a view)."""
        x = np.asarray(x).reshape(-1).astype(np.bool_, copy=False)
        pack_bits(x, self._words)
        # spatial pooler
        n_c = self._overlap(self._words)
        if n_c > self.k_max:
            top = np.argsort(-self._score[:n_c], kind="stable")[:self.k_max]
            cols = self._cand[:n_c][top]
        else:
            cols = self._cand[:n_c].copy()
        self.n_new = 0
        if cols.size < self.k_min and learn:
            active_bits = np.flatnonzero(x).astype(np.int64)
            if active_bits.size:
                n_new = self.k_min - cols.size
                n_conn = min(self.n_conn, active_bits.size)
                u = rng.random((n_new, n_conn))
                cols = np.concatenate([cols, self._create(active_bits, n_new, n_conn, u)])
                self.n_new = n_new
        self.n_active_cols = cols.size
        self.cols[:cols.size] = cols
        # predictions
        code_idx = np.zeros(0, np.int64) if code_idx is None else np.asarray(code_idx, np.int64)
        if self.prediction == "lateral":
            n_p = predict_plc(self.prev_act, self.n_prev_act, self.plc_head, self.plc_next, self.plc_dst,
                              self._pred, self._pred_list)
        elif self.prediction == "sensory":
            n_p = predict_psic(code_idx, self.ps_head_fwd, self.ps_next_fwd, self.ps_dst, self._pred,
                               self._pred_list)
        else:
            n_p = 0
        self.n_pred = n_p
        fewest = self.ps_deg if self.prediction == "sensory" else self.out_deg
        nw, nb, na = activate(cols, cols.size, self.n_cells, self._pred, fewest, self.winners, self.burst_win,
                              self.active_cells)
        self._pred[self._pred_list[:n_p]] = False
        self.n_win, self.n_burst, self.n_active_cells = nw, nb, na
        # learning
        if learn and self.prediction == "lateral":
            self._ensure_plc(self.n_plc + self.n_prev * nw)
            self.n_plc = learn_plc(self.prev_win, self.n_prev, self.winners, self.burst_win, nw,
                                   self.only_bursting, self.plc_head, self.plc_next, self.plc_dst, self.out_deg,
                                   self.n_plc, self._seen)
        elif learn and self.prediction == "sensory":
            self._ensure_ps(self.n_ps + nb * code_idx.size)
            self.n_ps = learn_psic(code_idx, self.winners, self.burst_win, nw, self.t, self.ps_src, self.ps_dst,
                                   self.ps_t, self.ps_next_fwd, self.ps_next_rev, self.ps_head_fwd,
                                   self.ps_head_rev, self.ps_deg, self.n_ps, self._seen_bit)
        if self.prediction == "sensory":
            self.energy[self._energy_idx[:self._n_energy]] = 0.0
            self._n_energy = energy_kernel(self.active_cells, na, self.ps_head_rev, self.ps_next_rev, self.ps_src,
                                           self.ps_t, self.t, self.cooldown, np.float32(self.energy_scale),
                                           self.energy, self._energy_idx, 0)
        self.prev_win[:nw] = self.winners[:nw]
        self.n_prev = nw
        self.prev_act[:na] = self.active_cells[:na]
        self.n_prev_act = na
        self.t += 1
        return self.winners[:nw]

    # --------------------------------------------------------------- state
    @property
    def n_cells_total(self) -> int:
        return self.n_cols * self.n_cells

    def connection_bytes(self) -> int:
        """Bytes of the connection arrays as allocated (grow by doubling)."""
        names = ("ff_bits", "ff_count", "ff_thr", "g_bits", "g_start", "g_off", "g_lines", "ff_rel", "plc_head",
                 "plc_next", "plc_dst", "out_deg", "ps_src", "ps_dst", "ps_t",
                 "ps_next_fwd", "ps_next_rev", "ps_head_fwd", "ps_head_rev", "ps_deg")
        return int(sum(getattr(self, k).nbytes for k in names))

    #: The arrays allocated with a capacity (grown by doubling): their used part is the state.
    GROWING = ("ff_bits", "ff_count", "ff_thr", "g_bits", "g_start", "g_off", "g_lines", "ff_rel",
               "plc_head", "out_deg", "ps_head_rev", "ps_deg", "plc_next", "plc_dst", "ps_src", "ps_dst",
               "ps_t", "ps_next_fwd", "ps_next_rev", "prev_win", "prev_act")

    def used(self) -> dict[str, int]:
        """The used length of each growing array."""
        cc = self.n_cols * self.n_cells
        cl, cs = (cc, 1) if self.prediction != "sensory" else (1, cc)
        nb = self.n_cols if self.layout == "bitset" else 1
        return {"ff_bits": nb, "ff_count": self.n_cols, "ff_thr": self.n_cols, "g_bits": self.n_groups,
                "g_start": self.n_groups + 1, "g_off": self.n_groups, "g_lines": self.n_groups,
                "ff_rel": self.n_lines, "plc_head": cl, "out_deg": cl,
                "ps_head_rev": cs, "ps_deg": cs, "plc_next": self.n_plc, "plc_dst": self.n_plc,
                "ps_src": self.n_ps, "ps_dst": self.n_ps, "ps_t": self.n_ps, "ps_next_fwd": self.n_ps,
                "ps_next_rev": self.n_ps, "prev_win": self.n_prev, "prev_act": self.n_prev_act}

    def state_array(self, name: str) -> np.ndarray:
        """State array ``name`` as it is now (the used part of a growing one), not copied."""
        v = getattr(self, name)
        return np.asarray(v[:self.used()[name]] if name in self.GROWING else v)

    def get_state(self) -> dict:
        """The learned state, trimmed to what is in use."""
        return {k: self.state_array(k).copy() for k in self.STATE}

    def set_state(self, d: dict) -> None:
        n_cols = int(d["n_cols"])
        if n_cols and (int(d["n_groups"]) == 0) != (self.layout == "bitset"):
            raise ValueError(f"MCN state of {n_cols} columns was saved with the other layout "
                             f"(this network: layout '{self.layout}')")
        self.n_cols = 0
        self._ensure_columns(n_cols)
        self.n_cols = n_cols
        if self.layout == "bitset":
            self.ff_bits[:n_cols] = d["ff_bits"]
        self.ff_count[:n_cols] = d["ff_count"]
        self.ff_thr[:n_cols] = d["ff_thr"]
        self.n_groups, self.n_lines = int(d["n_groups"]), int(d["n_lines"])
        self._ensure_groups(self.n_groups, self.n_lines)
        for k in ("g_bits", "g_start", "g_off", "g_lines", "ff_rel"):
            getattr(self, k)[:d[k].shape[0]] = d[k]
        sizes = np.diff(self.g_start[:self.n_groups + 1])
        self._gmax = max(self.k_min, 1, int(sizes.max()) if sizes.size else 0)
        for k, fill in (("plc_head", -1), ("ps_head_rev", -1), ("out_deg", 0), ("ps_deg", 0)):
            a = getattr(self, k)
            a[:] = fill
            a[:d[k].shape[0]] = d[k]
        self.n_plc = int(d["n_plc"])
        self._ensure_plc(self.n_plc)
        self.plc_next[:self.n_plc] = d["plc_next"]
        self.plc_dst[:self.n_plc] = d["plc_dst"]
        self.n_ps = int(d["n_ps"])
        self._ensure_ps(self.n_ps)
        for k in ("ps_src", "ps_dst", "ps_t", "ps_next_fwd", "ps_next_rev"):
            getattr(self, k)[:self.n_ps] = d[k]
        self.ps_head_fwd[:] = d["ps_head_fwd"]
        self.n_prev = int(d["n_prev"])
        self.prev_win[:self.n_prev] = d["prev_win"]
        self.n_prev_act = int(d["n_prev_act"])
        self.prev_act[:self.n_prev_act] = d["prev_act"]
        self.t = int(d["t"])


__all__ = ["MinicolumnNetwork", "overlap_score", "descriptors_to_csr", "overlap_reference", "pack_bits",
           "overlap_kernel", "overlap_grouped", "overlap_grouped_parallel", "new_columns_grouped", "min_count",
           "grouped_to_bitsets", "new_columns", "predict_plc", "predict_psic", "activate", "learn_plc", "learn_psic",
           "energy_kernel"]
