"""``neurosim world …``: list the built-in worlds, draw a floor plan with a
trajectory, render one panorama.

:func:`add_commands` adds the ``world`` command to the ``neurosim`` argument
parser (wired through the ``neurosim.commands`` entry point). Handlers return an
exit status and raise :class:`~neurosim.NeurosimError` subclasses for a user's
mistakes (the CLI prints the message without a traceback)."""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import yaml

from neurosim import BuildError, SpecError
from neurosim.params import resolve_params
from neurosim.yamlio import Loader

from .description import builtin_names, load_world


def add_commands(subparsers) -> None:
    """Add ``world list | show | render`` to an argparse subparsers object."""
    p = subparsers.add_parser("world", help="the synthetic panoramic world: list, show a floor plan, render",
                              description="The synthetic panoramic world (built-ins or a .yaml/.json file).")
    sub = p.add_subparsers(dest="world_command", metavar="WORLD_COMMAND")
    p.set_defaults(func=lambda args: _help(p))

    s = sub.add_parser("list", help="list the built-in worlds")
    s.set_defaults(func=cmd_list)

    s = sub.add_parser("show", help="draw the floor plan (and a robot trajectory) to an image")
    s.add_argument("world", help="built-in world name or .yaml/.json file")
    s.add_argument("-o", "--output", default="world.png", metavar="FILE", help="image file (default world.png)")
    s.add_argument("--robot", action="append", metavar="K=V",
                   help="io.robot param for the trajectory drawn, e.g. trajectory=loop radius=1.5 (repeatable)")
    s.add_argument("--all", action="store_true", help="show every solid (distant buildings too)")
    s.add_argument("--no-routes", action="store_true", help="do not draw the world's routes and places")
    s.set_defaults(func=cmd_show)

    s = sub.add_parser("render", help="render one panorama at a pose to an image")
    s.add_argument("world", help="built-in world name or .yaml/.json file")
    s.add_argument("--pose", required=True, metavar="X,Y,THETA",
                   help="position in metres and heading in degrees (counter-clockwise from +x); "
                        "a negative x is written --pose=-1,2,0")
    s.add_argument("-o", "--output", default="pano.png", metavar="FILE", help="image file (default pano.png)")
    s.add_argument("--width", type=int, default=1500, help="columns (default 1500)")
    s.add_argument("--height", type=int, default=240, help="rows (default 240)")
    s.add_argument("--colour", "--color", action="store_true", help="RGB instead of grey")
    s.add_argument("--scale", type=int, default=1, help="enlarge the image N times (nearest) for viewing")
    s.add_argument("--set", action="append", metavar="K=V", help="io.panorama param, e.g. illumination=0.2")
    s.set_defaults(func=cmd_render)


def _help(p) -> int:
    p.print_help()
    return 2


def _kv(items, option: str) -> dict:
    out = {}
    for item in items or ():
        if "=" not in item:
            raise SpecError(f"{option} {item!r}: expected K=V")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = yaml.load(v, Loader=Loader) if v.strip() else None
        except yaml.YAMLError as e:
            raise SpecError(f"{option} {item!r}: cannot read the value ({e})") from None
    return out


def _instantiate(cls, params: dict, option: str):
    """Build and set up one group outside a network (no input links)."""
    from .groups import Panorama  # noqa: F401  (registers)

    p = resolve_params(cls.params, params, lambda k: f"{option} {k}" if k else option)
    g = cls("world", p, None, np.random.default_rng(0))
    ports = g.setup({role: [] for role in cls.roles})
    g.out = {k: np.zeros(v.shape, v.dtype) for k, v in ports.items()}
    g.inputs = {}
    g.init()
    return g


def _check_output(path: str) -> Path:
    out = Path(path)
    if not out.parent.exists():
        raise BuildError(f"{out}: the folder {out.parent} does not exist")
    if out.suffix.lower() not in (".png", ".jpg", ".jpeg", ".pdf", ".svg", ".tif", ".tiff", ".bmp"):
        raise SpecError(f"{out}: unknown image type {out.suffix!r} (use .png, .jpg, .pdf or .svg)")
    return out


def cmd_list(args) -> int:
    for name in builtin_names():
        w = load_world(name)
        x0, y0, x1, y1 = w.area
        print(f"{name:10s} {x1 - x0:g} x {y1 - y0:g} m  {w.doc}")
    return 0


def cmd_show(args) -> int:
    from .groups import Robot
    from .plan import draw_world

    world = load_world(args.world)
    out = _check_output(args.output)
    traj = None
    if args.robot:
        params = {"world": args.world, **_kv(args.robot, "--robot")}
        g = _instantiate(Robot, params, "--robot")
        traj = g.traj.poses if g.traj is not None else g.start_pose[None, :]
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig = draw_world(world, trajectory=traj, routes=not args.no_routes, places=not args.no_routes,
                     extent="all" if args.all else "area")
    try:
        fig.savefig(out, dpi=150)
    except (OSError, ValueError) as e:
        raise BuildError(f"{out}: cannot write the image ({e})") from None
    finally:
        plt.close(fig)
    print(f"wrote {out}")
    return 0


def parse_pose(text: str) -> tuple[float, float, float]:
    parts = [t for t in text.replace(" ", "").split(",") if t]
    try:
        x, y, th = (float(t) for t in parts)
    except ValueError:
        raise SpecError(f"--pose {text!r}: expected X,Y,THETA (metres, metres, degrees)") from None
    if not all(math.isfinite(v) for v in (x, y, th)):
        raise SpecError(f"--pose {text!r}: expected finite numbers")
    return x, y, th


def cmd_render(args) -> int:
    from PIL import Image

    from .groups import Panorama

    from .groups import inside_solids

    x, y, th = parse_pose(args.pose)
    world = load_world(args.world)
    x0, y0, x1, y1 = world.area
    if not (x0 < x < x1 and y0 < y < y1):   # behind the walls the panorama shows their back faces
        raise SpecError(f"--pose {args.pose}: ({x:g}, {y:g}) is outside world '{world.name}' (x in "
                        f"({x0:g}, {x1:g}) m, y in ({y0:g}, {y1:g}) m)")
    if inside_solids(world, np.array([[x, y]]))[0]:
        raise SpecError(f"--pose {args.pose}: ({x:g}, {y:g}) is inside a solid of world '{world.name}' "
                        f"(a box, cylinder or tree trunk); the camera would see its inside")
    out = _check_output(args.output)
    if args.scale < 1 or args.scale > 16:
        raise SpecError(f"--scale {args.scale}: expected an integer in [1, 16]")
    params = {"world": args.world, "width": args.width, "height": args.height, "colour": args.colour,
              **_kv(args.set, "--set"), "pose": [x, y, th]}
    g = _instantiate(Panorama, params, "--set")
    g.step()
    img = np.clip(g.out["image"], 0, 1)
    im = Image.fromarray((img * 255 + 0.5).astype(np.uint8))     # (H, W) -> L, (H, W, 3) -> RGB
    if args.scale > 1:
        im = im.resize((im.width * args.scale, im.height * args.scale), Image.NEAREST)
    try:
        im.save(out)
    except (OSError, ValueError) as e:
        raise BuildError(f"{out}: cannot write the image ({e})") from None
    print(f"wrote {out} ({g.p.width}x{g.p.height}, heading {th:g} deg, column 0 ahead, azimuth decreasing "
          f"to the right)")
    return 0


__all__ = ["add_commands", "cmd_list", "cmd_show", "cmd_render", "parse_pose"]


if __name__ == "__main__":  # pragma: no cover - for trying without the entry point
    ap = argparse.ArgumentParser(prog="world")
    add_commands(ap.add_subparsers(dest="command"))
    a = ap.parse_args()
    raise SystemExit(a.func(a))
