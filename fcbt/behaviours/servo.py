"""``servo``: FrameAlign visual servoing to one demo frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Status

from fcbt.behaviours.context import ALIGNMENT_KEY, DEMO_FRAME_KEY, TaskContext
from fcbt.perception import se3
from fcbt.perception.frame_align import FrameAlignConfig

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class ServoParams:
    """Parameters of a ``servo`` leaf.

    frame: the demo frame to align to. object: the object whose mask is used (default: the one in
    focus). gain: the fraction of the estimated motion moved per tick. threshold_mm / threshold_deg:
    done when the remaining TCP motion is under both. max_step_mm / max_step_deg: the largest motion
    one tick sends (the robot's safety layer clips again). max_steps: FAILURE after that many ticks.
    lost_ticks: FAILURE after that many consecutive failed alignments (each one holds still).
    axes: the TCP-frame axes servoed (others are not moved). copy_height: instead of servoing it,
    bring the TCP's height in the base frame to the demo frame's. min_ncc: FrameAlign's appearance
    check (a fit whose mapped pixels correlate less is "inconsistent"); null turns it off, which suits
    flat-coloured objects, whose correlation is mostly noise. max_chroma_shift: FrameAlign's colour
    check (a fit that maps the object onto other colours is "inconsistent"), for flat-coloured
    objects; null (default) turns it off.
    """

    frame: int
    object: str = ""
    gain: float = 0.8
    threshold_mm: float = 1.0
    threshold_deg: float = 0.5
    max_step_mm: float = 20.0
    max_step_deg: float = 5.0
    max_steps: int = 60
    lost_ticks: int = 5
    axes: tuple[str, ...] = AXES
    copy_height: bool = False
    min_ncc: float | None = FrameAlignConfig.min_appearance_ncc
    max_chroma_shift: float | None = FrameAlignConfig.max_chroma_shift


def restrict_to_axes(T_tcp_motion: np.ndarray, axes: tuple[str, ...]) -> np.ndarray:
    """A TCP motion with the translation and rotation-vector components of the other axes removed."""
    keep = np.array([axis in axes for axis in AXES])
    rotvec = se3.rotvec_of(T_tcp_motion)
    translation = T_tcp_motion[:3, 3].copy()
    translation[~keep[:3]] = 0.0
    rotvec[~keep[3:]] = 0.0
    return se3.from_rotvec(rotvec, translation)


def servo_motion(
    T_live_demo: np.ndarray,
    T_tcp_cam: np.ndarray,
    T_base_tcp_live: np.ndarray,
    T_base_tcp_demo: np.ndarray,
    params: ServoParams,
) -> np.ndarray:
    """The TCP motion ``T_tcp_tcpgoal`` that brings the camera to the demo's view, restricted to the
    servoed axes (and with the demo's height copied when asked); not yet scaled or clipped."""
    T_tcp_goal = restrict_to_axes(T_tcp_cam @ T_live_demo @ se3.invert(T_tcp_cam), params.axes)
    rotvec = se3.rotvec_of(T_tcp_goal)
    translation = T_tcp_goal[:3, 3].copy()
    if params.copy_height:
        R_base_tcp = T_base_tcp_live[:3, :3]
        translation_base = R_base_tcp @ translation
        translation_base[2] = T_base_tcp_demo[2, 3] - T_base_tcp_live[2, 3]
        translation = R_base_tcp.T @ translation_base
    return se3.from_rotvec(rotvec, translation)


class Servo(py_trees.behaviour.Behaviour):
    """Align the live wrist view to a demo frame with FrameAlign and move the TCP there.

    RUNNING while moving; SUCCESS once the remaining motion is under the thresholds; FAILURE after
    ``max_steps`` ticks or ``lost_ticks`` consecutive failed alignments (the arm is held still on
    every failed alignment). A motion sent never exceeds ``max_step_mm`` / ``max_step_deg``.
    """

    def __init__(self, name: str, context: TaskContext, params: ServoParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self._steps = 0
        self._lost = 0
        self._prior: np.ndarray | None = None

    def initialise(self) -> None:
        self._steps = 0
        self._lost = 0
        self._prior = None
        self.context.blackboard.set(DEMO_FRAME_KEY, self.params.frame)

    def _object(self) -> str:
        return self.params.object or self.context.focus

    def update(self) -> Status:
        context, params = self.context, self.params
        object_name = self._object()
        if object_name not in context.demo.info.object_names:
            self.feedback_message = f"object {object_name!r} is not in the demo"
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
        live = context.robot.observe()
        aligner = context.aligner(params.min_ncc, params.max_chroma_shift)
        result = aligner.align_prepared(target, live.frame, self._prior)
        alignment = {
            "status": result.status.value,
            "reason": result.reason,
            "inliers": result.n_inliers,
            "frame": params.frame,
            "object": object_name,
        }
        context.events.panel = (context.demo.frames[params.frame].rgb, target.mask, live.rgb, result, target.window)
        if not result.ok or not _is_motion(result.T_live_demo):
            self._lost += 1
            self._prior = None
            context.robot.stop()
            context.blackboard.set(ALIGNMENT_KEY, alignment)
            context.record(self.name, alignment=alignment, lost=self._lost)
            why = f"{result.status.value}: {result.reason}" if not result.ok else "not a rigid transform"
            self.feedback_message = f"alignment {why} ({self._lost} in a row)"
            if self._lost >= params.lost_ticks:
                return Status.FAILURE
            return Status.RUNNING
        self._lost = 0
        T_tcp_goal = servo_motion(
            result.T_live_demo,
            live.camera.T_tcp_cam,
            live.T_base_tcp,
            context.demo.frames[params.frame].T_base_tcp,
            params,
        )
        error_mm = se3.translation_norm(T_tcp_goal) * 1e3
        error_deg = float(np.rad2deg(se3.rotation_angle(T_tcp_goal)))
        alignment.update(translation_mm=error_mm, rotation_deg=error_deg)
        context.blackboard.set(ALIGNMENT_KEY, alignment)
        self.feedback_message = f"frame {params.frame}: {error_mm:.1f} mm {error_deg:.2f} deg"
        if error_mm < params.threshold_mm and error_deg < params.threshold_deg:
            context.record(self.name, alignment=alignment, converged=True)
            return Status.SUCCESS
        T_tcp_step, clipped = se3.clip_transform(
            se3.scale_transform(T_tcp_goal, params.gain),
            params.max_step_mm * 1e-3,
            float(np.deg2rad(params.max_step_deg)),
        )
        report = context.robot.move_tcp(T_tcp_step)
        context.record(
            self.name,
            alignment=alignment,
            commanded=motion_summary(T_tcp_step),
            clipped=clipped or report.clipped,
            rejected=report.rejected,
            sent=motion_summary(report.T_tcp_sent),
        )
        T_tcp_cam = live.camera.T_tcp_cam
        T_cam_sent = se3.invert(T_tcp_cam) @ report.T_tcp_sent @ T_tcp_cam
        self._prior = se3.invert(T_cam_sent) @ result.T_live_demo
        return Status.RUNNING


def _is_motion(T: np.ndarray) -> bool:
    """Whether an alignment's transform can be moved by: a finite rigid 4x4 (anything else holds still)."""
    T = np.asarray(T)
    return T.shape == (4, 4) and bool(np.all(np.isfinite(T))) and se3.is_rigid(T, atol=1e-4)


def motion_summary(T_tcp_motion: np.ndarray) -> dict:
    """A TCP motion for the run log: translation (mm) and rotation vector (deg)."""
    return {
        "translation_mm": (T_tcp_motion[:3, 3] * 1e3).round(3).tolist(),
        "rotation_deg": np.rad2deg(se3.rotvec_of(T_tcp_motion)).round(4).tolist(),
    }
