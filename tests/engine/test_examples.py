"""The files the README shows are real: they validate, build and run."""
from pathlib import Path

from neurosim.network import build
from neurosim.spec import load_spec

ROOT = Path(__file__).resolve().parents[2]


def test_tour_runs_with_its_inner_scale():
    spec = load_spec(ROOT / "examples" / "tour.yaml")
    assert spec.placement == {"robot": ("ticks", "points"), "brain": ("protos", "winner", "trace", "vig")}
    with build(spec, seed=0) as net:
        net.run(4)
        assert int(net.groups["ticks"].count) == 0  # wrapped after 5 ticks per step
        scale = next(t for t in net.plan.outer.tasks() if t.name == "[scale explore]")
        assert scale.iterations == 20  # 4 steps × 5 iterations (until ticks.done)
        assert net.groups["protos"].active in range(1, 7)
    text = (ROOT / "README.md").read_text()
    assert (ROOT / "examples" / "tour.yaml").read_text().split("schema_version", 1)[1] in text
