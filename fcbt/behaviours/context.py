"""What the leaves of a task tree share: the robot, the demonstration, FrameAlign and the run's events.

Blackboard keys (py_trees' blackboard, namespace ``/fcbt``; each leaf declares which it reads and writes):

- ``/fcbt/focus``: the name of the object in focus (str);
- ``/fcbt/demo_frame``: the demo frame the active leaf works towards (int);
- ``/fcbt/alignment``: the last alignment (dict: status, reason, translation_mm, rotation_deg,
  inliers, frame, object);
- ``/fcbt/placements``: where objects stand relative to the demo (dict: key -> ``T_base_demo_live``,
  the base-frame displacement that maps the demo's poses near the object to the live ones).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np
import py_trees

from fcbt.demos.demo import Demo
from fcbt.hw.robot import Observation, Robot
from fcbt.perception.align_result import AlignResult, AlignTarget
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.look_alikes import DemoColours, demo_colours

BLACKBOARD_NAMESPACE = "/fcbt"
FOCUS_KEY = "/fcbt/focus"
DEMO_FRAME_KEY = "/fcbt/demo_frame"
ALIGNMENT_KEY = "/fcbt/alignment"
PLACEMENTS_KEY = "/fcbt/placements"


@dataclass(frozen=True)
class AlignmentView:
    """One alignment as the run's video and recording show it: the demo frame index, FrameAlign's
    prepared target (demo RGB-D, mask, flow window, demo points), the live observation and the result."""

    frame: int
    target: AlignTarget
    live: Observation
    result: AlignResult


@dataclass
class TickEvents:
    """What the leaves did during one tick, for the run log; the runner drains it every tick.
    ``alignment``: the tick's last alignment, for the video and the recording (None: none this tick)."""

    records: list[dict] = field(default_factory=list)
    alignment: AlignmentView | None = None


class TaskContext:
    """The shared state of one run: robot, demos, FrameAlign (with a cache of prepared demo targets).

    ``demos`` are the tree's demos (the first one when none is given); ``demo`` is the one the leaves work
    with now: the first, or the one a ``choose_demo`` node chose for its subtree (``use_demo``). It puts the
    blackboard keys' initial values; ``blackboard`` is a client that reads every key (for the runner),
    leaves write through their own clients.
    """

    def __init__(self, robot: Robot, demo: Demo, align: FrameAlign, demos: tuple[Demo, ...] = ()) -> None:
        self.robot = robot
        self.demos = demos or (demo,)
        if not any(demo is candidate for candidate in self.demos):
            raise ValueError("the context's demo must be one of its demos")
        self.demo = demo
        self.align = align
        self.events = TickEvents()
        self._targets: dict[tuple[int, int, str], AlignTarget] = {}
        self._demo_colours: dict[tuple[int, int, str], DemoColours | None] = {}
        self._aligners: dict[tuple, FrameAlign] = {}
        initial = {
            FOCUS_KEY: demo.info.object_names[0] if demo.info.object_names else "",
            DEMO_FRAME_KEY: 0,
            ALIGNMENT_KEY: {},
            PLACEMENTS_KEY: {},
        }
        setup = py_trees.blackboard.Client(name="fcbt run start", namespace=BLACKBOARD_NAMESPACE)
        self.blackboard = py_trees.blackboard.Client(name="fcbt", namespace=BLACKBOARD_NAMESPACE)
        for key, value in initial.items():
            setup.register_key(key=key, access=py_trees.common.Access.WRITE)
            setup.set(key, value, overwrite=True)
            self.blackboard.register_key(key=key, access=py_trees.common.Access.READ)
        setup.unregister(clear=False)

    def aligner(
        self, min_appearance_ncc: float | None, max_chroma_shift: float | None = None, live_depth: bool = True
    ) -> FrameAlign:
        """The run's FrameAlign, or one like it with other appearance checks (None: that check off) or without
        the live depth."""
        config = self.align.config
        key = (min_appearance_ncc, max_chroma_shift, live_depth)
        if key == (config.min_appearance_ncc, config.max_chroma_shift, config.live_depth):
            return self.align
        if key not in self._aligners:
            changed = dataclasses.replace(
                config,
                min_appearance_ncc=min_appearance_ncc,
                max_chroma_shift=max_chroma_shift,
                live_depth=live_depth,
            )
            self._aligners[key] = FrameAlign(changed)
        return self._aligners[key]

    def use_demo(self, demo: Demo) -> None:
        """Make one of the run's demos the one the leaves work with."""
        if not any(demo is candidate for candidate in self.demos):
            raise ValueError(f"{demo.path} episode {demo.episode} is not one of this run's demos")
        self.demo = demo

    def _demo_key(self, demo: Demo, frame: int, object_name: str) -> tuple[int, int, str]:
        """What the per-demo-frame caches key on: the demo's place among the run's demos, the frame, the object."""
        return next(i for i, candidate in enumerate(self.demos) if candidate is demo), frame, object_name

    def target(self, frame: int, object_name: str, demo: Demo | None = None) -> AlignTarget:
        """FrameAlign's prepared target for a frame and object of a demo (default: the current one),
        computed once."""
        demo = self.demo if demo is None else demo
        key = self._demo_key(demo, frame, object_name)
        if key not in self._targets:
            mask = demo.frames[frame].mask == demo.object_id(object_name)
            self._targets[key] = self.align.prepare(demo.rgbd(frame), mask)
        return self._targets[key]

    def demo_colours(self, frame: int, object_name: str) -> DemoColours | None:
        """The current demo's object at a frame for look-alike searches (``fcbt.perception.look_alikes``),
        computed once; None where its colours do not find it in its own frame."""
        key = self._demo_key(self.demo, frame, object_name)
        if key not in self._demo_colours:
            target = self.target(frame, object_name)
            self._demo_colours[key] = demo_colours(target.demo, target.mask)
        return self._demo_colours[key]

    @property
    def placements(self) -> dict[str, np.ndarray]:
        """The measured placements (see ``/fcbt/placements``)."""
        return self.blackboard.get(PLACEMENTS_KEY)

    def record(self, leaf: str, **fields) -> None:
        self.events.records.append({"leaf": leaf, **fields})

    def drain(self) -> TickEvents:
        events, self.events = self.events, TickEvents()
        return events
