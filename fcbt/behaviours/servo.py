"""``servo``: FrameAlign visual servoing to one demo frame."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from fcbt.behaviours.aligning import AligningLeaf, AppearanceChecks
from fcbt.behaviours.base import motion_summary
from fcbt.behaviours.context import ALIGNMENT_KEY, DEMO_FRAME_KEY, FOCUS_KEY, TaskContext
from fcbt.behaviours.servo_step import AXES, ServoGains, is_motion, prior_after_step, servo_step
from fcbt.demos.demo import Demo
from fcbt.perception.align_result import AlignResult
from fcbt.tree.params import POSITIVE, Items, Range, check_frame, check_object, param
from fcbt.tree.registry import register

__all__ = ["AXES", "Servo", "ServoParams"]


@dataclass(frozen=True, kw_only=True)
class ServoParams(AppearanceChecks):
    """Align the live wrist view to a demo frame with FrameAlign and move the TCP there, a fraction of
    the estimated motion per tick, until the remaining motion is under the thresholds."""

    frame: int = param(doc="The demo frame to align to.")
    object: str = param("", doc="The object whose mask is used (default: the one in focus).")
    gain: float = param(
        0.8, doc="The fraction of the estimated motion moved per tick.", range=Range(0, 1, low_open=True)
    )
    threshold_mm: float = param(
        1.0,
        doc="Done when the remaining TCP translation is under this (mm), and the rotation under threshold_deg.",
        range=POSITIVE,
    )
    threshold_deg: float = param(
        0.5,
        doc="Done when the remaining TCP rotation is under this (deg), and the translation under threshold_mm.",
        range=POSITIVE,
    )
    max_step_mm: float = param(
        20.0, doc="The largest translation one tick sends (mm); the robot's safety layer clips again.", range=POSITIVE
    )
    max_step_deg: float = param(
        5.0, doc="The largest rotation one tick sends (deg); the robot's safety layer clips again.", range=POSITIVE
    )
    settle_ticks: int = param(
        1,
        doc="SUCCESS once the remaining motion was under the thresholds on this many consecutive ticks, moving "
        "on meanwhile: more than 1 for a noisy camera, whose single estimate can fall under them by chance.",
        range=POSITIVE,
    )
    max_steps: int = param(60, doc="FAILURE after that many ticks.", range=POSITIVE)
    lost_ticks: int = param(
        5, doc="FAILURE after that many consecutive failed alignments (each one holds still).", range=POSITIVE
    )
    axes: tuple[str, ...] = param(
        AXES, doc="The TCP-frame axes servoed (others are not moved).", items=Items(choices=AXES)
    )
    copy_height: bool = param(
        False, doc="Instead of servoing it, bring the TCP's height in the base frame to the demo frame's."
    )
    look_alikes: bool = param(
        False,
        doc="Where an alignment starts cold (the first, or after a lost one) and the live view holds several "
        "objects coloured like the demo's, hide all but the one nearest the demo's placement of the object from "
        "it (a same-coloured twin beside it can otherwise draw the fit).",
    )
    held_object: str = param(
        "",
        doc="An object the fingers hold, which moves with the camera: the live pixels where the demo frame shows "
        "it (and 3 px around) are hidden from every alignment (painted over, their depth made invalid), so that "
        "an object moved behind it is not compared with it. Empty: none.",
    )

    @property
    def gains(self) -> ServoGains:
        """The servo step's settings."""
        return ServoGains(
            gain=self.gain,
            threshold_mm=self.threshold_mm,
            threshold_deg=self.threshold_deg,
            max_step_mm=self.max_step_mm,
            max_step_deg=self.max_step_deg,
            axes=self.axes,
            copy_height=self.copy_height,
        )

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """The frame and object must be in the demo, and the object visible in that frame."""
        yield "frame", check_frame(self.frame, demo)
        yield "object", check_object(self.object, demo)
        yield "held_object", check_object(self.held_object, demo)
        if (
            self.object
            and check_frame(self.frame, demo) is None
            and check_object(self.object, demo) is None
            and not (demo.frames[self.frame].mask == demo.object_id(self.object)).any()
        ):
            yield "object", f"object {self.object!r} is not visible in demo frame {self.frame}"


class Servo(AligningLeaf):
    """RUNNING while moving; SUCCESS once the remaining motion is under the thresholds (on ``settle_ticks``
    consecutive ticks); FAILURE after
    ``max_steps`` ticks or ``lost_ticks`` consecutive failed alignments (the arm is held still on
    every failed alignment). A motion sent never exceeds ``max_step_mm`` / ``max_step_deg``.
    """

    READS = (FOCUS_KEY,)
    WRITES = (DEMO_FRAME_KEY, ALIGNMENT_KEY)

    def __init__(self, name: str, context: TaskContext, params: ServoParams) -> None:
        super().__init__(name, context, params)
        self._gains = params.gains
        self._steps = 0
        self._lost = 0
        self._settled = 0
        self._prior: np.ndarray | None = None

    def initialise(self) -> None:
        self._steps = 0
        self._lost = 0
        self._settled = 0
        self._prior = None
        self.blackboard.set(DEMO_FRAME_KEY, self.params.frame)

    def update(self) -> Status:
        context, params = self.context, self.params
        object_name = self.object_name()
        missing = self.missing_object(object_name)
        if missing:
            self.feedback_message = missing
            return Status.FAILURE
        if self._steps >= params.max_steps:
            self.feedback_message = f"not aligned after {params.max_steps} steps"
            context.robot.stop()
            return Status.FAILURE
        self._steps += 1
        target = context.target(params.frame, object_name)
        if not target.mask.any():
            self.feedback_message = f"{object_name!r} is not visible in demo frame {params.frame}"
            return Status.FAILURE
        live, result = self.align(target, self._prior, params.look_alikes, params.held_object)
        alignment = self.alignment_record(result, object_name)
        if not result.ok or not is_motion(result.T_live_demo):
            return self._lost_alignment(alignment, result)
        self._lost = 0
        T_tcp_cam = live.camera.T_tcp_cam
        step = servo_step(
            result.T_live_demo, T_tcp_cam, self._gains, live.T_base_tcp, context.demo.frames[params.frame].T_base_tcp
        )
        alignment.update(translation_mm=step.error_mm, rotation_deg=step.error_deg)
        self.blackboard.set(ALIGNMENT_KEY, alignment)
        self.feedback_message = f"frame {params.frame}: {step.error_mm:.1f} mm {step.error_deg:.2f} deg"
        self._settled = self._settled + 1 if step.converged else 0
        if self._settled >= params.settle_ticks:
            context.record(self.name, alignment=alignment, converged=True)
            return Status.SUCCESS
        report = context.robot.move_tcp(step.T_tcp_step)
        context.record(
            self.name,
            alignment=alignment,
            commanded=motion_summary(step.T_tcp_step),
            clipped=step.clipped or report.clipped,
            rejected=report.rejected,
            sent=motion_summary(report.T_tcp_sent),
        )
        self._prior = prior_after_step(result.T_live_demo, report.T_tcp_sent, T_tcp_cam)
        return Status.RUNNING

    def _lost_alignment(self, alignment: dict, result: AlignResult) -> Status:
        """Hold still after a failed alignment; FAILURE after ``lost_ticks`` in a row."""
        self._lost += 1
        self._settled = 0
        self._prior = None
        self.context.robot.stop()
        self.blackboard.set(ALIGNMENT_KEY, alignment)
        self.context.record(self.name, alignment=alignment, lost=self._lost)
        why = f"{result.status.value}: {result.reason}" if not result.ok else "not a rigid transform"
        self.feedback_message = f"alignment {why} ({self._lost} in a row)"
        return Status.FAILURE if self._lost >= self.params.lost_ticks else Status.RUNNING


def _label(params: ServoParams) -> str:
    return f"servo {params.frame}" + (f" {params.object}" if params.object else "")


register(
    Servo.node_type(
        "servo",
        ServoParams,
        label=_label,
        colour="#f4b183",
        detail=lambda params: f" | frame {params.frame}, < {params.threshold_mm:g} mm {params.threshold_deg:g}°",
    )
)
