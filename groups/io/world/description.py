"""World descriptions: the file format of the synthetic world, its validation with
errors that name the file, line and field, and loading (built-ins or YAML/JSON).

A world is a 2-D floor plan of objects with heights (2.5-D), textured by named
materials, with a floor, a sky or a ceiling, and optional fog, far skyline,
moving distractors, named places and routes. Frame: ``x`` east, ``y`` north, in
metres; headings and angles in the file are in **degrees**, counter-clockwise from
``+x``. Heights ``z`` are metres above the floor.

```yaml
world: my_room                   # name (required)
doc: a 5 x 6 m working room      # optional text
seed: 0                          # procedural textures (same seed = same texels)
area: [0, 0, 5, 6]               # xmin, ymin, xmax, ymax of the free space (default: bounds)
camera_height: 1.0               # m above the floor
start: [2.5, 3.0, 90]            # x, y, heading (deg): where a robot starts by default
sky: {horizon: [0.8, 0.85, 0.9], zenith: [0.35, 0.5, 0.8]}
ceiling: {height: 2.7, material: ceiling_tiles}    # indoor; no ceiling = open sky
floor: lino                      # a material name (or {material: lino})
fog: 150                         # m, or {distance: 150, colour: [r, g, b]}
light: {azimuth: 30, ambient: 0.55}
skyline: {height: 3, colour: [0.45, 0.5, 0.55], seed: 1}   # far hills at infinity (deg)
materials:                       # adds to (or overrides) the standard materials
  red_bricks: {texture: bricks, colour: [0.6, 0.25, 0.2]}
  poster_a: {texture: poster, seed: 7}
  teal: [0.1, 0.6, 0.6]          # shorthand for a solid colour
objects:
  - {type: wall, points: [[0, 0], [5, 0], [5, 6], [0, 6]], closed: true, height: 2.7, material: plaster}
  - {type: box, centre: [1, 1], size: [0.6, 0.4], angle: 20, height: 0.9, material: wood}
  - {type: cylinder, centre: [4, 5], radius: 0.2, height: 1.2, material: red}
  - {type: panel, from: [0.01, 2], to: [0.01, 3], bottom: 1.0, top: 1.8, material: poster_a}
  - {type: tree, centre: [10, 3], height: 6, crown_radius: 1.5}
places: {goal: [2.5, 3.0]}
routes: {line: [[2.5, 0.6], [2.5, 5.4]], tour: {points: [[1, 1], [4, 1], [4, 5]], closed: true}}
distractors:                     # people walking to and fro along a path
  - {path: [[1, 1], [4, 5]], speed: 1.0, radius: 0.25, height: 1.7, material: blue}
```

Texture kinds and their parameters are declared in :data:`.textures.KINDS`; the
standard materials usable without declaration in :data:`.textures.STANDARD_MATERIALS`.
"""
from __future__ import annotations

import json
import math
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from neurosim import BuildError, SpecError
from neurosim.errors import did_you_mean
from neurosim.yamlio import Loader

from . import textures as tx

Point = tuple[float, float]


# --------------------------------------------------------------------------- model
@dataclass(frozen=True)
class Material:
    name: str
    kind: str
    params: dict


@dataclass(frozen=True)
class Wall:
    points: tuple[Point, ...]
    closed: bool
    bottom: float
    top: float
    material: str


@dataclass(frozen=True)
class Box:
    centre: Point
    size: Point
    angle: float            # deg
    bottom: float
    top: float
    materials: tuple[str, str, str, str]   # faces in corner order, from the -x,-y corner CCW


@dataclass(frozen=True)
class Cylinder:
    centre: Point
    radius: float
    bottom: float
    top: float
    material: str


@dataclass(frozen=True)
class Panel:
    start: Point
    end: Point
    bottom: float
    top: float
    material: str


@dataclass(frozen=True)
class Tree:
    centre: Point
    height: float
    trunk_radius: float
    crown_radius: float
    crown_bottom: float
    trunk: str
    crown: str


@dataclass(frozen=True)
class Distractor:
    path: tuple[Point, ...]
    closed: bool
    speed: float            # m/s
    radius: float
    height: float
    material: str
    phase: float            # m along the path at t = 0


@dataclass(frozen=True)
class Route:
    points: tuple[Point, ...]
    closed: bool


@dataclass(frozen=True)
class World:
    """A validated world (pure data; :mod:`.scene` turns it into arrays)."""

    name: str
    source: str                       # file path or "built-in world 'room'"
    doc: str = ""
    seed: int = 0
    area: tuple[float, float, float, float] = (0.0, 0.0, 1.0, 1.0)
    camera_height: float = 1.0
    start: tuple[float, float, float] = (0.0, 0.0, 0.0)   # x, y, heading deg
    sky_horizon: tuple = (0.8, 0.85, 0.9)
    sky_zenith: tuple = (0.35, 0.5, 0.8)
    ceiling_height: float | None = None
    ceiling_material: str | None = None
    floor_material: str = "concrete"
    fog_distance: float | None = None
    fog_colour: tuple | None = None
    light_azimuth: float = 30.0
    ambient: float = 0.55
    skyline_height: float | None = None   # deg
    skyline_colour: tuple = (0.45, 0.5, 0.55)
    skyline_seed: int = 0
    materials: dict = field(default_factory=dict)      # name -> Material (all that are used)
    walls: tuple[Wall, ...] = ()
    boxes: tuple[Box, ...] = ()
    cylinders: tuple[Cylinder, ...] = ()
    panels: tuple[Panel, ...] = ()
    trees: tuple[Tree, ...] = ()
    distractors: tuple[Distractor, ...] = ()
    places: dict = field(default_factory=dict)          # name -> (x, y)
    routes: dict = field(default_factory=dict)          # name -> Route

    def place(self, name: str) -> Point:
        try:
            return self.places[name]
        except KeyError:
            raise SpecError(f"world '{self.name}' ({self.source}): no place '{name}'"
                            f"{did_you_mean(name, self.places)} (places: "
                            f"{', '.join(self.places) or 'none'})") from None

    def route(self, name: str) -> Route:
        try:
            return self.routes[name]
        except KeyError:
            raise SpecError(f"world '{self.name}' ({self.source}): no route '{name}'"
                            f"{did_you_mean(name, self.routes)} (routes: "
                            f"{', '.join(self.routes) or 'none'})") from None


# ------------------------------------------------------------ errors and marks
class _Src:
    """Where a value came from: the file (or built-in) and the line of each field."""

    def __init__(self, label: str, lines: dict[tuple, int] | None = None):
        self.label = label
        self.lines = lines or {}

    def at(self, path: tuple) -> str:
        line = None
        p = path
        while p and line is None:
            line = self.lines.get(p)
            p = p[:-1]
        loc = f"{self.label}:{line}" if line else self.label
        return f"{loc} {_fmt_path(path)}" if path else loc

    def error(self, path: tuple, text: str) -> SpecError:
        return SpecError(f"{self.at(path)}: {text}")


def _fmt_path(path: tuple) -> str:
    out = ""
    for p in path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


def _line_map(node, path=(), lines=None) -> dict[tuple, int]:
    """Path (keys and indices) -> 1-based line of every node of a composed YAML tree."""
    if lines is None:
        lines = {}
    lines[path] = node.start_mark.line + 1
    if isinstance(node, yaml.MappingNode):
        for k, v in node.value:
            key = k.value
            lines[path + (key,)] = k.start_mark.line + 1
            _line_map(v, path + (key,), lines)
            lines[path + (key,)] = k.start_mark.line + 1
    elif isinstance(node, yaml.SequenceNode):
        for i, v in enumerate(node.value):
            _line_map(v, path + (i,), lines)
    return lines


def read_world_file(path: Path) -> tuple[Any, _Src]:
    """Parse a YAML or JSON world file; syntax errors name the file and line."""
    label = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise BuildError(f"{label}: world file not found") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BuildError(f"{label}: cannot read the world file ({e})") from None
    if path.suffix.lower() == ".json":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as e:
            raise SpecError(f"{label}:{e.lineno}: not valid JSON ({e.msg})") from None
        # JSON is YAML: compose it again only for the line numbers
        try:
            lines = _line_map(yaml.compose(text, Loader=Loader))
        except yaml.YAMLError:
            lines = {}
        return data, _Src(label, lines)
    try:
        loader = Loader(text)          # 1e3 is a number, as in a network file
        try:
            node = loader.get_single_node()
            data = loader.construct_document(node) if node is not None else None
        finally:
            loader.dispose()
    except yaml.MarkedYAMLError as e:
        line = e.problem_mark.line + 1 if e.problem_mark else "?"
        raise SpecError(f"{label}:{line}: not valid YAML ({e.problem})") from None
    except yaml.YAMLError as e:
        raise SpecError(f"{label}: not valid YAML ({e})") from None
    return data, _Src(label, _line_map(node) if node is not None else {})


# --------------------------------------------------------------- value checks
def _num(src, path, v, *, low=None, high=None, positive=False) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise src.error(path, f"expected a number, got {v!r}")
    v = float(v)
    if positive and v <= 0:
        raise src.error(path, f"expected a positive number, got {v!r}")
    if low is not None and v < low:
        raise src.error(path, f"expected a number >= {low}, got {v!r}")
    if high is not None and v > high:
        raise src.error(path, f"expected a number <= {high}, got {v!r}")
    return v


def _int(src, path, v) -> int:
    if isinstance(v, bool) or not isinstance(v, int):
        raise src.error(path, f"expected an integer, got {v!r}")
    return int(v)


def _bool(src, path, v) -> bool:
    if not isinstance(v, bool):
        raise src.error(path, f"expected true or false, got {v!r}")
    return v


def _str(src, path, v) -> str:
    if not isinstance(v, str) or not v:
        raise src.error(path, f"expected a name (string), got {v!r}")
    return v


def _nums(src, path, v, n, what) -> tuple[float, ...]:
    if not isinstance(v, (list, tuple)) or len(v) != n:
        raise src.error(path, f"expected {what}, got {v!r}")
    return tuple(_num(src, path + (i,), x) for i, x in enumerate(v))


def _point(src, path, v) -> Point:
    return _nums(src, path, v, 2, "a point [x, y] in metres")


def _points(src, path, v, min_n=2) -> tuple[Point, ...]:
    if not isinstance(v, (list, tuple)) or len(v) < min_n:
        raise src.error(path, f"expected a list of at least {min_n} points [[x, y], ...], got {v!r}")
    return tuple(_point(src, path + (i,), p) for i, p in enumerate(v))


def _pair(src, path, v, positive=True) -> tuple[float, float]:
    if isinstance(v, (int, float)) and not isinstance(v, bool):
        x = _num(src, path, v, positive=positive)
        return (x, x)
    a = _nums(src, path, v, 2, "a number or a pair [a, b]")
    if positive and min(a) <= 0:
        raise src.error(path, f"expected positive numbers, got {v!r}")
    return a


def _colour(src, path, v) -> tuple[float, float, float]:
    if isinstance(v, str) and v.startswith("#") and len(v) == 7:
        try:
            return tuple(int(v[i:i + 2], 16) / 255.0 for i in (1, 3, 5))
        except ValueError:
            pass
    if isinstance(v, (list, tuple)) and len(v) == 3:
        c = tuple(_num(src, path + (i,), x) for i, x in enumerate(v))
        if all(0.0 <= x <= 1.0 for x in c):
            return c
    raise src.error(path, f"expected a colour [r, g, b] with values in [0, 1] or '#rrggbb', got {v!r}")


def _mapping(src, path, v, what="a mapping") -> dict:
    if not isinstance(v, dict):
        raise src.error(path, f"expected {what}, got {v!r}")
    return v


def _check_keys(src, path, d: dict, allowed, required=()):
    for k in d:
        if k not in allowed:
            raise src.error(path + (k,), f"unknown field{did_you_mean(str(k), allowed)} "
                                         f"(expected one of: {', '.join(allowed)})")
    for k in required:
        if k not in d:
            raise src.error(path, f"missing required field '{k}'")


# ---------------------------------------------------------------- the parser
_TOP = ("world", "doc", "seed", "area", "camera_height", "start", "sky", "ceiling", "floor",
        "fog", "light", "skyline", "materials", "objects", "places", "routes", "distractors")
_OBJECT_FIELDS = {
    "wall": (("points", "height"), ("type", "points", "closed", "height", "bottom", "material")),
    "box": (("centre", "size", "height"), ("type", "centre", "size", "angle", "height", "bottom", "material")),
    "cylinder": (("centre", "radius", "height"), ("type", "centre", "radius", "height", "bottom", "material")),
    "panel": (("from", "to", "top"), ("type", "from", "to", "bottom", "top", "material")),
    "tree": (("centre",), ("type", "centre", "height", "trunk_radius", "crown_radius", "crown_bottom",
                           "trunk", "crown")),
}


class _Parser:
    def __init__(self, data: Any, src: _Src):
        self.src = src
        self.d = _mapping(src, (), data, "a mapping with at least a 'world' name and 'objects'")
        _check_keys(src, (), self.d, _TOP, required=("world",))
        self.declared: dict[str, Material] = {}
        self.used: dict[str, Material] = {}

    # -- materials
    def _material_decl(self, name: str, v, path) -> Material:
        src = self.src
        if isinstance(v, (list, tuple, str)):
            return Material(name, "solid", {"colour": _colour(src, path, v)})
        v = _mapping(src, path, v, "a material {texture: kind, ...} or a colour [r, g, b]")
        kind = v.get("texture")
        if kind not in tx.KINDS:
            raise src.error(path + ("texture",), f"unknown texture kind {kind!r}"
                                                 f"{did_you_mean(str(kind), tx.KINDS)} "
                                                 f"(kinds: {', '.join(tx.KINDS)})")
        spec = tx.KINDS[kind]
        _check_keys(src, path, v, ("texture",) + tuple(spec))
        params = {}
        for key, (default, vk) in spec.items():
            if key not in v:
                params[key] = default
                continue
            val, p = v[key], path + (key,)
            if vk == tx.COLOUR:
                params[key] = None if val is None else _colour(src, p, val)
            elif vk == tx.NUMBER:
                params[key] = _num(src, p, val, low=0)
            elif vk == tx.PAIR:
                params[key] = _pair(src, p, val)
            elif vk == tx.BOOL:
                params[key] = _bool(src, p, val)
            elif vk == tx.INT:
                params[key] = _int(src, p, val)
        for key in ("density", "pixels"):
            if key in params and params[key] <= 0:
                raise src.error(path + (key,), f"expected a positive number, got {params[key]!r}")
        return Material(name, kind, params)

    def materials(self):
        mats = _mapping(self.src, ("materials",), self.d.get("materials", {}))
        for name, v in mats.items():
            self.declared[str(name)] = self._material_decl(str(name), v, ("materials", name))

    def material(self, ref, path, default: str) -> str:
        """Resolve a material reference (name or inline colour) and mark it used."""
        if ref is None:
            ref = default
        if isinstance(ref, (list, tuple)) or (isinstance(ref, str) and ref.startswith("#")):
            c = _colour(self.src, path, ref)
            name = "#%02x%02x%02x" % tuple(int(round(x * 255)) for x in c)
            self.used.setdefault(name, Material(name, "solid", {"colour": c}))
            return name
        if not isinstance(ref, str):
            raise self.src.error(path, f"expected a material name or a colour, got {ref!r}")
        if ref in self.declared:
            m = self.declared[ref]
        elif ref in tx.STANDARD_MATERIALS:
            m = self._material_decl(ref, tx.STANDARD_MATERIALS[ref], ("materials", ref))
        else:
            known = list(self.declared) + list(tx.STANDARD_MATERIALS)
            raise self.src.error(path, f"unknown material {ref!r}{did_you_mean(ref, known)} "
                                       f"(declare it under 'materials:' or use a standard one: "
                                       f"{', '.join(tx.STANDARD_MATERIALS)})")
        self.used[ref] = m
        return ref

    # -- objects
    def _z(self, o, path, bottom_key="bottom", top_key="height"):
        bottom = _num(self.src, path + (bottom_key,), o.get(bottom_key, 0.0), low=0)
        top = _num(self.src, path + (top_key,), o[top_key], positive=True)
        if top <= bottom:
            raise self.src.error(path + (top_key,), f"expected a top above the bottom ({bottom} m), got {top}")
        return bottom, top

    def objects(self):
        src = self.src
        objs = self.d.get("objects", [])
        if not isinstance(objs, list):
            raise src.error(("objects",), f"expected a list of objects, got {objs!r}")
        out = {"wall": [], "box": [], "cylinder": [], "panel": [], "tree": []}
        for i, o in enumerate(objs):
            path = ("objects", i)
            o = _mapping(src, path, o, "an object {type: wall|box|cylinder|panel|tree, ...}")
            kind = o.get("type")
            if kind not in _OBJECT_FIELDS:
                raise src.error(path + ("type",), f"unknown object type {kind!r}"
                                                  f"{did_you_mean(str(kind), _OBJECT_FIELDS)} "
                                                  f"(types: {', '.join(_OBJECT_FIELDS)})")
            required, allowed = _OBJECT_FIELDS[kind]
            _check_keys(src, path, o, allowed, required)
            if kind == "wall":
                b, t = self._z(o, path)
                out["wall"].append(Wall(_points(src, path + ("points",), o["points"]),
                                        _bool(src, path + ("closed",), o.get("closed", False)), b, t,
                                        self.material(o.get("material"), path + ("material",), "plaster")))
            elif kind == "box":
                b, t = self._z(o, path)
                m = o.get("material")
                if isinstance(m, list) and len(m) == 4 and all(isinstance(x, str) for x in m):
                    mats = tuple(self.material(x, path + ("material", j), "wood") for j, x in enumerate(m))
                else:
                    mats = (self.material(m, path + ("material",), "wood"),) * 4
                out["box"].append(Box(_point(src, path + ("centre",), o["centre"]),
                                      _pair(src, path + ("size",), o["size"]),
                                      _num(src, path + ("angle",), o.get("angle", 0.0)), b, t, mats))
            elif kind == "cylinder":
                b, t = self._z(o, path)
                out["cylinder"].append(Cylinder(_point(src, path + ("centre",), o["centre"]),
                                                _num(src, path + ("radius",), o["radius"], positive=True), b, t,
                                                self.material(o.get("material"), path + ("material",), "red")))
            elif kind == "panel":
                b, t = self._z(o, path, top_key="top")
                a = _point(src, path + ("from",), o["from"])
                e = _point(src, path + ("to",), o["to"])
                if a == e:
                    raise src.error(path + ("to",), "expected a panel end different from its start")
                out["panel"].append(Panel(a, e, b, t, self.material(o.get("material"), path + ("material",),
                                                                      "white")))
            else:
                h = _num(src, path + ("height",), o.get("height", 6.0), positive=True)
                cb = _num(src, path + ("crown_bottom",), o.get("crown_bottom", min(2.0, h / 2)), low=0)
                if cb >= h:
                    raise src.error(path + ("crown_bottom",), f"expected a crown bottom below the height ({h} m), "
                                                              f"got {cb}")
                out["tree"].append(Tree(_point(src, path + ("centre",), o["centre"]), h,
                                        _num(src, path + ("trunk_radius",), o.get("trunk_radius", 0.15), positive=True),
                                        _num(src, path + ("crown_radius",), o.get("crown_radius", 1.5), positive=True),
                                        cb, self.material(o.get("trunk"), path + ("trunk",), "bark"),
                                        self.material(o.get("crown"), path + ("crown",), "foliage")))
        return out

    def distractors(self):
        src = self.src
        ds = self.d.get("distractors", [])
        if not isinstance(ds, list):
            raise src.error(("distractors",), f"expected a list of distractors, got {ds!r}")
        out = []
        allowed = ("path", "closed", "speed", "radius", "height", "material", "phase")
        for i, o in enumerate(ds):
            path = ("distractors", i)
            o = _mapping(src, path, o, "a distractor {path: [[x, y], ...], speed: m/s, ...}")
            _check_keys(src, path, o, allowed, ("path",))
            out.append(Distractor(_points(src, path + ("path",), o["path"]),
                                  _bool(src, path + ("closed",), o.get("closed", False)),
                                  _num(src, path + ("speed",), o.get("speed", 1.0), positive=True),
                                  _num(src, path + ("radius",), o.get("radius", 0.25), positive=True),
                                  _num(src, path + ("height",), o.get("height", 1.7), positive=True),
                                  self.material(o.get("material"), path + ("material",), "blue"),
                                  _num(src, path + ("phase",), o.get("phase", 0.0), low=0)))
        return tuple(out)

    def named_points(self):
        src = self.src
        places = {}
        for k, v in _mapping(src, ("places",), self.d.get("places", {})).items():
            places[str(k)] = _point(src, ("places", k), v)
        routes = {}
        for k, v in _mapping(src, ("routes",), self.d.get("routes", {})).items():
            path = ("routes", k)
            if isinstance(v, dict):
                _check_keys(src, path, v, ("points", "closed"), ("points",))
                routes[str(k)] = Route(_points(src, path + ("points",), v["points"]),
                                       _bool(src, path + ("closed",), v.get("closed", False)))
            else:
                routes[str(k)] = Route(_points(src, path, v), False)
        return places, routes

    def parse(self) -> World:
        src, d = self.src, self.d
        name = _str(src, ("world",), d["world"])
        doc = d.get("doc", "")
        if not isinstance(doc, str):
            raise src.error(("doc",), f"expected a text, got {doc!r}")
        seed = _int(src, ("seed",), d.get("seed", 0))
        self.materials()
        objs = self.objects()
        distractors = self.distractors()
        places, routes = self.named_points()

        kw: dict[str, Any] = {}
        if "sky" in d:
            sky = _mapping(src, ("sky",), d["sky"])
            _check_keys(src, ("sky",), sky, ("horizon", "zenith"))
            if "horizon" in sky:
                kw["sky_horizon"] = _colour(src, ("sky", "horizon"), sky["horizon"])
            if "zenith" in sky:
                kw["sky_zenith"] = _colour(src, ("sky", "zenith"), sky["zenith"])
        if d.get("ceiling") is not None:
            c = _mapping(src, ("ceiling",), d["ceiling"], "a ceiling {height: m, material: name}")
            _check_keys(src, ("ceiling",), c, ("height", "material"), ("height",))
            kw["ceiling_height"] = _num(src, ("ceiling", "height"), c["height"], positive=True)
            kw["ceiling_material"] = self.material(c.get("material"), ("ceiling", "material"), "ceiling_tiles")
        fl = d.get("floor", "concrete")
        if isinstance(fl, dict):
            _check_keys(src, ("floor",), fl, ("material",), ("material",))
            kw["floor_material"] = self.material(fl["material"], ("floor", "material"), "concrete")
        else:
            kw["floor_material"] = self.material(fl, ("floor",), "concrete")
        if d.get("fog") is not None:
            f = d["fog"]
            if isinstance(f, dict):
                _check_keys(src, ("fog",), f, ("distance", "colour"), ("distance",))
                kw["fog_distance"] = _num(src, ("fog", "distance"), f["distance"], positive=True)
                if f.get("colour") is not None:
                    kw["fog_colour"] = _colour(src, ("fog", "colour"), f["colour"])
            else:
                kw["fog_distance"] = _num(src, ("fog",), f, positive=True)
        if "light" in d:
            li = _mapping(src, ("light",), d["light"])
            _check_keys(src, ("light",), li, ("azimuth", "ambient"))
            kw["light_azimuth"] = _num(src, ("light", "azimuth"), li.get("azimuth", 30.0))
            kw["ambient"] = _num(src, ("light", "ambient"), li.get("ambient", 0.55), low=0, high=1)
        if d.get("skyline") is not None:
            s = _mapping(src, ("skyline",), d["skyline"], "a skyline {height: deg, colour, seed}")
            _check_keys(src, ("skyline",), s, ("height", "colour", "seed"))
            kw["skyline_height"] = _num(src, ("skyline", "height"), s.get("height", 3.0), positive=True, high=45)
            if "colour" in s:
                kw["skyline_colour"] = _colour(src, ("skyline", "colour"), s["colour"])
            kw["skyline_seed"] = _int(src, ("skyline", "seed"), s.get("seed", 0))

        kw["camera_height"] = _num(src, ("camera_height",), d.get("camera_height", 1.0), positive=True)
        if kw.get("ceiling_height") is not None and kw["camera_height"] >= kw["ceiling_height"]:
            raise src.error(("camera_height",), f"expected a camera below the ceiling "
                                                f"({kw['ceiling_height']} m), got {kw['camera_height']}")
        area = self._area(objs)
        start = (0.5 * (area[0] + area[2]), 0.5 * (area[1] + area[3]), 90.0)
        if "start" in d:
            v = d["start"]
            if isinstance(v, (list, tuple)) and len(v) == 2:
                start = (*_point(src, ("start",), v), 90.0)
            else:
                start = _nums(src, ("start",), v, 3, "a start pose [x, y, heading_deg]")
        return World(name=name, source=src.label, doc=doc, seed=seed, area=area, start=start,
                     materials=dict(self.used), walls=tuple(objs["wall"]), boxes=tuple(objs["box"]),
                     cylinders=tuple(objs["cylinder"]), panels=tuple(objs["panel"]),
                     trees=tuple(objs["tree"]), distractors=distractors, places=places, routes=routes, **kw)

    def _area(self, objs) -> tuple[float, float, float, float]:
        src = self.src
        if "area" in self.d:
            a = _nums(src, ("area",), self.d["area"], 4, "an area [xmin, ymin, xmax, ymax]")
            if a[2] <= a[0] or a[3] <= a[1]:
                raise src.error(("area",), f"expected xmin < xmax and ymin < ymax, got {list(a)}")
            return a
        pts = [p for w in objs["wall"] for p in w.points]
        if not pts:
            pts = [o.centre for k in ("box", "cylinder", "tree") for o in objs[k]]
            pts += [p for o in objs["panel"] for p in (o.start, o.end)]
        if not pts:
            return (-5.0, -5.0, 5.0, 5.0)
        xs, ys = [p[0] for p in pts], [p[1] for p in pts]
        x0, x1, y0, y1 = min(xs), max(xs), min(ys), max(ys)
        if x1 - x0 < 1e-6:
            x0, x1 = x0 - 1, x1 + 1
        if y1 - y0 < 1e-6:
            y0, y1 = y0 - 1, y1 + 1
        return (x0, y0, x1, y1)


def standard_material(name: str) -> Material:
    """One of :data:`.textures.STANDARD_MATERIALS`, with its defaults filled in."""
    return _Parser({"world": "standard"}, _Src("standard materials"))._material_decl(
        name, tx.STANDARD_MATERIALS[name], ("materials", name))


def parse_world(data: Any, source: str = "<world>", lines: dict | None = None) -> World:
    """Validate a world description (already parsed YAML/JSON data or a dict)."""
    return _Parser(data, _Src(source, lines)).parse()


# ------------------------------------------------------------------ loading
_cache: dict[tuple, World] = {}
_lock = threading.Lock()


# World files shipped beside this module (cxt_abc.yaml) are built-in worlds too,
# by their name: the README and the scripts name them so.
_SHIPPED = Path(__file__).resolve().parent


def _shipped() -> dict[str, Path]:
    return {p.stem: p for p in sorted(_SHIPPED.glob("*.yaml"))}


def builtin_names() -> list[str]:
    from .builtins import BUILTINS
    return sorted({*BUILTINS, *_shipped()})


def load_world(spec: str | Path | dict) -> World:
    """A world by built-in name (``room``, ``campus``, ``corridor``, ``grid9``, or a
    world file shipped with this package: ``cxt_abc``), by path to a
    ``.yaml``/``.yml``/``.json`` file, or from a dict. Results are cached (files by
    path, modification time and size)."""
    from .builtins import BUILTINS

    if isinstance(spec, dict):
        return parse_world(spec, "<world dict>")
    s = str(spec)
    if s in BUILTINS:
        key = ("builtin", s)
        with _lock:
            if key not in _cache:
                _cache[key] = parse_world(BUILTINS[s](), f"built-in world '{s}'")
            return _cache[key]
    path = Path(s).expanduser()
    shipped = _shipped()
    if not path.exists() and s in shipped:
        path = shipped[s]
    elif not path.exists():
        names = builtin_names()
        if path.suffix.lower() in (".yaml", ".yml", ".json") or "/" in s:
            raise BuildError(f"{s}: world file not found (or give a built-in world: {', '.join(names)})")
        raise SpecError(f"unknown world '{s}'{did_you_mean(s, names)} (built-in worlds: "
                        f"{', '.join(names)}; or a .yaml/.json world file)")
    if path.is_dir():
        raise BuildError(f"{s}: is a folder, expected a world .yaml/.json file")
    st = path.stat()
    key = ("file", str(path.resolve()), st.st_mtime_ns, st.st_size)
    with _lock:
        if key in _cache:
            return _cache[key]
    data, src = read_world_file(path)
    world = _Parser(data, src).parse()
    with _lock:
        _cache[key] = world
    return world


__all__ = ["World", "Material", "Wall", "Box", "Cylinder", "Panel", "Tree", "Distractor", "Route",
           "load_world", "parse_world", "standard_material", "read_world_file", "builtin_names"]
