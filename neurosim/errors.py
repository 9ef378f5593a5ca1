"""The one exception hierarchy of neurosim.

Every error that a user's mistake can cause is a :class:`NeurosimError`; the CLI
prints its message (no traceback) and exits with :attr:`NeurosimError.exit_code`.
"""
from __future__ import annotations

import difflib
from collections.abc import Iterable


class NeurosimError(Exception):
    """Root of every error neurosim raises on purpose."""

    exit_code = 1


class SpecError(NeurosimError, ValueError):
    """The network file (or a command-line override) is not a valid network."""

    exit_code = 2


class BuildError(NeurosimError):
    """The spec is valid but cannot be turned into a runnable network
    (shape or dtype mismatch, missing data file, incompatible checkpoint)."""

    exit_code = 2


class SimulationError(NeurosimError):
    """A group failed while the network was running."""

    exit_code = 1


class TransportError(NeurosimError):
    """Distribution over Zenoh failed (peer gone, bad message, duplicate node)."""

    exit_code = 1


def did_you_mean(word: str, candidates: Iterable[str]) -> str:
    """Return ``"; did you mean 'x'?"`` for the closest candidate, or ``""``."""
    close = difflib.get_close_matches(str(word), [str(c) for c in candidates], n=1, cutoff=0.6)
    return f"; did you mean '{close[0]}'?" if close else ""
