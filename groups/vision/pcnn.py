"""PCNN time matrix: the simplified pulse-coupled neural network of the PCNN–CANN
paper (``../shared/papers/004_2e60a4223700f367.txt``, eqs. 3–8, Algorithm 1).

One neuron per pixel, fed by the pixel's stimulus S and linked to its 8
neighbours through the 3×3 kernel W. Run with the single-pass stopping
condition, the network gives each pixel the iteration T at which it first
fires; brighter pixels fire first, so the paper inverts T to get the visual
template (bright = large). The paper's parameter values (experiments
section: g = 0.9811, q = 2e10, f = 0.75·exp(−S²/0.16) + 0.05,
W = [[.7 1 .7] [1 0 1] [.7 1 .7]]) are exactly those of the feature-linking model
(Zhan et al., "Feature-linking model for image enhancement", Neural Computation
28(6), 2016), so we take from that model what the paper leaves open: the
min–max normalised stimulus plus 1/255 and H(0) ≈ 1.

Robustness to low light comes from two things: the stimulus is the min–max
normalised image, so a global darkening only changes the noise (tested: the
time matrix of a frame darkened ten times with noise is nearly the original's,
and it is not without the normalisation), and f is large for dark pixels, whose
membrane potential integrates up to S/(1−f) ≈ 5·S, brightening the shadows
(the Weber–Fechner-like log relation of eq. 8).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group

#: The paper's linking kernel W (row-major 3×3, centre excluded by its 0).
PAPER_W = [0.7, 1.0, 0.7, 1.0, 0.0, 1.0, 0.7, 1.0, 0.7]


# ----------------------------------------------------------------- kernel
@njit(nogil=True, cache=True)
def pcnn_time_matrix_kernel(S, f, w, g, q, eps, h0, n_max, T, U, H, Y, L, idx):
    """Iterate eqs. 3–5 on the stimulus ``S`` (H×W float32) until every neuron
    has fired once (single pass) or ``n_max`` iterations; write the first-spike
    time in ``T`` (int32, ``n_max + 1`` for neurons that never fired).

    ``U, H, L`` (float32) and ``Y`` (uint8) are work arrays of S's shape,
    ``idx`` an int64 array of S's size (the neurons that fired last iteration:
    the linking term is scattered from them, since spikes are sparse).
    Returns the number of iterations run."""
    hh, ww = S.shape
    n_pix = hh * ww
    # flat views: the per-neuron update is one branch-free loop LLVM can vectorise
    s_ = S.ravel()
    f_ = f.ravel()
    u_ = U.ravel()
    h_ = H.ravel()
    y_ = Y.ravel()
    l_ = L.ravel()
    t_ = T.ravel()
    for p in range(n_pix):
        u_[p] = 0.0
        h_[p] = h0
        y_[p] = 0
        l_[p] = 0.0
        t_[p] = n_max + 1
    n_prev = 0          # neurons with Y(n-1) = 1, listed in idx[:n_prev]
    n_fired = 0         # neurons that have fired at least once
    n_run = 0
    for n in range(1, n_max + 1):
        n_run = n
        # L = sum_kl W_kl Y_kl(n-1): scattered from each neuron that fired at n-1
        # (spikes are sparse, so this costs 9 adds per spike, not 9 per pixel)
        for k in range(n_prev):
            p = idx[k]
            ci = np.int64(np.uint64(p) // np.uint64(ww))   # p ≥ 0: unsigned division, no floor fix-up
            cj = p - ci * ww
            for di in range(-1, 2):
                ii = ci + di
                if ii < 0 or ii >= hh:
                    continue
                for dj in range(-1, 2):
                    jj = cj + dj
                    if jj < 0 or jj >= ww:
                        continue
                    # the neighbour (ii, jj) sees the firing neuron at offset (-di, -dj)
                    l_[np.uint64(ii * ww + jj)] += w[np.uint64((1 - di) * 3 + (1 - dj))]   # uint64: numba tests signed indices for wrap-around
        for p in range(n_pix):
            s = s_[p]
            u = f_[p] * u_[p] + s * l_[p] + s          # eq. 3
            u_[p] = u
            h = g * h_[p] + q * y_[p] - eps            # eq. 5 (Y(n-1))
            h_[p] = h
            l_[p] = 0.0
            y_[p] = u > h                              # eq. 4
        n_prev = 0
        for p in range(n_pix):
            if y_[p]:
                idx[n_prev] = p
                n_prev += 1
                if t_[p] > n_max:                      # time of the first spike
                    t_[p] = n
                    n_fired += 1
        if n_fired == n_pix:                           # single-pass stopping
            break
    return n_run


def pcnn_time_matrix_reference(S, f, w, g, q, eps, h0, n_max):
    """Plain-numpy eqs. 3–5 with dense arrays (the test oracle of the kernel).
    Returns ``(T, iterations)``."""
    S = np.asarray(S, np.float32)
    f = np.asarray(f, np.float32)
    W = np.asarray(w, np.float32).reshape(3, 3)
    g, q, eps = np.float32(g), np.float32(q), np.float32(eps)
    U = np.zeros_like(S)
    H = np.full_like(S, np.float32(h0))
    Y = np.zeros(S.shape, np.float32)
    T = np.full(S.shape, n_max + 1, np.int32)
    n_run = 0
    for n in range(1, n_max + 1):
        n_run = n
        # zero-padded 3×3 correlation of Y(n-1) with W (W is symmetric anyway)
        P = np.pad(Y, 1)
        L = np.zeros_like(S)
        for di in range(3):
            for dj in range(3):
                if W[di, dj] != 0:
                    L += W[di, dj] * P[di:di + S.shape[0], dj:dj + S.shape[1]]
        U = f * U + S * L + S
        H = g * H + q * Y - eps
        fire = U > H
        Y = fire.astype(np.float32)
        T[fire & (T > n_max)] = n
        if (T <= n_max).all():
            break
    return T, n_run


def auto_epsilon(g: float, h0: float, n_max: int) -> float:
    """The threshold offset ε for which the threshold of a silent neuron,
    H(n) = gⁿ·H(0) − ε·(1 − gⁿ)/(1 − g), reaches 0 at n = n_max: every neuron
    with a positive stimulus then fires within n_max iterations, i.e. the
    single pass completes inside the iteration budget."""
    gn = g ** n_max
    return (1.0 - g) * gn * h0 / (1.0 - gn)


def stimulus(image: np.ndarray, normalise: str, offset: float, out: np.ndarray) -> np.ndarray:
    """S from a grey image: min–max normalised to [0, 1] (``"minmax"``), or taken
    as it is (``"none"``; uint8 is scaled by 1/255), plus ``offset`` so that no
    stimulus is exactly 0. Written into ``out`` (float32)."""
    img = image
    if img.ndim == 3:
        img = img.mean(axis=2)
    if normalise == "minmax":
        lo = float(img.min())
        hi = float(img.max())
        span = hi - lo
        if span > 0:
            np.subtract(img, lo, out=out, casting="unsafe")
            out *= np.float32(1.0 / span)
        else:
            out[...] = 0.0            # a uniform (e.g. black) frame: a uniform stimulus
    else:
        np.copyto(out, img, casting="unsafe")
        if image.dtype == np.uint8:
            out *= np.float32(1.0 / 255.0)
    out += np.float32(offset)
    return out


def decay_rate(S: np.ndarray, gain: float, width: float, floor: float, out: np.ndarray) -> np.ndarray:
    """The pixel-wise membrane decay f = gain·exp(−S²/width) + floor (paper: 0.75, 0.16, 0.05)."""
    np.square(S, out=out)
    out *= np.float32(-1.0 / width)
    np.exp(out, out=out)
    out *= np.float32(gain)
    out += np.float32(floor)
    return out


# ------------------------------------------------------------------ group
@register_group("vision.pcnn")
class PCNNTimeMatrix(Group):
    """PCNN time matrix (time to first spike), PCNN–CANN paper eqs. 3–8.

    U_ij(n) = f_ij·U_ij(n−1) + S_ij·Σ_kl W_kl·Y_kl(n−1) + S_ij            (3)
    Y_ij(n) = 1 if U_ij(n) > H_ij(n) else 0                                 (4)
    H_ij(n) = g·H_ij(n−1) + q·Y_ij(n−1) − ε                                 (5)
    T_ij = first n with Y_ij(n) = 1 ≈ log_g S_ij − log_g H_ij(0)            (6–8)

    Source: ``../shared/papers/004_2e60a4223700f367.txt`` ("PCNN-based visual
    processing", Algorithm 1, parameters of the experiments section). Choices
    where the paper is silent (documented and tested):

    - S is the min–max normalised grey image plus ``offset`` = 1/255, and
      H(0) = ``h0`` = 1, as in the feature-linking model the parameters come
      from (it adds a Laplacian of S to H(0); we use the plain constant). Then
      U(1) = S and H(1) = g − ε < 1 + offset, so only the brightest pixels fire
      at the first iteration, never all of them.
    - Single-pass stopping (iterate until every neuron has fired) with an
      iteration cap ``n_max``; neurons that never fired get T = n_max + 1.
    - ε: when null, :func:`auto_epsilon` — the silent threshold reaches 0 at
      n_max, so the single pass completes within the budget (with ε = 0 and
      g = 0.9811 the darkest pixels need ~200 iterations).
    - The inversion the paper asks for ("an inverse operation is necessary")
      is the output ``out`` = (n_max + 1 − T)/n_max ∈ [0, 1]: the first pixels
      to fire get 1, pixels that never fired 0. ``time`` is T itself.

    q is large so that a neuron fires once within any practical n_max; the
    kernel nevertheless simulates every neuron's H and Y (re-firing with a small
    q feeds the linking term as the equations say).
    """

    params = {
        "n_max": Param(50, int, low=1, high=100000, unit="iterations",
                       doc="iteration cap of the single pass (never-firing pixels get n_max + 1)"),
        "g": Param(0.9811, float, low=0, high=1, open_low=True, open_high=True,
                   doc="threshold decay factor g (eq. 5)"),
        "q": Param(2e10, float, low=0, doc="threshold magnitude coefficient q added after a spike (eq. 5)"),
        "epsilon": Param(None, float, nullable=True, low=0,
                         doc="threshold offset ε (eq. 5); null = reach 0 at n_max (see auto_epsilon)"),
        "h0": Param(1.0, float, low=0, open_low=True,
                    doc="initial threshold H(0), in units of the normalised stimulus"),
        "f_gain": Param(0.75, float, low=0, doc="f = f_gain·exp(−S²/f_width) + f_floor"),
        "f_width": Param(0.16, float, low=0, open_low=True, doc="f = f_gain·exp(−S²/f_width) + f_floor"),
        "f_floor": Param(0.05, float, low=0, doc="f = f_gain·exp(−S²/f_width) + f_floor"),
        "w": Param(PAPER_W, list, item=float, length=9,
                   doc="3×3 linking weights W, row-major (the centre is the neuron itself)"),
        "normalise": Param("minmax", str, choices=("minmax", "none"),
                           doc="stimulus S from the image: min–max to [0, 1], or as given ([0, 1]; uint8 / 255)"),
        "offset": Param(1.0 / 255.0, float, low=0, doc="added to S so that no stimulus is 0"),
    }
    roles = {"image": Input(required=True, ndim=(2, 3), dtype="number",
                            doc="grey image (H, W), uint8 or float; (H, W, 3) is averaged")}
    outputs = {
        "out": Output("inverted time matrix (n_max + 1 − T)/n_max ∈ [0, 1]: first to fire = 1, never = 0",
                      np.float32),
        "time": Output("time of first spike T (1 … n_max; n_max + 1 = never)", np.int32),
        "iterations": Output("iterations run (single-pass stop ≤ n_max)", np.int32),
    }
    main_output = "out"

    def setup(self, inputs):
        shape = inputs["image"][0].shape
        if shape is None or len(shape) not in (2, 3):
            raise BuildError(f"group '{self.name}' (vision.pcnn): the image must be (H, W) or (H, W, 3), "
                             f"got {shape}")
        h, w = shape[:2]
        self.shape = (h, w)
        p = self.p
        if p.f_gain + p.f_floor >= 1.0:
            raise BuildError(f"group '{self.name}' (vision.pcnn): f_gain + f_floor = "
                             f"{p.f_gain + p.f_floor} must be < 1 (f is a decay rate)")
        self.epsilon = auto_epsilon(p.g, p.h0, p.n_max) if p.epsilon is None else p.epsilon
        self._w = np.asarray(p.w, np.float32)
        self._S = np.zeros((h, w), np.float32)
        self._f = np.zeros((h, w), np.float32)
        self._U = np.zeros((h, w), np.float32)
        self._H = np.zeros((h, w), np.float32)
        self._L = np.zeros((h, w), np.float32)
        self._Y = np.zeros((h, w), np.uint8)
        self._idx = np.zeros(h * w, np.int64)
        return {"out": Port((h, w), np.float32), "time": Port((h, w), np.int32),
                "iterations": Port((1,), np.int32)}

    def step(self):
        p = self.p
        S = stimulus(self.x("image"), p.normalise, p.offset, self._S)
        f = decay_rate(S, p.f_gain, p.f_width, p.f_floor, self._f)
        T = self.out["time"]
        n = pcnn_time_matrix_kernel(S, f, self._w, np.float32(p.g), np.float32(p.q),
                                    np.float32(self.epsilon), np.float32(p.h0), p.n_max,
                                    T, self._U, self._H, self._Y, self._L, self._idx)
        self.out["iterations"][0] = n
        out = self.out["out"]
        np.subtract(p.n_max + 1, T, out=out, casting="unsafe")
        out *= np.float32(1.0 / p.n_max)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"image": [rng.random((32, 64), dtype=np.float32)]}


__all__ = ["PCNNTimeMatrix", "pcnn_time_matrix_kernel", "pcnn_time_matrix_reference",
           "auto_epsilon", "stimulus", "decay_rate", "PAPER_W"]
