"""The schema of fcbt's demo datasets (LeRobot format v3.0): feature names, the typed frame and info, the metadata.

Features (schema version ``SCHEMA_VERSION``), in LeRobot's own conventions:

- ``observation.images.wrist``: image (H, W, 3), the wrist RGB, PNG frames (lossless); LeRobot's
  image-to-video conversion may turn it into a video feature, which fcbt reads too;
- ``observation.depth.wrist``: LeRobot's raw depth image (H, W, 1), ``info`` ``is_depth_map: true``
  and ``depth_unit: "m"``: float32 metres, 0 = invalid, stored as lossless float TIFF frames (bit-exact;
  FrameAlign needs mm-level depth); a stored NaN, infinity or negative depth reads as 0, invalid;
- ``observation.mask.wrist``: image (H, W, 1) of object ids, 0 = background, i = ``object_names[i - 1]``
  (an image, so LeRobot types it VISUAL, not state): a palette PNG whose indices are the ids' codes, each
  id's bits in reverse order (1 -> 128, 2 -> 64, 3 -> 192, ...; ``fcbt.demos.frame_codec``), and whose
  palette gives each id its own colour. LeRobot's items give the mask as code / 255 (its viewer shows
  the objects as distinct greys), whatever converts the PNG to RGB the colours. Its statistics in
  ``meta/stats.json`` and the episodes' are fcbt's (``fcbt.demos.mask_stats``): one channel, (1, 1, 1),
  of the values the items give (code / 255) over every pixel of every frame, not LeRobot's three
  channels of the palette's colours. Schema 2 stored the ids themselves as 8-bit grey PNGs, with
  LeRobot's (3, 1, 1) statistics of them; fcbt reads it (``READABLE_VERSIONS``), and
  ``fcbt demo upgrade`` rewrites it in schema 3;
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

import json
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from fcbt.errors import FcbtError
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

SCHEMA_VERSION = 3
READABLE_VERSIONS = (2, SCHEMA_VERSION)  # schema 2: masks of the ids themselves (grey PNGs)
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
    schema_version: int = SCHEMA_VERSION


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
