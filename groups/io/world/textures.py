"""Procedural textures of the synthetic world, their mip pyramids and the atlas the
ray caster samples.

A texture is an RGB float32 image whose row index grows with *height* (row 0 is
the bottom of a wall) and whose column index grows along the wall. Sizes are
powers of two so that wrapping is a bit mask in the kernel. Tiling textures cover
``tile`` metres (width, height) and repeat; ``poster`` textures are stretched over
the face they are put on ("fit" mapping).

Every texture kind declares its parameters once in :data:`KINDS` (default and
kind of value); :mod:`.description` validates world files against it. Generation
is vectorised numpy and seeded: the same world seed and material name always give
the same texels, independent of the order in which materials are built.
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

# Kinds of parameter values (checked by description.py)
COLOUR, NUMBER, PAIR, BOOL, INT = "colour", "number", "pair", "bool", "int"

#: texture kind -> {parameter: (default, value kind)}. ``tile`` is the repeat size in
#: metres (width along the wall, height); ``density`` texels per metre at level 0.
KINDS: dict[str, dict[str, tuple]] = {
    "solid": {"colour": ((0.7, 0.7, 0.7), COLOUR)},
    "noise": {"colour": ((0.75, 0.73, 0.7), COLOUR), "colour2": (None, COLOUR),
              "scale": ((0.3, 0.3), PAIR), "contrast": (0.25, NUMBER),
              "tile": ((2.0, 2.0), PAIR), "density": (64.0, NUMBER)},
    "bricks": {"colour": ((0.62, 0.28, 0.2), COLOUR), "colour2": ((0.78, 0.76, 0.72), COLOUR),
               "brick": ((0.25, 0.075), PAIR), "mortar": (0.012, NUMBER),
               "variation": (0.18, NUMBER), "density": (128.0, NUMBER)},
    "stripes": {"colour": ((0.85, 0.85, 0.8), COLOUR), "colour2": ((0.25, 0.3, 0.45), COLOUR),
                "width": ((0.15, 0.15), PAIR), "vertical": (True, BOOL), "density": (64.0, NUMBER)},
    "checker": {"colour": ((0.9, 0.9, 0.9), COLOUR), "colour2": ((0.15, 0.15, 0.15), COLOUR),
                "size": (0.5, NUMBER), "density": (32.0, NUMBER)},
    "tiles": {"colour": ((0.8, 0.78, 0.72), COLOUR), "colour2": ((0.45, 0.43, 0.4), COLOUR),
              "size": ((0.4, 0.4), PAIR), "grout": (0.015, NUMBER), "variation": (0.06, NUMBER),
              "density": (64.0, NUMBER)},
    "wood": {"colour": ((0.55, 0.38, 0.22), COLOUR), "colour2": ((0.35, 0.22, 0.12), COLOUR),
             "tile": ((1.0, 2.0), PAIR), "density": (64.0, NUMBER)},
    "windows": {"colour": ((0.72, 0.68, 0.6), COLOUR), "colour2": ((0.16, 0.2, 0.28), COLOUR),
                "storey": ((3.0, 3.2), PAIR), "window": ((1.6, 1.6), PAIR), "lit": (0.25, NUMBER),
                "density": (16.0, NUMBER)},
    "foliage": {"colour": ((0.22, 0.42, 0.16), COLOUR), "colour2": ((0.08, 0.2, 0.06), COLOUR),
                "scale": ((0.4, 0.4), PAIR), "tile": ((4.0, 4.0), PAIR), "density": (32.0, NUMBER)},
    "poster": {"colour": (None, COLOUR), "seed": (0, INT), "pixels": (128, INT)},
}

#: Materials every world may use without declaring them.
STANDARD_MATERIALS: dict[str, dict] = {
    "white": {"texture": "noise", "colour": (0.88, 0.87, 0.84), "contrast": 0.06},
    "plaster": {"texture": "noise", "colour": (0.82, 0.79, 0.72), "contrast": 0.07, "scale": (0.2, 0.2)},
    "concrete": {"texture": "noise", "colour": (0.6, 0.6, 0.58), "contrast": 0.2, "scale": (0.15, 0.15)},
    "bricks": {"texture": "bricks"},
    "wood": {"texture": "wood"},
    "grass": {"texture": "noise", "colour": (0.3, 0.5, 0.2), "colour2": (0.18, 0.32, 0.1),
              "contrast": 1.0, "scale": (0.6, 0.6), "tile": (8.0, 8.0), "density": 16.0},
    "asphalt": {"texture": "noise", "colour": (0.38, 0.38, 0.4), "contrast": 0.15,
                "scale": (0.1, 0.1), "density": 32.0},
    "lino": {"texture": "tiles", "colour": (0.62, 0.6, 0.55), "colour2": (0.5, 0.48, 0.44),
             "size": (0.5, 0.5)},
    "ceiling_tiles": {"texture": "tiles", "colour": (0.9, 0.9, 0.88), "colour2": (0.7, 0.7, 0.68),
                      "size": (0.6, 0.6), "variation": 0.02},
    "foliage": {"texture": "foliage"},
    "bark": {"texture": "noise", "colour": (0.35, 0.25, 0.17), "contrast": 0.35, "scale": (0.05, 0.3),
             "tile": (1.0, 2.0), "density": 64.0},
    "glass": {"texture": "solid", "colour": (0.55, 0.68, 0.78)},
    "steel": {"texture": "noise", "colour": (0.66, 0.68, 0.7), "contrast": 0.08, "scale": (0.5, 0.02),
              "density": 64.0},
    "red": {"texture": "solid", "colour": (0.85, 0.1, 0.08)},
    "green": {"texture": "solid", "colour": (0.1, 0.65, 0.2)},
    "blue": {"texture": "solid", "colour": (0.1, 0.25, 0.85)},
    "yellow": {"texture": "solid", "colour": (0.95, 0.82, 0.1)},
    "black": {"texture": "solid", "colour": (0.05, 0.05, 0.05)},
}

MAX_SIDE = 512  # texels; larger textures are capped (and their density lowered)


@dataclass
class Texture:
    """One texture at level 0. ``texels_per_m`` is (along, up) for tiling textures,
    ``None`` for a "fit" texture stretched over its face."""

    rgb: np.ndarray                      # (h, w, 3) float32, row 0 = bottom
    texels_per_m: tuple[float, float] | None


def _pow2(n: float) -> int:
    n = max(1, int(round(n)))
    p = 1 << (n - 1).bit_length()
    # round to the nearer power of two (not always up) so sizes stay modest
    if p > 1 and (p - n) > (n - p // 2):
        p //= 2
    return int(min(max(p, 4), MAX_SIDE))


def material_rng(world_seed: int, name: str) -> np.random.Generator:
    """A generator that depends only on the world seed and the material name."""
    return np.random.default_rng([int(world_seed) & 0xFFFFFFFF, zlib.crc32(name.encode())])


def _grid(h: int, w: int):
    """Texel centre coordinates in [0, 1) (rows = up, cols = along)."""
    v = (np.arange(h, dtype=np.float64) + 0.5) / h
    u = (np.arange(w, dtype=np.float64) + 0.5) / w
    return v[:, None], u[None, :]


def tile_noise(h: int, w: int, cells: tuple[int, int], rng, octaves: int = 3) -> np.ndarray:
    """Tileable fractal value noise in about [-1, 1]: random lattices of
    ``cells`` (rows, cols) cells, smoothly interpolated with wrap-around, summed
    over octaves of doubling frequency and halving amplitude."""
    out = np.zeros((h, w))
    amp, total = 1.0, 0.0
    cy, cx = max(1, int(cells[0])), max(1, int(cells[1]))
    for _ in range(octaves):
        lat = rng.standard_normal((cy, cx))
        y = np.arange(h) * cy / h
        x = np.arange(w) * cx / w
        y0 = np.floor(y).astype(int)
        x0 = np.floor(x).astype(int)
        fy = y - y0
        fx = x - x0
        fy = fy * fy * (3 - 2 * fy)          # smoothstep: no visible lattice creases
        fx = fx * fx * (3 - 2 * fx)
        y1 = (y0 + 1) % cy
        x1 = (x0 + 1) % cx
        a = lat[y0[:, None], x0[None, :]]
        b = lat[y0[:, None], x1[None, :]]
        c = lat[y1[:, None], x0[None, :]]
        d = lat[y1[:, None], x1[None, :]]
        top = a + (b - a) * fx[None, :]
        bot = c + (d - c) * fx[None, :]
        out += amp * (top + (bot - top) * fy[:, None])
        total += amp
        amp *= 0.5
        cy, cx = min(cy * 2, h), min(cx * 2, w)
    return out / (total * 0.8)


def _mix(c1, c2, t) -> np.ndarray:
    """Per-texel blend of two colours by ``t`` (h, w) -> (h, w, 3)."""
    c1 = np.asarray(c1, np.float64)
    c2 = np.asarray(c2, np.float64)
    return c1 + (c2 - c1) * np.asarray(t)[..., None]


def _darker(c, f=0.6):
    return tuple(float(x) * f for x in c)


def _size(tile_m: tuple[float, float], density: float) -> tuple[int, int, tuple[float, float]]:
    w = _pow2(tile_m[0] * density)
    h = _pow2(tile_m[1] * density)
    return h, w, (w / tile_m[0], h / tile_m[1])


def make_texture(kind: str, p: dict, rng: np.random.Generator) -> Texture:
    """Generate the level-0 texture of ``kind`` with resolved params ``p``."""
    fn = _GENERATORS[kind]
    rgb, tpm = fn(p, rng)
    return Texture(np.clip(rgb, 0.0, 1.0).astype(np.float32), tpm)


def _solid(p, rng):
    rgb = np.empty((4, 4, 3))
    rgb[...] = p["colour"]
    return rgb, (1.0, 1.0)


def _noise(p, rng):
    h, w, tpm = _size(p["tile"], p["density"])
    sx, sz = p["scale"]
    cells = (max(1, round(p["tile"][1] / sz)), max(1, round(p["tile"][0] / sx)))
    n = tile_noise(h, w, cells, rng)
    c2 = p["colour2"]
    if c2 is None:  # luminance modulation around one colour
        rgb = np.asarray(p["colour"])[None, None, :] * (1.0 + p["contrast"] * n)[..., None]
    else:
        rgb = _mix(p["colour"], c2, np.clip(0.5 + 0.5 * p["contrast"] * n, 0, 1))
    return rgb, tpm


def _bricks(p, rng):
    bw, bh = p["brick"]
    nx, ny = 8, 16                       # bricks per tile along / up (even rows for the bond)
    tile = (bw * nx, bh * ny)
    h, w, tpm = _size(tile, p["density"])
    v, u = _grid(h, w)
    row = np.floor(v * ny).astype(int)                       # (h, 1)
    shift = np.where(row % 2 == 1, 0.5, 0.0)                 # running bond
    col_f = u * nx + shift                                   # (h, w)
    col = np.floor(col_f).astype(int) % nx
    fu = col_f - np.floor(col_f)
    fv = v * ny - row
    m_u = p["mortar"] / bw
    m_v = p["mortar"] / bh
    mortar = (fu < m_u) | (fv < m_v)
    shade = 1.0 + p["variation"] * rng.standard_normal((ny, nx))
    brick_shade = shade[row % ny, col]
    grain = 1.0 + 0.06 * tile_noise(h, w, (ny * 2, nx * 4), rng, octaves=2)
    rgb = np.asarray(p["colour"])[None, None, :] * (brick_shade * grain)[..., None]
    rgb[mortar] = np.asarray(p["colour2"]) * (1.0 + 0.05 * rng.standard_normal((int(mortar.sum()), 1)))
    return rgb, tpm


def _stripes(p, rng):
    sw = p["width"]
    tile = (sw[0] + sw[1], 1.0) if p["vertical"] else (1.0, sw[0] + sw[1])
    h, w, tpm = _size(tile, p["density"])
    v, u = _grid(h, w)
    if p["vertical"]:
        t = (u * (sw[0] + sw[1]) >= sw[0]) * np.ones_like(v)
    else:
        t = (v * (sw[0] + sw[1]) >= sw[0]) * np.ones_like(u)
    rgb = _mix(p["colour"], p["colour2"], t)
    rgb *= (1.0 + 0.03 * tile_noise(h, w, (4, 4), rng, octaves=2))[..., None]
    return rgb, tpm


def _checker(p, rng):
    s = p["size"]
    h, w, tpm = _size((2 * s, 2 * s), p["density"])
    v, u = _grid(h, w)
    t = ((np.floor(u * 2) + np.floor(v * 2)) % 2).astype(float)
    return _mix(p["colour"], p["colour2"], t), tpm


def _tiles(p, rng):
    sx, sy = p["size"]
    nx = ny = 4
    h, w, tpm = _size((sx * nx, sy * ny), p["density"])
    v, u = _grid(h, w)
    fu = (u * nx) % 1.0
    fv = (v * ny) % 1.0
    gu, gv = p["grout"] / sx, p["grout"] / sy
    grout = (fu < gu) | (fv < gv)                      # (h, w) by broadcasting
    shade = 1.0 + p["variation"] * rng.standard_normal((ny, nx))
    tile_shade = shade[np.floor(v * ny).astype(int) % ny, np.floor(u * nx).astype(int) % nx]
    rgb = np.asarray(p["colour"])[None, None, :] * tile_shade[..., None]
    rgb *= (1.0 + 0.04 * tile_noise(h, w, (8, 8), rng, octaves=2))[..., None]
    rgb[grout] = p["colour2"]
    return rgb, tpm


def _wood(p, rng):
    h, w, tpm = _size(p["tile"], p["density"])
    # vertical grain: noise stretched along the height, plus fine streaks
    n = tile_noise(h, w, (2, 24), rng) + 0.5 * tile_noise(h, w, (4, 96), rng, octaves=2)
    t = 0.5 + 0.5 * np.sin(6.0 * n)
    return _mix(p["colour"], p["colour2"], 0.6 * t), tpm


def _windows(p, rng):
    sw, sh = p["storey"]
    ww, wh = p["window"]
    nx, ny = 4, 4
    h, w, tpm = _size((sw * nx, sh * ny), p["density"])
    v, u = _grid(h, w)
    fu = (u * nx) % 1.0 * sw                   # metres inside the bay
    fv = (v * ny) % 1.0 * sh
    x0 = (sw - ww) / 2
    y0 = (sh - wh) / 2 + 0.2
    glass = (fu >= x0) & (fu < x0 + ww) & (fv >= y0) & (fv < y0 + wh)
    frame = (fu >= x0 - 0.08) & (fu < x0 + ww + 0.08) & (fv >= y0 - 0.08) & (fv < y0 + wh + 0.08) & ~glass
    lit = rng.random((ny, nx)) < p["lit"]
    bay_lit = lit[np.floor(v * ny).astype(int) % ny, np.floor(u * nx).astype(int) % nx]
    facade = 1.0 + 0.08 * tile_noise(h, w, (8, 8), rng, octaves=2)
    rgb = np.asarray(p["colour"])[None, None, :] * facade[..., None]
    g = np.asarray(p["colour2"])
    rgb[glass] = g
    rgb[glass & bay_lit] = (0.95, 0.88, 0.6)
    rgb[frame] = _darker(p["colour"], 0.55)
    return rgb, tpm


def _foliage(p, rng):
    h, w, tpm = _size(p["tile"], p["density"])
    sx, sz = p["scale"]
    cells = (max(1, round(p["tile"][1] / sz)), max(1, round(p["tile"][0] / sx)))
    n = tile_noise(h, w, cells, rng, octaves=4)
    speck = rng.random((h, w)) < 0.08
    t = np.clip(0.5 + 0.6 * n, 0, 1)
    t[speck] = 1.0
    return _mix(p["colour"], p["colour2"], t), tpm


def _poster(p, rng):
    """A distinct picture: a coloured background, a border, two to four saturated
    shapes and lines of dark 'text' — the kind of poster that makes a good visual
    landmark (strong, unique gradients)."""
    n = _pow2(p["pixels"])
    r = np.random.default_rng([p["seed"] & 0xFFFFFFFF, int(rng.integers(1 << 31))])
    v, u = _grid(n, n)
    v = np.broadcast_to(v, (n, n))
    u = np.broadcast_to(u, (n, n))
    bg = p["colour"] if p["colour"] is not None else tuple(0.55 + 0.4 * r.random(3))
    rgb = np.empty((n, n, 3))
    rgb[...] = bg
    hue = r.random()
    for k in range(int(r.integers(2, 5))):
        col = _hsv((hue + 0.25 * k + 0.1 * r.random()) % 1.0, 0.75 + 0.25 * r.random(), 0.35 + 0.6 * r.random())
        cx, cy = r.uniform(0.2, 0.8, 2)
        sx, sy = r.uniform(0.08, 0.3, 2)
        shape = r.integers(3)
        if shape == 0:
            m = (np.abs(u - cx) < sx) & (np.abs(v - cy) < sy)
        elif shape == 1:
            m = (u - cx) ** 2 + (v - cy) ** 2 < sx ** 2
        else:  # triangle
            m = (v > cy - sy) & (np.abs(u - cx) < (cy + sy - v) * sx / (2 * sy))
        rgb[m] = col
    # 'text' lines near the bottom (row 0 = bottom of the poster)
    for line in range(int(r.integers(2, 5))):
        y = 0.08 + 0.07 * line
        length = r.uniform(0.3, 0.8)
        m = (np.abs(v - y) < 0.018) & (u > 0.1) & (u < 0.1 + length) & ((u * 37) % 1.0 < 0.8)
        rgb[m] = (0.08, 0.08, 0.1)
    border = (u < 0.03) | (u > 0.97) | (v < 0.03) | (v > 0.97)
    rgb[border] = _darker(bg, 0.35)
    return rgb, None


def _hsv(h, s, v):
    i = int(h * 6) % 6
    f = h * 6 - int(h * 6)
    p, q, t = v * (1 - s), v * (1 - f * s), v * (1 - (1 - f) * s)
    return [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)][i]


_GENERATORS = {"solid": _solid, "noise": _noise, "bricks": _bricks, "stripes": _stripes,
               "checker": _checker, "tiles": _tiles, "wood": _wood, "windows": _windows,
               "foliage": _foliage, "poster": _poster}


def mip_pyramid(img: np.ndarray) -> list[np.ndarray]:
    """Box-filtered levels, each half the size of the previous one (a dimension
    that reached 1 stays 1), down to 1×1. Averaging wraps like the texture."""
    levels = [img]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        a = levels[-1]
        if a.shape[0] > 1:
            a = 0.5 * (a[0::2] + a[1::2])
        if a.shape[1] > 1:
            a = 0.5 * (a[:, 0::2] + a[:, 1::2])
        levels.append(a.astype(np.float32))
    return levels


LUMA = np.array([0.299, 0.587, 0.114])


class AtlasBuilder:
    """Packs textures and their mip levels into one flat texel array.

    ``levels[m, l] = (offset, width, height)`` and ``scales[m, l] = (w_l / w_0,
    h_l / h_0)`` let the kernel address level ``l`` of material ``m`` as
    ``atlas[offset + (iu & (width-1)) * height + (iv & (height-1))]``: texels are
    stored column-major, so that the pixels of one panorama column, which climb a
    wall, read neighbouring texels."""

    def __init__(self):
        self._textures: list[Texture] = []

    def add(self, tex: Texture) -> int:
        self._textures.append(tex)
        return len(self._textures) - 1

    def build(self, grey: bool):
        pyramids = [mip_pyramid(t.rgb) for t in self._textures]
        nlev_max = max(len(p) for p in pyramids)
        m = len(pyramids)
        levels = np.zeros((m, nlev_max, 3), np.int64)
        scales = np.ones((m, nlev_max, 2), np.float64)
        nlev = np.zeros(m, np.int64)
        chunks = []
        off = 0
        for i, pyr in enumerate(pyramids):
            h0, w0 = pyr[0].shape[:2]
            nlev[i] = len(pyr)
            for lvl in range(nlev_max):
                a = pyr[min(lvl, len(pyr) - 1)]
                if lvl < len(pyr):
                    chunks.append(a.transpose(1, 0, 2).reshape(-1, 3))   # column-major
                    levels[i, lvl] = (off, a.shape[1], a.shape[0])
                    off += a.shape[0] * a.shape[1]
                else:
                    levels[i, lvl] = levels[i, len(pyr) - 1]
                scales[i, lvl] = (levels[i, lvl, 1] / w0, levels[i, lvl, 2] / h0)
        rgb = np.concatenate(chunks).astype(np.float32)
        atlas = (rgb @ LUMA).astype(np.float32)[:, None] if grey else rgb
        return np.ascontiguousarray(atlas), levels, scales, nlev


__all__ = ["KINDS", "STANDARD_MATERIALS", "Texture", "make_texture", "mip_pyramid",
           "material_rng", "tile_noise", "AtlasBuilder", "LUMA"]
