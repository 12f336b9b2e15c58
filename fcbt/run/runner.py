"""Run a validated task tree against a ``Robot``: tick at the control rate, one motion per tick, stop the robot.

What a run leaves (the run log, the video, the live view, the counts in its summary) is kept by
observers (``fcbt.run.observer``); callers add their own, such as simulated time for sim runs.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Sequence

import py_trees
from py_trees.common import Status

from fcbt import interrupt
from fcbt.behaviours import TaskContext
from fcbt.errors import FcbtError
from fcbt.hw.robot import Robot
from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.frame_align import FrameAlign
from fcbt.run.counters import Counters, StatusChanges
from fcbt.run.live_view import LiveView
from fcbt.run.observer import RunConfig, RunStart, RunSummary, Tick, TickObserver
from fcbt.run.recording import RunRecording
from fcbt.run.run_log import RunLog
from fcbt.run.tick_frames import SceneView, TickFrames
from fcbt.run.tick_robot import TickRobot
from fcbt.run.video import VideoPanels
from fcbt.tree.build import build
from fcbt.tree.spec import TaskTree

__all__ = ["RunStartError", "run_tree"]


class RunStartError(FcbtError, ValueError):
    """A run cannot start: its world is unknown or the robot's camera does not give the demo's images."""


def _failure_reason(root: py_trees.behaviour.Behaviour) -> str:
    """The first failed leaf (in tree order) and what it said."""
    for node in root.iterate():
        if not node.children and node.status == Status.FAILURE:
            return f"{node.name}: {node.feedback_message}"
    for node in root.iterate():
        if node.status == Status.FAILURE and node.feedback_message:
            return f"{node.name}: {node.feedback_message}"
    return ""


class _TreeRun:
    """The built tree of one run, its leaves' context and its status bookkeeping; ticks it once at a time."""

    def __init__(self, tree: TaskTree, robot: Robot, align_config: FrameAlignConfig) -> None:
        self.robot = robot
        self.tick_robot = TickRobot(robot)
        self.context = TaskContext(self.tick_robot, tree.demo, FrameAlign(align_config), tree.demos)
        self.root = build(tree.root, self.context)
        self.statuses = StatusChanges(self.root)
        self._tree = py_trees.trees.BehaviourTree(self.root)
        self._snapshot = py_trees.visitors.SnapshotVisitor()
        self._tree.add_visitor(self._snapshot)
        self.started_s = time.perf_counter()

    def tick(self, number: int) -> Tick:
        """Tick the tree once and say what happened."""
        self.tick_robot.new_tick()
        self._tree.tick()
        events = self.context.drain()
        blackboard = self.context.blackboard
        return Tick(
            number=number,
            time_s=time.perf_counter() - self.started_s,
            tip=self.root.tip(),
            demo_frame=blackboard.get("/fcbt/demo_frame"),
            commands=self.tick_robot.commands,
            changes=self.statuses.update(),
            events=events,
            visited=self._snapshot.visited,
            previously_visited=self._snapshot.previously_visited,
            alignment=blackboard.get("/fcbt/alignment"),
        )

    @property
    def done(self) -> bool:
        return self.root.status in (Status.SUCCESS, Status.FAILURE)


def _where(run: _TreeRun, number: int) -> str:
    """Where in the run an error struck: the tick and the node at the tip of the tree."""
    tip = run.root.tip()
    return f"tick {number}" + (f", at {tip.name}" if tip is not None else "")


def _check_camera(tree: TaskTree, robot: Robot) -> None:
    camera, demo_camera = robot.observe().camera, tree.demo.info.camera
    if (camera.width, camera.height) != (demo_camera.width, demo_camera.height):
        raise RunStartError(
            f"the demo was recorded at {demo_camera.width}x{demo_camera.height}, "
            f"the robot's camera gives {camera.width}x{camera.height}"
        )


def _standard_observers(config: RunConfig, scene_view: SceneView | None) -> list[TickObserver]:
    """The run log, the live view, the video and the recording, as the config asks."""
    observers: list[TickObserver] = []
    if config.log_path is not None:
        observers.append(RunLog(config.log_path))
    live_view = sys.stdout.isatty() if config.live_view is None else config.live_view
    if live_view:
        observers.append(LiveView())
    if config.shows_frames:
        frames = TickFrames(scene_view)
        observers.append(frames)
        if config.video_path is not None:
            observers.append(VideoPanels(config.video_path, config.video_fps, frames))
        if config.rrd_path is not None:
            observers.append(RunRecording(config.rrd_path, frames))
    return observers


def _start(observers: Sequence[TickObserver], start: RunStart, started: list[TickObserver]) -> None:
    """Start the observers, signals held (a log is begun whole), adding each one started to ``started``."""
    interrupt.hold()
    try:
        for observer in observers:
            observer.on_start(start)
            started.append(observer)
    finally:
        interrupt.proceed()  # a signal that came meanwhile stops the run before its first tick


def _stop(run: _TreeRun) -> None:
    """Stop the robot and the tree; from here signals wait, so that the run's log and report are written whole."""
    try:
        interrupt.hold()
    finally:
        run.robot.stop()
        run.root.stop(Status.INVALID)


def _tick_until_done(
    run: _TreeRun, observers: Sequence[TickObserver], start: RunStart, config: RunConfig
) -> tuple[RunSummary, list[TickObserver]]:
    """Start the observers and tick until the tree succeeds or fails, ``max_ticks`` pass, Ctrl-C or SIGTERM,
    or an error; the robot is stopped in every case. The summary has the outcome, the reason, the ticks and
    the time; the observers started are returned with it, to be ended."""
    summary = RunSummary("max_ticks", 0, 0.0)
    number, started = 0, []
    try:
        _start(observers, start, started)
        for number in range(1, config.max_ticks + 1):
            tick_started = time.perf_counter()
            tick = run.tick(number)
            for observer in started:
                observer.on_tick(tick)
            if run.done:
                summary.outcome = "success" if run.root.status == Status.SUCCESS else "failure"
                break
            if config.rate_hz:
                time.sleep(max(0.0, 1.0 / config.rate_hz - (time.perf_counter() - tick_started)))
        if summary.outcome == "failure":
            summary.reason = _failure_reason(run.root)
        elif summary.outcome == "max_ticks":
            summary.reason = f"still running after {config.max_ticks} ticks (at {run.root.tip().name})"
    except KeyboardInterrupt as stop:  # Ctrl-C, or SIGTERM under the fcbt command (fcbt.interrupt)
        summary.outcome, summary.reason = "interrupted", interrupt.reason(stop)
    except Exception as error:  # noqa: BLE001  (any leaf error ends the run with the robot stopped)
        stop = interrupt.interruption_in(error)
        if stop is None:
            summary.outcome, summary.reason = "error", f"{type(error).__name__}: {error} ({_where(run, number)})"
        else:
            summary.outcome, summary.reason = "interrupted", interrupt.reason(stop)
    finally:
        _stop(run)
    summary.ticks = number
    summary.seconds = time.perf_counter() - run.started_s
    return summary, started


def run_tree(
    tree: TaskTree,
    robot: Robot,
    config: RunConfig = RunConfig(),
    align_config: FrameAlignConfig = FrameAlignConfig(),
    task_success: Callable[[], bool] | None = None,
    observers: Sequence[TickObserver] = (),
    scene_view: SceneView | None = None,
) -> RunSummary:
    """Tick ``tree`` against ``robot`` until it succeeds, fails, hits ``max_ticks`` or is interrupted;
    the robot is stopped in every case. ``task_success``: whether the world says the task is done
    (simulation), recorded in the summary. ``observers`` watch the run before the log, the live view,
    the video and the recording that ``config`` asks for; ``scene_view`` gives those two their
    third-person view of the world. Under the ``fcbt`` command's signal handling
    (``fcbt.interrupt``) a run does not start once a stop was asked for, and signals after its end
    wait until its results are written."""
    interrupt.proceed()
    _check_camera(tree, robot)
    run = _TreeRun(tree, robot, align_config)
    counters = Counters()
    watching = [*observers, counters, *_standard_observers(config, scene_view)]
    start = RunStart(tree, run.root, run.context, config)
    summary, started = _tick_until_done(run, watching, start, config)
    summary.leaf_ticks = counters.leaf_ticks
    summary.leaf_status = run.statuses.leaf_status()
    summary.leaf_names = counters.leaf_names
    summary.alignment_trace = counters.alignment_trace
    summary.last_alignment = dict(run.context.blackboard.get("/fcbt/alignment"))
    if task_success is not None and summary.outcome != "error":
        summary.task_success = bool(task_success())
    for observer in started:
        observer.on_end(summary)
    return summary
