"""A world turned into the arrays the ray caster reads: vertical segments and
vertical cylinders with their texture mapping and shading, the texture atlas, and
the floor / ceiling / sky / fog / skyline environment.

Built once per (world, grey|rgb) and shared read-only by every renderer of that
world (the moving distractors live in each renderer's own copy of the cylinders).
"""
from __future__ import annotations

import math
import threading
import weakref
from dataclasses import dataclass

import numpy as np

from . import textures as tx
from .description import Distractor, World, standard_material

# Columns of the segment array (one row per vertical rectangle).
SX0, SY0, SX1, SY1, SZB, SZT, SMAT, SSU, SSV, SOU, SOV, SLEN, SSHL, SSHR, SFIT = range(15)
NSEG = 15
# Columns of the cylinder array.
CX, CY, CR, CZB, CZT, CMAT, CSU, CSV, COU, COV, CFIT = range(11)
NCIRC = 11
# Slots of the environment vector.
(E_AMB, E_LX, E_LY, E_FOGINV, E_FLOOR_MAT, E_FLOOR_SU, E_FLOOR_SV, E_CEIL_ON, E_CEIL_H,
 E_CEIL_MAT, E_CEIL_SU, E_CEIL_SV) = range(12)
NENV = 12
SKYLINE_BINS = 2048
#: Solid colours every scene carries, for distractors added at run time.
PEOPLE_MATERIALS = ("red", "blue", "green", "yellow", "black")


@dataclass
class Geometry:
    """The solid geometry of a world (no textures): what collisions and plots need."""

    seg: np.ndarray                 # (Ns, NSEG) float64
    circ: np.ndarray                # (Nc, NCIRC) float64 — static cylinders only
    material_names: list[str]       # index -> material name
    seg_kind: np.ndarray            # (Ns,) int: 0 wall, 1 box face, 2 panel
    circ_kind: np.ndarray           # (Nc,) int: 0 cylinder, 1 trunk, 2 crown


@dataclass
class Scene:
    """Geometry plus textures and environment, for one colour mode."""

    world: World
    geometry: Geometry
    colour: bool
    atlas: np.ndarray               # (T, C) float32
    levels: np.ndarray              # (M, L, 3) int64: offset, width, height of each mip level
    scales: np.ndarray              # (M, L, 2) float64: level size / level-0 size
    nlev: np.ndarray                # (M,) int64
    env: np.ndarray                 # (NENV,) float64
    sky_horizon: np.ndarray         # (C,) float32
    sky_zenith: np.ndarray          # (C,) float32
    fog_colour: np.ndarray          # (C,) float32
    skyline_tan: np.ndarray         # (SKYLINE_BINS,) float64 (-1 when there is no skyline)
    skyline_colour: np.ndarray      # (C,) float32
    distractor_base: np.ndarray     # (Nd, NCIRC) float64: cylinders of the world's distractors
    distractors: tuple[Distractor, ...]
    mapping: dict                   # material name -> (height, width, texels_per_m or None)

    @property
    def channels(self) -> int:
        return 3 if self.colour else 1

    def material_index(self, name: str) -> int:
        return self.geometry.material_names.index(name)


# --------------------------------------------------------------------- geometry
def _shade(nx: float, ny: float, world: World) -> float:
    """Half-Lambert shading of a vertical face of normal (nx, ny): soft, never black."""
    a = math.radians(world.light_azimuth)
    return world.ambient + (1.0 - world.ambient) * (0.5 + 0.5 * (nx * math.cos(a) + ny * math.sin(a)))


def _add_face(rows, kinds, kind, a, b, zb, zt, mat, tex_size, u0, world):
    """One vertical rectangle from a to b; ``u0`` metres of texture already used
    along a polyline so that the texture continues around corners."""
    ex, ey = b[0] - a[0], b[1] - a[1]
    length = math.hypot(ex, ey)
    if length < 1e-9:
        return u0
    h, w, tpm = tex_size
    if tpm is None:               # fit: one picture stretched over the face
        su, sv, ou, ov, fit = w / length, h / (zt - zb), 0.0, -zb * h / (zt - zb), 1.0
    else:
        su, sv, ou, ov, fit = tpm[0], tpm[1], u0 * tpm[0], 0.0, 0.0
    nx, ny = -ey / length, ex / length
    rows.append((a[0], a[1], b[0], b[1], zb, zt, mat, su, sv, ou, ov, length,
                 _shade(nx, ny, world), _shade(-nx, -ny, world), fit))
    kinds.append(kind)
    return u0 + length


def _circle_row(c, r, zb, zt, mat, tex_size):
    h, w, tpm = tex_size
    if tpm is None:
        su, sv, ov, fit = w / (2 * math.pi * r), h / (zt - zb), -zb * h / (zt - zb), 1.0
    else:
        su, sv, ov, fit = tpm[0], tpm[1], 0.0, 0.0
    return (c[0], c[1], r, zb, zt, mat, su, sv, 0.0, ov, fit)


def _clip_top(zt: float, world: World) -> float:
    # Nothing reaches above the ceiling: keeps the front-to-back painting exact.
    return min(zt, world.ceiling_height) if world.ceiling_height is not None else zt


class _Builder:
    """Builds the geometry and the textures of a world together (the texture sizes
    set the mapping of 'fit' faces)."""

    def __init__(self, world: World):
        self.world = world
        self.names: list[str] = []
        self.textures: list[tx.Texture] = []

    def mat(self, name: str) -> tuple[int, tuple]:
        if name not in self.names:
            m = self.world.materials.get(name) or standard_material(name)
            t = tx.make_texture(m.kind, m.params, tx.material_rng(self.world.seed, name))
            self.names.append(name)
            self.textures.append(t)
        i = self.names.index(name)
        t = self.textures[i]
        return i, (t.rgb.shape[0], t.rgb.shape[1], t.texels_per_m)

    def geometry(self) -> Geometry:
        w = self.world
        rows, kinds = [], []
        for wall in w.walls:
            i, size = self.mat(wall.material)
            pts = list(wall.points) + ([wall.points[0]] if wall.closed else [])
            u = 0.0
            for a, b in zip(pts[:-1], pts[1:]):
                u = _add_face(rows, kinds, 0, a, b, wall.bottom, _clip_top(wall.top, w), i, size, u, w)
        for box in w.boxes:
            cx, cy = box.centre
            hx, hy = box.size[0] / 2, box.size[1] / 2
            ca, sa = math.cos(math.radians(box.angle)), math.sin(math.radians(box.angle))
            corners = [(cx + ca * x - sa * y, cy + sa * x + ca * y) for x, y in ((-hx, -hy), (hx, -hy), (hx, hy), (-hx, hy))]
            u = 0.0
            for k in range(4):
                i, size = self.mat(box.materials[k])
                # counter-clockwise corners: the outside is on the right of each edge
                u = _add_face(rows, kinds, 1, corners[k], corners[(k + 1) % 4], box.bottom,
                              _clip_top(box.top, w), i, size, u, w)
        for p in w.panels:
            i, size = self.mat(p.material)
            _add_face(rows, kinds, 2, p.start, p.end, p.bottom, _clip_top(p.top, w), i, size, 0.0, w)
        circ, ckinds = [], []
        for c in w.cylinders:
            i, size = self.mat(c.material)
            circ.append(_circle_row(c.centre, c.radius, c.bottom, _clip_top(c.top, w), i, size))
            ckinds.append(0)
        for t in w.trees:
            i, size = self.mat(t.trunk)
            circ.append(_circle_row(t.centre, t.trunk_radius, 0.0, _clip_top(t.crown_bottom + 0.3, w), i, size))
            ckinds.append(1)
            i, size = self.mat(t.crown)
            circ.append(_circle_row(t.centre, t.crown_radius, t.crown_bottom, _clip_top(t.height, w), i, size))
            ckinds.append(2)
        seg = np.array(rows, np.float64).reshape(-1, NSEG)
        cir = np.array(circ, np.float64).reshape(-1, NCIRC)
        return Geometry(seg, cir, self.names, np.array(kinds, np.int64), np.array(ckinds, np.int64))

    def distractor_rows(self, distractors) -> np.ndarray:
        rows = []
        for d in distractors:
            i, size = self.mat(d.material)
            rows.append(_circle_row(d.path[0], d.radius, 0.0, _clip_top(d.height, self.world), i, size))
        return np.array(rows, np.float64).reshape(-1, NCIRC)


def _skyline(world: World) -> np.ndarray:
    if world.skyline_height is None:
        return np.full(SKYLINE_BINS, -1.0)
    rng = np.random.default_rng([world.seed & 0xFFFFFFFF, world.skyline_seed])
    n = tx.tile_noise(1, SKYLINE_BINS, (1, 24), rng, octaves=4)[0]
    elev = world.skyline_height * np.clip(0.55 + 0.45 * n, 0.05, 1.0)
    return np.tan(np.radians(elev))


def _col(c, colour: bool) -> np.ndarray:
    c = np.asarray(c, np.float64)
    return (c if colour else np.array([c @ tx.LUMA])).astype(np.float32)


def build_scene(world: World, colour: bool) -> Scene:
    b = _Builder(world)
    geom = b.geometry()
    floor_i, floor_size = b.mat(world.floor_material)
    ceil_i, ceil_size = (b.mat(world.ceiling_material) if world.ceiling_material else (0, (1, 1, (1.0, 1.0))))
    dist_rows = b.distractor_rows(world.distractors)
    for name in PEOPLE_MATERIALS:
        b.mat(name)
    geom.material_names = b.names
    atlas_builder = tx.AtlasBuilder()
    for t in b.textures:
        atlas_builder.add(t)
    atlas, levels, scales, nlev = atlas_builder.build(grey=not colour)
    env = np.zeros(NENV, np.float64)
    a = math.radians(world.light_azimuth)
    env[E_AMB], env[E_LX], env[E_LY] = world.ambient, math.cos(a), math.sin(a)
    env[E_FOGINV] = 0.0 if world.fog_distance is None else 1.0 / world.fog_distance
    ftpm = floor_size[2] or (1.0, 1.0)
    env[E_FLOOR_MAT], env[E_FLOOR_SU], env[E_FLOOR_SV] = floor_i, ftpm[0], ftpm[1]
    if world.ceiling_height is not None:
        ctpm = ceil_size[2] or (1.0, 1.0)
        env[E_CEIL_ON], env[E_CEIL_H] = 1.0, world.ceiling_height
        env[E_CEIL_MAT], env[E_CEIL_SU], env[E_CEIL_SV] = ceil_i, ctpm[0], ctpm[1]
    fog = world.fog_colour if world.fog_colour is not None else world.sky_horizon
    return Scene(world=world, geometry=geom, colour=colour, atlas=atlas, levels=levels, scales=scales,
                 nlev=nlev, env=env, sky_horizon=_col(world.sky_horizon, colour),
                 sky_zenith=_col(world.sky_zenith, colour), fog_colour=_col(fog, colour),
                 skyline_tan=_skyline(world), skyline_colour=_col(world.skyline_colour, colour),
                 distractor_base=dist_rows, distractors=world.distractors,
                 mapping={n: (t.rgb.shape[0], t.rgb.shape[1], t.texels_per_m) for n, t in zip(b.names, b.textures)})


def distractor_rows(scene: Scene, distractors) -> np.ndarray:
    """Cylinder rows for distractors whose materials the scene already has
    (e.g. :data:`PEOPLE_MATERIALS`)."""
    rows = []
    for d in distractors:
        top = _clip_top(d.height, scene.world)
        rows.append(_circle_row(d.path[0], d.radius, 0.0, top, scene.material_index(d.material),
                                scene.mapping[d.material]))
    return np.array(rows, np.float64).reshape(-1, NCIRC)


# Scenes live as long as a renderer (or a robot) uses them: a weak cache, so that
# worlds made on the fly (tests, sweeps over world files) do not pile up.
_cache: "weakref.WeakValueDictionary[tuple, Scene]" = weakref.WeakValueDictionary()
_lock = threading.Lock()


def get_scene(world: World, colour: bool) -> Scene:
    """The scene of ``world`` in grey or RGB, built once and shared (read-only)
    while someone holds it."""
    key = (id(world), bool(colour))
    with _lock:
        s = _cache.get(key)
        if s is not None and s.world is world:
            return s
    s = build_scene(world, colour)
    with _lock:
        _cache[key] = s
    return s


# ------------------------------------------------------------- moving distractors
def path_position(path: np.ndarray, closed: bool, s: np.ndarray) -> np.ndarray:
    """Points at arc length ``s`` (array) along a polyline; an open path is walked
    to and fro, a closed one round and round."""
    pts = np.asarray(path, np.float64)
    if closed:
        pts = np.vstack([pts, pts[:1]])
    seg = np.diff(pts, axis=0)
    lens = np.hypot(seg[:, 0], seg[:, 1])
    total = lens.sum()
    s = np.asarray(s, np.float64)
    if closed:
        s = np.mod(s, total)
    else:
        s = np.mod(s, 2 * total)
        s = np.where(s > total, 2 * total - s, s)
    cum = np.concatenate([[0.0], np.cumsum(lens)])
    k = np.clip(np.searchsorted(cum, s, side="right") - 1, 0, len(lens) - 1)
    f = (s - cum[k]) / np.where(lens[k] > 0, lens[k], 1.0)
    return pts[k] + seg[k] * f[..., None]


class DistractorPaths:
    """The paths of a set of distractors, precomputed so that their positions at
    a time cost a few vectorised operations (no Python loop per distractor)."""

    def __init__(self, distractors):
        self.n = len(distractors)
        paths = [np.vstack([d.path, d.path[:1]]) if d.closed else np.asarray(d.path, np.float64)
                 for d in distractors]
        m = max((len(p) for p in paths), default=2)
        self.pts = np.zeros((self.n, m, 2))
        self.cum = np.full((self.n, m), np.inf)
        self.total = np.zeros(self.n)
        for i, p in enumerate(paths):
            lens = np.hypot(*np.diff(p, axis=0).T)
            self.pts[i, :len(p)] = p
            self.pts[i, len(p):] = p[-1]
            self.cum[i, :len(p)] = np.concatenate([[0.0], np.cumsum(lens)])
            self.total[i] = lens.sum()
        self.closed = np.array([d.closed for d in distractors], bool)
        self.speed = np.array([d.speed for d in distractors], np.float64)
        self.phase = np.array([d.phase for d in distractors], np.float64)
        self._rows = np.arange(self.n)

    def positions(self, t: float) -> np.ndarray:
        """(n, 2) positions at ``t`` seconds: open paths to and fro, closed ones round."""
        s = self.phase + self.speed * t
        tot = np.where(self.total > 0, self.total, 1.0)
        s = np.where(self.closed, np.mod(s, tot), np.mod(s, 2 * tot))
        s = np.where(~self.closed & (s > tot), 2 * tot - s, s)
        k = np.clip((self.cum[:, 1:] <= s[:, None]).sum(axis=1), 0, self.cum.shape[1] - 2)
        r = self._rows
        c0, c1 = self.cum[r, k], self.cum[r, k + 1]
        ok = np.isfinite(c1) & (c1 > c0)                     # a real segment (not padding)
        f = np.where(ok, (s - c0) / np.where(ok, c1 - c0, 1.0), 0.0)
        return self.pts[r, k] + (self.pts[r, k + 1] - self.pts[r, k]) * f[:, None]


def distractor_positions(distractors, t: float) -> np.ndarray:
    """(n, 2) positions of the distractors at time ``t`` seconds."""
    return DistractorPaths(distractors).positions(t)


__all__ = ["Scene", "Geometry", "build_scene", "distractor_rows", "PEOPLE_MATERIALS", "get_scene", "path_position", "DistractorPaths",
           "distractor_positions"]
