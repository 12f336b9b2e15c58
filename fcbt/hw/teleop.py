"""Teleoperation: what a person (or a script standing in for one) asks the arm and the gripper to do while
a demo is recorded on the robot.

A ``Teleop`` is asked once per recorded frame, with that frame's observation, for a ``TeleopCommand``: a
relative TCP motion (or none: the arm is hand-guided or stays), a gripper command and whether the
demonstration is over. ``KeyboardTeleop`` reads the keys of a terminal: with ``moves`` it steps the TCP
(``w``/``s`` x, ``a``/``d`` y, ``r``/``f`` z, ``q``/``e`` yaw), without it the arm is left to the person's
hand (hand-guiding); ``c`` closes the gripper, ``o`` opens it, Enter ends the demonstration.
"""

from __future__ import annotations

import os
import select
import sys
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from fcbt.hw.robot import Observation
from fcbt.perception import se3

CLOSE, OPEN, HOLD = 1.0, -1.0, 0.0


@dataclass(frozen=True)
class TeleopCommand:
    """One frame's command: ``T_tcp_motion`` (a relative TCP motion, None: send no motion), ``gripper``
    (+1 close, -1 open, 0 hold) and ``done`` (the demonstration ends after this frame)."""

    T_tcp_motion: np.ndarray | None = None
    gripper: float = HOLD
    done: bool = False


class Teleop(Protocol):
    def command(self, observation: Observation) -> TeleopCommand:
        """What to do after this observation."""
        ...


KEY_STEPS = {
    "w": (0, +1),
    "s": (0, -1),
    "a": (1, +1),
    "d": (1, -1),
    "r": (2, +1),
    "f": (2, -1),
}


def key_command(keys: str, step_m: float, step_rad: float, moves: bool) -> TeleopCommand:
    """The command the keys pressed since the last frame stand for (see the module)."""
    translation, yaw = np.zeros(3), 0.0
    gripper, done = HOLD, False
    for key in keys:
        if moves and key in KEY_STEPS:
            axis, sign = KEY_STEPS[key]
            translation[axis] += sign * step_m
        elif moves and key in "qe":
            yaw += step_rad if key == "q" else -step_rad
        elif key == "c":
            gripper = CLOSE
        elif key == "o":
            gripper = OPEN
        elif key in "\r\n":
            done = True
    motion = se3.from_rotvec([0.0, 0.0, yaw], translation) if moves and (translation.any() or yaw) else None
    return TeleopCommand(motion, gripper, done)


class KeyboardTeleop:
    """The keys of the terminal on stdin, read without waiting (the terminal in cbreak mode while in use)."""

    def __init__(self, step_m: float = 0.005, step_rad: float = float(np.deg2rad(2.0)), moves: bool = True) -> None:
        self.step_m, self.step_rad, self.moves = step_m, step_rad, moves
        self._saved = None

    def __enter__(self) -> KeyboardTeleop:
        import termios
        import tty

        if not sys.stdin.isatty():
            raise OSError("the keyboard teleoperator needs a terminal on stdin")
        self._saved = termios.tcgetattr(sys.stdin)
        tty.setcbreak(sys.stdin.fileno())
        return self

    def __exit__(self, *exc_info) -> None:
        import termios

        if self._saved is not None:
            termios.tcsetattr(sys.stdin, termios.TCSADRAIN, self._saved)

    def command(self, observation: Observation) -> TeleopCommand:
        keys = ""
        while select.select([sys.stdin], [], [], 0.0)[0]:
            keys += os.read(sys.stdin.fileno(), 64).decode(errors="ignore")
        return key_command(keys, self.step_m, self.step_rad, self.moves)
