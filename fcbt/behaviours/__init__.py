"""The leaves of fcbt task trees (py_trees behaviours) and the parameters each takes."""

from fcbt.behaviours.context import Demo, TaskContext
from fcbt.behaviours.focus import Focus, FocusParams
from fcbt.behaviours.gripper import Gripper, GripperParams, Wait, WaitForClose, WaitForCloseParams, WaitParams
from fcbt.behaviours.measure import Measure, MeasureParams
from fcbt.behaviours.motion import MoveParams, RelativeMotion, ReplayParams
from fcbt.behaviours.servo import Servo, ServoParams

LEAVES = {
    "servo": (Servo, ServoParams),
    "measure": (Measure, MeasureParams),
    "gripper": (Gripper, GripperParams),
    "wait_for_close": (WaitForClose, WaitForCloseParams),
    "wait": (Wait, WaitParams),
    "focus": (Focus, FocusParams),
    "replay": (RelativeMotion, ReplayParams),
    "move": (RelativeMotion, MoveParams),
}

__all__ = ["LEAVES", "Demo", "TaskContext"]
