"""``slip``: once in an episode, the object in the fingers drops out of them while it is carried.

Once the world's manipulated object is held and lifted clear of the table, a few ticks later (drawn from
the seed) the fingers open for a moment, the object falls, and the fingers go back to what they were
commanded (closing, they close on nothing: the gripper's width shows the object lost).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.perturb import scene_state
from fcbt.hw.sim.perturb.perturbation import Perturbation, PerturbationEvent, register

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA


@dataclass(frozen=True)
class SlipConfig:
    """When and how: the slip comes 0 to ``max_delay_ticks`` ticks after the held object's lowest point is
    ``lifted_m`` above the table; the fingers open for ``open_steps`` control steps, then their command is
    restored for ``close_steps`` steps (the object has fallen by then)."""

    lifted_m: float = 0.01
    max_delay_ticks: int = 4
    open_steps: int = 6
    close_steps: int = 8


class SlipRun:
    """One episode's slip, its delay drawn from ``rng``."""

    def __init__(self, rng: np.random.Generator, config: SlipConfig = SlipConfig()) -> None:
        self.config = config
        self._delay = int(rng.integers(0, config.max_delay_ticks + 1))
        self._carried_ticks = 0
        self._done = False

    def at_reset(self, robot: RobosuiteIIWA) -> list[PerturbationEvent]:
        return []

    def on_tick(self, robot: RobosuiteIIWA, tick: int, focus: str) -> list[PerturbationEvent]:
        if self._done:
            return []
        env = robot.env
        model, data = env.sim.model._model, env.sim.data._data
        body = env.cube_body_id
        before = scene_state.extent(model, data, body)
        lifted = before.bottom_z - env.table_offset[2]
        if not (scene_state.held(env, body) and lifted >= self.config.lifted_m):
            return []
        self._carried_ticks += 1
        if self._carried_ticks <= self._delay:
            return []
        self._done = True
        width_before = robot.gripper_width_m()
        command = robot.gripper_action
        robot.gripper_action = -1.0
        robot.hold(self.config.open_steps)
        robot.gripper_action = command
        robot.hold(self.config.close_steps)
        after = scene_state.extent(model, data, body)
        return [
            PerturbationEvent(
                tick,
                "slip",
                model.body(body).name,
                {
                    "lifted_m": round(float(lifted), 4),
                    "drop_m": round(float(before.position[2] - after.position[2]), 4),
                    "still_held": scene_state.held(env, body),
                    "gripper_width_before_m": round(width_before, 4),
                    "gripper_width_after_m": round(robot.gripper_width_m(), 4),
                },
            )
        ]


register(
    Perturbation(
        name="slip",
        description="once, while the object is carried, it drops out of the fingers (they open for a moment)",
        start=SlipRun,
    )
)
