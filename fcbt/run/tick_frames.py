"""What a run's video and recording show of each tick, taken once for both: the live wrist observation
and the third-person view of the world."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from fcbt.hw.robot import Observation, Robot
from fcbt.run.observer import RunStart, Tick, TickObserver

SceneView = Callable[[], np.ndarray]
"""Renders the world from a third-person camera now (HxWx3 uint8 RGB)."""


class TickFrames(TickObserver):
    """Per tick, the live observation (an aligning tick's own, otherwise one taken when first asked for)
    and the third-person view (rendered when first asked for; None without a ``scene_view``). Watches the
    run before the observers that ask it."""

    def __init__(self, scene_view: SceneView | None = None) -> None:
        self._scene_view = scene_view
        self._robot: Robot | None = None
        self._live: Observation | None = None
        self._scene: np.ndarray | None = None

    def on_start(self, run: RunStart) -> None:
        self._robot = run.context.robot

    def on_tick(self, tick: Tick) -> None:
        self._live = tick.events.alignment.live if tick.events.alignment is not None else None
        self._scene = None

    def live(self) -> Observation:
        """The wrist camera and the TCP at this tick."""
        if self._live is None:
            self._live = self._robot.observe()
        return self._live

    def scene(self) -> np.ndarray | None:
        """The world from the third-person camera at this tick, or None if there is none."""
        if self._scene is None and self._scene_view is not None:
            self._scene = self._scene_view()
        return self._scene
