"""``turn``: the TCP turns about the demo's grasp axis, placed as the demo saw it from the view the arm is at, in
steps within the step limits; the demo's motions that follow relative to the TCP then stay turned."""

import numpy as np
import pytest
from py_trees.common import Status

from fcbt.behaviours import TaskContext
from fcbt.behaviours.motion import Replay, ReplayParams, Turn, TurnParams, turned_about
from fcbt.demos.demo import Demo
from fcbt.demos.schema import DemoFrame, DemoInfo
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from tests.fake_moving_robot import FakeMovingRobot

CAMERA = CameraModel.from_fov(np.deg2rad(60), 32, 24, np.eye(4))
DOWN = se3.from_rotvec([np.pi, 0.0, 0.0])  # the tool facing down
T_BASE_TCP_START = se3.make_transform(DOWN[:3, :3] @ se3.from_rotvec([0, 0, 0.3])[:3, :3], [0.50, 0.10, 0.40])
T_BASE_TCP_GRASP = se3.make_transform(DOWN[:3, :3] @ se3.from_rotvec([0, 0, 0.1])[:3, :3], [0.56, 0.04, 0.12])


def _demo():
    def frame(T_base_tcp):
        mask = np.ones((24, 32), np.uint8)
        rgb, depth = np.zeros((24, 32, 3), np.uint8), np.ones((24, 32), np.float32)
        return DemoFrame(rgb, depth, mask, T_base_tcp, 0.08, np.zeros(7), 0.0, "t")

    return Demo(DemoInfo(CAMERA, ("block",), 10, 1, 1), [frame(T_BASE_TCP_START), frame(T_BASE_TCP_GRASP)])


def _run(leaf, ticks=100):
    for _ in range(ticks):
        leaf.tick_once()
        if leaf.status != Status.RUNNING:
            return leaf.status
    return leaf.status


def test_turned_about_keeps_the_axis_and_turns_about_it():
    T_tcp_axis = se3.invert(T_BASE_TCP_START) @ T_BASE_TCP_GRASP
    T_base_goal = turned_about(T_BASE_TCP_START, T_tcp_axis, np.deg2rad(90))
    # the axis frame, seen from the turned TCP, turned by 90 deg about its own z: its origin and z axis stay
    T_base_axis_turned = T_base_goal @ T_tcp_axis
    np.testing.assert_allclose(T_base_axis_turned[:3, 3], T_BASE_TCP_GRASP[:3, 3], atol=1e-12)
    np.testing.assert_allclose(T_base_axis_turned[:3, 2], T_BASE_TCP_GRASP[:3, 2], atol=1e-12)
    turn = se3.invert(T_BASE_TCP_GRASP) @ T_base_axis_turned
    np.testing.assert_allclose(turn, se3.from_rotvec([0.0, 0.0, np.pi / 2]), atol=1e-12)
    # the start pose itself moves round the axis: its distance from it is kept
    radius = np.linalg.norm((T_BASE_TCP_START[:3, 3] - T_BASE_TCP_GRASP[:3, 3])[:2])
    assert np.linalg.norm((T_base_goal[:3, 3] - T_BASE_TCP_GRASP[:3, 3])[:2]) == pytest.approx(radius, abs=1e-12)


@pytest.mark.parametrize("turn_deg", [90.0, -90.0, 30.0])
def test_a_turn_then_the_demo_descent_reaches_the_grasp_turned_about_its_axis(turn_deg):
    demo = _demo()
    robot = FakeMovingRobot(T_BASE_TCP_START, CAMERA)
    context = TaskContext(robot=robot, demo=demo, align=None)
    params = TurnParams(frame=0, about=1, turn_deg=turn_deg, max_step_deg=5.0, max_step_mm=20.0)
    assert _run(Turn("turn", context, params)) == Status.SUCCESS
    for step in robot.sent:  # within the step limits
        assert np.rad2deg(se3.rotation_angle(step)) <= 5.0 + 1e-9
        assert se3.translation_norm(step) <= 0.020 + 1e-12
    assert len(robot.sent) >= abs(turn_deg) / 5.0
    assert _run(Replay("descend", context, ReplayParams(start=0, stop=1))) == Status.SUCCESS
    expected = T_BASE_TCP_GRASP @ se3.from_rotvec([0.0, 0.0, np.deg2rad(turn_deg)])
    rotation, translation = se3.relative_error(robot.T_base_tcp, expected)
    assert translation < 0.0015 and np.rad2deg(rotation) < 0.6


def test_no_turn_sends_nothing():
    robot = FakeMovingRobot(T_BASE_TCP_START, CAMERA)
    context = TaskContext(robot=robot, demo=_demo(), align=None)
    assert _run(Turn("turn", context, TurnParams(frame=0, about=1, turn_deg=0.0))) == Status.SUCCESS
    assert robot.sent == []


def test_a_turn_names_frames_the_demo_has():
    problems = dict(TurnParams(frame=0, about=5, turn_deg=90.0).problems(_demo()))
    assert problems == {"frame": None, "about": "about frame 5 outside demo (0..1)"}
