"""The demo cut where the gripper closes and opens: while it is closed an object may move with the TCP."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

COMMAND_THRESHOLD = 0.5


@dataclass(frozen=True)
class Interval:
    """Frames ``start`` to ``stop - 1``, all with the gripper closed (``holding``) or all open."""

    start: int
    stop: int
    holding: bool

    @property
    def frames(self) -> range:
        return range(self.start, self.stop)


def gripper_intervals(commands: np.ndarray) -> list[Interval]:
    """The intervals of a demo's gripper commands (1 close, -1 open, 0 keep the last): holding from a close
    command to the next open command; a demo whose first command is 0 starts open."""
    holding = np.zeros(len(commands), bool)
    state = False
    for index, command in enumerate(np.asarray(commands, float)):
        if command > COMMAND_THRESHOLD:
            state = True
        elif command < -COMMAND_THRESHOLD:
            state = False
        holding[index] = state
    cuts = [0, *(np.flatnonzero(np.diff(holding.astype(np.int8))) + 1).tolist(), len(commands)]
    return [Interval(a, b, bool(holding[a])) for a, b in zip(cuts[:-1], cuts[1:], strict=True) if b > a]
