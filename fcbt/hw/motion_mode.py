"""Which TCP degrees of freedom a motion may use, and the top-down mode's projection and levelling.

The paper's tasks move the gripper top-down: x, y, z and a rotation about the vertical. A robot in the
top-down mode keeps only that part of each motion, and turns each goal back towards facing straight down
(by at most what the step's rotation limit leaves), so that the roll and pitch errors of its controller,
or a tool that starts slightly tilted, do not carry into every later motion.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from fcbt.perception import se3


class MotionMode(StrEnum):
    """Which TCP degrees of freedom a motion may use: x, y, z and yaw (the paper's top-down mode), or all six."""

    TOP_DOWN_4DOF = "4dof"
    FULL_6DOF = "6dof"


def project_to_top_down(T_tcp_motion: np.ndarray) -> np.ndarray:
    """The 4-DoF part of a TCP motion: its translation and its rotation about the TCP z axis."""
    R = T_tcp_motion[:3, :3]
    yaw = float(np.arctan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1]))
    return se3.from_rotvec([0.0, 0.0, yaw], T_tcp_motion[:3, 3])


def facing_down(T_base_tcp: np.ndarray) -> np.ndarray:
    """The pose with the same position and yaw whose TCP z axis points straight down (base -z)."""
    x_axis = T_base_tcp[:3, 0]
    yaw = float(np.arctan2(x_axis[1], x_axis[0]))
    R_down = se3.from_rotvec([0.0, 0.0, yaw])[:3, :3] @ np.diag([1.0, -1.0, -1.0])
    return se3.make_transform(R_down, T_base_tcp[:3, 3])


def levelling(T_base_goal: np.ndarray, T_tcp_sent: np.ndarray, max_step_rotation_rad: float) -> np.ndarray:
    """``T_goal_levelled``: the rotation, in the goal's frame, that turns the goal towards facing down by at
    most what the step's rotation limit leaves after the sent motion, so that the whole move stays one step."""
    T_goal_down = se3.invert(T_base_goal) @ facing_down(T_base_goal)
    budget_rad = max_step_rotation_rad - se3.rotation_angle(T_tcp_sent)
    tilt_rad = se3.rotation_angle(T_goal_down)
    if tilt_rad > budget_rad:
        T_goal_down = se3.scale_transform(T_goal_down, max(budget_rad, 0.0) / tilt_rad)
    return T_goal_down
