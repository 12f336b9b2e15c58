"""``measure``: where an object stands relative to the demo, from one alignment, without moving."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from fcbt.behaviours.aligning import AppearanceChecks, AttemptedAlignment
from fcbt.behaviours.context import FOCUS_KEY, PLACEMENTS_KEY
from fcbt.demos.demo import Demo
from fcbt.perception import se3
from fcbt.tree.params import POSITIVE, check_frame, check_object, param
from fcbt.tree.registry import Provision, register


@dataclass(frozen=True, kw_only=True)
class MeasureParams(AppearanceChecks):
    """Align the live view to a demo frame while holding still and keep the object's displacement from
    the demo, for a later ``replay`` with ``reference: base`` and ``relative_to`` (e.g. measure a
    container from the start view, then carry a grasped object to it)."""

    frame: int = param(doc="The demo frame to align to.")
    key: str = param(doc="The name the placement is kept under, for a replay's relative_to.")
    object: str = param("", doc="The object whose mask is used (default: the one in focus).")
    planar: bool = param(
        True,
        doc="Keep only the displacement along the table (base x, y and yaw), as for objects standing on it.",
    )
    attempts: int = param(5, doc="FAILURE after that many failed alignments.", range=POSITIVE)

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """The frame and object must be in the demo (an empty key is refused by its declaration)."""
        yield "frame", check_frame(self.frame, demo)
        yield "object", check_object(self.object, demo)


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


class Measure(AttemptedAlignment):
    """Align once without moving and store the object's placement; RUNNING (held still) while the
    alignment fails, FAILURE after ``attempts`` failures."""

    READS = (FOCUS_KEY,)
    WRITES = (PLACEMENTS_KEY,)

    def update(self) -> Status:
        context, params = self.context, self.params
        focused = self.focused_target()
        if focused is None:
            return Status.FAILURE
        object_name, target = focused
        live, result = self.align(target)
        if not result.ok:
            context.record(self.name, alignment={"status": result.status.value, "reason": result.reason})
            return self.failed_attempt(result)
        T_base_demo_live = placement(
            live.T_base_tcp, live.camera.T_tcp_cam, result.T_live_demo, context.demo.frames[params.frame].T_base_tcp
        )
        if params.planar:
            T_base_demo_live = planar(T_base_demo_live)
        self.blackboard.set(PLACEMENTS_KEY, {**self.blackboard.get(PLACEMENTS_KEY), params.key: T_base_demo_live})
        shift_mm = se3.translation_norm(T_base_demo_live) * 1e3
        turn_deg = float(np.rad2deg(se3.rotation_angle(T_base_demo_live)))
        context.record(self.name, placement={"key": params.key, "translation_mm": shift_mm, "rotation_deg": turn_deg})
        self.feedback_message = f"{object_name} is {shift_mm:.1f} mm, {turn_deg:.1f} deg from the demo's"
        return Status.SUCCESS


register(
    Measure.node_type(
        "measure",
        MeasureParams,
        label=lambda params: f"measure {params.key} @{params.frame}",
        colour="#f8cbad",
        provides=lambda params: (Provision("placement", params.key),),
    )
)
