"""Numba kernels behind the engine's link helpers (``nogil`` so that groups of one
generation can run them on parallel threads)."""
from __future__ import annotations

import numpy as np
from numba import njit


@njit(nogil=True, cache=True, fastmath={"reassoc"})
def all_finite(a):
    # x·0 is 0 for finite x and NaN for NaN/±inf; "reassoc" (and only it) lets the
    # sum vectorise while keeping IEEE NaN semantics.
    s = a.dtype.type(0.0)
    for i in range(a.size):
        s += a[i] * a.dtype.type(0.0)
    return s == 0.0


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
