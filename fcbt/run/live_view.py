"""The live terminal view of a run: the tree with its statuses, redrawn in place every tick."""

from __future__ import annotations

import sys
from typing import TextIO

import py_trees

from fcbt.run.observer import RunStart, Tick, TickObserver

CLEAR_SCREEN = "\x1b[2J"
HOME = "\x1b[H"
CLEAR_TO_LINE_END = "\x1b[K"
CLEAR_TO_SCREEN_END = "\x1b[J"


def alignment_text(alignment: dict) -> str:
    """The latest alignment in a few words ("" before the first one)."""
    if "translation_mm" in alignment:
        return f"  alignment {alignment['translation_mm']:.1f} mm {alignment['rotation_deg']:.2f} deg"
    if alignment:
        return f"  alignment {alignment.get('status')}"
    return ""


class LiveView(TickObserver):
    """Draws the tick, the demo frame, the latest alignment and the tree (py_trees' unicode view, with
    statuses and the visited path) on ``stream`` (stdout by default): the screen is cleared once, then
    each tick moves the cursor home and overwrites, clearing what is left of every line and below."""

    def __init__(self, stream: TextIO | None = None) -> None:
        self._stream = stream
        self._root = None

    def _out(self) -> TextIO:
        return self._stream if self._stream is not None else sys.stdout

    def on_start(self, run: RunStart) -> None:
        self._root = run.root
        self._out().write(CLEAR_SCREEN)

    def on_tick(self, tick: Tick) -> None:
        text = py_trees.display.unicode_tree(
            self._root, show_status=True, visited=tick.visited, previously_visited=tick.previously_visited
        )
        header = f" tick {tick.number}  demo frame {tick.demo_frame}{alignment_text(tick.alignment)}"
        lines = [header, *text.split("\n")]
        out = self._out()
        out.write(HOME + "".join(f"{line}{CLEAR_TO_LINE_END}\n" for line in lines) + CLEAR_TO_SCREEN_END)
        out.flush()
