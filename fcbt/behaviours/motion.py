"""``replay``, ``move`` and ``turn``: blind TCP motions, from the demo between two frames, given explicitly, or
about an axis the demo places."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np
from py_trees.common import Status

from fcbt.behaviours.base import Leaf, motion_summary
from fcbt.behaviours.context import DEMO_FRAME_KEY, PLACEMENTS_KEY, TaskContext
from fcbt.behaviours.servo_step import AXES, restrict_to_axes
from fcbt.demos.demo import Demo
from fcbt.hw.safety import MotionReport
from fcbt.perception import se3
from fcbt.tree.params import POSITIVE, Implies, Items, When, check_frame, param
from fcbt.tree.registry import Requirement, register


@dataclass(frozen=True, kw_only=True)
class StepLimits:
    """What ``replay``, ``move`` and ``search`` share: the step size per tick, the arrival tolerance, the step
    budget and the axes moved."""

    max_step_mm: float = param(20.0, doc="The largest translation one tick sends (mm).", range=POSITIVE)
    max_step_deg: float = param(5.0, doc="The largest rotation one tick sends (deg).", range=POSITIVE)
    tolerance_mm: float = param(1.0, doc="Arrived when the remaining translation is under this (mm).", range=POSITIVE)
    tolerance_deg: float = param(0.5, doc="Arrived when the remaining rotation is under this (deg).", range=POSITIVE)
    max_steps: int = param(60, doc="FAILURE after that many steps.", range=POSITIVE)
    axes: tuple[str, ...] = param(
        AXES,
        doc="The TCP-frame axes moved (e.g. [x, y, z, yaw] for an arm that keeps its tool facing down).",
        items=Items(choices=AXES),
    )

    def tcp_goal(self, T_base_tcp: np.ndarray, T_base_goal: np.ndarray) -> np.ndarray:
        """``T_tcp_goal``: the goal in the current TCP frame, restricted to the axes moved."""
        return restrict_to_axes(se3.invert(T_base_tcp) @ T_base_goal, self.axes)

    def arrived(self, T_tcp_goal: np.ndarray) -> bool:
        """Whether the remaining motion ``T_tcp_goal`` is under both arrival tolerances."""
        return (
            se3.translation_norm(T_tcp_goal) * 1e3 < self.tolerance_mm
            and np.rad2deg(se3.rotation_angle(T_tcp_goal)) < self.tolerance_deg
        )


@dataclass(frozen=True, kw_only=True)
class BlockedEnd:
    """What ``replay`` and ``move`` share: an end for a motion that meets a surface before its goal (lowering
    a held object onto a floor or a peg), where the arm stops moving towards the goal."""

    blocked_within_mm: float | None = param(
        None,
        doc="Also SUCCESS when the TCP is blocked within this distance of the goal (mm): its last blocked_steps "
        "steps together brought it less than blocked_progress_mm nearer, with the rotation within "
        "tolerance_deg. null: only arrival counts.",
        range=POSITIVE,
    )
    blocked_steps: int = param(3, doc="The steps over which a blocked TCP's progress is measured.", range=POSITIVE)
    blocked_progress_mm: float = param(
        0.2, doc="Less progress than this (mm) over blocked_steps steps is blocked.", range=POSITIVE
    )

    def blocked(self, remaining_mm: list[float], rotation_deg: float, tolerance_deg: float) -> bool:
        """Whether a motion whose remaining translation was ``remaining_mm`` before each step so far (the
        last: now) is blocked near its goal."""
        if self.blocked_within_mm is None or len(remaining_mm) <= self.blocked_steps:
            return False
        now = remaining_mm[-1]
        progress = remaining_mm[-1 - self.blocked_steps] - now
        return now < self.blocked_within_mm and progress < self.blocked_progress_mm and rotation_deg < tolerance_deg


@dataclass(frozen=True, kw_only=True)
class ReplayParams(BlockedEnd, StepLimits):
    """Move by the demo's TCP motion between two frames, or to the demo's TCP pose in the base frame,
    closed-loop on the measured TCP pose within the step limits."""

    start: int = param(doc="The demo frame the motion starts from.")
    stop: int = param(doc="The demo frame the motion ends at.")
    reference: Literal["relative", "base"] = param(
        "relative",
        doc="``relative``: the demo's motion from start to stop, from where the TCP is when the leaf starts; "
        "``base``: the demo's TCP pose at stop in the robot base frame (for a move between objects placed "
        "independently of each other, e.g. from a grasp to a container; the robot must stand where it stood).",
    )
    relative_to: str = param(
        "",
        doc="With reference: base, the key of a measure leaf's placement: go to the demo's pose moved as the "
        "measured object was moved from where it stood in the demo.",
    )

    RULES: ClassVar = (
        Implies(When("relative_to"), When("reference", ("base",)), "relative_to", "relative_to needs reference: base"),
    )

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """start and stop must be in the demo."""
        yield "start", check_frame(self.start, demo, "start frame")
        yield "stop", check_frame(self.stop, demo, "stop frame")


@dataclass(frozen=True, kw_only=True)
class MoveParams(BlockedEnd, StepLimits):
    """A relative TCP motion in the TCP frame at the start of the leaf, closed-loop on the measured TCP
    pose within the step limits."""

    translation_mm: tuple[float, ...] = param(
        (0.0, 0.0, 0.0), doc="The translation [x, y, z] (mm).", items=Items(length=3)
    )
    rotation_deg: tuple[float, ...] = param(
        (0.0, 0.0, 0.0), doc="The rotation, a rotation vector [x, y, z] (deg).", items=Items(length=3)
    )


@dataclass(frozen=True, kw_only=True)
class TurnParams(StepLimits):
    """Turn the TCP about the z axis of the demo's TCP at frame ``about`` (the grasp's frame: the axis through
    the object between the fingers), placed as the demo saw it from frame ``frame``, the view the arm is at: for
    an object that looks the same turned so, the same grasp from another side, where something stands in the
    demo's way. Every motion that follows relative to the TCP (``replay``, a servo on the symmetric object) then
    stays turned."""

    frame: int = param(doc="The demo frame whose view the arm is at when the leaf starts.")
    about: int = param(doc="The demo frame whose TCP z axis the turn is about.")
    turn_deg: float = param(90.0, doc="The turn, right-handed about that axis (deg; 0: no motion).")

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """frame and about must be in the demo."""
        yield "frame", check_frame(self.frame, demo)
        yield "about", check_frame(self.about, demo, "about frame")


def turned_about(T_base_tcp: np.ndarray, T_tcp_axis: np.ndarray, turn_rad: float) -> np.ndarray:
    """``T_base_goal``: the TCP at ``T_base_tcp`` turned by ``turn_rad`` about the z axis of the frame
    ``T_tcp_axis`` (given in the TCP frame)."""
    T_axis_turned = se3.from_rotvec([0.0, 0.0, turn_rad])
    return T_base_tcp @ T_tcp_axis @ T_axis_turned @ se3.invert(T_tcp_axis)


def step_towards(
    context: TaskContext, leaf_name: str, T_tcp_goal: np.ndarray, limits: StepLimits, **fields: object
) -> MotionReport:
    """Send one step towards ``T_tcp_goal`` (a pose in the current TCP frame), clipped to the step limits,
    and record it in the run log with ``fields``; the robot's report on the motion."""
    T_tcp_step, clipped = se3.clip_transform(
        T_tcp_goal, limits.max_step_mm * 1e-3, float(np.deg2rad(limits.max_step_deg))
    )
    report = context.robot.move_tcp(T_tcp_step)
    context.record(
        leaf_name,
        **fields,
        commanded=motion_summary(T_tcp_step),
        clipped=clipped or report.clipped,
        rejected=report.rejected,
        sent=motion_summary(report.T_tcp_sent),
    )
    return report


class RelativeMotion(Leaf):
    """Go to the leaf's goal pose (``goal``) closed-loop on the measured TCP pose, one clipped step a tick;
    SUCCESS also when blocked near it (``BlockedEnd``); FAILURE when the goal is unknown, after ``max_steps``
    steps or when the robot rejects a motion."""

    def __init__(self, name: str, context: TaskContext, params: ReplayParams | MoveParams | TurnParams) -> None:
        super().__init__(name, context, params)
        self._T_base_goal: np.ndarray | None = None
        self._steps = 0
        self._remaining_mm: list[float] = []

    def goal(self, T_base_tcp: np.ndarray) -> np.ndarray | None:
        """``T_base_goal`` for a leaf that starts at ``T_base_tcp`` (None: not known)."""
        raise NotImplementedError

    def no_goal(self) -> str:
        """The feedback when the goal is not known."""
        return "the goal is not known"

    def blocked_near_goal(self, error_deg: float) -> bool:
        """Whether the TCP, ``error_deg`` from the goal's rotation now, is blocked near its goal (``BlockedEnd``)."""
        return self.params.blocked(self._remaining_mm, error_deg, self.params.tolerance_deg)

    def initialise(self) -> None:
        self._steps = 0
        self._remaining_mm = []
        self._T_base_goal = self.goal(self.context.robot.observe().T_base_tcp)

    def update(self) -> Status:
        params = self.params
        if self._T_base_goal is None:
            self.feedback_message = self.no_goal()
            return Status.FAILURE
        T_base_tcp = self.context.robot.observe().T_base_tcp
        T_tcp_goal = params.tcp_goal(T_base_tcp, self._T_base_goal)
        error_mm = se3.translation_norm(T_tcp_goal) * 1e3
        error_deg = float(np.rad2deg(se3.rotation_angle(T_tcp_goal)))
        self.feedback_message = f"{error_mm:.1f} mm {error_deg:.2f} deg to go"
        if params.arrived(T_tcp_goal):
            return Status.SUCCESS
        self._remaining_mm.append(error_mm)
        if self.blocked_near_goal(error_deg):
            self.feedback_message = f"blocked {error_mm:.1f} mm {error_deg:.2f} deg short of the goal"
            self.context.record(self.name, blocked={"translation_mm": error_mm, "rotation_deg": error_deg})
            return Status.SUCCESS
        if self._steps >= params.max_steps:
            self.feedback_message = f"{error_mm:.1f} mm {error_deg:.2f} deg short after {params.max_steps} steps"
            self.context.robot.stop()
            return Status.FAILURE
        self._steps += 1
        report = step_towards(
            self.context,
            self.name,
            T_tcp_goal,
            params,
            remaining={"translation_mm": error_mm, "rotation_deg": error_deg},
        )
        if report.rejected:
            self.feedback_message = f"motion rejected: {'; '.join(report.reasons)}"
            return Status.FAILURE
        return Status.RUNNING


class Replay(RelativeMotion):
    """``replay``: the demo's motion from where the leaf starts, or the demo's pose in the base frame
    (moved as a measured object was, with ``relative_to``)."""

    READS = (PLACEMENTS_KEY,)
    WRITES = (DEMO_FRAME_KEY,)

    def goal(self, T_base_tcp: np.ndarray) -> np.ndarray | None:
        params = self.params
        frames = self.context.demo.frames
        if params.reference == "base":
            if not params.relative_to:
                return frames[params.stop].T_base_tcp
            placement = self.blackboard.get(PLACEMENTS_KEY).get(params.relative_to)
            return None if placement is None else placement @ frames[params.stop].T_base_tcp
        return T_base_tcp @ se3.invert(frames[params.start].T_base_tcp) @ frames[params.stop].T_base_tcp

    def no_goal(self) -> str:
        return f"no placement {self.params.relative_to!r} was measured before this replay"

    def initialise(self) -> None:
        super().initialise()
        self.blackboard.set(DEMO_FRAME_KEY, self.params.stop)


class Move(RelativeMotion):
    """``move``: the given motion in the TCP frame at the start of the leaf."""

    def goal(self, T_base_tcp: np.ndarray) -> np.ndarray:
        params = self.params
        return T_base_tcp @ se3.from_rotvec(np.deg2rad(params.rotation_deg), np.asarray(params.translation_mm) * 1e-3)


class Turn(RelativeMotion):
    """``turn``: a turn about the demo's TCP axis at one frame, placed as seen from another."""

    def goal(self, T_base_tcp: np.ndarray) -> np.ndarray:
        params = self.params
        frames = self.context.demo.frames
        T_tcp_axis = se3.invert(frames[params.frame].T_base_tcp) @ frames[params.about].T_base_tcp
        return turned_about(T_base_tcp, T_tcp_axis, float(np.deg2rad(params.turn_deg)))

    def blocked_near_goal(self, error_deg: float) -> bool:
        """A turn has no blocked end: only arrival counts."""
        return False


def _placement_needed(params: ReplayParams) -> tuple[Requirement, ...]:
    if not params.relative_to:
        return ()
    message = "no measure leaf keeps a placement under {key!r} (measured: {known})"
    return (Requirement("placement", params.relative_to, message),)


register(
    Replay.node_type(
        "replay",
        ReplayParams,
        label=lambda params: f"replay {params.start}->{params.stop}",
        colour="#c5e0b4",
        requires=_placement_needed,
    )
)
register(
    Move.node_type(
        "move",
        MoveParams,
        colour="#c5e0b4",
    )
)
register(
    Turn.node_type(
        "turn",
        TurnParams,
        label=lambda params: f"turn {params.turn_deg:g} deg about {params.about}",
        colour="#c5e0b4",
    )
)
