import textwrap
from pathlib import Path

from neurosim.network import build
from neurosim.spec import load_spec

from . import fixtures  # noqa: F401  (registers the test.* types)


def write(tmp_path: Path, text: str, name: str = "net.yaml") -> Path:
    p = tmp_path / name
    p.write_text(textwrap.dedent(text).lstrip("\n"))
    return p


def net_from(tmp_path, text, seed=0, **kw):
    return build(load_spec(write(tmp_path, text)), seed=seed, **kw)
