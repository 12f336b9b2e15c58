"""The shape_sorter world: insert the held block into a square opening of a shape sorter."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.experts import GraspExpertConfig, hold, move_to, top_down_goal
from fcbt.hw.sim.worlds.table_world import TABLE_VARIATIONS
from fcbt.hw.sim.worlds.world import World, register
from fcbt.perception import se3

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA


@functools.cache
def scene() -> type:
    """The world's robosuite environment, ``FcbtShapeSorter`` (robosuite is imported here, on first use)."""
    from robosuite.models.objects import MujocoObject
    from robosuite.utils.placement_samplers import SequentialCompositeSampler, UniformRandomSampler
    from scipy.spatial.transform import Rotation

    from fcbt.hw.sim.worlds.table_scene import HeavyFixture, TableScene

    class SorterFrame(HeavyFixture):
        """A square frame of four walls around a square opening (the shape sorter's hole)."""

        def __init__(self, name: str, opening_m: float, outer_m: float, height_m: float, textured: bool) -> None:
            wall = (outer_m - opening_m) / 2
            offset = (opening_m + wall) / 2
            walls = [
                (offset, 0, wall / 2, outer_m / 2),
                (-offset, 0, wall / 2, outer_m / 2),
                (0, offset, opening_m / 2, wall / 2),
                (0, -offset, opening_m / 2, wall / 2),
            ]
            geoms = [("box", (x, y, 0), (hx, hy, height_m / 2), f"wall{i}") for i, (x, y, hx, hy) in enumerate(walls)]
            super().__init__(
                name, geoms, (outer_m / 2, outer_m / 2, height_m / 2), "WoodBlue", (0.2, 0.3, 0.7, 1), textured
            )

    class FcbtShapeSorter(TableScene):
        """Insert the held block into a square opening with ``clearance_m`` of play on each side.

        ``starts_grasped``: the robot backend puts the block between the fingers and closes them after each
        reset (``hold_block_at_grip_site``), so the episode starts with the block grasped. Success: the
        block's centre is inside the opening and below the frame's top.
        """

        clearance_m = 0.002
        frame_outer_m = 0.12
        frame_height_m = 0.03

        def _objects_and_sampler(self):
            block = self._make_block()
            opening = 2 * (self.block_half_size_m + self.clearance_m)
            self.frame = SorterFrame("sorter", opening, self.frame_outer_m, self.frame_height_m, self.textured)
            return [block, self.frame], self._sorter_sampler(block)

        def _sorter_sampler(self, block) -> SequentialCompositeSampler:
            sampler = SequentialCompositeSampler(name="ObjectSampler")
            sampler.append_sampler(self._sampler("SorterSampler", self.frame, (0.0, 0.0)))
            parking = UniformRandomSampler(
                name="BlockSampler",
                mujoco_objects=block,
                x_range=[0.2, 0.2],
                y_range=[0.25, 0.25],
                rotation=0.0,
                ensure_object_boundary_in_range=False,
                reference_pos=self.table_offset,
                z_offset=0.001,
                rng=self.rng,
            )
            sampler.append_sampler(parking)
            return sampler

        starts_grasped = True

        def hold_block_at_grip_site(self) -> None:
            """Put the block at the grip site (between the fingers), at rest; the robot then closes on it."""
            site = self.robots[0].eef_site_id["right"]
            x, y, z, w = Rotation.from_matrix(self.sim.data.site_xmat[site].reshape(3, 3)).as_quat()
            joint = self.cube.joints[0]
            self.sim.data.set_joint_qpos(joint, np.concatenate([self.sim.data.site_xpos[site], [w, x, y, z]]))
            self.sim.data.set_joint_qvel(joint, np.zeros(6))
            self.sim.forward()

        def frame_pose_world(self) -> np.ndarray:
            return self.body_pose_world(self.frame)

        def stow_target(self) -> MujocoObject:
            return self.frame

        def first_viewed(self) -> MujocoObject:
            return self.frame

        def success(self) -> bool:
            T_frame_block = se3.invert(self.frame_pose_world()) @ self.object_pose_world()
            inside = np.all(np.abs(T_frame_block[:2, 3]) < self.clearance_m + 0.002)
            below_top = T_frame_block[2, 3] < self.frame_height_m / 2 - self.block_half_size_m + 0.005
            return bool(inside and below_top)

    return FcbtShapeSorter


def expert(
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
    hold(robot, config.close_steps, on_step)
    return env.success()


register(
    World(
        name="shape_sorter",
        description="insert the block into the shape sorter",
        scene=scene,
        expert=expert,
        variations=TABLE_VARIATIONS,
    )
)
