"""A servo with ``live_depth: false`` aligns a live frame that has colour alone (inside the camera's minimum range)."""

import numpy as np
import pytest

from fcbt.behaviours import TaskContext
from fcbt.behaviours.servo import Servo, ServoParams
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from fcbt.hw.robot import Observation
from fcbt.hw.safety import MotionReport
from fcbt.perception import se3
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.synthetic_scene import PairMotion, sample_pair

pytestmark = pytest.mark.render


class FakeColourOnlyRobot:
    """A robot stand-in for this test only: shows one live frame with its depth removed, moves nothing."""

    def __init__(self, frame):
        self.frame = frame

    def observe(self):
        return Observation(self.frame.rgb, np.zeros_like(self.frame.depth), self.frame.camera, np.eye(4), 0.08, 0.0)

    def move_tcp(self, motion):
        return MotionReport(np.asarray(motion, float), np.asarray(motion, float))

    def stop(self):
        pass


def first_alignment(rich_scene, live_depth: bool) -> dict:
    pair = sample_pair(rich_scene, np.random.default_rng(11), PairMotion(rotation_max_deg=5, translation_max_m=0.02))
    mask = pair.demo.valid_depth.astype(np.uint8)
    recorded = DemoFrame(pair.demo.rgb, pair.demo.depth, mask, np.eye(4), 0.08, np.zeros(7), 0.0, "t")
    demo = Demo(DemoInfo(pair.demo.camera, ("scene",), 10, 1, 1), [recorded])
    context = TaskContext(FakeColourOnlyRobot(pair.live), demo, FrameAlign())
    Servo("servo", context, ServoParams(frame=0, live_depth=live_depth)).tick_once()
    alignment = next(record["alignment"] for record in context.drain().records if "alignment" in record)
    return alignment, pair


def test_without_the_live_depth_the_servo_aligns_on_the_colour_image(rich_scene):
    alignment, pair = first_alignment(rich_scene, live_depth=False)
    assert alignment["status"] == "ok", alignment
    expected_mm = np.linalg.norm(se3.invert(pair.T_live_demo)[:3, 3]) * 1e3
    assert abs(alignment["translation_mm"] - expected_mm) < 3.0


def test_with_the_live_depth_a_colour_only_frame_has_too_few_points(rich_scene):
    alignment, _ = first_alignment(rich_scene, live_depth=True)
    assert alignment["status"] == "too_few_points"
