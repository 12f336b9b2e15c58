"""A 3Dconnexion SpaceMouse as a teleoperator, read from the spacenavd daemon's socket.

spacenavd (the open-source driver of 3Dconnexion devices on Linux) serves its events on a UNIX socket
(``$SPNAV_SOCKET``, else ``/var/run/spnav.sock``): in its original protocol, which every version speaks to a
client that sends nothing, each event is eight native 32-bit integers, a motion ``0, x, y, z, rx, ry, rz,
period`` (the cap's push and twist, about -350..350 at full deflection, sent as they change) or a button
``1`` (press) / ``2`` (release) with the button's number next. ``SpaceMouseTeleop`` turns the cap's latest
deflection into one relative TCP motion a recorded frame (the top-down degrees of freedom: x, y, z and the
twist about z, each up to ``step_m`` / ``step_rad`` at full deflection, nothing inside the dead band) and the
buttons into gripper commands (left closes, right opens); the keyboard teleoperator it is given (without
moves) still ends a demonstration with Enter and works the gripper with ``c`` and ``o``.
"""

from __future__ import annotations

import os
import socket
import struct
from dataclasses import dataclass, field

import numpy as np

from fcbt.errors import FcbtError
from fcbt.hw.robot import Observation
from fcbt.hw.teleop import CLOSE, HOLD, OPEN, Teleop, TeleopCommand
from fcbt.perception import se3

DEFAULT_SOCKET = "/var/run/spnav.sock"
EVENT = struct.Struct("=8i")
MOTION, PRESS, RELEASE = 0, 1, 2
CLOSE_BUTTON, OPEN_BUTTON = 0, 1


class SpaceMouseError(FcbtError, OSError):
    """spacenavd could not be reached, or its connection was lost."""


def socket_path() -> str:
    """Where spacenavd serves its events: ``$SPNAV_SOCKET``, else its default."""
    return os.environ.get("SPNAV_SOCKET") or DEFAULT_SOCKET


@dataclass(frozen=True)
class SpaceMouseConfig:
    """How the cap's deflection becomes a TCP step a frame.

    full_scale: the deflection reported at a full push or twist; dead_band: the share of it below which an
    axis counts as untouched; step_m, step_rad: the step a frame at full deflection; signs: +1 or -1 for
    the TCP's x, y, z and yaw against the cap's x, y, z and twist about z (as the cap is mounted or held).
    """

    path: str = field(default_factory=socket_path)
    full_scale: float = 350.0
    dead_band: float = 0.1
    step_m: float = 0.005
    step_rad: float = float(np.deg2rad(2.0))
    signs: tuple[float, ...] = (1.0, 1.0, 1.0, 1.0)

    def __post_init__(self) -> None:
        if not 0.0 <= self.dead_band < 1.0 or self.full_scale <= 0 or self.step_m <= 0 or self.step_rad <= 0:
            raise ValueError("SpaceMouse: full_scale, step_m and step_rad must be positive, dead_band from 0 to 1")
        if len(self.signs) != 4 or any(sign not in (1.0, -1.0) for sign in self.signs):
            raise ValueError(f"SpaceMouse: signs must be four of +1 or -1, got {self.signs}")


def deflection_step(axes: np.ndarray, config: SpaceMouseConfig) -> np.ndarray | None:
    """The relative TCP motion for the cap's deflection ``x, y, z, rx, ry, rz``, or None inside the dead band."""
    share = np.clip(np.asarray(axes, dtype=float)[[0, 1, 2, 5]] / config.full_scale, -1.0, 1.0)
    share[np.abs(share) < config.dead_band] = 0.0
    if not share.any():
        return None
    share *= np.asarray(config.signs)
    return se3.from_rotvec([0.0, 0.0, share[3] * config.step_rad], share[:3] * config.step_m)


class SpaceMouseTeleop:
    """The SpaceMouse through spacenavd (see the module), and a keyboard for Enter and the gripper keys."""

    def __init__(self, keyboard: Teleop | None = None, config: SpaceMouseConfig | None = None) -> None:
        self.config = config or SpaceMouseConfig()
        self.keyboard = keyboard
        self._axes = np.zeros(6)
        self._buffer = b""
        self._socket = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        try:
            self._socket.connect(self.config.path)
        except OSError as error:
            self._socket.close()
            raise SpaceMouseError(
                f"no spacenavd at {self.config.path} ({error.strerror or error}): install and start spacenavd with "
                "the SpaceMouse plugged in, or point SPNAV_SOCKET at its socket"
            ) from error
        self._socket.setblocking(False)

    def close(self) -> None:
        self._socket.close()

    def __enter__(self) -> SpaceMouseTeleop:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def command(self, observation: Observation) -> TeleopCommand:
        gripper = self._read_events()
        keys = self.keyboard.command(observation) if self.keyboard is not None else TeleopCommand()
        if keys.gripper != HOLD:
            gripper = keys.gripper
        return TeleopCommand(deflection_step(self._axes, self.config), gripper, keys.done)

    def _read_events(self) -> float:
        """Take every event spacenavd sent since the last frame; the gripper command of the last button pressed."""
        while True:
            try:
                chunk = self._socket.recv(4096)
            except BlockingIOError:
                break
            except OSError as error:
                raise SpaceMouseError(f"the connection to spacenavd was lost: {error}") from error
            if not chunk:
                raise SpaceMouseError("spacenavd closed the connection (the daemon stopped?)")
            self._buffer += chunk
        gripper = HOLD
        whole = len(self._buffer) - len(self._buffer) % EVENT.size
        for offset in range(0, whole, EVENT.size):
            kind, *values = EVENT.unpack_from(self._buffer, offset)
            if kind == MOTION:
                self._axes = np.array(values[:6], dtype=float)
            elif kind == PRESS and values[0] in (CLOSE_BUTTON, OPEN_BUTTON):
                gripper = CLOSE if values[0] == CLOSE_BUTTON else OPEN
        self._buffer = self._buffer[whole:]
        return gripper
