"""Reading the text logs of the datasets: one place for line endings, field counts,
truncation and the error text.

Every loader parses its files once, at build time, into numpy arrays. A user's
mistake (missing path, truncated file, malformed row) becomes ONE
:class:`~neurosim.BuildError` whose message names the file, the line where it
applies, what was expected and what was found — never a traceback from deep in
numpy, never a silently empty run.

A file is taken as *truncated* when its last line has no line terminator and does
not parse (a copy cut mid-row); a file cut exactly at a line boundary cannot be
told from a shorter log here, so each loader adds its own consistency check
(coverage of the ground truth, counts that must agree, an odometry chain that must
be complete).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from neurosim import BuildError


def require_file(path: str | Path, what: str) -> Path:
    """``path`` as a Path; a BuildError naming it and ``what`` it should be if it
    is not an existing regular file."""
    p = Path(path).expanduser()
    if not p.exists():
        raise BuildError(f"{p}: not found (expected {what})")
    if not p.is_file():
        raise BuildError(f"{p}: is not a file (expected {what})")
    return p


def require_dir(path: str | Path, what: str) -> Path:
    p = Path(path).expanduser()
    if not p.exists():
        raise BuildError(f"{p}: not found (expected {what})")
    if not p.is_dir():
        raise BuildError(f"{p}: is not a folder (expected {what})")
    return p


@dataclass(frozen=True)
class TextLines:
    """The non-blank lines of a text file with their 1-based line numbers."""

    path: Path
    lines: list[str]
    linenos: np.ndarray          # int64, 1-based line number of each entry of ``lines``
    last_terminated: bool        # whether the file ends with a line terminator

    def where(self, k: int) -> str:
        """``"path:line"`` of the k-th non-blank line."""
        return f"{self.path}:{int(self.linenos[k])}"


def read_lines(path: str | Path, what: str) -> TextLines:
    """Read a text file whatever its line endings (``\\n``, ``\\r\\n`` or the old-Mac
    ``\\r`` of the Nordland GPS logs) and keep its non-blank lines with their
    numbers. A missing, empty or non-text file is a BuildError naming it."""
    p = require_file(path, what)
    raw = p.read_bytes()
    if not raw.strip():
        raise BuildError(f"{p}: the file is empty (expected {what})")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        line = raw[: e.start].count(b"\n") + raw[: e.start].count(b"\r") - raw[: e.start].count(b"\r\n") + 1
        raise BuildError(f"{p}:{line}: not a text file (byte {e.start} is not UTF-8; expected {what})") from None
    last_terminated = text.endswith(("\n", "\r"))
    # splitlines() treats \r, \n and \r\n alike, so line numbers are what an editor shows
    all_lines = text.splitlines()
    keep = [i for i, s in enumerate(all_lines) if s.strip()]
    lines = [all_lines[i] for i in keep]
    # a blank tail after the last terminator does not make the last data line "unterminated"
    if keep and keep[-1] != len(all_lines) - 1:
        last_terminated = True
    return TextLines(p, lines, np.asarray(keep, np.int64) + 1, last_terminated)


def _field_counts(lines: list[str], sep: str | None) -> np.ndarray:
    if sep is None:
        return np.fromiter((len(s.split()) for s in lines), np.int64, len(lines))
    return np.fromiter((s.count(sep) + 1 for s in lines), np.int64, len(lines))


def parse_numeric(text: TextLines, rows: np.ndarray | slice, ncols: int, what: str, *,
                  sep: str | None = None, first_field: int = 0) -> np.ndarray:
    """Parse the selected lines of ``text``, ``ncols`` fields each, as a float64
    table of the fields from ``first_field`` on (e.g. 1 to skip a record tag).

    The first line with a wrong field count or a non-numeric field raises a
    BuildError naming ``file:line``, the expectation and the line itself; when
    that line is the file's unterminated last line, the message says the file is
    truncated."""
    idx = np.arange(len(text.lines))[rows] if isinstance(rows, slice) else np.asarray(rows, np.int64)
    sel = [text.lines[i] for i in idx]
    if not sel:
        return np.zeros((0, ncols - first_field), np.float64)
    counts = _field_counts(sel, sep)
    bad = np.flatnonzero(counts != ncols)
    if bad.size:
        k = int(bad[0])
        _raise_row(text, int(idx[k]), f"expected {ncols} fields ({what}), found {int(counts[k])}")
    try:
        # one join and one split for the whole block: no per-line Python work
        tokens = " ".join(sel).split() if sep is None else sep.join(sel).split(sep)
        arr = np.array(tokens).reshape(len(sel), ncols)[:, first_field:].astype(np.float64)
    except ValueError:
        # find the first culprit line (error path only)
        for k, s in enumerate(sel):
            for f in s.split(sep)[first_field:]:
                try:
                    float(f)
                except ValueError:
                    _raise_row(text, int(idx[k]), f"expected numbers ({what}), found {f.strip()!r}")
        raise BuildError(f"{text.path}: could not parse the numeric fields ({what})") from None
    if not np.isfinite(arr).all():
        k = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        _raise_row(text, int(idx[k]), f"expected finite numbers ({what})")
    return arr


def _raise_row(text: TextLines, k: int, message: str):
    line = text.lines[k]
    shown = line if len(line) <= 80 else line[:77] + "..."
    if k == len(text.lines) - 1 and not text.last_terminated:
        raise BuildError(f"{text.where(k)}: the file is truncated: its last line is incomplete "
                         f"({message}: {shown.strip()!r})")
    raise BuildError(f"{text.where(k)}: malformed line: {message}: {shown.strip()!r}")


def tags(text: TextLines) -> np.ndarray:
    """The first whitespace-separated token of every line, as a numpy string array
    (for logs whose lines start with a record type: ``odom2``, ``EDGE_SE2``…)."""
    return np.array([s.split(None, 1)[0] for s in text.lines])


def check_unknown_tags(text: TextLines, tag: np.ndarray, known: tuple[str, ...], what: str) -> None:
    bad = np.flatnonzero(~np.isin(tag, known))
    if bad.size:
        k = int(bad[0])
        _raise_row(text, k, f"unknown record type {str(tag[k])!r} (expected one of {', '.join(known)}; {what})")


def parse_csv_columns(text: TextLines, rows: np.ndarray | slice, ncols: int, columns: list[int],
                      what: str) -> np.ndarray:
    """Parse the chosen numeric ``columns`` of comma-separated lines that have
    ``ncols`` fields each (other columns may hold text); errors as
    :func:`parse_numeric`."""
    idx = np.arange(len(text.lines))[rows] if isinstance(rows, slice) else np.asarray(rows, np.int64)
    sel = [text.lines[i] for i in idx]
    if not sel:
        return np.zeros((0, len(columns)), np.float64)
    counts = _field_counts(sel, ",")
    bad = np.flatnonzero(counts != ncols)
    if bad.size:
        k = int(bad[0])
        _raise_row(text, int(idx[k]), f"expected {ncols} comma-separated fields ({what}), found {int(counts[k])}")
    fields = np.array(",".join(sel).split(",")).reshape(len(sel), ncols)[:, columns]
    try:
        return fields.astype(np.float64)
    except ValueError:
        for k in range(len(sel)):
            for f in fields[k]:
                try:
                    float(f)
                except ValueError:
                    _raise_row(text, int(idx[k]), f"expected a number ({what}), found {str(f).strip()!r}")
        raise BuildError(f"{text.path}: could not parse the numeric columns ({what})") from None
