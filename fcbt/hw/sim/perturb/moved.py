"""``moved``: once or twice in an episode, push the object the tree works on along the table.

While the arm approaches (the object in focus is not in the fingers) the object in focus is pushed; while
it carries (the world's manipulated object is in the fingers, and moves with them) the fixture it is
carried to is pushed instead (the box, the shape sorter, the peg stand); a world without one (grasp,
localise) is pushed only while the arm approaches. A push planned for later in a phase than the phase
lasts does not come.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fcbt.hw.sim.perturb import scene_state
from fcbt.hw.sim.perturb.perturbation import Perturbation, PerturbationEvent, register

if TYPE_CHECKING:
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA

APPROACH, CARRY = "approach", "carry"


@dataclass(frozen=True)
class MovedConfig:
    """How far and when: each push moves its object by up to ``max_shift_m`` along the table and turns it
    by up to ``max_turn_rad`` about the vertical, each at least ``min_fraction`` of those; it comes once the
    arm has approached or carried for 1 to ``max_delay_ticks`` ticks (two pushes in one phase at least
    ``min_gap_ticks`` apart). A push that would leave the table or reach into another body is drawn again
    (up to ``tries`` times, else tried on the next tick); the world then settles for ``settle_steps``
    control steps."""

    max_shift_m: float = 0.03
    max_turn_rad: float = float(np.deg2rad(15.0))
    min_fraction: float = 0.3
    max_delay_ticks: int = 18
    min_gap_ticks: int = 3
    tries: int = 30
    settle_steps: int = 2
    table_margin_m: float = 0.02


@dataclass(frozen=True)
class _Push:
    phase: str
    delay: int


class MovedRun:
    """One episode's pushes, drawn from ``rng`` at the start: one or two, each in the approach or the carry."""

    def __init__(self, rng: np.random.Generator, config: MovedConfig = MovedConfig()) -> None:
        self.config = config
        self._rng = rng
        self._pushes: list[_Push] = []
        for _ in range(int(rng.integers(1, 3))):
            phase = APPROACH if rng.random() < 0.5 else CARRY
            earlier = [push.delay for push in self._pushes if push.phase == phase]
            low = max(earlier) + config.min_gap_ticks if earlier else 1
            self._pushes.append(_Push(phase, low + int(rng.integers(0, config.max_delay_ticks))))
        self._ticks_in = {APPROACH: 0, CARRY: 0}

    def at_reset(self, robot: RobosuiteIIWA) -> list[PerturbationEvent]:
        env = robot.env
        if env.stow_target() is None:  # nothing to push while carrying: every push while approaching
            self._pushes = [_Push(APPROACH, push.delay) for push in self._pushes]
            self._pushes.sort(key=lambda push: push.delay)
        return []

    def on_tick(self, robot: RobosuiteIIWA, tick: int, focus: str) -> list[PerturbationEvent]:
        if not self._pushes:
            return []
        env = robot.env
        model = env.sim.model._model
        focused = scene_state.body_id(model, focus) if focus else None
        carrying = scene_state.held(env, env.cube_body_id)
        if carrying:
            stow = env.stow_target()
            target = None if stow is None else scene_state.body_id(model, stow.root_body)
            phase = CARRY
        else:
            target, phase = focused, APPROACH
        if target is None or scene_state.held(env, target):
            return []
        self._ticks_in[phase] += 1
        waiting = [push for push in self._pushes if push.phase == phase and push.delay <= self._ticks_in[phase]]
        if not waiting:
            return []
        event = self._push(robot, target, tick, phase)
        if event is not None:
            self._pushes.remove(waiting[0])
            return [event]
        return []

    def _push(self, robot: RobosuiteIIWA, body: int, tick: int, phase: str) -> PerturbationEvent | None:
        """Push the body by a random valid displacement, settle, and say what it did (None: none was valid)."""
        env, config = robot.env, self.config
        model, data = env.sim.model._model, env.sim.data._data
        before = scene_state.extent(model, data, body)
        saved_qpos, saved_qvel = data.qpos.copy(), data.qvel.copy()
        for _ in range(config.tries):
            direction = self._rng.uniform(-np.pi, np.pi)
            shift = config.max_shift_m * self._rng.uniform(config.min_fraction, 1.0)
            turn = config.max_turn_rad * self._rng.uniform(config.min_fraction, 1.0) * self._rng.choice([-1.0, 1.0])
            xy = before.position[:2] + shift * np.array([np.cos(direction), np.sin(direction)])
            if not _on_table(env, xy, before.radius_m, config.table_margin_m):
                continue
            scene_state.set_planar_pose(model, data, body, xy, float(before.position[2]), before.yaw_rad + turn)
            if not scene_state.penetrating(model, data, body):
                break
            scene_state.restore(model, data, saved_qpos, saved_qvel)
        else:
            return None
        robot.hold(config.settle_steps)
        after = scene_state.extent(model, data, body)
        moved = after.position - before.position
        turned = float(np.rad2deg(np.angle(np.exp(1j * (after.yaw_rad - before.yaw_rad)))))
        return PerturbationEvent(
            tick,
            "moved",
            model.body(body).name,
            {
                "phase": phase,
                "shift_m": round(float(np.linalg.norm(moved[:2])), 4),
                "displacement_m": np.round(moved, 4).tolist(),
                "turn_deg": round(turned, 2),
                "commanded_shift_m": round(float(shift), 4),
                "commanded_turn_deg": round(float(np.rad2deg(turn)), 2),
            },
        )


def _on_table(env, xy: np.ndarray, radius_m: float, margin_m: float) -> bool:
    """Whether a footprint of that radius about ``xy`` lies on the table, ``margin_m`` from its edges."""
    half = np.asarray(env.table_full_size[:2]) / 2 - radius_m - margin_m
    return bool(np.all(np.abs(xy - np.asarray(env.table_offset[:2])) <= half))


register(
    Perturbation(
        name="moved",
        description="once or twice, push the object the tree works on (while carrying: the fixture it goes to) "
        "by up to 3 cm and 15 degrees",
        start=MovedRun,
    )
)
