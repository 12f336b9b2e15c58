"""Convert a folder of recorded frames into an fcbt demo dataset.

Layout of the folder (names of frame files are sorted; ``rgb``, ``depth`` and ``masks`` share stems):

- ``camera.json``: ``{"K": 3x3, "width": W, "height": H, "depth_scale": metres per depth unit,
  "T_tcp_cam": 4x4 (optional, identity)}``;
- ``rgb/<stem>.png|jpg``: 8-bit RGB frames;
- ``depth/<stem>.png``: 16-bit depth, ``value * depth_scale`` metres, 0 = invalid;
- ``masks/<stem>.png`` (optional, any subset of stems): 8-bit object ids; a mask holds from its frame
  until the next mask (frames before the first one get 0);
- ``poses.csv`` (header ``x,y,z,qx,qy,qz,qw,gripper_width,gripper_command``) or ``poses.json`` (a list
  of objects with those keys), one row per frame: the TCP pose in the robot base frame (m, xyzw),
  the finger opening (m) and the gripper command (+1 close, -1 open, 0 hold);
- ``objects.json`` (optional): the object names of mask ids 1, 2, ...

The action of frame i is the TCP motion to frame i + 1 (in the TCP frame of frame i; identity for the
last frame) with frame i's gripper command.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import cv2
import numpy as np

from fcbt.demos.dataset import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    DemoDatasetError,
    DemoInfo,
    action_vector,
    state_vector,
    write_demo,
)
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

POSE_KEYS = ("x", "y", "z", "qx", "qy", "qz", "qw", "gripper_width", "gripper_command")


class ConversionError(DemoDatasetError):
    """The source recording is incomplete or malformed; the message names the file and the problem."""


def _read_camera(folder: Path) -> tuple[CameraModel, float]:
    path = folder / "camera.json"
    if not path.is_file():
        raise ConversionError(f"{path}: missing (needs K, width, height, depth_scale)")
    try:
        spec = json.loads(path.read_text())
        camera = CameraModel(
            K=np.array(spec["K"], float),
            width=int(spec["width"]),
            height=int(spec["height"]),
            T_tcp_cam=np.array(spec.get("T_tcp_cam", np.eye(4)), float),
        )
        depth_scale = float(spec["depth_scale"])
    except (json.JSONDecodeError, KeyError, TypeError, ValueError) as error:
        raise ConversionError(f"{path}: {type(error).__name__}: {error}") from error
    if depth_scale <= 0:
        raise ConversionError(f"{path}: depth_scale must be positive, got {depth_scale}")
    return camera, depth_scale


def _frame_files(folder: Path, kind: str, suffixes: tuple[str, ...]) -> dict[str, Path]:
    directory = folder / kind
    if not directory.is_dir():
        return {}
    return {p.stem: p for p in sorted(directory.iterdir()) if p.suffix.lower() in suffixes}


def _read_poses(folder: Path) -> list[list[float]]:
    csv_path, json_path = folder / "poses.csv", folder / "poses.json"
    try:
        if csv_path.is_file():
            with open(csv_path, newline="") as handle:
                rows = list(csv.DictReader(handle))
            source = csv_path
        elif json_path.is_file():
            rows = json.loads(json_path.read_text())
            source = json_path
        else:
            raise ConversionError(f"{folder}: neither poses.csv nor poses.json")
        return [[float(row[key]) for key in POSE_KEYS] for row in rows]
    except ConversionError:
        raise
    except (KeyError, TypeError, ValueError, json.JSONDecodeError) as error:
        raise ConversionError(f"{source}: rows need the keys {', '.join(POSE_KEYS)} as numbers ({error})") from error


def _read_image(path: Path, flags: int, camera: CameraModel, what: str) -> np.ndarray:
    image = cv2.imread(str(path), flags)
    if image is None:
        raise ConversionError(f"{path}: cannot read the {what} image")
    if image.shape[:2] != (camera.height, camera.width):
        raise ConversionError(
            f"{path}: {what} image is {image.shape[1]}x{image.shape[0]}, "
            f"camera.json says {camera.width}x{camera.height}"
        )
    return image


def _read_frames(stems: list[str], files: dict[str, dict[str, Path]], camera: CameraModel, depth_scale: float):
    """(rgb, metric depth, mask) per frame; a frame without a mask keeps the previous frame's."""
    frames = []
    mask = np.zeros((camera.height, camera.width), np.uint8)
    for stem in stems:
        rgb = cv2.cvtColor(_read_image(files["rgb"][stem], cv2.IMREAD_COLOR, camera, "RGB"), cv2.COLOR_BGR2RGB)
        raw_depth = _read_image(files["depth"][stem], cv2.IMREAD_UNCHANGED, camera, "depth")
        if raw_depth.dtype != np.uint16 or raw_depth.ndim != 2:
            raise ConversionError(
                f"{files['depth'][stem]}: depth must be a 16-bit single-channel PNG, got {raw_depth.dtype}"
            )
        if stem in files["masks"]:
            mask = _read_image(files["masks"][stem], cv2.IMREAD_UNCHANGED, camera, "mask")
            if mask.dtype != np.uint8 or mask.ndim != 2:
                raise ConversionError(f"{files['masks'][stem]}: a mask must be an 8-bit single-channel PNG")
        frames.append((rgb, (raw_depth.astype(np.float64) * depth_scale).astype(np.float32), mask.copy()))
    return frames


def _tcp_poses(folder: Path, poses: list[list[float]]) -> list[np.ndarray]:
    """``T_base_tcp`` per pose row; a quaternion must have unit norm."""
    poses_base_tcp = []
    for index, row in enumerate(poses):
        quaternion = np.array(row[3:7])
        if not np.isclose(np.linalg.norm(quaternion), 1.0, atol=1e-3):
            raise ConversionError(
                f"{folder}: pose row {index} has a quaternion of norm {np.linalg.norm(quaternion):.4f}"
            )
        poses_base_tcp.append(se3.from_quat_xyzw(quaternion, row[:3]))
    return poses_base_tcp


def _checked_files(folder: Path, poses: list[list[float]]) -> dict[str, dict[str, Path]]:
    """The rgb, depth and mask files by frame name, checked to match each other and the pose rows."""
    files = {
        "rgb": _frame_files(folder, "rgb", (".png", ".jpg", ".jpeg")),
        "depth": _frame_files(folder, "depth", (".png",)),
        "masks": _frame_files(folder, "masks", (".png",)),
    }
    rgb_files, depth_files = files["rgb"], files["depth"]
    if not rgb_files:
        raise ConversionError(f"{folder / 'rgb'}: no RGB frames")
    if sorted(rgb_files) != sorted(depth_files):
        raise ConversionError(
            f"{folder}: rgb/ has {len(rgb_files)} frames, depth/ {len(depth_files)}, with other names"
        )
    if len(poses) != len(rgb_files):
        raise ConversionError(f"{folder}: {len(rgb_files)} frames but {len(poses)} pose rows")
    unknown_masks = sorted(set(files["masks"]) - set(rgb_files))
    if unknown_masks:
        raise ConversionError(f"{folder / 'masks'}: masks for frames that do not exist: {unknown_masks[:5]}")
    return files


def convert_frame_folder(
    folder: str | Path, out: str | Path, task: str, fps: int = 30, overwrite: bool = False
) -> DemoInfo:
    """Write the folder's recording as a one-episode fcbt demo dataset at ``out``; everything is checked
    before anything is written."""
    folder, out = Path(folder), Path(out)
    if not folder.is_dir():
        raise ConversionError(f"{folder}: not a folder")
    camera, depth_scale = _read_camera(folder)
    poses = _read_poses(folder)
    files = _checked_files(folder, poses)
    objects_path = folder / "objects.json"
    object_names = tuple(json.loads(objects_path.read_text())) if objects_path.is_file() else ()
    frames = _read_frames(sorted(files["rgb"]), files, camera, depth_scale)
    poses_base_tcp = _tcp_poses(folder, poses)

    def episode():
        for index, (rgb, depth, frame_mask) in enumerate(frames):
            motion = se3.invert(poses_base_tcp[index]) @ poses_base_tcp[min(index + 1, len(frames) - 1)]
            yield {
                RGB: rgb,
                DEPTH: depth,
                MASK: frame_mask,
                STATE: state_vector(poses_base_tcp[index], poses[index][7]),
                ACTION: action_vector(motion, poses[index][8]),
                "task": task,
            }

    return write_demo(out, camera, object_names, fps, [episode()], overwrite)
