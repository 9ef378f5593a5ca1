"""The engine never imports the group library: `groups` registers through the
project's own entry point, exactly like a lab's package."""
import ast
from importlib.metadata import entry_points
from pathlib import Path

ENGINE = Path(__file__).resolve().parents[2] / "neurosim"


def test_engine_never_imports_groups():
    offenders = []
    for path in ENGINE.rglob("*.py"):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                mods = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                mods = [node.module or ""] if node.level == 0 else []
            else:
                continue
            offenders += [f"{path.name}:{node.lineno} {m}" for m in mods if m == "groups" or m.startswith("groups.")]
    assert not offenders, offenders


def test_groups_come_through_the_entry_point():
    eps = {ep.name: ep.value for ep in entry_points(group="neurosim.groups")}
    assert eps.get("standard") == "groups"
    from neurosim import GROUPS
    assert "basic.prototypes" in GROUPS.names()


def test_no_import_circle_in_the_engine():
    """Every import between engine modules, lazy ones inside functions included,
    goes one way: the module graph has no cycle (built-ins register from
    neurosim/__init__.py; the registry imports no component module)."""
    import networkx as nx
    graph = nx.DiGraph()
    for path in ENGINE.glob("*.py"):
        if path.stem == "__init__":
            continue
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                targets = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
                for t in targets:
                    if (ENGINE / f"{t}.py").exists():
                        graph.add_edge(path.stem, t)
    cycles = list(nx.simple_cycles(graph))
    assert not cycles, cycles
