"""Demonstrations as LeRobot datasets (format v3.0, written and read with the lerobot library): the schema.

Features (schema version ``SCHEMA_VERSION``), in LeRobot's own conventions:

- ``observation.images.wrist``: image (H, W, 3), the wrist RGB, PNG frames (lossless); LeRobot's
  image-to-video conversion may turn it into a video feature, which fcbt reads too;
- ``observation.depth.wrist``: LeRobot's raw depth image (H, W, 1), ``info`` ``is_depth_map: true``
  and ``depth_unit: "m"``: float32 metres, 0 = invalid, stored as lossless float TIFF frames (bit-exact;
  FrameAlign needs mm-level depth); a stored NaN, infinity or negative depth reads as 0, invalid;
- ``observation.mask.wrist``: image (H, W, 1), 8-bit grey PNG of object ids, 0 = background,
  i = ``object_names[i - 1]`` (an image, so LeRobot types it VISUAL, not state);
- ``observation.state``: float32 (8,), TCP position (m) and xyzw quaternion in the robot base frame,
  then the gripper width (m);
- ``action``: float32 (7,), the commanded TCP-frame motion (dx, dy, dz in m, then a rotation vector
  in rad) and the gripper command (+1 close, -1 open, 0 hold);
- ``fcbt.time_s``: float32, when the frame's observation was taken, seconds since the episode's first
  frame on the recording's clock (LeRobot's ``timestamp`` is its frame clock, ``frame_index / fps``);
- ``fcbt.metadata``: string, the episode's fcbt metadata as one JSON object (``fcbt.demos.metadata``):
  schema version, camera model (K, image size, ``T_tcp_cam``), object names, the source's own servo
  keyframes, the sensor. It rides with every frame so that LeRobot's merge, split, conversion and
  feature edits carry it (they drop unknown ``info.json`` fields and copy no other file), and so
  that demos of different tasks merge: their feature definitions are the same.

A frame is one observation followed by one command of the demonstrator (for a scripted expert: a
motion, a gripper command or a hold, however many control steps it takes).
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

SCHEMA_VERSION = 2
RGB = "observation.images.wrist"
DEPTH = "observation.depth.wrist"
MASK = "observation.mask.wrist"
STATE = "observation.state"
ACTION = "action"
TIME = "fcbt.time_s"
METADATA = "fcbt.metadata"
IMAGE_NAMES = ["height", "width", "channels"]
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


def demo_features(camera: CameraModel, rgb_video: bool = False) -> dict:
    """The LeRobot feature specification of a demo recorded with ``camera`` (the same for every demo
    of that image size, so that LeRobot merges them); ``rgb_video``: RGB as LeRobot's (lossy) video
    instead of PNG frames."""
    size = (camera.height, camera.width)
    return {
        RGB: {"dtype": "video" if rgb_video else "image", "shape": (*size, 3), "names": IMAGE_NAMES},
        DEPTH: {
            "dtype": "image",
            "shape": (*size, 1),
            "names": IMAGE_NAMES,
            "info": {"is_depth_map": True, "depth_unit": "m"},
        },
        MASK: {"dtype": "image", "shape": (*size, 1), "names": IMAGE_NAMES},
        STATE: {"dtype": "float32", "shape": (len(STATE_NAMES),), "names": list(STATE_NAMES)},
        ACTION: {"dtype": "float32", "shape": (len(ACTION_NAMES),), "names": list(ACTION_NAMES)},
        TIME: {"dtype": "float32", "shape": (1,), "names": None},
        METADATA: {"dtype": "string", "shape": (1,), "names": None},
    }


def demo_metadata(
    camera: CameraModel, object_names: tuple[str, ...], keyframes: tuple[int, ...] = (), sensor: str = ""
) -> str:
    """An episode's ``fcbt.metadata`` (JSON); ``sensor``: the camera model preset the frames were seen
    through when it is known (``fcbt record --sensor``)."""
    import json

    return json.dumps(
        {
            "fcbt_schema_version": SCHEMA_VERSION,
            "camera_K": camera.K.tolist(),
            "camera_width": camera.width,
            "camera_height": camera.height,
            "T_tcp_cam": camera.T_tcp_cam.tolist(),
            "object_names": list(object_names),
            "keyframes": [int(k) for k in keyframes],
            **({"sensor": sensor} if sensor else {}),
        }
    )


def state_vector(T_base_tcp: np.ndarray, gripper_width_m: float) -> np.ndarray:
    return np.concatenate([T_base_tcp[:3, 3], se3.to_quat_xyzw(T_base_tcp), [gripper_width_m]]).astype(np.float32)


def action_vector(T_tcp_motion: np.ndarray, gripper_command: float) -> np.ndarray:
    rotvec = Rotation.from_matrix(T_tcp_motion[:3, :3]).as_rotvec()
    return np.concatenate([T_tcp_motion[:3, 3], rotvec, [gripper_command]]).astype(np.float32)


def read_info(root: Path, episode: int = 0) -> DemoInfo:
    """The demo's size and ``episode``'s camera model, object names and keyframes; DemoDatasetError naming
    the file and the field if it is not an fcbt demo or a field is missing or malformed (an old-layout
    dataset: naming ``fcbt demo upgrade``)."""
    from fcbt.demos.validate_info import demo_info

    return demo_info(Path(root), episode)


def compact_data_files(root: str | Path) -> None:
    """Recompress the dataset's frame files losslessly: each depth frame as a deflate TIFF with the
    floating-point predictor (about a 25th of LeRobot's raw TIFF, bit-exact), the file with zstd. Each
    file is replaced atomically, so an interruption leaves the old file in place; lerobot reads either."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from fcbt.demos.frame_codec import compact_depth_tiff

    for path in sorted((Path(root) / "data").glob("**/*.parquet")):
        table = pq.read_table(path)
        if DEPTH in table.column_names and pa.types.is_struct(table.schema.field(DEPTH).type):
            cells = table.column(DEPTH).to_pylist()
            packed = [{"bytes": compact_depth_tiff(cell["bytes"]), "path": cell["path"]} for cell in cells]
            index = table.column_names.index(DEPTH)
            table = table.set_column(index, table.schema.field(DEPTH), pa.array(packed, table.schema.field(DEPTH).type))
        partial = path.with_suffix(".parquet.partial")
        pq.write_table(table, partial, compression="zstd")
        partial.replace(path)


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
    info = read_info(root, episode)
    require_local_files(root, episode)
    from huggingface_hub.errors import OfflineModeIsEnabled
    from lerobot.datasets.lerobot_dataset import LeRobotDataset

    try:
        with hub_offline():
            dataset = LeRobotDataset(f"fcbt/{root.name}", root=root, episodes=[episode], depth_output_unit="m")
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
    """One item of a ``LeRobotDataset`` as the row ``typed_frames`` takes (RGB back to (H, W, C) uint8,
    the mask from LeRobot's ids / 255 back to uint8 ids, depth in metres)."""
    for key in (RGB, DEPTH, MASK):
        if item.get(key) is None:
            raise ValueError(f"an image of {key} is missing")
    return (
        (item[RGB].permute(1, 2, 0).numpy() * 255.0).round().astype(np.uint8),
        item[DEPTH].numpy()[0],
        (item[MASK].numpy()[0] * 255.0).round().astype(np.uint8),
        item[STATE].numpy(),
        item[ACTION].numpy(),
        item[TIME],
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
    rgb_video: bool = False,
) -> DemoInfo:
    """Write episodes of frames (dicts of RGB, depth, mask, state and action arrays plus ``"task"``) as
    a new demo dataset; the frames are ``1 / fps`` apart.

    ``keyframes`` are the source's own servo keyframes, if it chose them; ``rgb_video``: RGB as LeRobot's
    (lossy) video instead of PNG frames. An existing ``out`` is an
    error unless ``overwrite``; ``out`` may not be, contain or lie inside one of ``sources`` (what the
    episodes are read from). All or nothing: if anything fails, before or while writing (an error the
    frames raise as they are produced included), nothing is left at ``out`` and an existing dataset
    there stays as it was.
    """
    from fcbt.demos.atomic_write import staged_folder
    from fcbt.demos.dataset_writer import check_fps, checked_frame, lerobot_frame, staged_dataset

    out = Path(out)
    fps = check_fps(fps)
    metadata = demo_metadata(camera, object_names, keyframes)
    with (
        staged_folder(out, overwrite, sources) as staged,
        staged_dataset(staged, demo_features(camera, rgb_video), fps) as dataset,
    ):
        for number, frames in enumerate(episodes):
            for index, frame in enumerate(frames):
                checked = checked_frame(frame, f"{out}: episode {number}, frame {index}")
                dataset.add_frame(lerobot_frame(checked, metadata, index / fps))
            if not dataset.has_pending_frames():
                raise DemoDatasetError(f"{out}: episode {number} has no frames")
            dataset.save_episode()
    return read_info(out)
