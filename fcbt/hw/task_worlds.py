"""robosuite task worlds for the paper's experiments, with textures a wrist camera's optical flow can use.

Importing this module registers the environments with robosuite (by class name), so that
``RobosuiteConfig(env_name="FcbtGrasp", env_options=(("world", GraspWorld(...)),))`` builds one.

- ``FcbtGrasp``: lift a ~25 mm block off the table. Block position and yaw are randomised per seed
  (default +-4 cm, +-20 deg); the table and block are textured (robosuite's wood textures) or, with
  ``texture="plain"``, flat-coloured, to measure against.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np
from robosuite.environments.manipulation.lift import Lift
from robosuite.models.arenas import TableArena
from robosuite.models.objects import BoxObject
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.mjcf_utils import CustomMaterial
from robosuite.utils.placement_samplers import UniformRandomSampler


@dataclass(frozen=True)
class GraspWorld:
    """The grasp world's randomisation and appearance.

    position_range_m, yaw_range_rad: the block is placed uniformly within +-these of the table centre
    and of yaw 0; block_half_size_m: half the block's edge; texture: "textured" or "plain".
    """

    position_range_m: float = 0.04
    yaw_range_rad: float = float(np.deg2rad(20.0))
    block_half_size_m: float = 0.0125
    texture: str = "textured"

    def __post_init__(self) -> None:
        if self.texture not in ("textured", "plain"):
            raise ValueError(f"grasp world texture must be 'textured' or 'plain', got {self.texture!r}")


def _material(texture: str, name: str, texrepeat: str = "1 1", kind: str = "cube") -> CustomMaterial:
    return CustomMaterial(
        texture=texture,
        tex_name=f"{name}_tex",
        mat_name=f"{name}_mat",
        tex_attrib={"type": kind},
        mat_attrib={"texrepeat": texrepeat, "specular": "0.1", "shininess": "0.1"},
    )


class FcbtGrasp(Lift):
    """robosuite's Lift with a small textured block, a textured table and seeded pose randomisation."""

    def __init__(self, *args, world: GraspWorld = GraspWorld(), **kwargs) -> None:
        self.world = world
        super().__init__(*args, **kwargs)

    def _load_model(self) -> None:
        super(Lift, self)._load_model()
        robot = self.robots[0]
        robot.robot_model.set_base_xpos(robot.robot_model.base_xpos_offset["table"](self.table_full_size[0]))
        arena = TableArena(
            table_full_size=self.table_full_size, table_friction=self.table_friction, table_offset=self.table_offset
        )
        arena.set_origin([0, 0, 0])
        world = self.world
        textured = world.texture == "textured"
        if textured:
            table = _material("WoodLight", "fcbt_table", texrepeat="2 2", kind="2d")
            arena.asset.append(ElementTree.Element("texture", attrib=table.tex_attrib))
            arena.asset.append(ElementTree.Element("material", attrib=table.mat_attrib))
            arena.table_visual.set("material", table.name)
        half = world.block_half_size_m
        self.cube = BoxObject(
            name="cube",
            size_min=[half, half, half],
            size_max=[half, half, half],
            rgba=[0.8, 0.2, 0.2, 1],
            material=_material("WoodRed", "fcbt_block") if textured else None,
            rng=self.rng,
        )
        self.placement_initializer = UniformRandomSampler(
            name="ObjectSampler",
            mujoco_objects=self.cube,
            x_range=[-world.position_range_m, world.position_range_m],
            y_range=[-world.position_range_m, world.position_range_m],
            rotation=(-world.yaw_range_rad, world.yaw_range_rad),
            rotation_axis="z",
            ensure_object_boundary_in_range=False,
            ensure_valid_placement=True,
            reference_pos=self.table_offset,
            z_offset=0.001,
            rng=self.rng,
        )
        self.model = ManipulationTask(
            mujoco_arena=arena, mujoco_robots=[r.robot_model for r in self.robots], mujoco_objects=self.cube
        )

    def block_pose_world(self) -> np.ndarray:
        """``T_world_block`` now (privileged simulator state, for experts and success checks)."""
        from fcbt.perception import se3

        w, x, y, z = self.sim.data.body_xquat[self.cube_body_id]
        return se3.from_quat_xyzw([x, y, z, w], self.sim.data.body_xpos[self.cube_body_id])

    def success(self) -> bool:
        """The block is at least 4 cm above the table."""
        return bool(self._check_success())
