"""Record demonstrations on the cell a lab file describes, while a person hand-guides the arm or drives it
with a teleoperator (``fcbt.hw.teleop``), as an fcbt demo dataset.

Every frame is one observation of the cell (the camera's frame with the arm's pose at its timestamp and
the finger opening), then the teleoperator's command for it: the motion, through the driver's safety
layer, and the gripper command. The frame's action is the motion the TCP made to the next frame's pose
(hand-guided or commanded alike) with the gripper command, as fcbt's converters write it. Each finished
episode is written durably before the next one begins, as ``fcbt record`` does in the simulator: an
interruption or failure loses only the episode in progress. The frames carry no masks (the real camera
has no segmentation): ``fcbt demo mask`` proposes them.
"""

from __future__ import annotations

from collections.abc import Callable
from contextlib import ExitStack
from pathlib import Path

import numpy as np

from fcbt.demos.atomic_write import check_output_path, staged_folder
from fcbt.demos.convert.checks import motion_actions
from fcbt.demos.dataset import read_info
from fcbt.demos.dataset_writer import checked_frame, lerobot_frame, staged_dataset
from fcbt.demos.schema import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    DemoDatasetError,
    DemoInfo,
    demo_features,
    demo_metadata,
    state_vector,
)
from fcbt.errors import FcbtError
from fcbt.hw.robot import Observation
from fcbt.hw.teleop import CLOSE, OPEN, Teleop
from fcbt.interrupt import uninterrupted
from fcbt.lab.cell import Emulators, connected
from fcbt.lab.lab_file import LabConfig
from fcbt.perception.camera import CameraModel

EMULATED_FOVY_DEG = 42.0  # the emulated wrist camera's vertical field of view when no demo gives one


class DemonstrationTooLongError(FcbtError, RuntimeError):
    """A demonstration ran past its frame limit without the teleoperator ending it."""


def _demonstrate(robot, teleop: Teleop, max_frames: int) -> tuple[list[Observation], list[float]]:
    """The observations of one demonstration and the gripper command after each, the last one a hold."""
    observations, commands = [], []
    while True:
        observation = robot.observe()
        command = teleop.command(observation)
        observations.append(observation)
        commands.append(command.gripper)
        if command.T_tcp_motion is not None:
            robot.move_tcp(command.T_tcp_motion)
        if command.gripper == CLOSE:
            robot.close_gripper()
        elif command.gripper == OPEN:
            robot.open_gripper()
        if command.done:
            return observations, commands
        if len(observations) >= max_frames:
            raise DemonstrationTooLongError(f"the demonstration was not ended within {max_frames} frames")


def _frames(observations: list[Observation], commands: list[float], task: str) -> list[dict]:
    actions = motion_actions([o.T_base_tcp for o in observations], commands)
    return [
        {
            RGB: observation.rgb,
            DEPTH: observation.depth,
            MASK: np.zeros(observation.depth.shape, np.uint8),
            STATE: state_vector(observation.T_base_tcp, observation.gripper_width_m),
            ACTION: action,
            "task": task,
        }
        for observation, action in zip(observations, actions, strict=True)
    ]


def record_on_lab(
    lab: LabConfig,
    out: str | Path,
    teleop_for: Callable[[Emulators | None], Teleop],
    task: str,
    episodes: int = 1,
    fps: int = 10,
    overwrite: bool = False,
    max_frames: int = 3000,
    progress: Callable[[str], None] = print,
) -> DemoInfo:
    """Record ``episodes`` demonstrations on the lab's cell into ``out``, each driven by the teleoperator
    ``teleop_for`` makes for it (given the emulators in an emulated cell, None on the real one). ``fps``: the
    dataset's nominal frame rate (fcbt keeps each frame's own time too)."""
    out = Path(out)
    if episodes < 1:
        raise DemoDatasetError(f"{out}: episodes must be at least 1, got {episodes}")
    check_output_path(out, overwrite)
    fovy = np.deg2rad(EMULATED_FOVY_DEG)
    emulated_camera = CameraModel.from_fov(fovy, lab.camera.width, lab.camera.height)
    with connected(lab, emulated_camera) as (robot, emulators):
        camera = robot.frame_source.camera
        features, metadata = demo_features(camera), demo_metadata(camera, ())
        for number in range(1, episodes + 1):
            teleop = teleop_for(emulators)
            with staged_folder(out, overwrite or number > 1) as staged, ExitStack() as writing:
                dataset = writing.enter_context(staged_dataset(staged, features, fps, "kuka_iiwa", resume=number > 1))
                observations, commands = _demonstrate(robot, teleop, max_frames)
                started_s = observations[0].timestamp_s
                where = f"{out}: episode {number - 1}"
                for observation, frame in zip(observations, _frames(observations, commands, task), strict=True):
                    time_s = observation.timestamp_s - started_s
                    dataset.add_frame(lerobot_frame(checked_frame(frame, where), metadata, time_s))
                with uninterrupted():  # a signal now waits until the episode is written and committed
                    dataset.save_episode()
                    writing.close()
                    progress(f"episode {number}/{episodes} saved ({len(observations)} frames)")
    return read_info(out)
