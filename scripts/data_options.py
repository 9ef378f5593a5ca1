"""Options every experiment script on real data takes (issue 19), written once:
``--data-root DIR`` (else ``$NEUROSIM_DATA``, else ``../shared/data``),
``--range A:B`` (which frames or log rows; ``A:`` to the end, ``:B`` from the
start, negative values count from the end as in Python), ``--environment`` (TUC:
``Corridor`` or ``Lecture_Hall``), and the one-line error with exit status 2 for
a user's mistake — a bad option, a range outside the data, an environment
whose files are absent (named) — instead of a traceback. Not an experiment
itself."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from neurosim.errors import NeurosimError  # noqa: E402

#: the TUC environments io.tuc_log reads, and their files under <data root>/tuc_corridor
TUC_ENVIRONMENTS = ("Corridor", "Lecture_Hall")


class UsageError(Exception):
    """A mistake in what the user asked for: one line, exit status 2."""


class Parser(argparse.ArgumentParser):
    """argparse whose errors are one line (``prog: error: …``) and exit 2."""

    def error(self, message):
        raise UsageError(f"{self.prog}: error: {message}")


def add_data_root(ap):
    ap.add_argument("--data-root", default=None, metavar="DIR",
                    help="folder holding nordland/, tuc_corridor/, … (default: $NEUROSIM_DATA, else ../shared/data)")


def add_range(ap, what: str, default: str | None = None):
    ap.add_argument("--range", default=default, metavar="A:B",
                    help=f"{what}: indices A (included) to B (excluded); 'A:' to the end, negative values from "
                         f"the end, written --range=-300: (default: {default or 'all'})")


def add_environment(ap, default: str = "Corridor"):
    ap.add_argument("--environment", default=default, choices=TUC_ENVIRONMENTS,
                    help=f"TUC recording (files <data root>/tuc_corridor/<ENV>_Input.txt and <ENV>_GT.txt; "
                         f"default {default})")


def use_data_root(path: str | None) -> Path:
    """Point the loaders at ``path`` (through $NEUROSIM_DATA, which they read when
    their own path params are null) and return the data root in use."""
    from neurosim.data import data_root
    if path is not None:
        p = Path(path).expanduser()
        if not p.is_dir():
            raise UsageError(f"--data-root {path}: not a folder (expected the folder holding nordland/, "
                             f"tuc_corridor/, …)")
        os.environ["NEUROSIM_DATA"] = str(p.resolve())
    try:
        return data_root()
    except NeurosimError as e:
        raise UsageError(f"--data-root: {e}") from None


def parse_range(text: str | None, n: int, what: str = "frames", option: str = "--range") -> tuple[int, int]:
    """(A, B) of ``A:B`` over ``n`` items (Python slice rules for omitted and
    negative ends); an empty or malformed range is a UsageError naming it."""
    if text is None:
        return 0, n
    parts = str(text).split(":")
    try:
        if len(parts) != 2:
            raise ValueError
        a = int(parts[0]) if parts[0].strip() else None
        b = int(parts[1]) if parts[1].strip() else None
    except ValueError:
        raise UsageError(f"{option} {text}: expected A:B with integers A < B (e.g. 1488:1788, 1488:, -300:)") from None
    if (a is not None and not -n <= a <= n) or (b is not None and not -n <= b <= n):
        raise UsageError(f"{option} {text}: outside the {n} {what} of the data (0:{n})")
    lo, hi, _ = slice(a, b).indices(n)
    if hi <= lo:
        raise UsageError(f"{option} {text}: selects no {what} (A must be below B; the data has 0:{n})")
    return lo, hi


def first(rng: tuple[int, int], n: int | None) -> tuple[int, int]:
    """The first ``n`` items of a range (all of it when n is None or larger)."""
    a, b = rng
    return (a, b) if n is None else (a, min(b, a + int(n)))


def nordland_root() -> Path:
    from neurosim.data import data_path
    try:
        return data_path("nordland")
    except NeurosimError as e:
        raise UsageError(str(e)) from None


def nordland_count(season: str = "summer") -> int:
    """Frames of a Nordland season under the data root (1,788 in the staged half)."""
    from groups.io.datasets.nordland import list_frames
    try:
        return len(list_frames(nordland_root() / season)[0])
    except NeurosimError as e:
        raise UsageError(str(e)) from None


def nordland_images(season: str, rng: tuple[int, int]):
    """(frame numbers, grey [0, 1] images) of frames A:B of a season, as io.nordland gives them."""
    from groups.io.datasets.nordland import season_frames
    numbers, frames = season_frames(nordland_root(), season)
    return numbers[rng[0]:rng[1]], frames[rng[0]:rng[1]]


def tuc_files(environment: str) -> list[Path]:
    """The two files of a TUC environment; a UsageError naming those absent."""
    from neurosim.data import data_root
    try:
        base = data_root() / "tuc_corridor"
    except NeurosimError as e:
        raise UsageError(str(e)) from None
    files = [base / f"{environment}_Input.txt", base / f"{environment}_GT.txt"]
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise UsageError(f"--environment {environment}: not in this data root: {', '.join(missing)} "
                         f"{'is' if len(missing) == 1 else 'are'} absent")
    return files


def tuc_rows(environment: str) -> int:
    """odom2 rows of a TUC input log (the steps of io.tuc_log at every: 1)."""
    inp = tuc_files(environment)[0]
    with open(inp, "rb") as f:
        return sum(1 for line in f if line.startswith(b"odom2"))


def run_main(main, argv=None):
    """Run a script's main: a UsageError or a NeurosimError (a build error naming
    its file and line) is one line on stderr and exit status 2."""
    try:
        return main(argv)
    except UsageError as e:
        print(str(e), file=sys.stderr)
        raise SystemExit(2) from None
    except NeurosimError as e:
        print(f"{Path(sys.argv[0]).name}: error: {e}", file=sys.stderr)
        raise SystemExit(2) from None


def format_range(rng: tuple[int, int]) -> str:
    return f"{rng[0]}:{rng[1]}"
