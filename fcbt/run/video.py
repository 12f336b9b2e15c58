"""The run video, encoded as H.264 while the run goes (nothing is kept): per tick, titled tiles of the
demo frame (mask outlined), the live wrist view, their blend, the flow with its colour key, the
third-person view of the world and the tick's status."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from fcbt.behaviours.context import TaskContext
from fcbt.run.h264 import H264Writer
from fcbt.run.observer import RunStart, RunSummary, Tick, TickObserver
from fcbt.run.panels import flow_tile, outlined, text_tile, titled
from fcbt.run.tick_frames import TickFrames


def no_flow_reason(view) -> str:
    """Why a tick's flow tile has no flow, in a few words ("" when it has one)."""
    if view is None:
        return "no leaf aligned this tick"
    if view.result.flow is not None:
        return ""
    if view.result.stage == "prior:depth":
        return "warm start refined on depth alone"
    return f"none computed ({view.result.status.value}, stage {view.result.stage or 'none'})"


def _status_lines(tick: Tick) -> list[str]:
    lines = [f"tick {tick.number}  {tick.time_s:.1f} s", f"active: {tick.active}", tick.feedback]
    if "translation_mm" in tick.alignment:
        alignment = tick.alignment
        lines.append(f"error {alignment['translation_mm']:.1f} mm {alignment['rotation_deg']:.2f} deg")
    if tick.commands:
        lines.append(f"sent: {', '.join(tick.commands)}")
    return lines


def tick_panel(context: TaskContext, frames: TickFrames, tick: Tick) -> np.ndarray:
    """One tick's panel (RGB), two rows of three titled tiles the wrist camera's size: demo | live | blend
    over flow | third person | status. A tick without an alignment shows the demo frame in use, no mask
    and no flow."""
    live = frames.live()
    height, width = live.rgb.shape[:2]
    size = (width, height)
    view = tick.events.alignment
    if view is not None:
        frame, mask = view.frame, view.target.mask
        demo_rgb, flow, window = view.target.demo.rgb, view.result.flow, view.target.window
        result = f"{view.result.status.value} ({view.result.stage})"
    else:
        frame = min(tick.demo_frame, len(context.demo) - 1)
        demo_rgb, mask, flow, window, result = context.demo.frames[frame].rgb, None, None, None, "no alignment"
    if demo_rgb.shape[:2] != (height, width):
        demo_rgb = cv2.resize(demo_rgb, size)
    blend = cv2.addWeighted(demo_rgb, 0.5, live.rgb, 0.5, 0.0)
    if mask is not None:
        demo_rgb, blend = outlined(demo_rgb, mask), outlined(blend, mask)
    scene, black = frames.scene(), np.zeros((height, width, 3), np.uint8)
    tiles = [
        titled(demo_rgb, f"demo frame {frame}" + (" (mask outlined)" if mask is not None else ""), size),
        titled(live.rgb, "live wrist camera", size),
        titled(blend, "demo / live blend", size),
        titled(flow_tile(flow, window, (height, width), no_flow_reason(view)), f"flow demo -> live: {result}", size),
        titled(scene, "third person", size) if scene is not None else titled(black, "no third-person camera", size),
        titled(text_tile(_status_lines(tick), (height, width)), "status", size),
    ]
    return np.vstack([np.hstack(tiles[:3]), np.hstack(tiles[3:])])


class VideoPanels(TickObserver):
    """Encodes a panel per tick into the H.264 MP4 at ``path`` as the run goes (``fps`` frames a second),
    from what ``frames`` took of the tick; the file is finished when the run ends."""

    def __init__(self, path: Path, fps: int, frames: TickFrames) -> None:
        self._writer = H264Writer(path, fps)
        self._frames = frames
        self._context: TaskContext | None = None

    @property
    def frames_written(self) -> int:
        return self._writer.frames

    def on_start(self, run: RunStart) -> None:
        self._context = run.context

    def on_tick(self, tick: Tick) -> None:
        self._writer.write(tick_panel(self._context, self._frames, tick))

    def on_end(self, summary: RunSummary) -> None:
        self._writer.close()
