"""A playback backend: a ``Robot`` that plays recorded observations back, for offline tests of leaves.

It does not simulate anything: each command (motion or gripper) is checked by the same safety layer
as on a real robot, recorded, and advances the playback by one recorded frame, whatever was commanded.
Tests then assert on what a leaf *commanded* against a known sequence of frames.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from fcbt.hw.robot import Observation, command_as_transform
from fcbt.hw.safety import MotionReport, SafetyLayer, SafetyLimits


@dataclass(frozen=True)
class PlaybackCommand:
    """One command the playback robot received: its kind, the frame it was given at, and its details."""

    kind: str
    frame_index: int
    report: MotionReport | None = None
    width_m: float | None = None


class PlaybackRobot:
    """Serves ``observations`` in order; every motion or gripper command moves to the next one."""

    def __init__(self, observations: Sequence[Observation], limits: SafetyLimits = SafetyLimits()) -> None:
        if not observations:
            raise ValueError("a playback needs at least one observation")
        self._observations = list(observations)
        self.safety = SafetyLayer(limits)
        self.commands: list[PlaybackCommand] = []
        self._index = 0
        self._closed = False

    @property
    def frame_index(self) -> int:
        return self._index

    @property
    def exhausted(self) -> bool:
        """Whether the last recorded frame is being served (later commands keep serving it)."""
        return self._index == len(self._observations) - 1

    def _check_open(self) -> None:
        if self._closed:
            raise RuntimeError("the playback robot is closed")

    def _advance(self) -> None:
        self._index = min(self._index + 1, len(self._observations) - 1)

    def observe(self) -> Observation:
        self._check_open()
        return self._observations[self._index]

    def move_tcp(self, motion: np.ndarray) -> MotionReport:
        self._check_open()
        report = self.safety.check(self.observe().T_base_tcp, command_as_transform(motion))
        self.commands.append(PlaybackCommand("move_tcp", self._index, report=report))
        self._advance()
        return report

    def set_gripper(self, width_m: float) -> None:
        self._check_open()
        self.commands.append(PlaybackCommand("set_gripper", self._index, width_m=float(width_m)))
        self._advance()

    def open_gripper(self) -> None:
        self._check_open()
        self.commands.append(PlaybackCommand("open_gripper", self._index))
        self._advance()

    def close_gripper(self) -> None:
        self._check_open()
        self.commands.append(PlaybackCommand("close_gripper", self._index))
        self._advance()

    def stop(self) -> None:
        self.commands.append(PlaybackCommand("stop", self._index))

    def reset(self, seed: int | None = None) -> Observation:
        """Back to the first frame with an empty command record (the seed is irrelevant to a playback)."""
        self._check_open()
        self._index = 0
        self.commands = []
        return self.observe()

    def close(self) -> None:
        self._closed = True

    def __enter__(self) -> PlaybackRobot:
        return self

    def __exit__(self, *exc_info) -> None:
        if not self._closed:
            self.stop()
        self.close()
