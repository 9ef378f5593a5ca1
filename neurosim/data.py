"""Where the real recorded datasets are: ``$NEUROSIM_DATA``, else ``../shared/data``
beside the project checkout (or beside the current directory)."""
from __future__ import annotations

import os
from pathlib import Path

from .errors import BuildError

_PROJECT_ROOT = Path(__file__).resolve().parents[1]


def data_root(required: bool = True) -> Path | None:
    """The dataset root folder. With ``required``, a missing folder is a
    :class:`BuildError` naming the paths tried and how to set it."""
    env = os.environ.get("NEUROSIM_DATA")
    tried = []
    # an explicit NEUROSIM_DATA is the only place looked at: a typo must not fall back silently
    candidates = [Path(env)] if env else [_PROJECT_ROOT.parent / "shared" / "data",
                                          Path.cwd().parent / "shared" / "data"]
    for c in candidates:
        tried.append(str(c))
        if c.is_dir():
            return c
    if required:
        raise BuildError("dataset folder not found (tried " + ", ".join(tried) +
                         "); set NEUROSIM_DATA to the folder holding nordland/, tuc_corridor/, ...")
    return None


def data_path(*parts: str, required: bool = True) -> Path | None:
    """``data_root()/parts…``; with ``required``, a missing path is a BuildError."""
    root = data_root(required)
    if root is None:
        return None
    p = root.joinpath(*parts)
    if required and not p.exists():
        raise BuildError(f"{p}: not found (expected the dataset '{'/'.join(parts)}' "
                         f"under {root}; see {root / 'README.md'})")
    return p
