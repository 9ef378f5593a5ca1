"""Text and pictures of a network and of the registered types: ``neurosim list``,
``neurosim plan``, ``neurosim graph``."""
from __future__ import annotations

import inspect
import re
from pathlib import Path

from .errors import SpecError
from .loop import RunLoop
from .plan import ScaleTask
from .params import REQUIRED
from .registry import GROUPS, RULES, TOPOLOGIES

_PLACEHOLDER = re.compile(r"\{\w+\}")

FAMILY_COLOURS = {
    "io": "#8dd3c7", "vision": "#ffffb3", "place": "#bebada", "ratslam": "#fb8072",
    "neocortex": "#80b1d3", "entorhinal": "#fdb462", "motor": "#b3de69", "basic": "#d9d9d9",
}


def _first_line(obj) -> str:
    doc = inspect.getdoc(obj) or ""
    return doc.strip().split("\n\n")[0].replace("\n", " ")


def _param_lines(decls) -> list[str]:
    lines = []
    for k, d in decls.items():
        default = "required" if d.default is REQUIRED else f"default {d.default!r}"
        unit = f" [{d.unit}]" if d.unit else ""
        rt = ", runtime" if d.runtime else ""
        lines.append(f"    {k}: {d.expectation()}, {default}{unit}{rt}" + (f" — {d.doc}" if d.doc else ""))
    return lines


def list_text(name: str | None = None) -> str:
    if name is not None:
        for reg in (GROUPS, TOPOLOGIES, RULES):
            if name in reg:
                return _describe(reg, reg.get(name), full=True)
        GROUPS.get(name)  # raises SpecError with a suggestion
    out = []
    for title, reg in (("Group types", GROUPS), ("Link types", TOPOLOGIES), ("Learning rules", RULES)):
        out.append(f"{title}:")
        for _n, cls in reg.items():
            out.append(_describe(reg, cls, full=False))
        out.append("")
    out.append("`neurosim list TYPE` shows the whole documentation of one type.")
    return "\n".join(out)


def _describe(reg, cls, full: bool) -> str:
    aliases = reg.aliases_of(cls.type_name)
    head = f"  {cls.type_name}" + (f" (alias: {', '.join(aliases)})" if aliases else "")
    lines = [head, f"    {_first_line(cls)}"]
    if full:
        doc = inspect.getdoc(cls) or ""
        lines = [head, "", *("    " + l for l in doc.splitlines()), ""]
    if cls.params:
        lines.append("   params:")
        lines += _param_lines(cls.params)
    rules = getattr(cls, "constraints", ())
    if rules:
        lines.append("   rules (checked when the file is read):")
        lines += ["    " + _PLACEHOLDER.sub("…", r.message) for r in rules]
    if reg is GROUPS:
        if cls.roles:
            lines.append("   inputs:")
            for r, d in cls.roles.items():
                flags = ", ".join(f for f in ("required" if d.required else "optional",
                                              "several links" if d.multiple else "") if f)
                topo = f", link types {', '.join(d.topologies)}" if d.topologies else ""
                lines.append(f"    {r} ({flags}{topo})" + (f" — {d.doc}" if d.doc else ""))
        lines += _memory_lines(cls)
        outs = cls.output_docs()
        ports = _example_ports(cls) if full else {}
        names = list(dict.fromkeys([*ports, *outs]))
        if names:
            lines.append("   outputs" + (" (shapes for the example inputs):" if ports else ":"))
            for k in names:
                shape = f" {ports[k].dtype}{list(ports[k].shape)}" if k in ports else ""
                lines.append(f"    {k}{shape}" + (f" — {outs[k]}" if k in outs else ""))
    return "\n".join(lines)


def _memory_lines(cls) -> list[str]:
    """Where a group type's learning lives: on its incoming links' rules, in its
    own declared state, or nowhere."""
    learnable = [r for r, d in cls.roles.items()
                 if d.topologies is None or any(TOPOLOGIES.get(t).learnable for t in d.topologies)]
    lines = []
    if cls.memory:
        lines.append(f"    in its own state ({', '.join(cls.state)}): {cls.memory}")
    elif cls.recruits and learnable:
        lines.append(f"    on the weights of its incoming links ({', '.join(learnable)}), by their rule "
                     f"(one_shot, …); the group decides which neuron learns (recruit)")
    if cls.state and not cls.memory:
        grows = f"; growing: {', '.join(cls.growing)}" if cls.growing else ""
        lines.append(f"    state (checkpoints; record GROUP.state.NAME): {', '.join(cls.state)}{grows}")
    return ["   memory:", *lines] if lines else []


def _example_ports(cls) -> dict:
    """The output ports of a group built from its contract-test examples (for
    ``neurosim list TYPE``); empty when it cannot be built here (data, extras)."""
    import tempfile

    import numpy as np

    from .params import resolve_params
    from .testing import drive
    try:
        with tempfile.TemporaryDirectory() as tmp:
            given = cls.example_params(tmp)
            p = resolve_params(cls.params, given, lambda k: k)
            inputs = cls.example_inputs(p, np.random.default_rng(0))
            return drive(cls, given, inputs, links=cls.example_links(), size=cls.example_size()).ports
    except Exception:  # documentation only: never fail `neurosim list` on it
        return {}


def plan_text(network, plan=None) -> str:
    """The plan (default: the one the network's next step runs) as text: the
    passes that made it, the prefetched sources, each block's generations (which
    run on threads), inner scales, learning phase and delay buffers."""
    plan = plan or network.plan
    lines = [f"network {network.spec.name}: {len(network.groups)} groups, {len(network.links)} links, "
             f"{plan.threads} thread(s)" + (f", node {plan.node}" if plan.node else ""),
             "passes: " + " → ".join(plan.passes)]
    measured = any("(measured)" in p or "(forced)" in p for p in plan.passes)
    if plan.threads > 1 and not any(any(b.parallel) for b in plan.blocks):
        if measured:
            lines.append("threads: measured; no generation has two tasks heavy enough to pay for a "
                         "thread's hand-off, so every generation runs on the main thread")
        else:
            lines.append(f"threads: no generation in parallel yet; a run measures its steps "
                         f"{RunLoop.WARMUP}–{RunLoop.WARMUP + RunLoop.MEASURE - 1} (after warm-up) and then "
                         f"runs in parallel the generations with two heavy tasks (--measure shows that choice)")
    if plan.prefetch:
        pf = network.prefetcher
        staged = [t.name for t in pf.stage] if pf is not None and pf.stage else []
        lines.append("prefetch (one step ahead, before the step): " + ", ".join(t.name for t in plan.prefetch)
                     + (f"; on the worker thread: {', '.join(staged)}" if staged else
                        "; the worker's share is measured on the run's first steps"))

    def block_lines(block, indent):
        pad = " " * indent
        for gi, gen in enumerate(block.generations):
            par = " (parallel)" if block.is_parallel(gi) else ""
            names = [t.name + (f" every {t.every}" if t.every > 1 else "") for t in gen]
            lines.append(f"{pad}generation {gi}{par}: {', '.join(names)}")
            for t in gen:
                if isinstance(t, ScaleTask):
                    b = plan.block(t.block_name)
                    until = f" or until {'.'.join(b.until)}" if b.until else ""
                    lines.append(f"{pad}  scale {b.name}: repeat {b.repeat}{until}")
                    block_lines(b, indent + 4)
        if block.learning:
            lines.append(f"{pad}learning: " + "; ".join(f"{l.rule.type_name} on {l.label}" for l in block.learning))
        if block.delayed:
            lines.append(f"{pad}delay buffers: " + "; ".join(f"{l.label} (delay {l.delay})" for l in block.delayed))

    lines.append("step:")
    block_lines(plan.outer, 2)
    lines.append("  then the observers (recording, progress, control), then the next step")
    return "\n".join(lines)


def graph_dot(spec) -> str:
    lines = [f'digraph "{spec.name}" {{', "  rankdir=LR; node [shape=box, style=filled];"]
    for name, g in spec.groups.items():
        fam = g.type.split(".")[0]
        colour = FAMILY_COLOURS.get(fam, "#ffffff")
        scale = f"\\n[{g.scale}]" if g.scale else ""
        lines.append(f'  "{name}" [label="{name}\\n{g.type}{scale}", fillcolor="{colour}"];')
    for l in spec.links:
        style = ", style=dashed" if l.delay else ""
        out = f"{l.output} → " if l.output else ""
        lines.append(f'  "{l.source}" -> "{l.target}" [label="{out}{l.role}\\n{l.type}"{style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def draw_graph(spec, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import networkx as nx
    from matplotlib.patches import Patch

    g = nx.MultiDiGraph()
    for name in spec.groups:
        g.add_node(name)
    for l in spec.links:
        g.add_edge(l.source, l.target, label=f"{l.role}/{l.type}" + (f" d{l.delay}" if l.delay else ""),
                   delay=l.delay)
    dag = spec.delay0_graph()
    for layer, gen in enumerate(nx.topological_generations(dag)):
        for n in gen:
            g.nodes[n]["layer"] = layer
    pos = nx.multipartite_layout(g, subset_key="layer")
    fams = [spec.groups[n].type.split(".")[0] for n in g.nodes]
    colours = [FAMILY_COLOURS.get(f, "#ffffff") for f in fams]
    width = max(6, 2.2 * (max(nx.get_node_attributes(g, "layer").values(), default=0) + 1))
    fig, ax = plt.subplots(figsize=(width, max(4, 0.9 * len(spec.groups))))
    nx.draw_networkx_nodes(g, pos, node_color=colours, node_size=2600, node_shape="s", edgecolors="k", ax=ax)
    nx.draw_networkx_labels(g, pos, labels={n: f"{n}\n{spec.groups[n].type}" for n in g.nodes},
                            font_size=7, ax=ax)
    solid = [(u, v) for u, v, d in g.edges(data=True) if not d["delay"]]
    dashed = [(u, v) for u, v, d in g.edges(data=True) if d["delay"]]
    nx.draw_networkx_edges(g, pos, edgelist=solid, arrows=True, node_size=2600, ax=ax)
    nx.draw_networkx_edges(g, pos, edgelist=dashed, style="dashed", arrows=True, node_size=2600,
                           connectionstyle="arc3,rad=0.3", ax=ax)
    labels = {(u, v): d["label"] for u, v, d in g.edges(data=True)}
    nx.draw_networkx_edge_labels(g, pos, edge_labels=labels, font_size=6, ax=ax)
    ax.legend(handles=[Patch(color=FAMILY_COLOURS.get(f, "#fff"), label=f) for f in sorted(set(fams))],
              loc="lower right", fontsize=7)
    ax.set_title(f"{spec.name} — solid: delay 0, dashed: delayed (feedback)")
    ax.axis("off")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def write_graph(spec, out: str) -> None:
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix == ".dot":
        path.write_text(graph_dot(spec))
    elif suffix in (".png", ".svg", ".pdf"):
        draw_graph(spec, path)
    else:
        raise SpecError(f"-o {out}: expected a .png, .svg, .pdf or .dot file name")
