"""The simulated world behind the emulated devices: robosuite's iiwa stepped in real time by one thread.

Everything that touches MuJoCo (building the world, stepping it, rendering the wrist camera) happens on
the world's own thread, so that the emulators of the arm, the gripper and the camera, each on its own
thread, only exchange goals and readings with it under a lock. One control step takes
``1 / control_freq`` seconds of wall-clock time when the machine keeps up (``lag_s`` says how far it fell
behind; ``real_time_factor`` how fast the world ran against the wall clock). The arm is a position-controlled
one, as a real iiwa under its Sunrise application is: a motion runs along a straight line from the commanded
pose (where the previous motion ended, or where the arm stopped) to its goal, with a minimum-jerk profile
whose peak speed is the configured Cartesian velocity (at that velocity throughout when it replaces a running
motion, which leaves the arm moving), tracked by robosuite's OSC_POSE controller made stiff enough to reach
its goal and hold it against the joints' friction to a tenth of a millimetre; the motion is finished once
the arm rests at its goal. A new goal replaces the current one from the setpoint the arm had reached, as a
real controller's does. In Cartesian impedance mode (``set_impedance``, the bridge's ``setCartImpCtrl``) the
controller is a spring and damper about the same setpoint instead: each control step its gains are the
impedance's stiffness, turned from the tool frame into the base frame, over the TCP's operational-space
inertia (robosuite scales its gains by that inertia; the diagonal of each is used). In free space the arm
comes to rest within about 0.3 mm of its goal, against the joints' friction; a contact holds it off its
setpoint by the spring's deflection. The camera renders a frame through the sensor model at its own rate.
"""

from __future__ import annotations

import dataclasses
import logging
import threading
import time
from collections import deque
from dataclasses import dataclass

import numpy as np

from fcbt.errors import FcbtError
from fcbt.hw.real.cartesian_impedance import CartesianImpedance
from fcbt.hw.sim.worlds.world import world_named
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

MAX_ROTATION_SPEED_RAD_S = 0.5
MIN_JERK_PEAK = 1.875  # peak over mean speed of a minimum-jerk profile: no part of a motion exceeds its velocity
ARM_STIFFNESS = 3000.0  # the OSC controller's: at rest within 0.1 mm and 0.02 degrees of its goal
FINISHED_WITHIN_M = 0.0003  # the arm reports a motion finished once it rests this close to its goal
FINISHED_WITHIN_RAD = float(np.deg2rad(0.2))
AT_REST_M = 2e-5  # resting: the TCP moved at most this far and turned at most this much in each of the last
AT_REST_RAD = float(np.deg2rad(0.01))
AT_REST_STEPS = 2  # this many control steps
SETTLE_S = 1.0  # past the end of its path, a motion is finished once at rest at its goal, or after this long anyway
GRIPPER_STALL_STEPS = 4  # the fingers have stalled once they moved less than GRIPPER_STALL_M in as many control steps
GRIPPER_STALL_M = 5e-5
GRIPPER_TOLERANCE_M = 0.002
TRUE_POSES_KEPT = 20000  # ten minutes at 30 Hz


def osc_gains(
    impedance: CartesianImpedance, R_base_tcp: np.ndarray, lambda_pos: np.ndarray, lambda_ori: np.ndarray
) -> np.ndarray:
    """The six OSC_POSE stiffness gains (base-frame x, y, z, then rotations) that make robosuite's controller,
    which scales its gains by the TCP's operational-space inertia (``lambda_pos`` kg, ``lambda_ori`` kg m^2),
    as stiff as ``impedance`` for a tool at ``R_base_tcp``, axis by axis (the diagonals)."""
    K_pos, K_rot = impedance.stiffness_in_base(R_base_tcp)
    return np.concatenate([np.diag(K_pos) / np.diag(lambda_pos), np.diag(K_rot) / np.diag(lambda_ori)])


class EmulatedWorldError(FcbtError, RuntimeError):
    """The emulated world could not be built or stopped running."""


@dataclass(frozen=True)
class EmulatedWorldConfig:
    """Which world, in which variation and seed, seen through which sensor model, at what rates.

    camera: the wrist camera's size and field of view (the demo's, as in ``fcbt run --sim``);
    camera_fps: frames per second the camera renders; control_freq: control steps per second.
    """

    world: str
    camera: CameraModel
    seed: int = 0
    variation: str = "default"
    sensor: str = "ideal"
    camera_fps: float = 30.0
    control_freq: int = 30

    def __post_init__(self) -> None:
        if not 0 < self.camera_fps <= 120 or not 1 <= self.control_freq <= 500:
            raise ValueError(f"camera_fps {self.camera_fps} or control_freq {self.control_freq} out of range")


@dataclass(frozen=True)
class ArmState:
    """What the arm reports: its TCP pose, whether its motion finished, whether it is in an error state,
    and the wall-clock time of the step it was read at."""

    T_base_tcp: np.ndarray
    is_finished: bool
    has_error: bool
    time_s: float


@dataclass(frozen=True)
class WorldFrame:
    """One wrist frame: its number (from 1), colour, depth in metres and the wall-clock time it shows."""

    number: int
    rgb: np.ndarray
    depth: np.ndarray
    time_s: float


@dataclass
class _Motion:
    T_base_start: np.ndarray
    T_base_goal: np.ndarray
    duration_s: float
    from_rest: bool = True
    elapsed_s: float = 0.0
    resting_steps: int = 0  # consecutive control steps at rest at the goal past the end of the path


@dataclass
class _Fingers:
    kind: str  # "move", "grasp", "release" or "stop"
    width_m: float
    done: bool = False  # reported done (a move or release is still held at its width after that)
    stopped: bool = False  # no longer controlled
    stalled: int = 0
    last_width_m: float = float("nan")


class EmulatedWorld:
    """The world, its arm goal, its finger command and its latest frame; ``start`` builds it on its thread."""

    def __init__(self, config: EmulatedWorldConfig) -> None:
        self.config = config
        self.cartesian_velocity_m_s = 0.05
        self.lag_s = 0.0
        self.T_tcp_cam: np.ndarray | None = None  # the simulated camera's true mounting, once built
        self.stop_times: list[float] = []  # when the arm was stopped (forceStop, a lost connection, an error)
        self._lock = threading.Lock()
        self._frame_ready = threading.Condition(self._lock)
        self._ready = threading.Event()
        self._stopping = threading.Event()
        self._error: BaseException | None = None
        self._T_base_tcp_before = np.eye(4)  # the TCP one control step ago
        self._stepped_s = 0.0  # simulated seconds stepped, and the monotonic times of the first and the last step
        self._started_s: float | None = None
        self._last_step_s: float | None = None
        self._motion: _Motion | None = None
        self._fingers: _Fingers | None = None
        self._has_error = False
        self._impedance: CartesianImpedance | None = None
        self._compliant = False  # the controller has the impedance's gains (the world's thread only)
        self._state: ArmState | None = None
        self._frame: WorldFrame | None = None
        self._width_m = float("nan")
        self._task_success = False
        self.true_poses: deque[tuple[float, np.ndarray]] = deque(maxlen=TRUE_POSES_KEPT)  # (time, T_base_tcp) a step
        self._thread = threading.Thread(target=self._run, name="emulated-world", daemon=True)

    # -- life cycle ----------------------------------------------------------------------------
    def start(self, timeout_s: float = 300.0) -> None:
        """Build the world on its thread and start stepping it; EmulatedWorldError if that fails."""
        self._thread.start()
        if not self._ready.wait(timeout_s):
            raise EmulatedWorldError(f"the emulated world was not built within {timeout_s} s")
        if self._error is not None:
            raise EmulatedWorldError(f"the emulated world could not be built: {self._error}") from self._error

    def close(self) -> None:
        """Stop stepping and free the simulator; idempotent."""
        self._stopping.set()
        if self._thread.is_alive():
            self._thread.join(timeout=10.0)

    def _run(self) -> None:
        logging.getLogger("robosuite_logs").setLevel(logging.WARNING)
        try:
            sim, sensed = self._build()
        except BaseException as error:  # noqa: BLE001  (said by start(), on the caller's thread)
            self._error = error
            self._ready.set()
            return
        try:
            self._loop(sim, sensed)
        except BaseException as error:  # noqa: BLE001  (the devices see a world that stopped)
            self._error = error
        finally:
            with self._lock:
                self._frame_ready.notify_all()
            sim.close()

    def _build(self):
        from fcbt.hw.sensor import with_sensor
        from fcbt.hw.sim.experts import displace_camera
        from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA
        from fcbt.hw.sim.worlds.world_robot import robot_config_for

        config = self.config
        declared = world_named(config.world)
        robot_config = dataclasses.replace(
            robot_config_for(
                declared, config.variation, config.camera, segmentation=False, control_freq=config.control_freq
            ),
            osc_stiffness=ARM_STIFFNESS,
        )
        sim = RobosuiteIIWA(robot_config)
        sensed = with_sensor(sim, config.sensor, config.seed)
        sensed.reset(seed=config.seed)
        if declared.displace_camera_first:
            displace_camera(sensed, np.random.default_rng(config.seed))
        self._T_base_setpoint = sim.T_base_tcp()
        self._T_base_tcp_before = self._T_base_setpoint
        self.T_tcp_cam = sim.T_tcp_cam
        self._publish(sim, time.time())
        self._ready.set()
        return sim, sensed

    @property
    def running(self) -> bool:
        return self._thread.is_alive() and self._error is None

    # -- stepping ------------------------------------------------------------------------------
    def _loop(self, sim, sensed) -> None:
        step_s = 1.0 / self.config.control_freq
        frame_s = 1.0 / self.config.camera_fps
        next_step = time.monotonic()
        next_frame = 0.0
        sim_time = 0.0
        self._started_s = time.monotonic()
        while not self._stopping.is_set():
            self._step_arm(sim, step_s)
            self._step_fingers(sim)
            sim_time += step_s
            self._stepped_s, self._last_step_s = sim_time, time.monotonic()
            now = time.time()
            self._publish(sim, now)
            if sim_time >= next_frame:
                next_frame += frame_s
                observation = sensed.observe()
                with self._lock:
                    number = self._frame.number + 1 if self._frame else 1
                    self._frame = WorldFrame(number, observation.rgb, observation.depth, now)
                    self._frame_ready.notify_all()
            next_step += step_s
            delay = next_step - time.monotonic()
            if delay > 0:
                time.sleep(delay)
            else:
                self.lag_s = max(self.lag_s, -delay)
                next_step = time.monotonic()

    def _step_arm(self, sim, step_s: float) -> None:
        T_base_tcp = sim.T_base_tcp()
        moved_rad, moved_m = se3.relative_error(T_base_tcp, self._T_base_tcp_before)
        self._T_base_tcp_before = T_base_tcp
        with self._lock:
            motion = self._motion
            if motion is not None:
                motion.elapsed_s += step_s
                fraction = min(1.0, motion.elapsed_s / motion.duration_s)
                along = fraction**3 * (10.0 - 15.0 * fraction + 6.0 * fraction**2) if motion.from_rest else fraction
                T_start_goal = se3.invert(motion.T_base_start) @ motion.T_base_goal
                self._T_base_setpoint = motion.T_base_start @ se3.scale_transform(T_start_goal, along)
                rotation, translation = se3.relative_error(T_base_tcp, motion.T_base_goal)
                at_rest = moved_m <= AT_REST_M and moved_rad <= AT_REST_RAD
                at_goal = translation < FINISHED_WITHIN_M and rotation < FINISHED_WITHIN_RAD
                motion.resting_steps = motion.resting_steps + 1 if fraction >= 1.0 and at_rest and at_goal else 0
                if motion.resting_steps >= AT_REST_STEPS or motion.elapsed_s > motion.duration_s + SETTLE_S:
                    self._motion = None
            target = self._T_base_setpoint.copy()
            impedance = self._impedance
        if impedance is None:
            if self._compliant:
                sim.set_osc_gains(np.full(6, ARM_STIFFNESS))
                self._compliant = False
            sim.step_towards(target)
            return
        sim.set_osc_gains(osc_gains(impedance, T_base_tcp[:3, :3], *sim.operational_space_inertia()), impedance.damping)
        self._compliant = True
        sim.step_towards(target)

    def _step_fingers(self, sim) -> None:
        """One control step of the finger command: a grasp closes until the fingers stall on the part; a move
        or release is position-controlled, done once within tolerance of its width and held there from then
        on (robosuite's fingers run on after their command stops), or stopped where the fingers stall."""
        with self._lock:
            fingers = self._fingers
        if fingers is None or fingers.stopped:
            return
        width = sim.gripper_width_m()
        if fingers.kind == "stop":
            sim.gripper_action, fingers.done, fingers.stopped = 0.0, True, True
            return
        moved = abs(width - fingers.last_width_m) if np.isfinite(fingers.last_width_m) else np.inf
        fingers.stalled = fingers.stalled + 1 if moved < GRIPPER_STALL_M else 0
        fingers.last_width_m = width
        if fingers.kind == "grasp":
            sim.gripper_action = 1.0
            fingers.done = fingers.done or fingers.stalled >= GRIPPER_STALL_STEPS or width <= fingers.width_m
            return
        error = width - fingers.width_m
        if abs(error) <= GRIPPER_TOLERANCE_M:
            sim.gripper_action, fingers.done = 0.0, True
        elif not fingers.done and fingers.stalled >= GRIPPER_STALL_STEPS:
            sim.gripper_action, fingers.done, fingers.stopped = 0.0, True, True
        else:
            sim.gripper_action = 1.0 if error > 0 else -1.0

    def _publish(self, sim, now: float) -> None:
        T_base_tcp = sim.T_base_tcp()
        success = sim.task_success()
        T_base_object = se3.invert(sim.T_world_base()) @ sim.T_world_object()
        with self._lock:
            self._T_base_object = T_base_object
            finished = self._motion is None
            self._state = ArmState(T_base_tcp, finished, self._has_error, now)
            self._width_m = sim.gripper_width_m()
            self._task_success = success
            self.true_poses.append((now, T_base_tcp))

    # -- the arm -------------------------------------------------------------------------------
    def arm_state(self) -> ArmState:
        """The arm's latest state; EmulatedWorldError if the world stopped."""
        self._check_running()
        with self._lock:
            return self._state

    def move_to(self, T_base_goal: np.ndarray) -> None:
        """Start a straight-line motion to a base-frame goal, replacing the current one."""
        with self._lock:
            if self._has_error:
                return
            start = self._T_base_setpoint
            rotation, translation = se3.relative_error(T_base_goal, start)
            from_rest = self._motion is None
            duration = (MIN_JERK_PEAK if from_rest else 1.0) * max(
                translation / self.cartesian_velocity_m_s, rotation / MAX_ROTATION_SPEED_RAD_S, 1e-6
            )
            self._motion = _Motion(start, np.array(T_base_goal, dtype=float), duration, from_rest)

    def move_relative(self, T_tcp_motion: np.ndarray) -> None:
        """Start a tool-frame relative motion from the commanded pose (a ``linRel``: relative to where the
        previous motion ended, or where the arm stopped, not to the arm's measured pose)."""
        with self._lock:
            start = self._T_base_setpoint
        self.move_to(start @ T_tcp_motion)

    def set_impedance(self, impedance: CartesianImpedance | None) -> None:
        """Run the arm in this Cartesian impedance from the next control step, or (None) position-controlled."""
        with self._lock:
            self._impedance = impedance

    def stop_arm(self, error: bool = False) -> None:
        """Stop the arm where it is now; ``error``: and enter the error state (``hasError``)."""
        with self._lock:
            if self._state is not None:
                self._T_base_setpoint = self._state.T_base_tcp
            self._motion = None
            self._has_error = self._has_error or error
            self.stop_times.append(time.time())

    @property
    def simulated_s(self) -> float:
        """Simulated seconds stepped so far."""
        return self._stepped_s

    @property
    def real_time_factor(self) -> float | None:
        """Simulated seconds stepped per wall-clock second, from the first step to the last (1: the world kept
        up with real time); None before the first step."""
        if self._started_s is None or self._last_step_s is None or self._last_step_s <= self._started_s:
            return None
        return self._stepped_s / (self._last_step_s - self._started_s)

    def motion_progress(self) -> float | None:
        """How far the current motion is along its path (0..1), or None when none runs."""
        with self._lock:
            motion = self._motion
            return None if motion is None else min(1.0, motion.elapsed_s / motion.duration_s)

    # -- the fingers ---------------------------------------------------------------------------
    def command_fingers(self, kind: str, width_m: float = 0.0) -> None:
        """Start a finger command: "move" or "release" to a width, "grasp" until the fingers stall, "stop"."""
        with self._lock:
            self._fingers = _Fingers(kind, width_m)

    def fingers_done(self) -> bool:
        with self._lock:
            return self._fingers is None or self._fingers.done

    def finger_width_m(self) -> float:
        self._check_running()
        with self._lock:
            return self._width_m

    # -- the camera ----------------------------------------------------------------------------
    def wait_for_frame(self, after: int, timeout_s: float) -> WorldFrame | None:
        """The first frame numbered above ``after``, waiting up to ``timeout_s``; None if none came."""
        deadline = time.monotonic() + timeout_s
        with self._lock:
            while (self._frame is None or self._frame.number <= after) and self.running:
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._frame_ready.wait(remaining)
            return self._frame if self._frame is not None and self._frame.number > after else None

    # -- the verdict ---------------------------------------------------------------------------
    def task_success(self) -> bool:
        """Whether the world says its task is done (as of the latest step)."""
        with self._lock:
            return self._task_success

    def T_base_object(self) -> np.ndarray:
        """The world's manipulated object in the robot base frame (privileged: for scripted demonstrators)."""
        with self._lock:
            return self._T_base_object

    def _check_running(self) -> None:
        if not self.running:
            raise EmulatedWorldError(f"the emulated world stopped: {self._error or 'closed'}")
