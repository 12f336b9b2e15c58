"""``SensorRobot``: any ``Robot`` whose wrist camera is a named real RGB-D camera (a ``SensorModel``).

``observe`` and ``reset`` return the sensor's version of the wrapped robot's observation; motions, gripper
commands, stopping and closing go to the wrapped robot unchanged, and so does every other attribute.
``SensorSimRobot`` also names a simulated robot's extras (``hold``, ``task_success``, ...), so that a wrapped
``SimRobot`` is still one for ``isinstance`` (which does not see attributes that ``__getattr__`` provides).
"""

from __future__ import annotations

import numpy as np

from fcbt.hw.robot import Observation, Robot
from fcbt.hw.safety import MotionReport
from fcbt.hw.sensor.model import SensorModel, make_sensor
from fcbt.hw.sensor.presets import SensorPreset
from fcbt.hw.sim.protocol import SimRobot


class SensorRobot:
    """A ``Robot`` that sees through a sensor model."""

    def __init__(self, robot: Robot, sensor: SensorModel) -> None:
        self.robot = robot
        self.sensor = sensor

    def observe(self) -> Observation:
        return self.sensor.apply(self.robot.observe())

    def reset(self, seed: int | None = None) -> Observation:
        """A new episode of the wrapped robot; the sensor restarts too (its stream from its seed and ``seed``)."""
        self.sensor.reset(seed)
        return self.sensor.apply(self.robot.reset(seed))

    def move_tcp(self, motion: np.ndarray) -> MotionReport:
        return self.robot.move_tcp(motion)

    def set_gripper(self, width_m: float) -> None:
        self.robot.set_gripper(width_m)

    def open_gripper(self) -> None:
        self.robot.open_gripper()

    def close_gripper(self) -> None:
        self.robot.close_gripper()

    def stop(self) -> None:
        self.robot.stop()

    def close(self) -> None:
        self.robot.close()

    def __getattr__(self, name: str):
        if name in ("robot", "sensor"):  # not set yet (copying, unpickling): no recursion
            raise AttributeError(name)
        return getattr(self.robot, name)

    def __enter__(self) -> SensorRobot:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()


class SensorSimRobot(SensorRobot):
    """A ``SensorRobot`` around a ``SimRobot``, and a ``SimRobot`` itself."""

    def hold(self, steps: int) -> None:
        self.robot.hold(steps)

    def task_success(self) -> bool:
        return self.robot.task_success()

    def T_world_object(self) -> np.ndarray:
        return self.robot.T_world_object()

    def localisation_error(self) -> tuple[float, float] | None:
        return self.robot.localisation_error()


def with_sensor(robot: Robot, sensor: str | SensorPreset, seed: int = 0) -> SensorRobot:
    """``robot`` seen through a camera preset or a named one (``ideal``: its observations unchanged); a
    ``SensorSimRobot`` if ``robot`` is a ``SimRobot``."""
    wrapper = SensorSimRobot if isinstance(robot, SimRobot) else SensorRobot
    return wrapper(robot, make_sensor(sensor, seed))
