"""The tree as a graph for the Rerun recording: one node per behaviour (by node id, labelled with its name),
an edge from each parent to each child, a fixed top-down layout, a colour per status, and each status as a
number, so that one node's status over the run is a time series.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import py_trees
from py_trees.common import Status

STATUS_RGB = {
    Status.INVALID: (150, 150, 150),  # not ticked yet, or reset
    Status.RUNNING: (70, 130, 255),
    Status.SUCCESS: (40, 180, 70),
    Status.FAILURE: (230, 50, 50),
}
STATUS_VALUE = {Status.INVALID: 0.0, Status.RUNNING: 1.0, Status.SUCCESS: 2.0, Status.FAILURE: -1.0}
LEVEL_GAP = 90.0  # the layout's distance between two depths of the tree
LEAF_GAP = 230.0  # ... and between two neighbouring leaves
TERMINAL_ESCAPE = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


def plain_text(text: str) -> str:
    """``text`` without terminal escape sequences (the colours py_trees adds when stdout is a terminal)."""
    return TERMINAL_ESCAPE.sub("", text)


@dataclass(frozen=True)
class TreeGraph:
    """The tree's nodes in tree order (the behaviours, their node ids, display names and layout positions) and
    its parent -> child edges, by node id."""

    nodes: list[py_trees.behaviour.Behaviour]
    node_ids: list[str]
    labels: list[str]
    positions: list[tuple[float, float]]
    edges: list[tuple[str, str]]


def tree_graph(root: py_trees.behaviour.Behaviour) -> TreeGraph:
    """The graph of the tree under ``root``: leaves side by side in tree order, each parent centred over its
    children, the root at the top (y grows downwards, as in Rerun's graph view)."""
    x_by_node: dict[int, float] = {}
    leaves_placed = 0

    def place(node: py_trees.behaviour.Behaviour) -> float:
        nonlocal leaves_placed
        if not node.children:
            x = leaves_placed * LEAF_GAP
            leaves_placed += 1
        else:
            xs = [place(child) for child in node.children]
            x = (min(xs) + max(xs)) / 2.0
        x_by_node[id(node)] = x
        return x

    place(root)
    nodes, node_ids, labels, positions, edges = [], [], [], [], []

    def visit(node: py_trees.behaviour.Behaviour, depth: int) -> None:
        nodes.append(node)
        node_ids.append(node.node_id)
        labels.append(node.name)
        positions.append((x_by_node[id(node)], depth * LEVEL_GAP))
        for child in node.children:
            edges.append((node.node_id, child.node_id))
            visit(child, depth + 1)

    visit(root, 0)
    return TreeGraph(nodes, node_ids, labels, positions, edges)


def status_colours(graph: TreeGraph) -> list[tuple[int, int, int]]:
    """Every node's status colour now, in the graph's order."""
    return [STATUS_RGB[node.status] for node in graph.nodes]
