"""docs/tutorial.md is run as written: each YAML block is written to the file its
first line names, each `$ neurosim …` command of a ``console`` block is run in
order and prints what the page shows (``…`` for what changes between runs), and
the numbers the text states (the Gaussian stencil's sum, the prototypes
learned) are those of the code."""
from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from neurosim.cli import main
from neurosim.profiling import CompileNotice
from neurosim.network import build
from neurosim.record import load_recording
from neurosim.spec import load_spec

TUTORIAL = Path(__file__).resolve().parents[2] / "docs" / "tutorial.md"
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.S | re.M)
PROGRESS = re.compile(r"^\s*\d+%\|.*step/s\]\s*$")


def blocks() -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in FENCE.finditer(TUTORIAL.read_text())]


def commands(body: str) -> list[tuple[str, list[str]]]:
    """[(command, expected output lines)] of a console block."""
    out: list[tuple[str, list[str]]] = []
    for line in body.splitlines():
        if line.startswith("$ "):
            out.append((line[2:], []))
        elif out:
            out[-1][1].append(line)
    return out


def run(command: str, capsys) -> tuple[int, list[str]]:
    argv = shlex.split(command)
    assert argv[0] == "neurosim", command
    capsys.readouterr()
    code = main(argv[1:])
    cap = capsys.readouterr()
    # the progress bar (on stderr) is not part of what the page shows, nor the
    # first run's compile notice (it depends on the numba cache, not on the command)
    lines = [line for chunk in (cap.out + cap.err).splitlines() for line in chunk.split("\r")]
    return code, [line for line in lines if line.strip() and not PROGRESS.search(line)
                  and line != CompileNotice.MESSAGE]


def matches(shown: str, printed: str) -> bool:
    pattern = ".*?".join(re.escape(part) for part in shown.split("…"))
    return re.fullmatch(pattern, printed) is not None


def test_every_block_runs_as_shown(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    written: dict[str, bool] = {}   # file → used by a command since it was written
    ran = 0
    for lang, body in blocks():
        if lang == "yaml":
            first = body.splitlines()[0]
            assert first.startswith("# file: "), f"a YAML block must name its file: {first!r}"
            name = first.removeprefix("# file: ").strip()
            assert written.get(name, True), f"{name} was rewritten before any command used it"
            Path(name).write_text(body)
            written[name] = False
        elif lang == "console" or (lang == "" and body.startswith("$ neurosim")):
            for command, shown in commands(body):
                code, printed = run(command, capsys)
                ran += 1
                for name in written:
                    if name in shlex.split(command):
                        written[name] = True
                if lang == "console":   # the whole output, line by line
                    assert len(printed) == len(shown) and all(map(matches, shown, printed)), \
                        f"$ {command}\nshown:\n" + "\n".join(shown) + "\nprinted:\n" + "\n".join(printed)
                    assert (code == 0) == (not any("error:" in s for s in shown)), (command, code)
                else:                   # an excerpt: its lines appear in the output
                    missing = [s for s in shown if s not in printed]
                    assert not missing, f"$ {command}: not printed: {missing}"
    assert ran >= 12
    assert all(written.values()), f"files no command used: {[n for n, u in written.items() if not u]}"
    # what the last steps left: a run with its recordings and both pictures
    used = load_recording("runs/tutorial", "memory.w.used")
    assert used[-1] == 4   # "4 prototypes of the 32"
    assert (tmp_path / "runs" / "tutorial" / "activity.png").stat().st_size > 10_000
    assert (tmp_path / "tutorial.png").read_bytes()[:4] == b"\x89PNG"


def test_the_numbers_the_text_states(tmp_path, capsys):
    text = TUTORIAL.read_text()
    stencil = next(b for lang, b in blocks() if lang == "yaml" and "one_to_neighborhood" in b and "scales" not in b
                   and "loop" not in b.splitlines()[1])
    (tmp_path / "t.yaml").write_text(stencil)
    with build(load_spec(tmp_path / "t.yaml")) as net:
        (link,) = [l for l in net.links if l.topology.type_name == "one_to_neighborhood"]
        total = float(link.topology.w.sum())
    assert f"sums to {total:.2f}" in text and round(total, 2) == 2.48   # not normalised
    assert f"the square ({total ** 2:.1f} here)" in text
    assert abs(np.sqrt(2 * np.pi) - 2.5) < 0.01   # "σ√(2π) ≈ 2.5 σ"
    assert main(["list", "basic.clusters"]) == 0
    assert "size: default 8" in capsys.readouterr().out and "`size: default 8`" in text


@pytest.mark.parametrize("name", ["wrong_role.yaml", "wrong_size.yaml", "wrong_until.yaml"])
def test_the_refused_files_are_shown_with_their_error(name):
    text = TUTORIAL.read_text()
    assert f"# file: {name}" in text and f"$ neurosim check {name}\nneurosim: error: {name}:" in text
