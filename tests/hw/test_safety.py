import numpy as np
import pytest

from fcbt.hw.robot import Observation, tcp_motion_from_delta
from fcbt.hw.safety import SafetyLayer, SafetyLimits
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

LIMITS = SafetyLimits(
    max_step_translation_m=0.01,
    max_step_rotation_rad=np.deg2rad(5),
    workspace_min_base_m=(-0.5, -0.5, 0.05),
    workspace_max_base_m=(0.5, 0.5, 0.6),
)
T_BASE_TCP = se3.from_rotvec([np.pi, 0, 0], [0.0, 0.0, 0.3])  # pointing down, 30 cm up


def test_small_motion_passes_unchanged():
    motion = se3.from_rotvec([0, 0, 0.02], [0.003, -0.002, 0.001])
    report = SafetyLayer(LIMITS).check(T_BASE_TCP, motion)
    assert not report.clipped and not report.rejected and report.reasons == ()
    np.testing.assert_allclose(report.T_tcp_sent, motion, atol=1e-12)


def test_large_step_is_clipped_to_the_limits_and_reported():
    motion = se3.from_rotvec([0, 0, 0.5], [0.05, 0.0, 0.0])
    report = SafetyLayer(LIMITS).check(T_BASE_TCP, motion)
    assert report.clipped and not report.rejected and "clipped" in report.reasons[0]
    assert se3.translation_norm(report.T_tcp_sent) <= 0.01 + 1e-12
    assert se3.rotation_angle(report.T_tcp_sent) <= np.deg2rad(5) + 1e-12
    np.testing.assert_allclose(report.T_tcp_requested, motion)


@pytest.mark.parametrize(
    "command, reason",
    [
        (np.full((4, 4), np.nan), "not finite"),
        (np.diag([1.0, 1.0, -1.0, 1.0]), "not a rigid"),
        (np.eye(3), "not 4x4"),
    ],
)
def test_bad_commands_are_rejected_and_hold_still(command, reason):
    report = SafetyLayer(LIMITS).check(T_BASE_TCP, command)
    assert report.rejected and reason in report.reasons[0]
    np.testing.assert_array_equal(report.T_tcp_sent, np.eye(4))


def test_workspace_box_holds_the_target_at_its_boundary():
    near_floor = se3.from_rotvec([np.pi, 0, 0], [0.0, 0.0, 0.055])
    down_in_tcp = se3.from_rotvec([0, 0, 0], [0, 0, 0.01])  # TCP z points down: towards the floor
    report = SafetyLayer(LIMITS).check(near_floor, down_in_tcp)
    assert report.clipped and "workspace" in report.reasons[-1]
    target = (near_floor @ report.T_tcp_sent)[:3, 3]
    np.testing.assert_allclose(target, [0.0, 0.0, 0.05], atol=1e-9)


def test_limits_are_validated():
    with pytest.raises(ValueError, match="positive"):
        SafetyLimits(max_step_translation_m=0.0)
    with pytest.raises(ValueError, match="empty"):
        SafetyLimits(workspace_min_base_m=(0, 0, 1), workspace_max_base_m=(1, 1, 0.5))


def test_tcp_deltas_in_four_and_six_dof():
    np.testing.assert_allclose(tcp_motion_from_delta([0.01, 0, 0, 0.1]), se3.from_rotvec([0, 0, 0.1], [0.01, 0, 0]))
    np.testing.assert_allclose(tcp_motion_from_delta([0, 0, 0, 0.1, 0, 0]), se3.from_rotvec([0.1, 0, 0]))
    with pytest.raises(ValueError, match="4-vector"):
        tcp_motion_from_delta([1, 2, 3])


def test_observation_camera_pose_composes_tcp_and_calibration():
    T_tcp_cam = se3.from_rotvec([0, 0, np.pi / 2], [0.0, 0.05, 0.02])
    camera = CameraModel.from_fov(np.deg2rad(60), 64, 48, T_tcp_cam)
    observation = Observation(
        rgb=np.zeros((48, 64, 3), np.uint8),
        depth=np.ones((48, 64), np.float32),
        camera=camera,
        T_base_tcp=T_BASE_TCP,
        gripper_width_m=0.08,
        timestamp_s=0.0,
    )
    np.testing.assert_allclose(observation.T_base_cam, T_BASE_TCP @ T_tcp_cam)
    assert observation.frame.depth.shape == (48, 64)
