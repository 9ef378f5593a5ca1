"""``io.g2o`` and plain functions for 2-D g2o pose graphs.

Format (``pose_graphs/SOURCE.txt``): ``VERTEX_SE2 id x y θ`` (initial guess:
integrated odometry, metres, radians) and ``EDGE_SE2 i j dx dy dθ I11 I12 I13
I22 I23 I33`` (pose of j in the frame of i, and the upper triangle of its 3×3
information matrix). An edge with j = i + 1 is odometry; any other is a loop
hypothesis of the place recogniser, some of them wrong (the point of the RRR
paper); ``FIX id`` lines are read and kept. New College holds 12 816 vertices,
12 815 odometry edges and 650 others, 9 of which join a vertex to itself
(i = j, with a non-zero relative pose: meaningless, excluded from the
``loops`` output, kept in the graph with :attr:`PoseGraph.is_self`).

SE(2) algebra, vectorised over leading axes (poses (…, 3) = x, y, θ):

    a ⊕ b = (x_a + cos θ_a x_b − sin θ_a y_b,  y_a + sin θ_a x_b + cos θ_a y_b,  θ_a + θ_b)
    a ⊖ b = b⁻¹ ⊕ a, i.e. :func:`se2_between(a, b)` = pose of b in the frame of a.

The source steps through the vertices in id order: ``pose`` is the vertex's
initial guess, ``edge`` the odometry measurement (dx, dy, dθ) from the previous
vertex, ``delta``/``odometry`` its unicycle form (Δs = signed chord, Δθ) and
rate (``rate`` Hz, 5 Hz for New College), and ``loops`` (K, 4) the loop edges
between this vertex and an earlier one as rows [earlier step index, dx, dy, dθ]
(the pose of this vertex in the earlier one's frame), padded with [−1, 0, 0, 0].
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosim import BuildError, Output, Param, Port, register_group
from neurosim.data import data_path

from .base import SequenceSource
from .kinematics import wrap_angle
from .parsing import check_unknown_tags, parse_numeric, read_lines, tags

WHAT = "a g2o 2-D pose graph of 'VERTEX_SE2 id x y theta' and 'EDGE_SE2 i j dx dy dtheta I11 I12 I13 I22 I23 I33'"


def se2_compose(a, b) -> np.ndarray:
    """a ⊕ b (pose b given in the frame of a, expressed in the world)."""
    a, b = np.asarray(a, np.float64), np.asarray(b, np.float64)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([a[..., 0] + c * b[..., 0] - s * b[..., 1],
                     a[..., 1] + s * b[..., 0] + c * b[..., 1],
                     wrap_angle(a[..., 2] + b[..., 2])], axis=-1)


def se2_inverse(a) -> np.ndarray:
    a = np.asarray(a, np.float64)
    c, s = np.cos(a[..., 2]), np.sin(a[..., 2])
    return np.stack([-c * a[..., 0] - s * a[..., 1], s * a[..., 0] - c * a[..., 1], wrap_angle(-a[..., 2])], axis=-1)


def se2_between(a, b) -> np.ndarray:
    """The pose of b in the frame of a: a⁻¹ ⊕ b (what an EDGE_SE2 a→b measures)."""
    return se2_compose(se2_inverse(a), b)


@dataclass(frozen=True)
class PoseGraph:
    """A 2-D pose graph: vertices in id order, edges in file order."""

    path: Path
    ids: np.ndarray            # (n,) int64 vertex ids, increasing
    poses: np.ndarray          # (n, 3) initial guesses
    edge_from: np.ndarray      # (m,) int64 vertex id i
    edge_to: np.ndarray        # (m,) int64 vertex id j
    measurement: np.ndarray    # (m, 3) pose of j in the frame of i
    information: np.ndarray    # (m, 3, 3) symmetric
    fixed: np.ndarray          # (f,) int64 ids of FIX lines
    edge_lines: np.ndarray     # (m,) 1-based line numbers

    @property
    def is_odometry(self) -> np.ndarray:
        return self.edge_to == self.edge_from + 1

    @property
    def is_self(self) -> np.ndarray:
        return self.edge_to == self.edge_from

    @property
    def is_loop(self) -> np.ndarray:
        return ~self.is_odometry & ~self.is_self

    def index_of(self, ids) -> np.ndarray:
        """Positions in :attr:`ids` of vertex ids (−1 for unknown ids)."""
        ids = np.asarray(ids, np.int64)
        k = np.clip(np.searchsorted(self.ids, ids), 0, len(self.ids) - 1)
        return np.where(self.ids[k] == ids, k, -1)


def read_g2o(path: str | Path, require_chain: bool = True) -> PoseGraph:
    """Parse a g2o SE(2) graph. Malformed lines, edges to undeclared vertices,
    duplicate vertex ids or (with ``require_chain``) a broken odometry chain —
    the mark of a truncated file — are one BuildError naming the file and line."""
    text = read_lines(path, WHAT)
    tag = tags(text)
    check_unknown_tags(text, tag, ("VERTEX_SE2", "EDGE_SE2", "FIX"), WHAT)
    rv, re_, rf = (np.flatnonzero(tag == t) for t in ("VERTEX_SE2", "EDGE_SE2", "FIX"))
    if rv.size == 0:
        raise BuildError(f"{text.path}: no VERTEX_SE2 line (expected {WHAT})")
    v = parse_numeric(text, rv, 5, "VERTEX_SE2 id x y theta", first_field=1)
    e = parse_numeric(text, re_, 12, "EDGE_SE2 i j dx dy dtheta I11 I12 I13 I22 I23 I33", first_field=1)
    f = parse_numeric(text, rf, 2, "FIX id", first_field=1)
    ids = v[:, 0].astype(np.int64)
    order = np.argsort(ids, kind="stable")
    sid = ids[order]
    dup = np.flatnonzero(np.diff(sid) == 0)
    if dup.size:
        k = int(rv[order[dup[0] + 1]])
        raise BuildError(f"{text.where(k)}: vertex id {sid[dup[0]]} declared twice (expected unique ids)")
    graph = PoseGraph(text.path, sid, v[order, 1:4], e[:, 0].astype(np.int64), e[:, 1].astype(np.int64),
                      e[:, 2:5], _information(e[:, 5:11]), f[:, 0].astype(np.int64) if f.size else
                      np.zeros(0, np.int64), text.linenos[re_])
    unknown = (graph.index_of(graph.edge_from) < 0) | (graph.index_of(graph.edge_to) < 0)
    if unknown.any():
        k = int(np.flatnonzero(unknown)[0])
        raise BuildError(f"{text.where(int(re_[k]))}: edge {graph.edge_from[k]} → {graph.edge_to[k]} refers to "
                         f"an undeclared vertex (expected VERTEX_SE2 lines for both ends; file truncated?)")
    if require_chain and len(sid) > 1:
        have = np.zeros(len(sid) - 1, bool)
        odo = graph.is_odometry
        k = graph.index_of(graph.edge_from[odo])
        ok = (k >= 0) & (k < len(sid) - 1)
        have[k[ok]] = sid[k[ok] + 1] == graph.edge_to[odo][ok]
        missing = np.flatnonzero(~have | (np.diff(sid) != 1))
        if missing.size:
            a = int(sid[missing[0]])
            raise BuildError(f"{text.path}:{int(text.linenos[-1])}: no odometry edge {a} → {a + 1} "
                             f"({missing.size} of the {len(sid) - 1} links of the chain missing; expected "
                             f"EDGE_SE2 i i+1 for every vertex: file truncated? set require_chain: false "
                             f"for a graph without an odometry chain)")
    return graph


def _information(upper: np.ndarray) -> np.ndarray:
    """(m, 3, 3) symmetric matrices from their upper triangles I11 I12 I13 I22 I23 I33."""
    m = np.zeros((len(upper), 3, 3))
    iu = np.triu_indices(3)
    m[:, iu[0], iu[1]] = upper
    m[:, iu[1], iu[0]] = upper
    return m


def odometry_edges(graph: PoseGraph) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(from, to, measurement) of the odometry edges."""
    m = graph.is_odometry
    return graph.edge_from[m], graph.edge_to[m], graph.measurement[m]


def loop_edges(graph: PoseGraph, include_self: bool = False):
    """(from, to, measurement, information) of the loop hypotheses."""
    m = graph.is_loop | (graph.is_self if include_self else False)
    return graph.edge_from[m], graph.edge_to[m], graph.measurement[m], graph.information[m]


def chain_poses(graph: PoseGraph) -> np.ndarray:
    """Poses obtained by composing the odometry measurements from the first
    vertex's guess (should reproduce the initial guesses of an odometry graph)."""
    _, to, meas = odometry_edges(graph)
    order = np.argsort(to)
    meas = meas[order]
    out = np.empty((len(graph.ids), 3))
    out[0] = graph.poses[0]
    # a cumulative SE(2) product: angles add, translations rotate by the running angle
    theta = graph.poses[0, 2] + np.concatenate([[0.0], np.cumsum(meas[:, 2])])
    c, s = np.cos(theta[:-1]), np.sin(theta[:-1])
    dx = c * meas[:, 0] - s * meas[:, 1]
    dy = s * meas[:, 0] + c * meas[:, 1]
    out[1:, 0] = graph.poses[0, 0] + np.cumsum(dx)
    out[1:, 1] = graph.poses[0, 1] + np.cumsum(dy)
    out[:, 2] = wrap_angle(theta)
    return out


@register_group("io.g2o")
class G2OGraph(SequenceSource):
    """A g2o pose graph played vertex by vertex.

        edge_k = pose of vertex k in the frame of vertex k−1 (the odometry measurement, or
                 x_{k−1}⁻¹ ⊕ x_k of the composed chain when ``every`` > 1)
        Δs_k = sign(dx) ‖(dx, dy)‖,  Δθ_k = dθ;   (v, ω)_k = (Δs_k, Δθ_k) · rate / (index step)
        loops_k = {(j, x_j⁻¹ ⊕ x_k measured) : loop edge between k and an earlier j}

    Details in the module docstring. ``range`` indexes the vertices in id order."""

    params = {
        "path": Param(None, str, nullable=True,
                      doc="a .g2o file (null: <data root>/pose_graphs/NewCollege/NewCollege_odometry_bow_tr.g2o)"),
        "rate": Param(5.0, float, low=0, open_low=True, unit="1/s", doc="vertices per second (timestamps, rates)"),
        "max_loops": Param(None, int, low=1, nullable=True,
                           doc="rows of the loops output (null: the most loop edges any vertex has)"),
        "require_chain": Param(True, bool, doc="reject a graph whose odometry chain is incomplete"),
        **SequenceSource.params,
    }
    outputs = {
        "pose": Output("initial guess x m, y m, θ rad", np.float32),
        "edge": Output("pose of this vertex in the previous step's frame (dx m, dy m, dθ rad)", np.float32),
        "delta": Output("Δs m, Δθ rad", np.float32),
        "odometry": Output("v m/s, ω rad/s at `rate`", np.float32),
        "timestamp": Output("s (index / rate)", np.float64),
        "index": Output("vertex id", np.int64),
        "loops": Output("[earlier step, dx, dy, dθ] per loop edge (max_loops, 4)", np.float32),
        "n_loops": Output("loop edges this step", np.int64),
    }
    main_output = "odometry"

    def setup(self, inputs):
        path = Path(self.p.path) if self.p.path else data_path(
            "pose_graphs", "NewCollege", "NewCollege_odometry_bow_tr.g2o")
        g = read_g2o(path, self.p.require_chain)
        self.graph = g
        sel = self._select(len(g.ids))
        n = len(g.ids)
        # odometry measurement into each vertex (zero for the first, or when missing)
        edge = np.zeros((n, 3))
        fr, to, meas = odometry_edges(g)
        edge[g.index_of(to)] = meas
        if self.p.every == 1:
            rel = edge[sel]
            rel[0] = 0.0
        else:  # compose the skipped measurements: relative pose between the selected vertices
            chain = chain_poses(g) if self.p.require_chain else g.poses
            rel = np.zeros((len(sel), 3))
            rel[1:] = se2_between(chain[sel[:-1]], chain[sel[1:]])
        delta = np.stack([np.sign(rel[:, 0]) * np.hypot(rel[:, 0], rel[:, 1]), rel[:, 2]], axis=1)
        t = sel / self.p.rate
        rates = np.zeros_like(delta)
        rates[1:] = delta[1:] * self.p.rate / np.diff(sel)[:, None]
        loops, counts = _loop_table(g, sel, self.p.max_loops)
        self._columns = {"pose": g.poses[sel].astype(np.float32), "edge": rel.astype(np.float32),
                         "delta": delta.astype(np.float32), "odometry": rates.astype(np.float32),
                         "timestamp": t[:, None], "index": g.ids[sel][:, None],
                         "loops": loops.astype(np.float32), "n_loops": counts[:, None]}
        return {"pose": Port((3,), np.float32),
                "edge": Port((3,), np.float32),
                "delta": Port((2,), np.float32),
                "odometry": Port((2,), np.float32),
                "timestamp": Port((1,), np.float64),
                "index": Port((1,), np.int64),
                "loops": Port((loops.shape[1], 4), np.float32),
                "n_loops": Port((1,), np.int64)}

    @classmethod
    def example_size(cls):
        return None


def _loop_table(g: PoseGraph, sel: np.ndarray, max_loops: int | None):
    """Dense (n_steps, K, 4) table of the loop edges reaching each selected vertex
    from an earlier selected one."""
    fr, to, meas, _ = loop_edges(g)
    a, b = g.index_of(fr), g.index_of(to)
    # orient every edge from the earlier vertex to the later one
    later = np.maximum(a, b)
    earlier = np.minimum(a, b)
    rel = np.where((a < b)[:, None], meas, se2_inverse(meas))      # pose of `later` in `earlier`'s frame
    pos = np.full(len(g.ids), -1, np.int64)
    pos[sel] = np.arange(len(sel))
    k, j = pos[later], pos[earlier]
    keep = (k >= 0) & (j >= 0)
    k, j, rel = k[keep], j[keep], rel[keep]
    order = np.argsort(k, kind="stable")
    k, j, rel = k[order], j[order], rel[order]
    n = len(sel)
    counts = np.bincount(k, minlength=n)
    first = np.concatenate([[0], np.cumsum(counts)[:-1]])
    rank = np.arange(len(k)) - first[k]
    width = max_loops or max(1, int(counts.max()) if counts.size else 1)
    table = np.zeros((n, width, 4))
    table[:, :, 0] = -1                # padding: no earlier step
    use = rank < width
    table[k[use], rank[use], 0] = j[use]
    table[k[use], rank[use], 1:] = rel[use]
    return table, np.minimum(counts, width).astype(np.int64)
