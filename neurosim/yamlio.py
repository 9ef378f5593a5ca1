"""Safe YAML loading that keeps each value's file:line.

The document is composed into PyYAML's node tree (no tag ever constructs a
Python object) and turned into :class:`YDict` / :class:`YList`, plain dicts and
lists that also remember where each of their entries was written, so that every
spec error can name ``file:line`` even after ``include`` merged several files.
"""
from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from .errors import SpecError


@dataclass(frozen=True)
class Mark:
    file: str
    line: int  # 1-based

    def __str__(self):
        return f"{self.file}:{self.line}"


class YDict(dict):
    """A mapping with the position of itself (``mark``) and of each key (``marks``)."""

    def __init__(self, *a, mark: Mark | None = None, **kw):
        super().__init__(*a, **kw)
        self.mark = mark
        self.marks: dict = {}

    def mark_of(self, key) -> Mark | None:
        return self.marks.get(key, self.mark)


class YList(list):
    def __init__(self, *a, mark: Mark | None = None):
        super().__init__(*a)
        self.mark = mark
        self.marks: list = []

    def mark_of(self, i) -> Mark | None:
        return self.marks[i] if 0 <= i < len(self.marks) else self.mark


class Loader(yaml.SafeLoader):
    """PyYAML's safe loader, with YAML 1.2's floats: YAML 1.1 wants a dot and a
    signed exponent, so ``1e3``, ``1.0e30`` and ``-2E+4`` would be strings, and a
    user who writes them means numbers. A subclass, so yaml.safe_load is unchanged."""


Loader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


class _Scalars(Loader):
    """Resolves plain scalars (int, float, bool, null) like the loader above."""


def _construct(node, file: str, scalars: _Scalars):
    mark = Mark(file, node.start_mark.line + 1)
    if node.tag not in _SAFE_TAGS:
        raise SpecError(f"{mark}: YAML tag {node.tag!r} is not allowed in a network file")
    if isinstance(node, yaml.MappingNode):
        out = YDict(mark=mark)
        for knode, vnode in node.value:
            if knode.tag == "tag:yaml.org,2002:merge":
                raise SpecError(f"{Mark(file, knode.start_mark.line + 1)}: YAML merge keys ('<<') "
                                f"are not supported; use `include:` to share a base")
            key = _construct(knode, file, scalars)
            if isinstance(key, (dict, list)):
                raise SpecError(f"{Mark(file, knode.start_mark.line + 1)}: a mapping key must be a scalar")
            if key in out:
                raise SpecError(f"{Mark(file, knode.start_mark.line + 1)}: duplicate key '{key}' "
                                f"(first defined at line {out.marks[key].line})")
            out[key] = _construct(vnode, file, scalars)
            out.marks[key] = Mark(file, knode.start_mark.line + 1)
        return out
    if isinstance(node, yaml.SequenceNode):
        out = YList(mark=mark)
        for item in node.value:
            out.append(_construct(item, file, scalars))
            out.marks.append(Mark(file, item.start_mark.line + 1))
        return out
    return scalars.construct_object(node, deep=True)


# Only the standard YAML core tags; anything else (!!python/...) is refused.
_SAFE_TAGS = {
    "tag:yaml.org,2002:map", "tag:yaml.org,2002:seq",
    "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null",
}


def load_yaml(path: str | Path, text: str | None = None, display: str | None = None):
    """Load one YAML document into YDict/YList; syntax errors become SpecError
    with ``file:line``."""
    path = Path(path)
    name = display or str(path)
    if text is None:
        try:
            text = path.read_text(encoding="utf-8")
        except FileNotFoundError:
            raise SpecError(f"{name}: file not found") from None
        except IsADirectoryError:
            found = sorted(p.name for p in path.iterdir() if p.suffix in (".yaml", ".yml"))
            raise SpecError(f"{name}: this is a folder; expected a network .yaml file"
                            + (f" (in it: {', '.join(found[:10])}{', …' if len(found) > 10 else ''})"
                               if found else " (it holds no .yaml file)")) from None
        except (OSError, UnicodeDecodeError) as e:
            raise SpecError(f"{name}: cannot read the file ({e})") from None
    try:
        node = yaml.compose(text, Loader=Loader)
    except yaml.MarkedYAMLError as e:
        m = e.problem_mark or e.context_mark
        line = m.line + 1 if m is not None else 1
        problem = e.problem or e.context or "invalid YAML"
        ref = _unquoted_ref(text, line)
        if ref is not None:   # the known pitfall: in {...} or [...], '{' opens a mapping
            raise SpecError(f"{name}:{line}: YAML syntax error: {ref} inside a flow mapping {{...}} or list "
                            f"[...] must be quoted: write \"{ref}\" (unquoted, YAML reads its '{{' as the "
                            f"start of a mapping)") from None
        raise SpecError(f"{name}:{line}: YAML syntax error: {problem}") from None
    except yaml.YAMLError as e:
        raise SpecError(f"{name}: YAML syntax error: {e}") from None
    if node is None:
        return YDict(mark=Mark(name, 1))
    return _construct(node, name, _Scalars(""))


_UNQUOTED_REF = re.compile(r"""(?<!["'])\$\{[^}]*\}""")


def _unquoted_ref(text: str, line: int) -> str | None:
    """The first unquoted ``${...}`` on ``line`` (1-based) of ``text``, if any."""
    lines = text.splitlines()
    if not 1 <= line <= len(lines):
        return None
    m = _UNQUOTED_REF.search(lines[line - 1].split(" #")[0])
    return m.group(0) if m else None


def parse_scalar(text: str):
    """A command-line value (``--set k=v``) read as a YAML scalar or flow list."""
    try:
        return yaml.load(text, Loader=Loader)
    except yaml.YAMLError:
        return text
