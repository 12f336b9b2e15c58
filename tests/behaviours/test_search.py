"""The search leaf: its views, its step limits, where it stops, what it keeps, and how it fails."""

import numpy as np
import pytest
from py_trees.common import Status

from fcbt.behaviours import TaskContext
from fcbt.behaviours.context import PLACEMENTS_KEY
from fcbt.behaviours.search import Search, SearchParams, demo_object_direction, search_views
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from fcbt.perception import se3
from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.align_result import AlignResult, AlignStatus
from fcbt.perception.camera import CameraModel
from tests.fake_moving_robot import FakeMovingRobot

T_TCP_CAM = se3.from_rotvec([0.0, 0.0, np.pi / 2], [0.0, 0.05, -0.1])
CAMERA = CameraModel.from_fov(np.deg2rad(60), 32, 24, T_TCP_CAM)
T_BASE_START = se3.make_transform(np.eye(3), [0.5, 0.0, 0.4])


class FakeAlignFoundAt:
    """A FrameAlign stand-in for this test only: aligns (the identity) only while the TCP is at one pose."""

    config = FrameAlignConfig()

    def __init__(self, robot, T_base_found):
        self.robot, self.T_base_found, self.calls = robot, T_base_found, 0

    def prepare(self, frame, mask):
        return type("Target", (), {"mask": mask})()

    def align_prepared(self, target, live, prior=None):
        self.calls += 1
        rotation, translation = se3.relative_error(self.robot.T_base_tcp, self.T_base_found)
        if translation < 0.002 and rotation < np.deg2rad(1.0):
            return AlignResult(AlignStatus.OK, "", np.eye(4), 100, 90, 0.0, "flow")
        return AlignResult(AlignStatus.NO_CONSENSUS, "nothing agrees", None, 100, 10, 0.0, "flow")


def demo():
    mask = np.ones((24, 32), np.uint8)
    T_base_tcp_demo = se3.make_transform(np.eye(3), [0.45, 0.02, 0.35])
    frame = DemoFrame(
        np.zeros((24, 32, 3), np.uint8),
        np.ones((24, 32), np.float32),
        mask,
        T_base_tcp_demo,
        0.08,
        np.zeros(7),
        0.0,
        "t",
    )
    return Demo(DemoInfo(CAMERA, ("block",), 10, 1, 1), [frame])


def run(leaf, ticks=400):
    statuses = []
    for _ in range(ticks):
        leaf.tick_once()
        statuses.append(leaf.status)
        if leaf.status != Status.RUNNING:
            break
    return statuses


def test_the_views_back_off_along_the_optical_axis_then_ring_around():
    params = SearchParams(frame=0, back_off_mm=50.0, scan_radius_mm=40.0, scan_views=4, turns_deg=(30.0,))
    views = search_views(params, T_TCP_CAM)
    names = [name for name, _ in views]
    assert names[:4] == ["start", "start turned 30 deg", "backed off 50 mm", "backed off, turned 30 deg"]
    assert len(views) == 4 + 4
    backed = views[2][1]
    camera_motion = se3.invert(T_TCP_CAM) @ backed @ T_TCP_CAM
    np.testing.assert_allclose(camera_motion[:3, 3], [0.0, 0.0, -0.05], atol=1e-12)  # away from the scene
    for _, T_start_view in views[4:]:
        in_camera = (se3.invert(T_TCP_CAM) @ T_start_view @ T_TCP_CAM)[:3, 3]
        assert in_camera[2] == pytest.approx(-0.05)
        assert np.hypot(in_camera[0], in_camera[1]) == pytest.approx(0.04)


def test_the_ring_starts_on_the_side_where_the_demo_saw_the_object():
    upper_left = demo()
    upper_left.frames[0].mask[:] = 0
    upper_left.frames[0].mask[:6, :8] = 1
    direction = demo_object_direction(upper_left, 0, "block")
    assert np.rad2deg(direction) == pytest.approx(-135.0, abs=15.0)  # image up (-y) and left (-x)
    views = search_views(SearchParams(frame=0, scan_views=8), T_TCP_CAM, direction)
    first_ring_view = se3.invert(T_TCP_CAM) @ views[2][1] @ T_TCP_CAM
    assert first_ring_view[0, 3] < 0 and first_ring_view[1, 3] < 0
    assert demo_object_direction(demo(), 0, "block") == 0.0  # a mask over the whole image is centred


def test_it_stops_where_the_object_is_found_within_the_step_limits():
    params = SearchParams(frame=0, scan_views=6, max_step_mm=7.0, max_step_deg=2.0)
    robot = FakeMovingRobot(T_BASE_START, CAMERA)
    found_view = search_views(params, T_TCP_CAM)[4]  # the third view on the ring
    align = FakeAlignFoundAt(robot, T_BASE_START @ found_view[1])
    leaf = Search("search", TaskContext(robot, demo(), align), params)
    statuses = run(leaf)
    assert statuses[-1] == Status.SUCCESS, leaf.feedback_message
    assert f"at the {found_view[0]} view" in leaf.feedback_message
    rotation, translation = se3.relative_error(robot.T_base_tcp, T_BASE_START @ found_view[1])
    assert translation < 0.002 and rotation < np.deg2rad(1.0)
    assert robot.sent
    for motion in robot.sent:
        assert se3.translation_norm(motion) <= 7.0e-3 * (1 + 1e-9)
        assert se3.rotation_angle(motion) <= np.deg2rad(2.0) * (1 + 1e-9)
    assert align.calls == 2 * 4 + 1  # two tries at each view before it, one where it is found


def test_with_a_key_it_keeps_the_placement_and_comes_back():
    params = SearchParams(frame=0, scan_views=6, key="box", come_back=True)
    robot = FakeMovingRobot(T_BASE_START, CAMERA)
    found_view = search_views(params, T_TCP_CAM)[3]
    context = TaskContext(robot, demo(), FakeAlignFoundAt(robot, T_BASE_START @ found_view[1]))
    leaf = Search("search", context, params)
    assert run(leaf)[-1] == Status.SUCCESS, leaf.feedback_message
    assert "back at the start" in leaf.feedback_message
    rotation, translation = se3.relative_error(robot.T_base_tcp, T_BASE_START)
    assert translation < 0.002 and rotation < np.deg2rad(1.0)
    placement = context.blackboard.get(PLACEMENTS_KEY)["box"]
    # found with T_live_demo = identity: the object stands where the found view sees it as the demo did
    T_base_cam_found = T_BASE_START @ found_view[1] @ T_TCP_CAM
    expected = T_base_cam_found @ se3.invert(demo().frames[0].T_base_tcp @ T_TCP_CAM)
    np.testing.assert_allclose(placement[:2, 3], expected[:2, 3], atol=1e-6)
    assert placement[2, 3] == 0.0  # planar: along the table only


def test_when_no_view_finds_it_it_fails_and_says_so():
    params = SearchParams(frame=0, scan_views=3, attempts=1)
    robot = FakeMovingRobot(T_BASE_START, CAMERA)
    never = se3.make_transform(np.eye(3), [9.0, 9.0, 9.0])
    leaf = Search("search", TaskContext(robot, demo(), FakeAlignFoundAt(robot, never)), params)
    statuses = run(leaf)
    assert statuses[-1] == Status.FAILURE
    assert leaf.feedback_message.startswith("block not found in 5 views")
    assert "no_consensus" in leaf.feedback_message


def test_the_motion_budget_bounds_the_search():
    params = SearchParams(frame=0, back_off_mm=100.0, max_step_mm=5.0, max_steps=10)
    robot = FakeMovingRobot(T_BASE_START, CAMERA)
    never = se3.make_transform(np.eye(3), [9.0, 9.0, 9.0])
    leaf = Search("search", TaskContext(robot, demo(), FakeAlignFoundAt(robot, never)), params)
    assert run(leaf)[-1] == Status.FAILURE
    assert "10 motion steps used up" in leaf.feedback_message
    assert len(robot.sent) == 10


class FakeHeldBackRobot(FakeMovingRobot):
    """A robot stand-in for this test only: its TCP cannot go below the start height (here, where the
    camera backs off: its optical axis is the base z axis)."""

    def move_tcp(self, motion):
        report = super().move_tcp(motion)
        self.T_base_tcp[2, 3] = max(self.T_base_tcp[2, 3], T_BASE_START[2, 3])
        return report


def test_a_view_the_arm_cannot_reach_is_given_up_for_the_next():
    params = SearchParams(frame=0, back_off_mm=50.0, scan_views=0, turns_deg=(20.0,), attempts=1)
    robot = FakeHeldBackRobot(T_BASE_START, CAMERA)
    views = search_views(params, T_TCP_CAM)
    assert [name for name, _ in views] == [
        "start",
        "start turned 20 deg",
        "backed off 50 mm",
        "backed off, turned 20 deg",
    ]
    leaf = Search("search", TaskContext(robot, demo(), FakeAlignFoundAt(robot, np.full((4, 4), 9.0))), params)
    statuses = run(leaf)
    assert statuses[-1] == Status.FAILURE
    assert "backed off, turned 20 deg not reached" in leaf.feedback_message
    assert len(statuses) < 40  # each unreachable view costs at most twice its steps plus five
