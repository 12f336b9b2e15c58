"""What perturbations read and change in a table scene: a body's extent, its free joint's pose, contacts,
whether the fingers hold it, and the size and colour of the scene's extra boxes (privileged state)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

PENETRATION_TOLERANCE_M = 0.001
BOX_DENSITY_KG_M3 = 1000.0


@dataclass(frozen=True)
class Extent:
    """Where a body is and how big: its origin (world), yaw about the vertical (rad), its half extents in its
    own frame (m), its footprint (the xy corners of its geoms' boxes, from its origin) and the radius of that
    about its origin, and its lowest and highest points (world z)."""

    position: np.ndarray
    yaw_rad: float
    half_size: np.ndarray
    footprint: np.ndarray
    radius_m: float
    bottom_z: float
    top_z: float

    def reach(self, direction_rad: float) -> float:
        """How far the footprint reaches from the origin in a direction on the table (m)."""
        return float((self.footprint @ np.array([np.cos(direction_rad), np.sin(direction_rad)])).max())


def body_id(model, name: str) -> int | None:
    """The id of the body called ``name`` (None: there is none)."""
    index = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
    return None if index < 0 else int(index)


def body_geoms(model, body: int, group: int | None = None) -> np.ndarray:
    """The geoms of the body and every body below it (only those of ``group``, if given)."""
    geoms = np.flatnonzero(model.body_rootid[model.geom_bodyid] == model.body_rootid[body])
    return geoms if group is None else geoms[model.geom_group[geoms] == group]


def _corners(model, data, geoms: np.ndarray) -> np.ndarray:
    """The world corners of the geoms' bounding boxes."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    points = []
    for geom in geoms:
        centre, half = model.geom_aabb[geom, :3], model.geom_aabb[geom, 3:]
        R = data.geom_xmat[geom].reshape(3, 3)
        points.append(data.geom_xpos[geom] + (centre + signs * half) @ R.T)
    return np.concatenate(points)


def extent(model, data, body: int) -> Extent:
    """The body's extent now, from its collision geoms (all its geoms if it has none)."""
    geoms = body_geoms(model, body, 0)
    geoms = geoms if len(geoms) else body_geoms(model, body)
    corners = _corners(model, data, geoms)
    R_world_body = data.xmat[body].reshape(3, 3)
    position = data.xpos[body].copy()
    local = (corners - position) @ R_world_body
    return Extent(
        position=position,
        yaw_rad=float(np.arctan2(R_world_body[1, 0], R_world_body[0, 0])),
        half_size=np.abs(local).max(axis=0),
        footprint=corners[:, :2] - position[:2],
        radius_m=float(np.linalg.norm(corners[:, :2] - position[:2], axis=1).max()),
        bottom_z=float(corners[:, 2].min()),
        top_z=float(corners[:, 2].max()),
    )


def free_joint(model, body: int) -> tuple[int, int]:
    """The qpos and qvel addresses of the body's free joint; ValueError if it has none."""
    joint = int(model.body_jntadr[body])
    if joint < 0 or model.jnt_type[joint] != mujoco.mjtJoint.mjJNT_FREE:
        raise ValueError(f"body {model.body(body).name!r} has no free joint: it cannot be moved")
    return int(model.jnt_qposadr[joint]), int(model.jnt_dofadr[joint])


def set_planar_pose(model, data, body: int, xy: np.ndarray, z: float, yaw_rad: float) -> None:
    """Put the body's origin at (x, y, z), turned to ``yaw_rad`` about the vertical (its roll and pitch kept),
    at rest."""
    qpos, qvel = free_joint(model, body)
    w, x, y, q = data.qpos[qpos + 3 : qpos + 7]
    current = Rotation.from_quat([x, y, q, w])
    now_yaw = float(np.arctan2(current.as_matrix()[1, 0], current.as_matrix()[0, 0]))
    x, y, q, w = (Rotation.from_rotvec([0.0, 0.0, yaw_rad - now_yaw]) * current).as_quat()
    data.qpos[qpos : qpos + 7] = [xy[0], xy[1], z, w, x, y, q]
    data.qvel[qvel : qvel + 6] = 0.0
    mujoco.mj_forward(model, data)


def restore(model, data, qpos: np.ndarray, qvel: np.ndarray) -> None:
    """Put every joint back where it was (positions and velocities saved before a change)."""
    data.qpos[:], data.qvel[:] = qpos, qvel
    mujoco.mj_forward(model, data)


def penetrating(model, data, body: int) -> list[str]:
    """The bodies the body's geoms reach into by more than ``PENETRATION_TOLERANCE_M`` now."""
    geoms = set(body_geoms(model, body).tolist())
    others = []
    for contact in data.contact[: data.ncon]:
        if contact.dist < -PENETRATION_TOLERANCE_M and (contact.geom1 in geoms) != (contact.geom2 in geoms):
            other = contact.geom2 if contact.geom1 in geoms else contact.geom1
            others.append(model.body(model.body_rootid[model.geom_bodyid[other]]).name)
    return sorted(set(others))


def held(env, body: int) -> bool:
    """Whether both fingers of the robot's gripper touch the body."""
    model = env.sim.model._model
    names = [model.geom(geom).name for geom in body_geoms(model, body, 0)]
    return bool(names) and bool(env._check_grasp(gripper=env.robots[0].gripper, object_geoms=names))


def resize_box(model, data, extra, half_size: np.ndarray) -> None:
    """Make one of the scene's extra boxes ``half_size`` (m) big, its mass and inertia those of a solid box
    (and the model's constants that derive from them recomputed; the state is kept)."""
    body = body_id(model, extra.root_body)
    half = np.asarray(half_size, dtype=float)
    for geom in body_geoms(model, body):
        model.geom_size[geom] = half
        model.geom_aabb[geom] = [0.0, 0.0, 0.0, *half]
        model.geom_rbound[geom] = float(np.linalg.norm(half))
    mass = BOX_DENSITY_KG_M3 * 8.0 * float(np.prod(half))
    a, b, c = (2 * half) ** 2
    model.body_mass[body] = mass
    model.body_inertia[body] = mass / 12.0 * np.array([b + c, a + c, a + b])
    qpos, qvel, act = data.qpos.copy(), data.qvel.copy(), data.act.copy()
    mujoco.mj_setConst(model, data)  # the solver's inverse weights follow the new mass (it resets the state)
    data.qpos[:], data.qvel[:], data.act[:] = qpos, qvel, act
    mujoco.mj_forward(model, data)


def colour_like(model, extra, source_body: int) -> None:
    """Give an extra box's visible geoms the look (material and colour) of the body's first visible geom."""
    visible = body_geoms(model, source_body, 1)
    source = visible[0] if len(visible) else body_geoms(model, source_body)[0]
    for geom in body_geoms(model, body_id(model, extra.root_body)):
        model.geom_matid[geom] = model.geom_matid[source]
        model.geom_rgba[geom] = model.geom_rgba[source]


def colour(model, extra, rgba: tuple[float, float, float, float]) -> None:
    """Give an extra box's geoms a plain colour."""
    for geom in body_geoms(model, body_id(model, extra.root_body)):
        model.geom_matid[geom] = -1
        model.geom_rgba[geom] = rgba
