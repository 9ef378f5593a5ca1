"""The synthetic world's source groups: ``io.robot`` (where the robot is, what its
odometry says) and ``io.panorama`` (what its panoramic camera and compass see).

Two groups rather than one ``io.world``: the camera also renders poses that come
from elsewhere (a dataset's ground truth, a planner), the robot's odometry feeds
path integration without any image, and a homing network closes the loop
``panorama → … → motor → robot (delay 1) → panorama`` through the robot's
``action`` input. Both load the same world (cached) by name or file. A typical
network::

    robot:  {type: io.robot, params: {world: room, trajectory: line, step: 0.02}}
    camera: {type: io.panorama, params: {world: room, width: 360, height: 60}}
    links:
      - {from: robot.pose, to: camera, role: pose}
      - {from: robot.time, to: camera, role: time}      # optional: distractors in step

Conventions (see :mod:`.render`): world frame x east, y north, angles
counter-clockwise from +x; outputs in radians, parameters in degrees. Column 0 of
the panorama looks along the heading, column ``j`` at azimuth
``heading − 2π j / W``.
"""
from __future__ import annotations

import logging
import math

import numpy as np

from neurosim import BuildError, EndOfData, Group, Input, Output, Param, Port, SpecError, register_group

from . import robot as rb
from .description import Distractor, World, load_world
from .render import PROJECTIONS, Renderer, apply_camera, occlusion_columns
from .scene import PEOPLE_MATERIALS, distractor_rows, get_scene

TWO_PI = 2.0 * math.pi
log = logging.getLogger(__name__)


def _world(group: Group) -> World:
    try:
        return load_world(group.p.world)
    except (SpecError, BuildError) as e:
        raise type(e)(f"group '{group.name}': param world: {e}") from None


def _bad(group: Group, param: str, text: str) -> SpecError:
    return SpecError(f"group '{group.name}' ({group.type_name}) param {param}: {text}")


def _point(group, name, v) -> tuple[float, float]:
    if v is None or len(v) != 2 or not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        raise _bad(group, name, f"expected a point [x, y] in metres, got {v!r}")
    return float(v[0]), float(v[1])


# =============================================================================
@register_group("io.robot")
class Robot(Group):
    """Unicycle robot in a synthetic world: exact ground-truth pose, odometry, time.

    Kinematics over one step ``dt`` (exact arc): ``θ' = θ + ω dt``,
    ``(x', y') = (x, y) + v dt sinc(ω dt/2) (cos, sin)(θ + ω dt/2)``. Odometry at
    step ``k`` is the ``(v, ω)`` that moved pose ``k-1`` to pose ``k`` (zero at step
    0), measured as ``v_m = s v + b_v + σ_v n``, ``ω_m = ω + b_ω + σ_ω n'``
    (:mod:`.robot`). Trajectories: ``line`` (the place-field sweeps of
    ``../shared/papers/000_561db3bc90fe481a.txt`` Figs. 9, 11, 12: every ``step`` m
    along a line), ``grid`` (serpentine over a grid, one frame per node, Fig. 3),
    ``loop`` (circles), ``route`` (waypoints, or a world route, driven ``repeat``
    times), ``route_file``, ``places`` (the world's places in order), ``static``
    and ``action`` (closed loop: the ``action`` input drives the robot, e.g. homing,
    Fig. 13-14; solids block it). Outputs: ``pose`` (x m, y m, θ rad in [0, 2π)),
    ``odometry`` (v m/s, ω rad/s), ``time`` (s)."""

    params = {
        "world": Param("room", str, doc="built-in world (room, campus, corridor, grid9, cxt_abc) or a "
                                         ".yaml/.json file"),
        "trajectory": Param("line", str, choices=("line", "grid", "loop", "route", "route_file", "places",
                                                  "static", "action"), doc="how the robot moves"),
        "route": Param(None, str, nullable=True,
                       doc="a world route name (route, line: default the world's 'line' route)"),
        "start": Param(None, list, item=float, length=2, nullable=True, unit="m",
                       doc="line start; start position for static and action (default: the route's or the world's)"),
        "end": Param(None, list, item=float, length=2, nullable=True, unit="m", doc="line end"),
        "heading": Param(None, float, nullable=True, unit="deg",
                         doc="start heading for static/action (default: the world's start heading)"),
        "points": Param(None, list, nullable=True, unit="m", doc="route waypoints [[x, y], ...]"),
        "closed": Param(False, bool, doc="the route comes back to its first point"),
        "file": Param(None, str, nullable=True, doc="route_file: text file of 'x, y' waypoints"),
        "places": Param(None, list, nullable=True, doc="places: names of world places to visit (default all)"),
        "grid": Param(None, list, item=float, length=4, nullable=True, unit="m",
                      doc="grid extent [x0, y0, x1, y1] (default the world area inset by 1 m)"),
        "grid_shape": Param([5, 5], list, item=int, length=2, doc="grid nodes along x and y"),
        "centre": Param(None, list, item=float, length=2, nullable=True, unit="m",
                        doc="loop centre (default the world area centre)"),
        "radius": Param(1.0, float, low=0, open_low=True, unit="m", doc="loop radius"),
        "clockwise": Param(False, bool, doc="loop direction"),
        "step": Param(0.1, float, low=0, open_low=True, unit="m",
                      doc="distance between frames (2 cm indoors and 10 cm outdoors in the paper)"),
        "repeat": Param(1, int, low=1, doc="traversals of the route / loop"),
        "dt": Param(0.1, float, low=0, open_low=True, unit="s", doc="time per step"),
        "turn_rate": Param(90.0, float, low=0, open_low=True, unit="deg/s",
                           doc="turns in place of routes; largest |ω| in action mode"),
        "max_speed": Param(0.5, float, low=0, open_low=True, unit="m/s", doc="largest |v| in action mode"),
        "action_mode": Param("velocity", str, choices=("velocity", "heading"),
                             doc="action input: (v m/s, ω rad/s), or (direction rad, [speed m/s])"),
        "speed": Param(0.2, float, low=0, unit="m/s", doc="heading mode: speed when the action gives none"),
        "body_radius": Param(0.2, float, low=0, unit="m", doc="robot radius for collisions (action mode)"),
        "collisions": Param(True, bool, doc="solids stop the robot (action mode)"),
        "odometry_noise": Param([0.0, 0.0], list, item=float, length=2, unit="m/s, deg/s",
                                doc="standard deviations (σ_v, σ_ω) of the odometry noise"),
        "odometry_bias": Param([0.0, 0.0], list, item=float, length=2, unit="m/s, deg/s",
                               doc="biases (b_v, b_ω) of the odometry"),
        "odometry_scale": Param(1.0, float, low=0, unit="", doc="scale s of the measured speed"),
        "max_steps": Param(None, int, low=1, nullable=True,
                           doc="length for static/action (default unbounded); truncates other trajectories"),
    }
    roles = {"action": Input(doc="action mode: (v, ω) or (direction, [speed]), read with delay 1",
                             dtype="number", ndim=1)}
    outputs = {
        "pose": Output("ground truth x (m), y (m), heading θ (rad, [0, 2π), CCW from +x)", np.float64),
        "odometry": Output("measured v (m/s), ω (rad/s) of the last step (zero at step 0)", np.float64),
        "time": Output("time of the frame (s)", np.float64),
    }
    state = ("pose_now", "cursor")
    main_output = "pose"
    parallel_safe = False        # a few scalar operations per step: not worth a thread

    @classmethod
    def example_size(cls):
        return None

    # ------------------------------------------------------------------ build
    def setup(self, inputs):
        p = self.p
        self.world = _world(self)
        w = self.world
        noise, bias = p.odometry_noise, p.odometry_bias
        if min(noise) < 0:
            raise _bad(self, "odometry_noise", f"expected standard deviations >= 0, got {noise}")
        self.model = rb.OdometryModel(noise[0], math.radians(noise[1]), bias[0], math.radians(bias[1]),
                                      p.odometry_scale)
        self.dt = p.dt
        self.closed_loop = p.trajectory == "action"
        if self.closed_loop and not inputs.get("action"):
            raise BuildError(f"group '{self.name}' (io.robot): trajectory 'action' needs a link to role "
                             f"'action' (e.g. from a motor group, with delay: 1)")
        if not self.closed_loop and inputs.get("action"):
            raise BuildError(f"group '{self.name}' (io.robot): a link feeds role 'action' but trajectory is "
                             f"'{p.trajectory}'; set trajectory: action to drive the robot")
        self._scene = get_scene(w, colour=False)          # kept: the camera of the same world shares it
        geom = self._scene.geometry
        low = geom.seg[:, 4] < 0.5                        # solids reaching below 0.5 m block the body
        self._seg = geom.seg[low & (geom.seg_kind != 2)]  # panels lie on walls: the wall blocks
        self._circ = geom.circ[geom.circ[:, 3] < 0.5]
        if self.closed_loop or p.trajectory == "static":
            xy = _point(self, "start", p.start) if p.start is not None else w.start[:2]
            th = math.radians(p.heading if p.heading is not None else w.start[2])
            self.traj = None
            self.start_pose = np.array([xy[0], xy[1], th])
            self.n_frames = p.max_steps
        else:
            self.traj = self._trajectory()
            self.start_pose = self.traj.poses[0].copy()
            n = len(self.traj)
            self.n_frames = min(n, p.max_steps) if p.max_steps is not None else n
            inside = np.flatnonzero(inside_solids(w, self.traj.poses[:self.n_frames, :2]))
            if len(inside):   # scripted trajectories go where they are told: say so loudly
                k = int(inside[0])
                log.warning("group '%s' (io.robot): %d of %d poses of the %s trajectory are inside a solid of "
                            "world '%s' (first: step %d at x=%.2f, y=%.2f); the camera will see its inside",
                            self.name, len(inside), self.n_frames, p.trajectory, w.name, k,
                            *self.traj.poses[k, :2])
        self.pose_now = self.start_pose.copy()
        self.cursor = 0
        self.shape = (3,)
        return {"pose": Port(3, np.float64), "odometry": Port(2, np.float64), "time": Port(1, np.float64)}

    def _trajectory(self) -> rb.Trajectory:
        p, w = self.p, self.world
        kind = p.trajectory
        turn_step = math.radians(p.turn_rate) * p.dt
        try:
            if kind == "line":
                if p.start is not None or p.end is not None:
                    if p.start is None or p.end is None:
                        raise _bad(self, "start" if p.start is None else "end",
                                   "a line needs both start and end (or neither, to use the world's route)")
                    a, b = _point(self, "start", p.start), _point(self, "end", p.end)
                else:
                    r = w.route(p.route or "line")
                    a, b = r.points[0], r.points[-1]
                if a == b:
                    raise _bad(self, "end", f"expected an end different from the start {list(a)}")
                tr = rb.line(a, b, p.step, p.dt)
                if p.repeat > 1:
                    tr = rb.route([a, b], p.step, turn_step, p.dt, repeat=p.repeat)
                return tr
            if kind == "grid":
                x0, y0, x1, y1 = p.grid if p.grid is not None else (w.area[0] + 1.0, w.area[1] + 1.0,
                                                                    w.area[2] - 1.0, w.area[3] - 1.0)
                nx, ny = p.grid_shape
                if nx < 1 or ny < 1:
                    raise _bad(self, "grid_shape", f"expected at least [1, 1] nodes, got {p.grid_shape}")
                return rb.grid(x0, y0, x1, y1, nx, ny, p.dt)
            if kind == "loop":
                c = _point(self, "centre", p.centre) if p.centre is not None else (
                    0.5 * (w.area[0] + w.area[2]), 0.5 * (w.area[1] + w.area[3]))
                return rb.loop(c, p.radius, p.step, p.dt, p.repeat, p.clockwise)
            if kind in ("route", "route_file", "places"):
                closed = p.closed
                if kind == "route_file":
                    if not p.file:
                        raise _bad(self, "file", "trajectory 'route_file' needs file: path/to/route.csv")
                    pts = rb.read_route_file(p.file)
                elif kind == "places":
                    names = p.places if p.places is not None else list(w.places)
                    if len(names) < 2:
                        raise _bad(self, "places", f"expected at least two places, got {names}")
                    pts = [w.place(str(n)) for n in names]
                elif p.points is not None:
                    pts = [_point(self, f"points[{i}]", q) for i, q in enumerate(p.points)]
                else:
                    r = w.route(p.route) if p.route else None
                    if r is None:
                        raise _bad(self, "route", f"trajectory 'route' needs points: [[x, y], ...] or a world "
                                                  f"route name (routes of '{w.name}': {', '.join(w.routes) or 'none'})")
                    pts, closed = list(r.points), r.closed or p.closed
                return rb.route(pts, p.step, turn_step, p.dt, closed=closed, repeat=p.repeat)
        except ValueError as e:
            raise _bad(self, "trajectory", str(e)) from None
        raise AssertionError(kind)  # pragma: no cover - choices are validated

    def length(self):
        return self.n_frames

    # ------------------------------------------------------------------- run
    def step(self):
        k = self.cursor
        if self.n_frames is not None and k >= self.n_frames:
            raise EndOfData
        if self.traj is not None:
            pose = self.traj.poses[k]
            v, w = self.traj.odometry[k]
            self.pose_now[:] = pose
        elif self.closed_loop and k > 0:
            v, w = self._act()
        else:
            v, w = 0.0, 0.0
        vm, wm = self.model.measure(v, w, self.rng) if k > 0 else (0.0, 0.0)
        out = self.out
        out["pose"][0] = self.pose_now[0]
        out["pose"][1] = self.pose_now[1]
        out["pose"][2] = self.pose_now[2] % TWO_PI
        out["odometry"][0] = vm
        out["odometry"][1] = wm
        out["time"][0] = k * self.dt
        self.cursor = k + 1

    def _act(self) -> tuple[float, float]:
        """Apply the action input for one step; returns the executed (v, ω)."""
        p = self.p
        a = np.asarray(self.x("action"), np.float64).ravel()
        wmax = math.radians(p.turn_rate)
        x, y, th = self.pose_now
        if p.action_mode == "velocity":
            if a.size < 2:
                raise BuildError(f"group '{self.name}': action_mode 'velocity' needs an action of 2 values "
                                 f"(v, ω), got {a.size}")
            v = float(np.clip(np.nan_to_num(a[0]), -p.max_speed, p.max_speed))
            w = float(np.clip(np.nan_to_num(a[1]), -wmax, wmax))
        else:
            direction = a[0] if a.size else np.nan
            if not np.isfinite(direction):
                return 0.0, 0.0                          # no direction: stay
            speed = float(a[1]) if a.size > 1 and np.isfinite(a[1]) else p.speed
            d = float(rb.wrap_pi(direction - th))
            w = float(np.clip(d / self.dt, -wmax, wmax))
            v = float(np.clip(speed, 0.0, p.max_speed)) * max(0.0, math.cos(d))
        nx, ny, nth = rb.unicycle_step(x, y, th, v, w, self.dt)
        if p.collisions and v != 0.0 and rb.blocked(self._seg, self._circ, (x, y), (nx, ny), p.body_radius):
            v = 0.0                                      # bumped: only the rotation happens
            nx, ny, nth = x, y, th + w * self.dt
        self.pose_now[:] = (nx, ny, nth)
        return v, w

    @classmethod
    def example_inputs(cls, params, rng):
        return {"action": [np.zeros(2)]} if params.trajectory == "action" else {}


# =============================================================================
@register_group("io.panorama")
class Panorama(Group):
    """360° panoramic camera and compass in a synthetic world (ray-cast, 2.5-D).

    Image ``I(φ_i, α_j)`` (float32 in [0, 1], (H, W) grey or (H, W, 3) RGB):
    column ``j`` looks at world azimuth ``α_j = θ − 2π j / W`` (column 0 ahead,
    clockwise, not mirrored), row ``i`` at elevation ``φ_i`` within
    ``elevation_range`` (row 0 at the top), as the paper's unrolled omnidirectional
    image (``../shared/papers/000_561db3bc90fe481a.txt`` §2 and Tab. 1: 1500×240 or 750×120 px,
    azimuths from a magnetic compass, 60° of elevation). Camera model:
    ``I = clip(g · (Poisson(N · L · I₀) / N + σ_r n), 0, 1)`` with illumination
    ``L``, gain ``g``, ``N`` photo-electrons at full scale (0: no shot noise), read
    noise ``σ_r``. Occlusion: the columns within the ``occlusion`` interval
    (degrees CCW, relative to the heading or in the world frame) show
    ``occlusion_value`` (the paper's half-panorama occlusion, Fig. 12). Compass:
    ``ĥ = θ + b + σ n``; ``azimuth`` outputs ``ĥ − 2π j / W`` (what the robot
    believes each column sees). ``frame: world`` instead rotates the image so that
    column 0 looks at the believed world azimuth 0."""

    params = {
        "world": Param("room", str, doc="built-in world (room, campus, corridor, grid9, cxt_abc) or a "
                                         ".yaml/.json file"),
        "width": Param(360, int, low=8, high=8192, unit="px",
                       doc="columns W over 360° (the paper: 1500 in Figs. 9 and 11, 750 in Fig. 12)"),
        "height": Param(60, int, low=1, high=4096, unit="px",
                        doc="rows H (the paper: 240 in Figs. 9 and 11, 120 in Fig. 12)"),
        "colour": Param(False, bool, doc="RGB (H, W, 3) instead of grey (H, W)"),
        "elevation_range": Param([-30.0, 30.0], list, item=float, length=2, unit="deg",
                                 doc="elevation of the bottom and top edges"),
        "projection": Param("equirectangular", str, choices=PROJECTIONS,
                            doc="rows uniform in elevation or in tan(elevation)"),
        "camera_height": Param(None, float, low=0, open_low=True, nullable=True, unit="m",
                               doc="camera height (default: the world's)"),
        "frame": Param("robot", str, choices=("robot", "world"),
                       doc="robot: column 0 ahead; world: column 0 at the compass' azimuth 0"),
        "pose": Param(None, list, item=float, length=3, nullable=True, unit="m, m, deg",
                      doc="fixed pose [x, y, heading] when no link feeds role 'pose' (default the world start)"),
        "illumination": Param(1.0, float, low=0, unit="", runtime=True, doc="global illumination factor L"),
        "gain": Param(1.0, float, low=0, unit="", runtime=True, doc="camera gain g"),
        "photons": Param(0.0, float, low=0, unit="e-", doc="photo-electrons at full scale N (0: no shot noise)"),
        "read_noise": Param(0.0, float, low=0, unit="full scale", doc="read noise σ_r"),
        "bits": Param(0, int, low=0, high=16, doc="quantisation bits (0: none)"),
        "occlusion": Param(None, list, item=float, length=2, nullable=True, unit="deg",
                           doc="hidden azimuths [from, to) counter-clockwise, e.g. [0, 180] the left half"),
        "occlusion_frame": Param("robot", str, choices=("robot", "world"),
                                 doc="occlusion relative to the heading or in world azimuths"),
        "occlusion_start": Param(0, int, low=0, doc="first step with the occlusion"),
        "occlusion_stop": Param(None, int, low=0, nullable=True, doc="first step without it again (null: never)"),
        "occlusion_value": Param(0.0, float, low=0, high=1, doc="value of occluded pixels"),
        "distractors": Param(True, bool, runtime=True, doc="show the world's moving distractors"),
        "extra_distractors": Param(0, int, low=0, high=200, doc="random walkers added (seeded by the group)"),
        "compass_noise": Param(0.0, float, low=0, unit="deg", doc="compass noise σ"),
        "compass_bias": Param(0.0, float, unit="deg", doc="compass bias b"),
        "dt": Param(0.1, float, low=0, open_low=True, unit="s",
                    doc="time per step for the distractors when no link feeds role 'time'"),
    }
    roles = {"pose": Input(doc="robot pose (x m, y m, θ rad), e.g. from io.robot.pose", dtype="number", size=3),
             "time": Input(doc="time in seconds (moves the distractors), e.g. io.robot.time",
                           dtype="number", size=1)}
    outputs = {
        "image": Output("panorama (H, W) grey or (H, W, 3) RGB in [0, 1], row 0 at the top, column 0 ahead "
                        "(frame: world — at the compass' azimuth 0)", np.float32),
        "heading": Output("compass heading ĥ (rad, [0, 2π), CCW from +x)", np.float64),
        "azimuth": Output("world azimuth of each column as the compass sees it (rad)", np.float32),
        "elevation": Output("elevation of each row (rad)", np.float32),
        "visible": Output("1 where the column is not occluded, else 0", np.float32),
    }
    main_output = "image"

    @classmethod
    def example_size(cls):
        return None

    def setup(self, inputs):
        p = self.p
        self.world = _world(self)
        lo, hi = p.elevation_range
        if not (-89.0 <= lo < hi <= 89.0):
            raise _bad(self, "elevation_range", f"expected -89 <= bottom < top <= 89 degrees, got {[lo, hi]}")
        if p.occlusion_stop is not None and p.occlusion_stop <= p.occlusion_start:
            raise _bad(self, "occlusion_stop", f"expected a step after occlusion_start ({p.occlusion_start}), "
                                               f"got {p.occlusion_stop}")
        if p.camera_height is not None and self.world.ceiling_height is not None \
                and p.camera_height >= self.world.ceiling_height:
            raise _bad(self, "camera_height", f"expected a camera below the ceiling of '{self.world.name}' "
                                              f"({self.world.ceiling_height} m), got {p.camera_height}")
        scene = get_scene(self.world, colour=p.colour)
        self.renderer = Renderer(scene, p.width, p.height, (lo, hi), p.projection, p.camera_height)
        if p.extra_distractors:
            extra = random_walkers(self.world, p.extra_distractors, self.rng, scene)
            self.renderer.add_distractors(distractor_rows(scene, extra), extra)
        if p.pose is not None:
            self.fixed_pose = np.array([p.pose[0], p.pose[1], math.radians(p.pose[2])])
        else:
            s = self.world.start
            self.fixed_pose = np.array([s[0], s[1], math.radians(s[2])])
        self._rel = -np.arange(p.width) * self.renderer.dalpha       # column azimuths relative to column 0
        self.shape = (p.height, p.width) + ((3,) if p.colour else ())
        return {"image": Port(self.shape, np.float32), "heading": Port(1, np.float64),
                "azimuth": Port(p.width, np.float32), "elevation": Port(p.height, np.float32),
                "visible": Port(p.width, np.float32)}

    def init(self):
        self.out["elevation"][:] = self.renderer.elevation

    def step(self):
        self._step(reference=False)

    def step_reference(self):
        """:meth:`step` with the plain-numpy renderer (for the contract tests)."""
        self._step(reference=True)

    def _step(self, reference: bool):
        p = self.p
        pose = np.asarray(self.x("pose"), np.float64) if self.has_input("pose") else self.fixed_pose
        x, y, th = float(pose[0]), float(pose[1]), float(pose[2])
        t = float(np.asarray(self.x("time")).ravel()[0]) if self.has_input("time") else self.step_index * p.dt
        self.renderer.set_time(t, enabled=p.distractors)
        compass = th + math.radians(p.compass_bias)
        if p.compass_noise > 0:
            compass += math.radians(p.compass_noise) * float(self.rng.standard_normal())
        compass %= TWO_PI
        if p.frame == "robot":
            theta0, az0 = th, compass
        else:
            theta0, az0 = th - compass, 0.0
        img = self.out["image"]
        self.renderer.render(x, y, theta0, img, reference=reference)
        az = np.mod(az0 + self._rel, TWO_PI)
        self.out["heading"][0] = compass
        self.out["azimuth"][:] = az
        vis = self.out["visible"]
        vis[:] = 1.0
        if p.occlusion is not None and self.step_index >= p.occlusion_start and (
                p.occlusion_stop is None or self.step_index < p.occlusion_stop):
            ref = az if p.occlusion_frame == "world" else np.mod(self._rel if p.frame == "robot"
                                                                 else az - compass, TWO_PI)
            hidden = occlusion_columns(ref, p.occlusion[0], p.occlusion[1])
            img[:, hidden] = p.occlusion_value
            vis[hidden] = 0.0
        if p.illumination != 1.0 or p.gain != 1.0 or p.photons > 0 or p.read_noise > 0 or p.bits > 0:
            apply_camera(img, p.illumination, p.gain, p.photons, p.read_noise, p.bits, self.rng)


def inside_solids(world: World, xy: np.ndarray) -> np.ndarray:
    """Which positions (N, 2) lie inside a box, a cylinder or a tree trunk."""
    xy = np.asarray(xy, np.float64).reshape(-1, 2)
    inside = np.zeros(len(xy), bool)
    for b in world.boxes:
        a = math.radians(b.angle)
        d = xy - b.centre
        u = d[:, 0] * math.cos(a) + d[:, 1] * math.sin(a)
        v = -d[:, 0] * math.sin(a) + d[:, 1] * math.cos(a)
        inside |= (np.abs(u) < b.size[0] / 2) & (np.abs(v) < b.size[1] / 2) & (b.bottom < world.camera_height)
    discs = [(c.centre, c.radius) for c in world.cylinders if c.bottom < world.camera_height]
    discs += [(t.centre, t.trunk_radius) for t in world.trees]
    for centre, r in discs:
        inside |= np.hypot(*(xy - centre).T) < r
    return inside


def random_walkers(world: World, n: int, rng: np.random.Generator, scene) -> list[Distractor]:
    """``n`` people walking to and fro between random points of the world's area
    whose straight path crosses no solid (tried up to 200 times each)."""
    x0, y0, x1, y1 = world.area
    m = 0.3
    seg = scene.geometry.seg
    seg = seg[seg[:, 4] < 1.7]
    circ = scene.geometry.circ
    circ = circ[circ[:, 3] < 1.7]
    out = []
    for i in range(n):
        for _ in range(200):
            a = rng.uniform((x0 + m, y0 + m), (x1 - m, y1 - m))
            b = rng.uniform((x0 + m, y0 + m), (x1 - m, y1 - m))
            if np.hypot(*(b - a)) > 1.0 and not rb.blocked(seg, circ, a, b, 0.25):
                break
        else:
            continue
        out.append(Distractor(path=(tuple(a), tuple(b)), closed=False, speed=float(rng.uniform(0.6, 1.4)),
                              radius=0.25, height=float(rng.uniform(1.55, 1.9)),
                              material=PEOPLE_MATERIALS[i % len(PEOPLE_MATERIALS)],
                              phase=float(rng.uniform(0, 10))))
    return out


__all__ = ["Robot", "Panorama", "random_walkers", "inside_solids"]
