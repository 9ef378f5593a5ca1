"""Text and pictures of a network and of the registered types: ``neurosim list``,
``neurosim plan``, ``neurosim graph``."""
from __future__ import annotations

import inspect
import re
import sys
from pathlib import Path

from .errors import BuildError, SpecError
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
        ds = cls.default_size
        lines.append("   size: " + (f"default {list(ds) if isinstance(ds, tuple) else ds} (`size:` changes it)"
                                     if ds is not None else
                                     "from its params or inputs (the build asks for `size:` when they do not fix it)"))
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


def _dot_str(text: str) -> str:
    """A DOT double-quoted string; ``\\n`` in ``text`` stays a line break."""
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'


def _group_label(spec, name: str, g, node_of: dict) -> str:
    lines = [name, g.type]
    extra = []
    if g.size is not None:
        extra.append("size " + "×".join(str(s) for s in g.size))
    if g.every > 1:
        extra.append(f"every {g.every}")
    if name in node_of:
        extra.append(f"@{node_of[name]}")
    if extra:
        lines.append(", ".join(extra))
    return "\n".join(lines)


def link_label(l) -> str:
    """The label of a link in ``neurosim graph``: ``[output →] role``, then the
    type, the learning rule, the delay and the name — one line each, so that a
    label is never wider than its longest part."""
    lines = [(f"{l.output} → " if l.output else "") + l.role, l.type]
    if l.learning:
        gate = l.learning.get("gate")
        lines.append(f"learn {l.learning['rule']}" + (f" (gate {gate})" if gate else ""))
    if l.delay:
        lines.append(f"delay {l.delay}")
    if l.name:
        lines.append(f"name {l.name}")
    return "\n".join(lines)


def _legend(spec) -> str:
    """The line under the picture: what its line styles mean, for those it has."""
    parts = ["solid: delay 0"]
    if any(l.delay for l in spec.links):
        parts.append("dashed: delayed (feedback)")
    if any(l.learning for l in spec.links):
        parts.append("thick: learned weights")
    if any((l.learning or {}).get("gate") for l in spec.links):
        parts.append("dotted: learning gate")
    if spec.scales:
        parts.append("boxes: inner scales (double border: the group that ends the loop)")
    return f"{spec.name} — " + "; ".join(parts)


def graph_dot(spec, *, room: bool = False) -> str:
    """The network as Graphviz DOT: one node per group (coloured by family),
    one cluster per inner scale, one edge per link (``id="links[N]"``, labelled
    by :func:`link_label`) and one dotted edge per learning gate
    (``id="links[N].gate"``). ``room``: each group's box leaves room under its
    label for the live view's thumbnail of its activity."""
    node_of = {g: n for n, gs in (spec.placement or {}).items() for g in gs}
    lines = [f"digraph {_dot_str(spec.name)} {{",
             # LR: a network reads as a pipeline from its sources; the labels are
             # placed by dot itself (never over a node), and `newrank` lets the
             # scale clusters take part in the ranking of the groups around them.
             "  rankdir=LR; newrank=true; nodesep=0.25; ranksep=0.45; pad=0.2;",
             '  fontname="Helvetica"; fontsize=11; labelloc=b;',
             "  label=" + _dot_str(_legend(spec)) + ";",
             '  node [shape=box, style="rounded,filled", fontname="Helvetica", fontsize=10, margin="0.12,0.06"];',
             '  edge [fontname="Helvetica", fontsize=8, arrowsize=0.7];']

    enders = {sc.until[0] for sc in spec.scales.values() if sc.until}

    def node_line(name, g, pad):
        colour = FAMILY_COLOURS.get(g.type.split(".")[0], "#ffffff")
        ends = ", peripheries=2" if name in enders else ""   # the group whose output ends its scale's loop
        label = _group_label(spec, name, g, node_of) + ("\n" * THUMB_LINES if room else "")
        size = f", width={THUMB_WIDTH_IN}" if room else ""
        return (f'{pad}"{name}" [label={_dot_str(label)}, fillcolor="{colour}"{ends}{size}];')

    for name, g in spec.groups.items():
        if not g.scale:
            lines.append(node_line(name, g, "  "))
    for sname, sc in spec.scales.items():
        until = f" or until {'.'.join(x for x in sc.until if x)}" if sc.until else ""
        lines.append(f'  subgraph "cluster_{sname}" {{')
        lines.append("    label=" + _dot_str(f"scale {sname}: repeat {sc.repeat}{until}")
                     + '; labelloc=t; labeljust=l; style="rounded,dashed"; color="#555555"; fontsize=10;')
        for name, g in spec.groups.items():
            if g.scale == sname:
                lines.append(node_line(name, g, "    "))
        lines.append("  }")
    loops: dict[str, int] = {}
    for i, l in enumerate(spec.links):
        attrs = [f'id="links[{i}]"', f"label={_dot_str(link_label(l))}"]
        if l.source == l.target:
            # dot stacks a node's self-loops on one side with their labels over
            # each other: the first goes over the top, the second under the bottom.
            k = loops[l.source] = loops.get(l.source, -1) + 1
            if k < 2:
                side = "ns"[k]
                attrs += [f"tailport={side}", f"headport={side}"]
        if l.delay:
            # A delayed link reads an earlier step (feedback): dashed. It stays in
            # the ranking, where dot reverses it to break the cycle, so it runs back
            # along the picture; without the ranking it was routed through the boxes.
            attrs += ["style=dashed"]
        if l.learning:
            attrs.append("penwidth=1.8")
        lines.append(f'  "{l.source}" -> "{l.target}" [{", ".join(attrs)}];')
        gate = (l.learning or {}).get("gate")
        if gate:
            gsrc, _, gout = gate.partition(".")
            glabel = (f"{gout} → " if gout else "") + f"gate of links[{i}]\n{l.learning['rule']}"
            lines.append(f'  "{gsrc}" -> "{l.target}" [id="links[{i}].gate", label={_dot_str(glabel)}, '
                         'style=dotted, color="#b03060", fontcolor="#b03060", constraint=false];')
    lines.append("}")
    return "\n".join(lines) + "\n"


# the live view's thumbnail sits in blank label lines at the bottom of a group's box
THUMB_LINES = 5
THUMB_WIDTH_IN = 1.4


def graph_svg(spec) -> str:
    """The graph as SVG text, with room for the live view's thumbnails (its
    groups are ``<g class="node">`` elements titled by their names)."""
    import shutil
    import subprocess
    text = graph_dot(spec, room=True)
    try:
        import pygraphviz
    except ImportError:
        pygraphviz = None
    if pygraphviz is not None:
        with _quiet_fontconfig():
            return pygraphviz.AGraph(string=text).draw(format="svg", prog="dot").decode()
    dot = shutil.which("dot")
    if dot is None:
        raise BuildError("the view draws the network with Graphviz: pip install 'neurosim[plot]' "
                         "(pygraphviz) or install the graphviz package")
    res = subprocess.run([dot, "-Tsvg"], input=text, text=True, capture_output=True)
    if res.returncode != 0:
        raise BuildError(f"dot failed: {res.stderr.strip()}")
    return res.stdout


def render_dot(text: str, path: Path) -> None:
    """Lay out and draw DOT text with Graphviz ``dot``: through pygraphviz (the
    ``plot`` extra, whose wheel ships Graphviz) or else a ``dot`` on PATH."""
    import shutil
    import subprocess
    fmt = path.suffix.lower().lstrip(".")
    try:
        import pygraphviz
    except ImportError:
        pygraphviz = None
    if pygraphviz is not None:
        graph = pygraphviz.AGraph(string=text)
        with _quiet_fontconfig():
            graph.draw(str(path), format=fmt, prog="dot")
        return
    dot = shutil.which("dot")
    if dot is None:
        raise BuildError(f"-o {path}: drawing needs Graphviz: pip install 'neurosim[plot]' (pygraphviz) "
                         f"or install the graphviz package; -o {path.with_suffix('.dot')} writes the DOT text")
    res = subprocess.run([dot, f"-T{fmt}", "-o", str(path)], input=text, text=True, capture_output=True)
    if res.returncode != 0:
        raise BuildError(f"-o {path}: dot failed: {res.stderr.strip()}")


class _quiet_fontconfig:
    """Hide the bundled fontconfig's complaint about the system's newer font
    configuration (``Fontconfig warning: ... unknown element "reset-dirs"``),
    which says nothing about the picture, and keep Graphviz's own messages: the
    C libraries write to file descriptor 2, so it is redirected around the call."""

    def __enter__(self):
        import os
        import tempfile
        sys.stderr.flush()
        self._tmp = tempfile.TemporaryFile(mode="w+b")
        self._saved = os.dup(2)
        os.dup2(self._tmp.fileno(), 2)
        return self

    def __exit__(self, *exc):
        import os
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._tmp.seek(0)
        text = self._tmp.read().decode(errors="replace")
        self._tmp.close()
        for line in text.splitlines():
            if line.strip() and not line.startswith("Fontconfig warning"):
                print(line, file=sys.stderr)
        return False


def write_graph(spec, out: str) -> None:
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix in (".dot", ".png", ".svg", ".pdf") and not path.parent.is_dir():
        raise SpecError(f"-o {out}: folder {path.parent} does not exist")
    if suffix == ".dot":
        path.write_text(graph_dot(spec))
    elif suffix in (".png", ".svg", ".pdf"):
        render_dot(graph_dot(spec), path)
    else:
        raise SpecError(f"-o {out}: expected a .png, .svg, .pdf or .dot file name")
