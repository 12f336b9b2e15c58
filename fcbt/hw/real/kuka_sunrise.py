"""The real KUKA iiwa (+ WSG-50 + an injected RGB-D camera) behind ``Robot`` — a stub, not validated on hardware.

Wire protocol: that of the open-source Sheffield Robotics "KUKA-IIWA-API" bridge (the Sunrise
application ``API_ROS_KUKA_V30032017``). The PC listens on a TCP port (1234 there); the Sunrise
application connects to it, streams its state every 100 ms as ``>Name v1, v2, ...`` records
(``Tool_Pos`` x, y, z in mm and KUKA A, B, C in degrees; ``isFinished``, ``hasError``, ``isReadyToMove``,
...), and reads one text command per line: here ``MoveXYZABC dx dy dz da db dc`` (a ``linRel``
motion in the tool frame, mm and degrees), ``setPositionXYZABC x y z a b c lin`` (a straight line to a
base-frame pose), ``setCartVelocity v`` (mm/s), ``setCartImpCtrl`` / ``resetCartImpCtrl`` (the Cartesian
impedance of the motions after it, ``fcbt.hw.real.cartesian_impedance``; sent once on connecting) and
``forceStop``. The protocol has no
acknowledgements: a motion is complete when the streamed state says ``isFinished`` and the pose has
reached its goal, or when the arm says ``isFinished`` after the motion began (it reported the motion
running, or it has stood still through several records since the command, for at least as long as its path
would take at the configured velocity, so that an application slow to take a command up is not taken for a
motion held where it started) while a contact holds it short
of its goal: that motion ends where the arm stands, its shortfall logged as ``held_short`` and returned in the
motion report's reasons, as far short as ``held_short_max_m`` and ``held_short_max_rad`` allow (further short
is a fault), and the arm's goal is set to the pose it stands at (``setPositionXYZABC``), so that it does not
go on pressing on what holds it.

Two motion modes. ``blocking`` (the default): every motion is a ``MoveXYZABC`` waited for, so the
servo loop is move, stop, look. ``streaming``: a motion is sent as the absolute goal it stands for
(``setPositionXYZABC``) and not waited for; the next one replaces it. In both, an observation pairs
the camera frame with the pose the arm had at the frame's timestamp (interpolated from the stamped
pose records, ``fcbt.hw.real.pose_stream``), and a motion is relative to the pose of the frame observed
since the previous motion (the current pose where none was), so that an alignment computed on a
frame applies to the pose that frame was taken from. A streamed goal is checked twice by the safety
layer: as a step from that frame's pose and as a step from the arm's latest pose; gripper commands
wait for the arm to finish its motion first.

A fault — the robot disconnecting or falling silent, a motion not finishing in time, a malformed
record, ``hasError`` — sends ``forceStop`` at once, from the thread that read it, where the connection
still allows it, records the fault in the command log (kept in memory and, if configured, in a
JSON-lines file flushed per entry), and the next call raises an ``IiwaError`` naming what happened.
"""

from __future__ import annotations

import dataclasses
import json
import socket
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Literal, NoReturn, Protocol

import numpy as np
from scipy.spatial.transform import Rotation

from fcbt.errors import FcbtError
from fcbt.hw.motion_mode import MotionMode, levelling, project_to_top_down
from fcbt.hw.real import arrival_stamps
from fcbt.hw.real.cartesian_impedance import RESET_COMMAND as RESET_IMPEDANCE_COMMAND
from fcbt.hw.real.cartesian_impedance import CartesianImpedance
from fcbt.hw.real.pose_stream import PoseStream
from fcbt.hw.real.wsg50 import WSG50
from fcbt.hw.robot import Observation
from fcbt.hw.safety import MotionReport, SafetyLayer, SafetyLimits
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

CLOSE_DRAIN_S = 0.2  # at most this long to let the application see the end of the stream
MAX_RECORD_CHARS = 65536  # a state record is well under 1 kB; a longer one is not the bridge speaking
SETTLED_RECORDS = 3  # pose records after a command, the last two alike, before a finished arm counts as done with it
PATH_TIME_FACTOR = 2.0  # a motion's path takes at most this many times its length over the Cartesian velocity


class IiwaError(FcbtError, RuntimeError):
    """The iiwa bridge failed; the message says what happened."""


class IiwaConnectionError(IiwaError):
    """The Sunrise application did not connect, or the connection was lost."""


class IiwaTimeoutError(IiwaError):
    """A motion did not finish, or the state stream stopped, in time."""


class IiwaProtocolError(IiwaError):
    """A state record that does not follow the bridge's format."""


class IiwaMotionError(IiwaError):
    """The robot reported an error for the motion (``hasError``)."""


class FrameSource(Protocol):
    """An RGB-D camera: its model (with ``T_tcp_cam``) and a way to read one frame."""

    camera: CameraModel

    def read(self) -> tuple[np.ndarray, np.ndarray]:
        """(HxWx3 uint8 RGB, HxW float32 depth in metres, 0 = invalid)."""
        ...


def read_frame(source: FrameSource) -> tuple[np.ndarray, np.ndarray, float | None]:
    """A frame and its timestamp (``time.time``'s clock) where the source stamps its frames (``read_stamped``),
    else None."""
    read_stamped = getattr(source, "read_stamped", None)
    if read_stamped is None:
        rgb, depth = source.read()
        return rgb, depth, None
    return read_stamped()


@dataclass(frozen=True)
class SunriseConfig:
    """Where to listen for the Sunrise application, timeouts, speed, limits and logging.

    connect_timeout_s: for the application to connect; state_timeout_s: for its first pose and
    between state records; motion_timeout_s: for a motion to finish. Every wait ends within its
    timeout, and a start-up that fails in any way frees the port again.

    position_tolerance_m, rotation_tolerance_rad: how close to its goal a motion counts as reached;
    held_short_max_m, held_short_max_rad: how far short of its goal a motion the arm reports finished may
    end (held by a contact: fingers on the table, a part seated in its hole) before that is a fault.

    motion: "blocking" or "streaming" (see the module).
    mode: the TCP degrees of freedom a motion may use (``MotionMode``): "4dof", the top-down mode (the
        default, as in the simulated cell), only x, y, z and yaw, each goal turned back towards the tool
        facing straight down; "6dof": all six.
    impedance_n_m: run every motion in the iiwa's Cartesian impedance mode with this translational
        stiffness along the tool's x, y and z (N/m, 0 to 5000; ``CartesianImpedance``), so that a part
        meeting its mate (a ring on its peg, a block in its hole) can slide into line; None (the default):
        position control. impedance_nm_rad: the rotational stiffness about the tool's x, y and z (Nm/rad,
        0 to 300); impedance_damping: the damping ratio (0.1 to 1.0).
    dry_run: accept no connection and send nothing; commands are logged and the pose is integrated.
    """

    listen_host: str = "0.0.0.0"
    port: int = 1234
    connect_timeout_s: float = 60.0
    state_timeout_s: float = 1.0
    motion_timeout_s: float = 10.0
    position_tolerance_m: float = 0.001
    rotation_tolerance_rad: float = float(np.deg2rad(0.5))
    held_short_max_m: float = 0.005
    held_short_max_rad: float = float(np.deg2rad(2.0))
    cartesian_velocity_m_s: float = 0.05
    limits: SafetyLimits = field(default_factory=SafetyLimits)
    motion: Literal["blocking", "streaming"] = "blocking"
    mode: Literal["4dof", "6dof"] = "4dof"
    impedance_n_m: tuple[float, ...] | None = None
    impedance_nm_rad: tuple[float, ...] = (200.0, 200.0, 200.0)
    impedance_damping: float = 0.7
    dry_run: bool = False
    log_path: Path | None = None

    def __post_init__(self) -> None:
        if self.mode not in tuple(MotionMode):
            raise ValueError(f"Sunrise mode must be '4dof' or '6dof', got {self.mode!r}")
        if self.motion not in ("blocking", "streaming"):
            raise ValueError(f"Sunrise motion must be 'blocking' or 'streaming', got {self.motion!r}")
        for name in (
            "connect_timeout_s",
            "state_timeout_s",
            "motion_timeout_s",
            "cartesian_velocity_m_s",
            "held_short_max_m",
            "held_short_max_rad",
        ):
            value = getattr(self, name)
            if not np.isfinite(value) or value <= 0:
                raise ValueError(f"Sunrise {name} must be a positive finite number, got {value}")
        self.impedance()  # ValueError for stiffness or damping outside KUKA's ranges

    def impedance(self) -> CartesianImpedance | None:
        """The Cartesian impedance every motion runs in, or None for position control."""
        if self.impedance_n_m is None:
            return None
        return CartesianImpedance(tuple(self.impedance_n_m), tuple(self.impedance_nm_rad), self.impedance_damping)


def tcp_pose_from_xyzabc(values: list[float]) -> np.ndarray:
    """``T_base_tcp`` from KUKA x, y, z (mm) and A, B, C (degrees; rotations about z, y, x, intrinsic)."""
    x, y, z, a, b, c = values
    return se3.make_transform(
        Rotation.from_euler("ZYX", [a, b, c], degrees=True).as_matrix(), [x / 1e3, y / 1e3, z / 1e3]
    )


def xyzabc_from_motion(T_tcp_motion: np.ndarray) -> list[float]:
    """KUKA dx, dy, dz (mm) and dA, dB, dC (degrees) of a relative TCP motion."""
    a, b, c = Rotation.from_matrix(T_tcp_motion[:3, :3]).as_euler("ZYX", degrees=True)
    return [*(T_tcp_motion[:3, 3] * 1e3), a, b, c]


def xyzabc_text(T: np.ndarray) -> str:
    """A transform as the command's six numbers: mm and degrees, KUKA's x y z a b c."""
    return " ".join(f"{v:.4f}" for v in xyzabc_from_motion(T))


@dataclass(frozen=True)
class _SentMotion:
    """A motion command the driver waits for: its goal, the pose records and the time before it was sent, and
    the longest its path can take (so that an arm that has not started it yet is not taken for one that
    finished it held short)."""

    T_base_goal: np.ndarray
    records_before: int
    sent_s: float
    path_s: float


@dataclass
class _State:
    """The latest streamed values, guarded by the driver's lock."""

    T_base_tcp: np.ndarray | None = None
    is_finished: bool = True
    has_error: bool = False
    updated_s: float = 0.0
    fault: IiwaError | None = None
    pose_records: int = 0


class KukaSunriseIIWA:
    """A ``Robot``: the iiwa through the Sunrise bridge, an optional WSG-50 and an injected camera."""

    def __init__(self, config: SunriseConfig, frame_source: FrameSource, gripper: WSG50 | None = None) -> None:
        self.config = config
        self.frame_source = frame_source
        self.gripper = gripper
        self.safety = SafetyLayer(config.limits)
        self.log: list[dict] = []
        self.poses = PoseStream()
        self._state = _State()
        self._lock = threading.Lock()
        self._new_pose = threading.Condition(self._lock)
        self._connection: socket.socket | None = None
        self._arrival_stamps = False  # whether the kernel stamps what the connection receives
        self._closed = False
        self._T_base_observed: np.ndarray | None = None
        self._streamed: _SentMotion | None = None
        if config.dry_run:
            self._state.T_base_tcp = se3.from_rotvec([np.pi, 0.0, 0.0], [0.5, 0.0, 0.3])
            self._record("dry_run")
            return
        try:
            self._listener = socket.create_server((config.listen_host, config.port))
        except OSError as error:
            raise IiwaConnectionError(f"cannot listen on {config.listen_host}:{config.port}: {error}") from error
        try:
            self._connect()
        except BaseException:
            self._shutdown()  # whatever ended the start-up (a fault, Ctrl-C): the port is free again
            raise

    def _connect(self) -> None:
        """Accept the Sunrise application, start reading its state, wait for its first pose, set the speed."""
        config = self.config
        self._listener.settimeout(config.connect_timeout_s)
        try:
            self._connection, address = self._listener.accept()
        except TimeoutError as error:
            self._record("fault", error="no connection")
            raise IiwaConnectionError(
                f"the Sunrise application did not connect to port {config.port} within {config.connect_timeout_s} s"
            ) from error
        self._arrival_stamps = arrival_stamps.enable(self._connection)
        self._record("connect", peer=f"{address[0]}:{address[1]}", kernel_stamps=self._arrival_stamps)
        self._reader = threading.Thread(target=self._read_stream, daemon=True)
        self._reader.start()
        self._wait_for_state()
        self._send(f"setCartVelocity {config.cartesian_velocity_m_s * 1e3:.1f}")
        impedance = config.impedance()
        self._send(RESET_IMPEDANCE_COMMAND if impedance is None else impedance.command())

    # -- the log -------------------------------------------------------------------------------
    def _record(self, event: str, **fields) -> None:
        entry = {"t": time.time(), "event": event, **fields}
        with self._lock:
            self.log.append(entry)
            if self.config.log_path is not None:
                with open(self.config.log_path, "a") as handle:
                    handle.write(json.dumps(entry) + "\n")

    # -- the state stream ----------------------------------------------------------------------
    def _read_stream(self) -> None:
        assert self._connection is not None
        buffer = ""
        self._connection.settimeout(0.1)
        while not self._closed:
            try:
                chunk, received_s, _ = arrival_stamps.receive(self._connection, 4096, self._arrival_stamps)
            except TimeoutError:
                continue
            except OSError as error:
                if not self._closed:  # not the end of a connection the driver closed itself
                    self._set_fault(IiwaConnectionError(f"iiwa connection lost: {error}"))
                return
            if not chunk:
                if not self._closed:
                    self._set_fault(IiwaConnectionError("the Sunrise application closed the connection"))
                return
            buffer += chunk.decode("ascii", errors="replace")
            records = buffer.split(">")
            buffer = records.pop()
            if len(buffer) > MAX_RECORD_CHARS:
                self._set_fault(IiwaProtocolError(f"a state record longer than {MAX_RECORD_CHARS} characters"))
                return
            for record in records:
                if record.strip():
                    try:
                        self._apply(record.strip(), received_s)
                    except IiwaProtocolError as error:
                        self._set_fault(error)
                        return

    def _apply(self, record: str, received_s: float) -> None:
        """Take one state record, received at ``received_s`` (``time.time``'s clock)."""
        name, _, values = record.partition(" ")
        now = time.monotonic()
        if name == "Tool_Pos":
            try:
                numbers = [float(v) for v in values.replace(",", " ").split()]
            except ValueError as error:
                raise IiwaProtocolError(f"malformed Tool_Pos record {record!r}") from error
            if len(numbers) != 6 or not np.all(np.isfinite(numbers)):
                raise IiwaProtocolError(f"Tool_Pos record {record!r} does not hold 6 finite numbers")
            with self._lock:
                self._state.T_base_tcp = tcp_pose_from_xyzabc(numbers)
                self._state.updated_s = now
                self._state.pose_records += 1
                self.poses.add(received_s, self._state.T_base_tcp)
                self._new_pose.notify_all()
        elif name in ("isFinished", "hasError"):
            if values not in ("true", "false"):
                raise IiwaProtocolError(f"{name} record {record!r} is neither true nor false")
            with self._lock:
                setattr(self._state, "is_finished" if name == "isFinished" else "has_error", values == "true")
                self._state.updated_s = now

    def _set_fault(self, error: IiwaError) -> None:
        """Record a fault the state stream showed and stop the arm at once, as far as the connection allows."""
        with self._lock:
            if self._state.fault is None:
                self._state.fault = error
            self._new_pose.notify_all()
        self._record("fault", error=str(error))
        self._force_stop()

    def _force_stop(self) -> None:
        connection = self._connection
        if connection is None:
            return
        try:
            connection.sendall(b"forceStop\r\n")
            self._record("send", command="forceStop", best_effort=True)
        except OSError as stop_error:
            self._record("stop_failed", error=str(stop_error))

    def _snapshot(self) -> _State:
        with self._lock:
            state = _State(**vars(self._state))
        if state.fault is not None:
            raise state.fault
        if not self.config.dry_run and time.monotonic() - state.updated_s > self.config.state_timeout_s:
            raise IiwaTimeoutError(f"no iiwa state for more than {self.config.state_timeout_s} s")
        return state

    def _wait_for_state(self) -> None:
        deadline = time.monotonic() + self.config.state_timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                ready, fault = self._state.T_base_tcp is not None, self._state.fault
            if fault is not None:
                raise fault
            if ready:
                return
            time.sleep(0.01)
        self._fail(IiwaTimeoutError(f"the iiwa sent no Tool_Pos within {self.config.state_timeout_s} s"))

    # -- commands ------------------------------------------------------------------------------
    def _send(self, line: str) -> None:
        self._record("send", command=line)
        if self.config.dry_run:
            return
        if self._connection is None:
            raise IiwaConnectionError(f"the iiwa driver is closed; cannot send {line.split()[0]}")
        try:
            self._connection.sendall((line + "\r\n").encode("ascii"))
        except OSError as error:
            self._fail(IiwaConnectionError(f"iiwa connection lost sending {line.split()[0]}: {error}"))

    def _fail(self, error: IiwaError) -> NoReturn:
        """Record a fault, stop the arm as far as the connection allows, close, and raise."""
        self._record("fault", error=str(error))
        self._force_stop()
        self._shutdown()
        raise error

    def T_base_tcp(self) -> np.ndarray:
        """The TCP pose in the robot base frame, from the latest streamed state."""
        try:
            return self._snapshot().T_base_tcp
        except IiwaError as error:
            self._fail(error)

    def T_base_tcp_at(self, time_s: float) -> np.ndarray:
        """The TCP pose at a moment (``time.time``'s clock), interpolated from the stamped pose records; for
        a moment after the newest record, the arm at rest is where it stands, a moving arm's next record is
        waited for (at most ``state_timeout_s``)."""
        state = self._checked_state()
        if self.config.dry_run:
            return state.T_base_tcp
        deadline = time.monotonic() + self.config.state_timeout_s
        with self._lock:
            while self.poses.newest_s is not None and self.poses.newest_s < time_s:
                if self._state.fault is not None or (self._state.is_finished and self.poses.resting()):
                    break
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    break
                self._new_pose.wait(remaining)
            pose = self.poses.at(time_s)
        self._checked_state()
        return pose

    def _checked_state(self) -> _State:
        try:
            return self._snapshot()
        except IiwaError as error:
            self._fail(error)

    def observe(self) -> Observation:
        """The camera's next frame with the pose at its timestamp; a camera that fails stops the arm at once
        (the fault logged) before its error is raised."""
        try:
            rgb, depth, frame_s = read_frame(self.frame_source)
        except FcbtError as error:
            self._record("fault", error=f"camera: {error}")
            self._force_stop()
            raise
        T_base_tcp = self.T_base_tcp() if frame_s is None else self.T_base_tcp_at(frame_s)
        self._T_base_observed = T_base_tcp
        return Observation(
            rgb=rgb,
            depth=depth,
            camera=self.frame_source.camera,
            T_base_tcp=T_base_tcp,
            gripper_width_m=self.gripper.width_m() if self.gripper is not None else float("nan"),
            timestamp_s=time.time() if frame_s is None else frame_s,
        )

    def _motion_origin(self) -> tuple[np.ndarray, np.ndarray]:
        """The arm's latest pose, and the pose a motion is relative to: the observed one, if a frame was
        observed since the last motion, else the latest."""
        T_base_now = self.T_base_tcp()
        T_base_from, self._T_base_observed = self._T_base_observed, None
        return T_base_now, T_base_now if T_base_from is None else T_base_from

    def move_tcp(self, motion: np.ndarray) -> MotionReport:
        """A relative TCP motion (relative to the pose of the frame observed since the last motion) through
        the safety layer: waited for as a ``MoveXYZABC``, or streamed as a ``setPositionXYZABC`` goal."""
        T_base_now, T_base_tcp = self._motion_origin()
        top_down = self.config.mode == MotionMode.TOP_DOWN_4DOF
        report = self.safety.check(T_base_tcp, motion, project=project_to_top_down if top_down else None)
        if report.rejected:
            self._record("rejected", reasons=list(report.reasons))
            return report
        if top_down:
            T_sent = report.T_tcp_sent
            T_goal_levelled = levelling(T_base_tcp @ T_sent, T_sent, self.config.limits.max_step_rotation_rad)
            report = dataclasses.replace(report, T_tcp_sent=T_sent @ T_goal_levelled)
        if self.config.motion == "streaming":
            return self._stream_goal(T_base_now, T_base_tcp @ report.T_tcp_sent, report)
        if T_base_tcp is not T_base_now:
            report = self._from_now(T_base_now, T_base_tcp @ report.T_tcp_sent, report)
            if report.rejected:
                return report
            T_base_tcp = T_base_now
        T_base_goal = T_base_tcp @ report.T_tcp_sent
        sent = self._sent_motion(T_base_tcp, T_base_goal)
        self._send(f"MoveXYZABC {xyzabc_text(report.T_tcp_sent)}")
        if self.config.dry_run:
            with self._lock:
                self._state.T_base_tcp = T_base_goal
            return report
        shortfall = self._wait_for_motion(sent)
        if shortfall is None:
            return report
        return dataclasses.replace(report, reasons=(*report.reasons, shortfall))

    def _from_now(self, T_base_now: np.ndarray, T_base_goal: np.ndarray, report: MotionReport) -> MotionReport:
        """The step from the arm's latest pose to a goal, checked by the safety layer, with the reasons of
        the first check kept."""
        again = self.safety.check(T_base_now, se3.invert(T_base_now) @ T_base_goal)
        if again.rejected:
            self._record("rejected", reasons=list(again.reasons))
        return MotionReport(
            report.T_tcp_requested,
            again.T_tcp_sent,
            clipped=report.clipped or again.clipped,
            rejected=again.rejected,
            reasons=(*report.reasons, *again.reasons),
        )

    def _stream_goal(self, T_base_now: np.ndarray, T_base_goal: np.ndarray, report: MotionReport) -> MotionReport:
        """Send a goal as ``setPositionXYZABC`` without waiting, after checking it as a step from the
        arm's latest pose."""
        report = self._from_now(T_base_now, T_base_goal, report)
        if report.rejected:
            return report
        T_base_goal = T_base_now @ report.T_tcp_sent
        sent = self._sent_motion(T_base_now, T_base_goal)
        self._send(f"setPositionXYZABC {xyzabc_text(T_base_goal)} lin")
        self._streamed = sent
        if self.config.dry_run:
            with self._lock:
                self._state.T_base_tcp = T_base_goal
        return report

    def _finish_streamed_motion(self) -> None:
        """Wait for a streamed goal to be reached (before a gripper command)."""
        streamed, self._streamed = self._streamed, None
        if streamed is not None and not self.config.dry_run:
            self._wait_for_motion(streamed)

    def _sent_motion(self, T_base_from: np.ndarray, T_base_goal: np.ndarray) -> _SentMotion:
        """The motion about to be sent from one pose to a goal, as ``_wait_for_motion`` waits for it."""
        length_m = float(np.linalg.norm(T_base_goal[:3, 3] - T_base_from[:3, 3]))
        path_s = PATH_TIME_FACTOR * length_m / self.config.cartesian_velocity_m_s
        return _SentMotion(T_base_goal, self._pose_records(), time.monotonic(), path_s)

    def _wait_for_motion(self, sent: _SentMotion) -> str | None:
        """Wait for a sent motion to end; None when it reached its goal, else the shortfall of a motion the arm
        finished held short (logged)."""
        config = self.config
        T_base_goal = sent.T_base_goal
        command = "setPositionXYZABC" if config.motion == "streaming" else "MoveXYZABC"
        deadline = time.monotonic() + config.motion_timeout_s
        seen_running = False
        while True:
            try:
                state = self._snapshot()
            except IiwaError as error:
                self._fail(error)
            if state.has_error:
                self._fail(IiwaMotionError(f"the iiwa reported an error for {command} (hasError)"))
            rotation, translation = se3.relative_error(state.T_base_tcp, T_base_goal)
            reached = translation < config.position_tolerance_m and rotation < config.rotation_tolerance_rad
            seen_running = seen_running or not state.is_finished
            if reached and state.is_finished:
                return None
            if state.is_finished and (seen_running or self._stood_still_since(sent)):
                return self._held_short(command, state.T_base_tcp, translation, rotation)
            if time.monotonic() > deadline:
                self._fail(
                    IiwaTimeoutError(
                        f"{command} did not finish within {self.config.motion_timeout_s} s "
                        f"({translation * 1e3:.1f} mm, "
                        f"{np.rad2deg(rotation):.2f} deg from its goal, isFinished {str(state.is_finished).lower()})"
                    )
                )
            time.sleep(0.01)

    def _pose_records(self) -> int:
        """How many pose records have come so far."""
        with self._lock:
            return self._state.pose_records

    def _stood_still_since(self, sent: _SentMotion) -> bool:
        """Whether enough pose records and time came since the command for its motion to have begun and run its
        path, the last records at rest."""
        if time.monotonic() - sent.sent_s < sent.path_s:
            return False
        with self._lock:
            return self._state.pose_records - sent.records_before >= SETTLED_RECORDS and self.poses.resting()

    def _held_short(self, command: str, T_base_reached: np.ndarray, translation_m: float, rotation_rad: float) -> str:
        """Log a motion the arm finished short of its goal, set the arm's goal to where it stands (so that it
        stops pressing on what holds it), and say by how much; a fault beyond the limits."""
        config = self.config
        shortfall = f"{command} held {translation_m * 1e3:.1f} mm, {np.rad2deg(rotation_rad):.2f} deg short of its goal"
        if translation_m > config.held_short_max_m or rotation_rad > config.held_short_max_rad:
            self._fail(
                IiwaMotionError(
                    f"{shortfall}, beyond the {config.held_short_max_m * 1e3:.1f} mm, "
                    f"{np.rad2deg(config.held_short_max_rad):.1f} deg a motion may end short"
                )
            )
        self._record("held_short", command=command, short_mm=translation_m * 1e3, short_deg=np.rad2deg(rotation_rad))
        self._send(f"setPositionXYZABC {xyzabc_text(T_base_reached)} lin")
        return shortfall

    def _attached_gripper(self) -> WSG50:
        if self.gripper is None:
            raise IiwaError("no gripper attached")
        self._finish_streamed_motion()
        return self.gripper

    def set_gripper(self, width_m: float) -> None:
        self._attached_gripper().move(width_m)

    def open_gripper(self) -> None:
        gripper = self._attached_gripper()
        gripper.release(gripper.config.max_width_m)

    def close_gripper(self) -> None:
        gripper = self._attached_gripper()
        gripper.grasp(gripper.config.min_width_m)

    def stop(self) -> None:
        """Stop the arm now; after a fault (which stopped it already and closed the connection) only logged."""
        if self._closed:
            self._record("stop", note="driver closed after a fault; forceStop was sent then")
            return
        self._streamed = None
        self._send("forceStop")

    def reset(self, seed: int | None = None) -> Observation:
        """A real robot has no seeded world to reset: this only observes."""
        return self.observe()

    def _shutdown(self) -> None:
        """Close the connection gracefully: what was sent (a last ``forceStop``) is delivered before the
        end of the stream, not discarded by a reset."""
        self._closed = True
        connection, self._connection = self._connection, None
        if connection is not None:
            try:
                connection.shutdown(socket.SHUT_WR)
                connection.settimeout(CLOSE_DRAIN_S)
                deadline = time.monotonic() + CLOSE_DRAIN_S
                while time.monotonic() < deadline and connection.recv(4096):
                    pass  # unread state records would make closing reset the connection
            except OSError:
                pass
            connection.close()
        if not self.config.dry_run:
            self._listener.close()

    def close(self) -> None:
        """Stop the arm and the gripper, then close everything; idempotent."""
        if self._closed:
            return
        try:
            if self._connection is not None or self.config.dry_run:
                self.stop()
        finally:
            self._record("close")
            self._shutdown()
            if self.gripper is not None:
                self.gripper.close()

    def __enter__(self) -> KukaSunriseIIWA:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
