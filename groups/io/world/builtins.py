"""The built-in worlds, written in the world file format (see :mod:`.description`)
by small functions, so that they go through the same validation as a user's file.

- ``room``: the paper's working room, about 5 x 6 m, textured walls, posters,
  furniture and coloured landmark objects, with the 4.8 m line of place-field
  sweeps (places every 60 cm, ``../shared/papers/000_561db3bc90fe481a.txt`` Fig. 8-9)
  and the homing ring (8 places 1 m around the goal, Fig. 14).
- ``campus``: a 30 x 30 m lawn with trees, benches, lamp posts, cars and signs,
  distant buildings 45-110 m away and far hills; the 25 m line with places every
  5 m (Fig. 10-12); a few people walking.
- ``corridor``: a 160 m corridor with a repetitive structure (a door every 4 m,
  alternating sides) and two nearly identical elevator areas (at x = 40 m and
  x = 120 m, differing only by a small floor sign), as in
  ``../shared/papers/003_f315cfbc06222fac.txt``; a few people walking.
- ``grid9``: a 2.5 x 2.5 m enclosure of low partitions inside a lab, with 9
  place positions on a 3 x 3 grid and a red/white 'north' landmark, as in
  ``../shared/papers/001_396ed065013e9bba.txt`` (NAO camera height 0.5 m).
"""
from __future__ import annotations

import math


def _panel_on(a, b, s0, s1, bottom, top, material, offset=0.01):
    """A panel on the wall a->b from s0 to s1 metres along it, ``offset`` metres to
    the left of the wall (the inside of a counter-clockwise room)."""
    dx, dy = b[0] - a[0], b[1] - a[1]
    n = math.hypot(dx, dy)
    ux, uy = dx / n, dy / n
    nx, ny = -uy * offset, ux * offset
    p = (a[0] + ux * s0 + nx, a[1] + uy * s0 + ny)
    q = (a[0] + ux * s1 + nx, a[1] + uy * s1 + ny)
    return {"type": "panel", "from": [round(p[0], 4), round(p[1], 4)],
            "to": [round(q[0], 4), round(q[1], 4)], "bottom": bottom, "top": top, "material": material}


def _door(a, b, s, material="door_wood", width=0.9, height=2.1):
    """A door with its frame and handle centred ``s`` metres along the wall a->b."""
    return [_panel_on(a, b, s - width / 2 - 0.06, s + width / 2 + 0.06, 0.0, height + 0.06, "door_frame", 0.01),
            _panel_on(a, b, s - width / 2, s + width / 2, 0.0, height, material, 0.02),
            _panel_on(a, b, s + width / 2 - 0.16, s + width / 2 - 0.05, 1.0, 1.04, "steel", 0.03)]


def room() -> dict:
    w, d, h = 5.0, 6.0, 2.7
    sw, se, ne, nw = (0.0, 0.0), (w, 0.0), (w, d), (0.0, d)
    objects = [
        {"type": "wall", "points": [[0, 0], [w, 0]], "height": h, "material": "red_bricks"},
        {"type": "wall", "points": [[w, 0], [w, d]], "height": h, "material": "plaster"},
        {"type": "wall", "points": [[w, d], [0, d]], "height": h, "material": "plaster"},
        {"type": "wall", "points": [[0, d], [0, 0]], "height": h, "material": "pale_green"},
        # south wall (bricks): two posters and a skirting board
        _panel_on(sw, se, 0.6, 1.4, 1.1, 1.9, "poster_a"),
        _panel_on(sw, se, 3.3, 4.3, 1.0, 1.7, "poster_b"),
        # east wall: a window, a radiator under it, a poster
        _panel_on(se, ne, 1.8, 3.4, 1.0, 2.3, "window_frame", 0.01),
        _panel_on(se, ne, 1.88, 3.32, 1.08, 2.22, "glass_sky", 0.02),
        _panel_on(se, ne, 2.0, 3.2, 0.15, 0.75, "radiator", 0.03),
        _panel_on(se, ne, 4.2, 4.9, 1.2, 2.0, "poster_c"),
        # north wall: the door, a whiteboard, a clock-like disc (poster)
        *_door(ne, nw, 4.1),
        _panel_on(ne, nw, 0.8, 2.8, 0.9, 2.1, "black", 0.01),
        _panel_on(ne, nw, 0.84, 2.76, 0.94, 2.06, "whiteboard", 0.02),
        _panel_on(ne, nw, 2.95, 3.25, 2.2, 2.5, "poster_d"),
        # west wall: a striped curtain, two posters
        _panel_on(nw, sw, 0.5, 2.3, 0.3, 2.5, "curtain", 0.02),
        _panel_on(nw, sw, 3.0, 3.6, 1.2, 2.0, "poster_e"),
        _panel_on(nw, sw, 4.9, 5.6, 1.3, 1.9, "poster_f"),
        # furniture and coloured landmark objects (the middle stays free for the line and the ring)
        {"type": "box", "centre": [1.0, 5.45], "size": [1.2, 0.6], "height": 0.75, "material": "wood"},
        {"type": "box", "centre": [4.65, 0.7], "size": [0.6, 1.0], "height": 1.9,
         "material": ["steel", "cabinet_blue", "steel", "steel"]},
        {"type": "box", "centre": [0.2, 1.4], "size": [0.35, 1.6], "height": 1.8, "material": "books"},
        {"type": "box", "centre": [4.6, 0.7], "size": [0.3, 0.3], "height": 2.2, "bottom": 1.9,
         "material": "yellow"},
        {"type": "cylinder", "centre": [4.45, 5.45], "radius": 0.2, "height": 0.6, "material": "red"},
        {"type": "cylinder", "centre": [4.25, 3.0], "radius": 0.12, "height": h, "material": "yellow"},
        {"type": "box", "centre": [0.55, 3.4], "size": [0.4, 0.4], "height": 0.45, "material": "green"},
        {"type": "tree", "centre": [0.6, 0.55], "height": 1.5, "trunk_radius": 0.12, "crown_radius": 0.35,
         "crown_bottom": 0.55, "trunk": "terracotta"},
    ]
    line = [[2.5, 0.6 + 0.6 * i] for i in range(9)]
    places = {f"l{i}": p for i, p in enumerate(line)}
    places["goal"] = [2.5, 3.0]
    for k in range(8):
        a = 2 * math.pi * k / 8
        places[f"h{k}"] = [round(2.5 + math.cos(a), 4), round(3.0 + math.sin(a), 4)]
    return {
        "world": "room",
        "doc": "Indoor working room about 5 x 6 m (000_561db3bc90fe481a.txt Fig. 8): textured walls, "
               "posters, door, window, furniture, coloured landmarks; line of places every 60 cm and "
               "a homing ring of 8 places 1 m around the goal.",
        "seed": 11, "area": [0, 0, w, d], "camera_height": 1.0, "start": [2.5, 3.0, 90],
        "ceiling": {"height": h, "material": "ceiling_tiles"}, "floor": "lino",
        "light": {"azimuth": 60, "ambient": 0.7},
        "materials": {
            "red_bricks": {"texture": "bricks"},
            "pale_green": {"texture": "noise", "colour": [0.68, 0.78, 0.66], "contrast": 0.1},
            "poster_a": {"texture": "poster", "seed": 1}, "poster_b": {"texture": "poster", "seed": 2},
            "poster_c": {"texture": "poster", "seed": 3}, "poster_d": {"texture": "poster", "seed": 4},
            "poster_e": {"texture": "poster", "seed": 5}, "poster_f": {"texture": "poster", "seed": 6},
            "window_frame": [0.92, 0.92, 0.9],
            "glass_sky": {"texture": "noise", "colour": [0.7, 0.82, 0.95], "contrast": 0.05},
            "radiator": {"texture": "stripes", "colour": [0.92, 0.92, 0.9], "colour2": [0.7, 0.7, 0.7],
                         "width": [0.04, 0.02]},
            "door_wood": {"texture": "wood", "colour": [0.6, 0.42, 0.25]},
            "door_frame": [0.3, 0.22, 0.15],
            "whiteboard": {"texture": "noise", "colour": [0.96, 0.96, 0.96], "contrast": 0.03},
            "curtain": {"texture": "stripes", "colour": [0.85, 0.85, 0.8], "colour2": [0.2, 0.3, 0.6],
                        "width": [0.12, 0.08]},
            "cabinet_blue": {"texture": "stripes", "colour": [0.2, 0.3, 0.7], "colour2": [0.1, 0.15, 0.4],
                             "width": [0.45, 0.05], "vertical": False},
            "books": {"texture": "stripes", "colour": [0.7, 0.2, 0.15], "colour2": [0.15, 0.35, 0.6],
                      "width": [0.05, 0.04]},
            "terracotta": [0.7, 0.4, 0.25],
        },
        "objects": objects, "places": places,
        "routes": {"line": [line[0], line[-1]],
                   "tour": {"points": [[1.5, 1.5], [3.5, 1.5], [3.5, 4.5], [1.5, 4.5]], "closed": True}},
    }


def grid9() -> dict:
    s, ph = 2.5, 1.2                      # enclosure side, partition height
    lab = (-2.5, -2.0, 5.5, 5.0)          # the lab around it
    a, b, c, d = (0.0, 0.0), (s, 0.0), (s, s), (0.0, s)
    objects = [
        {"type": "wall", "points": [[lab[0], lab[1]], [lab[2], lab[1]], [lab[2], lab[3]], [lab[0], lab[3]]],
         "closed": True, "height": 3.0, "material": "plaster"},
        *_door((lab[2], lab[3]), (lab[0], lab[3]), 2.0),
        _panel_on((lab[0], lab[1]), (lab[2], lab[1]), 2.0, 6.0, 0.9, 2.4, "lab_window", 0.02),
        {"type": "wall", "points": [[0, 0], [s, 0], [s, s], [0, s]], "closed": True, "height": ph,
         "material": "partition"},
        _panel_on(c, d, 1.0, 1.5, 0.5, 1.1, "north_mark", 0.01),       # the 'north' landmark
        _panel_on(a, b, 0.3, 0.9, 0.4, 1.0, "poster_a"), _panel_on(a, b, 1.5, 2.2, 0.3, 1.0, "poster_b"),
        _panel_on(b, c, 0.2, 0.8, 0.45, 1.05, "poster_c"), _panel_on(b, c, 1.4, 2.2, 0.35, 0.95, "poster_d"),
        _panel_on(c, d, 0.2, 0.8, 0.4, 1.0, "poster_e"), _panel_on(c, d, 1.8, 2.35, 0.3, 1.0, "poster_f"),
        _panel_on(d, a, 0.3, 1.0, 0.4, 1.05, "poster_g"), _panel_on(d, a, 1.5, 2.2, 0.35, 1.0, "poster_h"),
        {"type": "box", "centre": [4.5, 1.0], "size": [1.4, 0.8], "height": 0.75, "material": "wood"},
        {"type": "box", "centre": [-1.8, 3.5], "size": [0.6, 1.6], "height": 2.0, "material": "books"},
        {"type": "cylinder", "centre": [4.8, 4.3], "radius": 0.25, "height": 1.8, "material": "blue"},
    ]
    pts = [0.5, 1.25, 2.0]
    places = {f"p{3 * j + i + 1}": [x, y] for j, y in enumerate(pts) for i, x in enumerate(pts)}
    return {
        "world": "grid9",
        "doc": "2.5 x 2.5 m enclosure of 1.2 m partitions inside a lab, with 9 places on a 3 x 3 grid "
               "and a 'north' landmark (001_396ed065013e9bba.txt, NAO camera at 0.5 m).",
        "seed": 9, "area": [0, 0, s, s], "camera_height": 0.5, "start": [1.25, 1.25, 90],
        "ceiling": {"height": 3.0, "material": "ceiling_tiles"}, "floor": "lino",
        "light": {"azimuth": 120, "ambient": 0.7},
        "materials": {
            "partition": {"texture": "noise", "colour": [0.55, 0.6, 0.68], "contrast": 0.12,
                          "scale": [0.1, 0.1], "density": 128},
            "north_mark": {"texture": "stripes", "colour": [0.9, 0.1, 0.1], "colour2": [0.95, 0.95, 0.95],
                           "width": [0.1, 0.1], "vertical": False},
            "lab_window": {"texture": "stripes", "colour": [0.75, 0.85, 0.95], "colour2": [0.85, 0.85, 0.85],
                           "width": [0.9, 0.1]},
            "door_wood": {"texture": "wood"}, "door_frame": [0.3, 0.22, 0.15],
            "books": {"texture": "stripes", "colour": [0.2, 0.5, 0.3], "colour2": [0.6, 0.5, 0.2],
                      "width": [0.05, 0.04]},
            **{f"poster_{k}": {"texture": "poster", "seed": 20 + i} for i, k in enumerate("abcdefgh")},
        },
        "objects": objects, "places": places,
        "routes": {"grid": [places[f"p{i}"] for i in (1, 2, 3, 6, 5, 4, 7, 8, 9)]},
    }


def campus() -> dict:
    objects: list[dict] = [
        {"type": "wall", "points": [[0, 0], [12, 0]], "height": 0.9, "material": "concrete"},
        {"type": "wall", "points": [[18, 0], [30, 0]], "height": 0.9, "material": "concrete"},
        {"type": "box", "centre": [3.0, 27.0], "size": [5.0, 3.5], "height": 3.2, "material": "kiosk_bricks"},
        _panel_on((0.5, 25.25), (5.5, 25.25), 1.0, 4.0, 0.5, 2.4, "kiosk_sign", -0.01),
        {"type": "box", "centre": [27.0, 25.0], "size": [1.8, 4.3], "height": 1.4, "material": "car_red"},
        {"type": "box", "centre": [27.0, 20.0], "size": [1.8, 4.3], "height": 1.5, "material": "car_blue"},
        {"type": "box", "centre": [27.2, 9.0], "size": [1.8, 4.3], "angle": 8, "height": 1.4,
         "material": "car_white"},
        {"type": "box", "centre": [10.0, 19.5], "size": [1.8, 0.5], "height": 0.45, "material": "wood"},
        {"type": "box", "centre": [20.0, 10.5], "size": [1.8, 0.5], "height": 0.45, "material": "wood"},
        {"type": "box", "centre": [14.0, 4.0], "size": [0.6, 0.6], "height": 1.0, "material": "bin_green"},
    ]
    for x, y in ((5, 12), (5, 18), (15, 12.5), (15, 17.5), (25, 12), (25, 18)):
        objects.append({"type": "cylinder", "centre": [x, y], "radius": 0.07, "height": 4.5, "material": "steel"})
    for i, (x, y) in enumerate(((8, 21), (22, 21.5))):
        objects.append({"type": "cylinder", "centre": [x, y], "radius": 0.05, "height": 1.6, "material": "steel"})
        objects.append({"type": "panel", "from": [x - 0.6, y + 0.06], "to": [x + 0.6, y + 0.06],
                        "bottom": 1.6, "top": 2.6, "material": f"sign_{i}"})
    trees = [(2, 3), (7, 6), (12, 8), (21, 6), (26, 3), (29, 13), (3, 21), (9, 25), (14, 23), (19, 26),
             (24, 28), (17, 21.5), (1, 11), (11, 1.5)]
    for k, (x, y) in enumerate(trees):
        objects.append({"type": "tree", "centre": [x, y], "height": 5.0 + (k * 37 % 7) * 0.6,
                        "trunk_radius": 0.14 + 0.02 * (k % 3), "crown_radius": 1.2 + 0.25 * (k % 4),
                        "crown_bottom": 2.0 + 0.2 * (k % 3)})
    # distant buildings around the lawn (centre 15, 15)
    buildings = [(15, 75, 50, 14, 18, "facade_a", 0), (85, 30, 16, 40, 24, "facade_b", 0),
                 (-45, 20, 20, 34, 12, "facade_c", 0), (-25, -40, 30, 18, 15, "facade_b", 20),
                 (40, -55, 36, 20, 30, "facade_a", -15), (80, 90, 24, 24, 36, "facade_c", 30),
                 (-40, 75, 26, 20, 21, "facade_a", -25), (110, -20, 20, 30, 16, "facade_c", 10)]
    for cx, cy, sx, sy, hgt, mat, ang in buildings:
        objects.append({"type": "box", "centre": [cx, cy], "size": [sx, sy], "angle": ang,
                        "height": hgt, "material": mat})
    objects.append({"type": "cylinder", "centre": [55, 60], "radius": 6.0, "height": 42, "material": "tower"})
    line = [[2.5 + 5 * i, 15.0] for i in range(6)]
    return {
        "world": "campus",
        "doc": "Outdoor campus lawn about 30 x 30 m (000_561db3bc90fe481a.txt Fig. 10): trees, benches, "
               "lamp posts, cars, signs, distant buildings 45-110 m away and far hills; the 25 m line "
               "with places every 5 m; a few people walking.",
        "seed": 23, "area": [0, 0, 30, 30], "camera_height": 1.0, "start": [15.0, 15.0, 0],
        "floor": "grass", "sky": {"horizon": [0.82, 0.86, 0.9], "zenith": [0.35, 0.52, 0.82]},
        "fog": {"distance": 400}, "light": {"azimuth": 210, "ambient": 0.5},
        "skyline": {"height": 2.5, "colour": [0.5, 0.56, 0.6], "seed": 5},
        "materials": {
            "kiosk_bricks": {"texture": "bricks", "colour": [0.55, 0.45, 0.35]},
            "kiosk_sign": {"texture": "poster", "seed": 31},
            "car_red": {"texture": "stripes", "colour": [0.75, 0.1, 0.1], "colour2": [0.15, 0.15, 0.18],
                        "width": [0.9, 0.5], "vertical": False},
            "car_blue": {"texture": "stripes", "colour": [0.15, 0.25, 0.65], "colour2": [0.15, 0.15, 0.18],
                         "width": [0.9, 0.6], "vertical": False},
            "car_white": {"texture": "stripes", "colour": [0.9, 0.9, 0.88], "colour2": [0.2, 0.2, 0.22],
                          "width": [0.85, 0.55], "vertical": False},
            "bin_green": [0.1, 0.45, 0.2],
            "sign_0": {"texture": "poster", "seed": 32}, "sign_1": {"texture": "poster", "seed": 33},
            "facade_a": {"texture": "windows", "colour": [0.75, 0.7, 0.6]},
            "facade_b": {"texture": "windows", "colour": [0.55, 0.35, 0.3], "window": [1.2, 1.8]},
            "facade_c": {"texture": "windows", "colour": [0.85, 0.85, 0.85], "colour2": [0.25, 0.35, 0.45],
                         "storey": [2.0, 3.5], "window": [1.6, 2.6]},
            "tower": {"texture": "stripes", "colour": [0.8, 0.8, 0.78], "colour2": [0.3, 0.35, 0.4],
                      "width": [3.0, 0.6], "vertical": False},
            "coat_red": [0.7, 0.15, 0.15], "coat_dark": [0.2, 0.22, 0.3], "coat_yellow": [0.85, 0.7, 0.2],
        },
        "objects": objects,
        "places": {f"c{i}": p for i, p in enumerate(line)},
        "routes": {"line": [line[0], line[-1]],
                   # ≥ 0.45 m from every solid: the bin at (14, 4), the kiosk's corner and the
                   # parked cars sat on the former [4, 4]-[26, 26] square
                   "loop": {"points": [[4, 5], [25.5, 5], [25.5, 24], [4, 24]], "closed": True}},
        "distractors": [
            {"path": [[2, 8], [28, 11]], "speed": 1.2, "material": "coat_red"},
            {"path": [[6, 28], [12, 3]], "speed": 1.0, "material": "coat_dark", "phase": 10},
            {"path": [[18, 6], [24, 24], [10, 26]], "speed": 0.8, "material": "coat_yellow", "closed": True},
        ],
    }


def corridor() -> dict:
    length, width, h = 160.0, 2.4, 2.6
    lifts = (40.0, 120.0)                 # centres of the two elevator areas
    alcove_w, alcove_d = 4.0, 2.0
    south_a, south_b = (0.0, 0.0), (length, 0.0)
    objects: list[dict] = [
        {"type": "wall", "points": [[0, 0], [length, 0]], "height": h, "material": "corridor_wall"},
        {"type": "wall", "points": [[length, 0], [length, width]], "height": h, "material": "corridor_wall"},
        {"type": "wall", "points": [[0, width], [0, 0]], "height": h, "material": "corridor_wall"},
        _panel_on((length, 0), (length, width), 0.4, 2.0, 0.9, 2.3, "glass_sky", 0.02),
        _panel_on((0, width), (0, 0), 0.4, 2.0, 0.9, 2.3, "glass_sky", 0.02),
        _panel_on(south_a, south_b, 0.0, length, 0.0, 0.1, "skirting", 0.005),
    ]
    # north wall with two alcoves (walked westwards, so its left side faces the corridor)
    north = [[length, width]]
    for cx in sorted(lifts, reverse=True):
        x1, x0 = cx + alcove_w / 2, cx - alcove_w / 2
        north += [[x1, width], [x1, width + alcove_d], [x0, width + alcove_d], [x0, width]]
    north.append([0, width])
    objects.append({"type": "wall", "points": north, "height": h, "material": "corridor_wall"})
    # skirting on the north wall pieces outside the alcoves
    edges = [length] + [v for cx in sorted(lifts, reverse=True) for v in (cx + alcove_w / 2, cx - alcove_w / 2)] + [0.0]
    for x1, x0 in zip(edges[0::2], edges[1::2]):
        objects.append(_panel_on((x1, width), (x0, width), 0.0, x1 - x0, 0.0, 0.1, "skirting", 0.005))
    # a door every 4 m, alternating sides, skipping the elevator areas
    k = 0
    for x in [2.0 + 4.0 * i for i in range(40)]:
        k += 1
        if any(abs(x - cx) < alcove_w / 2 + 1.0 for cx in lifts) or x > length - 1.0:
            continue
        if k % 2:
            objects += _door(south_a, south_b, x)
        else:
            objects += _door((length, width), (0, width), length - x)
    # fire extinguishers and a few unique notice boards
    for x in [11.0, 31.0, 51.0, 71.0, 91.0, 111.0, 131.0, 151.0]:
        objects.append({"type": "cylinder", "centre": [x, 0.12], "radius": 0.09, "height": 0.75,
                        "bottom": 0.35, "material": "red"})
    for i, x in enumerate([16.0, 63.0, 97.0, 143.0]):
        objects.append(_panel_on(south_a, south_b, x, x + 1.2, 1.0, 1.9, f"notice_{i}"))
    # the two elevator areas: identical doors, buttons and sign; only the floor sign differs
    for j, cx in enumerate(lifts):
        back_a, back_b = (cx + alcove_w / 2, width + alcove_d), (cx - alcove_w / 2, width + alcove_d)
        for s in (0.9, 2.4):
            objects.append(_panel_on(back_a, back_b, s - 0.05, s + 1.15, 0.0, 2.2, "lift_frame", 0.01))
            objects.append(_panel_on(back_a, back_b, s, s + 1.1, 0.0, 2.15, "steel", 0.02))
        objects.append(_panel_on(back_a, back_b, 2.1, 2.2, 1.05, 1.25, "black", 0.02))
        objects.append(_panel_on(back_a, back_b, 1.4, 2.8, 2.3, 2.55, "lift_sign", 0.02))
        objects.append(_panel_on(back_a, back_b, 0.2, 0.55, 1.4, 1.75, f"floor_sign_{j}", 0.02))
        objects.append({"type": "box", "centre": [cx + 2.6, width - 0.25], "size": [0.4, 0.4], "height": 0.9,
                        "material": "bin_grey"})
    return {
        "world": "corridor",
        "doc": "A 160 m corridor (003_f315cfbc06222fac.txt): a door every 4 m on alternating sides, "
               "fire extinguishers, a few notice boards, two nearly identical elevator areas at "
               "x = 40 m and x = 120 m, a few people walking.",
        "seed": 160, "area": [0, 0, length, width], "camera_height": 0.6, "start": [1.0, 1.2, 0],
        "ceiling": {"height": h, "material": "ceiling_tiles"}, "floor": "corridor_floor",
        "light": {"azimuth": 90, "ambient": 0.75},
        "materials": {
            "corridor_wall": {"texture": "noise", "colour": [0.86, 0.84, 0.76], "contrast": 0.04},
            "corridor_floor": {"texture": "tiles", "colour": [0.55, 0.5, 0.45], "colour2": [0.4, 0.37, 0.33],
                               "size": [0.5, 0.5], "variation": 0.04},
            "skirting": [0.3, 0.28, 0.26],
            "door_wood": {"texture": "wood", "colour": [0.62, 0.45, 0.27]}, "door_frame": [0.35, 0.35, 0.38],
            "glass_sky": {"texture": "noise", "colour": [0.72, 0.82, 0.95], "contrast": 0.05},
            "lift_frame": [0.45, 0.45, 0.48], "bin_grey": [0.5, 0.5, 0.52],
            "lift_sign": {"texture": "poster", "seed": 70},
            "floor_sign_0": {"texture": "poster", "seed": 71}, "floor_sign_1": {"texture": "poster", "seed": 72},
            **{f"notice_{i}": {"texture": "poster", "seed": 80 + i} for i in range(4)},
            "coat_red": [0.7, 0.15, 0.15], "coat_dark": [0.2, 0.22, 0.3],
        },
        "objects": objects,
        "places": {"elevator_a": [lifts[0], 1.2], "elevator_b": [lifts[1], 1.2]},
        "routes": {"line": [[1.0, 1.2], [length - 1.0, 1.2]]},
        "distractors": [
            {"path": [[5, 0.7], [150, 0.7]], "speed": 1.1, "material": "coat_red", "phase": 30},
            {"path": [[20, 1.8], [155, 1.8]], "speed": 0.9, "material": "coat_dark", "phase": 100},
        ],
    }


BUILTINS = {"room": room, "campus": campus, "corridor": corridor, "grid9": grid9}

__all__ = ["BUILTINS", "room", "campus", "corridor", "grid9"]
