"""``search``: look for the object in focus when it is out of view or cannot be aligned, by moving the camera
through a bounded set of views (back off along the optical axis, then a ring around there) until FrameAlign
aligns a demo frame on it."""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from enum import Enum

import numpy as np
from py_trees.common import Status

from fcbt.behaviours.aligning import AligningLeaf, AppearanceChecks
from fcbt.behaviours.context import ALIGNMENT_KEY, FOCUS_KEY, PLACEMENTS_KEY, TaskContext
from fcbt.behaviours.measure import placement, planar
from fcbt.behaviours.motion import StepLimits, step_towards
from fcbt.behaviours.servo_step import AXES
from fcbt.demos.demo import Demo
from fcbt.perception import se3
from fcbt.tree.params import POSITIVE, Items, Range, check_frame, check_object, param
from fcbt.tree.registry import Provision, register

NON_NEGATIVE = Range(low=0)


@dataclass(frozen=True, kw_only=True)
class SearchParams(AppearanceChecks, StepLimits):
    """Look for the object: align from where the leaf starts; where that fails, move the camera back along
    its optical axis and align, then through a ring of views around the backed-off one (in the camera's
    image plane), each turned about the TCP z axis by each of ``turns_deg`` too, aligning at each. SUCCESS at
    the first view where the alignment succeeds: the camera stays there (or comes back, ``come_back``), and
    with ``key`` the object's placement is kept as a ``measure`` leaf keeps it. FAILURE, holding still,
    when every view was tried. Every motion stays within the step limits and the robot's workspace."""

    frame: int = param(doc="The demo frame to align to.")
    object: str = param("", doc="The object looked for (default: the one in focus).")
    back_off_mm: float = param(
        50.0,
        doc="How far the camera backs off along its optical axis before the scan (mm; 0: no back-off).",
        range=NON_NEGATIVE,
    )
    scan_radius_mm: float = param(
        50.0,
        doc="The radius of the ring of views around the backed-off view, in the image plane (mm).",
        range=POSITIVE,
    )
    scan_views: int = param(
        6,
        doc="The views on the ring (0: no ring); the first lies on the side where the object lies in the demo "
        "frame's image (where an object moved from the demo's placement most likely left the view), the "
        "others nearest first.",
        range=NON_NEGATIVE,
    )
    turns_deg: tuple[float, ...] = param(
        (),
        doc="Turns about the TCP z axis also tried at the start and at the backed-off view (deg), for an "
        "object turned far from the demo's.",
        items=Items(),
    )
    attempts: int = param(2, doc="Alignments at each view before moving on.", range=POSITIVE)
    key: str = param(
        "",
        doc="When set, keep the found object's placement under this key, as a measure leaf does (for a "
        "replay's relative_to).",
    )
    planar: bool = param(True, doc="With key: keep only the displacement along the table (base x, y and yaw).")
    come_back: bool = param(
        False, doc="Go back to where the leaf started once the object is found (e.g. after keeping its placement)."
    )
    max_steps: int = param(
        200, doc="FAILURE after that many motion ticks in all (views, and the way back).", range=POSITIVE
    )
    axes: tuple[str, ...] = param(("x", "y", "z", "yaw"), doc="The TCP-frame axes moved.", items=Items(choices=AXES))

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """The frame and object must be in the demo."""
        yield "frame", check_frame(self.frame, demo)
        yield "object", check_object(self.object, demo)


def search_views(
    params: SearchParams, T_tcp_cam: np.ndarray, first_direction_rad: float = 0.0
) -> list[tuple[str, np.ndarray]]:
    """The views tried, in order, each named and given as ``T_start_view``: the TCP motion from where the
    search started (the first is the start itself). The ring starts at ``first_direction_rad`` (in the image
    plane, from the camera's +x towards its +y) and goes on to the nearest directions first, side by side."""

    def camera_motion(translation_mm, turn_deg: float = 0.0) -> np.ndarray:
        T_cam_motion = se3.make_transform(np.eye(3), np.asarray(translation_mm, float) * 1e-3)
        T_tcp_motion = T_tcp_cam @ T_cam_motion @ se3.invert(T_tcp_cam)
        return T_tcp_motion @ se3.from_rotvec([0.0, 0.0, np.deg2rad(turn_deg)])

    back = [0.0, 0.0, -params.back_off_mm]
    views = [("start", camera_motion([0.0, 0.0, 0.0]))]
    views += [(f"start turned {turn:g} deg", camera_motion([0.0, 0.0, 0.0], turn)) for turn in params.turns_deg]
    if params.back_off_mm > 0:
        views.append((f"backed off {params.back_off_mm:g} mm", camera_motion(back)))
        views += [(f"backed off, turned {turn:g} deg", camera_motion(back, turn)) for turn in params.turns_deg]
    steps = sorted(range(params.scan_views), key=lambda k: (min(k, params.scan_views - k), -k))
    for number, step in enumerate(steps, start=1):
        angle = first_direction_rad + 2 * np.pi * step / params.scan_views
        offset = params.scan_radius_mm * np.array([np.cos(angle), np.sin(angle)])
        views.append((f"scan {number}/{params.scan_views}", camera_motion([*offset, back[2]])))
    return views


def demo_object_direction(demo: Demo, frame: int, object_name: str) -> float:
    """The direction, in the image plane (from the camera's +x towards its +y), from the principal point to
    the object's mask in a demo frame: where an object moved from the demo's placement most likely left the
    view (0 when the mask is empty or centred)."""
    v, u = np.nonzero(demo.frames[frame].mask == demo.object_id(object_name))
    K = demo.info.camera.K
    du, dv = (u.mean() - K[0, 2], v.mean() - K[1, 2]) if u.size else (0.0, 0.0)
    return float(np.arctan2(dv, du)) if np.hypot(du, dv) > 1.0 else 0.0


def _steps_needed(T_tcp_goal: np.ndarray, params: SearchParams) -> int:
    """The steps a motion takes at the step limits."""
    translation = se3.translation_norm(T_tcp_goal) * 1e3 / params.max_step_mm
    rotation = np.rad2deg(se3.rotation_angle(T_tcp_goal)) / params.max_step_deg
    return int(np.ceil(max(translation, rotation)))


class _Phase(Enum):
    MOVING = "moving"
    ALIGNING = "aligning"
    COMING_BACK = "coming back"


class Search(AligningLeaf):
    """RUNNING while moving between views and aligning (holding still) at each; SUCCESS where the object is
    found (after coming back, with ``come_back``); FAILURE when every view was tried, after ``max_steps``
    motion ticks, or when the robot rejects a motion. A view not reached in twice the steps it needs (plus
    five) is given up for the next one (the workspace or a joint limit holds the arm back). A motion sent
    never exceeds the step limits."""

    READS = (FOCUS_KEY,)
    WRITES = (ALIGNMENT_KEY, PLACEMENTS_KEY)

    def __init__(self, name: str, context: TaskContext, params: SearchParams) -> None:
        super().__init__(name, context, params)
        self._views: list[tuple[str, np.ndarray]] = []
        self._T_base_start = np.eye(4)
        self._view = 0
        self._tries = 0
        self._steps = 0
        self._leg_steps = 0
        self._leg_budget = 0
        self._phase = _Phase.ALIGNING
        self._best = ""

    def initialise(self) -> None:
        observation = self.context.robot.observe()
        self._T_base_start = observation.T_base_tcp
        params, demo = self.params, self.context.demo
        object_name = self.object_name()
        direction = 0.0
        if object_name in demo.info.object_names:
            direction = demo_object_direction(demo, params.frame, object_name)
        self._views = search_views(params, observation.camera.T_tcp_cam, direction)
        self._view, self._tries, self._steps, self._leg_steps, self._best = 0, 0, 0, 0, ""
        self._phase = _Phase.ALIGNING  # the first view is where the search starts

    def update(self) -> Status:
        object_name = self.object_name()
        missing = self.missing_object(object_name)
        if missing:
            self.feedback_message = missing
            return Status.FAILURE
        if self._phase is _Phase.ALIGNING:
            return self._align(object_name)
        goal = (
            self._T_base_start if self._phase is _Phase.COMING_BACK else self._T_base_start @ self._views[self._view][1]
        )
        return self._move_towards(goal)

    def _move_towards(self, T_base_goal: np.ndarray) -> Status:
        """One clipped step towards a view (or back to the start); at arrival, align there (or succeed)."""
        params, robot = self.params, self.context.robot
        T_tcp_goal = params.tcp_goal(robot.observe().T_base_tcp, T_base_goal)
        if params.arrived(T_tcp_goal):
            if self._phase is _Phase.COMING_BACK:
                self.feedback_message = f"found {self.object_name()} at the {self._best} view; back at the start"
                return Status.SUCCESS
            self._phase, self._tries = _Phase.ALIGNING, 0
            return self._align(self.object_name())
        if self._steps >= params.max_steps:
            robot.stop()
            self.feedback_message = f"{self.object_name()} not found: {params.max_steps} motion steps used up"
            return Status.FAILURE
        if self._leg_steps == 0:
            self._leg_budget = 2 * _steps_needed(T_tcp_goal, params) + 5
        elif self._leg_steps >= self._leg_budget:  # held back (the workspace, a joint limit): give the view up
            robot.stop()
            if self._phase is _Phase.COMING_BACK:
                self.feedback_message = f"found {self.object_name()} but could not come back to the start"
                return Status.FAILURE
            return self._next_view(f"{self._views[self._view][0]} not reached")
        self._steps += 1
        self._leg_steps += 1
        report = step_towards(
            self.context,
            self.name,
            T_tcp_goal,
            params,
            search={"phase": self._phase.value, "view": self._views[self._view][0]},
        )
        if report.rejected:
            robot.stop()
            self.feedback_message = f"motion rejected: {'; '.join(report.reasons)}"
            return Status.FAILURE
        return Status.RUNNING

    def _align(self, object_name: str) -> Status:
        """Align at the current view, holding still; found, another try, or on to the next view."""
        context, params = self.context, self.params
        context.robot.stop()
        view_name = self._views[self._view][0]
        target = context.target(params.frame, object_name)
        live, result = self.align(target)
        self._tries += 1
        alignment = self.alignment_record(result, object_name)
        self.blackboard.set(ALIGNMENT_KEY, alignment)
        context.record(self.name, search={"phase": "aligning", "view": view_name}, alignment=alignment)
        if result.ok:
            self._best = view_name
            if params.key:
                self._keep_placement(live, result.T_live_demo)
            if params.come_back and self._view > 0:
                self._phase, self._leg_steps = _Phase.COMING_BACK, 0
                return Status.RUNNING
            self.feedback_message = f"found {object_name} at the {view_name} view ({result.n_inliers} inliers)"
            return Status.SUCCESS
        if self._tries < params.attempts:
            self.feedback_message = f"{view_name}: {result.status.value} ({self._tries} tried)"
            return Status.RUNNING
        return self._next_view(f"{view_name}: {result.status.value}: {result.reason}")

    def _next_view(self, why: str) -> Status:
        """On to the next view (FAILURE when there is none), saying why the last one was left."""
        self._view += 1
        if self._view >= len(self._views):
            self.feedback_message = f"{self.object_name()} not found in {len(self._views)} views (last: {why})"
            return Status.FAILURE
        self._phase, self._tries, self._leg_steps = _Phase.MOVING, 0, 0
        self.feedback_message = f"{why}; on to {self._views[self._view][0]}"
        return Status.RUNNING

    def _keep_placement(self, live, T_live_demo: np.ndarray) -> None:
        params = self.params
        T_base_demo_live = placement(
            live.T_base_tcp, live.camera.T_tcp_cam, T_live_demo, self.context.demo.frames[params.frame].T_base_tcp
        )
        if params.planar:
            T_base_demo_live = planar(T_base_demo_live)
        self.blackboard.set(PLACEMENTS_KEY, {**self.blackboard.get(PLACEMENTS_KEY), params.key: T_base_demo_live})
        self.context.record(
            self.name,
            placement={
                "key": params.key,
                "translation_mm": se3.translation_norm(T_base_demo_live) * 1e3,
                "rotation_deg": float(np.rad2deg(se3.rotation_angle(T_base_demo_live))),
            },
        )


def _provides(params: SearchParams) -> tuple[Provision, ...]:
    return (Provision("placement", params.key),) if params.key else ()


register(
    Search.node_type(
        "search",
        SearchParams,
        label=lambda params: f"search @{params.frame}" + (f" {params.object}" if params.object else ""),
        colour="#f8cbad",
        provides=_provides,
        detail=lambda params: f" | back off {params.back_off_mm:g} mm, {params.scan_views} views",
    )
)
