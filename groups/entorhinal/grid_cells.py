"""``entorhinal.grid_cells``: the conjunctive grid-cell network (GCN) of
``../shared/papers/003_f315cfbc06222fac.txt`` section IV-B and V-A, as a group."""
from __future__ import annotations

import logging

import numpy as np

from neurosim import BuildError, Group, Input, Output, Param, Port, register_group

from .attractor import GridCellNetwork

log = logging.getLogger(__name__)


@register_group("entorhinal.grid_cells")
class GridCells(Group):
    """Grid-cell network: an (x, y, θ) continuous attractor with wrap-around.

    move(x′, y′, θ′): layer l (orientation φ_l = (l + f_θ)·360°/N_θ) shifts by
        (x′ cos φ_l − y′ sin φ_l, x′ sin φ_l + y′ cos φ_l) / cell size, then all layers by θ′ / (360°/N_θ);
        whole cells and layers, the remainders f carried (ours, below)
    injectEnergy(e, m): a_m ← a_m + e   (the ``energy`` role, e.g. eq. 3 of the minicolumns)
    runAttractorDynamics(): b = K_e ⊛ a;  a = [b − λ K_i ⊛ b]⁺;  a ← a/Σa;  a_c < 0.001 → 0;  a ← a/Σa
        no a_c ≥ 0.001 → a = δ_c*, c* = argmax a (ours);  a ≡ 0 → one packet at the anchor (ours)
    binary code (sec. V-A): I_GCN,m = 1 for the t_GCN % most active of the active cells (a_m > 0)

    ``../shared/papers/003_f315cfbc06222fac.txt`` section IV-B (100×100×18 cells of
    0.5 m × 0.5 m × 20°, σ_e = 0.001 cell, σ_i = (7, 7, 2.5) cells, cut-off 0.001)
    and V-A (t_GCN = 10 %). One step is move (the ``motion`` input) → injection →
    dynamics. The dynamics run on the sparse set of active cells (exact separable
    convolution on the grid of occupied coordinates) and fall back to a dense
    path when that would cost more than ``sparse_work`` multiply–adds: three
    1-D circular convolutions on float32 (``dense_method: separable``, the
    faster measured) or a float32 real FFT (``fft``). Kernels in
    :mod:`groups.entorhinal.attractor`.

    Choices (the paper is silent): the inhibition gain λ (default 1, both kernels
    normalised to sum 1); fractional shifts: the activity moves by whole cells
    and whole layers and the sub-cell remainders are carried — f_l (x, y) per
    layer, travelling with the layer when the layers shift, and f_θ for all
    layers, which also turns every layer's orientation — so cell (i, j, l)
    stands for (i + f_l,x, j + f_l,y) cells at orientation (l + f_θ) layers and
    ``pose`` integrates the odometry like dead reckoning of the same odometry,
    on any route and at any angle to the grid axes (tests/neocortex/
    test_grid_path_integration.py). The trilinear split between cells
    (RatSLAM's pose cells) that this replaces diffused the packet, lost the
    small shares to the cut-off and the inhibition, and split a heading between
    two layers into two packets moving 20° apart (issue 19: on the TUC corridor
    rotated by 10°, 30°, 45°, 17–18 m from dead reckoning on the torus, on
    average). An odometry-only packet therefore
    keeps its shape: one cell from ``start`` (its remainder carried), until
    energy is injected. The network starts with one packet at ``start``; the
    activity never vanishes, so ``pose`` is never NaN: when the cut-off would
    zero every cell (activity spread over more than 1/cutoff cells, as energy
    injected over thousands of cells does), the strongest cell is kept with
    activity 1 — the limit of the paper's cut-off and the "single activation
    peak" its dynamics form (section IV-B) — and when nothing at all is positive
    (every cell inhibited), one packet is re-seeded at the last decoded pose
    moved by the motion since (path integration of the last estimate). Both are
    counted (``self.net.kept_strongest``, ``self.net.reseeds``) and logged once
    per group. Without them the network emptied at step 1 664 of the Nordland
    summer run of MCN-PSIC θ = 0.4 (issue 19) and ``decode`` returned NaN.
    ``motion`` takes (Δs, Δθ) — a unicycle's forward step and turn, e.g.
    ``io.tuc_log.delta`` / ``io.nordland.delta`` — or (x′, y′, θ′); m and rad
    (with ``motion_dt`` > 0, velocities such as ``io.robot.odometry``, times dt).
    Outputs: ``out`` the activity (N_x, N_y, N_θ); ``code`` the binary encoding
    (flat bool); ``pose`` the strongest packet (x m, y m, θ rad) in the network's
    wrapped frame; ``n_active`` the active cells.
    """

    params = {
        "cell_size": Param([0.5, 0.5], list, item=float, length=2, low=0, open_low=True, unit="m",
                           doc="extent of one cell along x and y"),
        "sigma_exc": Param([0.001, 0.001, 0.001], list, item=float, length=3, low=0, open_low=True,
                           unit="cells", doc="σ of the local excitatory Gaussian (x, y, θ)"),
        "sigma_inh": Param([7.0, 7.0, 2.5], list, item=float, length=3, low=0, open_low=True,
                           unit="cells", doc="σ of the inhibitory Gaussian (x, y, θ)"),
        "inhibition": Param(1.0, float, low=0, doc="gain λ of the inhibition (kernels normalised to sum 1)"),
        "cutoff": Param(0.001, float, low=0, high=1, open_high=True,
                        doc="activities below this (after normalisation to sum 1) are set to 0"),
        "top_percent": Param(10.0, float, low=0, high=100, open_low=True, unit="%",
                             doc="t_GCN: share of the active cells set to 1 in the binary code"),
        "start": Param([0.0, 0.0, 0.0], list, item=float, length=3, unit="cells",
                       doc="(i, j, l) of the initial packet (fractional cells)"),
        "sparse_work": Param(2_000_000, int, low=0,
                             doc="multiply–adds of the sparse path above which the dense path runs"),
        "dense_method": Param("separable", str, choices=("separable", "fft"),
                              doc="dense fallback: three 1-D convolutions (numba, float32) or a float32 FFT"),
        "motion_dt": Param(0.0, float, low=0, unit="s",
                           doc="0: the motion input is a displacement; > 0: a velocity, times this step"),
        "decode_window": Param(8, int, low=1, unit="cells", doc="half-width of the window of the pose read-out"),
    }
    roles = {
        "motion": Input(dtype="number", doc="(Δs m, Δθ rad) or (x′ m, y′ m, θ′ rad) since the last step"),
        "energy": Input(multiple=True, dtype="number",
                        doc="energy E_m per cell (flat, N_x·N_y·N_θ), e.g. neocortex.minicolumns.energy"),
    }
    outputs = {
        "out": Output("grid-cell activity a (N_x, N_y, N_θ), sum 1", np.float32),
        "code": Output("binary encoding I_GCN (flat): the top t_GCN % of the active cells", np.bool_),
        "pose": Output("x m, y m, θ rad of the strongest packet (in the network's wrapped frame)", np.float32),
        "n_active": Output("active cells", np.int64),
    }
    default_size = (100, 100, 18)
    state = ("act", "idx", "n_act", "frac_xy", "frac_theta", "code_prev", "out_prev")
    state_version = 2      # (1: no carried remainders; the cells were the positions)
    growing = ("idx", "code_prev", "out_prev")   # the active cells, and the cells set in the outputs

    def setup(self, inputs):
        if self.shape is None or len(self.shape) != 3:
            raise BuildError(f"group '{self.name}' (entorhinal.grid_cells): size must be [N_x, N_y, N_θ], "
                             f"got {self.shape}")
        for info in inputs.get("motion", []):
            if info.shape is not None and int(np.prod(info.shape)) not in (2, 3):
                raise BuildError(f"group '{self.name}': role 'motion' from '{info.source}' has shape {info.shape};"
                                 f" expected (Δs, Δθ) or (x′, y′, θ′)")
        n = self.n
        for info in inputs.get("energy", []):
            if info.shape is not None and int(np.prod(info.shape)) != n:
                raise BuildError(f"group '{self.name}': role 'energy' from '{info.source}' has "
                                 f"{int(np.prod(info.shape))} values; expected one per grid cell ({n})")
        p = self.p
        self.net = GridCellNetwork(self.shape, p.cell_size, p.sigma_exc, p.sigma_inh, p.inhibition,
                                   p.cutoff, p.sparse_work, p.dense_method)
        self.net.reset(p.start)
        self._reported = False
        self.code_prev = np.zeros(0, np.int64)   # cells set in the outputs (cleared sparsely)
        self.out_prev = np.zeros(0, np.int64)
        return {"out": Port(self.shape, np.float32), "code": Port((n,), np.bool_),
                "pose": Port((3,), np.float32), "n_active": Port((1,), np.int64)}

    # the network object holds the arrays; expose them as the group's state
    @property
    def act(self):
        return self.net.act

    @property
    def idx(self):
        return self.net.idx

    @property
    def n_act(self):
        return self.net.n_act

    @property
    def frac_xy(self):
        return self.net.frac_xy

    @property
    def frac_theta(self):
        return self.net.frac_theta

    def state_array(self, name):
        return self.net.idx[:self.net.n_act] if name == "idx" else super().state_array(name)

    def get_state(self):
        n = self.net.n_act
        return {"act": self.net.act.copy(), "idx": self.net.idx[:n].copy(), "n_act": np.asarray(n, np.int64),
                "frac_xy": self.net.frac_xy.copy(), "frac_theta": self.net.frac_theta.copy(),
                "code_prev": self.code_prev.copy(), "out_prev": self.out_prev.copy()}

    def set_state(self, state):
        if state["act"].shape != self.net.act.shape:
            raise BuildError(f"group '{self.name}': checkpoint activity has {state['act'].size} cells, "
                             f"the network {self.net.act.size}")
        np.copyto(self.net.act, state["act"])
        n = int(state["n_act"])
        if not 0 <= n <= self.net.idx.size or state["idx"].shape != (n,):
            raise BuildError(f"group '{self.name}': checkpoint lists {state['idx'].size} active cells "
                             f"for a count of {n} (of {self.net.idx.size} cells)")
        self.net.idx[:n] = state["idx"]
        self.net.n_act = n
        for k in ("frac_xy", "frac_theta"):
            arr = getattr(self.net, k)
            if np.shape(state[k]) != arr.shape:
                raise BuildError(f"group '{self.name}': checkpoint '{k}' has shape {np.shape(state[k])}, "
                                 f"the network {arr.shape}")
            arr[...] = state[k]
        self.code_prev = np.asarray(state["code_prev"], np.int64).copy()
        self.out_prev = np.asarray(state["out_prev"], np.int64).copy()
        self.net.decode(self.p.decode_window)     # the anchor, as the last step's read-out left it

    def init(self):
        self._write_outputs()

    def step(self):
        motion = None
        if self.has_input("motion"):
            m = np.asarray(self.x("motion"), np.float64).reshape(-1)
            if self.p.motion_dt > 0:
                m = m * self.p.motion_dt
            motion = (m[0], 0.0, m[1]) if m.size == 2 else (m[0], m[1], m[2])
        net = self.net
        if motion is not None:
            net.move(*motion)
        for link in self.inputs.get("energy", ()):
            net.inject_dense(link.x)
        kept, reseeds = net.kept_strongest, net.reseeds
        net.run_dynamics()
        if (net.kept_strongest != kept or net.reseeds != reseeds) and not self._reported:
            self._reported = True
            what = ("no cell kept the cut-off share, so the strongest was kept" if net.reseeds == reseeds
                    else "no activity was left, so a packet was re-seeded at the last decoded pose")
            log.warning("group '%s' (entorhinal.grid_cells): step %d: the attractor's activity vanished (%s; "
                        "reported once, counted in .net.kept_strongest / .net.reseeds)",
                        self.name, self.step_index, what)
        self._write_outputs()

    def _write_outputs(self):
        net = self.net
        # only the cells that were or are active change: never a pass over the whole torus
        out = self.out["out"].reshape(-1)
        out[self.out_prev] = 0.0
        cur = net.idx[:net.n_act].copy()
        out[cur] = net.act[cur]
        self.out_prev = cur
        code = self.out["code"]
        code[self.code_prev] = False
        top = net.code_indices(self.p.top_percent)
        code[top] = True
        self.code_prev = top
        self.out["pose"][:] = net.decode(self.p.decode_window)
        self.out["n_active"][0] = net.n_act

    @classmethod
    def example_size(cls):
        return (20, 20, 6)

    @classmethod
    def example_params(cls, tmp_path):
        return {"start": [5.0, 5.0, 1.0], "sigma_inh": [2.0, 2.0, 1.0], "cell_size": [0.5, 0.5]}

    @classmethod
    def example_inputs(cls, params, rng):
        return {"motion": [np.array([0.3, 0.1], np.float32)]}


__all__ = ["GridCells"]
