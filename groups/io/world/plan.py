"""Floor plans of a world (matplotlib): solids in their materials' mean colours,
places, routes, distractor paths and a robot trajectory."""
from __future__ import annotations

import math

import numpy as np

from .description import World
from .scene import get_scene


def _mean_colours(world: World) -> np.ndarray:
    """(M, 3) mean RGB of each material (its coarsest mip level)."""
    s = get_scene(world, colour=True)
    last = s.nlev - 1
    offs = s.levels[np.arange(len(s.nlev)), last, 0]
    return s.atlas[offs]


def draw_world(world: World, ax=None, trajectory: np.ndarray | None = None, routes: bool = True,
               places: bool = True, extent: str = "area", title: str | None = None):
    """Draw the floor plan on ``ax`` (a new figure if None); returns the figure.
    ``extent``: ``area`` (the world's area with a margin) or ``all`` (every solid)."""
    import matplotlib
    if ax is None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt
    from matplotlib.collections import LineCollection
    from matplotlib.patches import Circle

    s = get_scene(world, colour=True)
    g = s.geometry
    cols = _mean_colours(world)
    if ax is None:
        x0, y0, x1, y1 = world.area
        aspect = (y1 - y0) / max(x1 - x0, 1e-9)
        w = 8.0
        fig, ax = plt.subplots(figsize=(w, float(np.clip(w * aspect, 2.5, 10.0)) + 0.6))
    else:
        fig = ax.figure
    if len(g.seg):
        lines = g.seg[:, 0:4].reshape(-1, 2, 2)
        mat = g.seg[:, 6].astype(int)
        width = np.where(g.seg_kind == 0, 3.0, np.where(g.seg_kind == 1, 1.8, 2.5))
        edge = cols[mat] * np.where(g.seg_kind == 0, 0.75, 1.0)[:, None]      # walls a little darker
        ax.add_collection(LineCollection(lines, colors=np.clip(edge, 0, 1), linewidths=width, zorder=2,
                                         capstyle="round"))
    for k, row in enumerate(g.circ):
        kind = g.circ_kind[k]
        ax.add_patch(Circle((row[0], row[1]), row[2], facecolor=np.clip(cols[int(row[5])], 0, 1),
                            edgecolor="0.2", linewidth=0.6, alpha=0.45 if kind == 2 else 0.95,
                            zorder=1 if kind == 2 else 3))
    if routes:
        for name, r in world.routes.items():
            pts = np.array(r.points + ((r.points[0],) if r.closed else ()))
            ax.plot(pts[:, 0], pts[:, 1], "--", color="tab:blue", lw=1, alpha=0.7, zorder=4)
            ax.annotate(name, pts[0], fontsize=7, color="tab:blue", xytext=(3, 3), textcoords="offset points")
        for d in world.distractors:
            pts = np.array(d.path + ((d.path[0],) if d.closed else ()))
            ax.plot(pts[:, 0], pts[:, 1], ":", color="tab:purple", lw=1, alpha=0.8, zorder=4)
    if places and world.places:
        pp = np.array(list(world.places.values()))
        ax.plot(pp[:, 0], pp[:, 1], "x", color="black", ms=5, zorder=5)
        if len(world.places) <= 30:
            for name, (x, y) in world.places.items():
                ax.annotate(name, (x, y), fontsize=6, xytext=(3, -8), textcoords="offset points")
    if trajectory is not None and len(trajectory):
        tr = np.asarray(trajectory)
        ax.plot(tr[:, 0], tr[:, 1], "-", color="tab:red", lw=1.2, zorder=6)
        ax.plot(tr[0, 0], tr[0, 1], "o", color="tab:red", ms=5, zorder=7)
        every = max(1, len(tr) // 12)
        span = max(world.area[2] - world.area[0], world.area[3] - world.area[1])
        L = 0.04 * span
        for x, y, th in tr[::every]:
            ax.arrow(x, y, L * math.cos(th), L * math.sin(th), width=0.004 * span, color="tab:red",
                     zorder=7, length_includes_head=True)
    x0, y0, x1, y1 = world.area
    if extent == "all" and len(g.seg):
        allx = np.concatenate([g.seg[:, [0, 2]].ravel(), g.circ[:, 0] - g.circ[:, 2], g.circ[:, 0] + g.circ[:, 2]])
        ally = np.concatenate([g.seg[:, [1, 3]].ravel(), g.circ[:, 1] - g.circ[:, 2], g.circ[:, 1] + g.circ[:, 2]])
        x0, x1, y0, y1 = min(x0, allx.min()), max(x1, allx.max()), min(y0, ally.min()), max(y1, ally.max())
    m = 0.05 * max(x1 - x0, y1 - y0)
    ax.set_xlim(x0 - m, x1 + m)
    ax.set_ylim(y0 - m, y1 + m)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m, east)")
    ax.set_ylabel("y (m, north)")
    ax.set_title(title or f"world '{world.name}'", fontsize=10)
    ax.grid(True, lw=0.3, alpha=0.5)
    fig.tight_layout()
    return fig


__all__ = ["draw_world"]
