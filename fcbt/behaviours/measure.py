"""``measure``: where an object stands relative to the demo, from one alignment, without moving."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import py_trees
from py_trees.common import Status

from fcbt.behaviours.context import TaskContext
from fcbt.perception import se3
from fcbt.perception.frame_align import FrameAlignConfig


@dataclass(frozen=True)
class MeasureParams:
    """Parameters of a ``measure`` leaf: align the live view to demo ``frame`` on ``object`` (default:
    the one in focus) while holding still, and keep the object's displacement from the demo under
    ``key``, for a later ``replay`` with ``reference: base`` and ``relative_to: key`` (e.g. measure a
    container from the start view, then carry a grasped object to it). ``planar`` keeps only the
    displacement along the table (base x, y and yaw), as for objects standing on it. FAILURE after
    ``attempts`` failed alignments. min_ncc / max_chroma_shift: FrameAlign's appearance checks, as
    for ``servo``.
    """

    frame: int
    key: str
    object: str = ""
    planar: bool = True
    attempts: int = 5
    min_ncc: float | None = FrameAlignConfig.min_appearance_ncc
    max_chroma_shift: float | None = FrameAlignConfig.max_chroma_shift


def placement(
    T_base_tcp_live: np.ndarray, T_tcp_cam: np.ndarray, T_live_demo: np.ndarray, T_base_tcp_demo: np.ndarray
) -> np.ndarray:
    """``T_base_demo_live``: the base-frame displacement that takes the demo camera's pose to where the
    live camera would see the object as the demo did (and so any demo pose near the object to its
    live counterpart, by left multiplication)."""
    T_base_cam_wanted = T_base_tcp_live @ T_tcp_cam @ T_live_demo
    return T_base_cam_wanted @ se3.invert(T_base_tcp_demo @ T_tcp_cam)


def planar(T_base_demo_live: np.ndarray) -> np.ndarray:
    """The displacement along the table only: base-frame x, y and the yaw about the base z axis."""
    yaw = float(np.arctan2(T_base_demo_live[1, 0], T_base_demo_live[0, 0]))
    return se3.from_rotvec([0.0, 0.0, yaw], [T_base_demo_live[0, 3], T_base_demo_live[1, 3], 0.0])


class Measure(py_trees.behaviour.Behaviour):
    """Align once without moving and store the object's placement; RUNNING (held still) while the
    alignment fails, FAILURE after ``attempts`` failures."""

    def __init__(self, name: str, context: TaskContext, params: MeasureParams) -> None:
        super().__init__(name)
        self.context = context
        self.params = params
        self._failures = 0

    def initialise(self) -> None:
        self._failures = 0

    def update(self) -> Status:
        context, params = self.context, self.params
        object_name = params.object or context.focus
        if object_name not in context.demo.info.object_names:
            self.feedback_message = f"object {object_name!r} is not in the demo"
            return Status.FAILURE
        target = context.target(params.frame, object_name)
        live = context.robot.observe()
        result = context.aligner(params.min_ncc, params.max_chroma_shift).align_prepared(target, live.frame)
        context.events.panel = (context.demo.frames[params.frame].rgb, target.mask, live.rgb, result, target.window)
        if not result.ok:
            self._failures += 1
            context.record(self.name, alignment={"status": result.status.value, "reason": result.reason})
            self.feedback_message = f"alignment {result.status.value}: {result.reason} ({self._failures} failed)"
            return Status.FAILURE if self._failures >= params.attempts else Status.RUNNING
        T_base_demo_live = placement(
            live.T_base_tcp, live.camera.T_tcp_cam, result.T_live_demo, context.demo.frames[params.frame].T_base_tcp
        )
        if params.planar:
            T_base_demo_live = planar(T_base_demo_live)
        context.placements[params.key] = T_base_demo_live
        shift_mm = se3.translation_norm(T_base_demo_live) * 1e3
        turn_deg = float(np.rad2deg(se3.rotation_angle(T_base_demo_live)))
        context.record(self.name, placement={"key": params.key, "translation_mm": shift_mm, "rotation_deg": turn_deg})
        self.feedback_message = f"{object_name} is {shift_mm:.1f} mm, {turn_deg:.1f} deg from the demo's"
        return Status.SUCCESS
