# Synthetic route of three visually different areas A, B, C (context-based place cells,
# ../shared/papers/002_6d8cf0c345f63bc2.txt sect. V-A); generated, used by
# scripts/context_variants.py and tools/bench_context.py.
world: cxt_abc
doc: 'Three visually different areas along a 63 m straight path, like the A, B, C datasets of 002_6d8cf0c345f63bc2.txt
  sect. V-A: A (x 0-20 m) off-road park with trees, B (20-40 m) off-road fields with hedges, a fence, hay bales
  and a barn, C (40-63.1 m) an on-road street between building facades with parked cars, lamp posts and pedestrians.'
seed: 11
area: [-2, -3, 65, 3]
camera_height: 1.0
start: [0.0, 0.0, 0]
floor: grass
sky:
  horizon: [0.82, 0.86, 0.9]
  zenith: [0.35, 0.52, 0.82]
fog: {distance: 45}
light: {azimuth: 210, ambient: 0.5}
skyline:
  height: 2.0
  colour: [0.5, 0.56, 0.6]
  seed: 5
materials:
  bin_green: [0.1, 0.45, 0.2]
  facade_far:
    texture: windows
    colour: [0.75, 0.7, 0.6]
  tower:
    texture: stripes
    colour: [0.8, 0.8, 0.78]
    colour2: [0.3, 0.35, 0.4]
    width: [3.0, 0.6]
    vertical: false
  hedge:
    texture: foliage
    colour: [0.25, 0.45, 0.15]
  fence:
    texture: wood
    colour: [0.55, 0.4, 0.25]
  hay:
    texture: noise
    colour: [0.85, 0.72, 0.35]
  barn:
    texture: bricks
    colour: [0.65, 0.2, 0.15]
  shed:
    texture: wood
    colour: [0.45, 0.35, 0.3]
  facade_a:
    texture: windows
    colour: [0.75, 0.7, 0.6]
  facade_b:
    texture: windows
    colour: [0.55, 0.35, 0.3]
    window: [1.2, 1.8]
  facade_c:
    texture: windows
    colour: [0.85, 0.85, 0.85]
    colour2: [0.25, 0.35, 0.45]
    storey: [2.0, 3.5]
    window: [1.6, 2.6]
  facade_d:
    texture: bricks
    colour: [0.6, 0.5, 0.45]
  car_red:
    texture: stripes
    colour: [0.75, 0.1, 0.1]
    colour2: [0.15, 0.15, 0.18]
    width: [0.9, 0.5]
    vertical: false
  car_blue:
    texture: stripes
    colour: [0.15, 0.25, 0.65]
    colour2: [0.15, 0.15, 0.18]
    width: [0.9, 0.6]
    vertical: false
  car_white:
    texture: stripes
    colour: [0.9, 0.9, 0.88]
    colour2: [0.2, 0.2, 0.22]
    width: [0.85, 0.55]
    vertical: false
  car_grey:
    texture: stripes
    colour: [0.5, 0.5, 0.52]
    colour2: [0.15, 0.15, 0.18]
    width: [0.9, 0.5]
    vertical: false
  sign_0: {texture: poster, seed: 41}
  sign_1: {texture: poster, seed: 42}
  sign_2: {texture: poster, seed: 43}
  coat_red: [0.7, 0.15, 0.15]
  coat_dark: [0.2, 0.22, 0.3]
  coat_yellow: [0.85, 0.7, 0.2]
objects:
- type: tree
  centre: [13.5, 9.98]
  height: 5.9
  trunk_radius: 0.16
  crown_radius: 2.44
  crown_bottom: 1.81
- type: tree
  centre: [18.99, 10.17]
  height: 6.87
  trunk_radius: 0.16
  crown_radius: 1.66
  crown_bottom: 2.05
- type: tree
  centre: [8.46, -7.98]
  height: 8.98
  trunk_radius: 0.22
  crown_radius: 2.11
  crown_bottom: 2.79
- type: tree
  centre: [2.03, 4.44]
  height: 7.45
  trunk_radius: 0.13
  crown_radius: 1.35
  crown_bottom: 2.31
- type: tree
  centre: [9.05, 8.66]
  height: 7.06
  trunk_radius: 0.18
  crown_radius: 1.62
  crown_bottom: 1.81
- type: tree
  centre: [1.39, 9.23]
  height: 5.8
  trunk_radius: 0.17
  crown_radius: 1.3
  crown_bottom: 2.63
- type: tree
  centre: [0.32, 10.92]
  height: 7.04
  trunk_radius: 0.23
  crown_radius: 2.13
  crown_bottom: 2.54
- type: tree
  centre: [-1.44, -7.87]
  height: 7.03
  trunk_radius: 0.23
  crown_radius: 1.77
  crown_bottom: 2.4
- type: tree
  centre: [-2.34, 5.91]
  height: 5.6
  trunk_radius: 0.23
  crown_radius: 1.79
  crown_bottom: 2.78
- type: tree
  centre: [12.52, -8.45]
  height: 7.55
  trunk_radius: 0.21
  crown_radius: 1.5
  crown_bottom: 2.24
- type: tree
  centre: [2.71, -3.87]
  height: 8.87
  trunk_radius: 0.15
  crown_radius: 2.17
  crown_bottom: 2.1
- type: tree
  centre: [20.47, -8.96]
  height: 5.53
  trunk_radius: 0.23
  crown_radius: 2.53
  crown_bottom: 2.7
- type: tree
  centre: [11.95, -4.73]
  height: 8.71
  trunk_radius: 0.19
  crown_radius: 1.53
  crown_bottom: 2.68
- type: tree
  centre: [13.96, -8.13]
  height: 6.51
  trunk_radius: 0.17
  crown_radius: 1.61
  crown_bottom: 1.84
- type: tree
  centre: [20.53, 7.93]
  height: 6.29
  trunk_radius: 0.22
  crown_radius: 1.33
  crown_bottom: 2.17
- type: tree
  centre: [-3.15, -4.11]
  height: 8.87
  trunk_radius: 0.21
  crown_radius: 1.86
  crown_bottom: 2.32
- type: tree
  centre: [20.44, 8.31]
  height: 7.73
  trunk_radius: 0.17
  crown_radius: 1.97
  crown_bottom: 2.57
- type: tree
  centre: [21.46, -4.36]
  height: 8.73
  trunk_radius: 0.12
  crown_radius: 2.28
  crown_bottom: 2.61
- type: tree
  centre: [-0.17, 10.34]
  height: 5.06
  trunk_radius: 0.2
  crown_radius: 2.33
  crown_bottom: 2.31
- type: tree
  centre: [16.32, -5.04]
  height: 5.79
  trunk_radius: 0.17
  crown_radius: 1.53
  crown_bottom: 2.15
- type: tree
  centre: [22.55, 6.06]
  height: 6.09
  trunk_radius: 0.24
  crown_radius: 1.88
  crown_bottom: 2.78
- type: tree
  centre: [10.43, 7.69]
  height: 8.59
  trunk_radius: 0.22
  crown_radius: 2.05
  crown_bottom: 2.23
- type: tree
  centre: [20.59, -11.3]
  height: 5.27
  trunk_radius: 0.18
  crown_radius: 1.98
  crown_bottom: 2.75
- type: tree
  centre: [3.03, -10.25]
  height: 7.71
  trunk_radius: 0.21
  crown_radius: 2.12
  crown_bottom: 2.77
- type: tree
  centre: [5.32, 4.83]
  height: 5.2
  trunk_radius: 0.15
  crown_radius: 2.49
  crown_bottom: 2.64
- type: tree
  centre: [-0.85, -8.43]
  height: 6.92
  trunk_radius: 0.2
  crown_radius: 2.16
  crown_bottom: 2.11
- type: box
  centre: [4, 2.2]
  size: [1.8, 0.5]
  height: 0.45
  material: wood
- type: box
  centre: [13, -2.4]
  size: [1.8, 0.5]
  height: 0.45
  material: wood
- type: box
  centre: [9, 2.0]
  size: [0.5, 0.5]
  height: 0.9
  material: bin_green
- type: box
  centre: [10, 38]
  size: [40, 10]
  height: 14
  material: facade_far
- type: cylinder
  centre: [2, -30]
  radius: 4
  height: 25
  material: tower
- type: box
  centre: [22.5, -6.42]
  size: [3.11, 0.8]
  height: 1.38
  material: hedge
- type: box
  centre: [27.0, -5.77]
  size: [2.74, 0.8]
  height: 1.04
  material: hedge
- type: box
  centre: [31.5, -5.32]
  size: [3.49, 0.8]
  height: 1.49
  material: hedge
- type: box
  centre: [36.0, -5.96]
  size: [2.65, 0.8]
  height: 1.55
  material: hedge
- type: box
  centre: [22.5, 6.1]
  size: [3.64, 0.8]
  height: 1.31
  material: hedge
- type: box
  centre: [27.0, 6.33]
  size: [2.56, 0.8]
  height: 1.02
  material: hedge
- type: box
  centre: [31.5, 4.54]
  size: [2.83, 0.8]
  height: 1.15
  material: hedge
- type: box
  centre: [36.0, 4.88]
  size: [3.24, 0.8]
  height: 1.02
  material: hedge
- type: cylinder
  centre: [20.5, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [22.1, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [23.7, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [25.3, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [26.9, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [28.5, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [30.1, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [31.7, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [33.3, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [34.9, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [36.5, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [38.1, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: cylinder
  centre: [39.7, -2.6]
  radius: 0.06
  height: 1.0
  material: fence
- type: wall
  points:
  - [20.5, -2.6]
  - [39.5, -2.6]
  bottom: 0.7
  height: 0.85
  material: fence
- type: cylinder
  centre: [31.45, 8.16]
  radius: 0.8
  height: 1.2
  material: hay
- type: cylinder
  centre: [22.34, 9.17]
  radius: 0.88
  height: 1.2
  material: hay
- type: cylinder
  centre: [30.61, 12.68]
  radius: 0.8
  height: 1.2
  material: hay
- type: cylinder
  centre: [31.77, 8.34]
  radius: 0.77
  height: 1.2
  material: hay
- type: cylinder
  centre: [22.63, 12.61]
  radius: 0.89
  height: 1.2
  material: hay
- type: cylinder
  centre: [35.66, 7.35]
  radius: 0.7
  height: 1.2
  material: hay
- type: cylinder
  centre: [27.09, 7.79]
  radius: 0.79
  height: 1.2
  material: hay
- type: box
  centre: [31, 16]
  size: [9, 6]
  height: 6
  material: barn
- type: box
  centre: [25, -14]
  size: [6, 5]
  height: 4
  material: shed
- type: tree
  centre: [23, -9]
  height: 7.0
  trunk_radius: 0.2
  crown_radius: 2.2
  crown_bottom: 2.5
- type: tree
  centre: [36, -10]
  height: 7.0
  trunk_radius: 0.2
  crown_radius: 2.2
  crown_bottom: 2.5
- type: tree
  centre: [38, 9]
  height: 7.0
  trunk_radius: 0.2
  crown_radius: 2.2
  crown_bottom: 2.5
- type: box
  centre: [44.2, -8.97]
  size: [7.39, 5]
  height: 16.77
  material: facade_a
- type: box
  centre: [44.2, 8.69]
  size: [7.39, 5]
  height: 15.9
  material: facade_b
- type: box
  centre: [51.33, -8.8]
  size: [7.65, 5]
  height: 14.16
  material: facade_b
- type: box
  centre: [50.96, 9.41]
  size: [6.92, 5]
  height: 9.87
  material: facade_c
- type: box
  centre: [57.99, -9.45]
  size: [6.98, 5]
  height: 16.41
  material: facade_c
- type: box
  centre: [58.2, 8.99]
  size: [7.41, 5]
  height: 15.5
  material: facade_d
- type: box
  centre: [65.3, -9.84]
  size: [7.6, 5]
  height: 10.45
  material: facade_d
- type: box
  centre: [64.04, 9.48]
  size: [5.08, 5]
  height: 10.93
  material: facade_a
- type: box
  centre: [42.13, -3.6]
  size: [4.2, 1.8]
  height: 1.45
  material: car_red
- type: box
  centre: [48.09, 3.6]
  size: [4.2, 1.8]
  height: 1.45
  material: car_blue
- type: box
  centre: [52.16, -3.6]
  size: [4.2, 1.8]
  height: 1.45
  material: car_white
- type: box
  centre: [57.11, 3.6]
  size: [4.2, 1.8]
  height: 1.45
  material: car_grey
- type: box
  centre: [62.71, -3.6]
  size: [4.2, 1.8]
  height: 1.45
  material: car_red
- type: cylinder
  centre: [41.0, -5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [41.0, 5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [47.0, -5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [47.0, 5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [53.0, -5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [53.0, 5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [59.0, -5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [59.0, 5.2]
  radius: 0.08
  height: 5.0
  material: steel
- type: cylinder
  centre: [45.0, 5.6]
  radius: 0.05
  height: 2.0
  material: steel
- type: panel
  from: [44.5, 5.55]
  to: [45.5, 5.55]
  bottom: 2.0
  top: 2.8
  material: sign_0
- type: cylinder
  centre: [53.0, 5.6]
  radius: 0.05
  height: 2.0
  material: steel
- type: panel
  from: [52.5, 5.55]
  to: [53.5, 5.55]
  bottom: 2.0
  top: 2.8
  material: sign_1
- type: cylinder
  centre: [60.0, 5.6]
  radius: 0.05
  height: 2.0
  material: steel
- type: panel
  from: [59.5, 5.55]
  to: [60.5, 5.55]
  bottom: 2.0
  top: 2.8
  material: sign_2
places:
  A: [10.0, 0.0]
  B: [30.0, 0.0]
  C: [51.5, 0.0]
routes:
  line:
  - [0.0, 0.0]
  - [63.1, 0.0]
distractors:
- path:
  - [42, 6.2]
  - [62, 6.2]
  speed: 1.1
  material: coat_red
- path:
  - [61, -6.0]
  - [43, -6.0]
  speed: 0.9
  material: coat_dark
  phase: 5
- path:
  - [47, 6.6]
  - [58, 6.6]
  speed: 1.3
  material: coat_yellow
  phase: 3
