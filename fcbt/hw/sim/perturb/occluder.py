"""``occluder``: a tall box standing between the start view and the target from the start, hiding part of the
target from the wrist camera's first view.

The target is the object the task's first view is on. The box stands on the table on the camera's side of
the target (from the point under the camera towards the target, turned by a drawn angle), a drawn gap from
it; its height is chosen from ``heights_m`` so that the share of the target's pixels it hides in the start
view is nearest a drawn share (what it hides is measured in the camera's segmentation, and recorded). A box
standing beside the target hides part of it only where the camera looks at the target at a slant: the
nearer the target lies to the point under the camera, the less it can hide.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.perturb import scene_state
from fcbt.hw.sim.perturb.perturbation import Perturbation, PerturbationEvent, register

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA

EXTRA = "occluder"
COLOUR = (0.35, 0.38, 0.45, 1.0)


@dataclass(frozen=True)
class OccluderConfig:
    """The box's footprint half sizes (``half_width_range_m``), gap to the target's footprint
    (``gap_range_m``), the turn of its direction from the camera-to-target line (``turn_range_rad``), the
    heights tried and the share of the target to hide (``hidden_range``); up to ``tries`` places are drawn,
    until one hides within ``close_enough`` of the share drawn. Where no place hides anything (the camera looks
    straight down into the target's footprint, as on the shape sorter and the localisation plate), the box
    stands where it hides least badly, and its event says it hides nothing."""

    half_width_range_m: tuple[float, float] = (0.015, 0.025)
    gap_range_m: tuple[float, float] = (0.003, 0.015)
    turn_range_rad: tuple[float, float] = (float(np.deg2rad(-30.0)), float(np.deg2rad(30.0)))
    heights_m: tuple[float, ...] = (0.04, 0.06, 0.08, 0.10, 0.12, 0.14, 0.16, 0.18, 0.20)
    hidden_range: tuple[float, float] = (0.25, 0.6)
    tries: int = 30
    close_enough: float = 0.08


class OccluderRun:
    """One episode's occluder, its size, place and share to hide drawn from ``rng`` at the reset."""

    def __init__(self, rng: np.random.Generator, config: OccluderConfig = OccluderConfig()) -> None:
        self.config = config
        self._rng = rng

    def at_reset(self, robot: RobosuiteIIWA) -> list[PerturbationEvent]:
        env, config, rng = robot.env, self.config, self._rng
        model, data = env.sim.model._model, env.sim.data._data
        extra = env.extra(EXTRA)
        body = scene_state.body_id(model, extra.root_body)
        target_object = env.first_viewed()
        target = scene_state.extent(model, data, scene_state.body_id(model, target_object.root_body))
        visible = self._target_pixels(robot, target_object.root_body)
        if visible == 0:
            return []
        scene_state.colour(model, extra, COLOUR)
        camera_xy = _camera_position(robot)[:2]
        towards = target.position[:2] - camera_xy
        straight_down = np.linalg.norm(towards) < 0.005
        base_angle = rng.uniform(-np.pi, np.pi) if straight_down else float(np.arctan2(towards[1], towards[0]))
        wanted = rng.uniform(*config.hidden_range)
        table_top = float(env.table_offset[2])
        best = None  # (miss, xy, angle, half, hidden)
        for _ in range(config.tries):
            angle = base_angle + rng.uniform(*config.turn_range_rad)
            half_xy = rng.uniform(*config.half_width_range_m, size=2)
            distance = target.reach(angle + np.pi) + half_xy[0] + rng.uniform(*config.gap_range_m)
            xy = target.position[:2] - distance * np.array([np.cos(angle), np.sin(angle)])
            heights = config.heights_m
            tallest = self._hidden(robot, body, xy, angle, half_xy, heights[-1], visible)
            if tallest is None:
                continue
            if tallest == 0:  # no height hides anything here: the lowest, should no place do better
                if best is None:
                    best = (2.0, xy, angle, np.array([*half_xy, heights[0] / 2]), 0.0)
                continue
            for height in heights:  # the share hidden grows with the height: up to the share wanted
                hidden = (
                    tallest if height == heights[-1] else self._hidden(robot, body, xy, angle, half_xy, height, visible)
                )
                if hidden is None:
                    break
                miss = abs(hidden - wanted) if hidden > 0 else 1.0 + height
                if best is None or miss < best[0]:
                    best = (miss, xy, angle, np.array([*half_xy, height / 2]), hidden)
                if hidden >= wanted:
                    break
            if best is not None and best[0] < config.close_enough:
                break
        if best is None:
            env.park_extra(EXTRA)
            return []
        _, xy, angle, half, hidden = best
        scene_state.resize_box(model, data, extra, half)
        scene_state.set_planar_pose(model, data, body, xy, table_top + half[2] + 0.0005, angle)
        return [
            PerturbationEvent(
                0,
                "occluder",
                model.body(body).name,
                {
                    "position_m": np.round(data.xpos[body], 4).tolist(),
                    "half_size_m": np.round(half, 4).tolist(),
                    "hidden_fraction": round(float(hidden), 3),
                    "wanted_hidden_fraction": round(float(wanted), 3),
                },
            )
        ]

    def on_tick(self, robot: RobosuiteIIWA, tick: int, focus: str) -> list[PerturbationEvent]:
        return []

    def _hidden(self, robot: RobosuiteIIWA, body: int, xy, angle: float, half_xy, height: float, visible: int):
        """The share of the target's start-view pixels the box hides standing there that tall (None: it would
        reach into another body)."""
        env = robot.env
        model, data = env.sim.model._model, env.sim.data._data
        half = np.array([*half_xy, height / 2])
        scene_state.resize_box(model, data, env.extra(EXTRA), half)
        scene_state.set_planar_pose(model, data, body, xy, float(env.table_offset[2]) + half[2] + 0.0005, angle)
        if scene_state.penetrating(model, data, body):
            return None
        return max(0.0, 1.0 - self._target_pixels(robot, env.first_viewed().root_body) / visible)

    @staticmethod
    def _target_pixels(robot: RobosuiteIIWA, root_body: str) -> int:
        """How many of the wrist camera's pixels see the target now."""
        segmentation = robot.observe().segmentation
        if segmentation is None:
            raise ValueError("the occluder is fitted to the camera's segmentation: the robot must render it")
        return int(np.count_nonzero(segmentation == robot.object_ids[root_body]))


def _camera_position(robot: RobosuiteIIWA) -> np.ndarray:
    """The wrist camera's position in the world now."""
    return robot.T_world_base() @ robot.T_base_tcp() @ robot.T_tcp_cam[:, 3]


register(
    Perturbation(
        name="occluder",
        description="a tall box between the start view and the target, hiding part of it",
        start=OccluderRun,
        extras=(EXTRA,),
    )
)
