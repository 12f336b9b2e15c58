"""The run log, JSON lines: a ``start`` line (tree, demo, config), one line per tick, an ``end`` line with the summary.

A tick line holds the active leaf and its feedback, the demo frame, the command sent, the status
changes (by node id, with the display name) and what the leaves recorded (alignments, commanded and
clipped motions). ``fcbt log`` prints a log back.
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fcbt.run.observer import RunStart, Tick, TickObserver

if TYPE_CHECKING:
    from fcbt.run.runner import RunSummary


def jsonable(value: object) -> object:
    """``value`` with numpy scalars as Python numbers and non-finite floats as None (JSON has neither)."""
    if isinstance(value, dict):
        return {k: jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


class RunLog(TickObserver):
    """Writes the run log to ``path``, flushed after every line (a cut-off run leaves what it did)."""

    def __init__(self, path: Path) -> None:
        self._path = path
        self._handle = None

    def _write(self, entry: dict) -> None:
        self._handle.write(json.dumps(jsonable(entry)) + "\n")
        self._handle.flush()

    def on_start(self, run: RunStart) -> None:
        self._path.parent.mkdir(parents=True, exist_ok=True)
        self._handle = open(self._path, "w")  # noqa: SIM115  (open for the whole run, closed in on_end)
        tree = run.tree
        self._write(
            {
                "event": "start",
                "tree": str(tree.file),
                "name": tree.name,
                "demo": os.path.relpath(tree.demo.path, Path(tree.file).parent),  # as the tree names it
                "episode": tree.demo.episode,
                "config": {k: str(v) for k, v in asdict(run.config).items()},
            }
        )

    def on_tick(self, tick: Tick) -> None:
        self._write(
            {
                "event": "tick",
                "tick": tick.number,
                "time_s": tick.time_s,
                "active": tick.active,
                "feedback": tick.feedback,
                "demo_frame": tick.demo_frame,
                "commands": tick.commands,
                "changes": tick.changes,
                "records": tick.events.records,
            }
        )

    def on_end(self, summary: RunSummary) -> None:
        self._write({"event": "end", "summary": asdict(summary)})
        self._handle.close()
