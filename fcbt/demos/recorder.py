"""Record demonstrations in simulation: a task world's scripted expert, written as an fcbt LeRobot dataset.

Every command the expert sends (motions, gripper commands, holds) is preceded by an observation; the
frame stored is that observation with the command as its action (the motion as sent, after the
safety layer). A last frame, with a hold as its action, shows where the last command left the robot.
An episode is saved only when complete. The dataset is built in a staging folder next to the output
and renamed into place when the recording ends, however it ends: an interruption or failure (Ctrl-C,
SIGTERM raised as an exception, a failing expert) discards the episode in progress and writes the
episodes finished before it; with none finished, nothing is written and an existing dataset stays.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from fcbt.demos.atomic_write import staged_folder
from fcbt.demos.dataset import (
    ACTION,
    DEPTH,
    MASK,
    RGB,
    STATE,
    DemoDatasetError,
    DemoInfo,
    action_vector,
    demo_features,
    read_info,
    state_vector,
)
from fcbt.demos.dataset_writer import checked_frame, staged_dataset
from fcbt.hw.sim.catalogue import TASKS

NOT_OBJECTS = {"table", "left_eef_target", "right_eef_target", "robot0_base"}


class RecordingRobot:
    """Wraps a robot for an expert: observes before each command and hands (observation, action) on."""

    def __init__(self, robot, on_frame: Callable[[object, np.ndarray], None]) -> None:
        self._robot = robot
        self._on_frame = on_frame

    def __getattr__(self, name: str):
        return getattr(self._robot, name)

    def _gripper_command(self, command: float, act: Callable[[], None]) -> None:
        observation = self._robot.observe()
        act()
        self._on_frame(observation, action_vector(np.eye(4), command))

    def move_tcp(self, motion):
        observation = self._robot.observe()
        report = self._robot.move_tcp(motion)
        self._on_frame(observation, action_vector(report.T_tcp_sent, self._robot._gripper_action))
        return report

    def open_gripper(self) -> None:
        self._gripper_command(-1.0, self._robot.open_gripper)

    def close_gripper(self) -> None:
        self._gripper_command(1.0, self._robot.close_gripper)

    def set_gripper(self, width_m: float) -> None:
        self._gripper_command(0.0, lambda: self._robot.set_gripper(width_m))

    def hold(self, steps: int) -> None:
        for _ in range(steps):
            self._gripper_command(self._robot._gripper_action, lambda: self._robot.hold(1))


def _object_masks(robot) -> tuple[tuple[str, ...], np.ndarray]:
    """The world's object names and the lookup from segmentation ids to mask ids (1.., 0 elsewhere)."""
    objects = sorted((i, name) for name, i in robot.object_ids.items() if name not in NOT_OBJECTS)
    lookup = np.zeros(max(robot.object_ids.values()) + 2, np.uint8)  # segmentation -1 -> last entry -> 0
    for value, (object_id, _) in enumerate(objects, start=1):
        lookup[object_id] = value
    return tuple(name for _, name in objects), lookup


def _record_episodes(robot, dataset, task: str, seeds: range, progress: Callable[[str], None], add_frame) -> None:
    """Run the task's expert once per seed, saving each complete episode."""
    from fcbt.hw.sim import experts

    spec = TASKS[task]
    expert = getattr(experts, spec.expert)
    for number, seed in enumerate(seeds, start=1):
        robot.reset(seed=seed)
        if spec.displace_camera_first:
            experts.displace_camera(robot, np.random.default_rng(seed))
        if not expert(RecordingRobot(robot, add_frame)):
            raise RuntimeError(f"the {task} expert failed on seed {seed}; nothing saved for it")
        add_frame(robot.observe(), action_vector(np.eye(4), 0.0))  # where the last command left it
        dataset.save_episode()
        progress(f"episode {number}/{len(seeds)} saved (seed {seed})")


def _robot_config(env_name: str, width: int, height: int, fovy_deg: float | None, nominal: bool):
    """The simulated robot a recording runs on (``nominal``: the objects at their nominal spots and yaws)."""
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig
    from fcbt.hw.sim.task_worlds import TableWorld

    world = (("world", TableWorld(position_range_m=0.0, yaw_range_rad=0.0)),) if nominal else ()
    return RobosuiteConfig(env_name=env_name, width=width, height=height, camera_fovy_deg=fovy_deg, env_options=world)


def record_demo(
    task: str,
    out: Path,
    seed: int = 0,
    episodes: int = 1,
    width: int = 320,
    height: int = 240,
    overwrite: bool = False,
    progress: Callable[[str], None] = print,
    fovy_deg: float | None = None,
    nominal: bool = False,
    sensor: str = "ideal",
) -> DemoInfo:
    """Record ``episodes`` expert demonstrations of ``task`` (seeds ``seed``, ``seed + 1``, ...) into ``out``,
    with the wrist camera's vertical field of view ``fovy_deg`` (None: robosuite's default). ``nominal``:
    the objects stand at their nominal spots and yaws (the seed still varies the arm's start), so that a
    world's randomisation is the objects' displacement from the demonstration. ``sensor``: the camera
    preset the wrist frames are seen through (``fcbt.hw.sensor``; masks stay the simulator's segmentation)."""
    import fcbt.hw.sim.task_worlds  # noqa: F401  (registers the worlds with robosuite)
    from fcbt.hw.sensor import with_sensor
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA

    if task not in TASKS:
        raise ValueError(f"unknown task {task!r}, choose one of {sorted(TASKS)}")
    if episodes < 1:
        raise DemoDatasetError(f"{out}: episodes must be at least 1, got {episodes}")
    spec = TASKS[task]
    out = Path(out)
    config = _robot_config(spec.env_name, width, height, fovy_deg, nominal)
    with staged_folder(out, overwrite) as staged, RobosuiteIIWA(config) as simulated:
        robot = with_sensor(simulated, sensor, seed)
        object_names, mask_lookup = _object_masks(robot)
        features = demo_features(robot.camera, object_names, sensor=sensor)
        fps = robot.config.control_freq
        with staged_dataset(staged, features, fps, keep_saved=True, robot_type="kuka_iiwa") as dataset:

            def add_frame(observation, action: np.ndarray) -> None:
                frame = {
                    RGB: observation.rgb,
                    DEPTH: observation.depth,
                    MASK: mask_lookup[observation.segmentation],
                    STATE: state_vector(observation.T_base_tcp, observation.gripper_width_m),
                    ACTION: action,
                    "task": spec.description,
                }
                dataset.add_frame(checked_frame(frame, f"{out}: episode {dataset.meta.total_episodes}"))

            _record_episodes(robot, dataset, task, range(seed, seed + episodes), progress, add_frame)
    return read_info(out)
