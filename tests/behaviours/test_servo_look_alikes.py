"""A servo with ``look_alikes``: a cold alignment among same-coloured objects sees only the one nearest the demo's."""

import numpy as np

from fcbt.behaviours import TaskContext
from fcbt.behaviours.servo import Servo, ServoParams
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from tests.look_alike_scene import CAMERA, with_blocks
from tests.servo_fakes import FakeAlignRecording, FakeStillRobot


def demo_of_one_block() -> Demo:
    frame, mask = with_blocks([(80, 60, 8)])
    recorded = DemoFrame(frame.rgb, frame.depth, mask.astype(np.uint8), np.eye(4), 0.08, np.zeros(7), 0.0, "t")
    return Demo(DemoInfo(CAMERA, ("block",), 10, 1, 1), [recorded])


def first_alignments(live_blocks, look_alikes: bool):
    live, _ = with_blocks(live_blocks, seed=1)
    align = FakeAlignRecording()
    context = TaskContext(FakeStillRobot(live), demo_of_one_block(), align)
    servo = Servo("servo", context, ServoParams(frame=0, look_alikes=look_alikes))
    servo.tick_once()
    servo.tick_once()
    return live, align, context.drain().records


def test_a_cold_alignment_among_two_look_alikes_sees_only_the_nearer():
    live, align, records = first_alignments([(60, 60, 8), (120, 60, 8)], look_alikes=True)
    first = align.frames[0]
    assert align.priors[0] is None
    assert (first.depth[50:71, 110:131] == 0).all()
    np.testing.assert_array_equal(first.depth[50:71, 50:71], live.depth[50:71, 50:71])
    assert any(record.get("look_alikes", {}).get("count") == 2 for record in records)
    # the next alignment is warm-started from the first one's estimate, on the frame as it is
    assert align.priors[1] is not None
    np.testing.assert_array_equal(align.frames[1].depth, live.depth)


def test_without_look_alikes_the_frame_is_as_seen():
    live, align, _ = first_alignments([(60, 60, 8), (120, 60, 8)], look_alikes=False)
    np.testing.assert_array_equal(align.frames[0].depth, live.depth)


def test_one_look_alike_leaves_the_frame_as_seen():
    live, align, records = first_alignments([(60, 60, 8)], look_alikes=True)
    np.testing.assert_array_equal(align.frames[0].depth, live.depth)
    np.testing.assert_array_equal(align.frames[0].rgb, live.rgb)
    assert not any("look_alikes" in record for record in records)


def test_the_demo_side_is_computed_once_per_frame_and_object():
    live, _ = with_blocks([(60, 60, 8)], seed=1)
    context = TaskContext(FakeStillRobot(live), demo_of_one_block(), FakeAlignRecording())
    first = context.demo_colours(0, "block")
    assert first is not None and context.demo_colours(0, "block") is first
