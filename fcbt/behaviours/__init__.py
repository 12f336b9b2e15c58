"""The leaves of fcbt task trees (py_trees behaviours); importing this package registers their node types."""

from fcbt.behaviours.context import Demo, TaskContext
from fcbt.behaviours.focus import Focus, FocusParams
from fcbt.behaviours.gripper import Gripper, GripperParams, Wait, WaitForClose, WaitForCloseParams, WaitParams
from fcbt.behaviours.measure import Measure, MeasureParams
from fcbt.behaviours.motion import Move, MoveParams, Replay, ReplayParams
from fcbt.behaviours.servo import Servo, ServoParams

LEAVES = {
    "servo": (Servo, ServoParams),
    "measure": (Measure, MeasureParams),
    "gripper": (Gripper, GripperParams),
    "wait_for_close": (WaitForClose, WaitForCloseParams),
    "wait": (Wait, WaitParams),
    "focus": (Focus, FocusParams),
    "replay": (Replay, ReplayParams),
    "move": (Move, MoveParams),
}

__all__ = ["LEAVES", "Demo", "TaskContext"]
