"""``clutter``: one to three distractor boxes of about the target's size around it from the start, the first
of the target's own colour (and material), the others of its colour or another, drawn from the seed.

The target is the object the task's first view is on (the block, the ring, the shape sorter, the plate).
Each distractor stands on the table clear of every other object, and, where the draws allow, off the
straight path from the target to the fixture it is carried to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.perturb import scene_state
from fcbt.hw.sim.perturb.perturbation import Perturbation, PerturbationEvent, register

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA

EXTRAS = ("clutter0", "clutter1", "clutter2")
OTHER_COLOURS = ((0.15, 0.35, 0.8, 1.0), (0.9, 0.75, 0.1, 1.0), (0.25, 0.65, 0.3, 1.0), (0.55, 0.25, 0.6, 1.0))


@dataclass(frozen=True)
class ClutterConfig:
    """How many, how big and where: ``1..len(EXTRAS)`` distractors, each the target's size times a factor in
    ``size_range``, ``gap_range_m`` from the target (edge to edge, along the line between their centres) and at
    least ``clearance_m`` from every other object; off the target's path by ``clearance_m`` too, for the
    first ``path_tries`` draws of each; ``same_colour_chance``: that a distractor after the first has the
    target's colour."""

    size_range: tuple[float, float] = (0.8, 1.2)
    gap_range_m: tuple[float, float] = (0.02, 0.07)
    clearance_m: float = 0.01
    same_colour_chance: float = 0.5
    tries: int = 200
    path_tries: int = 100
    table_margin_m: float = 0.03


def segment_distance(point: np.ndarray, start: np.ndarray, end: np.ndarray) -> float:
    """The distance from a point to the segment between two points (xy)."""
    along = end - start
    length = float(along @ along)
    t = 0.0 if length == 0 else float(np.clip((point - start) @ along / length, 0.0, 1.0))
    return float(np.linalg.norm(point - (start + t * along)))


class ClutterRun:
    """One episode's distractors, their number drawn from ``rng`` at the start and placed at the reset."""

    def __init__(self, rng: np.random.Generator, config: ClutterConfig = ClutterConfig()) -> None:
        self.config = config
        self._rng = rng
        self.count = int(rng.integers(1, len(EXTRAS) + 1))

    def at_reset(self, robot: RobosuiteIIWA) -> list[PerturbationEvent]:
        env = robot.env
        model, data = env.sim.model._model, env.sim.data._data
        target_object = env.first_viewed()
        target = scene_state.body_id(model, target_object.root_body)
        target_extent = scene_state.extent(model, data, target)
        stow = env.stow_target()
        goal = None if stow is None else scene_state.extent(model, data, scene_state.body_id(model, stow.root_body))
        placed = [
            scene_state.extent(model, data, scene_state.body_id(model, placed_object.root_body))
            for placed_object in env.objects
        ]
        events = []
        for index in range(self.count):
            extra = env.extra(EXTRAS[index])
            same = index == 0 or self._rng.random() < self.config.same_colour_chance
            half = target_extent.half_size * self._rng.uniform(*self.config.size_range)
            scene_state.resize_box(model, data, extra, half)
            if same:
                scene_state.colour_like(model, extra, target)
            else:
                scene_state.colour(model, extra, OTHER_COLOURS[int(self._rng.integers(len(OTHER_COLOURS)))])
            event = self._place(env, extra, half, target_extent, goal, placed)
            if event is not None:
                event.details["colour"] = "the target's" if same else "other"
                events.append(event)
                placed.append(scene_state.extent(model, data, scene_state.body_id(model, extra.root_body)))
        return events

    def on_tick(self, robot: RobosuiteIIWA, tick: int, focus: str) -> list[PerturbationEvent]:
        return []

    def _place(self, env, extra, half: np.ndarray, target, goal, placed) -> PerturbationEvent | None:
        """Stand the distractor somewhere valid around the target (None: no draw was valid; it stays parked)."""
        config, rng = self.config, self._rng
        model, data = env.sim.model._model, env.sim.data._data
        body = scene_state.body_id(model, extra.root_body)
        radius = float(np.linalg.norm(half[:2]))
        table_top = float(env.table_offset[2])
        for attempt in range(config.tries):
            angle = rng.uniform(-np.pi, np.pi)
            distance = target.reach(angle) + radius + rng.uniform(*config.gap_range_m)
            xy = target.position[:2] + distance * np.array([np.cos(angle), np.sin(angle)])
            limit = np.asarray(env.table_full_size[:2]) / 2 - radius - config.table_margin_m
            if np.any(np.abs(xy - np.asarray(env.table_offset[:2])) > limit):
                continue
            if any(
                np.linalg.norm(xy - other.position[:2]) < other.radius_m + radius + config.clearance_m
                for other in placed
            ):
                continue
            if goal is not None and attempt < config.path_tries:
                path = segment_distance(xy, target.position[:2], goal.position[:2])
                if path < target.radius_m + radius + config.clearance_m:
                    continue
            scene_state.set_planar_pose(model, data, body, xy, table_top + half[2] + 0.0005, rng.uniform(-np.pi, np.pi))
            if not scene_state.penetrating(model, data, body):
                return PerturbationEvent(
                    0,
                    "clutter",
                    model.body(body).name,
                    {
                        "position_m": np.round(data.xpos[body], 4).tolist(),
                        "half_size_m": np.round(half, 4).tolist(),
                        "gap_m": round(float(distance - target.reach(angle) - radius), 4),
                        "off_path": goal is None or attempt < config.path_tries,
                    },
                )
        env.park_extra(extra.name)
        return None


register(
    Perturbation(
        name="clutter",
        description="one to three distractor boxes of the target's size around it, some of its colour",
        start=ClutterRun,
        extras=EXTRAS,
    )
)
