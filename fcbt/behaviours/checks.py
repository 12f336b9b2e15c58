"""Outcome checks: ``holding``, ``in_place`` and ``aligned``. Each looks (the arm holds still) and answers
SUCCESS or FAILURE, so that selectors, ``retry`` and ``timeout`` can act on what happened."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
from py_trees.common import Status

from fcbt.behaviours.aligning import AppearanceChecks, AttemptedAlignment
from fcbt.behaviours.base import Leaf
from fcbt.behaviours.context import ALIGNMENT_KEY, FOCUS_KEY
from fcbt.behaviours.servo_step import AXES, ServoGains, goal_motion, is_motion
from fcbt.demos.demo import Demo
from fcbt.perception import se3
from fcbt.tree.params import POSITIVE, Items, Range, check_frame, check_object, param
from fcbt.tree.registry import register


@dataclass(frozen=True, kw_only=True)
class HoldingParams:
    """SUCCESS when the fingers hold something as the demo's did at ``frame``: the measured opening
    within ``tolerance`` of the demo's there. FAILURE when they closed on nothing (or further than the
    object allows: it slipped out) or stand open."""

    frame: int = param(doc="A demo frame where the demo's fingers hold the object (the close's frame or later).")
    tolerance: float = param(
        0.4,
        doc="The largest difference from the demo's opening that still counts as holding, as a share of it "
        "(objects of another size than the demo's need a wider one).",
        range=Range(0, 1, low_open=True),
    )

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """The frame must be in the demo, and the demo's fingers must hold something there."""
        problem = check_frame(self.frame, demo)
        yield "frame", problem
        if problem is None and not demo.frames[self.frame].gripper_width_m > 0:
            yield "frame", f"the demo's fingers are fully closed at frame {self.frame}: nothing to compare with"


class Holding(Leaf):
    """One look at the finger opening against the demo's (see ``HoldingParams``)."""

    def update(self) -> Status:
        params = self.params
        width_m = self.context.robot.observe().gripper_width_m
        demo_width_m = float(self.context.demo.frames[params.frame].gripper_width_m)
        holding = abs(width_m - demo_width_m) <= params.tolerance * demo_width_m
        self.context.record(self.name, holding=holding, width_mm=width_m * 1e3, demo_width_mm=demo_width_m * 1e3)
        verdict = "holding" if holding else "not holding"
        self.feedback_message = f"{verdict}: fingers at {width_m * 1e3:.1f} mm, the demo's {demo_width_m * 1e3:.1f} mm"
        return Status.SUCCESS if holding else Status.FAILURE


@dataclass(frozen=True, kw_only=True)
class InPlaceParams(AppearanceChecks):
    """SUCCESS when the object is where the arm expects it: aligned to demo ``frame`` (the view the arm
    should be at now), the remaining motion is under the servo's thresholds. FAILURE when the object
    stands elsewhere (it moved), or after ``attempts`` failed alignments in a row (it is out of view or
    hidden). The arm holds still meanwhile."""

    frame: int = param(doc="The demo frame whose view the arm should be at.")
    object: str = param("", doc="The object whose mask is used (default: the one in focus).")
    threshold_mm: float = param(
        5.0, doc="In place when the remaining TCP translation is under this (mm), with the rotation.", range=POSITIVE
    )
    threshold_deg: float = param(
        3.0, doc="In place when the remaining TCP rotation is under this (deg), with the translation.", range=POSITIVE
    )
    axes: tuple[str, ...] = param(AXES, doc="The TCP-frame axes compared (as the servo's).", items=Items(choices=AXES))
    attempts: int = param(3, doc="FAILURE after that many failed alignments in a row.", range=POSITIVE)

    @property
    def gains(self) -> ServoGains:
        """The servo step's thresholds and axes (the motion itself is never sent)."""
        return ServoGains(
            gain=1.0,
            threshold_mm=self.threshold_mm,
            threshold_deg=self.threshold_deg,
            max_step_mm=0.0,
            max_step_deg=0.0,
            axes=self.axes,
        )

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """The frame and object must be in the demo."""
        yield "frame", check_frame(self.frame, demo)
        yield "object", check_object(self.object, demo)


class InPlace(AttemptedAlignment):
    """Re-aligns to a demo frame without moving, warm-started at that frame's view (see ``InPlaceParams``)."""

    READS = (FOCUS_KEY,)
    WRITES = (ALIGNMENT_KEY,)

    def update(self) -> Status:
        context, params = self.context, self.params
        focused = self.focused_target()
        if focused is None:
            return Status.FAILURE
        object_name, target = focused
        context.robot.stop()
        live, result = self.align(target, np.eye(4) if self.failures == 0 else None)
        alignment = self.alignment_record(result, object_name)
        if not result.ok or not is_motion(result.T_live_demo):
            self.blackboard.set(ALIGNMENT_KEY, alignment)
            context.record(self.name, alignment=alignment, in_place=None, failed=self.failures + 1)
            return self.failed_attempt(result)
        T_tcp_goal = goal_motion(result.T_live_demo, live.camera.T_tcp_cam, params.gains)
        off_mm = se3.translation_norm(T_tcp_goal) * 1e3
        off_deg = float(np.rad2deg(se3.rotation_angle(T_tcp_goal)))
        in_place = off_mm < params.threshold_mm and off_deg < params.threshold_deg
        alignment.update(translation_mm=off_mm, rotation_deg=off_deg)
        self.blackboard.set(ALIGNMENT_KEY, alignment)
        context.record(self.name, alignment=alignment, in_place=in_place)
        where = "in place" if in_place else "moved"
        off = f"{off_mm:.1f} mm, {off_deg:.1f} deg"
        self.feedback_message = f"{object_name} {where}: {off} from demo frame {params.frame}"
        return Status.SUCCESS if in_place else Status.FAILURE


@dataclass(frozen=True, kw_only=True)
class AlignedParams:
    """SUCCESS when the tree's last alignment (of any servo, ``measure`` or ``in_place``) succeeded, left
    at most ``max_mm`` / ``max_deg`` of motion and had at least ``min_inliers`` agreeing
    correspondences; FAILURE otherwise (also when there has been none)."""

    max_mm: float = param(5.0, doc="The largest remaining TCP translation (mm).", range=POSITIVE)
    max_deg: float = param(3.0, doc="The largest remaining TCP rotation (deg).", range=POSITIVE)
    min_inliers: int = param(0, doc="The fewest agreeing correspondences.", range=Range(0, None))


class Aligned(Leaf):
    """Judges the last alignment on the blackboard (see ``AlignedParams``); does not look again."""

    READS = (ALIGNMENT_KEY,)

    def update(self) -> Status:
        params = self.params
        alignment = self.blackboard.get(ALIGNMENT_KEY)
        problem = aligned_problem(alignment, params)
        self.context.record(self.name, aligned=problem is None, problem=problem)
        self.feedback_message = problem or "the last alignment is good"
        return Status.FAILURE if problem else Status.SUCCESS


def aligned_problem(alignment: dict, params: AlignedParams) -> str | None:
    """Why the last alignment (the blackboard's record) does not pass ``params``, or None."""
    if not alignment:
        return "no alignment yet"
    if alignment.get("status") != "ok":
        return f"the last alignment failed ({alignment.get('status')}: {alignment.get('reason')})"
    off_mm, off_deg = alignment.get("translation_mm", np.inf), alignment.get("rotation_deg", np.inf)
    if not (off_mm <= params.max_mm and off_deg <= params.max_deg):
        limits = f"{params.max_mm:g} mm or {params.max_deg:g} deg"
        return f"the last alignment left {off_mm:.1f} mm, {off_deg:.1f} deg (> {limits})"
    if alignment.get("inliers", 0) < params.min_inliers:
        return f"the last alignment had {alignment.get('inliers', 0)} inliers < {params.min_inliers}"
    return None


register(
    Holding.node_type(
        "holding",
        HoldingParams,
        label=lambda params: f"holding? @{params.frame}",
        colour="#d9b3e6",
    )
)
register(
    InPlace.node_type(
        "in_place",
        InPlaceParams,
        label=lambda params: f"in place? @{params.frame}" + (f" {params.object}" if params.object else ""),
        colour="#d9b3e6",
        detail=lambda params: f" | < {params.threshold_mm:g} mm {params.threshold_deg:g}°",
    )
)
register(
    Aligned.node_type(
        "aligned",
        AlignedParams,
        label=lambda params: f"aligned? < {params.max_mm:g} mm {params.max_deg:g}°",
        colour="#d9b3e6",
    )
)
