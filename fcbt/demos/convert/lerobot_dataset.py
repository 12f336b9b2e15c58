"""Convert a dataset recorded with LeRobot's own recorder into an fcbt demo dataset.

The source is a LeRobot dataset folder (``meta/info.json``, ``data/``, ``images/`` or ``videos/``), read
with LeRobot (depth in metres). It needs, for the camera named ``camera``:

- ``observation.images.<camera>``: the colour frames;
- ``observation.images.<camera>_depth``: the depth frames, a depth map (``info`` ``is_depth_map``), as
  LeRobot records a RealSense with ``use_depth``;
- ``observation.state`` whose names hold the TCP pose in the robot base frame, ``x``, ``y``, ``z``
  (metres) and either ``qx``, ``qy``, ``qz``, ``qw`` or a rotation vector ``rx``, ``ry``, ``rz``, and the
  finger opening ``gripper_width`` or ``gripper`` (metres).

The gripper command of a frame is the sign of the action's ``gripper_command`` where the action names
one, else it is read from the opening: closing (+1) where the fingers close by more than
``GRIPPER_MOVED_M`` by the next frame, opening (-1) where they open by as much, holding (0) otherwise. The
TCP action is the motion to the next frame's pose, as fcbt records it. LeRobot keeps no camera
intrinsics: they come from a camera JSON (``K``, ``width``, ``height``, optional ``T_tcp_cam``). Masks are
left empty (``fcbt demo mask`` proposes them). Each source episode becomes one episode.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from fcbt.demos.atomic_write import check_output_path
from fcbt.demos.convert.checks import ConversionError, motion_actions, read_camera_json
from fcbt.demos.dataset import write_demo
from fcbt.demos.local_files import hub_offline
from fcbt.demos.schema import ACTION, DEPTH, MASK, RGB, STATE, DemoInfo, state_vector
from fcbt.perception import se3

__all__ = ["ConversionError", "convert_lerobot"]

GRIPPER_MOVED_M = 0.001
QUATERNION = ("qx", "qy", "qz", "qw")
ROTATION_VECTOR = ("rx", "ry", "rz")


def _open(source: Path):
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    if not (source / "meta" / "info.json").is_file():
        raise ConversionError(f"{source}: not a LeRobot dataset (no meta/info.json)")
    try:
        with hub_offline():
            return LeRobotDataset(f"local/{source.name}", root=source, depth_output_unit="m")
    except Exception as error:  # noqa: BLE001  (whatever LeRobot cannot read is a source that cannot be converted)
        raise ConversionError(f"{source}: LeRobot cannot read it ({type(error).__name__}: {error})") from error


def _names(dataset, key: str) -> list[str]:
    feature = dataset.meta.features.get(key)
    if feature is None:
        raise ConversionError(f"the dataset has no {key}; it has {', '.join(sorted(dataset.meta.features))}")
    names = feature.get("names")
    if isinstance(names, dict):  # LeRobot's {"motors": [...]} form
        names = next(iter(names.values()), [])
    return list(names or [])


def _state_columns(dataset) -> tuple[list[int], list[int], bool, int]:
    """Where the position, the rotation (quaternion or rotation vector) and the opening are in the state."""
    names = _names(dataset, STATE)
    has = set(names)
    rotation = QUATERNION if set(QUATERNION) <= has else ROTATION_VECTOR if set(ROTATION_VECTOR) <= has else None
    width = next((name for name in ("gripper_width", "gripper") if name in has), None)
    missing = [name for name in ("x", "y", "z") if name not in has]
    if rotation is None or width is None or missing:
        raise ConversionError(
            f"observation.state names {names}: the TCP pose needs x, y, z and qx, qy, qz, qw (or rx, ry, rz), "
            "and the finger opening gripper_width (or gripper)"
        )
    return (
        [names.index(n) for n in "xyz"],
        [names.index(n) for n in rotation],
        rotation is QUATERNION,
        names.index(width),
    )


def _gripper_commands(dataset, items: list[dict], widths: np.ndarray) -> np.ndarray:
    action_names = _names(dataset, ACTION) if ACTION in dataset.meta.features else []
    if "gripper_command" in action_names:
        column = action_names.index("gripper_command")
        return np.sign([float(item[ACTION][column]) for item in items])
    change = np.append(np.diff(widths), 0.0)
    return np.where(change < -GRIPPER_MOVED_M, 1.0, np.where(change > GRIPPER_MOVED_M, -1.0, 0.0))


def _episode(dataset, indices: range, columns, camera_key: str, task: str | None, size: tuple[int, int]) -> list[dict]:
    position, rotation, quaternion, width = columns
    items = [dataset[i] for i in indices]
    poses, widths, frames = [], [], []
    for item in items:
        state = item[STATE].numpy().astype(float)
        orientation = state[rotation]
        if not np.all(np.isfinite(state)) or (quaternion and not np.linalg.norm(orientation) > 0.5):
            raise ConversionError(f"frame {len(poses)}: observation.state {state.tolist()} is not a TCP pose")
        if quaternion:
            T_base_tcp = se3.from_quat_xyzw(orientation / np.linalg.norm(orientation), state[position])
        else:
            T_base_tcp = se3.from_rotvec(orientation, state[position])
        rgb = (item[camera_key].permute(1, 2, 0).numpy() * 255.0).round().astype(np.uint8)
        depth = np.nan_to_num(item[f"{camera_key}_depth"].numpy()[0].astype(np.float32), nan=0.0)
        if rgb.shape[:2] != size or depth.shape != size:
            raise ConversionError(f"frames of {rgb.shape[:2]} do not fit the {size[1]}x{size[0]} camera JSON")
        poses.append(T_base_tcp)
        widths.append(state[width])
        frames.append((rgb, np.where(depth > 0, depth, 0.0).astype(np.float32), item["task"]))
    actions = motion_actions(poses, _gripper_commands(dataset, items, np.array(widths)))
    return [
        {
            RGB: rgb,
            DEPTH: depth,
            MASK: np.zeros(size, np.uint8),
            STATE: state_vector(poses[i], widths[i]),
            ACTION: actions[i],
            "task": task or frame_task,
        }
        for i, (rgb, depth, frame_task) in enumerate(frames)
    ]


def convert_lerobot(
    source: str | Path,
    out: str | Path,
    camera_json: str | Path,
    camera: str = "wrist",
    task: str | None = None,
    overwrite: bool = False,
) -> DemoInfo:
    """Write the LeRobot dataset at ``source`` as an fcbt demo dataset at ``out`` (its frame rate; ``task``
    replaces its task strings where given). Everything is read and checked before anything is written;
    a failure leaves nothing at ``out``."""
    source, out = Path(source), Path(out)
    if not source.is_dir():
        raise ConversionError(f"{source}: not a folder")
    check_output_path(out, overwrite, (source,))
    camera_model, _ = read_camera_json(Path(camera_json))
    dataset = _open(source)
    camera_key = f"observation.images.{camera}"
    for key in (camera_key, f"{camera_key}_depth"):
        if key not in dataset.meta.features:
            images = sorted(k for k in dataset.meta.features if k.startswith("observation.images."))
            raise ConversionError(f"{source}: no {key} (its images: {', '.join(images) or 'none'})")
    columns = _state_columns(dataset)
    size = (camera_model.height, camera_model.width)
    episodes = []
    for episode in range(dataset.meta.total_episodes):
        meta = dataset.meta.episodes[episode]
        indices = range(int(meta["dataset_from_index"]), int(meta["dataset_to_index"]))
        episodes.append(_episode(dataset, indices, columns, camera_key, task, size))
    return write_demo(out, camera_model, (), int(dataset.meta.fps), episodes, overwrite, sources=(source,))
