"""A servo with ``held_object``: every alignment sees the live frame with the held object's demo pixels hidden."""

import numpy as np

from fcbt.behaviours import TaskContext
from fcbt.behaviours.servo import Servo, ServoParams
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from fcbt.hw.robot import Observation
from fcbt.hw.safety import MotionReport
from fcbt.perception import se3
from fcbt.perception.align_result import AlignResult, AlignStatus
from fcbt.perception.frame_align import FrameAlign
from tests.look_alike_scene import CAMERA, with_blocks


class FakeAlignRecordingFrames:
    """A FrameAlign stand-in for this test only: prepares targets as FrameAlign does, answers every alignment
    with a fixed small motion, and keeps the live frames it was given."""

    def __init__(self):
        self.real = FrameAlign()
        self.config = self.real.config
        self.frames = []

    def prepare(self, frame, mask):
        return self.real.prepare(frame, mask)

    def align_prepared(self, target, live, prior=None):
        self.frames.append(live)
        return AlignResult(AlignStatus.OK, "", se3.make_transform(np.eye(3), [0.01, 0, 0]), 100, 100, 0.0, "flow")


class FakeStillRobot:
    """A robot stand-in for this test only: always shows the same frame, moves nothing."""

    def __init__(self, frame):
        self.frame = frame

    def observe(self):
        return Observation(self.frame.rgb, self.frame.depth, CAMERA, np.eye(4), 0.08, 0.0)

    def move_tcp(self, motion):
        return MotionReport(np.asarray(motion, float), np.asarray(motion, float))

    def stop(self):
        pass


def aligned_frames(held_object: str):
    """Two servo ticks on a demo of a fixture (the first block) and a held object (the second)."""
    frame, fixture = with_blocks([(60, 60, 8), (120, 90, 10)])
    _, held = with_blocks([(120, 90, 10)])
    masks = (fixture * 1 + held * 2).astype(np.uint8)
    recorded = DemoFrame(frame.rgb, frame.depth, masks, np.eye(4), 0.08, np.zeros(7), 0.0, "t")
    demo = Demo(DemoInfo(CAMERA, ("fixture", "held"), 10, 1, 1), [recorded])
    align = FakeAlignRecordingFrames()
    context = TaskContext(FakeStillRobot(frame), demo, align)
    servo = Servo("servo", context, ServoParams(frame=0, object="fixture", held_object=held_object))
    servo.tick_once()
    servo.tick_once()
    return frame, held, align.frames


def test_the_held_object_is_hidden_from_every_alignment():
    live, held, frames = aligned_frames("held")
    assert len(frames) == 2
    for seen in frames:
        assert (seen.depth[held] == 0).all()
        np.testing.assert_array_equal(seen.depth[50:71, 50:71], live.depth[50:71, 50:71])


def test_without_a_held_object_the_frame_is_as_seen():
    live, _, frames = aligned_frames("")
    for seen in frames:
        np.testing.assert_array_equal(seen.depth, live.depth)
        np.testing.assert_array_equal(seen.rgb, live.rgb)
