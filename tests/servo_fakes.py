"""Stand-ins for the servo tests on the look-alike scene (tests only): a FrameAlign that records what it was
given and a robot that never moves."""

import numpy as np

from fcbt.hw.robot import Observation
from fcbt.hw.safety import MotionReport
from fcbt.perception import se3
from fcbt.perception.align_result import AlignResult, AlignStatus
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.rgbd import RGBDFrame
from tests.look_alike_scene import CAMERA


class FakeAlignRecording:
    """A FrameAlign stand-in for tests only: prepares targets as FrameAlign does, answers every alignment with
    a fixed small motion, and keeps the live frames and the warm starts it was given."""

    def __init__(self):
        self.real = FrameAlign()
        self.config = self.real.config
        self.priors, self.frames = [], []

    def prepare(self, frame, mask):
        return self.real.prepare(frame, mask)

    def align_prepared(self, target, live, prior=None):
        self.priors.append(prior)
        self.frames.append(live)
        return AlignResult(AlignStatus.OK, "", se3.make_transform(np.eye(3), [0.01, 0, 0]), 100, 100, 0.0, "flow")


class FakeStillRobot:
    """A robot stand-in for tests only: always shows the same frame, moves nothing."""

    def __init__(self, frame: RGBDFrame):
        self.frame = frame

    def observe(self):
        return Observation(self.frame.rgb, self.frame.depth, CAMERA, np.eye(4), 0.08, 0.0)

    def move_tcp(self, motion):
        return MotionReport(np.asarray(motion, float), np.asarray(motion, float))

    def stop(self):
        pass
