"""Draw a validated task tree: Graphviz SVG/PNG or a text outline, each node with its key parameters."""

from __future__ import annotations

from pathlib import Path

from fcbt.tree.loader import NodeSpec, TaskTree
from fcbt.tree.spec import COMPOSITES, DECORATORS

COMPOSITE_SYMBOLS = {"sequence": "→", "selector": "?", "parallel": "⇉"}
LEAF_COLOURS = {
    "servo": "#f4b183",
    "measure": "#f8cbad",
    "replay": "#c5e0b4",
    "move": "#c5e0b4",
    "gripper": "#9dc3e6",
    "wait_for_close": "#bdd7ee",
    "wait": "#dddddd",
    "focus": "#ffe699",
}


def node_label(spec: NodeSpec) -> str:
    """One line: the node's name and the parameters that say what it does."""
    params = spec.params
    if spec.kind in COMPOSITES:
        memory = getattr(params, "memory", None)
        extra = "" if memory is None else (" (memory)" if memory else " (reactive)")
        if spec.kind == "parallel":
            extra = f" ({params.policy})"
        return f"{COMPOSITE_SYMBOLS[spec.kind]} {spec.name}{extra}"
    if spec.kind == "servo":
        return f"{spec.name} | frame {params.frame}, < {params.threshold_mm:g} mm {params.threshold_deg:g}°"
    return spec.name


def ascii_tree(tree: TaskTree) -> str:
    """The tree as an indented outline."""
    lines = [f"{tree.name}  (demo {Path(tree.demo.path).name}, episode {tree.demo.episode}, {len(tree.demo)} frames)"]

    def walk(spec: NodeSpec, indent: str, last: bool) -> None:
        lines.append(f"{indent}{'└── ' if last else '├── '}{node_label(spec)}")
        for index, child in enumerate(spec.children):
            walk(child, indent + ("    " if last else "│   "), index == len(spec.children) - 1)

    walk(tree.root, "", True)
    return "\n".join(lines)


def dot_graph(tree: TaskTree):
    """The tree as a pydot graph (top to bottom)."""
    import pydot

    graph = pydot.Dot(tree.name, graph_type="digraph", rankdir="TB", ordering="out", fontname="Helvetica")
    graph.set_node_defaults(fontname="Helvetica", fontsize="11", style="filled")
    counter = iter(range(10**9))

    def add(spec: NodeSpec) -> str:
        node_id = f"n{next(counter)}"
        label = node_label(spec).replace('"', "'")
        if spec.kind in COMPOSITES:
            shape, colour = ("box" if spec.kind != "selector" else "octagon"), "#d9d9f3"
        elif spec.kind in DECORATORS:
            shape, colour = "ellipse", "#eeeeee"
        else:
            shape, colour = "box", LEAF_COLOURS.get(spec.kind, "#ffffff")
        graph.add_node(pydot.Node(node_id, label=f'"{label}"', shape=shape, fillcolor=colour))
        for child in spec.children:
            graph.add_edge(pydot.Edge(node_id, add(child)))
        return node_id

    add(tree.root)
    return graph


def render(tree: TaskTree, out: Path) -> None:
    """Write the tree's drawing as SVG or PNG (by the file's suffix); needs Graphviz's ``dot``."""
    graph = dot_graph(tree)
    suffix = out.suffix.lower()
    if suffix not in (".svg", ".png"):
        raise ValueError(f"{out}: render writes .svg or .png")
    out.parent.mkdir(parents=True, exist_ok=True)
    (graph.write_svg if suffix == ".svg" else graph.write_png)(str(out))
