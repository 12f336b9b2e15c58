"""Convert a recording of the authors' FlowControl code (robot_io's ``SimpleRecorder``) into an fcbt demo.

Layout of the recording folder:

- ``frame_NNNNNN.npz`` (sorted by number), each with ``rgb_gripper`` (H, W, 3) uint8,
  ``depth_gripper`` (H, W) — uint16 as robot_io writes it (``value / 65535 * 4`` metres) or float
  metres —, ``robot_state`` (a pickled dict with ``tcp_pos`` (3,), ``tcp_orn`` (4,) xyzw and
  ``gripper_opening_width`` m, in the robot base frame) and ``action`` (a pickled dict whose
  ``motion`` is ``(pos, orn, gripper)``, gripper +1 open / -1 close, or None);
- ``camera_info.npz``: ``gripper_intrinsics`` (a pickled dict with ``fx``, ``fy``, ``cx``, ``cy``,
  ``width``, ``height``) and ``gripper_extrinsic_calibration`` (4x4, the camera pose in the TCP
  frame, ``T_tcp_cam``);
- ``servo_mask.npz`` (optional): ``mask`` (N, H, W) object ids and ``fg`` (N,) the foreground id of
  each frame; the foreground object of each frame becomes that frame's mask, objects are named
  ``object_<id>`` in order of first appearance;
- ``servo_keep.json`` (optional): ``{"<frame>": {...}, ...}``, the servo keyframes, kept in the
  dataset's metadata.

The action of frame i is the TCP motion to frame i + 1 (identity for the last) with frame i's
gripper command turned to fcbt's convention (+1 close, -1 open).
"""

from __future__ import annotations

import json
import pickle
import re
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fcbt.demos.convert.checks import ConversionError, camera_model, consecutive, whole_ids
from fcbt.demos.dataset import ACTION, DEPTH, MASK, RGB, STATE, DemoInfo, action_vector, state_vector, write_demo
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

FRAME_NAME = re.compile(r"frame_(\d+)\.npz$")
ROBOT_IO_MAX_DEPTH_M = 4.0


@dataclass(frozen=True)
class FlowControlFrame:
    """One frame of the authors' recording, in fcbt's units."""

    rgb: np.ndarray
    depth: np.ndarray
    T_base_tcp: np.ndarray
    gripper_width_m: float
    gripper_command: float


def _load_npz(path: Path) -> dict:
    try:
        data = np.load(path, allow_pickle=True)
        if not isinstance(data, np.lib.npyio.NpzFile):
            raise ValueError("not an npz archive")
        with data:
            return {key: data[key] for key in data.files}
    except (OSError, ValueError, zipfile.BadZipFile, EOFError, pickle.UnpicklingError) as error:
        raise ConversionError(f"{path}: cannot read the npz file ({type(error).__name__}: {error})") from error


def _item(data: dict, key: str, path: Path):
    if key not in data:
        raise ConversionError(f"{path}: no {key!r} (has {sorted(data)})")
    value = data[key]
    return value.item() if isinstance(value, np.ndarray) and value.dtype == object and value.ndim == 0 else value


def read_camera_info(folder: Path) -> CameraModel:
    """The camera model of a recording, from its ``camera_info.npz``."""
    path = folder / "camera_info.npz"
    if not path.is_file():
        raise ConversionError(f"{path}: missing (needs gripper_intrinsics and gripper_extrinsic_calibration)")
    data = _load_npz(path)
    intrinsics = _item(data, "gripper_intrinsics", path)
    T_tcp_cam = _item(data, "gripper_extrinsic_calibration", path)
    try:
        K = [[intrinsics["fx"], 0, intrinsics["cx"]], [0, intrinsics["fy"], intrinsics["cy"]], [0, 0, 1]]
        width, height = intrinsics["width"], intrinsics["height"]
    except (KeyError, TypeError, IndexError) as error:
        raise ConversionError(f"{path}: gripper_intrinsics needs fx, fy, cx, cy, width, height ({error})") from error
    return camera_model(path, K, width, height, T_tcp_cam)


def _frame_paths(folder: Path) -> list[Path]:
    numbered = [(int(m.group(1)), p) for p in folder.iterdir() if (m := FRAME_NAME.match(p.name))]
    if not numbered:
        raise ConversionError(f"{folder}: no frame_NNNNNN.npz files")
    numbered.sort()
    consecutive([n for n, _ in numbered], "frames", folder)
    return [p for _, p in numbered]


def _metric_depth(raw: np.ndarray, path: Path) -> np.ndarray:
    if raw.dtype == np.uint16:  # robot_io clips at its far limit: the top value is no measurement
        depth = (raw.astype(np.float64) / (2**16 - 1) * ROBOT_IO_MAX_DEPTH_M).astype(np.float32)
        depth[raw == 2**16 - 1] = 0.0
        return depth
    if np.issubdtype(raw.dtype, np.floating):
        depth = np.nan_to_num(raw.astype(np.float32), nan=0.0, posinf=0.0, neginf=0.0)
        depth[depth < 0] = 0.0
        return depth
    raise ConversionError(f"{path}: depth_gripper must be uint16 or float, got {raw.dtype}")


def read_frame(path: Path, camera: CameraModel) -> FlowControlFrame:
    """One ``frame_NNNNNN.npz``, checked against the camera model."""
    data = _load_npz(path)
    rgb = np.asarray(_item(data, "rgb_gripper", path))
    depth = np.asarray(_item(data, "depth_gripper", path))
    size = (camera.height, camera.width)
    if rgb.shape != (*size, 3) or rgb.dtype != np.uint8:
        raise ConversionError(f"{path}: rgb_gripper is {rgb.dtype} {rgb.shape}, expected uint8 {(*size, 3)}")
    if depth.shape != size:
        raise ConversionError(f"{path}: depth_gripper is {depth.shape}, expected {size}")
    state = _item(data, "robot_state", path)
    try:
        position = np.asarray(state["tcp_pos"], float).reshape(3)
        quaternion = np.asarray(state["tcp_orn"], float).reshape(4)
        width = float(state["gripper_opening_width"])
    except (KeyError, TypeError, ValueError) as error:
        raise ConversionError(
            f"{path}: robot_state needs tcp_pos (3), tcp_orn (4, xyzw) and gripper_opening_width ({error})"
        ) from error
    if not np.isfinite([*position, width]).all():
        raise ConversionError(f"{path}: robot_state's tcp_pos or gripper_opening_width is NaN or infinite")
    if not np.isclose(np.linalg.norm(quaternion), 1.0, atol=1e-3):
        raise ConversionError(f"{path}: tcp_orn has norm {np.linalg.norm(quaternion):.4f}, not a unit quaternion")
    action = _item(data, "action", path) if "action" in data else None
    command = 0.0
    if isinstance(action, dict) and action.get("motion") is not None:
        try:
            gripper = action["motion"][2]
            authors_gripper = 0.0 if gripper is None else float(np.asarray(gripper).reshape(-1)[0])
        except (IndexError, TypeError, ValueError) as error:
            raise ConversionError(f"{path}: action['motion'] must be (pos, orn, gripper) ({error})") from error
        if not np.isfinite(authors_gripper):
            raise ConversionError(f"{path}: action['motion'] has the gripper command {authors_gripper}")
        command = -float(np.sign(authors_gripper))
    return FlowControlFrame(
        rgb=np.ascontiguousarray(rgb),
        depth=_metric_depth(depth, path),
        T_base_tcp=se3.from_quat_xyzw(quaternion, position),
        gripper_width_m=width,
        gripper_command=command,
    )


def _read_masks(folder: Path, n_frames: int, camera: CameraModel) -> tuple[np.ndarray, tuple[str, ...]]:
    """Per frame, its foreground object as ids 1..k, and the k object names."""
    path = folder / "servo_mask.npz"
    size = (camera.height, camera.width)
    if not path.is_file():
        return np.zeros((n_frames, *size), np.uint8), ()
    data = _load_npz(path)
    masks = np.asarray(_item(data, "mask", path))
    foreground = whole_ids(_item(data, "fg", path), "fg", path)
    if masks.shape != (n_frames, *size):
        raise ConversionError(f"{path}: mask is {masks.shape}, expected {(n_frames, *size)} (one per frame)")
    if len(foreground) != n_frames:
        raise ConversionError(f"{path}: fg has {len(foreground)} entries for {n_frames} frames")
    object_ids = list(dict.fromkeys(int(f) for f in foreground))
    if len(object_ids) > 255:
        raise ConversionError(f"{path}: {len(object_ids)} foreground objects, at most 255 fit a uint8 mask")
    out = np.zeros((n_frames, *size), np.uint8)
    for index, (mask, fg) in enumerate(zip(masks, foreground, strict=True)):
        out[index][mask == fg] = object_ids.index(int(fg)) + 1
    return out, tuple(f"object_{i}" for i in object_ids)


def _read_keyframes(folder: Path, n_frames: int) -> tuple[int, ...]:
    path = folder / "servo_keep.json"
    if not path.is_file():
        return ()
    try:
        keep = json.loads(path.read_text())
        indices = sorted(int(key) for key in keep)
    except (json.JSONDecodeError, TypeError, ValueError, AttributeError) as error:
        raise ConversionError(f"{path}: must map frame numbers to keyframe info ({error})") from error
    outside = [i for i in indices if not 0 <= i < n_frames]
    if outside:
        raise ConversionError(f"{path}: keyframes outside 0..{n_frames - 1}: {outside[:5]}")
    return tuple(indices)


def convert_flowcontrol(
    folder: str | Path, out: str | Path, task: str, fps: int = 20, overwrite: bool = False
) -> DemoInfo:
    """Write the authors' recording at ``folder`` as a one-episode fcbt demo dataset at ``out``;
    everything is read and checked before anything is written."""
    folder, out = Path(folder), Path(out)
    if not folder.is_dir():
        raise ConversionError(f"{folder}: not a folder")
    camera = read_camera_info(folder)
    frames = [read_frame(path, camera) for path in _frame_paths(folder)]
    masks, object_names = _read_masks(folder, len(frames), camera)
    keyframes = _read_keyframes(folder, len(frames))

    def episode():
        for index, frame in enumerate(frames):
            following = frames[min(index + 1, len(frames) - 1)]
            motion = se3.invert(frame.T_base_tcp) @ following.T_base_tcp
            yield {
                RGB: frame.rgb,
                DEPTH: frame.depth,
                MASK: masks[index],
                STATE: state_vector(frame.T_base_tcp, frame.gripper_width_m),
                ACTION: action_vector(motion, frame.gripper_command),
                "task": task,
            }

    return write_demo(out, camera, object_names, fps, [episode()], overwrite, keyframes, sources=(folder,))
