"""The verdict of an experiment script (issue 17): each claim of the paper the
script reproduces — or a comparison with a baseline scored in the same run —
beside the value the run measured, the direction of the metric ("lower is
better"), and a status (held / not held) computed from a comparison stated
with the claim, never written by hand. A measured value the paper makes no
claim about is a ``Claim`` without a test (status "no claim").

``format_block`` is the compact text the script prints (a few aligned lines per
claim); ``write_results`` writes ``results.json`` into the script's output
folder: everything measured (at the top level, as the scripts wrote it before),
the claims with their status, the command-line options and the data range —
and, for a script on recorded data (issue 19), the ``calibration`` range its
tuned values were chosen on and the disjoint ``test`` range its figures are
reported on; ``report`` does both, prints the two ranges (when given) above the
block, and the path. Not an experiment itself.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from dataclasses import dataclass
from pathlib import Path

#: the papers under ../shared/papers/ (see its README), by the model each describes
PAPERS = {
    "lpmp": "000_561db3bc90fe481a.txt",       # visual place cells (LPMP), homing
    "bow": "001_396ed065013e9bba.txt",        # bag-of-words place cells, tests #1–#3
    "context": "002_6d8cf0c345f63bc2.txt",    # context-based place cells, experiments 1–2
    "mcn": "003_f315cfbc06222fac.txt",        # minicolumn network + grid cells
    "pcnn": "004_2e60a4223700f367.txt",       # PCNN–RatSLAM
}

HIGHER = "higher is better"
LOWER = "lower is better"
NEUTRAL = "no better direction"
DIRECTIONS = (HIGHER, LOWER, NEUTRAL)

HELD = "held"
NOT_HELD = "not held"
NO_CLAIM = "no claim"
NOT_MEASURED = "not measured"
STATUSES = (HELD, NOT_HELD, NOT_MEASURED, NO_CLAIM)

#: keys results.json reserves for the verdict; a script's measured dict may not use them
RESERVED = ("script", "verdict", "claims", "options", "data_range", "calibration", "test")

_OPS = (">", ">=", "<", "<=", "within")


def _scalar(x):
    """A numpy scalar as the Python number it holds (other values unchanged)."""
    return x.item() if hasattr(x, "item") and getattr(x, "shape", None) == () else x


def _finite(x) -> bool:
    return x is not None and not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)


@dataclass(frozen=True)
class Test:
    """A comparison of a measured value with a reference value: ``op`` is one
    of ``>``, ``>=``, ``<``, ``<=`` (measured op reference), or ``within``
    (|measured − reference| ≤ ``tolerance`` · |reference|, a relative
    tolerance). ``label`` says what the reference is: "paper", "SAD baseline",
    "the strict run"…"""
    op: str
    reference: float | None
    label: str = ""
    tolerance: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "reference", _scalar(self.reference))
        if self.op not in _OPS:
            raise ValueError(f"Test op {self.op!r}: expected one of {_OPS}")
        if self.op == "within" and not self.tolerance > 0:
            raise ValueError("Test 'within' needs a relative tolerance > 0")

    def holds(self, value) -> bool:
        """Whether ``value`` passes; both it and the reference must be finite numbers."""
        v, r = float(value), float(self.reference)
        if self.op == ">":
            return v > r
        if self.op == ">=":
            return v >= r
        if self.op == "<":
            return v < r
        if self.op == "<=":
            return v <= r
        return abs(v - r) <= self.tolerance * abs(r)

    def text(self, unit: str = "", measured=None) -> str:
        """The comparison in words: "> 0.26 (SAD baseline)", "within 20 % of 25 m (paper)"."""
        ref = format_value(self.reference, unit, other=measured)
        label = f" ({self.label})" if self.label else ""
        if self.op == "within":
            return f"within {self.tolerance * 100:g} % of {ref}{label}"
        return f"{self.op} {ref}{label}"


def above(reference, label: str = "") -> Test:
    """measured > reference."""
    return Test(">", reference, label)


def at_least(reference, label: str = "") -> Test:
    """measured ≥ reference."""
    return Test(">=", reference, label)


def below(reference, label: str = "") -> Test:
    """measured < reference."""
    return Test("<", reference, label)


def at_most(reference, label: str = "") -> Test:
    """measured ≤ reference."""
    return Test("<=", reference, label)


def within(reference, tolerance: float, label: str = "") -> Test:
    """|measured − reference| ≤ tolerance · |reference| (tolerance relative: 0.2 is 20 %)."""
    return Test("within", reference, label, tolerance)


def better_than(reference, direction: str, label: str = "") -> Test:
    """Strictly better than ``reference`` in the metric's ``direction``."""
    if direction == HIGHER:
        return above(reference, label)
    if direction == LOWER:
        return below(reference, label)
    raise ValueError(f"better_than: a metric with direction {direction!r} has no better side")


@dataclass(frozen=True)
class Claim:
    """One line of a verdict: a measured value (``measured``, in ``unit``) with the
    direction of its metric (``HIGHER``, ``LOWER`` or ``NEUTRAL``), and — when it
    is a claim — the ``test`` it must pass, what the paper says (``says``), the
    paper file (``paper``, a name of ``PAPERS``' values, or None for a baseline
    check the paper does not make) and where in it (``where``: figure, table,
    section). ``says`` is the paper's claim in its words (quoted, when the
    string holds the quotation marks) or a close paraphrase; for a check the
    paper does not make, the basis of the comparison. Without a test it is a
    measured value the paper makes no claim about (status "no claim")."""
    name: str
    measured: float | int | None
    unit: str = ""
    direction: str = HIGHER
    test: Test | None = None
    says: str = ""
    paper: str | None = None
    where: str = ""

    def __post_init__(self):
        object.__setattr__(self, "measured", _scalar(self.measured))
        if self.direction not in DIRECTIONS:
            raise ValueError(f"Claim {self.name!r}: direction {self.direction!r}, expected one of {DIRECTIONS}")
        if self.paper is not None and self.paper not in PAPERS.values():
            raise ValueError(f"Claim {self.name!r}: paper {self.paper!r} is not one of {sorted(PAPERS.values())}")
        if isinstance(self.measured, bool):
            raise ValueError(f"Claim {self.name!r}: measured is a bool; state the fact as a number and a test")

    @property
    def status(self) -> str:
        """held / not held from the test; "not measured" when the value or the
        reference is missing or not finite; "no claim" without a test."""
        if self.test is None:
            return NO_CLAIM
        if not _finite(self.measured) or not _finite(self.test.reference):
            return NOT_MEASURED
        return HELD if self.test.holds(self.measured) else NOT_HELD

    def to_dict(self) -> dict:
        t = self.test
        return {"name": self.name, "status": self.status, "measured": _jsonable(self.measured), "unit": self.unit,
                "direction": self.direction,
                "test": None if t is None else {"op": t.op, "reference": _jsonable(t.reference), "label": t.label,
                                                "tolerance": t.tolerance, "text": t.text(self.unit, self.measured)},
                "says": self.says, "paper": self.paper, "where": self.where}


#: a measured value without a claim reads as a Claim without a test
Metric = Claim


# ------------------------------------------------------------------ text
def format_value(v, unit: str = "", other=None) -> str:
    """A number for a person: 3 significant digits (more when ``other``, the value
    it is compared with, would print the same yet differ), integers as they are,
    "n/a" for a missing or non-finite value."""
    v, other = _scalar(v), _scalar(other)
    if v is None or isinstance(v, bool) or not isinstance(v, (int, float)):
        s = "n/a" if v is None else str(v)
    elif isinstance(v, int):
        s = str(v)
    elif not math.isfinite(v):
        s = "n/a"
    else:
        s = _num(v, 3)
        if _finite(other) and not isinstance(other, int) and other != v and _num(float(other), 3) == s:
            s = _num(v, 6)
    return f"{s} {unit}".rstrip() if unit and s != "n/a" else s


def _num(v: float, digits: int) -> str:
    if v != 0 and abs(v) >= 10 ** digits:
        return f"{v:.0f}"
    s = f"{v:.{digits}g}"
    return s if "e" not in s else f"{v:.{digits + 2}f}".rstrip("0").rstrip(".")


def counts(claims) -> dict:
    """How many claims have each status."""
    out = {s.replace(" ", "_"): 0 for s in STATUSES}
    for c in claims:
        out[c.status.replace(" ", "_")] += 1
    return out


def format_block(claims, title: str) -> str:
    """The verdict as text: a title line with the tally, then per claim its status,
    name, measured value and direction on one aligned line, the test on the next,
    and what the paper says (file, place, its claim) on a third — or, for a
    check the paper does not make, its basis (a baseline…)."""
    claims = list(claims)
    n = counts(claims)
    tested = len(claims) - n["no_claim"]
    tally = ", ".join(f"{n[k.replace(' ', '_')]} {k}" for k in (HELD, NOT_HELD, NOT_MEASURED)
                      if n[k.replace(" ", "_")])
    head = f"{title}: {tested} claim{'s' if tested != 1 else ''}" + (f" — {tally}" if tally else "")
    if n["no_claim"]:
        head += f" (+{n['no_claim']} measured without a claim)"
    lines = [head]
    if not claims:
        return head
    sw = max(len(s) for s in STATUSES)
    nw = max(len(c.name) for c in claims)
    vals = [format_value(c.measured, c.unit, c.test.reference if c.test else None) for c in claims]
    vw = max(len(v) for v in vals)
    pad = " " * (2 + sw + 2)
    for c, v in zip(claims, vals):
        lines.append(f"  {c.status:<{sw}}  {c.name:<{nw}}  {v:>{vw}}  {c.direction}")
        if c.test is not None:
            lines.append(f"{pad}test: {c.test.text(c.unit, c.measured)}")
        if c.says or c.paper:
            src = ", ".join(x for x in (c.paper, c.where) if x)
            lines.append(f"{pad}{'paper' if c.paper else 'basis'}: " + " — ".join(x for x in (src, c.says) if x))
    return "\n".join(lines)


# ------------------------------------------------------------------ JSON
def _jsonable(o):
    """``o`` with numpy arrays and scalars, paths, tuples and sets made JSON types,
    and non-finite floats as null (strict JSON has no NaN)."""
    import numpy as np
    if isinstance(o, dict):
        return {str(k): _jsonable(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_jsonable(v) for v in o]
    if isinstance(o, (set, frozenset)):
        return sorted(_jsonable(v) for v in o)
    if isinstance(o, np.ndarray):
        return _jsonable(o.tolist())
    if isinstance(o, np.bool_):
        return bool(o)
    if isinstance(o, np.integer):
        return int(o)
    if isinstance(o, (np.floating, float)):
        f = float(o)
        return f if math.isfinite(f) else None
    if isinstance(o, Path):
        return str(o)
    if isinstance(o, Claim):
        return o.to_dict()
    return o


def options_of(args) -> dict:
    """The command-line options of a run (an argparse Namespace or a dict) as JSON types."""
    d = vars(args) if isinstance(args, argparse.Namespace) else dict(args or {})
    return _jsonable(d)


def results(script: str, claims, measured: dict, options, data_range, calibration=None, test=None) -> dict:
    """The content of results.json: the script, the tally and the claims, the
    options, the data range, the calibration and test ranges (None for a script
    on synthetic data alone), then every measured key as the script made it."""
    clash = sorted(set(measured) & set(RESERVED))
    if clash:
        raise ValueError(f"measured results use the reserved key(s) {clash} of results.json")
    claims = list(claims)
    return {"script": script, "verdict": counts(claims), "claims": [c.to_dict() for c in claims],
            "options": options_of(options), "data_range": _jsonable(data_range),
            "calibration": _jsonable(calibration), "test": _jsonable(test), **_jsonable(measured)}


def write_results(folder, script: str, claims, measured: dict, options, data_range, calibration=None,
                  test=None) -> Path:
    """Write :func:`results` to ``folder/results.json`` and return its path."""
    path = Path(folder) / "results.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(results(script, claims, measured, options, data_range, calibration, test), indent=1,
                               ensure_ascii=False, allow_nan=False))
    return path


def format_ranges(calibration: dict, test: dict) -> str:
    """Two lines naming the calibration and the test range (``data``, ``range``,
    and what was chosen or tuned before on the calibration side)."""
    def rng(d):
        r = d.get("range")
        return f"{d.get('data', '')} {r[0]}:{r[1]}".strip() if r else str(d.get("data", "n/a"))
    chosen = ", ".join(f"{k} = {format_value(v)}" for k, v in (calibration.get("chosen") or {}).items())
    before = "; ".join(f"{t['what']} tuned before on {t['data']} {t['range'][0]}:{t['range'][1]}"
                       for t in calibration.get("tuned_before") or ())
    what = "; ".join(x for x in (f"chosen here: {chosen}" if chosen else "nothing chosen in this run", before,
                                 calibration.get("note", "")) if x)
    return (f"calibration: {rng(calibration)} ({what})\n"
            f"test:        {rng(test)} (every figure below; disjoint from the calibration range)")


def report(folder, script: str, claims, measured: dict, options, data_range, title: str | None = None,
           stream=None, calibration: dict | None = None, test: dict | None = None) -> Path:
    """Write results.json into ``folder``, then print the calibration and test
    ranges (when given: :func:`format_ranges`), the verdict block and the path
    of results.json (on stdout unless ``stream``)."""
    claims = list(claims)
    script = Path(script).name
    path = write_results(folder, script, claims, measured, options, data_range, calibration, test)
    out = sys.stdout if stream is None else stream
    if calibration is not None and test is not None:
        print(format_ranges(calibration, test), file=out)
    print(format_block(claims, title or f"verdict of {script}"), file=out)
    print(f"results: {path}", file=out, flush=True)
    return path
