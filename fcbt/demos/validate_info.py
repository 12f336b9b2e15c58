"""A demo dataset's ``meta/info.json`` and an episode's ``fcbt.metadata``, checked field by field before
anything reads frames.

Every problem is a ``DemoDatasetError`` that names the file and the field (``fps``,
``fcbt.metadata.camera_K``, ...) and says what is wrong with the value. A dataset in the old layout
(schema 1: depth and masks as arrays, the metadata in the depth feature's ``info``) is an error that
says to run ``fcbt demo upgrade``.
"""

from __future__ import annotations

import json
import re
import reprlib
import shlex
import string
from pathlib import Path, PurePosixPath

import numpy as np

from fcbt.demos.schema import (
    ACTION,
    DEPTH,
    MASK,
    METADATA,
    READABLE_VERSIONS,
    RGB,
    SCHEMA_VERSION,
    STATE,
    TIME,
    DemoDatasetError,
    DemoInfo,
)
from fcbt.perception.camera import CameraModel

INFO_FILE = Path("meta") / "info.json"
MAX_INFO_BYTES = 16 * 2**20
DEFAULT_DATA_PATH = "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
DEPTH_INFO = f"features.{DEPTH}.info"
MAX_METADATA_BYTES = 2**20
RIGID_ATOL = 1e-3  # a calibration stored to 4 decimals passes, a scale or shear of 0.2 % does not
_shown = reprlib.Repr(maxstring=60, maxother=60, maxlist=6, maxlevel=2).repr


class InfoFieldError(DemoDatasetError):
    """A field of ``meta/info.json`` or of an episode's metadata is missing or has a value of the wrong kind."""

    def __init__(self, path: Path | str, field: str, problem: str) -> None:
        super().__init__(f"{path}: {field} {problem}")


class OldLayoutError(DemoDatasetError):
    """The dataset is in an older fcbt layout; the message names the command that upgrades it."""


def _text(matrix: np.ndarray) -> str:
    """A matrix on one line, to 6 significant digits."""
    return " ".join(np.array2string(matrix, precision=6, suppress_small=True).split())


def _is_number(value: object) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _integer(path: Path, mapping: dict, name: str, minimum: int, prefix: str = "") -> int:
    """``mapping[name]`` as an integer >= ``minimum``; ``prefix`` places the field in the file."""
    field = f"{prefix}{name}"
    if name not in mapping:
        raise InfoFieldError(path, field, "is missing")
    value = mapping[name]
    if not isinstance(value, int) or isinstance(value, bool) or value < minimum:
        raise InfoFieldError(path, field, f"must be an integer >= {minimum}, got {_shown(value)}")
    return value


def _matrix(path: Path, value: object, field: str, rows: int, columns: int) -> np.ndarray:
    """A ``rows`` x ``columns`` matrix of finite numbers given as a list of lists."""
    wanted = f"must be a {rows}x{columns} list of lists of finite numbers, got {_shown(value)}"
    if not isinstance(value, list) or len(value) != rows:
        raise InfoFieldError(path, field, wanted)
    for row in value:
        if not isinstance(row, list) or len(row) != columns or not all(_is_number(x) for x in row):
            raise InfoFieldError(path, field, wanted)
    matrix = np.array(value, dtype=float)
    if not np.all(np.isfinite(matrix)):
        raise InfoFieldError(path, field, f"must hold finite numbers only, got {_text(matrix)}")
    return matrix


def _intrinsics(path: Path, value: object) -> np.ndarray:
    field = f"{METADATA}.camera_K"
    K = _matrix(path, value, field, 3, 3)
    if K[0, 0] <= 0 or K[1, 1] <= 0:
        raise InfoFieldError(path, field, f"must have positive focal lengths, got fx {K[0, 0]} and fy {K[1, 1]}")
    if K[1, 0] != 0 or K[2].tolist() != [0.0, 0.0, 1.0]:
        raise InfoFieldError(path, field, f"must be a pinhole matrix [[fx s cx] [0 fy cy] [0 0 1]], got {_text(K)}")
    return K


def rigid_problem(T: np.ndarray) -> str | None:
    """What keeps a finite 4x4 matrix from being a rigid transform, or None if it is one."""
    R = T[:3, :3]
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=RIGID_ATOL):
        return f"must have the last row [0 0 0 1], got {_text(T[3])}"
    if not np.allclose(R.T @ R, np.eye(3), atol=RIGID_ATOL):
        return f"must have an orthonormal rotation, got {_text(R)}"
    if not np.isclose(np.linalg.det(R), 1.0, atol=RIGID_ATOL):
        return f"must have a rotation with determinant +1 (not a reflection), got {np.linalg.det(R):.6g}"
    return None


def _pose(path: Path, value: object) -> np.ndarray:
    field = f"{METADATA}.T_tcp_cam"
    T = _matrix(path, value, field, 4, 4)
    problem = rigid_problem(T)
    if problem:
        raise InfoFieldError(path, field, problem)
    return T


def _names(path: Path, value: object) -> tuple[str, ...]:
    field = f"{METADATA}.object_names"
    if not isinstance(value, list) or not all(isinstance(name, str) and name.strip() for name in value):
        raise InfoFieldError(path, field, f"must be a list of non-empty strings, got {_shown(value)}")
    repeated = sorted({name for name in value if value.count(name) > 1})
    if repeated:
        raise InfoFieldError(path, field, f"must name each object once, got {repeated} more than once")
    return tuple(value)


def _keyframes(path: Path, value: object, n_frames: int) -> tuple[int, ...]:
    field = f"{METADATA}.keyframes"
    if not isinstance(value, list) or not all(isinstance(k, int) and not isinstance(k, bool) for k in value):
        raise InfoFieldError(path, field, f"must be a list of integer frame indices, got {_shown(value)}")
    if any(k < 0 or k >= n_frames for k in value) or any(a >= b for a, b in zip(value, value[1:], strict=False)):
        raise InfoFieldError(path, field, f"must be increasing frame indices in 0..{n_frames - 1}, got {_shown(value)}")
    return tuple(value)


def _check_layout(path: Path, features: dict) -> None:
    """OldLayoutError if the features are those of schema 1 (depth an array with the metadata in its info)."""
    depth = features.get(DEPTH)
    depth_info = depth.get("info") if isinstance(depth, dict) else None
    if isinstance(depth_info, dict) and "fcbt_schema_version" in depth_info:
        command = f"fcbt demo upgrade {shlex.quote(str(path.parent.parent))}"
        raise OldLayoutError(
            f"{path}: an fcbt demo in the old layout (schema {_shown(depth_info['fcbt_schema_version'])}), this fcbt "
            f"reads schema {SCHEMA_VERSION}; upgrade it in place with `{command}`"
        )


def _features(path: Path, info: dict) -> dict:
    """The ``features`` object: every feature an object with a dtype and a shape, the demo's present."""
    features = info.get("features")
    if not isinstance(features, dict):
        raise InfoFieldError(path, "features", f"must be an object of features, got {_shown(features)}")
    _check_layout(path, features)
    for name, spec in features.items():
        if not isinstance(spec, dict) or not isinstance(spec.get("dtype"), str):
            raise InfoFieldError(path, f"features.{name}", f"must be an object with a string dtype, got {_shown(spec)}")
        shape = spec.get("shape")
        if not isinstance(shape, list) or not all(isinstance(n, int) and not isinstance(n, bool) for n in shape):
            raise InfoFieldError(path, f"features.{name}.shape", f"must be a list of integers, got {_shown(shape)}")
    for key in (RGB, DEPTH, MASK, STATE, ACTION, TIME, METADATA):
        if key not in features:
            raise DemoDatasetError(
                f"{path}: feature {key!r} is missing (an fcbt demo needs it; was it removed with lerobot-edit-dataset?)"
            )
    return features


def _data_path(path: Path, info: dict) -> str:
    """The data file template: a relative path inside the dataset with only chunk and file index fields
    (each at most a zero-padded width of one digit, as in ``{chunk_index:03d}``)."""
    template = info.get("data_path", DEFAULT_DATA_PATH)
    wanted = f"must be a relative path template like {DEFAULT_DATA_PATH!r}, got {_shown(template)}"
    try:
        fields = [(name, spec, conversion) for _, name, spec, conversion in string.Formatter().parse(template)]
    except (AttributeError, TypeError, ValueError):
        raise InfoFieldError(path, "data_path", wanted) from None
    for name, spec, conversion in fields:
        if name is not None and (
            name not in ("chunk_index", "file_index") or conversion or not re.fullmatch(r"(0?\d)?d?", spec)
        ):
            raise InfoFieldError(path, "data_path", wanted)
    parts = PurePosixPath(template.format(chunk_index=0, file_index=0)).parts
    if not parts or parts[0] == "/" or ".." in parts:
        raise InfoFieldError(path, "data_path", wanted)
    return template


def info_json(root: Path) -> dict:
    """The dataset's ``meta/info.json`` as a checked JSON object (its features and file layout checked too)."""
    path = Path(root) / INFO_FILE
    if not path.is_file():
        raise DemoDatasetError(f"{root}: not a LeRobot dataset (no meta/info.json; file missing: {path})")
    if path.stat().st_size > MAX_INFO_BYTES:
        raise DemoDatasetError(f"{path}: larger than {MAX_INFO_BYTES // 2**20} MiB, not a demo's info file")
    try:
        info = json.loads(path.read_bytes().decode("utf-8"))
    except OSError as error:
        raise DemoDatasetError(f"{path}: cannot be read ({error.strerror or error})") from error
    except UnicodeDecodeError as error:
        raise DemoDatasetError(f"{path}: is not UTF-8 text (byte {error.start}), not valid JSON") from error
    except (ValueError, RecursionError) as error:
        raise DemoDatasetError(f"{path}: is not valid JSON ({error})") from error
    if not isinstance(info, dict):
        raise DemoDatasetError(f"{path}: must be a JSON object, got {type(info).__name__} {_shown(info)}")
    version = info.get("codebase_version")
    if not isinstance(version, str) or not version.startswith("v3."):
        raise InfoFieldError(path, "codebase_version", f"must be a LeRobot v3 version, got {_shown(version)}")
    _features(path, info)
    _data_path(path, info)
    return info


def _camera(where: str, metadata: dict) -> CameraModel:
    width = _integer(where, metadata, "camera_width", 1, f"{METADATA}.")
    height = _integer(where, metadata, "camera_height", 1, f"{METADATA}.")
    for name in ("camera_K", "T_tcp_cam"):
        if name not in metadata:
            raise InfoFieldError(where, f"{METADATA}.{name}", "is missing")
    return CameraModel(
        K=_intrinsics(where, metadata["camera_K"]),
        width=width,
        height=height,
        T_tcp_cam=_pose(where, metadata["T_tcp_cam"]),
    )


def _check_depth(path: Path, features: dict) -> None:
    """The depth feature is LeRobot's depth map in metres."""
    depth_info = features[DEPTH].get("info")
    if not isinstance(depth_info, dict) or depth_info.get("is_depth_map") is not True:
        raise InfoFieldError(path, DEPTH_INFO, f"must mark a depth map (is_depth_map: true), got {_shown(depth_info)}")
    if depth_info.get("depth_unit") != "m":
        raise InfoFieldError(
            path,
            f"{DEPTH_INFO}.depth_unit",
            f"must be 'm' (depth in metres), got {_shown(depth_info.get('depth_unit'))}",
        )


def _check_shapes(path: Path, features: dict) -> tuple[int, int]:
    """The image size the features declare; DemoDatasetError if a feature has another type or shape."""
    size = list(features[DEPTH]["shape"][:2])
    expected = {
        RGB: (("image", "video"), [*size, 3]),
        DEPTH: (("image",), [*size, 1]),
        MASK: (("image",), [*size, 1]),
        STATE: (("float32",), [8]),
        ACTION: (("float32",), [7]),
        TIME: (("float32",), [1]),
        METADATA: (("string",), [1]),
    }
    for key, (dtypes, shape) in expected.items():
        if list(features[key]["shape"]) != shape:
            raise DemoDatasetError(f"{path}: feature {key!r} has shape {features[key]['shape']}, expected {shape}")
        if features[key]["dtype"] not in dtypes:
            wanted = " or ".join(repr(d) for d in dtypes)
            raise InfoFieldError(path, f"features.{key}.dtype", f"must be {wanted}, got {features[key]['dtype']!r}")
    return size[0], size[1]


def _metadata_cells(root: Path, info: dict, episode: int) -> tuple[Path, list]:
    """The episode's data file and the ``fcbt.metadata`` cells of its frames there."""
    import pyarrow as pa
    import pyarrow.compute as pc
    import pyarrow.parquet as pq

    from fcbt.demos.episode_files import episode_data_file

    data_file = episode_data_file(root, episode, info.get("data_path", DEFAULT_DATA_PATH))
    if not data_file.is_file():
        raise DemoDatasetError(f"file missing: {data_file}")
    try:
        table = pq.read_table(data_file, columns=["episode_index", METADATA])
    except (OSError, pa.ArrowException) as error:
        raise DemoDatasetError(f"{data_file}: not a readable parquet file with {METADATA} ({error})") from error
    rows = table.filter(pc.equal(table["episode_index"], episode))
    return data_file, pc.unique(rows[METADATA]).to_pylist()


def episode_metadata(root: Path, info: dict, episode: int) -> tuple[str, dict]:
    """Where an episode's ``fcbt.metadata`` is (for messages) and its JSON object, the same on every frame."""
    data_file, cells = _metadata_cells(root, info, episode)
    where = f"{data_file} (episode {episode})"
    if not cells:
        raise DemoDatasetError(f"{root}: episode {episode} has no frames in {data_file}")
    if len(cells) > 1:
        raise DemoDatasetError(f"{where}: {METADATA} differs between the episode's frames ({len(cells)} values)")
    cell = cells[0]
    if not isinstance(cell, str) or len(cell) > MAX_METADATA_BYTES:
        raise InfoFieldError(where, METADATA, f"must be a JSON object of at most {MAX_METADATA_BYTES} bytes")
    try:
        metadata = json.loads(cell)
    except (ValueError, RecursionError) as error:
        raise InfoFieldError(where, METADATA, f"is not valid JSON ({error})") from error
    if not isinstance(metadata, dict):
        raise InfoFieldError(where, METADATA, f"must be a JSON object, got {_shown(metadata)}")
    version = metadata.get("fcbt_schema_version")
    if type(version) is not int or version not in READABLE_VERSIONS:
        readable = " and ".join(str(readable) for readable in READABLE_VERSIONS)
        raise DemoDatasetError(f"{where}: fcbt schema version {_shown(version)}, this fcbt reads {readable}")
    sensor = metadata.get("sensor", "")
    if not isinstance(sensor, str):
        raise InfoFieldError(where, f"{METADATA}.sensor", f"must be a string, got {_shown(sensor)}")
    return where, metadata


def metadata_fields(where: str, metadata: dict, n_frames: int) -> tuple[CameraModel, tuple[str, ...], tuple[int, ...]]:
    """The camera model, object names and keyframes of an episode's metadata, checked (``where``: the
    file the messages name)."""
    return (
        _camera(where, metadata),
        _names(where, metadata.get("object_names", [])),
        _keyframes(where, metadata.get("keyframes", []), n_frames),
    )


def demo_info(root: Path, episode: int = 0) -> DemoInfo:
    """The demo's size and ``episode``'s camera model, object names and keyframes, checked."""
    info = info_json(root)
    path = Path(root) / INFO_FILE
    features = info["features"]
    _check_depth(path, features)
    height, width = _check_shapes(path, features)
    n_frames = _integer(path, info, "total_frames", 0)
    n_episodes = _integer(path, info, "total_episodes", 0)
    fps = _integer(path, info, "fps", 1)
    if not 0 <= episode < n_episodes:
        raise DemoDatasetError(f"{root}: episode {episode} outside 0..{n_episodes - 1}")
    where, metadata = episode_metadata(Path(root), info, episode)
    camera, object_names, keyframes = metadata_fields(where, metadata, n_frames)
    if (camera.height, camera.width) != (height, width):
        raise DemoDatasetError(
            f"{where}: the camera is {camera.width}x{camera.height}, the image features {width}x{height}"
        )
    return DemoInfo(
        camera=camera,
        object_names=object_names,
        fps=fps,
        n_episodes=n_episodes,
        n_frames=n_frames,
        keyframes=keyframes,
        sensor=metadata.get("sensor", ""),
        schema_version=metadata["fcbt_schema_version"],
    )
