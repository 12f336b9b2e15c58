"""robosuite task worlds for the paper's experiments, with textures a wrist camera's optical flow can use.

Importing this module registers the environments with robosuite (by class name), so that
``RobosuiteConfig(env_name="FcbtGrasp", env_options=(("world", TableWorld(...)),))`` builds one.
Every world randomises its objects' poses per seed (default +-4 cm, +-20 deg), can change the
lighting per seed, and is textured (robosuite's wood textures) or, with ``texture="plain"``,
flat-coloured, to measure against.

- ``FcbtGrasp``: lift a ~25 mm block off the table.
- ``FcbtPickAndStow``: grasp the block and drop it into a box.
- ``FcbtShapeSorter``: insert the held block into a tight square opening (the episode starts with
  the block grasped, as in the paper).
- ``FcbtWheelInsertion``: grasp a wheel-like ring and put it onto a vertical peg.
- ``FcbtLocalise``: a textured plate; bring the wrist camera back to a reference pose above it.
"""

from __future__ import annotations

from dataclasses import dataclass
from xml.etree import ElementTree

import numpy as np
from robosuite.environments.manipulation.lift import Lift
from robosuite.models.arenas import TableArena
from robosuite.models.objects import BoxObject, CompositeObject, MujocoObject
from robosuite.models.objects.composite import Bin, HollowCylinderObject
from robosuite.models.tasks import ManipulationTask
from robosuite.utils.mjcf_utils import CustomMaterial, add_to_dict
from robosuite.utils.placement_samplers import SequentialCompositeSampler, UniformRandomSampler
from scipy.spatial.transform import Rotation

from fcbt.perception import se3

TEXTURES = ("textured", "plain")


@dataclass(frozen=True)
class TableWorld:
    """Randomisation and appearance of a table-top world.

    position_range_m, yaw_range_rad: each object is placed uniformly within +-these of its nominal
    spot and yaw; light_range: each reset scales the lights' brightness by a factor drawn from
    [1 - light_range, 1 + light_range] (0: fixed lighting); colour_range: each reset tints every
    geom of the manipulated object by per-channel factors drawn likewise (0: fixed colour);
    size_range: each reset scales the manipulated object (its geoms' sizes and offsets) by a factor
    drawn likewise, and sets it down on the table (0: fixed size); texture: "textured" or "plain";
    offset: (x m, y m, yaw rad) added to the placement of the object the task's first view is on (the
    manipulated object, or the fixture where the episode starts holding it), e.g. to record demos at
    spread placements.
    """

    position_range_m: float = 0.04
    yaw_range_rad: float = float(np.deg2rad(20.0))
    light_range: float = 0.0
    colour_range: float = 0.0
    size_range: float = 0.0
    texture: str = "textured"
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if len(self.offset) != 3 or not np.all(np.isfinite(self.offset)):
            raise ValueError(f"offset must be three finite numbers (x m, y m, yaw rad), got {self.offset}")
        if self.texture not in TEXTURES:
            raise ValueError(f"world texture must be one of {TEXTURES}, got {self.texture!r}")
        for name in ("light_range", "colour_range", "size_range"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ValueError(f"{name} must be in [0, 1), got {getattr(self, name)}")


def _material(texture: str, name: str, texrepeat: str = "1 1", kind: str = "cube") -> CustomMaterial:
    return CustomMaterial(
        texture=texture,
        tex_name=f"{name}_tex",
        mat_name=f"{name}_mat",
        tex_attrib={"type": kind},
        mat_attrib={"texrepeat": texrepeat, "specular": "0.1", "shininess": "0.1"},
    )


def _pose_from_body(sim, body_id: int) -> np.ndarray:
    w, x, y, z = sim.data.body_xquat[body_id]
    return se3.from_quat_xyzw([x, y, z, w], sim.data.body_xpos[body_id])


class _FcbtTableWorld(Lift):
    """Lift's table, robot and controller, with fcbt's objects, textures, randomisation and lighting.

    ``self.cube`` is the object to manipulate (Lift's references and observables follow it).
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
            material=_material("WoodRed", "fcbt_block") if self.textured else None,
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
            table = _material("WoodLight", "fcbt_table", texrepeat="2 2", kind="2d")
            arena.asset.append(ElementTree.Element("texture", attrib=table.tex_attrib))
            arena.asset.append(ElementTree.Element("material", attrib=table.mat_attrib))
            arena.table_visual.set("material", table.name)
        objects, self.placement_initializer = self._objects_and_sampler()
        self.cube = objects[0]
        self.model = ManipulationTask(
            mujoco_arena=arena, mujoco_robots=[r.robot_model for r in self.robots], mujoco_objects=objects
        )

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

    def first_viewed(self) -> MujocoObject:
        """The object the task's first view is on (``TableWorld.offset`` moves it)."""
        return self.cube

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
        return _pose_from_body(self.sim, self.sim.model.body_name2id(mujoco_object.root_body))

    def object_pose_world(self) -> np.ndarray:
        """``T_world_object`` of the manipulated object now (privileged state, for experts and checks)."""
        return _pose_from_body(self.sim, self.cube_body_id)

    def localisation_error(self) -> tuple[float, float] | None:
        """The camera's (rotation rad, translation m) from the world's reference view; None: it has none."""
        return None

    def success(self) -> bool:
        raise NotImplementedError


class FcbtGrasp(_FcbtTableWorld):
    """Lift a ~25 mm block at least 4 cm off the table."""

    def _objects_and_sampler(self):
        block = self._make_block()
        return [block], self._sampler("ObjectSampler", block, (0.0, 0.0))

    def success(self) -> bool:
        return bool(self._check_success())


class FcbtPickAndStow(_FcbtTableWorld):
    """Grasp the block and drop it into the box beside it."""

    box_size_m = (0.12, 0.12, 0.06)
    block_centre_xy = (0.0, -0.08)
    box_centre_xy = (0.0, 0.12)

    def _objects_and_sampler(self):
        block = self._make_block()
        self.box = Bin(name="box", bin_size=self.box_size_m, transparent_walls=False, use_texture=self.textured)
        return [block, self.box], self._beside(block, self.block_centre_xy, self.box, self.box_centre_xy)

    def box_pose_world(self) -> np.ndarray:
        """``T_world_box`` (its origin at the centre of its floor)."""
        return self.body_pose_world(self.box)

    def success(self) -> bool:
        """The block lies inside the box's footprint, below its rim."""
        T_box_block = se3.invert(self.box_pose_world()) @ self.object_pose_world()
        inner = np.array(self.box_size_m[:2]) / 2 - self.block_half_size_m
        below_rim = T_box_block[2, 3] < self.box_size_m[2]
        return bool(np.all(np.abs(T_box_block[:2, 3]) < inner) and below_rim)


class _HeavyFixture(CompositeObject):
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
        material = _material(texture, f"fcbt_{name}") if textured else None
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


class SorterFrame(_HeavyFixture):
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


class FcbtShapeSorter(_FcbtTableWorld):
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

    def first_viewed(self) -> MujocoObject:
        return self.frame

    def success(self) -> bool:
        T_frame_block = se3.invert(self.frame_pose_world()) @ self.object_pose_world()
        inside = np.all(np.abs(T_frame_block[:2, 3]) < self.clearance_m + 0.002)
        below_top = T_frame_block[2, 3] < self.frame_height_m / 2 - self.block_half_size_m + 0.005
        return bool(inside and below_top)


class PegStand(_HeavyFixture):
    """A vertical peg on a square base plate."""

    def __init__(self, name: str, peg_radius_m: float, peg_height_m: float, base_half_m: float, textured: bool) -> None:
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


class FcbtWheelInsertion(_FcbtTableWorld):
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
        material = _material("WoodGreen", "fcbt_wheel") if self.textured else None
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


class FcbtLocalise(_FcbtTableWorld):
    """A textured plate (like the paper's engine control unit); bring the camera back to a reference pose.

    The reference is the wrist camera looking straight down at the plate's centre from
    ``reference_height_m``, yawed with the plate. Episodes start the camera displaced from it in the
    camera plane (see ``fcbt.hw.sim.experts.displace_camera``); success is being back within
    ``success_translation_m`` and ``success_rotation_rad``.
    """

    plate_half_size_m = (0.07, 0.05, 0.006)
    reference_height_m = 0.25
    success_translation_m = 0.002
    success_rotation_rad = float(np.deg2rad(1.0))

    def _objects_and_sampler(self):
        plate = BoxObject(
            name="plate",
            size_min=list(self.plate_half_size_m),
            size_max=list(self.plate_half_size_m),
            rgba=[0.2, 0.5, 0.3, 1],
            material=_material("WoodTiles", "fcbt_plate") if self.textured else None,
            rng=self.rng,
        )
        return [plate], self._sampler("ObjectSampler", plate, (0.0, 0.0))

    def reference_camera_pose_world(self) -> np.ndarray:
        """``T_world_cam`` of the reference view (OpenCV camera axes: z down onto the plate)."""
        T_world_plate = self.object_pose_world()
        R_down = np.diag([1.0, -1.0, -1.0])
        position = T_world_plate[:3, 3] + np.array([0.0, 0.0, self.plate_half_size_m[2] + self.reference_height_m])
        return se3.make_transform(T_world_plate[:3, :3] @ R_down, position)

    def camera_pose_world(self) -> np.ndarray:
        """``T_world_cam`` of the wrist camera now (OpenCV axes)."""
        camera_id = self.sim.model.camera_name2id("robot0_eye_in_hand")
        T_world_mjcam = se3.make_transform(
            self.sim.data.cam_xmat[camera_id].reshape(3, 3), self.sim.data.cam_xpos[camera_id]
        )
        return T_world_mjcam @ np.diag([1.0, -1.0, -1.0, 1.0])

    def localisation_error(self) -> tuple[float, float]:
        """(rotation rad, translation m) of the camera from the reference view."""
        return se3.relative_error(self.camera_pose_world(), self.reference_camera_pose_world())

    def success(self) -> bool:
        rotation, translation = self.localisation_error()
        return bool(translation < self.success_translation_m and rotation < self.success_rotation_rad)
