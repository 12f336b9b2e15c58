"""Scripted experts: solve a task world from privileged simulator state, to record the one demonstration.

They act only through the ``Robot`` interface (TCP-frame motions through the safety layer, gripper
commands), so a demonstration they record looks exactly like one a person would record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from fcbt.hw.robosuite_iiwa import RobosuiteIIWA
from fcbt.perception import se3


@dataclass(frozen=True)
class GraspExpertConfig:
    """Waypoint heights (metres above the block centre), tolerances and the gripper settling time."""

    hover_m: float = 0.08
    grasp_offset_m: float = 0.0
    lift_m: float = 0.10
    position_tolerance_m: float = 0.001
    yaw_tolerance_rad: float = float(np.deg2rad(0.5))
    max_moves_per_waypoint: int = 30
    close_steps: int = 15


def top_down_goal(
    T_base_tcp: np.ndarray, position_base: np.ndarray, yaw_base: float, symmetry_rad: float
) -> np.ndarray:
    """A TCP goal at a position, turned about the base z axis to the nearest of the object's symmetric yaws."""
    R = T_base_tcp[:3, :3]
    yaw_now = np.arctan2(R[1, 0], R[0, 0])
    turn = (yaw_base - yaw_now + symmetry_rad / 2) % symmetry_rad - symmetry_rad / 2
    return se3.make_transform(se3.from_rotvec([0.0, 0.0, turn])[:3, :3] @ R, position_base)


def move_to(
    robot: RobosuiteIIWA, T_base_goal: np.ndarray, config: GraspExpertConfig, on_step: Callable[[], None] | None
) -> bool:
    """Step towards a goal pose through ``move_tcp`` (each step clipped by the safety layer) until its position
    and yaw are reached (the top-down mode does not servo roll and pitch)."""
    for _ in range(config.max_moves_per_waypoint):
        T_base_tcp = robot.T_base_tcp()
        T_tcp_goal = se3.invert(T_base_tcp) @ T_base_goal
        yaw_error = abs(np.arctan2(T_tcp_goal[1, 0], T_tcp_goal[0, 0]))
        if se3.translation_norm(T_tcp_goal) < config.position_tolerance_m and yaw_error < config.yaw_tolerance_rad:
            return True
        robot.move_tcp(se3.invert(T_base_tcp) @ T_base_goal)
        if on_step is not None:
            on_step()
    return False


def grasp_expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = GraspExpertConfig(), on_step: Callable[[], None] | None = None
) -> bool:
    """Hover over the block, descend, close, lift; True if the world reports success.

    ``on_step`` is called after every motion and gripper step (a recorder hooks in there).
    """
    T_base_block = se3.invert(robot.T_world_base()) @ robot.env.block_pose_world()
    block_yaw = float(np.arctan2(T_base_block[1, 0], T_base_block[0, 0]))
    centre = T_base_block[:3, 3]
    up = np.array([0.0, 0.0, 1.0])
    robot.open_gripper()
    for height in (config.hover_m, config.grasp_offset_m):
        goal = top_down_goal(robot.T_base_tcp(), centre + height * up, block_yaw, np.pi / 2)
        if not move_to(robot, goal, config, on_step):
            return False
    robot.close_gripper()
    for _ in range(config.close_steps):
        robot.hold(1)
        if on_step is not None:
            on_step()
    lifted = robot.T_base_tcp()
    lifted[:3, 3] = lifted[:3, 3] + config.lift_m * up
    move_to(robot, lifted, config, on_step)
    return robot.env.success()
