"""Camera sensor models: robot observations as named real RGB-D cameras would have seen them.

``with_sensor(robot, "sr300", seed)`` wraps any ``Robot``; ``preset_names()`` lists the cameras; the presets
and where their numbers come from are in ``presets.py`` and ``docs/sensors.md``.
"""

from fcbt.hw.sensor.model import SensorModel, make_sensor
from fcbt.hw.sensor.presets import PRESETS, SensorPreset, preset, preset_names
from fcbt.hw.sensor.robot import SensorRobot, SensorSimRobot, with_sensor

__all__ = [
    "PRESETS",
    "SensorModel",
    "SensorPreset",
    "SensorRobot",
    "SensorSimRobot",
    "make_sensor",
    "preset",
    "preset_names",
    "with_sensor",
]
