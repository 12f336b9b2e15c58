"""The interface every robot backend offers to the behaviour-tree leaves.

Leaves talk only to ``Robot``, so that one tree runs unchanged in simulation, on recorded data and
on the real arm. Poses are ``T_base_tcp`` (the TCP in the robot base frame); motions are relative
moves of the TCP expressed in its own current frame.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from fcbt.hw.safety import MotionReport, UnsafeCommandError, validate_command
from fcbt.perception.camera import CameraModel
from fcbt.perception.rgbd import RGBDFrame


@dataclass(frozen=True)
class Observation:
    """One synchronous observation of the robot and its wrist camera.

    rgb: HxWx3 uint8; depth: HxW float32 metres, 0 = invalid; segmentation: HxW int32 object ids
    (-1 = none) where the backend knows them; camera: K, image size and ``T_tcp_cam``;
    T_base_tcp: the TCP pose in the robot base frame; gripper_width_m: measured finger opening;
    timestamp_s: when the frame was taken (the backend's clock).
    """

    rgb: np.ndarray
    depth: np.ndarray
    camera: CameraModel
    T_base_tcp: np.ndarray
    gripper_width_m: float
    timestamp_s: float
    segmentation: np.ndarray | None = None

    @property
    def frame(self) -> RGBDFrame:
        """The RGB-D frame of this observation (validated)."""
        return RGBDFrame(self.rgb, self.depth, self.camera)

    @property
    def T_base_cam(self) -> np.ndarray:
        """The camera pose in the robot base frame."""
        return self.T_base_tcp @ self.camera.T_tcp_cam


def command_as_transform(motion: object) -> object:
    """The command as the transform ``validate_command`` makes of it, or as given if it is not a valid one,
    so that the safety layer rejects it (and says why) instead of a backend raising mid-tick."""
    try:
        return validate_command(motion)
    except UnsafeCommandError:
        return motion


@runtime_checkable
class Robot(Protocol):
    """A robot arm with a parallel gripper and an eye-in-hand RGB-D camera.

    Every motion goes through the backend's ``SafetyLayer``; a command over a limit is clipped and
    the returned ``MotionReport`` says so. Use a robot as a context manager: leaving the block, by
    return, exception or Ctrl-C, stops the arm and closes the connection.
    """

    def observe(self) -> Observation:
        """The current observation."""
        ...

    def move_tcp(self, motion: np.ndarray) -> MotionReport:
        """Move the TCP by a relative motion in its own frame (see ``fcbt.hw.safety.validate_command``)."""
        ...

    def set_gripper(self, width_m: float) -> None:
        """Command the finger opening (metres); returns once the command is sent, not when it is reached."""
        ...

    def open_gripper(self) -> None:
        """Open the gripper fully."""
        ...

    def close_gripper(self) -> None:
        """Close the gripper (grasp)."""
        ...

    def stop(self) -> None:
        """Stop all motion now."""
        ...

    def reset(self, seed: int | None = None) -> Observation:
        """Start a new episode (a new randomised world where that makes sense) and observe it."""
        ...

    def close(self) -> None:
        """Stop and release the robot; idempotent."""
        ...

    def __enter__(self) -> Robot: ...

    def __exit__(self, *exc_info) -> None: ...
