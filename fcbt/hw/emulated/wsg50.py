"""An emulator of the WSG-50 on loopback, its fingers those of the emulated world's gripper.

It listens as the gripper does and speaks its binary command set (``fcbt.hw.real.wsg50``'s packets):
motion commands (homing, move, grasp, release) answer ``E_CMD_PENDING`` at once and ``E_SUCCESS`` once
the simulated fingers have reached their width or stalled on the part; stop and fast stop halt them;
the opening width is the simulated one, in millimetres. A finger motion times out after ``MOTION_TIMEOUT_S``
of the world's simulated time (a world that falls behind real time on a loaded machine moves the fingers more
slowly, not less far).
``received`` keeps every command it was sent.
"""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
import time

from fcbt.hw.emulated.world import EmulatedWorld, EmulatedWorldError
from fcbt.hw.real.wsg50 import HEADER_SIZE, GraspingState, WsgCommand, WsgStatus, decode_packet, encode_packet

MOTION_TIMEOUT_S = 10.0
POLL_S = 0.01


class EmulatedWsg50:
    """The WSG-50 of the emulated cell: a server on ``host`` and ``port`` (0: a free port, then ``port``)."""

    def __init__(self, world: EmulatedWorld, host: str = "127.0.0.1", port: int = 0) -> None:
        self.world = world
        self.received: list[WsgCommand] = []
        self._state = GraspingState.IDLE
        self._closing = threading.Event()
        self._listener = socket.create_server((host, port))
        self.port = self._listener.getsockname()[1]
        self._thread = threading.Thread(target=self._serve, name="emulated-wsg50", daemon=True)

    def start(self) -> None:
        self._thread.start()

    def close(self) -> None:
        self._closing.set()
        with contextlib.suppress(OSError):
            self._listener.shutdown(socket.SHUT_RDWR)  # wakes the thread blocked in accept()
        self._listener.close()
        self._thread.join(timeout=5.0)

    def _serve(self) -> None:
        try:
            connection, _ = self._listener.accept()
        except OSError:
            return
        with connection:
            connection.settimeout(0.2)
            buffer = b""
            while not self._closing.is_set():
                try:
                    chunk = connection.recv(4096)
                except TimeoutError:
                    continue
                except OSError:
                    return
                if not chunk:
                    return
                buffer += chunk
                while len(buffer) >= HEADER_SIZE:
                    start = buffer.find(b"\xaa\xaa\xaa")
                    if start < 0:
                        buffer = b""
                        break
                    buffer = buffer[start:]
                    if len(buffer) < HEADER_SIZE:
                        break
                    (length,) = struct.unpack_from("<H", buffer, 4)
                    size = HEADER_SIZE + length + 2
                    if len(buffer) < size:
                        break
                    packet, buffer = buffer[:size], buffer[size:]
                    try:
                        self._answer(connection, *decode_packet(packet))
                    except (OSError, EmulatedWorldError):
                        return

    def _reply(self, connection: socket.socket, command: int, status: WsgStatus, data: bytes = b"") -> None:
        connection.sendall(encode_packet(command, struct.pack("<H", status) + data))

    def _answer(self, connection: socket.socket, command_id: int, payload: bytes) -> None:
        try:
            command = WsgCommand(command_id)
        except ValueError:
            self._reply(connection, command_id, WsgStatus.E_CMD_UNKNOWN)
            return
        self.received.append(command)
        if command in (WsgCommand.MOVE, WsgCommand.GRASP, WsgCommand.RELEASE, WsgCommand.HOMING):
            self._motion(connection, command, payload)
        elif command in (WsgCommand.STOP, WsgCommand.FAST_STOP):
            self.world.command_fingers("stop")
            self._reply(connection, command, WsgStatus.E_SUCCESS)
        elif command == WsgCommand.GET_OPENING_WIDTH:
            width_mm = self.world.finger_width_m() * 1e3
            self._reply(connection, command, WsgStatus.E_SUCCESS, struct.pack("<f", width_mm))
        elif command == WsgCommand.GET_GRASPING_STATE:
            self._reply(connection, command, WsgStatus.E_SUCCESS, bytes([self._state]))
        else:
            self._reply(connection, command, WsgStatus.E_SUCCESS, b"\x00\x00\x00\x00")

    def _motion(self, connection: socket.socket, command: WsgCommand, payload: bytes) -> None:
        if command == WsgCommand.HOMING:
            kind, width_m = "release", 1.0
        else:
            data = payload[1:] if command == WsgCommand.MOVE else payload
            if len(data) < 8:
                self._reply(connection, command, WsgStatus.E_NOT_ENOUGH_PARAMS)
                return
            width_mm, _speed_mm_s = struct.unpack_from("<ff", data)
            kind = {WsgCommand.MOVE: "move", WsgCommand.GRASP: "grasp", WsgCommand.RELEASE: "release"}[command]
            width_m = width_mm / 1e3
        self._reply(connection, command, WsgStatus.E_CMD_PENDING)
        self._state = GraspingState.GRASPING if kind == "grasp" else GraspingState.POSITIONING
        self.world.command_fingers(kind, width_m)
        deadline_s = self.world.simulated_s + MOTION_TIMEOUT_S
        while not self.world.fingers_done():
            if self.world.simulated_s > deadline_s or self._closing.is_set():
                self._reply(connection, command, WsgStatus.E_TIMEOUT)
                return
            self.world.finger_width_m()  # raises once the world has stopped
            time.sleep(POLL_S)
        self._state = GraspingState.HOLDING if kind == "grasp" else GraspingState.IDLE
        self._reply(connection, command, WsgStatus.E_SUCCESS)
