"""RatSLAM experience map: a graph of experiences linked by odometric
transforms, closed by view-cell recognition and relaxed every step (PCNN–CANN
paper ``../shared/papers/004_2e60a4223700f367.txt``, experience map section,
eq. 13).

Lineage: OpenRatSLAM (Ball et al., Autonomous Robots 34, 2013): the decision
of ``PosecellNetwork::get_action`` (new experience / link to a known one /
nothing) and ``ExperienceMap`` (``on_odo``, ``on_create_experience``,
``on_create_link``, ``on_set_experience``, ``iterate``), with the St Lucia
configuration (exp_delta_pc_threshold 1.0, exp_correction 0.5, exp_loops 20).
"""
from __future__ import annotations

import math

import numpy as np
from numba import njit

from neurosim import Group, Input, Output, Param, Port, register_group

NO_ACTION, CREATE_NODE, CREATE_EDGE, SET_NODE = 0, 1, 2, 3


def wrap_pi(a):
    """Angle in [−π, π) (OpenRatSLAM ``clip_rad_180``, up to the closed end)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


@njit(nogil=True, cache=True)
def _wrap(a):
    """(a + π) mod 2π − π, bit for bit; the modulo (the costly part of a relaxation
    sweep) is skipped when a + π is already in [0, 2π), where it is the identity."""
    b = a + math.pi
    if 0.0 <= b < 2.0 * math.pi:
        return b - math.pi
    return b % (2.0 * math.pi) - math.pi


@njit(nogil=True, cache=True)
def relax_kernel(x, y, th, frm, to, d, heading, facing, order, n_links, loops, correction):
    """OpenRatSLAM ``ExperienceMap::iterate``: ``loops`` Gauss–Seidel sweeps over
    the links in ``order`` (by source experience, then creation):

        (l_x, l_y) = (x_a, y_a) + d·(cos(θ_a + h), sin(θ_a + h))   where a thinks b is
        (x_a, y_a) += γ·((x_b, y_b) − l);  (x_b, y_b) −= γ·((x_b, y_b) − l)
        Δf = wrap(θ_b − (θ_a + f));  θ_a ← wrap(θ_a + γ Δf);  θ_b ← wrap(θ_b − γ Δf)

    γ the correction factor (0.5: both ends meet at the link's prediction)."""
    for _ in range(loops):
        for q in range(n_links):
            li = order[q]
            a = frm[li]
            b = to[li]
            lx = x[a] + d[li] * math.cos(th[a] + heading[li])
            ly = y[a] + d[li] * math.sin(th[a] + heading[li])
            ex = (x[b] - lx) * correction
            ey = (y[b] - ly) * correction
            x[a] += ex
            y[a] += ey
            x[b] -= ex
            y[b] -= ey
            df = _wrap(th[b] - (th[a] + facing[li]))
            th[a] = _wrap(th[a] + df * correction)
            th[b] = _wrap(th[b] - df * correction)


def relax_reference(x, y, th, frm, to, d, heading, facing, order, loops, correction):
    """The same sweeps in plain Python/numpy (copies; for the tests)."""
    x, y, th = (np.array(v, np.float64) for v in (x, y, th))
    for _ in range(loops):
        for li in order:
            a, b = frm[li], to[li]
            lx = x[a] + d[li] * np.cos(th[a] + heading[li])
            ly = y[a] + d[li] * np.sin(th[a] + heading[li])
            ex, ey = (x[b] - lx) * correction, (y[b] - ly) * correction
            x[a] += ex
            y[a] += ey
            x[b] -= ex
            y[b] -= ey
            df = wrap_pi(th[b] - (th[a] + facing[li]))
            th[a] = wrap_pi(th[a] + df * correction)
            th[b] = wrap_pi(th[b] - df * correction)
    return x, y, th


def link_error(x, y, th, frm, to, d, heading, facing):
    """Per-link residuals (position m, facing rad) of a map against its links."""
    frm, to = np.asarray(frm), np.asarray(to)
    lx = x[frm] + d * np.cos(th[frm] + heading)
    ly = y[frm] + d * np.sin(th[frm] + heading)
    return np.hypot(x[to] - lx, y[to] - ly), np.abs(wrap_pi(th[to] - th[frm] - facing))


def pc_distance(a, b, dim_xy, dim_th):
    """Wrap-aware Euclidean distance between pose-cell poses (cells) — OpenRatSLAM
    ``get_delta_pc``; ``a`` (3,) against ``b`` (n, 3)."""
    diff = np.abs(np.asarray(b, np.float64) - np.asarray(a, np.float64))
    dims = np.array([dim_xy, dim_xy, dim_th], np.float64)
    diff = np.minimum(diff, dims - diff)
    return np.sqrt((diff ** 2).sum(axis=-1))


@register_group("ratslam.experience_map")
class ExperienceMap(Group):
    """RatSLAM experience map (OpenRatSLAM ``ExperienceMap`` + ``PosecellNetwork::get_action``).

        e_i = {E^i = (x_i, y_i, θ_i) m, m, rad;  P^i = pose-cell pose (cells);  L_i = view template}  (eq. 13)
        odometry:  φ ← wrap(φ + ω dt);  (Δx, Δy) += v dt (cos φ, sin φ)      (φ: accumulated facing)
        template k with no experience, or (|P − P^cur| > d_th or k changed) and no experience of k
          within d_th of P:  new experience e_n at E^cur + (Δx, Δy), facing φ, linked cur → n
        else an experience j of k within d_th (the closest):  j ≠ cur → link cur → j
          (a loop closure when j is not cur's neighbour) and j becomes current; E^j is kept
        link: d = |(Δx, Δy)|, h = wrap(atan2(Δy, Δx) − θ_cur), f = wrap(φ + rel − θ_cur)
        relaxation: ``loops`` sweeps of :func:`relax_kernel` with correction γ, every step

    |·| is the wrap-aware pose-cell distance (``get_delta_pc``), the heading of P
    corrected by the view match's offset. ``../shared/papers/004_2e60a4223700f367.txt``
    (experience map section); St Lucia defaults (d_th = 1.0 cell, γ = 0.5, 20
    loops). Outputs the map (``nodes`` [x, y, θ], ``links`` [from, to],
    ``count`` [experiences, links]) and the current experience (``current``,
    ``pose``). Sizes are preallocated: ``max_experiences``, ``max_links``; when
    full, no more are created (the map keeps relaxing).
    """

    params = {
        "threshold": Param(1.0, float, low=0, doc="pose-cell distance d_th for a new experience "
                                                   "(exp_delta_pc_threshold)", unit="cells"),
        "correction": Param(0.5, float, low=0, high=0.5, doc="relaxation correction γ (exp_correction)"),
        "loops": Param(20, int, low=0, doc="relaxation sweeps per step (exp_loops)"),
        "dim_xy": Param(30, int, low=1, doc="pose cells along x and y (for the wrap-aware distance)",
                        unit="cells"),
        "dim_th": Param(36, int, low=1, doc="pose cells along θ", unit="cells"),
        "dt": Param(1.0, float, low=0, open_low=True, doc="time per step multiplying the odometry rates",
                    unit="s"),
        "start": Param([0.0, 0.0, 0.0], list, item=float, length=3, unit="m, m, rad",
                       doc="pose of the first experience [x, y, θ]"),
        "max_experiences": Param(20000, int, low=1, doc="experiences that can be stored"),
        "max_links": Param(40000, int, low=1, doc="links that can be stored"),
    }
    roles = {"odometry": Input(required=True, size=2, dtype="float", doc="[v (m/s), ω (rad/s)] of the step"),
             "pose": Input(required=True, size=3, dtype="float", doc="best pose-cell pose (ratslam.pose_cells.pose)"),
             "template": Input(required=True, size=1, dtype="number", doc="active view template (view_cells.id)"),
             "rel_rad": Input(required=False, size=1, dtype="float", doc="heading offset of the view match")}
    state = ("ex", "ey", "eth", "epc", "evt", "n_exp", "lfrom", "lto", "ld", "lhead", "lface", "order",
             "n_links", "accum", "cur", "prev_vt")
    memory = "the experiences and the transitions between them: a graph that grows, relaxed in place"
    main_output = "pose"
    outputs = {
        "nodes": Output("experience poses [x m, y m, θ rad] (max_experiences, 3)", np.float32),
        "links": Output("links [from, to] (max_links, 2)", np.int32),
        "count": Output("[experiences, links]", np.int64),
        "current": Output("current experience", np.int64),
        "pose": Output("current experience pose [x m, y m, θ rad]", np.float32),
        "action": Output("0 nothing, 1 new experience, 2 link to a known one (loop closure), "
                         "3 back to a linked one", np.int8),
    }

    def setup(self, inputs):
        p = self.p
        ne, nl = p.max_experiences, p.max_links
        self.ex, self.ey, self.eth = (np.zeros(ne, np.float64) for _ in range(3))
        self.epc = np.zeros((ne, 3), np.float64)
        self.evt = np.full(ne, -1, np.int64)
        self.n_exp = np.zeros((), np.int64)
        self.lfrom, self.lto = np.zeros(nl, np.int64), np.zeros(nl, np.int64)
        self.ld, self.lhead, self.lface = (np.zeros(nl, np.float64) for _ in range(3))
        self.order = np.zeros(nl, np.int64)
        self.n_links = np.zeros((), np.int64)
        self.accum = np.zeros(3, np.float64)          # Δx, Δy, φ
        self.cur = np.full((), -1, np.int64)
        self.prev_vt = np.full((), -1, np.int64)
        self.shape = (3,)
        return {"nodes": Port((ne, 3), np.float32), "links": Port((nl, 2), np.int32),
                "count": Port((2,), np.int64), "current": Port((1,), np.int64),
                "pose": Port((3,), np.float32), "action": Port((1,), np.int8)}

    def init(self):
        self.accum[:] = (0.0, 0.0, self.p.start[2])

    # ----------------------------------------------------------- OpenRatSLAM
    def on_odo(self, v: float, w: float) -> None:
        dt = self.p.dt
        a = self.accum
        a[2] = wrap_pi(a[2] + w * dt)
        a[0] += v * dt * math.cos(a[2])
        a[1] += v * dt * math.sin(a[2])

    def create_experience(self, pc, vt: int) -> int:
        n = int(self.n_exp)
        if n >= self.p.max_experiences:
            return -1
        c = int(self.cur)
        if c < 0:
            self.ex[n], self.ey[n], self.eth[n] = self.p.start
        else:
            self.ex[n] = self.ex[c] + self.accum[0]
            self.ey[n] = self.ey[c] + self.accum[1]
            self.eth[n] = wrap_pi(self.accum[2])
        self.epc[n] = pc
        self.evt[n] = vt
        self.n_exp[...] = n + 1
        if c >= 0:
            self.create_link(c, n, 0.0)
        self.set_experience(n, 0.0)
        return n

    def create_link(self, a: int, b: int, rel_rad: float) -> bool:
        n = int(self.n_links)
        if n >= self.p.max_links:
            return False
        fr, to = self.lfrom[:n], self.lto[:n]
        if np.any((fr == a) & (to == b)) or np.any((fr == b) & (to == a)):
            return False
        dx, dy, phi = self.accum
        self.lfrom[n], self.lto[n] = a, b
        self.ld[n] = math.hypot(dx, dy)
        self.lhead[n] = wrap_pi(math.atan2(dy, dx) - self.eth[a])
        self.lface[n] = wrap_pi(phi + rel_rad - self.eth[a])
        # keep ``order`` sorted by source experience, creation order within one
        pos = int(np.searchsorted(self.lfrom[self.order[:n]], a, side="right"))
        self.order[pos + 1:n + 1] = self.order[pos:n].copy()
        self.order[pos] = n
        self.n_links[...] = n + 1
        return True

    def set_experience(self, j: int, rel_rad: float) -> None:
        self.cur[...] = j
        self.accum[0] = self.accum[1] = 0.0
        self.accum[2] = wrap_pi(self.eth[j] + rel_rad)

    def get_action(self, pc, vt: int, rel_rad: float) -> int:
        """OpenRatSLAM ``PosecellNetwork::get_action`` (+ the experience map's response)."""
        p = self.p
        n = int(self.n_exp)
        mine = np.flatnonzero(self.evt[:n] == vt)
        pc_corr = np.array(pc, np.float64)
        pc_corr[2] -= rel_rad / (2 * math.pi) * p.dim_th
        if mine.size == 0:
            return CREATE_NODE if self.create_experience(pc, vt) >= 0 else NO_ACTION
        c = int(self.cur)
        delta = pc_distance(pc_corr, self.epc[c], p.dim_xy, p.dim_th) if c >= 0 else math.inf
        if delta > p.threshold or vt != int(self.prev_vt):
            dist = pc_distance(pc_corr, self.epc[mine], p.dim_xy, p.dim_th)
            k = int(np.argmin(dist))
            if dist[k] < p.threshold:
                j = int(mine[k])
                if j == c:
                    return NO_ACTION
                linked = self.create_link(c, j, rel_rad)
                self.set_experience(j, rel_rad)
                return CREATE_EDGE if linked else SET_NODE
            return CREATE_NODE if self.create_experience(pc, vt) >= 0 else NO_ACTION
        return NO_ACTION

    def relax(self) -> None:
        relax_kernel(self.ex, self.ey, self.eth, self.lfrom, self.lto, self.ld, self.lhead, self.lface,
                     self.order, int(self.n_links), self.p.loops, self.p.correction)

    def step(self):
        odo = np.asarray(self.x("odometry"), np.float64).reshape(-1)
        pc = np.asarray(self.x("pose"), np.float64).reshape(-1)
        vt = int(np.asarray(self.x("template")).reshape(-1)[0])
        rel = float(np.asarray(self.x("rel_rad")).reshape(-1)[0]) if self.has_input("rel_rad") else 0.0
        self.on_odo(float(odo[0]), float(odo[1]))
        action = self.get_action(pc, vt, rel) if vt >= 0 else NO_ACTION
        self.prev_vt[...] = vt
        self.relax()
        self._publish(action)

    def _publish(self, action: int) -> None:
        n, m = int(self.n_exp), int(self.n_links)
        out = self.out
        nodes = out["nodes"]
        nodes[:n, 0], nodes[:n, 1], nodes[:n, 2] = self.ex[:n], self.ey[:n], self.eth[:n]
        out["links"][:m, 0], out["links"][:m, 1] = self.lfrom[:m], self.lto[:m]
        out["count"][:] = (n, m)
        c = int(self.cur)
        out["current"][0] = c
        if c >= 0:
            out["pose"][:] = (self.ex[c], self.ey[c], self.eth[c])
        out["action"][0] = action

    def map(self) -> dict[str, np.ndarray]:
        """The map as arrays: experiences (x, y, θ, template, pose-cell pose) and links."""
        n, m = int(self.n_exp), int(self.n_links)
        return {"x": self.ex[:n].copy(), "y": self.ey[:n].copy(), "th": self.eth[:n].copy(),
                "template": self.evt[:n].copy(), "pc": self.epc[:n].copy(),
                "from": self.lfrom[:m].copy(), "to": self.lto[:m].copy(), "d": self.ld[:m].copy(),
                "heading": self.lhead[:m].copy(), "facing": self.lface[:m].copy()}

    @classmethod
    def example_inputs(cls, params, rng):
        return {"odometry": [np.array([0.5, 0.1], np.float32)], "pose": [np.array([15.0, 15.0, 0.0], np.float32)],
                "template": [np.array([0], np.int64)]}

    @classmethod
    def example_params(cls, tmp_path):
        return {"max_experiences": 100, "max_links": 200}


__all__ = ["ExperienceMap", "relax_kernel", "relax_reference", "link_error", "pc_distance", "wrap_pi",
           "NO_ACTION", "CREATE_NODE", "CREATE_EDGE", "SET_NODE"]
