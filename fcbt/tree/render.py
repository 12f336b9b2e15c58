"""Draw a validated task tree: Graphviz SVG/PNG or a text outline, each node with its key parameters."""

from __future__ import annotations

from pathlib import Path

from fcbt.tree import registry
from fcbt.tree.spec import NodeSpec, TaskTree


def node_label(spec: NodeSpec) -> str:
    """One line: the node's symbol (composites), its name and the parameters that say what it does."""
    node_type = registry.get(spec.kind)
    symbol = f"{node_type.symbol} " if node_type.symbol else ""
    detail = node_type.detail(spec.params) if node_type.detail is not None else ""
    return f"{symbol}{spec.name}{detail}"


def ascii_tree(tree: TaskTree) -> str:
    """The tree as an indented outline."""
    demos = ", ".join(demo.label for demo in tree.demos[1:])
    others = f"; also {demos}" if demos else ""
    lines = [
        f"{tree.name}  (demo {Path(tree.demo.path).name}, episode {tree.demo.episode}, {len(tree.demo)} frames{others})"
    ]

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
        node_type = registry.get(spec.kind)
        graph.add_node(pydot.Node(node_id, label=f'"{label}"', shape=node_type.shape, fillcolor=node_type.colour))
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
