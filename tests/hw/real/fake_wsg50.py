"""A fake WSG-50 on loopback for the driver's tests (a test double, named as such): it speaks the wire
format, keeps a finger width, and can be told to misbehave on one command."""

from __future__ import annotations

import contextlib
import socket
import struct
import threading
import time
from dataclasses import dataclass

from fcbt.hw.real.wsg50 import HEADER_SIZE, WsgCommand, WsgStatus, decode_packet, encode_packet


@dataclass
class Fault:
    """Misbehaviour on ``command``: "disconnect", "silent", "bad_checksum", "wrong_id", "pending_forever"
    (E_CMD_PENDING again and again), "garbage_forever" (bytes that never form a packet; both for up to
    ``PENDING_FOREVER_S``) or an error status."""

    command: WsgCommand
    kind: str
    status: WsgStatus = WsgStatus.E_CMD_FAILED


PENDING_FOREVER_S = 10.0  # long past any timeout under test, but a broken driver's test still ends
PENDING_PERIOD_S = 0.05


class FakeWsg50Server:
    def __init__(self, fault: Fault | None = None) -> None:
        self.fault = fault
        self.width_mm = 110.0
        self.received: list[WsgCommand] = []
        self.pending_sent = 0
        self._closing = threading.Event()
        self._listener = socket.create_server(("127.0.0.1", 0))
        self.port = self._listener.getsockname()[1]
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def close(self) -> None:
        self._closing.set()
        with contextlib.suppress(OSError):
            self._listener.shutdown(socket.SHUT_RDWR)  # wakes a thread blocked in accept()
        self._listener.close()
        self._thread.join(timeout=2)

    def _serve(self) -> None:
        try:
            connection, _ = self._listener.accept()
        except OSError:
            return
        with connection:
            buffer = b""
            while True:
                try:
                    chunk = connection.recv(4096)
                except OSError:
                    return
                if not chunk:
                    return
                buffer += chunk
                while len(buffer) >= HEADER_SIZE:
                    (length,) = struct.unpack_from("<H", buffer, 4)
                    size = HEADER_SIZE + length + 2
                    if len(buffer) < size:
                        break
                    packet, buffer = buffer[:size], buffer[size:]
                    if not self._answer(connection, *decode_packet(packet)):
                        return

    def _reply(self, connection, command: int, status: WsgStatus, data: bytes = b"") -> None:
        connection.sendall(encode_packet(command, struct.pack("<H", status) + data))

    def _answer(self, connection, command_id: int, payload: bytes) -> bool:
        command = WsgCommand(command_id)
        self.received.append(command)
        fault = self.fault if self.fault is not None and self.fault.command == command else None
        if fault is not None:
            if fault.kind == "disconnect":
                return False
            if fault.kind == "silent":
                return True
            if fault.kind == "bad_checksum":
                packet = bytearray(encode_packet(command, struct.pack("<H", WsgStatus.E_SUCCESS)))
                packet[-1] ^= 0xFF
                connection.sendall(bytes(packet))
                return True
            if fault.kind == "wrong_id":
                self._reply(connection, WsgCommand.STOP, WsgStatus.E_SUCCESS)
                return True
            if fault.kind == "pending_forever":
                return self._repeat(connection, encode_packet(command, struct.pack("<H", WsgStatus.E_CMD_PENDING)))
            if fault.kind == "garbage_forever":
                return self._repeat(connection, bytes(range(0x10, 0x90)))
            self._reply(connection, command, fault.status)
            return True
        if command in (WsgCommand.HOMING, WsgCommand.MOVE, WsgCommand.GRASP, WsgCommand.RELEASE):
            self._reply(connection, command, WsgStatus.E_CMD_PENDING)
            if command == WsgCommand.HOMING:
                self.width_mm = 110.0
            elif command == WsgCommand.MOVE:
                self.width_mm = struct.unpack_from("<f", payload, 1)[0]
            else:
                self.width_mm = struct.unpack_from("<f", payload)[0]
        if command == WsgCommand.GET_OPENING_WIDTH:
            self._reply(connection, command, WsgStatus.E_SUCCESS, struct.pack("<f", self.width_mm))
        elif command == WsgCommand.GET_GRASPING_STATE:
            self._reply(connection, command, WsgStatus.E_SUCCESS, bytes([4]))
        else:
            self._reply(connection, command, WsgStatus.E_SUCCESS)
        return True

    def _repeat(self, connection, packet: bytes) -> bool:
        """Send ``packet`` every ``PENDING_PERIOD_S`` until the driver hangs up (or the fake gives up)."""
        deadline = time.monotonic() + PENDING_FOREVER_S
        while time.monotonic() < deadline and not self._closing.is_set():
            try:
                connection.sendall(packet)
            except OSError:
                return False
            self.pending_sent += 1
            time.sleep(PENDING_PERIOD_S)
        return False
