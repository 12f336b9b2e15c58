"""The pick_and_stow world: grasp the block and drop it into the box beside it."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.experts import GraspExpertConfig, grasp_and_lift, hold, move_to, top_down_goal
from fcbt.hw.sim.worlds.table_world import TABLE_VARIATIONS
from fcbt.hw.sim.worlds.world import World, register
from fcbt.perception import se3

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA


@functools.cache
def scene() -> type:
    """The world's robosuite environment, ``FcbtPickAndStow`` (robosuite is imported here, on first use)."""
    from robosuite.models.objects.composite import Bin

    from fcbt.hw.sim.worlds.table_scene import TableScene

    class FcbtPickAndStow(TableScene):
        """Grasp the block and drop it into the box beside it."""

        box_size_m = (0.12, 0.12, 0.06)
        block_centre_xy = (0.0, -0.08)
        box_centre_xy = (0.0, 0.12)

        def _objects_and_sampler(self):
            block = self._make_block()
            self.box = Bin(name="box", bin_size=self.box_size_m, transparent_walls=False, use_texture=self.textured)
            return [block, self.box], self._beside(block, self.block_centre_xy, self.box, self.box_centre_xy)

        def stow_target(self):
            return self.box

        def box_pose_world(self) -> np.ndarray:
            """``T_world_box`` (its origin at the centre of its floor)."""
            return self.body_pose_world(self.box)

        def success(self) -> bool:
            """The block lies inside the box's footprint, below its rim."""
            T_box_block = se3.invert(self.box_pose_world()) @ self.object_pose_world()
            inner = np.array(self.box_size_m[:2]) / 2 - self.block_half_size_m
            below_rim = T_box_block[2, 3] < self.box_size_m[2]
            return bool(np.all(np.abs(T_box_block[:2, 3]) < inner) and below_rim)

    return FcbtPickAndStow


def expert(
    robot: RobosuiteIIWA, config: GraspExpertConfig = GraspExpertConfig(), on_step: Callable[[], None] | None = None
) -> bool:
    """Grasp and lift the block, carry it over the box, lower it below the rim's height, release it."""
    T_base_box = se3.invert(robot.T_world_base()) @ robot.env.box_pose_world()
    T_base_block = se3.invert(robot.T_world_base()) @ robot.env.object_pose_world()
    if not grasp_and_lift(robot, config, on_step, fingers_across=T_base_box[:3, 3] - T_base_block[:3, 3]):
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
    hold(robot, config.close_steps, on_step)
    return robot.env.success()


register(
    World(
        name="pick_and_stow",
        description="put the block into the box",
        scene=scene,
        expert=expert,
        variations=TABLE_VARIATIONS,
    )
)
