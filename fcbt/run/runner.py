"""Run a validated task tree against a ``Robot``: tick at the control rate, one motion per tick, log everything.

The run log is JSON lines: a ``start`` line (tree, demo, config), one line per tick (the active
leaf, the status changes, what the leaves recorded: alignments, commanded and clipped motions), and
an ``end`` line with the summary. ``fcbt replay`` prints it back.
"""

from __future__ import annotations

import json
import os
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np
import py_trees
from py_trees.common import Status

from fcbt.behaviours import TaskContext
from fcbt.errors import FcbtError
from fcbt.hw.robot import Robot
from fcbt.perception.frame_align import FrameAlign, FrameAlignConfig
from fcbt.run.media import flow_tile, servo_panel, write_video
from fcbt.tree.loader import TaskTree, build


class TwoMotionsInOneTickError(FcbtError, RuntimeError):
    """A tree sent a second motion in one tick (a bug in a leaf: each tick is one control step)."""


class TickRobot:
    """The robot as leaves see it during a run: at most one motion or gripper command per tick."""

    COMMANDS = ("move_tcp", "open_gripper", "close_gripper", "set_gripper")

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self.commands: list[str] = []

    def new_tick(self) -> None:
        self.commands = []

    def __getattr__(self, name: str):
        attribute = getattr(self._robot, name)
        if name not in self.COMMANDS:
            return attribute

        def command(*args, **kwargs):
            if self.commands:
                raise TwoMotionsInOneTickError(f"{name} after {self.commands[0]} in the same tick")
            self.commands.append(name)
            return attribute(*args, **kwargs)

        return command


@dataclass(frozen=True)
class RunConfig:
    """How to run: the tick limit, the control rate for real robots (None: as fast as the backend
    steps, for simulation), the live terminal view (None: when stdout is a terminal), the log and video."""

    max_ticks: int = 1500
    rate_hz: float | None = None
    live_view: bool | None = None
    log_path: Path | None = None
    video_path: Path | None = None
    video_fps: int = 10


@dataclass
class RunSummary:
    """The outcome of a run: success, failure, max_ticks, interrupted or error."""

    outcome: str
    ticks: int
    seconds: float
    reason: str = ""
    leaf_ticks: dict[str, int] = field(default_factory=dict)
    leaf_status: dict[str, str] = field(default_factory=dict)
    last_alignment: dict = field(default_factory=dict)
    task_success: bool | None = None
    alignment_trace: list[dict] = field(default_factory=list)

    @property
    def succeeded(self) -> bool:
        return self.outcome == "success"


def _failure_reason(root: py_trees.behaviour.Behaviour) -> str:
    """The first failed leaf (in tree order) and what it said."""
    for node in root.iterate():
        if not node.children and node.status == Status.FAILURE:
            return f"{node.name}: {node.feedback_message}"
    for node in root.iterate():
        if node.status == Status.FAILURE and node.feedback_message:
            return f"{node.name}: {node.feedback_message}"
    return ""


def _jsonable(value):
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, float) and not np.isfinite(value):
        return None
    return value


class _RunLog:
    def __init__(self, path: Path | None) -> None:
        self._handle = None
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._handle = open(path, "w")  # noqa: SIM115  (open for the whole run, closed in close())

    def write(self, entry: dict) -> None:
        if self._handle is not None:
            self._handle.write(json.dumps(_jsonable(entry)) + "\n")
            self._handle.flush()

    def close(self) -> None:
        if self._handle is not None:
            self._handle.close()


def _panel(context: TaskContext, events, demo_frame: int, lines: list[str]) -> np.ndarray:
    """Demo with mask outline | live | blend | flow, for one tick of the video."""
    flow, window = None, None
    if events.panel is not None:
        demo_rgb, mask, live_rgb, result, window = events.panel
        flow = result.flow
    else:
        frame = context.demo.frames[min(demo_frame, len(context.demo) - 1)]
        demo_rgb, mask, live_rgb = frame.rgb, np.zeros(frame.mask.shape, bool), context.robot.observe().rgb
    return np.hstack([servo_panel(demo_rgb, mask, live_rgb, lines), flow_tile(flow, window, mask.shape)])


def run_tree(
    tree: TaskTree,
    robot: Robot,
    config: RunConfig = RunConfig(),
    align_config: FrameAlignConfig = FrameAlignConfig(),
    task_success=None,
) -> RunSummary:
    """Tick ``tree`` against ``robot`` until it succeeds, fails, hits ``max_ticks`` or is interrupted;
    the robot is stopped in every case. ``task_success``: a callable telling whether the world says
    the task is done (simulation), recorded in the summary."""
    camera, demo_camera = robot.observe().camera, tree.demo.info.camera
    if (camera.width, camera.height) != (demo_camera.width, demo_camera.height):
        raise ValueError(
            f"the demo was recorded at {demo_camera.width}x{demo_camera.height}, "
            f"the robot's camera gives {camera.width}x{camera.height}"
        )
    tick_robot = TickRobot(robot)
    context = TaskContext(tick_robot, tree.demo, FrameAlign(align_config))
    root = build(tree.root, context)
    behaviour_tree = py_trees.trees.BehaviourTree(root)
    snapshot = py_trees.visitors.SnapshotVisitor()
    behaviour_tree.add_visitor(snapshot)
    live_view = sys.stdout.isatty() if config.live_view is None else config.live_view
    log = _RunLog(config.log_path)
    log.write(
        {
            "event": "start",
            "tree": str(tree.file),
            "name": tree.name,
            "demo": os.path.relpath(tree.demo.path, Path(tree.file).parent),  # as the tree names it
            "episode": tree.demo.episode,
            "config": {k: str(v) for k, v in asdict(config).items()},
        }
    )
    leaf_ticks: dict[str, int] = {}
    panels: list[np.ndarray] = []
    previous = {node.id: Status.INVALID for node in root.iterate()}
    leaves = {node.id: node for node in root.iterate() if not node.children}
    summary = RunSummary("max_ticks", 0, 0.0)
    started = time.perf_counter()
    tick = 0
    try:
        for tick in range(1, config.max_ticks + 1):
            tick_started = time.perf_counter()
            tick_robot.new_tick()
            behaviour_tree.tick()
            events = context.drain()
            for record in events.records:
                alignment = record.get("alignment", {})
                if "translation_mm" in alignment:
                    summary.alignment_trace.append(
                        {
                            "tick": tick,
                            "leaf": record["leaf"],
                            "translation_mm": round(alignment["translation_mm"], 4),
                            "rotation_deg": round(alignment["rotation_deg"], 4),
                        }
                    )
            if not tick_robot.commands:
                hold = getattr(robot, "hold", None)
                if hold is not None:
                    hold(1)
            changes = []
            for node in root.iterate():
                if node.status != previous[node.id]:
                    changes.append({"node": node.name, "from": previous[node.id].value, "to": node.status.value})
                    previous[node.id] = node.status
            tip = root.tip()
            active = tip.name if tip is not None else ""
            for node_id in snapshot.visited:
                leaf = leaves.get(node_id)
                if leaf is not None:
                    leaf_ticks[leaf.name] = leaf_ticks.get(leaf.name, 0) + 1
            demo_frame = context.blackboard.get("/fcbt/demo_frame")
            log.write(
                {
                    "event": "tick",
                    "tick": tick,
                    "time_s": time.perf_counter() - started,
                    "active": active,
                    "feedback": tip.feedback_message if tip is not None else "",
                    "demo_frame": demo_frame,
                    "commands": tick_robot.commands,
                    "changes": changes,
                    "records": events.records,
                }
            )
            if live_view:
                _print_live(root, snapshot, tick, demo_frame, context.blackboard.get("/fcbt/alignment"))
            if config.video_path is not None:
                lines = [f"tick {tick}  {active}", tip.feedback_message if tip is not None else ""]
                panels.append(_panel(context, events, demo_frame, lines))
            if root.status in (Status.SUCCESS, Status.FAILURE):
                summary.outcome = "success" if root.status == Status.SUCCESS else "failure"
                break
            if config.rate_hz:
                time.sleep(max(0.0, 1.0 / config.rate_hz - (time.perf_counter() - tick_started)))
        if summary.outcome == "failure":
            summary.reason = _failure_reason(root)
        elif summary.outcome == "max_ticks":
            summary.reason = f"still running after {config.max_ticks} ticks (at {root.tip().name})"
    except KeyboardInterrupt:
        summary.outcome, summary.reason = "interrupted", "Ctrl-C"
    except Exception as error:  # noqa: BLE001  (any leaf error ends the run with the robot stopped)
        summary.outcome, summary.reason = "error", f"{type(error).__name__}: {error}"
    finally:
        robot.stop()
        root.stop(Status.INVALID)
    summary.ticks = tick
    summary.seconds = time.perf_counter() - started
    summary.leaf_ticks = leaf_ticks
    summary.leaf_status = {node.name: previous[node.id].value for node in root.iterate() if not node.children}
    summary.last_alignment = dict(context.blackboard.get("/fcbt/alignment"))
    if task_success is not None and summary.outcome != "error":
        summary.task_success = bool(task_success())
    log.write({"event": "end", "summary": asdict(summary)})
    log.close()
    if config.video_path is not None and panels:
        write_video(panels, config.video_path, config.video_fps)
    return summary


def _print_live(root, snapshot, tick: int, demo_frame: int, alignment: dict) -> None:
    text = py_trees.display.unicode_tree(
        root, show_status=True, visited=snapshot.visited, previously_visited=snapshot.previously_visited
    )
    error = ""
    if "translation_mm" in alignment:
        error = f"  alignment {alignment['translation_mm']:.1f} mm {alignment['rotation_deg']:.2f} deg"
    elif alignment:
        error = f"  alignment {alignment.get('status')}"
    sys.stdout.write(f"\x1b[2J\x1b[H tick {tick}  demo frame {demo_frame}{error}\n{text}\n")
    sys.stdout.flush()
