"""Ground-truth RGB-D pairs rendered with MuJoCo: a textured table-top scene seen from two camera poses.

Used by the FrameAlign tests and benchmark. The demo and live cameras look down on a table with
textured blocks; between the two views the camera moves and, optionally, the target block moves on
the table too (so the background disagrees with the target, as in FlowControl). The ground truth
``T_live_demo`` maps target-object points from the demo camera frame into the live camera frame.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from fcbt.perception.mujoco_rgbd import MujocoRGBDCamera
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.textures import colour_texture, png_bytes

# MuJoCo cameras look along -z with y up; OpenCV cameras look along +z with y down.
T_MJCAM_CVCAM = np.diag([1.0, -1.0, -1.0, 1.0])

TEXTURE_CONTRAST = {"rich": 1.0, "weak": 0.2, "plain": 0.0}


@dataclass(frozen=True)
class SceneConfig:
    """Scene and rendering settings.

    texture: "rich" (strong procedural texture), "weak" (the same patterns at 20 % contrast) or
        "plain" (flat colours: only object outlines and shading to go by).
    n_blocks: blocks on the table; block 0 is the target whose mask is returned.
    """

    width: int = 320
    height: int = 240
    fovy_deg: float = 75.0
    texture: str = "rich"
    n_blocks: int = 4
    seed: int = 0

    def __post_init__(self) -> None:
        if self.texture not in TEXTURE_CONTRAST:
            raise ValueError(f"texture must be one of {sorted(TEXTURE_CONTRAST)}, got {self.texture!r}")
        if self.n_blocks < 1:
            raise ValueError("a scene needs at least one block")


@dataclass(frozen=True)
class PairMotion:
    """Ranges of a sampled pair's relative motion: camera rotation and translation, and target-object motion."""

    rotation_max_deg: float = 10.0
    tilt_max_deg: float = 10.0
    translation_max_m: float = 0.05
    object_shift_max_m: float = 0.0
    object_yaw_max_deg: float = 0.0
    min_overlap: float = 0.35


@dataclass(frozen=True)
class GroundTruthPair:
    """A demo frame with its target mask, a live frame, and the true ``T_live_demo``."""

    demo: RGBDFrame
    demo_mask: np.ndarray
    live: RGBDFrame
    T_live_demo: np.ndarray
    overlap: float
    median_flow_px: float


def _block_xml(index: int, size: np.ndarray) -> str:
    half = " ".join(f"{s / 2:.4f}" for s in size)
    return (
        f'<body name="block{index}" pos="0 0 {size[2] / 2:.4f}">'
        f'<geom name="block{index}" type="box" size="{half}" material="block{index}"/></body>'
    )


def _scene_xml(config: SceneConfig, block_sizes: np.ndarray) -> str:
    blocks = "".join(_block_xml(i, s) for i, s in enumerate(block_sizes))
    textures = "".join(
        f'<texture name="block{i}" type="cube" file="block{i}.png"/>'
        f'<material name="block{i}" texture="block{i}" specular="0.05" shininess="0.1"/>'
        for i in range(len(block_sizes))
    )
    return f"""
<mujoco model="fcbt_textured_scene">
  <visual>
    <global offwidth="{config.width}" offheight="{config.height}" fovy="{config.fovy_deg}"/>
    <quality shadowsize="1024" offsamples="0"/>
    <headlight ambient="0.45 0.45 0.45" diffuse="0.15 0.15 0.15" specular="0 0 0"/>
    <map znear="0.01" zfar="20"/>
  </visual>
  <asset>
    <texture name="table" type="2d" file="table.png"/>
    <material name="table" texture="table" texrepeat="1 1" specular="0.02" shininess="0.1"/>
    {textures}
  </asset>
  <worldbody>
    <light directional="true" pos="0.3 0.2 2" dir="-0.2 -0.1 -1" diffuse="0.55 0.55 0.55" castshadow="true"/>
    <geom name="table" type="plane" size="1.0 1.0 0.01" material="table"/>
    {blocks}
    <camera name="view" pos="0 0 0.5" fovy="{config.fovy_deg}"/>
  </worldbody>
</mujoco>
"""


class TexturedScene:
    """A MuJoCo table-top scene with procedurally textured blocks, rendered offscreen to RGB-D."""

    def __init__(self, config: SceneConfig = SceneConfig()) -> None:
        os.environ.setdefault("MUJOCO_GL", "egl")
        import mujoco

        self._mujoco = mujoco
        self.config = config
        rng = np.random.default_rng(config.seed)
        contrast = TEXTURE_CONTRAST[config.texture]
        block_sizes = np.column_stack(
            [
                rng.uniform(0.04, 0.08, config.n_blocks),
                rng.uniform(0.04, 0.08, config.n_blocks),
                rng.uniform(0.025, 0.06, config.n_blocks),
            ]
        )
        assets = {"table.png": png_bytes(colour_texture(rng, 2048, contrast, marks=700, mark_size=24))}
        for i in range(config.n_blocks):
            assets[f"block{i}.png"] = png_bytes(colour_texture(rng, 256, contrast, marks=25))
        self.model = mujoco.MjModel.from_xml_string(_scene_xml(config, block_sizes), assets)
        self.data = mujoco.MjData(self.model)
        self.block_sizes = block_sizes
        self.camera = CameraModel.from_fov(np.deg2rad(config.fovy_deg), config.width, config.height)
        self._camera = MujocoRGBDCamera(self.model, config.width, config.height)
        self._camera_id = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_CAMERA, "view")
        self._block_body_ids = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, f"block{i}") for i in range(config.n_blocks)
        ]
        block_geom_ids = [
            mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_GEOM, f"block{i}") for i in range(config.n_blocks)
        ]
        self._block_lookup = np.full(self.model.ngeom + 1, -1, dtype=np.int16)  # geom id (-1 last) -> block index
        self._block_lookup[block_geom_ids] = np.arange(config.n_blocks)
        self.place_blocks(rng)

    def close(self) -> None:
        """Free the renderer's GL context."""
        self._camera.close()

    def __enter__(self) -> TexturedScene:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def place_blocks(self, rng: np.random.Generator) -> None:
        """Scatter the blocks at random, non-overlapping spots; the target block sits near the origin."""
        placed: list[np.ndarray] = []
        for i in range(self.config.n_blocks):
            for _ in range(200):
                xy = rng.uniform(-0.03, 0.03, 2) if i == 0 else rng.uniform(-0.2, 0.2, 2)
                if all(np.linalg.norm(xy - other) > 0.11 for other in placed):
                    break
            placed.append(xy)
            T_world_block = se3.from_rotvec([0, 0, rng.uniform(-np.pi, np.pi)], [*xy, self.block_sizes[i, 2] / 2])
            self.set_block_pose(i, T_world_block)

    def block_pose(self, index: int) -> np.ndarray:
        """``T_world_block`` of a block."""
        body = self._block_body_ids[index]
        w, x, y, z = self.model.body_quat[body]
        return se3.from_quat_xyzw([x, y, z, w], self.model.body_pos[body])

    def set_block_pose(self, index: int, T_world_block: np.ndarray) -> None:
        """Move a block to ``T_world_block``."""
        body = self._block_body_ids[index]
        x, y, z, w = se3.to_quat_xyzw(T_world_block)
        self.model.body_pos[body] = T_world_block[:3, 3]
        self.model.body_quat[body] = [w, x, y, z]

    def render(self, T_world_cam: np.ndarray) -> tuple[RGBDFrame, np.ndarray]:
        """The RGB-D frame seen from an OpenCV-convention camera pose, and its HxW block-index map (-1 = none)."""
        mujoco = self._mujoco
        T_world_mjcam = T_world_cam @ T_MJCAM_CVCAM
        x, y, z, w = se3.to_quat_xyzw(T_world_mjcam)
        self.model.cam_pos[self._camera_id] = T_world_mjcam[:3, 3]
        self.model.cam_quat[self._camera_id] = [w, x, y, z]
        mujoco.mj_forward(self.model, self.data)
        rgb, depth = self._camera.rgbd(self.data, self._camera_id)
        block_index = self._block_lookup[self._camera.segmentation(self.data, self._camera_id)]
        return RGBDFrame(rgb=rgb, depth=depth, camera=self.camera), block_index


def look_down_pose(
    rng: np.random.Generator, target_xy: np.ndarray, height_range=(0.3, 0.45), tilt_deg=8.0
) -> np.ndarray:
    """A camera pose ``T_world_cam`` above a point, looking down with a random yaw and a small tilt."""
    R_down = np.diag([1.0, -1.0, -1.0])
    yaw = se3.from_rotvec([0, 0, rng.uniform(-np.pi, np.pi)])[:3, :3]
    tilt_axis = np.append(rng.normal(size=2), 0.0)
    tilt = se3.from_rotvec(tilt_axis / np.linalg.norm(tilt_axis) * np.deg2rad(rng.uniform(0, tilt_deg)))[:3, :3]
    R_world_cam = yaw @ tilt @ R_down
    position = np.array([*target_xy, 0.0]) - R_world_cam[:, 2] * rng.uniform(*height_range)
    return se3.make_transform(R_world_cam, position)


def _random_relative_motion(rng: np.random.Generator, motion: PairMotion) -> np.ndarray:
    """``T_demo_live``: a yaw about the optical axis, a tilt and a translation within the ranges."""
    roll = rng.uniform(-1, 1) * np.deg2rad(motion.rotation_max_deg)
    tilt_axis = rng.normal(size=2)
    tilt = (
        tilt_axis
        / np.linalg.norm(tilt_axis)
        * np.deg2rad(rng.uniform(0, min(motion.tilt_max_deg, motion.rotation_max_deg)))
    )
    R = se3.from_rotvec([tilt[0], tilt[1], 0.0])[:3, :3] @ se3.from_rotvec([0, 0, roll])[:3, :3]
    direction = rng.normal(size=3) * [1.0, 1.0, 0.5]
    translation = direction / np.linalg.norm(direction) * rng.uniform(0, motion.translation_max_m)
    return se3.make_transform(R, translation)


def _visible_overlap(
    demo: RGBDFrame, mask: np.ndarray, live: RGBDFrame, live_mask: np.ndarray, T_live_demo: np.ndarray
) -> tuple[float, float]:
    """Share of demo-mask pixels that land on the target in the live image, and their median image motion (px)."""
    points_demo, valid = demo.camera.depth_to_points(demo.depth)
    on_mask = mask[valid]
    points = points_demo[on_mask]
    if len(points) == 0:
        return 0.0, 0.0
    v_demo, u_demo = np.nonzero(valid & mask)
    u, v = live.camera.project(se3.transform_points(T_live_demo, points))
    inside = np.isfinite(u) & (u >= 0) & (u <= live.camera.width - 1) & (v >= 0) & (v <= live.camera.height - 1)
    ui, vi = np.round(u[inside]).astype(int), np.round(v[inside]).astype(int)
    visible = np.zeros(len(points), bool)
    visible[np.flatnonzero(inside)] = live_mask[vi, ui]
    motion = np.hypot(u - u_demo, v - v_demo)
    return float(visible.mean()), float(np.nanmedian(motion))


def render_pair(
    scene: TexturedScene, T_world_demo: np.ndarray, T_demo_live: np.ndarray, T_block_motion: np.ndarray | None = None
) -> GroundTruthPair:
    """Render the demo view, move the camera by ``T_demo_live`` and the target block by ``T_block_motion``
    (a yaw and shift on the table, applied about the block's own position), render the live view.

    The target block is left where the live view saw it.
    """
    T_world_block_demo = scene.block_pose(0)
    demo, demo_index = scene.render(T_world_demo)
    demo_mask = demo_index == 0
    motion = np.eye(4) if T_block_motion is None else T_block_motion
    T_world_block_live = se3.make_transform(
        motion[:3, :3] @ T_world_block_demo[:3, :3], T_world_block_demo[:3, 3] + motion[:3, 3]
    )
    scene.set_block_pose(0, T_world_block_live)
    T_world_live = T_world_demo @ T_demo_live
    live, live_index = scene.render(T_world_live)
    T_world_motion = T_world_block_live @ se3.invert(T_world_block_demo)
    T_live_demo = se3.invert(T_world_live) @ T_world_motion @ T_world_demo
    overlap, median_flow = _visible_overlap(demo, demo_mask, live, live_index == 0, T_live_demo)
    return GroundTruthPair(demo, demo_mask, live, T_live_demo, overlap, median_flow)


def sample_pair(
    scene: TexturedScene, rng: np.random.Generator, motion: PairMotion, max_tries: int = 50
) -> GroundTruthPair:
    """A random ground-truth pair whose target keeps at least ``motion.min_overlap`` of its demo pixels in view."""
    for _ in range(max_tries):
        scene.place_blocks(rng)
        T_world_demo = look_down_pose(rng, scene.block_pose(0)[:2, 3])
        T_demo_live = _random_relative_motion(rng, motion)
        shift = rng.uniform(-1, 1, 2) * motion.object_shift_max_m
        yaw = rng.uniform(-1, 1) * np.deg2rad(motion.object_yaw_max_deg)
        pair = render_pair(scene, T_world_demo, T_demo_live, se3.from_rotvec([0, 0, yaw], [*shift, 0.0]))
        if pair.demo_mask.sum() >= 200 and pair.overlap >= motion.min_overlap:
            return pair
    raise RuntimeError(f"no pair with {motion.min_overlap:.0%} target overlap in {max_tries} tries for {motion}")
