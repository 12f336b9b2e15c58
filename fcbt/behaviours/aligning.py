"""What the leaves that align the live view to a demo frame share: FrameAlign's appearance checks
(a parameter group), the object they align on, and the view of every alignment
that the run's video and recording show."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from fcbt.behaviours.base import Leaf
from fcbt.behaviours.context import FOCUS_KEY, AlignmentView, TaskContext
from fcbt.hw.robot import Observation
from fcbt.perception import se3
from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.align_result import AlignResult, AlignTarget
from fcbt.perception.look_alikes import find_look_alikes
from fcbt.perception.rgbd import RGBDFrame, with_region_hidden
from fcbt.tree.params import POSITIVE, Range, param


@dataclass(frozen=True, kw_only=True)
class AppearanceChecks:
    """FrameAlign's appearance checks, and whether it uses the live depth, per leaf."""

    min_ncc: float | None = param(
        FrameAlignConfig.min_appearance_ncc,
        doc="FrameAlign's appearance check: a fit whose mapped pixels correlate less is 'inconsistent'; "
        "null turns it off, which suits flat-coloured objects, whose correlation is mostly noise.",
        range=Range(-1, 1),
    )
    max_chroma_shift: float | None = param(
        FrameAlignConfig.max_chroma_shift,
        doc="FrameAlign's colour check: a fit that maps the object onto other colours is 'inconsistent', "
        "for flat-coloured objects; null (default) turns it off.",
        range=POSITIVE,
    )
    live_depth: bool = param(
        FrameAlignConfig.live_depth,
        doc="false: align without the live depth (the live image against the demo frame's own depth), for a view "
        "inside the camera's minimum range, where the live frame has colour alone; the camera-range check then "
        "asks only that the demo frame has depth on the object.",
    )


class AligningLeaf(Leaf):
    """A leaf that aligns the live view to a demo frame on an object (its ``object`` parameter, or the
    one in focus); its params have ``frame``, ``object`` and the appearance checks."""

    READS = (FOCUS_KEY,)

    def object_name(self) -> str:
        """The object aligned on: the leaf's own, or the one in focus."""
        return self.params.object or self.blackboard.get(FOCUS_KEY)

    def missing_object(self, object_name: str) -> str | None:
        """The feedback when the demo has no such object (the leaf then fails), or None."""
        if object_name not in self.context.demo.info.object_names:
            return f"object {object_name!r} is not in the demo"
        return None

    def focused_target(self) -> tuple[str, AlignTarget] | None:
        """The object aligned on and the prepared demo frame of it; None, with the feedback said, when the
        demo has no such object (the leaf then fails)."""
        object_name = self.object_name()
        missing = self.missing_object(object_name)
        if missing:
            self.feedback_message = missing
            return None
        return object_name, self.context.target(self.params.frame, object_name)

    def alignment_record(self, result: AlignResult, object_name: str) -> dict:
        """An alignment of this leaf's frame as the blackboard's ``/fcbt/alignment`` and the run log keep it."""
        return {
            "status": result.status.value,
            "reason": result.reason,
            "inliers": result.n_inliers,
            "frame": self.params.frame,
            "object": object_name,
        }

    def align(
        self,
        target: AlignTarget,
        prior: np.ndarray | None = None,
        among_look_alikes: bool = False,
        held_object: str = "",
    ) -> tuple[Observation, AlignResult]:
        """Observe, align to the prepared demo ``target`` with this leaf's appearance checks (warm-started
        from ``prior``), and show the alignment in the run's video and recording. Without a prior and
        ``among_look_alikes``, where the live view holds several objects coloured like the demo's, all but the
        one nearest the demo's placement of it are hidden from the alignment; with ``held_object``, the live
        pixels where this leaf's demo frame shows that (held) object are hidden from it."""
        context, params = self.context, self.params
        live = context.robot.observe()
        frame = live.frame
        if held_object:
            demo = context.demo
            frame = with_region_hidden(frame, demo.frames[params.frame].mask == demo.object_id(held_object))
        if prior is None and among_look_alikes:
            frame = self._among_look_alikes(frame, live.T_base_cam)
        aligner = context.aligner(params.min_ncc, params.max_chroma_shift, params.live_depth)
        result = aligner.align_prepared(target, frame, prior)
        context.events.alignment = AlignmentView(params.frame, target, live, result)
        return live, result

    def _among_look_alikes(self, frame: RGBDFrame, T_base_live: np.ndarray) -> RGBDFrame:
        """The live frame with every look-alike but the one nearest the demo's placement of the object hidden,
        where there are several (recorded in the run log); as it is where there is one or none."""
        demo = self.context.demo_colours(self.params.frame, self.object_name())
        found = None if demo is None else find_look_alikes(demo, frame)
        if found is None or len(found.live) < 2:
            return frame
        demo_frame = self.context.demo.frames[self.params.frame]
        T_demo_live = se3.invert(demo_frame.T_base_tcp @ self.context.demo.info.camera.T_tcp_cam) @ T_base_live
        chosen = found.nearest(T_demo_live)
        self.context.record(
            self.name,
            look_alikes={
                "count": len(found.live),
                "kept_centre_cam_m": [round(float(x), 4) for x in chosen.centre_cam],
                "kept_area_share": round(chosen.area_m2 / found.demo_object.area_m2, 3),
            },
        )
        return found.others_hidden(frame, T_demo_live)


class AttemptedAlignment(AligningLeaf):
    """An aligning leaf that holds still and tries again after a failed alignment, up to its params'
    ``attempts`` in a row."""

    def __init__(self, name: str, context: TaskContext, params: object) -> None:
        super().__init__(name, context, params)
        self.failures = 0

    def initialise(self) -> None:
        self.failures = 0

    def failed_attempt(self, result: AlignResult) -> Status:
        """Count a failed alignment and say it: RUNNING while attempts are left, FAILURE after the last."""
        self.failures += 1
        self.feedback_message = f"alignment {result.status.value}: {result.reason} ({self.failures} in a row)"
        return Status.FAILURE if self.failures >= self.params.attempts else Status.RUNNING
