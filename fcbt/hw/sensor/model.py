"""A camera sensor model: an observation as a named real RGB-D camera would have delivered it.

``SensorModel.apply`` takes one rendered ``Observation`` (perfect colour and depth) and returns it with the
preset's depth and colour effects; the pose, gripper, camera model, timestamp and segmentation are kept. It
remembers the previous observation's pose and timestamp (for the motion blur of the arm's motion during the
exposure) and the colour drift; its numpy Generator is seeded, so the same seed gives the same frames.
The ``ideal`` preset returns the observation itself.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fcbt.hw.robot import Observation
from fcbt.hw.sensor.colour import ColourDrift, apply_colour, exposure_image_motion, motion_blur_kernel
from fcbt.hw.sensor.depth import apply_depth
from fcbt.hw.sensor.presets import SensorPreset, preset, preset_names
from fcbt.perception import se3

__all__ = ["SensorModel", "make_sensor", "preset_names"]


class SensorModel:
    """Applies a ``SensorPreset`` to observations, one after another (stateful: blur and colour drift)."""

    def __init__(self, sensor: SensorPreset, seed: int = 0) -> None:
        self.preset = sensor
        self.seed = seed
        self.reset()

    def reset(self, episode_seed: int | None = None) -> None:
        """Forget the previous frame and the colour drift; restart the random stream from the model's seed
        (and an episode's seed, so an episode's frames do not depend on the episodes before it)."""
        entropy = [self.seed] if episode_seed is None else [self.seed, episode_seed]
        self.rng = np.random.default_rng(np.random.SeedSequence(entropy))
        self.drift = ColourDrift()
        self._previous: tuple[np.ndarray, float] | None = None

    def apply(self, observation: Observation) -> Observation:
        """The observation as this camera would have seen it."""
        if self.preset.depth is None and self.preset.colour is None:
            return observation
        T_base_cam = observation.T_base_cam
        depth, rgb = observation.depth, observation.rgb
        if self.preset.depth is not None:
            depth = apply_depth(observation.depth, observation.rgb, observation.camera, self.preset.depth, self.rng)
        if self.preset.colour is not None:
            self.drift = self.drift.step(self.preset.colour, self.rng)
            kernel = motion_blur_kernel(self.exposure_motion_px(observation))
            rgb = apply_colour(observation.rgb, self.preset.colour, self.drift, kernel, self.rng)
        self._previous = (T_base_cam, observation.timestamp_s)
        return dataclasses.replace(observation, rgb=rgb, depth=depth)

    def exposure_motion_px(self, observation: Observation) -> np.ndarray:
        """Mean image motion (du, dv) during this frame's exposure, from the camera's motion since the previous
        frame at constant velocity: the fraction exposure / time-between-frames of it (at most all of it)."""
        if self._previous is None or self.preset.colour is None:
            return np.zeros(2)
        T_base_cam_previous, previous_time_s = self._previous
        elapsed_s = observation.timestamp_s - previous_time_s
        if not elapsed_s > 0:
            elapsed_s = self.preset.colour.frame_period_s
        fraction = min(1.0, self.preset.colour.exposure_s / elapsed_s)
        T_now_previous = se3.invert(observation.T_base_cam) @ T_base_cam_previous
        T_now_start = se3.scale_transform(T_now_previous, fraction)
        return exposure_image_motion(observation.depth, observation.camera, T_now_start)


def make_sensor(sensor: str | SensorPreset, seed: int = 0) -> SensorModel:
    """The sensor model of a preset, or of a named one (see ``preset_names()``), seeded."""
    return SensorModel(preset(sensor) if isinstance(sensor, str) else sensor, seed)
