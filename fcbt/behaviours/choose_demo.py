"""``choose_demo``: align the live view against each of the tree's demos and run the subtree with the best."""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import py_trees
from py_trees.common import Status

from fcbt.behaviours.aligning import AppearanceChecks
from fcbt.behaviours.candidates import candidate_problems
from fcbt.behaviours.context import FOCUS_KEY, AlignmentView, TaskContext
from fcbt.demos.demo import Demo
from fcbt.perception import se3
from fcbt.tree.params import POSITIVE, check_frame, check_object, param
from fcbt.tree.registry import NodeType, register


@dataclass(frozen=True, kw_only=True)
class ChooseDemoParams(AppearanceChecks):
    """Hold still and align the live view to one frame of each of the tree's demos (``demo:`` naming several
    episodes or datasets), one demo a tick; then run the child with the demo that aligned with the least
    remaining camera motion (rotation in degrees plus translation weighed by ``mm_per_degree``). The choice,
    its score and the runner-up's are logged. When no demo aligns, the child runs with the tree's first demo
    (or, with ``none_aligned: fail``, the node fails). Validation checks the child against every demo."""

    frame: int = param(0, doc="The demo frame the live view is aligned to, in every demo (e.g. the start view).")
    object: str = param("", doc="The object aligned on (default: the one in focus).")
    mm_per_degree: float = param(
        10.0,
        doc="How many millimetres of remaining translation weigh as much as one degree of rotation.",
        range=POSITIVE,
    )
    attempts: int = param(2, doc="Alignments tried per demo before it is out of the choice.", range=POSITIVE)
    none_aligned: Literal["first", "fail"] = param(
        "first",
        doc="When no demo aligns: ``first`` runs the child with the tree's first demo (its own fallbacks, e.g. a "
        "search, may still find the object), ``fail`` fails.",
    )

    def problems(self, demo: Demo) -> Iterator[tuple[str, str | None]]:
        """The frame and object must be in the demo."""
        yield "frame", check_frame(self.frame, demo)
        yield "object", check_object(self.object, demo)


@dataclass(frozen=True)
class DemoScore:
    """One demo's alignment to the live view: the remaining motion and its score (None: it did not align)."""

    demo: Demo
    score: float | None
    translation_mm: float | None = None
    rotation_deg: float | None = None
    reason: str = ""

    def summary(self) -> dict:
        return {
            "demo": self.demo.label,
            "score": None if self.score is None else round(self.score, 3),
            "translation_mm": None if self.translation_mm is None else round(self.translation_mm, 2),
            "rotation_deg": None if self.rotation_deg is None else round(self.rotation_deg, 2),
            **({"reason": self.reason} if self.reason else {}),
        }


def ranked(scores: Sequence[DemoScore]) -> list[DemoScore]:
    """The demos that aligned, best (lowest score) first; ties keep the tree's order."""
    return sorted((s for s in scores if s.score is not None), key=lambda s: s.score)


class ChooseDemo(py_trees.decorators.Decorator):
    """RUNNING (held still) while it aligns to each demo in turn, one a tick; then the child's status,
    the child running with the chosen demo (the tree's first demo again once it ends). When no demo
    aligned: the child with the first demo, or FAILURE (``none_aligned``)."""

    def __init__(
        self, name: str, child: py_trees.behaviour.Behaviour, context: TaskContext, params: ChooseDemoParams
    ) -> None:
        super().__init__(name=name, child=child)
        self.context = context
        self.params = params
        self.blackboard = self.attach_blackboard_client(name=name)
        self.blackboard.register_key(key=FOCUS_KEY, access=py_trees.common.Access.READ)
        self._scores: list[DemoScore] = []
        self._tries = 0
        self._chosen: Demo | None = None

    def initialise(self) -> None:
        self._scores, self._tries, self._chosen = [], 0, None

    def tick(self) -> Iterator[py_trees.behaviour.Behaviour]:
        if self.status != Status.RUNNING:
            self.initialise()
        if self._chosen is None:
            status = self._score_next()
        else:
            yield from self.decorated.tick()
            status = self.decorated.status
        if status != Status.RUNNING:
            self.stop(status)
        self.status = status
        yield self

    def update(self) -> Status:
        return self.decorated.status

    def terminate(self, new_status: Status) -> None:
        self.context.use_demo(self.context.demos[0])

    def _score_next(self) -> Status:
        """Align to the next demo's frame (holding still); choose once every demo has been tried."""
        context, params = self.context, self.params
        context.robot.stop()
        demo = context.demos[len(self._scores)]
        object_name = params.object or self.blackboard.get(FOCUS_KEY)
        if object_name not in demo.info.object_names:
            self.feedback_message = f"object {object_name!r} is not in {demo.label}"
            return Status.FAILURE
        target = context.target(params.frame, object_name, demo)
        live = context.robot.observe()
        aligner = context.aligner(params.min_ncc, params.max_chroma_shift, params.live_depth)
        result = aligner.align_prepared(target, live.frame)
        context.events.alignment = AlignmentView(params.frame, target, live, result)
        self._tries += 1
        if result.ok:
            T_tcp_cam = live.camera.T_tcp_cam
            T_tcp_goal = T_tcp_cam @ result.T_live_demo @ se3.invert(T_tcp_cam)
            translation_mm = se3.translation_norm(T_tcp_goal) * 1e3
            rotation_deg = float(np.rad2deg(se3.rotation_angle(T_tcp_goal)))
            score = rotation_deg + translation_mm / params.mm_per_degree
            self._scores.append(DemoScore(demo, score, translation_mm, rotation_deg))
        elif self._tries >= params.attempts:
            self._scores.append(DemoScore(demo, None, reason=f"{result.status.value}: {result.reason}"))
        else:
            self.feedback_message = f"{demo.label}: {result.status.value} ({self._tries} tried)"
            return Status.RUNNING
        self._tries = 0
        if len(self._scores) < len(context.demos):
            self.feedback_message = f"{len(self._scores)}/{len(context.demos)} demos aligned to"
            return Status.RUNNING
        return self._choose()

    def _choose(self) -> Status:
        order = ranked(self._scores)
        record = {"scores": [score.summary() for score in self._scores]}
        if not order:
            self.context.record(self.name, choice={**record, "chosen": None})
            self.feedback_message = f"no demo aligned with the live view ({len(self._scores)} tried)"
            if self.params.none_aligned == "fail":
                return Status.FAILURE
            self._chosen = self.context.demos[0]
            self.feedback_message += f"; running with {self._chosen.label}"
            return Status.RUNNING
        best = order[0]
        runner_up = order[1].summary() if len(order) > 1 else None
        self.context.record(self.name, choice={**record, "chosen": best.summary(), "runner_up": runner_up})
        self.context.use_demo(best.demo)
        self._chosen = best.demo
        second = f"; runner-up {runner_up['demo']} {runner_up['score']:.2f}" if runner_up else ""
        self.feedback_message = f"chose {best.demo.label} (score {best.score:.2f}{second})"
        return Status.RUNNING


def _build(
    name: str, params: ChooseDemoParams, children: Sequence[py_trees.behaviour.Behaviour], context: TaskContext
) -> ChooseDemo:
    return ChooseDemo(name, children[0], context, params)


register(
    NodeType(
        name="choose_demo",
        category="decorator",
        params=ChooseDemoParams,
        build=_build,
        label=lambda params: f"choose demo @{params.frame}",
        colour="#ffe699",
        shape="ellipse",
        reads=(FOCUS_KEY,),
        demo_problems=candidate_problems,
        detail=lambda params: f" | frame {params.frame}" + (f" {params.object}" if params.object else ""),
    )
)
