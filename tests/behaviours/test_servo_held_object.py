"""A servo with ``held_object``: every alignment sees the live frame with the held object's demo pixels hidden."""

import numpy as np

from fcbt.behaviours import TaskContext
from fcbt.behaviours.servo import Servo, ServoParams
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from tests.look_alike_scene import CAMERA, with_blocks
from tests.servo_fakes import FakeAlignRecording, FakeStillRobot


def aligned_frames(held_object: str):
    """Two servo ticks on a demo of a fixture (the first block) and a held object (the second)."""
    frame, fixture = with_blocks([(60, 60, 8), (120, 90, 10)])
    _, held = with_blocks([(120, 90, 10)])
    masks = (fixture * 1 + held * 2).astype(np.uint8)
    recorded = DemoFrame(frame.rgb, frame.depth, masks, np.eye(4), 0.08, np.zeros(7), 0.0, "t")
    demo = Demo(DemoInfo(CAMERA, ("fixture", "held"), 10, 1, 1), [recorded])
    align = FakeAlignRecording()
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
