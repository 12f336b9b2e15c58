"""Scripted experts: solve a task world from privileged simulator state, to record the one demonstration.

They act only through the ``Robot`` interface (TCP-frame motions through the safety layer, gripper
commands), so a demonstration they record looks exactly like one a person would record.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA
from fcbt.perception import se3

UP = np.array([0.0, 0.0, 1.0])


@dataclass
class Pace:
    """How many motion steps an expert run takes to each of its waypoints, in order: counted as the run goes
    (``steps``), or imposed (``fixed``: each waypoint reached in exactly that many steps, each an equal share of
    what remains, clipped by the safety layer), so that another run has the same frames at the same indices."""

    fixed: tuple[int, ...] | None = None
    steps: list[int] = field(default_factory=list)

    def next_fixed(self) -> int:
        """The imposed step count of the next waypoint."""
        if len(self.steps) >= len(self.fixed):
            raise ExpertPaceError(f"this run has more waypoints than the {len(self.fixed)} it was paced by")
        return self.fixed[len(self.steps)]


class ExpertPaceError(RuntimeError):
    """A paced expert run took another path (more waypoints) than the run it was paced by."""


@dataclass(frozen=True)
class GraspExpertConfig:
    """Waypoint heights (metres above the block centre), tolerances and the gripper settling time;
    ``pace``: the steps to each waypoint, counted or imposed (None: neither)."""

    hover_m: float = 0.08
    grasp_offset_m: float = 0.0
    lift_m: float = 0.10
    position_tolerance_m: float = 0.001
    yaw_tolerance_rad: float = float(np.deg2rad(0.5))
    max_moves_per_waypoint: int = 30
    close_steps: int = 15
    wheel_pregrasp_width_m: float = 0.035
    paced_tolerance_factor: float = 5.0
    pace: Pace | None = None


def top_down_goal(
    T_base_tcp: np.ndarray,
    position_base: np.ndarray,
    yaw_base: float,
    symmetry_rad: float,
    fingers_across: np.ndarray | None = None,
) -> np.ndarray:
    """A TCP goal at a position, turned about the base z axis to one of the object's symmetric yaws.

    The nearest such yaw, unless ``fingers_across`` (a base-frame direction) is given: then the one
    whose finger axis (the TCP x axis) lies most across it, so that the hand keeps clear of whatever
    lies that way (a box beside the block).
    """
    R = T_base_tcp[:3, :3]
    yaw_now = np.arctan2(R[1, 0], R[0, 0])
    nearest = (yaw_base - yaw_now + symmetry_rad / 2) % symmetry_rad - symmetry_rad / 2
    turns = [nearest + k * symmetry_rad for k in (-1, 0, 1) if abs(nearest + k * symmetry_rad) <= np.pi * 0.75]

    def cost(turn: float) -> float:
        if fingers_across is None:
            return abs(turn)
        finger_axis = se3.from_rotvec([0.0, 0.0, turn])[:3, :3] @ R[:, 0]
        along = abs(finger_axis[:2] @ fingers_across[:2]) / max(np.linalg.norm(fingers_across[:2]), 1e-9)
        return along + 0.1 * abs(turn)

    turn = min(turns, key=cost)
    return se3.make_transform(se3.from_rotvec([0.0, 0.0, turn])[:3, :3] @ R, position_base)


def move_to(
    robot: RobosuiteIIWA, T_base_goal: np.ndarray, config: GraspExpertConfig, on_step: Callable[[], None] | None
) -> bool:
    """Step towards a goal pose through ``move_tcp`` (each step clipped by the safety layer) until its position
    and yaw are reached (the top-down mode does not servo roll and pitch); with an imposed pace, in exactly
    its number of steps, reached within ``paced_tolerance_factor`` times the tolerances."""
    pace = config.pace
    if pace is not None and pace.fixed is not None:
        steps = pace.next_fixed()
        for step in range(steps):
            T_tcp_goal = se3.invert(robot.T_base_tcp()) @ T_base_goal
            robot.move_tcp(se3.scale_transform(T_tcp_goal, 1.0 / (steps - step)))
            if on_step is not None:
                on_step()
        pace.steps.append(steps)
        return _reached(robot, T_base_goal, config, config.paced_tolerance_factor)
    for count in range(config.max_moves_per_waypoint + 1):
        if _reached(robot, T_base_goal, config):
            if pace is not None:
                pace.steps.append(count)
            return True
        if count == config.max_moves_per_waypoint:
            break
        robot.move_tcp(se3.invert(robot.T_base_tcp()) @ T_base_goal)
        if on_step is not None:
            on_step()
    return False


def _reached(robot: RobosuiteIIWA, T_base_goal: np.ndarray, config: GraspExpertConfig, factor: float = 1.0) -> bool:
    """Whether the TCP is at a goal's position and yaw, within the tolerances times ``factor``."""
    T_tcp_goal = se3.invert(robot.T_base_tcp()) @ T_base_goal
    yaw_error = abs(np.arctan2(T_tcp_goal[1, 0], T_tcp_goal[0, 0]))
    return bool(
        se3.translation_norm(T_tcp_goal) < config.position_tolerance_m * factor
        and yaw_error < config.yaw_tolerance_rad * factor
    )


def _hold(robot: RobosuiteIIWA, steps: int, on_step: Callable[[], None] | None) -> None:
    for _ in range(steps):
        robot.hold(1)
        if on_step is not None:
            on_step()


def _descend_and_close(
    robot: RobosuiteIIWA,
    T_base_hover: np.ndarray,
    grip_base: np.ndarray,
    config: GraspExpertConfig,
    on_step: Callable[[], None] | None,
) -> bool:
    """From the hover pose straight down to the grip point, then close and let the fingers settle."""
    for height in (config.hover_m, config.grasp_offset_m):
        goal = T_base_hover.copy()
        goal[:3, 3] = grip_base + height * UP
        if not move_to(robot, goal, config, on_step):
            return False
    robot.close_gripper()
    _hold(robot, config.close_steps, on_step)
    return True


def _grasp_and_lift(
    robot: RobosuiteIIWA,
    config: GraspExpertConfig,
    on_step: Callable[[], None] | None,
    fingers_across: np.ndarray | None = None,
) -> bool:
    """Hover over the world's object, descend, close, lift; False if a waypoint was not reached."""
    T_base_block = se3.invert(robot.T_world_base()) @ robot.env.object_pose_world()
    block_yaw = float(np.arctan2(T_base_block[1, 0], T_base_block[0, 0]))
    centre = T_base_block[:3, 3]
    robot.open_gripper()
    hover = top_down_goal(robot.T_base_tcp(), centre + config.hover_m * UP, block_yaw, np.pi / 2, fingers_across)
    if not _descend_and_close(robot, hover, centre, config, on_step):
        return False
    lifted = robot.T_base_tcp()
    lifted[:3, 3] = lifted[:3, 3] + config.lift_m * UP
    return move_to(robot, lifted, config, on_step)


def grasp_expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = GraspExpertConfig(), on_step: Callable[[], None] | None = None
) -> bool:
    """Hover over the block, descend, close, lift; True if the world reports success.

    ``on_step`` is called after every motion and gripper step (a recorder hooks in there).
    """
    _grasp_and_lift(robot, config, on_step)
    return robot.env.success()


def pick_and_stow_expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = GraspExpertConfig(), on_step: Callable[[], None] | None = None
) -> bool:
    """Grasp and lift the block, carry it over the box, lower it below the rim's height, release it."""
    T_base_box = se3.invert(robot.T_world_base()) @ robot.env.box_pose_world()
    T_base_block = se3.invert(robot.T_world_base()) @ robot.env.object_pose_world()
    if not _grasp_and_lift(robot, config, on_step, fingers_across=T_base_box[:3, 3] - T_base_block[:3, 3]):
        return False
    box_yaw = float(np.arctan2(T_base_box[1, 0], T_base_box[0, 0]))
    rim = robot.env.box_size_m[2]
    carry_height = T_base_box[2, 3] + rim + config.lift_m
    over_box = top_down_goal(robot.T_base_tcp(), [*T_base_box[:2, 3], carry_height], box_yaw, np.pi / 2)
    if not move_to(robot, over_box, config, on_step):
        return False
    drop = over_box.copy()
    drop[2, 3] = T_base_box[2, 3] + rim + robot.env.block_half_size_m
    move_to(robot, drop, config, on_step)
    robot.open_gripper()
    _hold(robot, config.close_steps, on_step)
    return robot.env.success()


def shape_sorter_expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = GraspExpertConfig(), on_step: Callable[[], None] | None = None
) -> bool:
    """With the block in hand: over the opening, yaw aligned with it, down into it, release."""
    env = robot.env
    T_base_frame = se3.invert(robot.T_world_base()) @ env.frame_pose_world()
    frame_yaw = float(np.arctan2(T_base_frame[1, 0], T_base_frame[0, 0]))
    top = T_base_frame[2, 3] + env.frame_height_m / 2
    above = top_down_goal(robot.T_base_tcp(), [*T_base_frame[:2, 3], top + config.hover_m], frame_yaw, np.pi / 2)
    if not move_to(robot, above, config, on_step):
        return False
    inserted = above.copy()
    inserted[2, 3] = T_base_frame[2, 3] - env.frame_height_m / 2 + env.block_half_size_m + 0.002
    move_to(robot, inserted, config, on_step)
    robot.open_gripper()
    _hold(robot, config.close_steps, on_step)
    return env.success()


def wheel_insertion_expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = GraspExpertConfig(), on_step: Callable[[], None] | None = None
) -> bool:
    """Grasp the ring's wall on the side away from the peg, lift it over the peg, lower it on, release."""
    env = robot.env
    T_base_world = se3.invert(robot.T_world_base())
    ring = se3.transform_points(T_base_world, env.object_pose_world()[:3, 3][None])[0]
    peg_top = se3.transform_points(T_base_world, env.peg_top_world()[None])[0]
    away = (ring - peg_top)[:2] / np.linalg.norm((ring - peg_top)[:2])
    wall_radius = (env.ring_inner_radius_m + env.ring_outer_radius_m) / 2
    grip = ring + np.array([*(away * wall_radius), env.ring_height_m / 4])  # upper half of the wall, clear of the table
    radial_yaw = float(np.arctan2(away[1], away[0]))
    robot.set_gripper(config.wheel_pregrasp_width_m)  # fully open, the inner finger would reach the far wall
    hover = top_down_goal(robot.T_base_tcp(), grip + config.hover_m * UP, radial_yaw, np.pi)
    if not _descend_and_close(robot, hover, grip, config, on_step):
        return False
    clear_height = peg_top[2] + env.ring_height_m + 0.03
    carried = robot.T_base_tcp()
    for target_xy, height in ((grip[:2], clear_height), (peg_top[:2] + away * wall_radius, clear_height)):
        goal = carried.copy()
        goal[:3, 3] = [*target_xy, height]
        if not move_to(robot, goal, config, on_step):
            return False
    lowered = robot.T_base_tcp()
    lowered[2, 3] = peg_top[2] - env.peg_height_m + env.ring_height_m
    move_to(robot, lowered, config, on_step)
    robot.open_gripper()
    _hold(robot, config.close_steps, on_step)
    return env.success()


def camera_goal_to_tcp(robot: RobosuiteIIWA, T_world_cam: np.ndarray) -> np.ndarray:
    """The TCP pose in the base frame that puts the wrist camera at ``T_world_cam``."""
    return se3.invert(robot.T_world_base()) @ T_world_cam @ se3.invert(robot.T_tcp_cam)


def displace_camera(
    robot: RobosuiteIIWA,
    rng: np.random.Generator,
    max_offset_m: float = 0.08,
    max_yaw_rad: float = float(np.deg2rad(15.0)),
    config: GraspExpertConfig = GraspExpertConfig(),
) -> np.ndarray:
    """Put the camera at a random start for localisation: the reference view moved in the camera plane
    by up to ``max_offset_m`` and turned about its axis by up to ``max_yaw_rad``. Returns ``T_ref_cam``."""
    direction = rng.normal(size=2)
    offset = direction / np.linalg.norm(direction) * rng.uniform(0.0, max_offset_m)
    T_ref_start = se3.from_rotvec([0.0, 0.0, rng.uniform(-max_yaw_rad, max_yaw_rad)], [*offset, 0.0])
    goal = camera_goal_to_tcp(robot, robot.env.reference_camera_pose_world() @ T_ref_start)
    move_to(robot, goal, config, None)
    return se3.invert(robot.env.reference_camera_pose_world()) @ robot.env.camera_pose_world()


LOCALISE_EXPERT = GraspExpertConfig(position_tolerance_m=0.0002, yaw_tolerance_rad=float(np.deg2rad(0.1)))


def localise_expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = LOCALISE_EXPERT, on_step: Callable[[], None] | None = None
) -> bool:
    """Move the camera to the localisation world's reference view (to 0.2 mm: it is the demonstration the
    localisation precision is measured against); True if within the success tolerance."""
    move_to(robot, camera_goal_to_tcp(robot, robot.env.reference_camera_pose_world()), config, on_step)
    return robot.env.success()
