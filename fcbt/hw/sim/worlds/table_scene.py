"""The robosuite scene every built-in world builds on: Lift's table, robot and controller with fcbt's textures,
randomisation (a ``TableWorld``), lighting, colour and size variation; and heavy fixtures built from geoms.

Importing it imports robosuite: world modules import it where they make their scene.
"""

from __future__ import annotations

from xml.etree import ElementTree

import numpy as np
from robosuite.environments.manipulation.lift import Lift
from robosuite.models.arenas import TableArena
from robosuite.models.objects import BoxObject, CompositeObject, MujocoObject
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.mjcf_utils import CustomMaterial, add_to_dict
from robosuite.utils.placement_samplers import SequentialCompositeSampler, UniformRandomSampler
from scipy.spatial.transform import Rotation

from fcbt.hw.sim.worlds.table_world import TableWorld
from fcbt.perception import se3


def textured_material(texture: str, name: str, texrepeat: str = "1 1", kind: str = "cube") -> CustomMaterial:
    """One of robosuite's textures as a material named after ``name``."""
    return CustomMaterial(
        texture=texture,
        tex_name=f"{name}_tex",
        mat_name=f"{name}_mat",
        tex_attrib={"type": kind},
        mat_attrib={"texrepeat": texrepeat, "specular": "0.1", "shininess": "0.1"},
    )


def pose_from_body(sim, body_id: int) -> np.ndarray:
    """``T_world_body`` of a MuJoCo body now."""
    w, x, y, z = sim.data.body_xquat[body_id]
    return se3.from_quat_xyzw([x, y, z, w], sim.data.body_xpos[body_id])


class TableScene(Lift):
    """Lift's table, robot and controller, with fcbt's objects, textures, randomisation and lighting.

    ``self.cube`` is the object to manipulate (Lift's references and observables follow it), the first of
    ``self.objects`` (the world's own objects); the world's ``extras`` are free boxes beside them, placed by
    no sampler (``extra``).
    """

    block_half_size_m = 0.0125

    def __init__(self, *args, world: TableWorld = TableWorld(), **kwargs) -> None:
        self.world = world
        super().__init__(*args, **kwargs)

    @property
    def textured(self) -> bool:
        return self.world.texture == "textured"

    def _make_block(self) -> BoxObject:
        half = self.block_half_size_m
        return BoxObject(
            name="cube",
            size_min=[half, half, half],
            size_max=[half, half, half],
            rgba=[0.8, 0.2, 0.2, 1],
            material=textured_material("WoodRed", "fcbt_block") if self.textured else None,
            rng=self.rng,
        )

    def _sampler(self, name: str, objects, centre_xy: tuple[float, float]) -> UniformRandomSampler:
        world = self.world
        return UniformRandomSampler(
            name=name,
            mujoco_objects=objects,
            x_range=[centre_xy[0] - world.position_range_m, centre_xy[0] + world.position_range_m],
            y_range=[centre_xy[1] - world.position_range_m, centre_xy[1] + world.position_range_m],
            rotation=(-world.yaw_range_rad, world.yaw_range_rad),
            rotation_axis="z",
            ensure_object_boundary_in_range=False,
            ensure_valid_placement=True,
            reference_pos=self.table_offset,
            z_offset=0.001,
            rng=self.rng,
        )

    def _objects_and_sampler(self) -> tuple[list, object]:
        """The world's objects (the manipulated one first, as ``self.cube``) and their placement sampler."""
        raise NotImplementedError

    def _load_model(self) -> None:
        super(Lift, self)._load_model()
        robot = self.robots[0]
        robot.robot_model.set_base_xpos(robot.robot_model.base_xpos_offset["table"](self.table_full_size[0]))
        arena = TableArena(
            table_full_size=self.table_full_size, table_friction=self.table_friction, table_offset=self.table_offset
        )
        arena.set_origin([0, 0, 0])
        if self.textured:
            table = textured_material("WoodLight", "fcbt_table", texrepeat="2 2", kind="2d")
            arena.asset.append(ElementTree.Element("texture", attrib=table.tex_attrib))
            arena.asset.append(ElementTree.Element("material", attrib=table.mat_attrib))
            arena.table_visual.set("material", table.name)
        objects, self.placement_initializer = self._objects_and_sampler()
        self.cube = objects[0]
        self.objects = list(objects)
        self.extras = {name: self._make_extra(name) for name in self.world.extras}
        self.model = ManipulationTask(
            mujoco_arena=arena,
            mujoco_robots=[r.robot_model for r in self.robots],
            mujoco_objects=[*objects, *self.extras.values()],
        )

    def _make_extra(self, name: str) -> BoxObject:
        """One of the world's extra boxes: a small grey cube until something sizes and colours it."""
        half = self.block_half_size_m
        return BoxObject(name=name, size_min=[half] * 3, size_max=[half] * 3, rgba=[0.5, 0.5, 0.5, 1], rng=self.rng)

    def extra(self, name: str) -> MujocoObject:
        """The extra box of that name (``TableWorld.extras``)."""
        return self.extras[name]

    def park_extra(self, name: str) -> None:
        """Stand an extra box on the floor beside the table, out of the way (each at its own spot)."""
        extra = self.extras[name]
        geom = self.sim.model.geom_name2id(extra.contact_geoms[0])
        half_height = float(self.sim.model.geom_size[geom, 2])
        index = list(self.extras).index(name)
        self.sim.data.set_joint_qpos(
            extra.joints[0], np.array([0.0, 1.5 + 0.3 * index, half_height, 1.0, 0.0, 0.0, 0.0])
        )
        self.sim.data.set_joint_qvel(extra.joints[0], np.zeros(6))
        self.sim.forward()

    def _setup_references(self) -> None:
        super()._setup_references()
        model = self.sim.model._model
        if getattr(self, "_appearance_of", None) is model:
            return  # robosuite re-runs this on every reset: keep the untinted, unscaled originals
        self._appearance_of = model
        self._light_diffuse = model.light_diffuse.copy()
        root = self.cube_body_id
        self._object_geoms = np.flatnonzero(model.body_rootid[model.geom_bodyid] == model.body_rootid[root])
        self._object_materials = np.unique(model.geom_matid[self._object_geoms])
        self._object_materials = self._object_materials[self._object_materials >= 0]
        self._geom_rgba = model.geom_rgba[self._object_geoms].copy()
        self._mat_rgba = model.mat_rgba[self._object_materials].copy()
        self._geom_size = model.geom_size[self._object_geoms].copy()
        self._geom_pos = model.geom_pos[self._object_geoms].copy()
        self._geom_rbound = model.geom_rbound[self._object_geoms].copy()

    def _reset_internal(self) -> None:
        super()._reset_internal()
        scale = 1.0
        if self.world.light_range > 0:
            scale = self.rng.uniform(1 - self.world.light_range, 1 + self.world.light_range)
        self.sim.model.light_diffuse[:] = np.clip(self._light_diffuse * scale, 0.0, 1.0)
        tint = np.ones(3)
        if self.world.colour_range > 0:
            tint = self.rng.uniform(1 - self.world.colour_range, 1 + self.world.colour_range, size=3)
        model = self.sim.model._model
        model.geom_rgba[self._object_geoms, :3] = np.clip(self._geom_rgba[:, :3] * tint, 0.0, 1.0)
        model.mat_rgba[self._object_materials, :3] = np.clip(self._mat_rgba[:, :3] * tint, 0.0, 1.0)
        size = 1.0
        if self.world.size_range > 0:
            size = self.rng.uniform(1 - self.world.size_range, 1 + self.world.size_range)
        model.geom_size[self._object_geoms] = self._geom_size * size
        model.geom_pos[self._object_geoms] = self._geom_pos * size
        model.geom_rbound[self._object_geoms] = self._geom_rbound * size
        if size != 1.0:
            self._set_down_scaled_object(size)
        if any(self.world.offset):
            self._displace(self.first_viewed(), self.world.offset)
        for name in self.extras:
            self.park_extra(name)

    def first_viewed(self) -> MujocoObject:
        """The object the task's first view is on (``TableWorld.offset`` moves it)."""
        return self.cube

    def stow_target(self) -> MujocoObject | None:
        """The fixture the carried object is taken to (None: the task has none, it only lifts or looks)."""
        return None

    def _displace(self, mujoco_object: MujocoObject, offset: tuple[float, float, float]) -> None:
        """Move an object along the table by (x, y) and turn it about the vertical by yaw."""
        joint = mujoco_object.joints[0]
        qpos = self.sim.data.get_joint_qpos(joint).copy()
        w, x, y, z = qpos[3:7]
        turned = Rotation.from_rotvec([0.0, 0.0, offset[2]]) * Rotation.from_quat([x, y, z, w])
        x, y, z, w = turned.as_quat()
        qpos[:2] += offset[:2]
        qpos[3:7] = [w, x, y, z]
        self.sim.data.set_joint_qpos(joint, qpos)
        self.sim.forward()

    def _set_down_scaled_object(self, size: float) -> None:
        """Raise or lower the scaled manipulated object so that it rests on the table as before."""
        joint = self.cube.joints[0]
        qpos = self.sim.data.get_joint_qpos(joint).copy()
        bottom = float((self._geom_pos[:, 2] - self._geom_size[:, 2]).min())  # below the body origin
        qpos[2] += bottom * (1.0 - size)
        self.sim.data.set_joint_qpos(joint, qpos)
        self.sim.forward()

    def _beside(
        self, first, first_xy: tuple[float, float], second, second_xy: tuple[float, float]
    ) -> SequentialCompositeSampler:
        """A sampler that places two objects, each randomised about its own nominal spot."""
        sampler = SequentialCompositeSampler(name="ObjectSampler")
        sampler.append_sampler(self._sampler(f"{first.name}_sampler", first, first_xy))
        sampler.append_sampler(self._sampler(f"{second.name}_sampler", second, second_xy))
        return sampler

    def body_pose_world(self, mujoco_object: MujocoObject) -> np.ndarray:
        """``T_world_object`` of any of the world's objects (privileged state)."""
        return pose_from_body(self.sim, self.sim.model.body_name2id(mujoco_object.root_body))

    def object_pose_world(self) -> np.ndarray:
        """``T_world_object`` of the manipulated object now (privileged state, for experts and checks)."""
        return pose_from_body(self.sim, self.cube_body_id)

    def localisation_error(self) -> tuple[float, float] | None:
        """The camera's (rotation rad, translation m) from the world's reference view; None: it has none."""
        return None

    def success(self) -> bool:
        raise NotImplementedError


class HeavyFixture(CompositeObject):
    """A rigid body built from box/cylinder geoms, heavy enough to stay put when pushed, textured or plain."""

    def __init__(
        self,
        name: str,
        geoms: list[tuple[str, tuple, tuple, str]],
        total_half_size: tuple[float, float, float],
        texture: str,
        rgba: tuple[float, float, float, float],
        textured: bool,
    ) -> None:
        """geoms: (type, location relative to the centre, half sizes, name) of each part."""
        self._name = name
        material = textured_material(texture, f"fcbt_{name}") if textured else None
        args: dict = {}
        for geom_type, location, size, geom_name in geoms:
            add_to_dict(
                dic=args,
                geom_types=geom_type,
                geom_locations=location,
                geom_quats=(1, 0, 0, 0),
                geom_sizes=size,
                geom_names=geom_name,
                geom_rgbas=None if textured else rgba,
                geom_materials=None if material is None else material.name,
                geom_frictions=None,
            )
        args.update(
            total_size=total_half_size, name=name, locations_relative_to_center=True, obj_types="all", density=20000.0
        )
        super().__init__(**args)
        if material is not None:
            self.append_material(material)
