"""The run log, JSON lines: a ``start`` line (tree, demo, config), one line per tick, an ``end`` line with the summary.

A tick line holds the active leaf and its feedback, the demo frame, the command sent, the status
changes (by node id, with the display name) and what the leaves recorded (alignments, commanded and
clipped motions). ``read_run_log`` reads one back (``fcbt log`` prints it).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict
from pathlib import Path

import numpy as np

from fcbt.errors import FcbtError
from fcbt.run.observer import RunStart, RunSummary, Tick, TickObserver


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


class RunLogError(FcbtError, ValueError):
    """A file is not a run log: the message names the file, the line and what is wrong."""


class RunLog(TickObserver):
    """Writes the run log to ``path``, flushed after every line (a cut-off run leaves what it did). Ended
    without a start (a run stopped before its first tick), the log is its end line alone."""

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
                "demos": [
                    {"demo": os.path.relpath(demo.path, Path(tree.file).parent), "episode": demo.episode}
                    for demo in tree.demos
                ],
                "config": {k: str(v) if isinstance(v, Path) else v for k, v in asdict(run.config).items()},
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
        if self._handle is None:
            self._path.parent.mkdir(parents=True, exist_ok=True)
            self._handle = open(self._path, "w")  # noqa: SIM115  (closed below)
        self._write({"event": "end", "summary": asdict(summary)})
        self._handle.close()


REQUIRED = {"start": ("tree", "name", "demo", "episode"), "tick": ("tick", "changes"), "end": ("summary",)}
SUMMARY_KEYS = ("outcome", "ticks", "reason")
CHANGE_KEYS = ("node", "from", "to")


def _problem(entry: object) -> str:
    """What is wrong with one parsed line of a run log ("" if nothing)."""
    if not isinstance(entry, dict) or not isinstance(entry.get("event"), str):
        return "not a run log line (a JSON object with an 'event' expected)"
    event = entry["event"]
    missing = [key for key in REQUIRED.get(event, ()) if key not in entry]
    if missing:
        return f"{event} line without {', '.join(missing)}"
    summary, changes = entry.get("summary"), entry.get("changes")
    if event == "end" and not (isinstance(summary, dict) and all(key in summary for key in SUMMARY_KEYS)):
        return f"end line whose summary is not an object with {', '.join(SUMMARY_KEYS)}"
    if event == "tick" and not (
        isinstance(changes, list) and all(isinstance(c, dict) and all(k in c for k in CHANGE_KEYS) for c in changes)
    ):
        return f"tick line whose changes are not a list of objects with {', '.join(CHANGE_KEYS)}"
    return ""


def _refuse_constant(name: str) -> float:
    raise ValueError(f"{name} is not a number a run log holds (the writer stores non-finite numbers as null)")


def _entry(path: Path, number: int, line: str) -> dict:
    try:
        entry = json.loads(line, parse_constant=_refuse_constant)
    except json.JSONDecodeError as error:
        raise RunLogError(f"{path}:{number}: not a run log line (not JSON: {error.msg})") from None
    except ValueError as error:
        raise RunLogError(f"{path}:{number}: not a run log line ({error})") from None
    except RecursionError:
        raise RunLogError(f"{path}:{number}: not a run log line (JSON nested too deeply)") from None
    problem = _problem(entry)
    if problem:
        raise RunLogError(f"{path}:{number}: {problem}")
    return entry


def read_run_log(path: Path) -> list[dict]:
    """The entries of the run log at ``path``; ``RunLogError`` naming the line if it is not one, OSError if
    it cannot be read."""
    data = Path(path).read_bytes()
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as error:
        raise RunLogError(f"{path}: not a run log (not UTF-8 text: byte {error.start})") from None
    return [_entry(path, number, line) for number, line in enumerate(text.splitlines(), 1) if line.strip()]
