"""A servo with ``look_alikes``: a cold alignment among same-coloured objects starts on the one nearest the demo's."""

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
from tests.look_alike_scene import CAMERA, centre_cam, with_blocks


class FakeAlignRecordingPriors:
    """A FrameAlign stand-in for this test only: prepares targets as FrameAlign does, answers every alignment
    with a fixed small motion, and keeps the warm start it was given."""

    def __init__(self):
        self.real = FrameAlign()
        self.config = self.real.config
        self.priors = []

    def prepare(self, frame, mask):
        return self.real.prepare(frame, mask)

    def align_prepared(self, target, live, prior=None):
        self.priors.append(prior)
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


def demo_of_one_block() -> Demo:
    frame, mask = with_blocks([(80, 60, 8)])
    recorded = DemoFrame(frame.rgb, frame.depth, mask.astype(np.uint8), np.eye(4), 0.08, np.zeros(7), 0.0, "t")
    return Demo(DemoInfo(CAMERA, ("block",), 10, 1, 1), [recorded])


def first_prior(live_blocks, look_alikes: bool):
    live, _ = with_blocks(live_blocks, seed=1)
    align = FakeAlignRecordingPriors()
    context = TaskContext(FakeStillRobot(live), demo_of_one_block(), align)
    servo = Servo("servo", context, ServoParams(frame=0, look_alikes=look_alikes))
    servo.tick_once()
    servo.tick_once()
    return align.priors, context.drain().records


def test_two_look_alikes_warm_start_the_first_alignment_on_the_nearer():
    priors, records = first_prior([(60, 60, 8), (120, 60, 8)], look_alikes=True)
    assert priors[0] is not None
    mapped = se3.transform_points(priors[0], centre_cam(80, 60)[None])[0]
    np.testing.assert_allclose(mapped, centre_cam(60, 60), atol=1e-4)
    # the next alignment is warm-started from the first one's estimate, as without look-alikes
    assert priors[1] is not None and not np.allclose(priors[1], priors[0])
    assert any(record.get("look_alikes", {}).get("count") == 2 for record in records)


def test_without_look_alikes_the_first_alignment_starts_cold():
    priors, _ = first_prior([(60, 60, 8), (120, 60, 8)], look_alikes=False)
    assert priors[0] is None


def test_one_look_alike_leaves_the_first_alignment_cold():
    priors, records = first_prior([(60, 60, 8)], look_alikes=True)
    assert priors[0] is None
    assert not any("look_alikes" in record for record in records)
