"""Weiss Robotics WSG-50 gripper over its binary TCP command set (a stub: not validated on hardware).

Wire format (WSG Command Set Reference Manual): every packet is the preamble ``AA AA AA``, a command
id byte, the payload length (uint16, little-endian), the payload and a CRC-16 checksum (CCITT
polynomial 0x1021, start value 0xFFFF, over everything before it; little-endian). Replies carry the
command's id and start with a uint16 status code; commands that take time first answer
``E_CMD_PENDING`` and send a second reply when done. Widths travel as float32 millimetres.

Every command and reply is appended to ``WSG50.log`` (and, if configured, to a JSON-lines file,
flushed per entry) before anything can fail, so a fault never loses the record. A fault (timeout,
disconnect, malformed or error reply) raises a ``WsgError`` subclass naming the command, tries to
stop the fingers, and leaves the driver closed.
"""

from __future__ import annotations

import json
import math
import socket
import struct
import time
from dataclasses import dataclass
from enum import IntEnum
from pathlib import Path

from fcbt.errors import FcbtError

PREAMBLE = b"\xaa\xaa\xaa"
HEADER_SIZE = 6  # preamble, id, uint16 length


class WsgCommand(IntEnum):
    HOMING = 0x20
    MOVE = 0x21
    STOP = 0x22
    FAST_STOP = 0x23
    ACK_FAST_STOP = 0x24
    GRASP = 0x25
    RELEASE = 0x26
    GET_SYSTEM_STATE = 0x40
    GET_GRASPING_STATE = 0x41
    GET_OPENING_WIDTH = 0x43


class WsgStatus(IntEnum):
    E_SUCCESS = 0
    E_NOT_AVAILABLE = 1
    E_NO_SENSOR = 2
    E_NOT_INITIALIZED = 3
    E_ALREADY_RUNNING = 4
    E_FEATURE_NOT_SUPPORTED = 5
    E_INCONSISTENT_DATA = 6
    E_TIMEOUT = 7
    E_READ_ERROR = 8
    E_WRITE_ERROR = 9
    E_INSUFFICIENT_RESOURCES = 10
    E_CHECKSUM_ERROR = 11
    E_NO_PARAM_EXPECTED = 12
    E_NOT_ENOUGH_PARAMS = 13
    E_CMD_UNKNOWN = 14
    E_CMD_FORMAT_ERROR = 15
    E_ACCESS_DENIED = 16
    E_ALREADY_OPEN = 17
    E_CMD_FAILED = 18
    E_CMD_ABORTED = 19
    E_INVALID_HANDLE = 20
    E_NOT_FOUND = 21
    E_NOT_OPEN = 22
    E_IO_ERROR = 23
    E_INVALID_PARAMETER = 24
    E_INDEX_OUT_OF_BOUNDS = 25
    E_CMD_PENDING = 26
    E_OVERRUN = 27
    E_RANGE_ERROR = 28
    E_AXIS_BLOCKED = 29
    E_FILE_EXISTS = 30


class GraspingState(IntEnum):
    IDLE = 0
    GRASPING = 1
    NO_PART_FOUND = 2
    PART_LOST = 3
    HOLDING = 4
    RELEASING = 5
    POSITIONING = 6
    ERROR = 7


class WsgError(FcbtError, RuntimeError):
    """A WSG-50 command failed; the message names the command and why."""


class WsgTimeoutError(WsgError):
    """No (complete) reply in time."""


class WsgConnectionError(WsgError):
    """The connection could not be opened or was lost."""


class WsgProtocolError(WsgError):
    """A reply that does not follow the wire format (bad checksum, wrong id, short payload)."""


class WsgStatusError(WsgError):
    """The gripper answered with an error status."""

    def __init__(self, command: WsgCommand, status: int) -> None:
        self.command, self.status = command, status
        name = WsgStatus(status).name if status in WsgStatus._value2member_map_ else f"status {status}"
        super().__init__(f"WSG-50 {command.name} failed: {name}")


def _crc_table() -> list[int]:
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return table


CRC_TABLE = _crc_table()


def checksum(data: bytes, crc: int = 0xFFFF) -> int:
    """The WSG packet checksum of ``data``."""
    for byte in data:
        crc = CRC_TABLE[(crc ^ byte) & 0xFF] ^ (crc >> 8)
    return crc


def encode_packet(command: int, payload: bytes = b"") -> bytes:
    """A complete packet: preamble, id, length, payload, checksum."""
    body = PREAMBLE + struct.pack("<BH", command, len(payload)) + payload
    return body + struct.pack("<H", checksum(body))


def decode_packet(packet: bytes) -> tuple[int, bytes]:
    """(command id, payload) of one complete packet; WsgProtocolError if it is malformed."""
    if len(packet) < HEADER_SIZE + 2 or not packet.startswith(PREAMBLE):
        raise WsgProtocolError(f"WSG-50 reply is not a packet: {packet[:16].hex()}")
    command, length = struct.unpack_from("<BH", packet, 3)
    if len(packet) != HEADER_SIZE + length + 2:
        raise WsgProtocolError(f"WSG-50 reply length field {length} does not match {len(packet)} bytes")
    (received,) = struct.unpack_from("<H", packet, HEADER_SIZE + length)
    if received != checksum(packet[: HEADER_SIZE + length]):
        raise WsgProtocolError(f"WSG-50 reply to 0x{command:02x} has a bad checksum")
    return command, packet[HEADER_SIZE : HEADER_SIZE + length]


@dataclass(frozen=True)
class WsgConfig:
    """Connection and motion settings. Widths in metres here; the wire uses millimetres.

    host, port: the gripper's address (its factory default is port 1000).

    reply_timeout_s: for the first reply to a command; motion_timeout_s: for a pending motion to end,
    counted from its first ``E_CMD_PENDING`` (more of them do not extend it), so no command waits
    longer than the two together.
    dry_run: log commands without connecting or sending; log_path: also append the log to this file.
    """

    host: str
    port: int = 1000
    reply_timeout_s: float = 1.0
    motion_timeout_s: float = 10.0
    speed_m_s: float = 0.05
    min_width_m: float = 0.0
    max_width_m: float = 0.11
    dry_run: bool = False
    log_path: Path | None = None

    def __post_init__(self) -> None:
        for name in ("reply_timeout_s", "motion_timeout_s", "speed_m_s"):
            value = getattr(self, name)
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"WSG-50 {name} must be a positive finite number, got {value}")


class WSG50:
    """Driver of one WSG-50 over TCP. Use as a context manager; leaving it stops the fingers."""

    def __init__(self, config: WsgConfig) -> None:
        self.config = config
        self.log: list[dict] = []
        self._socket: socket.socket | None = None
        self._buffer = b""
        self._dry_run_width_m = config.max_width_m
        self._closed = False
        if not config.dry_run:
            try:
                self._socket = socket.create_connection((config.host, config.port), timeout=config.reply_timeout_s)
            except OSError as error:
                self._record("connect", error=str(error))
                raise WsgConnectionError(
                    f"cannot connect to the WSG-50 at {config.host}:{config.port}: {error}"
                ) from error
            self._record("connect", host=config.host, port=config.port)

    def _record(self, event: str, **fields) -> None:
        entry = {"t": time.time(), "event": event, **fields}
        self.log.append(entry)
        if self.config.log_path is not None:
            with open(self.config.log_path, "a") as handle:
                handle.write(json.dumps(entry) + "\n")

    def _width_payload(self, width_m: float, speed_m_s: float | None) -> bytes:
        config = self.config
        if not config.min_width_m <= width_m <= config.max_width_m:
            raise ValueError(f"WSG-50 width {width_m} m outside [{config.min_width_m}, {config.max_width_m}] m")
        speed = config.speed_m_s if speed_m_s is None else speed_m_s
        return struct.pack("<ff", width_m * 1e3, speed * 1e3)

    def _read_packet(self, deadline: float) -> tuple[int, bytes]:
        assert self._socket is not None
        while True:
            start = self._buffer.find(PREAMBLE)
            if start > 0:
                self._buffer = self._buffer[start:]
            elif start < 0:
                self._buffer = self._buffer[-(len(PREAMBLE) - 1) :]  # bytes that cannot start a packet
            if start >= 0 and len(self._buffer) >= HEADER_SIZE:
                (length,) = struct.unpack_from("<H", self._buffer, 4)
                size = HEADER_SIZE + length + 2
                if len(self._buffer) >= size:
                    packet, self._buffer = self._buffer[:size], self._buffer[size:]
                    return decode_packet(packet)
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise TimeoutError
            self._socket.settimeout(remaining)
            chunk = self._socket.recv(4096)
            if not chunk:
                raise ConnectionError("connection closed by the gripper")
            self._buffer += chunk

    def _command(self, command: WsgCommand, payload: bytes = b"") -> bytes:
        """Send a command, wait for its final reply, return the reply's data (after the status)."""
        if self._closed:
            raise WsgConnectionError(f"WSG-50 driver is closed; cannot send {command.name}")
        self._record("send", command=command.name, payload=payload.hex())
        if self.config.dry_run:
            return b""
        try:
            assert self._socket is not None
            self._socket.settimeout(self.config.reply_timeout_s)
            self._socket.sendall(encode_packet(command, payload))
            return self._final_reply(command)
        except TimeoutError as error:
            raise self._fault(command, WsgTimeoutError(f"WSG-50 {command.name}: could not send in time")) from error
        except (ConnectionError, OSError) as error:
            fault = WsgConnectionError(f"WSG-50 {command.name}: connection lost ({error})")
            raise self._fault(command, fault) from error
        except WsgError as error:
            raise self._fault(command, error) from None

    def _final_reply(self, command: WsgCommand) -> bytes:
        """The data of the command's final reply. The first reply is due within ``reply_timeout_s``; after
        the first ``E_CMD_PENDING`` the final one is due within ``motion_timeout_s`` of it, however many
        more ``E_CMD_PENDING`` replies arrive (they never extend the deadline)."""
        deadline = time.monotonic() + self.config.reply_timeout_s
        pending_since: float | None = None
        while True:
            try:
                reply_id, reply = self._read_packet(deadline)
            except TimeoutError:
                if pending_since is None:
                    raise WsgTimeoutError(
                        f"WSG-50 {command.name}: no reply in time ({self.config.reply_timeout_s} s)"
                    ) from None
                raise WsgTimeoutError(
                    f"WSG-50 {command.name}: still pending after its {self.config.motion_timeout_s} s motion timeout"
                ) from None
            if reply_id != command:
                raise WsgProtocolError(f"WSG-50 answered 0x{reply_id:02x} to {command.name}")
            if len(reply) < 2:
                raise WsgProtocolError(f"WSG-50 reply to {command.name} has no status code")
            (status,) = struct.unpack_from("<H", reply)
            self._record("reply", command=command.name, status=status, data=reply[2:].hex())
            if status == WsgStatus.E_CMD_PENDING:
                if pending_since is None:
                    pending_since = time.monotonic()
                    deadline = pending_since + self.config.motion_timeout_s
                continue
            if status != WsgStatus.E_SUCCESS:
                raise WsgStatusError(command, status)
            return reply[2:]

    def _fault(self, command: WsgCommand, error: WsgError) -> WsgError:
        """Record a fault, stop the fingers as far as possible, close; return the error to raise."""
        self._record("fault", command=command.name, error=str(error))
        self._emergency_stop()
        return error

    def _emergency_stop(self) -> None:
        """Best effort: send STOP without waiting, then close the connection."""
        if self._socket is not None and not self._closed:
            try:
                self._socket.sendall(encode_packet(WsgCommand.STOP))
                self._record("send", command="STOP", payload="", best_effort=True)
            except OSError as error:
                self._record("stop_failed", error=str(error))
        self._close_socket()

    def _close_socket(self) -> None:
        if self._socket is not None:
            self._socket.close()
            self._socket = None
        self._closed = True

    def homing(self) -> None:
        """Reference the fingers (required after power-up)."""
        self._command(WsgCommand.HOMING, b"\x00")

    def move(self, width_m: float, speed_m_s: float | None = None) -> None:
        """Move the fingers to an opening without force control (pre-position)."""
        self._command(WsgCommand.MOVE, b"\x00" + self._width_payload(width_m, speed_m_s))
        self._dry_run_width_m = width_m

    def grasp(self, width_m: float, speed_m_s: float | None = None) -> None:
        """Grasp a part of the given nominal width."""
        self._command(WsgCommand.GRASP, self._width_payload(width_m, speed_m_s))
        self._dry_run_width_m = width_m

    def release(self, width_m: float, speed_m_s: float | None = None) -> None:
        """Release a grasped part, opening to the given width."""
        self._command(WsgCommand.RELEASE, self._width_payload(width_m, speed_m_s))
        self._dry_run_width_m = width_m

    def stop(self) -> None:
        """Stop the fingers."""
        self._command(WsgCommand.STOP)

    def fast_stop(self) -> None:
        """Fast stop (the gripper then refuses motion until ``ack_fast_stop``)."""
        self._command(WsgCommand.FAST_STOP)

    def ack_fast_stop(self) -> None:
        self._command(WsgCommand.ACK_FAST_STOP, b"ack")

    def width_m(self) -> float:
        """The measured opening (the last commanded one in dry-run mode)."""
        data = self._command(WsgCommand.GET_OPENING_WIDTH, b"\x00\x00\x00")
        if self.config.dry_run:
            return self._dry_run_width_m
        if len(data) < 4:
            raise WsgProtocolError(f"WSG-50 opening-width reply has {len(data)} data bytes, not 4")
        return struct.unpack_from("<f", data)[0] / 1e3

    def grasping_state(self) -> GraspingState:
        data = self._command(WsgCommand.GET_GRASPING_STATE, b"\x00\x00\x00")
        if self.config.dry_run:
            return GraspingState.IDLE
        if len(data) < 1 or data[0] not in GraspingState._value2member_map_:
            raise WsgProtocolError(f"WSG-50 grasping-state reply {data.hex()} is not a state")
        return GraspingState(data[0])

    def close(self) -> None:
        """Stop the fingers (best effort) and close the connection; idempotent."""
        if self._closed:
            return
        if self.config.dry_run:
            self._record("close")
            self._closed = True
            return
        try:
            self._command(WsgCommand.STOP)
        except WsgError:
            return
        self._record("close")
        self._close_socket()

    def __enter__(self) -> WSG50:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
