"""The outcome checks: holding, in_place and aligned answer SUCCESS or FAILURE from what they see, never move."""

import numpy as np
import py_trees
import pytest
from py_trees.common import Status

from fcbt.behaviours import TaskContext
from fcbt.behaviours.checks import Aligned, AlignedParams, Holding, HoldingParams, InPlace, InPlaceParams
from fcbt.behaviours.context import ALIGNMENT_KEY
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from fcbt.hw.robot import Observation
from fcbt.perception import se3
from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.align_result import AlignResult, AlignStatus
from fcbt.perception.camera import CameraModel

CAMERA = CameraModel.from_fov(np.deg2rad(60), 32, 24, se3.make_transform(np.eye(3), [0.0, 0.05, -0.1]))
DEMO_WIDTH_M = 0.025


class FakeAlignReturning:
    """A FrameAlign stand-in for this test only: returns the transforms it is given, one per call."""

    config = FrameAlignConfig()

    def __init__(self, *results):
        self.results, self.priors = list(results), []

    def prepare(self, frame, mask):
        return type("Target", (), {"mask": mask, "window": (slice(None), slice(None))})()

    def align_prepared(self, target, live, prior=None):
        self.priors.append(prior)
        T = self.results.pop(0)
        if T is None:
            return AlignResult(AlignStatus.NO_CONSENSUS, "chance", None, 100, 3, 0.0, "flow")
        return AlignResult(AlignStatus.OK, "", T, 100, 90, 0.0, "flow")


class FakeStillRobot:
    """A robot stand-in for this test only: a fixed finger opening; counts motions and stops."""

    def __init__(self, width_m=DEMO_WIDTH_M):
        self.width_m, self.moves, self.stops = width_m, 0, 0

    def observe(self):
        return Observation(
            np.zeros((24, 32, 3), np.uint8), np.ones((24, 32), np.float32), CAMERA, np.eye(4), self.width_m, 0.0
        )

    def move_tcp(self, motion):
        self.moves += 1

    def stop(self):
        self.stops += 1


def make_demo():
    frames = [
        DemoFrame(
            np.zeros((24, 32, 3), np.uint8),
            np.ones((24, 32), np.float32),
            np.ones((24, 32), np.uint8),
            np.eye(4),
            width,
            np.array([0, 0, 0, 0, 0, 0, gripper], float),
            0.0,
            "t",
        )
        for width, gripper in ((0.08, -1.0), (DEMO_WIDTH_M, 1.0), (0.0, 1.0))
    ]
    return Demo(DemoInfo(CAMERA, ("block",), 10, 1, 1), frames)


@pytest.fixture(autouse=True)
def fresh_blackboard():
    py_trees.blackboard.Blackboard.clear()
    yield
    py_trees.blackboard.Blackboard.clear()


def tick(leaf, times=1):
    leaf.setup()
    for _ in range(times):
        leaf.tick_once()
    return leaf.status


@pytest.mark.parametrize(
    ("width_mm", "expected"),
    [
        (25.0, Status.SUCCESS),
        (21.0, Status.SUCCESS),
        (30.0, Status.SUCCESS),
        (2.0, Status.FAILURE),
        (80.0, Status.FAILURE),
    ],
)
def test_holding_compares_the_opening_with_the_demos(width_mm, expected):
    robot = FakeStillRobot(width_mm * 1e-3)
    context = TaskContext(robot, make_demo(), align=None)
    leaf = Holding("holding", context, HoldingParams(frame=1))
    assert tick(leaf) is expected
    assert robot.moves == 0
    assert "25.0 mm" in leaf.feedback_message


def test_holding_refuses_a_frame_where_the_demo_holds_nothing():
    problems = dict(HoldingParams(frame=2).problems(make_demo()))
    assert "fully closed at frame 2" in problems["frame"]


def in_place_leaf(*results, **params):
    robot = FakeStillRobot()
    align = FakeAlignReturning(*results)
    context = TaskContext(robot, make_demo(), align=align)
    leaf = InPlace("in place", context, InPlaceParams(frame=0, object="block", **params))
    return leaf, robot, align, context


def camera_motion(translation_m, rotvec_deg=(0.0, 0.0, 0.0)):
    """T_live_demo for a camera that must move by this (in the camera frame) to see the demo's view."""
    return se3.from_rotvec(np.deg2rad(rotvec_deg), translation_m)


def test_in_place_succeeds_near_the_demo_view_and_holds_still():
    leaf, robot, align, context = in_place_leaf(camera_motion([0.002, 0.0, 0.001]))
    assert tick(leaf) is Status.SUCCESS
    assert robot.moves == 0 and robot.stops >= 1
    np.testing.assert_allclose(align.priors[0], np.eye(4))
    assert context.blackboard.get(ALIGNMENT_KEY)["status"] == "ok"


def test_in_place_fails_when_the_object_moved():
    leaf, robot, _, _ = in_place_leaf(camera_motion([0.03, 0.0, 0.0]))
    assert tick(leaf) is Status.FAILURE
    assert "moved" in leaf.feedback_message and robot.moves == 0


def test_in_place_fails_on_a_turn_beyond_its_threshold():
    leaf, _, _, _ = in_place_leaf(camera_motion([0.0, 0.0, 0.0], [0.0, 0.0, 10.0]), threshold_deg=3.0)
    assert tick(leaf) is Status.FAILURE


def test_in_place_ignores_the_axes_it_does_not_compare():
    T_tcp_roll = se3.from_rotvec(np.deg2rad([10.0, 0.0, 0.0]), [0.0, 0.0, 0.0])
    T_live_demo = se3.invert(CAMERA.T_tcp_cam) @ T_tcp_roll @ CAMERA.T_tcp_cam
    leaf, _, _, _ = in_place_leaf(T_live_demo, axes=("x", "y", "z", "yaw"))
    assert tick(leaf) is Status.SUCCESS
    leaf, _, _, _ = in_place_leaf(T_live_demo)
    assert tick(leaf) is Status.FAILURE


def test_in_place_looks_again_after_a_failed_alignment_then_gives_up():
    leaf, robot, align, _ = in_place_leaf(None, None, None, attempts=3)
    leaf.setup()
    statuses = []
    for _ in range(3):
        leaf.tick_once()
        statuses.append(leaf.status)
    assert statuses == [Status.RUNNING, Status.RUNNING, Status.FAILURE]
    assert align.priors[1] is None and robot.moves == 0


def aligned_leaf(alignment, **params):
    context = TaskContext(FakeStillRobot(), make_demo(), align=None)
    writer = py_trees.blackboard.Client(name="test writer")
    writer.register_key(key=ALIGNMENT_KEY, access=py_trees.common.Access.WRITE)
    writer.set(ALIGNMENT_KEY, alignment)
    return Aligned("aligned", context, AlignedParams(**params))


@pytest.mark.parametrize(
    ("alignment", "expected", "why"),
    [
        ({}, Status.FAILURE, "no alignment yet"),
        ({"status": "no_consensus", "reason": "chance"}, Status.FAILURE, "failed"),
        ({"status": "ok", "translation_mm": 9.0, "rotation_deg": 0.1, "inliers": 500}, Status.FAILURE, "left 9.0 mm"),
        ({"status": "ok", "translation_mm": 1.0, "rotation_deg": 0.1, "inliers": 50}, Status.FAILURE, "50 inliers"),
        ({"status": "ok", "translation_mm": 1.0, "rotation_deg": 0.1, "inliers": 500}, Status.SUCCESS, "good"),
    ],
)
def test_aligned_judges_the_last_alignment(alignment, expected, why):
    leaf = aligned_leaf(alignment, max_mm=5.0, max_deg=3.0, min_inliers=100)
    assert tick(leaf) is expected
    assert why in leaf.feedback_message
