"""What a run counts: every node's status changes, ticks per leaf, and the alignment trace.

Nodes are told apart by their unique node id (their path in the tree), so leaves that share a
display name are counted apart; the display names are kept beside the ids.
"""

from __future__ import annotations

import py_trees
from py_trees.common import Status

from fcbt.run.observer import RunStart, Tick, TickObserver


def _leaves(root: py_trees.behaviour.Behaviour) -> list[py_trees.behaviour.Behaviour]:
    return [node for node in root.iterate() if not node.children]


class StatusChanges:
    """Every node's status as of the last tick, and which nodes changed since the tick before."""

    def __init__(self, root: py_trees.behaviour.Behaviour) -> None:
        self._root = root
        self._last = {node.id: Status.INVALID for node in root.iterate()}

    def update(self) -> list[dict]:
        """The changes since the last call, in tree order; remembers the statuses now."""
        changes = []
        for node in self._root.iterate():
            before = self._last[node.id]
            if node.status != before:
                changes.append({"node": node.name, "id": node.node_id, "from": before.value, "to": node.status.value})
                self._last[node.id] = node.status
        return changes

    def leaf_status(self) -> dict[str, str]:
        """Each leaf's status as of the last update, by node id, in tree order."""
        return {node.node_id: self._last[node.id].value for node in _leaves(self._root)}


class Counters(TickObserver):
    """Ticks per leaf (by node id, in the order they first ran) and the alignment trace (every alignment
    a leaf recorded: tick, leaf name, translation and rotation)."""

    def __init__(self) -> None:
        self.leaf_ticks: dict[str, int] = {}
        self.leaf_names: dict[str, str] = {}
        self.alignment_trace: list[dict] = []
        self._leaves: dict = {}

    def on_start(self, run: RunStart) -> None:
        leaves = _leaves(run.root)
        self._leaves = {node.id: node for node in leaves}
        self.leaf_names = {node.node_id: node.name for node in leaves}

    def on_tick(self, tick: Tick) -> None:
        for record in tick.events.records:
            alignment = record.get("alignment", {})
            if "translation_mm" in alignment:
                self.alignment_trace.append(
                    {
                        "tick": tick.number,
                        "leaf": record["leaf"],
                        "translation_mm": round(alignment["translation_mm"], 4),
                        "rotation_deg": round(alignment["rotation_deg"], 4),
                    }
                )
        for visited in tick.visited:
            leaf = self._leaves.get(visited)
            if leaf is not None:
                self.leaf_ticks[leaf.node_id] = self.leaf_ticks.get(leaf.node_id, 0) + 1
