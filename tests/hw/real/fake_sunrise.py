"""A fake Sunrise application (test double): connects to the driver like the real KUKA-IIWA-API app,
streams its state, executes MoveXYZABC instantly, and can misbehave on the first motion.

The ``held_*`` faults stop a motion short of its goal, as a contact does: ``held_short`` 20 % short, reporting
the motion running for a few records first; ``held_short_unseen`` 20 % short with ``isFinished`` true throughout
(a motion over between two records); ``held_far_short`` where it started. ``late_start`` carries the motion out
only after ``LATE_START_PERIODS`` state periods, reporting ``isFinished`` and the old pose until then (an
application slow to take the command up).
"""

from __future__ import annotations

import socket
import threading
import time

import numpy as np

from fcbt.hw.real.kuka_sunrise import tcp_pose_from_xyzabc, xyzabc_from_motion
from fcbt.perception import se3
from fcbt.perception.se3 import scale_transform

FAULTS = (
    "disconnect",
    "silent",
    "never_finish",
    "malformed",
    "error",
    "held_short",
    "held_short_unseen",
    "held_far_short",
    "late_start",
)
HELD_SHORT = {"held_short": 0.8, "held_short_unseen": 0.8, "held_far_short": 0.0}  # share of the motion carried out
RUNNING_PERIODS = 3
LATE_START_PERIODS = 10


class FakeSunriseApp:
    def __init__(self, port: int, fault: str | None = None, period_s: float = 0.02) -> None:
        assert fault is None or fault in FAULTS
        self.fault, self.period_s = fault, period_s
        self.commands: list[str] = []
        self.T_base_tcp = tcp_pose_from_xyzabc([500.0, 0.0, 300.0, 0.0, 0.0, 180.0])
        self.finished, self.has_error, self.streaming, self.malformed = True, False, True, False
        self._stop = threading.Event()
        self._socket = self._connect(port)
        self._lock = threading.Lock()
        threading.Thread(target=self._stream, daemon=True).start()
        threading.Thread(target=self._listen, daemon=True).start()

    @staticmethod
    def _connect(port: int) -> socket.socket:
        deadline = time.monotonic() + 5.0
        while True:
            try:
                return socket.create_connection(("127.0.0.1", port), timeout=1.0)
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.02)

    def close(self) -> None:
        self._stop.set()
        self._socket.close()

    def _state_text(self) -> str:
        with self._lock:
            x, y, z, a, b, c = xyzabc_from_motion(self.T_base_tcp)
            pose = "nan, nan" if self.malformed else f"{x}, {y}, {z}, {a}, {b}, {c}"
            return (
                f">Joint_Pos 0, 0, 0, 0, 0, 0, 0>Tool_Pos {pose}>isFinished {str(self.finished).lower()}"
                f">hasError {str(self.has_error).lower()}>isReadyToMove true"
            )

    def _stream(self) -> None:
        while not self._stop.is_set():
            if self.streaming:
                try:
                    self._socket.sendall(self._state_text().encode())
                except OSError:
                    return
            time.sleep(self.period_s)

    def _listen(self) -> None:
        buffer = b""
        while not self._stop.is_set():
            try:
                chunk = self._socket.recv(4096)
            except OSError:
                return
            if not chunk:
                return
            buffer += chunk
            while b"\r\n" in buffer:
                line, buffer = buffer.split(b"\r\n", 1)
                self._execute(line.decode())

    def _execute(self, line: str) -> None:
        self.commands.append(line)
        words = line.split()
        if words[0] != "MoveXYZABC":
            return
        if self.fault == "disconnect":
            self.close()
            return
        if self.fault == "silent":
            self.streaming = False
            return
        values = [float(v) for v in words[1:]]
        motion = tcp_pose_from_xyzabc(values)
        with self._lock:
            if self.fault == "never_finish":
                self.finished = False
                return
            if self.fault == "malformed":
                self.malformed = True
                return
            if self.fault == "error":
                self.has_error = True
                return
            if self.fault == "late_start":
                threading.Timer(LATE_START_PERIODS * self.period_s, self._move, args=(motion,)).start()
                return
            if self.fault in HELD_SHORT:
                self.T_base_tcp = self.T_base_tcp @ scale_transform(motion, HELD_SHORT[self.fault])
                if self.fault != "held_short_unseen":
                    self.finished = False
                    threading.Timer(RUNNING_PERIODS * self.period_s, self._finish).start()
                return
            self.T_base_tcp = self.T_base_tcp @ motion
            self.finished = True

    def _move(self, motion: np.ndarray) -> None:
        with self._lock:
            self.T_base_tcp = self.T_base_tcp @ motion

    def _finish(self) -> None:
        with self._lock:
            self.finished = True


class FakeFrameSource:
    """A constant RGB-D frame (test double for a camera)."""

    def __init__(self) -> None:
        from fcbt.perception.camera import CameraModel

        self.camera = CameraModel.from_fov(np.deg2rad(60), 32, 24, se3.from_rotvec([0, 0, 0], [0, 0.05, 0]))

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        return np.zeros((24, 32, 3), np.uint8), np.full((24, 32), 0.3, np.float32)
