import numpy as np
import pytest

from fcbt.hw.playback import PlaybackRobot
from fcbt.hw.robot import Observation, Robot
from fcbt.hw.safety import SafetyLimits
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel


def recorded(n: int) -> list[Observation]:
    camera = CameraModel.from_fov(np.deg2rad(60), 32, 24)
    return [
        Observation(
            rgb=np.full((24, 32, 3), i, np.uint8),
            depth=np.ones((24, 32), np.float32),
            camera=camera,
            T_base_tcp=se3.from_rotvec([np.pi, 0, 0], [0.5, 0.0, 0.3 - 0.01 * i]),
            gripper_width_m=0.08,
            timestamp_s=i / 30,
        )
        for i in range(n)
    ]


def test_playback_serves_frames_in_order_and_records_commands():
    robot = PlaybackRobot(recorded(3), SafetyLimits(max_step_translation_m=0.01))
    assert isinstance(robot, Robot)
    assert robot.observe().rgb[0, 0, 0] == 0
    report = robot.move_tcp([0.05, 0, 0, 0])
    assert report.clipped and robot.observe().rgb[0, 0, 0] == 1
    robot.close_gripper()
    assert robot.exhausted and robot.observe().rgb[0, 0, 0] == 2
    robot.set_gripper(0.03)
    assert robot.frame_index == 2
    assert [c.kind for c in robot.commands] == ["move_tcp", "close_gripper", "set_gripper"]
    assert [c.frame_index for c in robot.commands] == [0, 1, 2]
    assert robot.reset().rgb[0, 0, 0] == 0 and robot.commands == []


def test_playback_rejects_bad_motion_and_stops_on_exit():
    with PlaybackRobot(recorded(2)) as robot:
        assert robot.move_tcp(np.full(4, np.nan)).rejected
        assert "shape" in robot.move_tcp(np.zeros(5)).reasons[0]
    assert robot.commands[-1].kind == "stop"
    with pytest.raises(RuntimeError, match="closed"):
        robot.observe()
    with pytest.raises(ValueError, match="at least one"):
        PlaybackRobot([])
