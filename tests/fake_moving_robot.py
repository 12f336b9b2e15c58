"""A robot stand-in for tests only: its TCP moves exactly as commanded, with a blank view."""

import numpy as np

from fcbt.hw.robot import Observation
from fcbt.hw.safety import MotionReport
from fcbt.perception.camera import CameraModel


class FakeMovingRobot:
    """A robot stand-in for tests only: applies every motion it is sent exactly and keeps them (``sent``),
    counts its stops; it shows a black image with depth 1 m through ``camera``."""

    def __init__(self, T_base_tcp: np.ndarray, camera: CameraModel) -> None:
        self.T_base_tcp, self.camera = T_base_tcp.copy(), camera
        self.sent: list[np.ndarray] = []
        self.stops = 0

    def observe(self) -> Observation:
        shape = (self.camera.height, self.camera.width)
        rgb, depth = np.zeros((*shape, 3), np.uint8), np.ones(shape, np.float32)
        return Observation(rgb, depth, self.camera, self.T_base_tcp.copy(), 0.08, 0.0)

    def move_tcp(self, motion) -> MotionReport:
        motion = np.asarray(motion, float)
        self.sent.append(motion)
        self.T_base_tcp = self.T_base_tcp @ motion
        return MotionReport(motion, motion)

    def stop(self) -> None:
        self.stops += 1
