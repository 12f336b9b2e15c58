"""A third-person view of the simulated world: one of its fixed cameras (robosuite's ``frontview``,
``agentview``, ...) rendered to RGB for a run's video and recording, small by default."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcbt.errors import FcbtError
from fcbt.perception.mujoco_rgbd import MujocoRGBDCamera


class SceneCameraError(FcbtError, ValueError):
    """The world has no camera of that name; the message lists the ones it has."""


@dataclass(frozen=True)
class SceneCameraConfig:
    """Which fixed camera of the world to render, and at what size (pixels)."""

    name: str = "sideview"
    width: int = 320
    height: int = 240


class SceneCamera:
    """Renders a fixed camera of a MuJoCo model and data (robosuite's sim) to HxWx3 uint8 RGB."""

    def __init__(self, model, data, config: SceneCameraConfig = SceneCameraConfig()) -> None:
        self.config = config
        self._data = data
        names = [model.camera(i).name for i in range(model.ncam)]
        if config.name not in names:
            raise SceneCameraError(f"the world has no camera {config.name!r}; it has {', '.join(names)}")
        self._camera_id = names.index(config.name)
        self._renderer = MujocoRGBDCamera(model, config.width, config.height, geom_groups=(1, 2))

    def render(self) -> np.ndarray:
        """The world as the camera sees it now."""
        rgb, _ = self._renderer.rgbd(self._data, self._camera_id)
        return rgb

    def close(self) -> None:
        """Free the renderer; idempotent."""
        self._renderer.close()
