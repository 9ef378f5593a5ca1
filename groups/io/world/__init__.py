"""The synthetic panoramic world: floor plans, ray-cast panoramas, a unicycle robot.

- :mod:`.description` — the world file format (YAML/JSON), validation, loading;
  :mod:`.builtins` — the built-in worlds ``room``, ``campus``, ``corridor``, ``grid9``.
- :mod:`.textures` — procedural textures and mip pyramids; :mod:`.scene` — a world
  as the arrays the ray caster reads.
- :mod:`.render` — the numba ray caster (and its numpy reference), camera model,
  occlusion; the panorama conventions are stated there.
- :mod:`.robot` — unicycle kinematics, trajectories, odometry, collisions.
- :mod:`.groups` — the registered groups ``io.robot`` and ``io.panorama``.
- :mod:`.plan` — floor-plan figures; :mod:`.cli` — ``neurosim world show|render|list``.
"""
from . import groups  # noqa: F401  (registers io.robot and io.panorama)
from .description import World, load_world
from .render import Renderer
from .scene import get_scene

__all__ = ["World", "load_world", "Renderer", "get_scene"]
