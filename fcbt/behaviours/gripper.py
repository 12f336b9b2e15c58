"""``gripper``, ``wait_for_close`` and ``wait``: gripper commands copied from the demo, and waiting."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import py_trees
from py_trees.common import Status

from fcbt.behaviours.context import DEMO_FRAME_KEY, TaskContext


@dataclass(frozen=True)
class GripperParams:
    """Parameters of a ``gripper`` leaf.

    command: ``demo`` copies the demo's gripper state (open or closed) at ``frame``; ``demo_width``
    moves the fingers to the demo's measured opening at ``frame`` (a pre-shape, e.g. just wider than
    a thin rim to be grasped); ``open`` / ``close`` are explicit.
    frame: the demo frame whose state is copied (needed for ``demo`` and ``demo_width``).
    """

    command: Literal["demo", "demo_width", "open", "close"] = "demo"
    frame: int | None = None


class Gripper(py_trees.behaviour.Behaviour):
    """Send one gripper command and succeed: open or close without waiting for the fingers (see
    ``wait_for_close``); a width is reached by the robot's ``set_gripper``, and the leaf succeeds on
    the next tick (the command was this tick's one command)."""

    def __init__(self, name: str, context: TaskContext, params: GripperParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self._width_sent = False

    def initialise(self) -> None:
        self._width_sent = False

    def closes(self) -> bool:
        if self.params.command == "demo":
            return bool(self.context.demo.gripper[self.params.frame] > 0)
        return self.params.command == "close"

    def update(self) -> Status:
        if self.params.frame is not None:
            self.context.blackboard.set(DEMO_FRAME_KEY, self.params.frame)
        if self.params.command == "demo_width":
            if self._width_sent:
                return Status.SUCCESS
            width_m = float(self.context.demo.frames[self.params.frame].gripper_width_m)
            self.context.robot.set_gripper(width_m)
            self._width_sent = True
            self.context.record(self.name, gripper=f"width {width_m * 1e3:.1f} mm")
            self.feedback_message = f"set to {width_m * 1e3:.1f} mm"
            return Status.RUNNING
        close = self.closes()
        if close:
            self.context.robot.close_gripper()
        else:
            self.context.robot.open_gripper()
        self.context.record(self.name, gripper="close" if close else "open")
        self.feedback_message = "closed" if close else "opened"
        return Status.SUCCESS


@dataclass(frozen=True)
class WaitForCloseParams:
    """Parameters of a ``wait_for_close`` leaf.

    frame: if given, done as soon as the finger width is within ``tolerance_mm`` of the demo's width
    at that frame. settle_ticks / settle_mm: otherwise done once the width changed less than
    ``settle_mm`` over ``settle_ticks`` ticks. timeout_ticks: FAILURE after that many ticks.
    """

    frame: int | None = None
    tolerance_mm: float = 2.0
    settle_ticks: int = 3
    settle_mm: float = 0.2
    timeout_ticks: int = 60


class WaitForClose(py_trees.behaviour.Behaviour):
    """Wait until the fingers stop moving (or reach the demo's width), holding the arm still."""

    def __init__(self, name: str, context: TaskContext, params: WaitForCloseParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self._widths: list[float] = []

    def initialise(self) -> None:
        self._widths = []

    def update(self) -> Status:
        params = self.params
        width = self.context.robot.observe().gripper_width_m
        self._widths.append(width)
        if params.frame is not None:
            demo_width = self.context.demo.frames[params.frame].gripper_width_m
            self.feedback_message = f"width {width * 1e3:.1f} mm, demo {demo_width * 1e3:.1f} mm"
            if abs(width - demo_width) * 1e3 <= params.tolerance_mm:
                return Status.SUCCESS
        else:
            recent = self._widths[-(params.settle_ticks + 1) :]
            self.feedback_message = f"width {width * 1e3:.1f} mm"
            if len(recent) > params.settle_ticks and (max(recent) - min(recent)) * 1e3 < params.settle_mm:
                return Status.SUCCESS
        if len(self._widths) >= params.timeout_ticks:
            self.feedback_message = f"gripper still moving after {params.timeout_ticks} ticks ({width * 1e3:.1f} mm)"
            return Status.FAILURE
        return Status.RUNNING


@dataclass(frozen=True)
class WaitParams:
    """Parameters of a ``wait`` leaf: succeed after ``ticks`` ticks, or after ``seconds`` on the robot's
    clock (simulated time in simulation); the arm holds still."""

    ticks: int | None = None
    seconds: float | None = None


class Wait(py_trees.behaviour.Behaviour):
    """A plain delay, in control ticks or in seconds of the robot's clock."""

    def __init__(self, name: str, context: TaskContext, params: WaitParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self._count = 0
        self._started_s = 0.0

    def initialise(self) -> None:
        self._count = 0
        if self.params.seconds is not None:
            self._started_s = self.context.robot.observe().timestamp_s

    def update(self) -> Status:
        self._count += 1
        if self.params.seconds is not None:
            elapsed = self.context.robot.observe().timestamp_s - self._started_s
            self.feedback_message = f"{elapsed:.2f}/{self.params.seconds:g} s"
            return Status.SUCCESS if elapsed >= self.params.seconds else Status.RUNNING
        self.feedback_message = f"{self._count}/{self.params.ticks}"
        return Status.SUCCESS if self._count >= self.params.ticks else Status.RUNNING
