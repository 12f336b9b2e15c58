"""Demonstrations as LeRobot datasets (format v3.0, written and read with the lerobot library): the schema.

Features (schema version ``SCHEMA_VERSION``):

- ``observation.images.wrist``: image (H, W, 3), the wrist RGB, stored as PNG frames (lossless);
- ``observation.depth.wrist``: float32 (H, W), metric depth in metres, 0 = invalid (bit-exact; not
  LeRobot's lossy depth video, FrameAlign needs mm-level depth); a stored NaN, infinity or negative
  depth reads as 0, invalid;
- ``observation.mask.wrist``: uint8 (H, W), object ids, 0 = background, i = ``object_names[i - 1]``;
- ``observation.state``: float32 (8,), TCP position (m) and xyzw quaternion in the robot base frame,
  then the gripper width (m);
- ``action``: float32 (7,), the commanded TCP-frame motion (dx, dy, dz in m, then a rotation vector
  in rad) and the gripper command (+1 close, -1 open, 0 hold).

The camera model (K, image size, ``T_tcp_cam``), the object names, the schema version and, when the
source recording chose them, the demo's own servo keyframes live in the depth feature's ``info`` in
``meta/info.json``.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from contextlib import contextmanager
from contextvars import ContextVar
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from fcbt.errors import FcbtError
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

SCHEMA_VERSION = 1
RGB = "observation.images.wrist"
DEPTH = "observation.depth.wrist"
MASK = "observation.mask.wrist"
STATE = "observation.state"
ACTION = "action"
STATE_NAMES = ("x", "y", "z", "qx", "qy", "qz", "qw", "gripper_width")
ACTION_NAMES = ("dx", "dy", "dz", "rx", "ry", "rz", "gripper")


class DemoDatasetError(FcbtError, ValueError):
    """A demo dataset is missing, malformed or truncated; the message names the dataset and the problem."""


@dataclass(frozen=True)
class DemoInfo:
    """What a demo dataset holds besides its frames."""

    camera: CameraModel
    object_names: tuple[str, ...]
    fps: int
    n_episodes: int
    n_frames: int
    keyframes: tuple[int, ...] = ()
    sensor: str = ""


@dataclass(frozen=True)
class DemoFrame:
    """One recorded frame, typed."""

    rgb: np.ndarray
    depth: np.ndarray
    mask: np.ndarray
    T_base_tcp: np.ndarray
    gripper_width_m: float
    action: np.ndarray
    timestamp_s: float
    task: str

    @property
    def gripper_command(self) -> float:
        return float(self.action[6])


def demo_features(
    camera: CameraModel, object_names: tuple[str, ...], keyframes: tuple[int, ...] = (), sensor: str = ""
) -> dict:
    """The LeRobot feature specification of a demo recorded with ``camera``; ``sensor``: the camera model
    preset the frames were seen through when it is known (``fcbt record --sensor``)."""
    size = (camera.height, camera.width)
    return {
        RGB: {"dtype": "image", "shape": (*size, 3), "names": ["height", "width", "channel"]},
        DEPTH: {
            "dtype": "float32",
            "shape": size,
            "names": ["height", "width"],
            "info": {
                "fcbt_schema_version": SCHEMA_VERSION,
                "camera_K": camera.K.tolist(),
                "camera_width": camera.width,
                "camera_height": camera.height,
                "T_tcp_cam": camera.T_tcp_cam.tolist(),
                "object_names": list(object_names),
                "keyframes": [int(k) for k in keyframes],
                **({"sensor": sensor} if sensor else {}),
                "unit": "m",
            },
        },
        MASK: {"dtype": "uint8", "shape": size, "names": ["height", "width"]},
        STATE: {"dtype": "float32", "shape": (len(STATE_NAMES),), "names": list(STATE_NAMES)},
        ACTION: {"dtype": "float32", "shape": (len(ACTION_NAMES),), "names": list(ACTION_NAMES)},
    }


def state_vector(T_base_tcp: np.ndarray, gripper_width_m: float) -> np.ndarray:
    return np.concatenate([T_base_tcp[:3, 3], se3.to_quat_xyzw(T_base_tcp), [gripper_width_m]]).astype(np.float32)


def action_vector(T_tcp_motion: np.ndarray, gripper_command: float) -> np.ndarray:
    rotvec = Rotation.from_matrix(T_tcp_motion[:3, :3]).as_rotvec()
    return np.concatenate([T_tcp_motion[:3, 3], rotvec, [gripper_command]]).astype(np.float32)


def read_info(root: Path) -> DemoInfo:
    """The demo's camera model, object names and size; DemoDatasetError naming ``meta/info.json`` and the
    field if it is not an fcbt demo or a field is missing or malformed."""
    from fcbt.demos.validate_info import demo_info

    return demo_info(Path(root))


def compact_data_files(root: str | Path) -> None:
    """Recompress the dataset's frame files losslessly (zstd; float depth split by byte stream, which
    shrinks smooth depth maps about sevenfold). Each file is replaced atomically, so an interruption
    leaves the old file in place; lerobot reads either."""
    import pyarrow.parquet as pq

    for path in sorted((Path(root) / "data").glob("**/*.parquet")):
        table = pq.read_table(path)
        float_columns = [
            column.path
            for column in pq.ParquetFile(path).schema
            if column.physical_type in ("FLOAT", "DOUBLE") and column.path.startswith(DEPTH)
        ]
        partial = path.with_suffix(".parquet.partial")
        pq.write_table(
            table,
            partial,
            compression="zstd",
            use_dictionary=[name for name in table.column_names if name != DEPTH],
            use_byte_stream_split=float_columns or False,
        )
        partial.replace(path)


def check_episode(root: Path, info: DemoInfo, episode: int) -> None:
    """DemoDatasetError unless ``episode`` is one of the dataset's episodes."""
    if not 0 <= episode < info.n_episodes:
        raise DemoDatasetError(f"{root}: episode {episode} outside 0..{info.n_episodes - 1}")


def demo_frame(
    rgb: np.ndarray,
    depth: np.ndarray,
    mask: np.ndarray,
    state: np.ndarray,
    action: np.ndarray,
    timestamp: float,
    task: str,
) -> DemoFrame:
    """A typed frame from one row of the schema's features (every reader goes through here).

    Depth is float32 metres with 0 = invalid: a stored depth that is not a finite positive number
    (NaN, infinity, negative) reads as 0, invalid, like a pixel the sensor did not measure.
    """
    state = np.asarray(state).astype(float)
    depth = np.asarray(depth).astype(np.float32)
    return DemoFrame(
        rgb=rgb,
        depth=np.where(np.isfinite(depth) & (depth > 0), depth, np.float32(0)),
        mask=np.asarray(mask).astype(np.uint8),
        T_base_tcp=se3.from_quat_xyzw(state[3:7], state[:3]),
        gripper_width_m=float(state[7]),
        action=np.asarray(action).astype(float),
        timestamp_s=float(timestamp),
        task=str(task),
    )


def load_demo_lerobot(root: str | Path, episode: int = 0) -> tuple[DemoInfo, list[DemoFrame]]:
    """The typed frames of one episode, read back with lerobot's ``LeRobotDataset`` (imports torch).

    Every file the episode needs is checked first ("file missing: PATH") and lerobot reads with the
    Hugging Face Hub switched off, so a local dataset is never looked up or downloaded.
    """
    from fcbt.demos.frame_checks import typed_frames
    from fcbt.demos.local_files import hub_offline, require_local_files

    root = Path(root)
    info = read_info(root)
    check_episode(root, info, episode)
    require_local_files(root, episode)
    from huggingface_hub.errors import OfflineModeIsEnabled
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    try:
        with hub_offline():
            dataset = LeRobotDataset(f"fcbt/{root.name}", root=root, episodes=[episode])
            rows = [_lerobot_row(dataset[i]) for i in range(len(dataset))]
    except OfflineModeIsEnabled as error:
        raise DemoDatasetError(
            f"{root}: cannot read episode {episode}: lerobot misses a file of it and would fetch the dataset "
            "from the Hugging Face Hub (fcbt reads local datasets only)"
        ) from error
    except Exception as error:
        raise DemoDatasetError(f"{root}: cannot read episode {episode} ({type(error).__name__}: {error})") from error
    return info, typed_frames(root, info, episode, rows)


def _lerobot_row(item: dict) -> tuple:
    """One item of a ``LeRobotDataset`` as the row ``typed_frames`` takes (RGB back to (H, W, C) uint8)."""
    if item.get(RGB) is None:
        raise ValueError(f"an image of {RGB} is missing")
    return (
        (item[RGB].permute(1, 2, 0).numpy() * 255.0).round().astype(np.uint8),
        item[DEPTH].numpy(),
        item[MASK].numpy(),
        item[STATE].numpy(),
        item[ACTION].numpy(),
        item["timestamp"],
        item["task"],
    )


DemoReader = Callable[[str | Path, int], tuple[DemoInfo, list[DemoFrame]]]
_reader: ContextVar[DemoReader] = ContextVar("fcbt_demo_reader", default=load_demo_lerobot)


@contextmanager
def demo_reader(reader: DemoReader) -> Iterator[None]:
    """Within the block, ``load_demo`` reads with ``reader`` (e.g. the torch-free
    ``fcbt.demos.parquet_reader.load_demo_parquet`` for commands that only validate)."""
    token = _reader.set(reader)
    try:
        yield
    finally:
        _reader.reset(token)


def current_demo_reader() -> DemoReader:
    """The reader ``load_demo`` uses here (a cache of its results should key on it)."""
    return _reader.get()


def load_demo(root: str | Path, episode: int = 0) -> tuple[DemoInfo, list[DemoFrame]]:
    """The typed frames of one episode, read with lerobot unless a ``demo_reader`` block chose another."""
    return _reader.get()(root, episode)


def write_demo(
    out: str | Path,
    camera: CameraModel,
    object_names: tuple[str, ...],
    fps: int,
    episodes: Iterable[Iterable[dict]],
    overwrite: bool = False,
    keyframes: tuple[int, ...] = (),
    sources: tuple[Path, ...] = (),
) -> DemoInfo:
    """Write episodes of frames (dicts of the schema's features plus ``"task"``) as a new demo dataset.

    ``keyframes`` are the source's own servo keyframes, if it chose them. An existing ``out`` is an
    error unless ``overwrite``; ``out`` may not be, contain or lie inside one of ``sources`` (what the
    episodes are read from). All or nothing: if anything fails, before or while writing (an error the
    frames raise as they are produced included), nothing is left at ``out`` and an existing dataset
    there stays as it was.
    """
    from fcbt.demos.atomic_write import staged_folder
    from fcbt.demos.dataset_writer import check_fps, checked_frame, staged_dataset

    out = Path(out)
    features = demo_features(camera, object_names, keyframes)
    with staged_folder(out, overwrite, sources) as staged, staged_dataset(staged, features, check_fps(fps)) as dataset:
        for number, frames in enumerate(episodes):
            for index, frame in enumerate(frames):
                dataset.add_frame(checked_frame(frame, f"{out}: episode {number}, frame {index}"))
            if not dataset.has_pending_frames():
                raise DemoDatasetError(f"{out}: episode {number} has no frames")
            dataset.save_episode()
    return read_info(out)
