"""``replay`` and ``move``: blind TCP motions, from the demo between two frames or given explicitly."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import py_trees
from py_trees.common import Status

from fcbt.behaviours.context import DEMO_FRAME_KEY, TaskContext
from fcbt.behaviours.servo import AXES, motion_summary, restrict_to_axes
from fcbt.perception import se3


@dataclass(frozen=True, kw_only=True)
class StepLimits:
    """What ``replay`` and ``move`` share: the largest step per tick, the arrival tolerance, the step
    budget (FAILURE after it) and the TCP-frame ``axes`` moved (e.g. ``[x, y, z, yaw]`` for an arm
    that keeps its tool facing down)."""

    max_step_mm: float = 20.0
    max_step_deg: float = 5.0
    tolerance_mm: float = 1.0
    tolerance_deg: float = 0.5
    max_steps: int = 60
    axes: tuple[str, ...] = AXES


@dataclass(frozen=True, kw_only=True)
class ReplayParams(StepLimits):
    """Parameters of a ``replay`` leaf, within the step limits. ``reference: relative`` (default): move
    by the demo's TCP motion from frame ``start`` to frame ``stop``, from where the TCP is when the leaf
    starts; ``reference: base``: go to the demo's TCP pose at ``stop`` in the robot base frame (for a
    move between objects placed independently of each other, e.g. from a grasp to a container, where
    the motion relative to the first object misses the second; the robot must stand where it stood).
    ``relative_to``: with ``reference: base``, the key of a ``measure`` leaf's placement: go to the
    demo's pose moved as the measured object was moved from where it stood in the demo."""

    start: int
    stop: int
    reference: Literal["relative", "base"] = "relative"
    relative_to: str = ""


@dataclass(frozen=True, kw_only=True)
class MoveParams(StepLimits):
    """Parameters of a ``move`` leaf: a relative TCP motion in the TCP frame at the start of the leaf
    (``translation_mm`` [x, y, z], ``rotation_deg`` a rotation vector), within the step limits."""

    translation_mm: tuple[float, ...] = (0.0, 0.0, 0.0)
    rotation_deg: tuple[float, ...] = (0.0, 0.0, 0.0)


class RelativeMotion(py_trees.behaviour.Behaviour):
    """Go to the goal pose (``replay``: the demo's motion from where the leaf starts, or the demo's pose in
    the base frame; ``move``: the given motion) closed-loop on the measured TCP pose, one clipped step a tick."""

    def __init__(self, name: str, context: TaskContext, params: ReplayParams | MoveParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self._T_base_goal: np.ndarray | None = None
        self._steps = 0

    def goal(self, T_base_tcp: np.ndarray) -> np.ndarray | None:
        """``T_base_goal`` for a leaf that starts at ``T_base_tcp`` (None: its placement is not measured)."""
        params = self.params
        if isinstance(params, ReplayParams):
            frames = self.context.demo.frames
            if params.reference == "base":
                if not params.relative_to:
                    return frames[params.stop].T_base_tcp
                placement = self.context.placements.get(params.relative_to)
                return None if placement is None else placement @ frames[params.stop].T_base_tcp
            return T_base_tcp @ se3.invert(frames[params.start].T_base_tcp) @ frames[params.stop].T_base_tcp
        return T_base_tcp @ se3.from_rotvec(np.deg2rad(params.rotation_deg), np.asarray(params.translation_mm) * 1e-3)

    def initialise(self) -> None:
        self._steps = 0
        self._T_base_goal = self.goal(self.context.robot.observe().T_base_tcp)
        if isinstance(self.params, ReplayParams):
            self.context.blackboard.set(DEMO_FRAME_KEY, self.params.stop)

    def update(self) -> Status:
        params = self.params
        if self._T_base_goal is None:
            self.feedback_message = f"no placement {params.relative_to!r} was measured before this replay"
            return Status.FAILURE
        T_base_tcp = self.context.robot.observe().T_base_tcp
        T_tcp_goal = restrict_to_axes(se3.invert(T_base_tcp) @ self._T_base_goal, params.axes)
        error_mm = se3.translation_norm(T_tcp_goal) * 1e3
        error_deg = float(np.rad2deg(se3.rotation_angle(T_tcp_goal)))
        self.feedback_message = f"{error_mm:.1f} mm {error_deg:.2f} deg to go"
        if error_mm < params.tolerance_mm and error_deg < params.tolerance_deg:
            return Status.SUCCESS
        if self._steps >= params.max_steps:
            self.feedback_message = f"{error_mm:.1f} mm {error_deg:.2f} deg short after {params.max_steps} steps"
            self.context.robot.stop()
            return Status.FAILURE
        self._steps += 1
        T_tcp_step, clipped = se3.clip_transform(
            T_tcp_goal, params.max_step_mm * 1e-3, float(np.deg2rad(params.max_step_deg))
        )
        report = self.context.robot.move_tcp(T_tcp_step)
        self.context.record(
            self.name,
            remaining={"translation_mm": error_mm, "rotation_deg": error_deg},
            commanded=motion_summary(T_tcp_step),
            clipped=clipped or report.clipped,
            rejected=report.rejected,
            sent=motion_summary(report.T_tcp_sent),
        )
        if report.rejected:
            self.feedback_message = f"motion rejected: {'; '.join(report.reasons)}"
            return Status.FAILURE
        return Status.RUNNING
