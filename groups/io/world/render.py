"""Ray casting of a 360° cylindrical panorama in a 2.5-D world.

Conventions (used by every output of the world groups):

- World frame: ``x`` east, ``y`` north (m); angles counter-clockwise from ``+x``
  (radians in arrays, degrees in parameters and files).
- Panorama: float32 in [0, 1], shape ``(H, W)`` grey (luma 0.299 R + 0.587 G +
  0.114 B) or ``(H, W, 3)`` RGB. Row 0 is the top (highest elevation).
- **Column 0 looks straight ahead** (azimuth = the heading θ) and the azimuth
  *decreases* with the column index, i.e. columns run clockwise as seen from
  above, so the image is not mirrored (what is on the robot's right is to the
  right of column 0): column ``j`` looks at world azimuth
  ``θ − 2π j / W`` (wrapped to [0, 2π)). Turning the robot by
  ``Δθ = 2π k / W`` therefore rolls the panorama by ``+k`` columns:
  ``P_{θ+Δθ} = np.roll(P_θ, k, axis=1)``.
- Rows: uniform in elevation (``equirectangular``, default) or in tan(elevation)
  (``cylindrical``) between ``elevation_range`` (default −30°..+30°, the 60° of the
  paper's 15 elevation neurons, ``../shared/papers/000_561db3bc90fe481a.txt`` §3).

Geometry: every solid is a vertical rectangle (segment ``a→b`` with a bottom and
a top height) or a vertical cylinder. For each column the kernel intersects the
ray with the solids that can meet it (per frame, each solid's arc of azimuths
seen from the camera selects the blocks of columns that try it: exact culling,
see :func:`cull_solids`), keeps the hits sorted by distance, and paints the rows each
hit covers front to back (a low object does not hide a tall wall behind it);
rows no solid covers see the floor, the ceiling or the sky (and a far skyline).
Textures are stored column-major (a vertical run of pixels on a wall reads
contiguous texels) and sampled nearest-texel from a mip level chosen from the pixel
footprint (no aliasing into noise at a distance). Per-row tables (floor and
ceiling distance, mip level, fog) are computed once per renderer.
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from .scene import CR as CCR
from .scene import (CFIT, CMAT, COU, COV, CSU, CSV, CZB, CZT, E_AMB, E_CEIL_H, E_CEIL_MAT, E_CEIL_ON,
                    E_CEIL_SU, E_CEIL_SV, E_FLOOR_MAT, E_FLOOR_SU, E_FLOOR_SV, E_FOGINV, E_LX, E_LY,
                    SFIT, SLEN, SMAT, SOU, SOV, SSHL, SSHR, SSU, SSV, SZB, SZT, DistractorPaths, Scene)
from .scene import CX as _CX
from .scene import CY as _CY

TMIN = 1e-4          # m: surfaces nearer than this are ignored (camera on a face)
MAX_HITS = 48        # surfaces kept per column, nearest first
MIN_COS = 0.2        # grazing faces: cap the footprint growth (1 / cos incidence)
TWO_PI = 2.0 * math.pi
CULL_BLOCK = 8       # columns per block sharing one list of candidate solids
CULL_NEAR = 1e-3     # m: a camera this near a solid tests it in every column

PROJECTIONS = ("equirectangular", "cylindrical")


@njit(nogil=True, cache=True)
def _mip(texels, nl):
    """Mip level for a footprint of ``texels`` level-0 texels (round(log2))."""
    if texels <= 1.0:
        return 0
    lvl = int(math.log2(texels) + 0.5)
    return nl - 1 if lvl > nl - 1 else lvl


@njit(nogil=True, cache=True)
def _column_range(theta0, dalpha, W, lo, span):
    """Columns ``j0 .. j1`` (``j0`` may be negative, ``j1`` may reach past ``W − 1``:
    they wrap) whose azimuth ``theta0 − j dalpha`` lies in the counter-clockwise arc
    ``[lo, lo + span]``, widened by one column on each side so that the rounding of
    the bounds and of the column azimuths cannot drop a column; ``(0, W − 1)`` when
    the widened arc covers the whole turn."""
    q = theta0 - lo
    q -= TWO_PI * math.floor(q / TWO_PI)               # theta0 − lo in [0, 2π)
    j0 = int(math.floor((q - span) / dalpha)) - 1
    j1 = int(math.ceil(q / dalpha)) + 1
    if j1 - j0 + 1 >= W:
        return 0, W - 1
    return j0, j1


@njit(nogil=True, cache=True)
def _add_to_blocks(lst, cnt, s, j0, j1, W, cb):
    """Append solid ``s`` to the candidate list of every block of ``cb`` columns
    that meets columns ``j0 .. j1`` (wrapping at ``W``), once per block."""
    if j0 < 0:
        _add_span(lst, cnt, s, j0 + W, W - 1, cb)
        _add_span(lst, cnt, s, 0, j1, cb)
    elif j1 >= W:
        _add_span(lst, cnt, s, j0, W - 1, cb)
        _add_span(lst, cnt, s, 0, j1 - W, cb)
    else:
        _add_span(lst, cnt, s, j0, j1, cb)


@njit(nogil=True, cache=True)
def _add_span(lst, cnt, s, j0, j1, cb):
    for b in range(j0 // cb, j1 // cb + 1):
        n = cnt[b]
        if n == 0 or lst[b, n - 1] != s:     # the two parts of a wrapped range may share a block
            lst[b, n] = s
            cnt[b] = n + 1


@njit(nogil=True, cache=True)
def cull_solids(px, py, theta0, dalpha, W, seg, circ, cb, cull=True):
    """Per block of ``cb`` columns, the segments and the cylinders its rays may hit
    (ascending indices: the kernel meets the hits in the same order as when it
    tries every solid). A solid is left out of a block only where no ray of the
    block can hit it *as the kernel computes the hit*: the solid, seen from the
    camera, spans the arc between the azimuths of its ends (a segment: the shorter
    arc, less than π since the camera is not on it) or of its tangents (a
    cylinder: centre ± asin(r / d)); the arc is widened by a column on each side,
    far more than the rounding of the hit tests (≲ 1e-12 rad at world scales), so
    a column outside it is rejected by the kernel's own test too. A camera within
    ``CULL_NEAR`` of a solid (on or inside it, where the arc is near or beyond π and
    its rounding matters) tests that solid in every column; so does every column
    with ``cull=False`` (the exhaustive form the tests compare with, bit for bit)."""
    nb = (W + cb - 1) // cb
    nseg = seg.shape[0]
    ncirc = circ.shape[0]
    seg_l = np.empty((nb, max(nseg, 1)), np.int64)
    seg_n = np.zeros(nb, np.int64)
    circ_l = np.empty((nb, max(ncirc, 1)), np.int64)
    circ_n = np.zeros(nb, np.int64)
    for s in range(nseg):
        x0 = seg[s, 0]
        y0 = seg[s, 1]
        ex = seg[s, 2] - x0
        ey = seg[s, 3] - y0
        l2 = ex * ex + ey * ey
        # distance from the camera to the segment (nearest point at parameter v)
        v = ((px - x0) * ex + (py - y0) * ey) / l2 if l2 > 0.0 else 0.0
        v = 0.0 if v < 0.0 else (1.0 if v > 1.0 else v)
        qx = x0 + v * ex - px
        qy = y0 + v * ey - py
        if not cull or math.sqrt(qx * qx + qy * qy) < CULL_NEAR + 1e-6 * math.sqrt(l2):
            j0, j1 = 0, W - 1
        else:
            a0 = math.atan2(y0 - py, x0 - px)
            a1 = math.atan2(seg[s, 3] - py, seg[s, 2] - px)
            span = a1 - a0
            span -= TWO_PI * math.floor(span / TWO_PI)
            lo = a0
            if span > math.pi:           # the arc runs from the other end
                lo = a1
                span = TWO_PI - span
            j0, j1 = _column_range(theta0, dalpha, W, lo, span)
        _add_to_blocks(seg_l, seg_n, s, j0, j1, W, cb)
    for c in range(ncirc):
        cx = circ[c, 0] - px
        cy = circ[c, 1] - py
        r = circ[c, CCR]
        d = math.sqrt(cx * cx + cy * cy)
        if not cull or d < r + CULL_NEAR:
            j0, j1 = 0, W - 1
        else:
            beta = math.asin(r / d) if r > 0.0 else 0.0
            j0, j1 = _column_range(theta0, dalpha, W, math.atan2(cy, cx) - beta, 2.0 * beta)
        _add_to_blocks(circ_l, circ_n, c, j0, j1, W, cb)
    return seg_l, seg_n, circ_l, circ_n


@njit(nogil=True, cache=True)
def render_kernel(px, py, hc, theta0, dalpha, dphi, tan_rows, bg_i, bg_d, sky_rows, seg, circ,
                  levels, scales, nlev, atlas, env, fog_col, skyline_tan, skyline_col, out, cull=True):
    """Render the panorama seen from (px, py) at camera height ``hc`` into ``out``
    (H, W, C), C = 1 or 3; column ``j`` looks at world azimuth ``theta0 - j * dalpha``;
    ``cull=False`` tries every solid in every column (the same image, slower).

    ``bg_i[r] = (kind, offset, width, height)`` and ``bg_d[r] = (t, ku, kv, fog)``
    describe what row ``r`` sees when no solid covers it: kind 0 a textured
    plane (floor or ceiling) at distance ``t`` sampled at texel
    ``(floor(x ku), floor(y kv))``, kind 1 the sky.

    Three differences with the kernel before (session 3; the old kernel was
    checked bit for bit against this one on every built-in world before it was
    removed: the arithmetic of every pixel is the same, in the same order),
    together 4.8 ms → 3.2 ms on campus at 1500×240 RGB:
    each column only tries the solids :func:`cull_solids` keeps for its block of
    ``CULL_BLOCK`` columns (a building's walls face a few tens of degrees, not
    360°; −0.6 ms); the floor, ceiling and sky are painted first everywhere, a row
    at a time (a floor row's texels are neighbours in the atlas, a column's jump
    across it), and the solids over them, column by column, front to back; the
    three channels of a colour pixel are written without a loop."""
    H, W, C = out.shape
    hit_t = np.empty(MAX_HITS)
    hit_kind = np.empty(MAX_HITS, np.int64)
    hit_i = np.empty(MAX_HITS, np.int64)
    hit_u = np.empty(MAX_HITS)
    hit_sh = np.empty(MAX_HITS)
    hit_cos = np.empty(MAX_HITS)
    painted = np.empty(H, np.bool_)
    col_dx = np.empty(W)
    col_dy = np.empty(W)
    col_b = np.empty(W, np.int64)            # skyline bin of each column
    col_idx = np.empty(W, np.uint64)         # texel indices (uint64: numba tests signed ones for wrap-around)
    amb, lx, ly, foginv = env[E_AMB], env[E_LX], env[E_LY], env[E_FOGINV]
    nbins = skyline_tan.shape[0]
    has_skyline = skyline_tan[0] > -0.5
    seg_l, seg_n, circ_l, circ_n = cull_solids(px, py, theta0, dalpha, W, seg, circ, CULL_BLOCK, cull)
    for j in range(W):
        a = theta0 - j * dalpha
        col_dx[j] = math.cos(a)
        col_dy[j] = math.sin(a)
        aw = a - TWO_PI * math.floor(a / TWO_PI)
        b = int(aw / TWO_PI * nbins)
        col_b[j] = b if b < nbins else nbins - 1
    # ---- floor, ceiling and sky everywhere, a row at a time (a floor row's texels
    # are neighbours in the atlas, a column's jump across it); the solids are
    # painted over them below, column by column
    f0 = fog_col[0]
    for r in range(H):
        o = out[r]
        if bg_i[r, 0] == 0:
            t = bg_d[r, 0]
            th = bg_i[r, 3]
            ku = bg_d[r, 1]
            kv = bg_d[r, 2]
            mu = bg_i[r, 2] - 1
            mv = th - 1
            off = bg_i[r, 1]
            f = bg_d[r, 3]
            g = 1.0 - f
            for j in range(W):          # the texel indices first: a loop without branches
                iu = int(math.floor((px + t * col_dx[j]) * ku)) & mu
                iv = int(math.floor((py + t * col_dy[j]) * kv)) & mv
                col_idx[j] = np.uint64(off + iu * th + iv)
            for j in range(W):
                idx = col_idx[j]
                if C == 1:
                    o[j, 0] = atlas[idx, 0] * g + f0 * f
                else:
                    o[j, 0] = atlas[idx, 0] * g + f0 * f
                    o[j, 1] = atlas[idx, 1] * g + fog_col[1] * f
                    o[j, 2] = atlas[idx, 2] * g + fog_col[2] * f
        else:
            tr = tan_rows[r]
            for j in range(W):
                if has_skyline and tr < skyline_tan[col_b[j]]:
                    if C == 1:
                        o[j, 0] = skyline_col[0]
                    else:
                        o[j, 0] = skyline_col[0]
                        o[j, 1] = skyline_col[1]
                        o[j, 2] = skyline_col[2]
                elif C == 1:
                    o[j, 0] = sky_rows[r, 0]
                else:
                    o[j, 0] = sky_rows[r, 0]
                    o[j, 1] = sky_rows[r, 1]
                    o[j, 2] = sky_rows[r, 2]
    for j in range(W):
        blk = j // CULL_BLOCK
        dx = col_dx[j]
        dy = col_dy[j]
        n = 0
        # ---- intersections, kept sorted by distance (insertion; few per column)
        for q in range(seg_n[blk]):
            s = seg_l[blk, q]
            x0 = seg[s, 0]
            y0 = seg[s, 1]
            ex = seg[s, 2] - x0
            ey = seg[s, 3] - y0
            den = dx * ey - dy * ex
            if den == 0.0:
                continue
            wx = x0 - px
            wy = y0 - py
            t = (wx * ey - wy * ex) / den
            if t <= TMIN:
                continue
            u = (wx * dy - wy * dx) / den
            if u < 0.0 or u > 1.0:
                continue
            if n == MAX_HITS and t >= hit_t[n - 1]:
                continue
            k = n if n < MAX_HITS else MAX_HITS - 1
            while k > 0 and hit_t[k - 1] > t:
                hit_t[k] = hit_t[k - 1]
                hit_kind[k] = hit_kind[k - 1]
                hit_i[k] = hit_i[k - 1]
                hit_u[k] = hit_u[k - 1]
                hit_sh[k] = hit_sh[k - 1]
                hit_cos[k] = hit_cos[k - 1]
                k -= 1
            ln = seg[s, SLEN]
            hit_t[k] = t
            hit_kind[k] = 0
            hit_i[k] = s
            hit_u[k] = u * ln
            hit_sh[k] = seg[s, SSHL] if den > 0.0 else seg[s, SSHR]
            hit_cos[k] = abs(den) / ln
            if n < MAX_HITS:
                n += 1
        for q in range(circ_n[blk]):
            c = circ_l[blk, q]
            cx = circ[c, 0] - px
            cy = circ[c, 1] - py
            r = circ[c, CCR]
            tc = cx * dx + cy * dy
            d2 = cx * cx + cy * cy - tc * tc
            r2 = r * r
            if d2 >= r2:
                continue
            dt = math.sqrt(r2 - d2)
            t = tc - dt
            if t <= TMIN:
                t = tc + dt          # inside the cylinder: its inner face
                if t <= TMIN:
                    continue
            if n == MAX_HITS and t >= hit_t[n - 1]:
                continue
            k = n if n < MAX_HITS else MAX_HITS - 1
            while k > 0 and hit_t[k - 1] > t:
                hit_t[k] = hit_t[k - 1]
                hit_kind[k] = hit_kind[k - 1]
                hit_i[k] = hit_i[k - 1]
                hit_u[k] = hit_u[k - 1]
                hit_sh[k] = hit_sh[k - 1]
                hit_cos[k] = hit_cos[k - 1]
                k -= 1
            hx = t * dx - cx
            hy = t * dy - cy
            nx = hx / r
            ny = hy / r
            hit_t[k] = t
            hit_kind[k] = 1
            hit_i[k] = c
            hit_u[k] = (math.atan2(hy, hx) + math.pi) * r
            hit_sh[k] = amb + (1.0 - amb) * (0.5 + 0.5 * (nx * lx + ny * ly))
            hit_cos[k] = abs(nx * dx + ny * dy)
            if n < MAX_HITS:
                n += 1
        # ---- paint front to back
        for r in range(H):
            painted[r] = False
        left = H
        for k in range(n):
            t = hit_t[k]
            i = hit_i[k]
            if hit_kind[k] == 0:
                zb = seg[i, SZB]
                zt = seg[i, SZT]
                m = int(seg[i, SMAT])
                su = seg[i, SSU]
                sv = seg[i, SSV]
                ou = seg[i, SOU]
                ov = seg[i, SOV]
                fit = seg[i, SFIT] > 0.5
            else:
                zb = circ[i, CZB]
                zt = circ[i, CZT]
                m = int(circ[i, CMAT])
                su = circ[i, CSU]
                sv = circ[i, CSV]
                ou = circ[i, COU]
                ov = circ[i, COV]
                fit = circ[i, CFIT] > 0.5
            # rows whose ray height z = hc + t tan(phi) lies in [zb, zt] (z falls with the row)
            lo = 0
            hi = H
            while lo < hi:
                mid = (lo + hi) >> 1
                if hc + t * tan_rows[mid] <= zt:
                    hi = mid
                else:
                    lo = mid + 1
            r0 = lo
            hi = H
            while lo < hi:
                mid = (lo + hi) >> 1
                if hc + t * tan_rows[mid] < zb:
                    hi = mid
                else:
                    lo = mid + 1
            r1 = lo
            if r0 >= r1:
                continue
            cosi = hit_cos[k] if hit_cos[k] > MIN_COS else MIN_COS
            fh = t * dalpha / cosi * su
            fv = t * dphi * sv
            lvl = _mip(fh if fh > fv else fv, nlev[m])
            off = levels[m, lvl, 0]
            tw = levels[m, lvl, 1]
            th = levels[m, lvl, 2]
            scv = scales[m, lvl, 1]
            iu = int(math.floor((hit_u[k] * su + ou) * scales[m, lvl, 0]))
            if fit:
                iu = 0 if iu < 0 else (tw - 1 if iu > tw - 1 else iu)
            else:
                iu &= tw - 1
            f = 1.0 - math.exp(-t * foginv) if foginv > 0.0 else 0.0
            g = hit_sh[k] * (1.0 - f)
            # texture row = floor(v0 + dv tan(phi)): (z sv + ov) scale with z = hc + t tan(phi)
            v0 = (hc * sv + ov) * scv
            dv = t * sv * scv
            base = off + iu * th          # textures are stored column-major (up the wall)
            for r in range(r0, r1):
                if painted[r]:
                    continue
                iv = int(math.floor(v0 + dv * tan_rows[r]))
                if fit:
                    iv = 0 if iv < 0 else (th - 1 if iv > th - 1 else iv)
                else:
                    iv &= th - 1
                idx = np.uint64(base + iv)
                if C == 1:          # one or three channels, written without an inner loop
                    out[r, j, 0] = atlas[idx, 0] * g + fog_col[0] * f
                else:
                    out[r, j, 0] = atlas[idx, 0] * g + fog_col[0] * f
                    out[r, j, 1] = atlas[idx, 1] * g + fog_col[1] * f
                    out[r, j, 2] = atlas[idx, 2] * g + fog_col[2] * f
                painted[r] = True
                left -= 1
            if left == 0:
                break


def render_reference(px, py, hc, theta0, dalpha, dphi, tan_rows, bg_i, bg_d, sky_rows, seg, circ,
                     levels, scales, nlev, atlas, env, fog_col, skyline_tan, skyline_col, out):
    """Plain-numpy reference of :func:`render_kernel` (same arguments), vectorised
    over columns, rows and hits. For tests: it builds (W, H, hits) arrays."""
    H, W, C = out.shape
    a = theta0 - np.arange(W) * dalpha
    dx, dy = np.cos(a)[:, None], np.sin(a)[:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        x0, y0 = seg[:, 0][None], seg[:, 1][None]
        ex, ey = seg[:, 2][None] - x0, seg[:, 3][None] - y0
        den = dx * ey - dy * ex
        wx, wy = x0 - px, y0 - py
        ts = (wx * ey - wy * ex) / den
        us = (wx * dy - wy * dx) / den
        ok = (den != 0) & (ts > TMIN) & (us >= 0) & (us <= 1)
        ts = np.where(ok, ts, np.inf)
        ln = seg[:, SLEN][None]
        s_u = us * ln
        s_sh = np.where(den > 0, seg[:, SSHL][None], seg[:, SSHR][None])
        s_cos = np.abs(den) / ln
        # cylinders
        cx, cy, r = circ[:, 0][None] - px, circ[:, 1][None] - py, circ[:, CCR][None]
        tc = cx * dx + cy * dy
        d2 = cx * cx + cy * cy - tc * tc
        inside = d2 < r * r
        dt = np.sqrt(np.where(inside, r * r - d2, 0.0))
        tcirc = tc - dt
        tcirc = np.where(tcirc <= TMIN, tc + dt, tcirc)
        tcirc = np.where(inside & (tcirc > TMIN), tcirc, np.inf)
        hx, hy = tcirc * dx - cx, tcirc * dy - cy
        nx, ny = hx / r, hy / r
        c_u = (np.arctan2(hy, hx) + np.pi) * r
        amb, lx, ly = env[E_AMB], env[E_LX], env[E_LY]
        c_sh = amb + (1 - amb) * (0.5 + 0.5 * (nx * lx + ny * ly))
        c_cos = np.abs(nx * dx + ny * dy)
    ns, nc = seg.shape[0], circ.shape[0]

    def per_hit(col_s, col_c):
        return np.concatenate([np.broadcast_to(seg[:, col_s][None], (W, ns)),
                               np.broadcast_to(circ[:, col_c][None], (W, nc))], axis=1)

    T = np.concatenate([ts, tcirc], axis=1)
    attrs = {"zb": per_hit(SZB, CZB), "zt": per_hit(SZT, CZT), "m": per_hit(SMAT, CMAT),
             "su": per_hit(SSU, CSU), "sv": per_hit(SSV, CSV), "ou": per_hit(SOU, COU),
             "ov": per_hit(SOV, COV), "fit": per_hit(SFIT, CFIT),
             "u": np.concatenate([s_u, c_u], axis=1), "sh": np.concatenate([s_sh, c_sh], axis=1),
             "cos": np.concatenate([s_cos, c_cos], axis=1)}
    order = np.argsort(T, axis=1, kind="stable")[:, :MAX_HITS]
    T = np.take_along_axis(T, order, axis=1)
    attrs = {k: np.take_along_axis(v, order, axis=1) for k, v in attrs.items()}
    m = attrs["m"].astype(np.int64)
    finite = np.isfinite(T)
    Tz = np.where(finite, T, 0.0)
    with np.errstate(invalid="ignore"):
        cosi = np.maximum(np.nan_to_num(attrs["cos"]), MIN_COS)
    fh = Tz * dalpha / cosi * attrs["su"]
    fv = Tz * dphi * attrs["sv"]
    fp = np.where(finite, np.maximum(fh, fv), 0.0)      # misses: any level, masked below
    attrs["u"] = np.where(finite, attrs["u"], 0.0)
    with np.errstate(divide="ignore"):
        lvl = np.where(fp <= 1.0, 0, np.floor(np.log2(np.maximum(fp, 1.0)) + 0.5)).astype(np.int64)
    lvl = np.minimum(lvl, nlev[m] - 1)
    off, tw, th = levels[m, lvl, 0], levels[m, lvl, 1], levels[m, lvl, 2]
    iu = np.floor((attrs["u"] * attrs["su"] + attrs["ou"]) * scales[m, lvl, 0]).astype(np.int64)
    fit = attrs["fit"] > 0.5
    iu = np.where(fit, np.clip(iu, 0, tw - 1), iu & (tw - 1))
    foginv = env[E_FOGINV]
    f = 1.0 - np.exp(-Tz * foginv) if foginv > 0 else np.zeros_like(Tz)
    # (W, H, K): which hits cover which rows; the first (nearest) wins
    z = hc + Tz[:, None, :] * tan_rows[None, :, None]
    cov = finite[:, None, :] & (z <= attrs["zt"][:, None, :]) & (z >= attrs["zb"][:, None, :])
    covered = cov.any(axis=2)
    first = cov.argmax(axis=2)

    def g(arr):
        return np.take_along_axis(arr, first, axis=1)

    scv = scales[m, lvl, 1]
    v0 = (hc * attrs["sv"] + attrs["ov"]) * scv
    dv = Tz * attrs["sv"] * scv
    iv = np.floor(g(v0) + g(dv) * tan_rows[None, :]).astype(np.int64)
    gth = g(th)
    iv = np.where(g(fit), np.clip(iv, 0, gth - 1), iv & (gth - 1))
    idx = g(off) + g(iu) * gth + iv
    idx = np.where(covered, idx, 0)
    ff = g(f)[:, :, None]
    wall = atlas[idx] * (g(attrs["sh"])[:, :, None] * (1.0 - ff)) + fog_col[None, None, :] * ff   # (W, H, C)
    # background: a textured plane (floor / ceiling) or the sky, per row
    tr = tan_rows[None, :]
    plane = np.broadcast_to(bg_i[:, 0][None, :] == 0, (W, H))
    with np.errstate(invalid="ignore", over="ignore"):
        xs = px + bg_d[:, 0][None, :] * dx
        ys = py + bg_d[:, 0][None, :] * dy
        iu_ = np.floor(xs * bg_d[:, 1][None, :]).astype(np.int64) & (bg_i[:, 2][None, :] - 1)
        iv_ = np.floor(ys * bg_d[:, 2][None, :]).astype(np.int64) & (bg_i[:, 3][None, :] - 1)
    pidx = np.where(plane, bg_i[:, 1][None, :] + iu_ * bg_i[:, 3][None, :] + iv_, 0)
    fr = bg_d[:, 3][None, :, None]
    flo = atlas[pidx] * (1.0 - fr) + fog_col[None, None, :] * fr
    nb = skyline_tan.shape[0]
    aw = a - TWO_PI * np.floor(a / TWO_PI)
    b = np.minimum((aw / TWO_PI * nb).astype(np.int64), nb - 1)
    sky = np.broadcast_to(sky_rows[None, :, :], (W, H, C)).copy()
    if skyline_tan[0] > -0.5:
        sl = (tr >= 0) & (tr < skyline_tan[b][:, None])
        sky[sl] = skyline_col
    bg = np.where(plane[:, :, None], flo, sky)
    res = np.where(covered[:, :, None], wall, bg)
    out[...] = res.transpose(1, 0, 2)
    return out


class Renderer:
    """Renders panoramas of one scene at a fixed size. Owns its per-row tables and
    its copy of the cylinders (the moving distractors), so renderers of the same
    scene can run in parallel threads."""

    def __init__(self, scene: Scene, width: int, height: int, elevation_range=(-30.0, 30.0),
                 projection: str = "equirectangular", camera_height: float | None = None):
        if projection not in PROJECTIONS:
            raise ValueError(f"projection must be one of {PROJECTIONS}, got {projection!r}")
        lo, hi = float(elevation_range[0]), float(elevation_range[1])
        if not (-89.0 <= lo < hi <= 89.0):
            raise ValueError(f"elevation range must satisfy -89 <= low < high <= 89 degrees, got {[lo, hi]}")
        self.scene = scene
        self.width, self.height = int(width), int(height)
        self.channels = scene.channels
        self.camera_height = float(camera_height if camera_height is not None else scene.world.camera_height)
        H = self.height
        plo, phi = math.radians(lo), math.radians(hi)
        if projection == "equirectangular":
            elev = phi - (np.arange(H) + 0.5) * (phi - plo) / H
            tan_rows = np.tan(elev)
        else:
            tlo, thi = math.tan(plo), math.tan(phi)
            tan_rows = thi - (np.arange(H) + 0.5) * (thi - tlo) / H
            elev = np.arctan(tan_rows)
        self.elevation = elev.astype(np.float64)             # (H,) radians, row 0 = top
        self.tan_rows = np.ascontiguousarray(tan_rows, np.float64)
        self.dalpha = TWO_PI / self.width
        self.dphi = (phi - plo) / H
        self._row_tables()
        self.circ = np.ascontiguousarray(np.vstack([scene.geometry.circ, scene.distractor_base]))
        self.n_static = scene.geometry.circ.shape[0]
        self.distractors = list(scene.distractors)
        self._paths = DistractorPaths(self.distractors)

    def _row_tables(self):
        """What each row sees when no solid covers it: the floor (below the
        horizon), the ceiling (above it, indoors) or the sky; for the planes their
        distance, mip level (from the pixel footprint on the plane: radial
        t·dφ/sin φ and tangential t·dα), texel scales and fog."""
        s, env, hc = self.scene, self.scene.env, self.camera_height
        tr = self.tan_rows
        H = len(tr)
        sin_e = np.maximum(np.abs(np.sin(self.elevation)), 1e-6)
        foginv = env[E_FOGINV]
        bg_i = np.zeros((H, 4), np.int64)
        bg_d = np.zeros((H, 4), np.float64)
        bg_i[:, 0] = 1                                    # sky unless a plane is seen
        planes = [(tr < 0, hc, env[E_FLOOR_MAT], env[E_FLOOR_SU], env[E_FLOOR_SV])]
        if env[E_CEIL_ON] > 0.5:
            planes.append((tr >= 0, env[E_CEIL_H] - hc, env[E_CEIL_MAT], env[E_CEIL_SU], env[E_CEIL_SV]))
        for mask, height, mat, su, sv in planes:
            mat = int(mat)
            t = height / np.abs(tr[mask])
            fp = np.maximum(t * self.dphi / sin_e[mask], t * self.dalpha) * max(su, sv)
            lvl = np.where(fp <= 1.0, 0, np.floor(np.log2(np.maximum(fp, 1.0)) + 0.5)).astype(np.int64)
            lvl = np.minimum(lvl, s.nlev[mat] - 1)
            bg_i[mask, 0] = 0
            bg_i[mask, 1:] = s.levels[mat, lvl]
            bg_d[mask, 0] = t
            bg_d[mask, 1] = su * s.scales[mat, lvl, 0]
            bg_d[mask, 2] = sv * s.scales[mat, lvl, 1]
            bg_d[mask, 3] = (1.0 - np.exp(-t * foginv)) if foginv > 0 else 0.0
        self.bg_i, self.bg_d = bg_i, bg_d
        # sky: horizon colour blending to the zenith colour with elevation
        k = np.clip(self.elevation / (math.pi / 2), 0.0, 1.0) ** 0.6
        self.sky_rows = np.ascontiguousarray(
            (s.sky_horizon[None, :] + (s.sky_zenith - s.sky_horizon)[None, :] * k[:, None]).astype(np.float32))

    # -------------------------------------------------------------- distractors
    def add_distractors(self, rows: np.ndarray, distractors) -> None:
        """Append moving cylinders (rows built by :func:`distractor_rows`)."""
        self.circ = np.ascontiguousarray(np.vstack([self.circ, rows]))
        self.distractors += list(distractors)
        self._paths = DistractorPaths(self.distractors)

    def set_time(self, t: float, enabled: bool = True) -> None:
        """Move the distractors to where they are at ``t`` seconds (or away)."""
        if not self.distractors:
            return
        n0 = self.n_static
        if enabled:
            pos = self._paths.positions(t)
            self.circ[n0:, _CX] = pos[:, 0]
            self.circ[n0:, _CY] = pos[:, 1]
            self.circ[n0:, CZT] = np.abs(self.circ[n0:, CZT])
        else:   # a disabled distractor gets a negative top: it covers no row
            self.circ[n0:, CZT] = -np.abs(self.circ[n0:, CZT])

    # ------------------------------------------------------------------ render
    def args(self, x: float, y: float, theta0: float, out3: np.ndarray) -> tuple:
        s = self.scene
        return (float(x), float(y), self.camera_height, float(theta0), self.dalpha, self.dphi, self.tan_rows,
                self.bg_i, self.bg_d, self.sky_rows, s.geometry.seg, self.circ, s.levels, s.scales, s.nlev,
                s.atlas, s.env, s.fog_colour, s.skyline_tan, s.skyline_colour, out3)

    def new_image(self) -> np.ndarray:
        shape = (self.height, self.width) + ((3,) if self.channels == 3 else ())
        return np.zeros(shape, np.float32)

    def render(self, x: float, y: float, theta0: float, out: np.ndarray | None = None,
               reference: bool = False, exhaustive: bool = False) -> np.ndarray:
        """The panorama at (x, y) whose column 0 looks at world azimuth ``theta0``
        (radians): (H, W) grey or (H, W, 3) RGB float32, written into ``out``.
        ``reference``: the plain-numpy renderer; ``exhaustive``: the kernel without
        its culling (the same image bit for bit, slower; for tests and timing)."""
        if out is None:
            out = self.new_image()
        out3 = out.reshape(self.height, self.width, self.channels)
        if reference:
            render_reference(*self.args(x, y, theta0, out3))
        else:
            render_kernel(*self.args(x, y, theta0, out3), not exhaustive)
        return out

    def column_azimuths(self, theta0: float) -> np.ndarray:
        """World azimuth of each column, in [0, 2π)."""
        return np.mod(theta0 - np.arange(self.width) * self.dalpha, TWO_PI)


# ------------------------------------------------------------------ camera model
def apply_camera(img: np.ndarray, illumination: float, gain: float, photons: float, read_noise: float,
                 bits: int, rng: np.random.Generator) -> None:
    """Low-light camera, in place: radiance ``L = illumination · img``; with
    ``photons > 0`` photo-electrons ``N ~ Poisson(photons · L)`` (shot noise),
    plus read noise ``N(0, read_noise)`` (in full-scale units); output
    ``clip(gain · (N / photons + read noise), 0, 1)``, quantised to ``bits`` bits
    when ``bits > 0``."""
    if illumination != 1.0:
        img *= np.float32(illumination)
    if photons > 0:
        np.clip(img, 0.0, None, out=img)
        img[...] = rng.poisson(img * photons).astype(np.float32) / np.float32(photons)
    if read_noise > 0:
        img += (read_noise * rng.standard_normal(img.shape)).astype(np.float32)
    if gain != 1.0:
        img *= np.float32(gain)
    np.clip(img, 0.0, 1.0, out=img)
    if bits > 0:
        q = np.float32((1 << bits) - 1)
        np.multiply(img, q, out=img)
        np.rint(img, out=img)
        img /= q


def occlusion_columns(azimuth: np.ndarray, start_deg: float, end_deg: float) -> np.ndarray:
    """Boolean mask of the columns whose azimuth (radians, same frame as the
    interval) lies in the counter-clockwise interval [start_deg, end_deg); an
    azimuth within 1e-9 rad of a bound counts as on it (rounding-proof)."""
    a0 = math.radians(start_deg) % TWO_PI
    span = (math.radians(end_deg) - math.radians(start_deg)) % TWO_PI
    if span == 0 and end_deg != start_deg:
        span = TWO_PI
    return np.mod(azimuth - a0 + 1e-9, TWO_PI) < span


__all__ = ["Renderer", "render_kernel", "cull_solids", "render_reference",
           "apply_camera", "occlusion_columns",
           "PROJECTIONS", "TMIN", "MAX_HITS"]
