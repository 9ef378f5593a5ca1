"""Checkpoints: all learned and dynamic state of a network in a directory.

Layout: ``manifest.json`` (format version, network name and hash, step, RNG
states, the groups and links it was taken from, the data file's name and
SHA-256) and ``state-<hash>.npz``. Writing is atomic: the data file is written
under a temporary name, fsynced and renamed, then the manifest is replaced in one
``os.replace``; a crash at any moment leaves either the old or the new
checkpoint, never a half. Loading verifies the hash and the shapes before
touching the network, and never unpickles.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import time
import zipfile
from pathlib import Path

import numpy as np

from .errors import BuildError

FORMAT = 1
#: The data file's name: always in the checkpoint's own folder (a manifest from
#: elsewhere never names a path to read or delete).
_DATA_NAME = re.compile(r"^state-[0-9a-f]{16}\.npz$")


def _fsync_dir(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def save(network, directory: str | Path, only: set[str] | None = None) -> Path:
    """Save the network's state (``only``: these groups and the links feeding them)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    arrays, meta = network.get_state(only)
    tmp = d / f".state-{os.getpid()}-{time.monotonic_ns()}.tmp"
    with open(tmp, "wb") as fh:
        np.savez(fh, **arrays)
        fh.flush()
        os.fsync(fh.fileno())
    digest = hashlib.sha256(tmp.read_bytes()).hexdigest()
    data_name = f"state-{digest[:16]}.npz"
    os.replace(tmp, d / data_name)
    manifest = {
        "format": FORMAT, "kind": "neurosim-checkpoint", "network": network.spec.name,
        "network_hash": network.spec.hash, "seed": network.seed, "data": data_name, "sha256": digest,
        "keys": sorted(arrays), **meta,
    }
    mtmp = d / f".manifest-{os.getpid()}.tmp"
    with open(mtmp, "w") as fh:
        json.dump(manifest, fh, indent=1)
        fh.flush()
        os.fsync(fh.fileno())
    old = _current_data(d)
    os.replace(mtmp, d / "manifest.json")
    _fsync_dir(d)
    if old and old != data_name and _DATA_NAME.match(old):   # only our own data file, in this folder
        (d / old).unlink(missing_ok=True)
    return d


def _current_data(d: Path) -> str | None:
    try:
        return json.loads((d / "manifest.json").read_text()).get("data")
    except (OSError, ValueError):
        return None


def read(directory: str | Path) -> tuple[dict[str, np.ndarray], dict]:
    d = Path(directory)
    mpath = d / "manifest.json"
    if d.is_file():
        hint = (f"give the folder {d.parent}" if d.name == "manifest.json"
                else "give the folder that --save-state wrote")
        raise BuildError(f"{d}: this is a file; a checkpoint is the folder that holds manifest.json "
                         f"and its state-….npz ({hint})")
    if not d.is_dir():
        raise BuildError(f"{d}: checkpoint directory not found")
    try:
        manifest = json.loads(mpath.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BuildError(f"{mpath}: not found ({d} is not a neurosim checkpoint; "
                         f"make one with --save-state)") from None
    except json.JSONDecodeError as e:
        # e.msg alone ends in "starting at": the position is in lineno/colno
        where = f"{e.msg} column {e.colno}" if e.msg.endswith(" at") else f"{e.msg} at column {e.colno}"
        raise BuildError(f"{mpath}:{e.lineno}: corrupted checkpoint manifest: not valid JSON ({where}); "
                         f"nothing was loaded (the file was cut or edited: save the state again)") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BuildError(f"{mpath}: cannot read the checkpoint manifest ({e})") from None
    if not isinstance(manifest, dict) or manifest.get("kind") != "neurosim-checkpoint":
        raise BuildError(f"{mpath}: not a neurosim checkpoint manifest")
    if manifest.get("format") != FORMAT:
        raise BuildError(f"{mpath}: checkpoint format {manifest.get('format')!r}, this neurosim reads {FORMAT}")
    data = str(manifest.get("data", ""))
    if not _DATA_NAME.match(data):
        raise BuildError(f"{mpath}: the data file {data!r} is not a checkpoint file of this folder "
                         f"(expected state-<hash>.npz beside the manifest); nothing was loaded")
    dpath = d / data
    try:
        blob = dpath.read_bytes()
    except OSError:
        raise BuildError(f"{dpath}: checkpoint data file missing") from None
    if hashlib.sha256(blob).hexdigest() != manifest.get("sha256"):
        raise BuildError(f"{dpath}: corrupted checkpoint (SHA-256 differs from the manifest's); "
                         f"nothing was loaded")
    try:
        with np.load(dpath, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except (ValueError, OSError, zipfile.BadZipFile) as e:
        raise BuildError(f"{dpath}: unreadable checkpoint data ({e})") from None
    if sorted(arrays) != manifest.get("keys"):
        raise BuildError(f"{dpath}: the data file does not hold the arrays the manifest lists")
    return arrays, manifest


def load(network, directory: str | Path, only: set[str] | None = None) -> dict:
    arrays, manifest = read(directory)
    network.set_state(arrays, manifest, where=str(Path(directory) / "manifest.json"), only=only)
    return manifest
