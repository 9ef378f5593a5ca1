"""Parameter declarations: each parameter is declared once, with its type, bounds,
default, unit and doc, and that one declaration gives validation, defaults, the
``neurosim list`` text, the JSON Schema and the error messages.

Values live on the group instance (``group.p``), never on the declaration.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .errors import SpecError, did_you_mean

REQUIRED = object()
_TYPE_NAMES = {float: "a float", int: "an integer", bool: "a boolean", str: "a string",
               list: "a list", dict: "a mapping"}


@dataclass(frozen=True)
class Param:
    """Declaration of one parameter of a group type, link topology or learning rule.

    ``type`` is one of ``float, int, bool, str, list, dict``. ``low``/``high`` are
    inclusive bounds unless ``open_low``/``open_high``; ``choices`` restricts a value
    to a set; ``item`` types the elements of a list and ``length`` fixes its length.
    ``runtime`` marks a parameter that may be changed while the network runs.
    """

    default: Any = REQUIRED
    type: type = float
    doc: str = ""
    unit: str = ""
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    choices: tuple | None = None
    item: type | None = None
    length: int | None = None
    nullable: bool = False
    runtime: bool = False

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def expectation(self) -> str:
        """Human text of what a valid value is, e.g. ``a float in (0, 1]``."""
        if self.choices is not None:
            text = "one of " + ", ".join(repr(c) for c in self.choices)
        else:
            text = _TYPE_NAMES.get(self.type, self.type.__name__)
            if self.type is list:
                if self.item is not None:
                    text = f"a list of {_TYPE_NAMES[self.item].split(' ', 1)[1]}s"
                if self.length is not None:
                    text += f" of length {self.length}"
            if self.low is not None or self.high is not None:
                lo = "-inf" if self.low is None else _fmt(self.low)
                hi = "inf" if self.high is None else _fmt(self.high)
                lb = "(" if (self.open_low or self.low is None) else "["
                rb = ")" if (self.open_high or self.high is None) else "]"
                text += f" in the range {lb}{lo}, {hi}{rb}"
        if self.nullable:
            text += " or null"
        return text

    def coerce(self, value: Any) -> Any:
        """Return ``value`` converted to this parameter's type, or raise ``ValueError``
        whose text is the expectation (the caller adds place and field)."""
        if value is None and self.nullable:
            return None
        v = _coerce_type(value, self.type, self)
        if self.type is list:
            if self.length is not None and len(v) != self.length:
                raise ValueError(self.expectation())
            if self.item is not None:
                v = [_coerce_type(x, self.item, self) for x in v]
                for x in v:
                    self._check_range(x)
        else:
            self._check_range(v)
        if self.choices is not None and v not in self.choices:
            raise ValueError(self.expectation())
        return v

    def _check_range(self, v):
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            return
        if isinstance(v, float) and math.isnan(v):
            raise ValueError(self.expectation())
        if self.low is not None and (v < self.low or (self.open_low and v == self.low)):
            raise ValueError(self.expectation())
        if self.high is not None and (v > self.high or (self.open_high and v == self.high)):
            raise ValueError(self.expectation())

    def json_schema(self) -> dict:
        names = {float: "number", int: "integer", bool: "boolean", str: "string",
                 list: "array", dict: "object"}
        s: dict[str, Any] = {"type": names[self.type]}
        if self.nullable:
            s["type"] = [s["type"], "null"]
        if self.doc or self.unit:
            s["description"] = self.doc + (f" [{self.unit}]" if self.unit else "")
        if not self.required:
            s["default"] = self.default
        if self.choices is not None:
            s["enum"] = list(self.choices)
        if self.low is not None:
            s["exclusiveMinimum" if self.open_low else "minimum"] = self.low
        if self.high is not None:
            s["exclusiveMaximum" if self.open_high else "maximum"] = self.high
        if self.type is list and self.item is not None:
            s["items"] = {"type": names[self.item]}
        if self.type is list and self.length is not None:
            s["minItems"] = s["maxItems"] = self.length
        return s

    def invalid_examples(self) -> list[Any]:
        """Values this declaration must reject (used by the shared contract tests)."""
        bad: list[Any] = [] if self.type is str else [object.__name__ + "-not-valid"]
        if self.type in (float, int):
            if self.low is not None:
                bad.append(self.low - 1 if self.type is int else self.low - 1.0)
            if self.high is not None:
                bad.append(self.high + 1 if self.type is int else self.high + 1.0)
            if self.type is int:
                bad.append(0.5)
        if self.type is bool:
            bad = ["maybe", 3]
        if self.type is str and self.choices is not None:
            bad.append("not-a-choice")
        if self.type is list:
            bad = ["not-a-list"]
            if self.length is not None:
                bad.append([0] * (self.length + 1))
        if not self.nullable and not (self.type is str and self.choices is None):
            bad.append(None)
        return bad


def _fmt(x: float) -> str:
    return str(int(x)) if float(x).is_integer() else repr(x)


def _coerce_type(value: Any, typ: type, decl: Param) -> Any:
    if typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(decl.expectation())
        return float(value)
    if typ is int:
        if isinstance(value, bool):
            raise ValueError(decl.expectation())
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if not isinstance(value, int):
            raise ValueError(decl.expectation())
        return value
    if typ is bool:
        if not isinstance(value, bool):
            raise ValueError(decl.expectation())
        return value
    if typ is str:
        if not isinstance(value, str):
            raise ValueError(decl.expectation())
        return value
    if typ is list:
        if not isinstance(value, (list, tuple)):
            raise ValueError(decl.expectation())
        return list(value)
    if typ is dict:
        if not isinstance(value, dict):
            raise ValueError(decl.expectation())
        return dict(value)
    raise TypeError(f"unsupported parameter type {typ!r}")


@dataclass(frozen=True)
class Constraint:
    """A rule between a type's parameters, declared with them and checked when the
    network file is read (the error names the first parameter's file:line):
    ``test(p)`` on the resolved values (``p.k_min``…), ``message`` formatted with
    them, e.g. ``Constraint(("k_min", "k_max"), lambda p: p.k_min <= p.k_max,
    "k_min ({k_min}) must not exceed k_max ({k_max})")``."""

    names: tuple[str, ...]
    test: Any
    message: str

    def violated(self, p: "ParamValues") -> str | None:
        """The message if ``p`` breaks the rule, else None."""
        return None if self.test(p) else self.message.format(**p.as_dict())


class ParamValues:
    """Resolved, read-only parameter values of one component (``group.p.alpha``).

    Parameters declared ``runtime=True`` may be changed with :meth:`set` while the
    network runs (control over Zenoh, ``neurosim`` API)."""

    __slots__ = ("_values", "_decls")

    def __init__(self, values: dict[str, Any], decls: dict[str, Param]):
        object.__setattr__(self, "_values", dict(values))
        object.__setattr__(self, "_decls", decls)

    def __getattr__(self, name: str) -> Any:
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"no parameter {name!r}{did_you_mean(name, self._values)}") from None

    def __setattr__(self, name, value):
        raise AttributeError("parameters are read-only; use .set() for runtime parameters")

    def __getitem__(self, name: str) -> Any:
        return self._values[name]

    def __contains__(self, name: str) -> bool:
        return name in self._values

    def as_dict(self) -> dict[str, Any]:
        return dict(self._values)

    def set(self, name: str, value: Any) -> None:
        decl = self._decls.get(name)
        if decl is None:
            raise SpecError(f"unknown parameter {name!r}{did_you_mean(name, self._decls)}")
        if not decl.runtime:
            raise SpecError(f"parameter {name!r} cannot be changed while the network runs")
        try:
            self._values[name] = decl.coerce(value)
        except ValueError as e:
            raise SpecError(f"parameter {name!r}: expected {e}, got {value!r}") from None

    def __repr__(self):
        return f"ParamValues({self._values!r})"


def resolve_params(decls: dict[str, Param], given: dict[str, Any], where) -> ParamValues:
    """Validate ``given`` against ``decls`` and fill defaults.

    ``where(key)`` returns the ``"file:line path"`` prefix of the error for the
    parameter ``key`` (or of the whole mapping when ``key`` is ``None``)."""
    values: dict[str, Any] = {}
    for key, value in given.items():
        decl = decls.get(key)
        if decl is None:
            known = ", ".join(sorted(decls)) or "none"
            raise SpecError(f"{where(key)}: unknown parameter{did_you_mean(key, decls)} "
                            f"(known parameters: {known})")
        try:
            values[key] = decl.coerce(value)
        except ValueError as e:
            raise SpecError(f"{where(key)}: expected {e}, got {value!r}") from None
    for key, decl in decls.items():
        if key not in values:
            if decl.required:
                raise SpecError(f"{where(None)}: missing required parameter '{key}' "
                                f"({decl.expectation()})")
            values[key] = decl.default
    return ParamValues(values, decls)


__all__ = ["Param", "ParamValues", "REQUIRED", "resolve_params"]


def declarations(decls: dict[str, Param], values) -> list[dict]:
    """Plain data of a component's parameter declarations and current values (the
    live view's sliders and fields; ``neurosim list`` gives the same in text)."""
    out = []
    for name, d in decls.items():
        v = values[name] if name in values else None
        v = v.item() if isinstance(v, np.generic) else v
        if not isinstance(v, (int, float, str, bool, list, type(None))):
            v = str(v)
        out.append({"name": name, "value": v, "type": d.type.__name__, "low": d.low, "high": d.high,
                    "choices": list(d.choices) if d.choices else None, "runtime": d.runtime, "doc": d.doc,
                    "unit": d.unit, "expects": d.expectation()})
    return out
