"""The SpaceMouse teleoperator against a fake spacenavd on a UNIX socket: the cap's deflection becomes a TCP step
a frame (x, y, z and yaw, scaled, nothing in the dead band, at most the full step), the buttons the gripper,
the keyboard still ends a demonstration, and a missing or vanished daemon is a clear error."""

import socket
import struct
import threading
import time

import numpy as np
import pytest

from fcbt.hw.spacemouse import SpaceMouseConfig, SpaceMouseError, SpaceMouseTeleop, deflection_step
from fcbt.hw.teleop import CLOSE, HOLD, OPEN, TeleopCommand
from fcbt.perception import se3


class FakeSpacenavd:
    """A fake spacenavd for a test: serves one client on a UNIX socket and sends it the events it is given."""

    def __init__(self, path: str) -> None:
        self._server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
        self._server.bind(path)
        self._server.listen(1)
        self._client: socket.socket | None = None
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        self._client, _ = self._server.accept()

    def send(self, *events: tuple[int, ...]) -> None:
        deadline = time.monotonic() + 2.0
        while self._client is None and time.monotonic() < deadline:
            time.sleep(0.01)
        self._client.sendall(b"".join(struct.pack("=8i", *event, *[0] * (8 - len(event))) for event in events))
        time.sleep(0.05)  # delivered before the next frame is asked for

    def close(self) -> None:
        if self._client is not None:
            self._client.close()
        self._server.close()


class FakeKeys:
    """Keys of a fake keyboard: the command it answers next."""

    def __init__(self) -> None:
        self.next = TeleopCommand()

    def command(self, observation):
        command, self.next = self.next, TeleopCommand()
        return command


@pytest.fixture
def daemon(tmp_path):
    path = str(tmp_path / "spnav.sock")
    fake = FakeSpacenavd(path)
    yield fake, path
    fake.close()


def test_the_caps_deflection_is_a_scaled_step_in_x_y_z_and_yaw():
    config = SpaceMouseConfig(path="unused")
    step = deflection_step([175, -350, 700, 300, 300, -175], config)  # rx, ry are not a top-down motion
    np.testing.assert_allclose(step[:3, 3], [0.0025, -0.005, 0.005])  # full deflection and beyond: the full step
    np.testing.assert_allclose(se3.rotvec_of(step), [0.0, 0.0, -0.5 * config.step_rad], atol=1e-12)
    assert deflection_step([20, -30, 10, 0, 0, 34], config) is None  # inside the dead band
    flipped = deflection_step([350, 0, 0, 0, 0, 0], SpaceMouseConfig(path="unused", signs=(-1, 1, 1, 1)))
    assert flipped[0, 3] == pytest.approx(-0.005)


def test_events_drive_the_tcp_and_gripper_and_the_keyboard_ends_the_demo(daemon):
    fake, path = daemon
    keys = FakeKeys()
    with SpaceMouseTeleop(keys, SpaceMouseConfig(path=path)) as teleop:
        assert teleop.command(None) == TeleopCommand()  # nothing pushed yet
        fake.send((0, 350, 0, 0, 0, 0, 0, 8), (0, 0, 0, -350, 0, 0, 0, 8), (1, 0))  # push, then the latest wins
        command = teleop.command(None)
        np.testing.assert_allclose(command.T_tcp_motion[:3, 3], [0.0, 0.0, -0.005])
        assert command.gripper == CLOSE and not command.done
        again = teleop.command(None)  # still held down: the same step, the button was pressed once
        np.testing.assert_allclose(again.T_tcp_motion, command.T_tcp_motion)
        assert again.gripper == HOLD
        fake.send((0, 0, 0, 0, 0, 0, 0, 8), (2, 0), (1, 1))  # let go, release the left, press the right
        command = teleop.command(None)
        assert command.T_tcp_motion is None and command.gripper == OPEN
        keys.next = TeleopCommand(gripper=CLOSE, done=True)
        command = teleop.command(None)
        assert command.done and command.gripper == CLOSE


def test_a_missing_or_vanished_daemon_is_a_clear_error(daemon, tmp_path):
    with pytest.raises(SpaceMouseError, match="no spacenavd at .*nowhere.sock.*SPNAV_SOCKET"):
        SpaceMouseTeleop(config=SpaceMouseConfig(path=str(tmp_path / "nowhere.sock")))
    fake, path = daemon
    teleop = SpaceMouseTeleop(config=SpaceMouseConfig(path=path))
    fake.send((0, 0, 0, 0, 0, 0, 0, 8))
    fake.close()
    time.sleep(0.05)
    with pytest.raises(SpaceMouseError, match="spacenavd closed the connection"):
        teleop.command(None)
    teleop.close()
