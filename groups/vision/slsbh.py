"""sLSBH: sparse locality-sensitive binary hashing, the binarisation in front of
the minicolumn network (``../shared/papers/003_f315cfbc06222fac.txt`` section
III: "The image is encoded with a deep neural network like NetVLAD and
binarized with sparse locality sensitive binary hashing (sLSBH) [2]";
[2] = Neubert, Schubert, Protzel, "A neurologically inspired sequence
processing model for mobile robot place recognition", RA-L 4(4), 2019).

y = P·x̂,  P ∈ R^{m×d} with Gaussian rows of unit norm (fixed seed)
code = [ 1{y_j among the round(σm) largest}, 1{y_j among the round(σm) smallest} ] ∈ {0,1}^{2m}

with σ = 0.25, so exactly 2·round(σm) of the 2m bits are set. Nearby
descriptors project to nearby y and share most of their extreme dimensions:
the overlap of two codes falls as the angle between the descriptors grows.
"""
from __future__ import annotations

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group
from neurosim.kernels import dot_f32


#: Largest projection matrix built (float32 entries): 1 GiB.
_MAX_PROJECTION = 2 ** 28


def projection_matrix(m: int, d: int, seed: int) -> np.ndarray:
    """The m×d Gaussian random projection with unit-norm rows (float32), the same
    for a given (m, d, seed) on every machine (numpy's PCG64 stream)."""
    rng = np.random.Generator(np.random.PCG64(seed))
    P = rng.standard_normal((m, d))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    return P.astype(np.float32)


def n_active(m: int, fraction: float) -> int:
    """Bits set in each half of the code: round(fraction·m), at least 1."""
    return max(1, int(round(fraction * m)))


@njit(nogil=True, cache=True)
def sparsify_kernel(y, k, out):
    """out[:m] = top-k of y, out[m:] = bottom-k of y (bool, length 2m). Ties are
    broken by index through a stable sort (an all-equal y — a blank image —
    still gives exactly k + k bits)."""
    m = y.shape[0]
    order = np.argsort(y, kind="mergesort")       # ascending, stable
    for j in range(2 * m):
        out[j] = False
    for r in range(k):
        out[m + order[r]] = True                  # the k smallest
        out[order[m - 1 - r]] = True              # the k largest
    return out


def sparsify_reference(y, k):
    y = np.asarray(y)
    m = y.size
    order = np.argsort(y, kind="stable")
    code = np.zeros(2 * m, bool)
    code[order[m - k:]] = True
    code[m + order[:k]] = True
    return code


@njit(nogil=True, cache=True)
def project_kernel(P, x, y):
    """y = P·x (float32). A numba loop rather than BLAS: as fast as one BLAS thread
    here, and it never oversubscribes the cores when groups run on worker
    threads (multi-threaded OpenBLAS gemv took 16 ms instead of 0.4 on a loaded
    2-core machine). Each dot product is :func:`neurosim.kernels.dot_f32` (SIMD,
    in an order fixed by the code, no fastmath), so y — and the code, a ranking
    of y — has the same bits in every process."""
    m = P.shape[0]
    for i in range(m):
        y[i] = dot_f32(x, P[i])


def prepare_descriptor(x: np.ndarray, center: bool, out: np.ndarray) -> np.ndarray:
    """x̂: the flattened descriptor, minus its mean when ``center`` (so that the
    projection sees the descriptor's pattern, not its overall level), over its norm."""
    np.copyto(out, x.reshape(-1), casting="unsafe")
    if center:
        out -= out.mean(dtype=np.float64)
    nrm = float(np.linalg.norm(out))
    if nrm > 0:
        out *= np.float32(1.0 / nrm)
    return out


def slsbh_reference(x, P, k, center=True):
    """Whole chain in plain numpy (float64), one descriptor."""
    v = np.asarray(x, np.float64).reshape(-1)
    if center:
        v = v - v.mean()
    nrm = np.linalg.norm(v)
    if nrm > 0:
        v = v / nrm
    return sparsify_reference(np.asarray(P, np.float64) @ v, k)


@register_group("vision.slsbh")
class SLSBH(Group):
    """sLSBH binarisation of any descriptor (minicolumn network input).

    y = P·x̂ (P: m×d Gaussian, unit rows, fixed ``seed``; x̂ = (x − mean x)/‖x − mean x‖)
    b_j = 1 if y_j is among the round(σm) largest, b_{m+j} = 1 if among the round(σm) smallest

    ``../shared/papers/003_f315cfbc06222fac.txt`` section III (sLSBH of [2], Neubert
    et al. 2019), σ = 25 %. The descriptor is pluggable: a raw downsampled
    image, gist profiles, a template, or a CNN descriptor from a plugin group.
    Choices: the projection rows are normalised (every dimension of y on the
    same scale before ranking); each descriptor is centred and normalised on
    its own (the paper's pipeline standardises over a database, which an
    online network does not have; ``center: false`` keeps the raw vector).
    m = 1024 is our default, not a value from the paper. With ``batch``, each
    row of a (n, d) input is coded separately (e.g. one code per local view).
    """

    params = {
        "m": Param(1024, int, low=1, doc="projection dimensions m (the code has 2m bits)"),
        "fraction": Param(0.25, float, low=0, high=0.5, open_low=True,
                          doc="share σ of the dimensions kept at each extreme"),
        "seed": Param(0, int, low=0, doc="seed of the projection (fixed: codes comparable across runs)"),
        "center": Param(True, bool, doc="subtract each descriptor's mean before projecting"),
        "batch": Param(False, bool, doc="code each row of a (n, d) input separately"),
    }
    roles = {"descriptor": Input(required=True, dtype="number",
                                 doc="any descriptor array (flattened), or (n, d) rows with batch")}
    outputs = {"out": Output("sparse binary code (2m bits, 2·round(σm) set)", np.bool_)}
    main_output = "out"

    def setup(self, inputs):
        shape = inputs["descriptor"][0].shape
        what = f"group '{self.name}' (vision.slsbh)"
        if self.p.batch:
            if len(shape) != 2:
                raise BuildError(f"{what}: batch needs a (n, d) descriptor input, got shape {shape}")
            n_rows, d = shape
        else:
            n_rows, d = None, int(np.prod(shape))
        if d < 2:
            raise BuildError(f"{what}: the descriptor has {d} value(s); sLSBH needs at least 2")
        m = self.p.m
        if m * d > _MAX_PROJECTION:
            raise BuildError(f"{what}: a {m}×{d} projection would take {m * d * 4 / 2**30:.1f} GiB; "
                             f"downsample the descriptor or lower m")
        self._k = n_active(m, self.p.fraction)
        self._P = projection_matrix(m, d, self.p.seed)
        self._x = np.zeros(d, np.float32)
        self._y = np.zeros(m, np.float32)
        self.shape = (2 * m,) if n_rows is None else (n_rows, 2 * m)
        return {"out": Port(self.shape, np.bool_)}

    def step(self):
        x = self.x("descriptor")
        out = self.out["out"]
        if self.p.batch:
            for r in range(x.shape[0]):            # rows are few (local views); each is BLAS + a sort
                self._code(x[r], out[r])
        else:
            self._code(x, out)

    def _code(self, x, out):
        v = prepare_descriptor(x, self.p.center, self._x)
        project_kernel(self._P, v, self._y)
        sparsify_kernel(self._y, self._k, out)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"descriptor": [rng.random(256, dtype=np.float32)]}


__all__ = ["SLSBH", "projection_matrix", "n_active", "project_kernel", "sparsify_kernel", "sparsify_reference",
           "prepare_descriptor", "slsbh_reference"]
