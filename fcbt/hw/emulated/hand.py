"""A scripted "hand" for the emulated cell: a teleoperator that demonstrates the grasp world's task the way a
person at the keyboard would, from the emulated world's knowledge of where the block is.

It asks for steps towards a waypoint at a time (above the block, down to it, then, after closing the
fingers and waiting for them, up), each at most ``step_m`` and ``step_rad``, yaw turned to the block's
nearest symmetric yaw, and ends the demonstration once the block is lifted. The block's pose is the
simulator's (privileged), so it serves tests and benchmarks of recording on the cell only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcbt.hw.emulated.world import EmulatedWorld
from fcbt.hw.robot import Observation
from fcbt.hw.sim.experts import top_down_goal
from fcbt.hw.teleop import CLOSE, HOLD, OPEN, TeleopCommand
from fcbt.perception import se3


@dataclass(frozen=True)
class HandConfig:
    """Waypoint heights above the block centre, the step sizes, when a waypoint is reached, and how many
    frames the fingers get to close."""

    hover_m: float = 0.08
    lift_m: float = 0.10
    step_m: float = 0.01
    step_rad: float = float(np.deg2rad(3.0))
    reached_m: float = 0.0015
    reached_rad: float = float(np.deg2rad(0.5))
    close_frames: int = 12


class ScriptedHand:
    """A ``Teleop`` that hovers over the block, descends, closes, waits and lifts."""

    PHASES = ("open", "hover", "descend", "close", "lift", "done")

    def __init__(self, world: EmulatedWorld, config: HandConfig = HandConfig()) -> None:
        self.world, self.config = world, config
        self.phase = "open"
        self._closing_frames = 0
        self._T_base_grasp: np.ndarray | None = None

    def _goal(self, T_base_tcp: np.ndarray, height_m: float) -> np.ndarray:
        T_base_object = self.world.T_base_object()
        R = T_base_object[:3, :3]
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        return top_down_goal(T_base_tcp, T_base_object[:3, 3] + [0.0, 0.0, height_m], yaw, np.pi / 2)

    def _towards(self, T_base_tcp: np.ndarray, T_base_goal: np.ndarray) -> tuple[np.ndarray, bool]:
        T_tcp_goal = se3.invert(T_base_tcp) @ T_base_goal
        reached = (
            se3.translation_norm(T_tcp_goal) < self.config.reached_m
            and se3.rotation_angle(T_tcp_goal) < self.config.reached_rad
        )
        step, _ = se3.clip_transform(T_tcp_goal, self.config.step_m, self.config.step_rad)
        return step, reached

    def command(self, observation: Observation) -> TeleopCommand:
        T_base_tcp = observation.T_base_tcp
        if self.phase == "open":
            self.phase = "hover"
            return TeleopCommand(gripper=OPEN)
        if self.phase in ("hover", "descend"):
            goal = self._goal(T_base_tcp, self.config.hover_m if self.phase == "hover" else 0.0)
            step, reached = self._towards(T_base_tcp, goal)
            if not reached:
                return TeleopCommand(step)
            self.phase = "descend" if self.phase == "hover" else "close"
            if self.phase == "close":
                self._T_base_grasp = goal
                return TeleopCommand(gripper=CLOSE)
            return TeleopCommand()
        if self.phase == "close":
            self._closing_frames += 1
            if self._closing_frames >= self.config.close_frames:
                self.phase = "lift"
            return TeleopCommand(gripper=HOLD)
        if self.phase == "lift":
            goal = self._T_base_grasp.copy()
            goal[2, 3] += self.config.lift_m
            step, reached = self._towards(T_base_tcp, goal)
            if reached:
                self.phase = "done"
                return TeleopCommand(done=True)
            return TeleopCommand(step)
        return TeleopCommand(done=True)
