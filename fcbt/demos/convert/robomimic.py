"""Convert robomimic / robosuite hdf5 demonstrations into fcbt demo datasets (one episode per demo).

Read from ``data/<demo>/``: ``obs/<camera>_image`` (N, H, W, 3) uint8, ``obs/<camera>_depth``
(N, H, W[, 1]) — robosuite's normalised depth, turned into metres with the near and far planes you
give (or already metres with ``depth_is_metric``) —, optionally ``obs/<camera>_segmentation_*``
(N, H, W[, 1]) object ids, ``obs/robot0_eef_pos`` (N, 3), ``obs/robot0_eef_quat`` (N, 4, xyzw),
``obs/robot0_gripper_qpos`` (N, 2) and ``actions`` (N, 7, the last the gripper command). robomimic
stores no intrinsics, so the camera model comes from the caller. Images rendered in robosuite's
default OpenGL convention are flipped to OpenCV's (``opengl_images``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fcbt.demos.convert.folder import ConversionError
from fcbt.demos.dataset import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    DemoInfo,
    action_vector,
    state_vector,
    write_demo,
)
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel


@dataclass(frozen=True)
class RobomimicSource:
    """How to read one robomimic file: the camera's observation prefix, its model and its depth planes."""

    camera: CameraModel
    camera_name: str = "robot0_eye_in_hand"
    depth_near_m: float | None = None
    depth_far_m: float | None = None
    depth_is_metric: bool = False
    opengl_images: bool = True


def _metric_depth(normalised: np.ndarray, near: float, far: float) -> np.ndarray:
    """robosuite's ``get_real_depth_map``: metres from a [0, 1] depth buffer; the far plane becomes 0 (invalid)."""
    depth = near / (1.0 - normalised.astype(np.float64) * (1.0 - near / far))
    depth[normalised >= 1.0 - 1e-6] = 0.0
    return depth.astype(np.float32)


def _demo_order(name: str) -> tuple[int, str]:
    """demo_2 before demo_10; names without a number last."""
    suffix = name.rsplit("_", 1)[-1]
    return (int(suffix), name) if suffix.isdigit() else (2**63, name)


def _dataset(group, key: str, path: Path, demo: str):
    if key not in group:
        raise ConversionError(f"{path}: data/{demo} has no {key!r}")
    return group[key][()]


def _checked_lengths(path: Path, demo: str, n: int, arrays: dict[str, np.ndarray | None]) -> None:
    mismatched = {name: len(array) for name, array in arrays.items() if array is not None and len(array) != n}
    if mismatched:
        raise ConversionError(f"{path}: data/{demo} has {n} images but {mismatched}")


def _read_demo(group, path: Path, demo: str, source: RobomimicSource) -> tuple:
    """One demo's arrays (rgb, metric depth, masks, positions, quaternions, fingers, actions), checked
    and in OpenCV's image convention."""
    obs = group.get("obs")
    if obs is None:
        raise ConversionError(f"{path}: data/{demo} has no 'obs'")
    prefix = source.camera_name
    rgb = _dataset(obs, f"{prefix}_image", path, demo)
    depth = _dataset(obs, f"{prefix}_depth", path, demo)
    segmentation_keys = sorted(k for k in obs if k.startswith(f"{prefix}_segmentation"))
    masks = obs[segmentation_keys[0]][()] if segmentation_keys else None
    positions = _dataset(obs, "robot0_eef_pos", path, demo)
    quaternions = _dataset(obs, "robot0_eef_quat", path, demo)
    fingers = _dataset(obs, "robot0_gripper_qpos", path, demo)
    actions = _dataset(group, "actions", path, demo)
    n = len(rgb)
    arrays = {"depth": depth, "eef_pos": positions, "eef_quat": quaternions, "gripper_qpos": fingers}
    _checked_lengths(path, demo, n, {**arrays, "actions": actions, "segmentation": masks})
    size = (source.camera.height, source.camera.width)
    if rgb.shape[1:3] != size or depth.shape[1:3] != size:
        raise ConversionError(
            f"{path}: data/{demo} images are {rgb.shape[2]}x{rgb.shape[1]}, camera is "
            f"{source.camera.width}x{source.camera.height}"
        )
    depth = depth.reshape(n, *size)
    depth = (
        depth.astype(np.float32)
        if source.depth_is_metric
        else _metric_depth(depth, source.depth_near_m, source.depth_far_m)
    )
    masks = np.zeros((n, *size), np.uint8) if masks is None else masks.reshape(n, *size)
    if source.opengl_images:
        rgb, depth, masks = rgb[:, ::-1], depth[:, ::-1], masks[:, ::-1]
    return rgb, depth, np.clip(masks, 0, 255).astype(np.uint8), positions, quaternions, fingers, actions


def _frames(task: str, rgb, depth, masks, positions, quaternions, fingers, actions):
    """The schema's frames of one demo; the action is the motion to the next frame's pose."""
    poses = [se3.from_quat_xyzw(q, p) for p, q in zip(positions, quaternions, strict=True)]
    for i in range(len(rgb)):
        motion = se3.invert(poses[i]) @ poses[min(i + 1, len(poses) - 1)]
        yield {
            RGB: np.ascontiguousarray(rgb[i]),
            DEPTH: np.ascontiguousarray(depth[i]),
            MASK: np.ascontiguousarray(masks[i]),
            STATE: state_vector(poses[i], float(np.abs(fingers[i]).sum())),
            ACTION: action_vector(motion, float(np.sign(actions[i][-1]))),
            "task": task,
        }


def convert_robomimic(
    path: str | Path, out: str | Path, source: RobomimicSource, task: str, fps: int = 20, overwrite: bool = False
) -> DemoInfo:
    """Write every demo of a robomimic hdf5 file as an episode of one fcbt demo dataset."""
    import h5py

    path, out = Path(path), Path(out)
    if not source.depth_is_metric and (source.depth_near_m is None or source.depth_far_m is None):
        raise ValueError("normalised depth needs depth_near_m and depth_far_m (or depth_is_metric=True)")
    if not path.is_file():
        raise ConversionError(f"{path}: no such file")
    try:
        handle = h5py.File(path, "r")
    except OSError as error:
        raise ConversionError(f"{path}: not an hdf5 file ({error})") from error
    with handle:
        if "data" not in handle or not len(handle["data"]):
            raise ConversionError(f"{path}: no demos under 'data'")
        demos = sorted(handle["data"], key=_demo_order)
        episodes = [_read_demo(handle["data"][demo], path, demo, source) for demo in demos]
    return write_demo(out, source.camera, (), fps, (_frames(task, *episode) for episode in episodes), overwrite)
