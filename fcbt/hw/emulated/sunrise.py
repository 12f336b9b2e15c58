"""An emulator of the Sunrise application the iiwa driver talks to, its arm in the emulated world.

It connects to fcbt's port as the real application does and speaks its protocol: every
``state_period_s`` (100 ms, the application's period) it sends ``>Joint_Pos``, ``>Tool_Pos`` (mm,
degrees), ``>isFinished``, ``>hasError`` and ``>isReadyToMove`` records, and it executes one command per
line: ``setCartVelocity v`` (mm/s), ``MoveXYZABC dx dy dz da db dc`` (a tool-frame ``linRel``),
``setPositionXYZABC x y z a b c lin`` (a straight line to a base-frame pose), ``setCartImpCtrl`` and
``resetCartImpCtrl`` (the arm's Cartesian impedance, or position control) and ``forceStop``. A new
motion replaces the one running. Faults (``FaultConfig``) delay, drop or corrupt records, close the
connection or enter the error state part-way through a motion; ``fault_s`` is when the first one struck.
A lost connection stops the arm, as the application must (it cannot hear ``forceStop`` any more).
``received`` keeps every command line with the wall-clock time it arrived, ``sent_records`` every state
record sent: when it read the arm's pose, when it handed the record to the socket, and the pose.
"""

from __future__ import annotations

import contextlib
import socket
import threading
import time
from dataclasses import dataclass

import numpy as np

from fcbt.hw.emulated.faults import FaultConfig
from fcbt.hw.emulated.world import EmulatedWorld, EmulatedWorldError
from fcbt.hw.real import cartesian_impedance
from fcbt.hw.real.cartesian_impedance import CartesianImpedance
from fcbt.hw.real.kuka_sunrise import tcp_pose_from_xyzabc, xyzabc_from_motion

STATE_PERIOD_S = 0.1
CONNECT_RETRY_S = 0.05
FAULT_AT_PROGRESS = 0.5  # a fault "mid-motion" strikes once the motion is this far along its path


@dataclass(frozen=True)
class SentRecord:
    """One state record the application sent (times on ``time.time``'s clock)."""

    read_s: float
    sent_s: float
    T_base_tcp: np.ndarray


class EmulatedSunriseApp:
    """The Sunrise application of the emulated cell: a client of the driver's port."""

    def __init__(
        self,
        world: EmulatedWorld,
        host: str,
        port: int,
        faults: FaultConfig = FaultConfig(),
        state_period_s: float = STATE_PERIOD_S,
    ) -> None:
        self.world, self.host, self.port, self.faults = world, host, port, faults
        self.state_period_s = state_period_s
        self.received: list[tuple[float, str]] = []
        self.sent_records: list[SentRecord] = []
        self.motions = 0
        self.fault_s: float | None = None
        self._rng = np.random.default_rng(faults.seed)
        self._socket: socket.socket | None = None
        self._closing = threading.Event()
        self._send_lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="emulated-sunrise", daemon=True)

    def start(self) -> None:
        """Keep trying to connect to the driver (as the application does once started) on a thread."""
        self._thread.start()

    def close(self) -> None:
        self._closing.set()
        self._disconnect()
        if self._thread.is_alive():
            self._thread.join(timeout=5.0)

    def _run(self) -> None:
        while not self._closing.is_set():
            try:
                self._socket = socket.create_connection((self.host, self.port), timeout=1.0)
                break
            except OSError:
                time.sleep(CONNECT_RETRY_S)
        if self._socket is None:
            return
        threading.Thread(target=self._listen, name="emulated-sunrise-commands", daemon=True).start()
        self._stream()

    def _disconnect(self) -> None:
        connection, self._socket = self._socket, None
        if connection is not None:
            self.world.stop_arm()
            with contextlib.suppress(OSError):
                connection.shutdown(socket.SHUT_RDWR)
            connection.close()

    # -- the state stream ----------------------------------------------------------------------
    def _state_text(self) -> tuple[str, float, np.ndarray]:
        """A state record of the arm now, the time its pose was read and the pose."""
        state = self.world.arm_state()
        read_s = time.time()
        x, y, z, a, b, c = xyzabc_from_motion(state.T_base_tcp)
        malformed = self.faults.malformed_at_motion and self.motions >= self.faults.malformed_at_motion
        if malformed:
            self._struck()
        pose = "nan, x" if malformed else f"{x:.3f}, {y:.3f}, {z:.3f}, {a:.4f}, {b:.4f}, {c:.4f}"
        text = (
            f">Joint_Pos 0, 0, 0, 0, 0, 0, 0>Tool_Pos {pose}>isFinished {str(state.is_finished).lower()}"
            f">hasError {str(state.has_error).lower()}>isReadyToMove {str(not state.has_error).lower()}"
        )
        return text, read_s, state.T_base_tcp

    def _stream(self) -> None:
        next_record = time.monotonic()
        while not self._closing.is_set() and self._socket is not None:
            self._strike_mid_motion()
            if self._socket is None:
                return
            faults = self.faults
            if not faults.drop_records or self._rng.random() >= faults.drop_records:
                delay = faults.latency_s + (self._rng.uniform(0.0, faults.jitter_s) if faults.jitter_s else 0.0)
                try:
                    text, read_s, T_base_tcp = self._state_text()
                except EmulatedWorldError:
                    self._disconnect()
                    return
                if delay:
                    time.sleep(delay)
                sent_s = self._send(text)
                if sent_s is None:
                    return
                self.sent_records.append(SentRecord(read_s, sent_s, T_base_tcp))
            next_record += self.state_period_s
            time.sleep(max(0.0, next_record - time.monotonic()))

    def _strike_mid_motion(self) -> None:
        """Disconnect or enter the error state half-way through the motion the faults name."""
        progress = self.world.motion_progress()
        if progress is None or progress < FAULT_AT_PROGRESS:
            return
        if self.faults.disconnect_at_motion and self.motions == self.faults.disconnect_at_motion:
            self._struck()
            self._disconnect()
        elif self.faults.error_at_motion and self.motions == self.faults.error_at_motion:
            self._struck()
            self.world.stop_arm(error=True)

    def _struck(self) -> None:
        if self.fault_s is None:
            self.fault_s = time.time()

    def _send(self, text: str) -> float | None:
        """Send ``text``; when it went to the socket (None: the connection is gone)."""
        connection = self._socket
        if connection is None:
            return None
        data = text.encode("ascii")
        try:
            with self._send_lock:
                sent_s = time.time()
                connection.sendall(data)
            return sent_s
        except OSError:
            self._disconnect()
            return None

    # -- commands ------------------------------------------------------------------------------
    def _listen(self) -> None:
        buffer = b""
        while not self._closing.is_set():
            connection = self._socket
            if connection is None:
                return
            try:
                chunk = connection.recv(4096)
            except TimeoutError:
                continue
            except OSError:
                return
            if not chunk:
                self._disconnect()
                return
            buffer += chunk
            while b"\n" in buffer:
                line, buffer = buffer.split(b"\n", 1)
                text = line.decode("ascii", errors="replace").strip()
                if text:
                    self.received.append((time.time(), text))
                    self._execute(text)

    def _execute(self, line: str) -> None:
        name, *words = line.split()
        try:
            values = [float(word) for word in words if word != "lin"]
        except ValueError:
            return  # the application ignores what it cannot parse
        if name == "forceStop":
            self.world.stop_arm()
        elif name == "setCartVelocity" and len(values) == 1 and values[0] > 0:
            self.world.cartesian_velocity_m_s = values[0] / 1e3
        elif name == "MoveXYZABC" and len(values) == 6:
            self.motions += 1
            self.world.move_relative(tcp_pose_from_xyzabc(values))
        elif name == "setPositionXYZABC" and len(values) == 6:
            self.motions += 1
            self.world.move_to(tcp_pose_from_xyzabc(values))
        elif name == cartesian_impedance.SET_COMMAND and len(values) == 7:
            with contextlib.suppress(ValueError):  # stiffness outside KUKA's ranges: the application ignores it
                self.world.set_impedance(CartesianImpedance.from_command_values(values))
        elif name == cartesian_impedance.RESET_COMMAND:
            self.world.set_impedance(None)
