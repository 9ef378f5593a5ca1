"""The ray caster: kernel vs numpy reference, the column convention, geometry,
colour, textures, distractors and the camera model."""
import math
from pathlib import Path

import numpy as np
import pytest
from numba import njit

from groups.io.world.description import load_world, parse_world
from groups.io.world.render import TMIN, Renderer, apply_camera, occlusion_columns
from groups.io.world.scene import build_scene, get_scene
from groups.io.world.textures import LUMA

TWO_PI = 2 * math.pi
ROOT = Path(__file__).resolve().parents[2]
POSES = {"room": (2.3, 2.1, 0.3), "campus": (12.0, 14.0, 1.0), "corridor": (41.0, 1.0, 2.0),
         "grid9": (0.5, 1.25, -0.4)}


def box_world(**extra):
    """A 10 x 10 m walled square: red walls 3 m high, green floor, plain sky."""
    d = {"world": "box", "materials": {"r": [1.0, 0.0, 0.0], "g": [0.0, 1.0, 0.0]},
         "sky": {"horizon": [0.0, 0.0, 1.0], "zenith": [0.0, 0.0, 1.0]}, "floor": "g",
         "light": {"ambient": 1.0}, "camera_height": 1.0,
         "objects": [{"type": "wall", "points": [[0, 0], [10, 0], [10, 10], [0, 10]], "closed": True,
                      "height": 3.0, "material": "r"}]}
    d.update(extra)
    return parse_world(d, "<box>")


@pytest.mark.parametrize("name", sorted(POSES))
@pytest.mark.parametrize("colour", [False, True])
def test_kernel_matches_numpy_reference(name, colour):
    r = Renderer(get_scene(load_world(name), colour), 96, 32)
    r.set_time(4.0)                                   # distractors somewhere on their paths
    fast = r.render(*POSES[name])
    ref = r.render(*POSES[name], reference=True)
    diff = np.abs(fast - ref)
    assert fast.shape == ((32, 96, 3) if colour else (32, 96)) and fast.dtype == np.float32
    # same formulas: equal except where a ray grazes an edge and trig rounding differs
    assert np.mean(diff > 1e-6) < 0.005, np.mean(diff > 1e-6)
    assert diff.mean() < 1e-3
    assert 0.0 <= fast.min() and fast.max() <= 1.0


def _poses_near_the_solids(r, rng, n_random):
    """Camera positions that stress the culling of the kernel: random ones in the
    world's area, and for every solid (walls, box faces, cylinders, distractors)
    positions exactly on it, just inside / outside its ``CULL_NEAR`` margin, on its
    ends and on the extension of a segment (where its arc is degenerate)."""
    seg, circ = r.scene.geometry.seg, r.circ
    xs, ys = seg[:, [0, 2]], seg[:, [1, 3]]
    lo = np.minimum(xs.min(), circ[:, 0].min() if len(circ) else xs.min()) - 5.0
    hi = np.maximum(xs.max(), circ[:, 0].max() if len(circ) else xs.max()) + 5.0
    ylo = np.minimum(ys.min(), circ[:, 1].min() if len(circ) else ys.min()) - 5.0
    yhi = np.maximum(ys.max(), circ[:, 1].max() if len(circ) else ys.max()) + 5.0
    pts = [np.column_stack([rng.uniform(lo, hi, n_random), rng.uniform(ylo, yhi, n_random)])]
    offsets = np.array([0.0, 1e-12, -1e-9, 1e-4, -1e-4, 0.999e-3, 1.001e-3, -2e-3, 0.05])
    for s in rng.choice(len(seg), min(len(seg), 8), replace=False):
        a, b = seg[s, 0:2], seg[s, 2:4]
        e = b - a
        nrm = np.array([-e[1], e[0]]) / np.hypot(*e)
        for v in (0.0, 0.5, 1.0, 1.3, -0.7, rng.uniform()):      # ends, middle, line extension
            pts.append((a + v * e)[None] + offsets[:, None] * nrm[None])
    for c in rng.choice(len(circ), min(len(circ), 8), replace=False):
        centre, rad = circ[c, 0:2], circ[c, 2]
        ang = rng.uniform(0, TWO_PI)
        u = np.array([math.cos(ang), math.sin(ang)])
        for d in (0.0, 0.5 * rad, rad, rad + 1e-12, rad + 0.999e-3, rad + 1.001e-3, rad + 0.3):
            pts.append((centre + d * u)[None])
    return np.vstack(pts)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["campus", "room", "corridor", "grid9", "cxt_abc"])
def test_culled_kernel_is_bit_identical_to_the_exhaustive_one(name):
    """The culling (each solid tried only by the columns its arc of azimuths
    covers) and the row-wise background change no bit of the image: at many poses,
    on and near every kind of solid, inside cylinders and distractors, with
    headings that put rays exactly along walls, at widths narrower than a block
    of columns and not multiples of it."""
    from groups.io.world.groups import random_walkers
    from groups.io.world.render import CULL_BLOCK
    from groups.io.world.scene import distractor_rows
    world = load_world(name if name != "cxt_abc" else ROOT / "groups/io/world/cxt_abc.yaml")
    rng = np.random.default_rng(7)
    for colour, (W, H) in ((True, (240, 12)), (False, (97, 8)), (True, (CULL_BLOCK - 3, 4))):
        scene = get_scene(world, colour)
        r = Renderer(scene, W, H)
        extra = random_walkers(world, 6, rng, scene)
        r.add_distractors(distractor_rows(scene, extra), extra)
        pts = _poses_near_the_solids(r, rng, 40)
        a, b = r.new_image(), r.new_image()
        for i, (x, y) in enumerate(pts):
            r.set_time(0.37 * i, enabled=i % 5 != 0)           # distractors moving, sometimes hidden
            k = int(rng.integers(0, 4))
            theta = (rng.uniform(-10, 10), 0.0, math.pi / 2, k * r.dalpha + 1e-13)[k]
            r.render(x, y, theta, a)
            r.render(x, y, theta, b, exhaustive=True)
            assert np.array_equal(a.view(np.uint32), b.view(np.uint32)), (name, colour, W, x, y, theta)
    # the bench's size, a few poses along its route
    scene = get_scene(world, True)
    r = Renderer(scene, 1500, 240)
    a, b = r.new_image(), r.new_image()
    x0, y0, _ = world.start
    for i in range(3):
        r.set_time(1.3 * i)
        r.render(x0 + 2.1 * i, y0 - 0.7 * i, 0.4 * i, a)
        r.render(x0 + 2.1 * i, y0 - 0.7 * i, 0.4 * i, b, exhaustive=True)
        assert np.array_equal(a.view(np.uint32), b.view(np.uint32))
        assert a.std() > 0.01                                   # not a blank image


@njit(cache=True)
def _accepted_hits(px, py, theta0, dalpha, W, seg, circ):
    """Which (column, solid) pairs the kernel's own hit tests accept (the same
    float formulas as ``render_kernel``): what the culling must keep."""
    hs = np.zeros((W, seg.shape[0]), np.bool_)
    hc = np.zeros((W, circ.shape[0]), np.bool_)
    for j in range(W):
        a = theta0 - j * dalpha
        dx = math.cos(a)
        dy = math.sin(a)
        for s in range(seg.shape[0]):
            x0 = seg[s, 0]
            y0 = seg[s, 1]
            ex = seg[s, 2] - x0
            ey = seg[s, 3] - y0
            den = dx * ey - dy * ex
            if den == 0.0:
                continue
            wx = x0 - px
            wy = y0 - py
            t = (wx * ey - wy * ex) / den
            u = (wx * dy - wy * dx) / den
            hs[j, s] = t > TMIN and 0.0 <= u <= 1.0
        for c in range(circ.shape[0]):
            cx = circ[c, 0] - px
            cy = circ[c, 1] - py
            r = circ[c, 2]
            tc = cx * dx + cy * dy
            d2 = cx * cx + cy * cy - tc * tc
            if d2 >= r * r:
                continue
            dt = math.sqrt(r * r - d2)
            hc[j, c] = tc - dt > TMIN or tc + dt > TMIN
    return hs, hc


@pytest.mark.slow
@pytest.mark.parametrize("name", ["campus", "corridor", "cxt_abc"])
def test_culling_keeps_every_solid_a_column_hits(name):
    """Column by column (blocks of one column), every solid whose hit the kernel
    accepts is among the culling's candidates, at poses on and near the solids
    and with headings that put rays on the arcs' ends: the culling is exact, not
    only on the images the other test happens to render."""
    from groups.io.world.render import cull_solids
    world = load_world(name if name != "cxt_abc" else ROOT / "groups/io/world/cxt_abc.yaml")
    rng = np.random.default_rng(3)
    r = Renderer(get_scene(world, False), 360, 4)
    r.set_time(2.0)
    seg, circ = r.scene.geometry.seg, r.circ
    for x, y in _poses_near_the_solids(r, rng, 30):
        theta = rng.uniform(-10, 10) if rng.uniform() < 0.5 else math.atan2(seg[0, 3] - y, seg[0, 2] - x)
        hs, hc = _accepted_hits(x, y, theta, r.dalpha, r.width, seg, circ)
        sl, sn, cl, cn = cull_solids(x, y, theta, r.dalpha, r.width, seg, circ, 1)
        for hits, lst, cnt in ((hs, sl, sn), (hc, cl, cn)):
            kept = np.zeros_like(hits)
            listed = np.arange(lst.shape[1])[None, :] < cnt[:, None]
            kept[np.nonzero(listed)[0], lst[listed]] = True
            assert not (hits & ~kept).any(), (name, x, y, theta, np.argwhere(hits & ~kept)[:3])


def test_culling_keeps_few_solids_per_block_and_all_near_ones():
    """The culling does cull (a camera in the campus tries a few solids per
    column, not all), and a camera on a wall or inside a cylinder keeps that solid
    in every block."""
    from groups.io.world.render import cull_solids
    r = Renderer(get_scene(load_world("campus"), True), 1500, 240)
    seg, circ = r.scene.geometry.seg, r.circ
    x, y, _ = load_world("campus").start
    _, sn, _, cn = cull_solids(x, y, 0.3, r.dalpha, 1500, seg, circ, 8)
    assert sn.mean() < 0.25 * len(seg) and cn.mean() < 0.25 * len(circ)
    mid = 0.5 * (seg[3, 0:2] + seg[3, 2:4])
    sl, sn, _, _ = cull_solids(mid[0], mid[1], 0.3, r.dalpha, 1500, seg, circ, 8)
    assert all(3 in sl[b, :sn[b]] for b in range(len(sn)))
    _, _, cl, cn = cull_solids(circ[2, 0], circ[2, 1], 0.3, r.dalpha, 1500, seg, circ, 8)
    assert all(2 in cl[b, :cn[b]] for b in range(len(cn)))
    # ascending indices in every block: the kernel meets the hits in the exhaustive order
    assert all(np.all(np.diff(sl[b, :sn[b]]) > 0) for b in range(len(sn)))


def test_reference_agrees_with_cylindrical_rows_and_wide_fov():
    r = Renderer(get_scene(load_world("room"), False), 64, 48, (-50, 40), "cylindrical")
    a = r.render(1.0, 4.0, 2.0)
    b = r.render(1.0, 4.0, 2.0, reference=True)
    assert np.mean(np.abs(a - b) > 1e-6) < 0.005
    assert np.allclose(np.diff(r.tan_rows), np.diff(r.tan_rows)[0])   # uniform in tan(elevation)


@pytest.mark.parametrize("name", ["room", "campus"])
@pytest.mark.parametrize("k", [1, 37, 90, 271])
def test_turning_by_k_columns_rolls_the_panorama_by_k(name, k):
    """Column j looks at azimuth θ − 2πj/W, so P(θ + 2πk/W) = roll(P(θ), +k, axis=1)."""
    W = 360
    r = Renderer(get_scene(load_world(name), False), W, 40)
    x, y, _ = POSES[name]
    p0 = r.render(x, y, 0.0).copy()
    pk = r.render(x, y, k * TWO_PI / W)
    same = np.abs(np.roll(p0, k, axis=1) - pk) <= 1e-6
    assert same.mean() > 0.99
    # a mismatch can only come from a ray grazing an edge: a handful of columns
    assert (~same.all(axis=0)).sum() <= 3
    # and it is not the identity: the unrolled panoramas differ
    assert np.abs(p0 - pk).mean() > 0.01


def test_column_convention_with_a_landmark_due_east():
    """A red pole due east (+x) of the camera: at heading 0 it is in column 0; facing
    north (90°) it is on the robot's right, a quarter turn clockwise: column W/4."""
    w = parse_world({"world": "pole", "materials": {"r": [1, 0, 0]}, "light": {"ambient": 1.0},
                     "objects": [{"type": "cylinder", "centre": [3, 0], "radius": 0.1, "height": 2,
                                  "material": "r"}]}, "<pole>")
    r = Renderer(get_scene(w, True), 360, 20)
    for heading_deg, col in ((0, 0), (90, 90), (180, 180), (-90, 270)):
        img = r.render(0.0, 0.0, math.radians(heading_deg))
        red = np.flatnonzero(img[10, :, 0] - img[10, :, 1] > 0.5)
        centre = math.degrees(np.angle(np.exp(1j * np.radians(red)).mean()))   # circular mean
        assert len(red) >= 3 and abs((centre - col + 180) % 360 - 180) < 0.01, heading_deg
    az = r.column_azimuths(math.radians(90))
    assert az[0] == pytest.approx(math.pi / 2) and az[90] == pytest.approx(0.0, abs=1e-12)


def test_wall_floor_and_sky_rows_match_the_geometry():
    """In the 10 m box seen from its centre, column 0 looks at the east wall 5 m
    away: rows between atan(-1/5) and atan(2/5) are wall, the others floor / sky."""
    r = Renderer(get_scene(box_world(), True), 8, 120, (-45, 45))
    img = r.render(5.0, 5.0, 0.0)
    col = img[:, 0, :]
    elev = r.elevation
    wall = (elev <= math.atan2(2, 5)) & (elev >= math.atan2(-1, 5))
    assert np.allclose(col[wall], [1, 0, 0])
    assert np.allclose(col[~wall & (elev < 0)], [0, 1, 0])
    assert np.allclose(col[~wall & (elev > 0)], [0, 0, 1])
    # a 45° column looks at the corner, 5√2 m away: the wall ends lower there
    c45 = img[:, 7, :]                   # column 7 of 8 looks at azimuth -315° = +45°
    top = math.atan2(2, 5 * math.sqrt(2))
    assert np.allclose(c45[(elev > top + 0.02)], [0, 0, 1])


def test_a_low_object_does_not_hide_the_wall_behind_it():
    d = {"world": "b2", "materials": {"r": [1, 0, 0], "g": [0, 1, 0], "k": [0, 0, 0]},
         "sky": {"horizon": [0, 0, 1], "zenith": [0, 0, 1]}, "floor": "g", "light": {"ambient": 1.0},
         "objects": [{"type": "wall", "points": [[0, 0], [10, 0], [10, 10], [0, 10]], "closed": True,
                      "height": 3.0, "material": "r"},
                     {"type": "box", "centre": [7, 5], "size": [0.4, 2], "height": 0.5, "material": "k"}]}
    r = Renderer(get_scene(parse_world(d, "<b2>"), True), 8, 120, (-45, 45))
    col = r.render(5.0, 5.0, 0.0)[:, 0, :]
    elev = r.elevation
    box_rows = (elev <= math.atan2(-0.5, 1.8)) & (elev >= math.atan2(-1, 1.8))
    assert np.allclose(col[box_rows], 0)                     # the box face at 1.8 m
    assert np.allclose(col[(elev > 0) & (elev < math.atan2(2, 5))], [1, 0, 0])   # the wall above it


def test_grey_is_the_luma_of_rgb():
    w = load_world("room")
    g = Renderer(get_scene(w, False), 120, 30).render(*POSES["room"])
    c = Renderer(get_scene(w, True), 120, 30).render(*POSES["room"])
    assert np.allclose(g, c @ LUMA.astype(np.float32), atol=2e-5)


def test_textures_are_deterministic_for_a_seed():
    a = build_scene(load_world("room"), colour=False)
    b = build_scene(load_world("room"), colour=False)
    assert np.array_equal(a.atlas, b.atlas)
    d = {"world": "s", "seed": 1, "objects": [{"type": "wall", "points": [[0, 0], [3, 0]], "height": 2,
                                               "material": "bricks"}]}
    s1 = build_scene(parse_world(d), False)
    s2 = build_scene(parse_world({**d, "seed": 2}), False)
    assert s1.atlas.shape == s2.atlas.shape and not np.array_equal(s1.atlas, s2.atlas)
    # texture sides are powers of two (wrapping is a bit mask in the kernel)
    for s in (a, s1):
        w, h = s.levels[:, 0, 1], s.levels[:, 0, 2]
        assert np.all((w & (w - 1)) == 0) and np.all((h & (h - 1)) == 0)


def test_distant_walls_are_filtered_not_aliased():
    """Bricks seen at 40 m through 1° pixels must not turn into noise: the chosen
    mip level averages them; at 1.5 m the bricks show."""
    def wall_at(dist):
        d = {"world": "bw", "light": {"ambient": 1.0},
             "objects": [{"type": "wall", "points": [[dist, -60], [dist, 60]], "height": 40, "material": "bricks"}]}
        r = Renderer(get_scene(parse_world(d, f"<bw{dist}>"), False), 360, 60)
        img = r.render(0.0, 0.0, 0.0)
        rows = (r.elevation > 0) & (r.elevation < math.radians(10))     # on the wall at both distances
        cols = np.r_[0:15, 345:360]
        return img[np.ix_(rows, cols)]
    near, far = wall_at(1.5), wall_at(40.0)
    assert near.std() > 0.05
    assert far.std() < 0.3 * near.std()
    assert abs(far.mean() - near.mean()) < 0.1                 # same average brick colour


def test_distractors_move_and_can_be_hidden():
    scene = get_scene(load_world("corridor"), False)
    r = Renderer(scene, 180, 30)
    pose = (30.0, 1.2, 0.0)
    r.set_time(0.0)
    a = r.render(*pose).copy()
    r.set_time(3.0)
    b = r.render(*pose).copy()
    changed = np.abs(a - b).max(axis=0) > 1e-6
    assert 0 < changed.sum() < 0.5 * 180                      # people moved, the corridor did not
    r.set_time(3.0, enabled=False)
    c = r.render(*pose)
    bare = Renderer(scene, 180, 30)
    bare.circ = bare.circ[:bare.n_static].copy()
    bare.distractors = []
    assert np.array_equal(c, bare.render(*pose))


def test_distractor_paths_match_the_polyline_walk():
    from groups.io.world.description import Distractor
    from groups.io.world.scene import DistractorPaths, path_position
    ds = [Distractor(((0, 0), (3, 0), (3, 4)), False, 1.2, 0.25, 1.7, "red", 0.5),
          Distractor(((1, 1), (2, 1), (2, 2)), True, 0.7, 0.25, 1.7, "blue", 3.0),
          Distractor(((5, 5), (6, 6)), False, 1.0, 0.25, 1.7, "green", 0.0)]
    paths = DistractorPaths(ds)
    for t in np.linspace(0, 40, 97):
        want = [path_position(np.array(d.path), d.closed, d.phase + d.speed * t) for d in ds]
        np.testing.assert_allclose(paths.positions(t), want, atol=1e-12)
    # to and fro on an open path: back at the start after twice its length
    assert np.allclose(paths.positions(2 * 7 / 1.2 - 0.5 / 1.2)[0], (0, 0))


def test_occlusion_columns_wrap_around():
    az = np.arange(360) * TWO_PI / 360
    m = occlusion_columns(az, 0, 180)
    assert m.sum() == 180 and m[0] and m[179] and not m[180]
    m = occlusion_columns(az, 270, 90)                          # wraps through 0
    assert m.sum() == 180 and m[300] and m[0] and m[89] and not m[90] and not m[200]
    assert occlusion_columns(az, 0, 360).all()
    # rounding just below a bound does not move a column out of the interval
    assert occlusion_columns(np.array([-1e-15, math.pi - 1e-15]), 0, 180).tolist() == [True, False]


def test_camera_model_low_light():
    rng = np.random.default_rng(0)
    base = np.full((200, 200), 0.5, np.float32)
    img = base.copy()
    apply_camera(img, 0.2, 1.0, 0.0, 0.0, 0, rng)
    assert np.allclose(img, 0.1)                                # illumination only scales
    img = base.copy()
    apply_camera(img, 0.2, 5.0, 400.0, 0.0, 0, rng)             # dark, gain compensates: noisy
    assert img.mean() == pytest.approx(0.5, abs=0.01)
    # Poisson: var(N/photons) = L I / photons, times gain²
    assert img.var() == pytest.approx(25 * 0.1 / 400, rel=0.1)
    img = base.copy()
    apply_camera(img, 1.0, 1.0, 0.0, 0.05, 0, rng)
    assert img.std() == pytest.approx(0.05, rel=0.05)
    img = np.linspace(0, 1, 1000, dtype=np.float32)
    apply_camera(img, 1.0, 1.0, 0.0, 0.0, 2, rng)
    assert np.allclose(np.unique(img), [0.0, 1 / 3, 2 / 3, 1.0])
    a, b = base.copy(), base.copy()
    apply_camera(a, 0.1, 8.0, 100.0, 0.01, 8, np.random.default_rng(5))
    apply_camera(b, 0.1, 8.0, 100.0, 0.01, 8, np.random.default_rng(5))
    assert np.array_equal(a, b)


def test_renderer_rejects_bad_rows():
    s = get_scene(load_world("room"), False)
    with pytest.raises(ValueError, match="elevation range"):
        Renderer(s, 10, 10, (30, -30))
    with pytest.raises(ValueError, match="projection"):
        Renderer(s, 10, 10, projection="fisheye")
