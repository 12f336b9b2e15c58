"""A fake robot for tests only: a free-flying wrist camera over the textured MuJoCo scene that moves exactly
as commanded (through the real safety layer), with fingers that close at a fixed speed."""

from __future__ import annotations

import dataclasses

import numpy as np

from fcbt.hw.robot import Observation, command_as_transform
from fcbt.hw.safety import MotionReport, SafetyLayer, SafetyLimits
from fcbt.perception import se3
from fcbt.perception.synthetic_scene import TexturedScene

T_TCP_CAM = se3.make_transform(np.eye(3), [0.0, 0.03, -0.05])
OPEN_M, CLOSED_M, FINGER_SPEED_M = 0.08, 0.02, 0.01


class FakePerfectRobot:
    """``Robot`` over a ``TexturedScene``; the base frame is the scene's world frame."""

    def __init__(self, scene: TexturedScene, T_base_tcp: np.ndarray, limits: SafetyLimits = SafetyLimits()) -> None:
        self.scene = scene
        self.T_base_tcp = T_base_tcp.copy()
        self.safety = SafetyLayer(limits)
        self.camera = dataclasses.replace(scene.camera, T_tcp_cam=T_TCP_CAM)
        self.width_m = OPEN_M
        self.target_width_m = OPEN_M
        self.sent: list[np.ndarray] = []
        self.stops = 0
        self.ticks_held = 0

    def observe(self) -> Observation:
        frame, blocks = self.scene.render(self.T_base_tcp @ T_TCP_CAM)
        return Observation(frame.rgb, frame.depth, self.camera, self.T_base_tcp.copy(), self.width_m, 0.0, blocks)

    def _fingers(self) -> None:
        step = np.clip(self.target_width_m - self.width_m, -FINGER_SPEED_M, FINGER_SPEED_M)
        self.width_m += float(step)

    def move_tcp(self, motion) -> MotionReport:
        report = self.safety.check(self.T_base_tcp, command_as_transform(motion))
        if not report.rejected:
            self.T_base_tcp = self.T_base_tcp @ report.T_tcp_sent
            self.sent.append(report.T_tcp_sent)
        self._fingers()
        return report

    def hold(self, steps: int) -> None:
        for _ in range(steps):
            self.ticks_held += 1
            self._fingers()

    def set_gripper(self, width_m: float) -> None:
        self.target_width_m = width_m

    def open_gripper(self) -> None:
        self.target_width_m = OPEN_M

    def close_gripper(self) -> None:
        self.target_width_m = CLOSED_M

    def stop(self) -> None:
        self.stops += 1

    def reset(self, seed=None) -> Observation:
        return self.observe()

    def close(self) -> None:
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()
