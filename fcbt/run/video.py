"""The run video: per tick, demo (mask outlined) | live | blend | flow, written as an MP4 when the run ends."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from fcbt.behaviours.context import TaskContext
from fcbt.run.media import flow_tile, servo_panel, write_video
from fcbt.run.observer import RunStart, Tick, TickObserver

if TYPE_CHECKING:
    from fcbt.run.runner import RunSummary


def tick_panel(context: TaskContext, tick: Tick) -> np.ndarray:
    """One tick's panel: a servo tick's own demo, mask, live view and flow, otherwise the demo frame in
    use beside the live view (no mask, no flow)."""
    flow, window = None, None
    if tick.events.panel is not None:
        demo_rgb, mask, live_rgb, result, window = tick.events.panel
        flow = result.flow
    else:
        frame = context.demo.frames[min(tick.demo_frame, len(context.demo) - 1)]
        demo_rgb, mask, live_rgb = frame.rgb, np.zeros(frame.mask.shape, bool), context.robot.observe().rgb
    lines = [f"tick {tick.number}  {tick.active}", tick.feedback]
    return np.hstack([servo_panel(demo_rgb, mask, live_rgb, lines), flow_tile(flow, window, mask.shape)])


class VideoPanels(TickObserver):
    """Collects a panel per tick (in memory) and writes them to ``path`` at ``fps`` when the run ends."""

    def __init__(self, path: Path, fps: int) -> None:
        self._path = path
        self._fps = fps
        self._context: TaskContext | None = None
        self.panels: list[np.ndarray] = []

    def on_start(self, run: RunStart) -> None:
        self._context = run.context

    def on_tick(self, tick: Tick) -> None:
        self.panels.append(tick_panel(self._context, tick))

    def on_end(self, summary: RunSummary) -> None:
        if self.panels:
            write_video(self.panels, self._path, self._fps)
