"""``neurosim world list | show | render`` through add_commands on a bare parser."""
import argparse

import numpy as np
import pytest
from PIL import Image

from neurosim import BuildError, SpecError
from groups.io.world.cli import add_commands, parse_pose


def run(argv):
    parser = argparse.ArgumentParser(prog="neurosim")
    add_commands(parser.add_subparsers(dest="command"))
    args = parser.parse_args(argv)
    return args.func(args)


def test_render_writes_the_panorama(tmp_path, capsys):
    out = tmp_path / "pano.png"
    assert run(["world", "render", "room", "--pose", "2.5,3,90", "-o", str(out), "--width", "180",
                "--height", "30"]) == 0
    im = np.asarray(Image.open(out))
    assert im.shape == (30, 180) and im.std() > 10
    assert "wrote" in capsys.readouterr().out
    rgb = tmp_path / "rgb.png"
    run(["world", "render", "campus", "--pose", "15,15,0", "-o", str(rgb), "--width", "90", "--height", "15",
         "--colour", "--scale", "2", "--set", "occlusion=[0, 180]"])
    im = np.asarray(Image.open(rgb))
    assert im.shape == (30, 180, 3)
    assert im[:, 100:].max() == 0 and im[:, 2:90].max() > 0          # the left half is hidden


@pytest.mark.slow
def test_show_draws_the_plan_with_a_trajectory(tmp_path):
    out = tmp_path / "plan.png"
    assert run(["world", "show", "room", "-o", str(out), "--robot", "trajectory=loop",
                "--robot", "radius=1.5"]) == 0
    im = Image.open(out)
    assert im.size[0] > 300 and im.size[1] > 300
    assert run(["world", "show", "campus", "-o", str(tmp_path / "c.pdf"), "--all"]) == 0


def test_list(capsys):
    assert run(["world", "list"]) == 0
    text = capsys.readouterr().out
    assert all(n in text for n in ("room", "campus", "corridor", "grid9"))


def test_user_mistakes_are_neurosim_errors(tmp_path):
    with pytest.raises(SpecError, match="--pose '1,2': expected X,Y,THETA"):
        run(["world", "render", "room", "--pose", "1,2", "-o", str(tmp_path / "p.png")])
    with pytest.raises(SpecError, match="unknown world 'rom'; did you mean 'room'"):
        run(["world", "render", "rom", "--pose", "1,2,0", "-o", str(tmp_path / "p.png")])
    with pytest.raises(SpecError, match="--set widht: unknown parameter; did you mean 'width'"):
        run(["world", "render", "room", "--pose", "1,2,0", "-o", str(tmp_path / "p.png"), "--set", "widht=3"])
    with pytest.raises(BuildError, match="does not exist"):
        run(["world", "render", "room", "--pose", "1,2,0", "-o", str(tmp_path / "no" / "p.png")])
    with pytest.raises(SpecError, match="unknown image type"):
        run(["world", "show", "room", "-o", str(tmp_path / "p.txt")])
    with pytest.raises(SpecError, match="--robot trajectory: expected one of"):
        run(["world", "show", "room", "-o", str(tmp_path / "p.png"), "--robot", "trajectory=spiral"])
    with pytest.raises(BuildError, match="world file not found"):
        run(["world", "show", str(tmp_path / "w.yaml"), "-o", str(tmp_path / "p.png")])
    assert parse_pose(" 1.5, -2 ,45") == (1.5, -2.0, 45.0)


@pytest.mark.parametrize("pose, words", [
    ("100,100,0", "--pose 100,100,0: (100, 100) is outside world 'room' (x in (0, 5) m, y in (0, 6) m)"),
    ("5.2,3,0", "--pose 5.2,3,0: (5.2, 3) is outside world 'room' (x in (0, 5) m, y in (0, 6) m)"),
    ("=-0.5,3,0", "--pose -0.5,3,0: (-0.5, 3) is outside world 'room' (x in (0, 5) m, y in (0, 6) m)"),
])
def test_render_refuses_a_pose_outside_the_world(tmp_path, pose, words):
    out = tmp_path / "p.png"
    with pytest.raises(SpecError) as e:
        run(["world", "render", "room", *([f"--pose{pose}"] if pose[0] == "=" else ["--pose", pose]),
             "-o", str(out)])
    assert str(e.value) == words
    assert not out.exists()


def test_render_refuses_a_pose_inside_a_solid(tmp_path):
    with pytest.raises(SpecError) as e:          # the campus bin, a 0.6 m box at (14, 4)
        run(["world", "render", "campus", "--pose", "14,4,0", "-o", str(tmp_path / "p.png")])
    assert str(e.value) == ("--pose 14,4,0: (14, 4) is inside a solid of world 'campus' (a box, cylinder "
                            "or tree trunk); the camera would see its inside")


def test_pose_help_gives_the_units(capsys):
    with pytest.raises(SystemExit):
        run(["world", "render", "--help"])
    assert "heading in degrees" in capsys.readouterr().out


def test_the_readme_and_the_command_name_the_same_worlds(tmp_path, capsys):
    from pathlib import Path
    import re
    readme = (Path(__file__).resolve().parents[2] / "README.md").read_text()
    row = next(line for line in readme.splitlines() if line.startswith("| `neurosim world "))
    named = re.findall(r"`([a-z][a-z0-9_]*)`", row.split("|")[-2])
    assert "cxt_abc" in named
    assert run(["world", "list"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert set(named) == set(listed)
    assert run(["world", "show", "cxt_abc", "-o", str(tmp_path / "cxt.png")]) == 0
