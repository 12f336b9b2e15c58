"""The wheel_insertion world: grasp a ring (the wheel) and put it over the vertical peg of a stand."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.experts import UP, GraspExpertConfig, descend_and_close, hold, move_to, top_down_goal
from fcbt.hw.sim.worlds.table_world import TABLE_VARIATIONS
from fcbt.hw.sim.worlds.world import World, register
from fcbt.perception import se3

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA


@functools.cache
def scene() -> type:
    """The world's robosuite environment, ``FcbtWheelInsertion`` (robosuite is imported here, on first use)."""
    from robosuite.models.objects.composite import HollowCylinderObject

    from fcbt.hw.sim.worlds.table_scene import HeavyFixture, TableScene, textured_material

    class PegStand(HeavyFixture):
        """A vertical peg on a square base plate."""

        def __init__(
            self, name: str, peg_radius_m: float, peg_height_m: float, base_half_m: float, textured: bool
        ) -> None:
            base_half_height = 0.005
            total_half_height = (2 * base_half_height + peg_height_m) / 2
            geoms = [
                (
                    "box",
                    (0, 0, -total_half_height + base_half_height),
                    (base_half_m, base_half_m, base_half_height),
                    "base",
                ),
                ("cylinder", (0, 0, base_half_height), (peg_radius_m, peg_height_m / 2), "peg"),
            ]
            super().__init__(
                name, geoms, (base_half_m, base_half_m, total_half_height), "SteelBrushed", (0.6, 0.6, 0.6, 1), textured
            )

    class FcbtWheelInsertion(TableScene):
        """Grasp a ring (the wheel) lying on the table and put it over the vertical peg of a stand.

        Success: the ring's centre is within the ring-peg clearance of the peg's axis and the ring rests
        low on the peg (its centre under the peg's top).
        """

        ring_outer_radius_m = 0.035
        ring_inner_radius_m = 0.022
        ring_height_m = 0.02
        peg_radius_m = 0.018
        peg_height_m = 0.06
        stand_half_m = 0.04
        ring_centre_xy = (0.0, -0.09)
        stand_centre_xy = (0.0, 0.10)

        def _objects_and_sampler(self):
            material = textured_material("WoodGreen", "fcbt_wheel") if self.textured else None
            ring = HollowCylinderObject(
                name="wheel",
                outer_radius=self.ring_outer_radius_m,
                inner_radius=self.ring_inner_radius_m,
                height=self.ring_height_m / 2,
                ngeoms=16,
                rgba=None if self.textured else (0.2, 0.6, 0.3, 1),
                material=material,
            )
            self.stand = PegStand("stand", self.peg_radius_m, self.peg_height_m, self.stand_half_m, self.textured)
            return [ring, self.stand], self._beside(ring, self.ring_centre_xy, self.stand, self.stand_centre_xy)

        def stow_target(self):
            return self.stand

        def stand_pose_world(self) -> np.ndarray:
            """``T_world_stand`` (its origin at the middle of base plate and peg together)."""
            return self.body_pose_world(self.stand)

        def peg_top_world(self) -> np.ndarray:
            """Position of the centre of the peg's top face."""
            half_height = (0.01 + self.peg_height_m) / 2
            return self.stand_pose_world()[:3, 3] + np.array([0.0, 0.0, half_height])

        def success(self) -> bool:
            ring = self.object_pose_world()[:3, 3]
            peg_top = self.peg_top_world()
            clearance = self.ring_inner_radius_m - self.peg_radius_m
            around = np.linalg.norm(ring[:2] - peg_top[:2]) < clearance + 0.002
            return bool(around and ring[2] < peg_top[2] - self.ring_height_m / 2)

    return FcbtWheelInsertion


def expert(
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
    if not descend_and_close(robot, hover, grip, config, on_step):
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
    hold(robot, config.close_steps, on_step)
    return env.success()


register(
    World(
        name="wheel_insertion",
        description="put the wheel onto the peg",
        scene=scene,
        expert=expert,
        variations=TABLE_VARIATIONS,
    )
)
