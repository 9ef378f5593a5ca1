"""Ph θ / Ph φ: azimuth and elevation of the current focus point on rings of
direction cells (LPMP's *where*)."""
from __future__ import annotations

import math

import numpy as np

from neurosim import Constraint, Group, Input, Output, Param, Port, register_group

from .kernels import preferred_directions, ring_kernel


@register_group("place.ph")
class DirectionCells(Group):
    """Ph^θ / Ph^φ — direction cells with a lateral diffusion around the current direction.

        θ_i(t) = g^ρ( ‖2π i / N − θ(t)‖ )          (ring, wrap-around)
        g^ρ(Δ) = [1 − Δ / (ρπ)]⁺                    (``diffusion: linear``)
        g^ρ(Δ) = exp(−Δ² / 2σ²),  σ = ρπ / (2√(2 ln 2))   (``diffusion: gaussian``: same half-height width ρπ/2)

    ``../shared/papers/000_561db3bc90fe481a.txt`` sect. 2.1 (θ_i, φ_i, g^ρ) and
    Tab. 1 (ρ1 = 0.33 linear for the azimuth, ρ2 = 8 or ∞ for the elevation;
    Fig. 12: ρ1 = 0.2, ρ2 = 1, Gaussian); sect. 3 (90 neurons for 360° of
    azimuth, 15 for 60° of elevation). Preferred directions: a ring over
    ``range`` (default 0…360°) is lo + (hi − lo)·i/N with wrap-around distances
    (the azimuth); without ``wrap``, N points from lo to hi inclusive and plain
    distances (the elevation, e.g. range [−30, 30]). ρ = null (∞) gives g = 1:
    the direction is ignored. The paper's Gaussian width is not given; we choose
    the one whose half-height width equals the linear profile's.

    Input ``direction``: one direction (1,) [rad] → (N,), or a batch (P,) → (P, N).
    The ``valid`` modulation (the focus point exists) silences the group when ≤ 0.

    Params: ``rho`` ρ (units of π rad); ``diffusion``; ``range`` [deg]; ``wrap``.
    """

    params = {
        "rho": Param(0.33, float, low=0, open_low=True, nullable=True,
                     doc="extent ρ of the lateral diffusion, in units of π rad (null: ∞, flat)"),
        "diffusion": Param("linear", str, choices=("linear", "gaussian"), doc="diffusion profile g^ρ"),
        "range": Param([0.0, 360.0], list, item=float, length=2, unit="deg",
                       doc="directions covered by the neurons [lo, hi]"),
        "wrap": Param(True, bool, doc="a ring (azimuth): distances wrap around the range"),
    }
    roles = {
        "direction": Input(required=True, ndim=1, dtype="number",
                           doc="current direction θ(t) (1,) [rad], or a batch of directions (P,)"),
        "valid": Input(topologies=("modulation",), doc="≤ 0: no focus point (the group is silent)"),
    }
    outputs = {
        "out": Output("θ_i, the direction cells (N,), or (P, N) for a batch of directions", np.float32),
        "preferred": Output("preferred direction of each neuron [rad]", np.float32),
        "peak": Output("neuron nearest to each direction (the learned afferent; −1: silent)", np.int64),
    }
    default_size = 90
    constraints = (Constraint(("range",), lambda p: p.range[1] > p.range[0], "range {range} must have lo < hi"),)

    def setup(self, inputs):
        lo, hi = (math.radians(v) for v in self.p.range)
        n = self.n
        self._lo, self._hi = lo, hi
        self._pref = preferred_directions(n, lo, hi, self.p.wrap)
        shape = inputs["direction"][0].shape
        self._batch = shape is not None and int(np.prod(shape)) > 1
        p_n = int(np.prod(shape)) if self._batch else 1
        self._d = np.zeros(p_n, np.float64)
        self._rows = (p_n, n)
        rho = self.p.rho
        self._rho = -1.0 if rho is None or not math.isfinite(rho) else float(rho)
        if self._batch:
            out_shape = (int(np.prod(shape)), n)
        else:
            out_shape = (n,)
        self.shape = out_shape
        return {"out": Port(out_shape), "preferred": Port((n,), np.float32),
                "peak": Port((int(np.prod(shape)) if self._batch else 1,), np.int64)}

    def init(self):
        self.out["preferred"][:] = self._pref
        # the output seen as (P, N) rows, written by the kernel in place (no copy per step)
        self._out2d = self.out["out"].reshape(self._rows)
        self._peak = self.out["peak"]
        self._period = self._hi - self._lo
        self._gaussian = self.p.diffusion == "gaussian"
        self._has_valid = self.has_input("valid")

    def step(self):
        if self._has_valid and self.modulation("valid", 1.0) <= 0.0:
            self._out2d[...] = 0.0
            self._peak[:] = -1
            return
        self._d[:] = self.x("direction").reshape(-1)
        # also the neuron whose preferred direction is the nearest (the learned afferent, sect. 3)
        ring_kernel(self._pref, self._d, self._period, self.p.wrap, self._rho, self._gaussian,
                    self._out2d, self._peak)

    @classmethod
    def example_inputs(cls, params, rng):
        return {"direction": [np.array([rng.uniform(0, 2 * np.pi)], np.float32)]}
