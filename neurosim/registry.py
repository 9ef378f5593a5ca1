"""Explicit, strict registries of group types, link topologies and learning rules.

A decorator registers a class under its YAML name; registering a different class
under a taken name is an error; a renamed type keeps its old name as an alias.
Other packages (a lab's own, and this project's ``groups``) add types through the
entry points ``neurosim.groups``, ``neurosim.topologies`` and ``neurosim.rules``:
the engine never scans folders and never imports ``groups`` itself.
"""
from __future__ import annotations

import logging
from importlib.metadata import entry_points

from .errors import NeurosimError, SpecError, did_you_mean

log = logging.getLogger(__name__)


class Registry:
    """Name → class, with aliases. One instance per kind of component."""

    def __init__(self, kind: str, entry_point_group: str):
        self.kind = kind
        self.entry_point_group = entry_point_group
        self._items: dict[str, type] = {}
        self._aliases: dict[str, str] = {}

    def register(self, name: str, *, aliases: tuple[str, ...] | list[str] = ()):
        """Class decorator: ``@GROUPS.register("vision.dog_focus_points")``."""

        def deco(cls):
            for key in (name, *aliases):
                existing = self._items.get(self._aliases.get(key, key))
                if existing is not None and _same_class(existing, cls):
                    continue  # the same module imported twice (e.g. reload): not a clash
                if key in self._items or key in self._aliases:
                    raise NeurosimError(
                        f"{self.kind} '{key}' is already registered by "
                        f"{_qualname(self._items[self._aliases.get(key, key)])}; "
                        f"cannot register {_qualname(cls)} under the same name")
            self._items[name] = cls
            for a in aliases:
                self._aliases[a] = name
            cls.type_name = name
            return cls

        return deco

    def get(self, name: str, where: str = "") -> type:
        load_plugins()
        key = self._aliases.get(name, name)
        try:
            return self._items[key]
        except KeyError:
            prefix = f"{where}: " if where else ""
            raise SpecError(f"{prefix}unknown {self.kind} '{name}'"
                            f"{did_you_mean(name, self.names(with_aliases=True))} "
                            f"(see `neurosim list`)") from None

    def names(self, with_aliases: bool = False) -> list[str]:
        load_plugins()
        names = list(self._items)
        if with_aliases:
            names += list(self._aliases)
        return sorted(names)

    def items(self):
        load_plugins()
        return sorted(self._items.items())

    def aliases_of(self, name: str) -> list[str]:
        return sorted(a for a, n in self._aliases.items() if n == name)

    def __contains__(self, name: str) -> bool:
        load_plugins()
        return name in self._items or name in self._aliases


def _qualname(cls) -> str:
    return f"{cls.__module__}.{cls.__qualname__}"


def _same_class(a, b) -> bool:
    return a is b or _qualname(a) == _qualname(b)


GROUPS = Registry("group type", "neurosim.groups")
TOPOLOGIES = Registry("link type", "neurosim.topologies")
RULES = Registry("learning rule", "neurosim.rules")

register_group = GROUPS.register
register_topology = TOPOLOGIES.register
register_rule = RULES.register

_plugins_loaded = False


def load_plugins() -> None:
    """Import every package declared under the ``neurosim.*`` entry points once.

    An entry point names a module (importing it registers its types through the
    decorators) or a callable (called with no argument)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    # (the engine's own topologies and rules are registered by neurosim/__init__.py)
    for group in ("neurosim.groups", "neurosim.topologies", "neurosim.rules"):
        for ep in entry_points(group=group):
            try:
                obj = ep.load()
            except Exception as e:  # a broken plugin must name itself
                raise NeurosimError(f"plugin '{ep.name}' ({ep.value}, entry point {group}) "
                                    f"failed to import: {type(e).__name__}: {e}") from e
            if callable(obj) and not isinstance(obj, type):
                obj()
            log.debug("loaded plugin %s from %s", ep.name, ep.value)
