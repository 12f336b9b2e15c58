"""What a run shows the things that watch it (run log, video, live view, counters): its start, each tick, its end.

Observers are called in order: ``on_start`` before the first tick, ``on_tick`` after every tick
of the tree, ``on_end`` once the robot is stopped and the summary is complete.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import py_trees

from fcbt.behaviours.context import TaskContext, TickEvents

if TYPE_CHECKING:
    from fcbt.run.runner import RunConfig, RunSummary
    from fcbt.tree.loader import TaskTree


@dataclass(frozen=True)
class RunStart:
    """A run about to tick: the tree, its built behaviours, the leaves' context and the run's config."""

    tree: TaskTree
    root: py_trees.behaviour.Behaviour
    context: TaskContext
    config: RunConfig


@dataclass(frozen=True)
class Tick:
    """One tick of the tree: its number and time since the start, the tip (the deepest running or
    last ticked node), the demo frame in use, the command sent (at most one), the nodes whose status
    changed (``{"node": name, "id": node id, "from": status, "to": status}``), what the leaves
    recorded, py_trees' visited nodes (this tick's and the previous one's) and the latest alignment."""

    number: int
    time_s: float
    tip: py_trees.behaviour.Behaviour | None
    demo_frame: int
    commands: list[str]
    changes: list[dict]
    events: TickEvents
    visited: dict
    previously_visited: dict
    alignment: dict

    @property
    def active(self) -> str:
        """The tip's display name ("" before anything ran)."""
        return self.tip.name if self.tip is not None else ""

    @property
    def feedback(self) -> str:
        """What the tip said."""
        return self.tip.feedback_message if self.tip is not None else ""


class TickObserver:
    """Something that watches a run; each method does nothing unless overridden."""

    def on_start(self, run: RunStart) -> None:
        """Before the first tick."""

    def on_tick(self, tick: Tick) -> None:
        """After every tick of the tree."""

    def on_end(self, summary: RunSummary) -> None:
        """After the run, with its complete summary."""
