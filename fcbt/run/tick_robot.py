"""The robot as the leaves see it during a run: at most one motion or gripper command per tick."""

from __future__ import annotations

from fcbt.errors import FcbtError
from fcbt.hw.robot import Robot


class TwoMotionsInOneTickError(FcbtError, RuntimeError):
    """A tree sent a second motion in one tick (a bug in a leaf: each tick is one control step)."""


class TickRobot:
    """A ``Robot`` that refuses a second command in one tick and remembers the tick's command."""

    COMMANDS = ("move_tcp", "open_gripper", "close_gripper", "set_gripper")

    def __init__(self, robot: Robot) -> None:
        self._robot = robot
        self.commands: list[str] = []

    def new_tick(self) -> None:
        """Start a tick: no command sent yet."""
        self.commands = []

    def __getattr__(self, name: str):
        attribute = getattr(self._robot, name)
        if name not in self.COMMANDS:
            return attribute

        def command(*args, **kwargs):
            if self.commands:
                raise TwoMotionsInOneTickError(f"{name} after {self.commands[0]} in the same tick")
            self.commands.append(name)
            return attribute(*args, **kwargs)

        return command
