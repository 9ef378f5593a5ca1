"""Options every experiment script on real data takes (issue 19), written once:
``--data-root DIR`` (else ``$NEUROSIM_DATA``, else ``../shared/data``),
``--range A:B`` (which frames or log rows; ``A:`` to the end, ``:B`` from the
start, negative values count from the end as in Python), ``--calibrate A:B`` and
``--test C:D`` (issue 19, item 2: the frames or rows every tuned value is chosen
on, and the disjoint ones every figure is reported on; same syntax; in the
scripts that take them ``--range`` is an alias of ``--test``; :func:`add_split`,
:func:`split_ranges`, :func:`check_tuned`), ``--environment`` (TUC:
``Corridor`` or ``Lecture_Hall``), and the one-line error with exit status 2 for
a user's mistake — a bad option, a range outside the data, an environment
whose files are absent (named) — instead of a traceback. Not an experiment
itself."""
from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass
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


# ------------------------------------------------ calibration and test ranges
@dataclass(frozen=True)
class Split:
    """A script's default calibration and test ranges over the ``n`` items of its
    data (``A:B`` text, or a function of ``n`` giving it), and how many of each a
    quick run keeps (the first ``quick``). The defaults must not overlap: the
    tests parse every script's ``SPLIT`` without running a model."""
    calibrate: object
    test: object
    quick: int | None = None
    what: str = "frames"

    def texts(self, n: int) -> tuple[str, str]:
        return tuple(x(n) if callable(x) else x for x in (self.calibrate, self.test))

    def defaults(self, n: int, quick: bool = False) -> tuple[tuple[int, int], tuple[int, int]]:
        """(calibration, test) of the defaults over ``n`` items (the quick windows when ``quick``)."""
        c, t = self.texts(n)
        cal, test = parse_range(c, n, self.what, "--calibrate"), parse_range(t, n, self.what, "--test")
        q = self.quick if quick else None
        return first(cal, q), first(test, q)


@dataclass(frozen=True)
class Tuned:
    """A value tuned in the past on recorded data, outside this run: what it is,
    the range of ``data`` it was chosen on, and the script or file that says so.
    A test range overlapping it is refused (:func:`check_tuned`)."""
    what: str
    range: tuple[int, int]
    data: str = "Nordland frames"
    source: str = ""

    def to_dict(self) -> dict:
        return {"what": self.what, "range": list(self.range), "data": self.data, "source": self.source}


def add_split(ap, split: Split, what: str, chosen: str):
    """``--calibrate A:B``, ``--test C:D`` and ``--range`` (an alias of ``--test``,
    kept for the commands written before them). ``chosen``: what the script
    chooses on the calibration range, for the help."""
    c, t = (x if isinstance(x, str) else (x.__doc__ or "see the docstring") for x in (split.calibrate, split.test))
    q = f"; --quick: the first {split.quick} of each" if split.quick else ""
    ap.add_argument("--calibrate", default=None, metavar="A:B",
                    help=f"{what} the tuned values are chosen on ({chosen}); same syntax as --test, must not "
                         f"overlap it (default {c}{q})")
    ap.add_argument("--test", default=None, metavar="C:D",
                    help=f"{what} every figure is reported on: indices C (included) to D (excluded); 'C:' to the "
                         f"end, negative values from the end, written --test=-300: (default {t}{q})")
    ap.add_argument("--range", default=None, metavar="C:D", help="an alias of --test (the older name)")


def split_ranges(args, n: int, split: Split, quick: bool = False, test_first: int | None = None):
    """(calibration, test) index ranges of a run: ``--test`` (or its alias
    ``--range``) and ``--calibrate``, else the script's defaults, each checked
    to lie in the ``n`` items of the data; a quick run keeps the first
    ``split.quick`` of each, ``test_first`` (``--frames``) the first N of the
    test range. Overlapping ranges are a UsageError naming both."""
    what = split.what
    c_default, t_default = split.texts(n)
    if getattr(args, "test", None) is not None and getattr(args, "range", None) is not None:
        raise UsageError(f"--range {args.range} and --test {args.test}: --range is an alias of --test; give one")
    if getattr(args, "test", None) is not None:
        t_opt, t_text = "--test", args.test
    elif getattr(args, "range", None) is not None:
        t_opt, t_text = "--range", args.range
    else:
        t_opt, t_text = "--test", t_default
    test = parse_range(t_text, n, what, t_opt)
    c_text = args.calibrate if getattr(args, "calibrate", None) is not None else c_default
    cal = parse_range(c_text, n, what, "--calibrate")
    q = split.quick if quick else None
    cal, test = first(cal, q), first(test, test_first or q)
    check_disjoint(cal, test, what, t_opt)
    return cal, test


def check_disjoint(cal: tuple[int, int], test: tuple[int, int], what: str = "frames", test_option: str = "--test"):
    """A UsageError (one line, naming both ranges) when they share an item."""
    lo, hi = max(cal[0], test[0]), min(cal[1], test[1])
    if lo < hi:
        raise UsageError(f"--calibrate {format_range(cal)} and {test_option} {format_range(test)} overlap on {what} "
                         f"{lo}:{hi}: tuned values must be chosen on {what} the figures are not reported on; "
                         f"give disjoint ranges")


def check_tuned(test: tuple[int, int], tuned, data: str, test_option: str = "--test"):
    """Refuse (a UsageError naming both ranges) a test range overlapping the
    range a fixed value in use was tuned on (``tuned``: :class:`Tuned` items; only
    those of ``data``, e.g. "Nordland frames", are compared)."""
    for t in tuned:
        if t.data != data:
            continue
        lo, hi = max(t.range[0], test[0]), min(t.range[1], test[1])
        if lo < hi:
            raise UsageError(f"{test_option} {format_range(test)} overlaps {data} {format_range(t.range)}, where "
                             f"{t.what} was tuned ({t.source or 'see the docstring'}): a figure on them is not a "
                             f"test; give a test range outside {format_range(t.range)}")


def range_report(cal: tuple[int, int], test: tuple[int, int], data: str, chosen: dict, tuned=(),
                 note: str = "") -> tuple[dict, dict]:
    """The ``calibration`` and ``test`` entries of results.json: the ranges, the
    data they index, what was chosen on the calibration range (name → value) and
    the fixed values tuned before this run (:class:`Tuned`)."""
    c = {"data": data, "range": list(cal), "chosen": chosen, "tuned_before": [t.to_dict() for t in tuned]}
    if note:
        c["note"] = note
    return c, {"data": data, "range": list(test)}
