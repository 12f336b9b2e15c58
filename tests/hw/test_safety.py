import numpy as np
import pytest

from fcbt.hw.motion_mode import project_to_top_down
from fcbt.hw.robot import Observation
from fcbt.hw.safety import SafetyLayer, SafetyLimits, UnsafeCommandError, validate_command
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from tests.hw.unsafe_commands import BAD_COMMANDS, with_translation

LIMITS = SafetyLimits(
    max_step_translation_m=0.01,
    max_step_rotation_rad=np.deg2rad(5),
    workspace_min_base_m=(-0.5, -0.5, 0.05),
    workspace_max_base_m=(0.5, 0.5, 0.6),
)
T_BASE_TCP = se3.from_rotvec([np.pi, 0, 0], [0.0, 0.0, 0.3])  # pointing down, 30 cm up
MODES = {"6dof": None, "4dof": project_to_top_down}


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


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", BAD_COMMANDS)
def test_bad_commands_are_rejected_in_every_mode_before_projection_and_hold_still(name, mode):
    command, reason = BAD_COMMANDS[name]
    projected = []

    def project(motion: np.ndarray) -> np.ndarray:
        projected.append(motion)
        return MODES[mode](motion) if MODES[mode] is not None else motion

    report = SafetyLayer(LIMITS).check(T_BASE_TCP, command, project=project)
    assert report.rejected and not report.clipped
    assert reason in report.reasons[0], report.reasons
    np.testing.assert_array_equal(report.T_tcp_sent, np.eye(4))
    assert projected == [], "a bad command reached the mode's projection"


@pytest.mark.parametrize("name", BAD_COMMANDS)
def test_validate_command_names_what_is_wrong(name):
    command, reason = BAD_COMMANDS[name]
    with pytest.raises(UnsafeCommandError, match=reason.replace("(", r"\(").replace(")", r"\)")):
        validate_command(command)


def test_validate_command_turns_four_and_six_dof_deltas_into_transforms():
    np.testing.assert_allclose(validate_command([0.01, 0, 0, 0.1]), se3.from_rotvec([0, 0, 0.1], [0.01, 0, 0]))
    np.testing.assert_allclose(validate_command([0, 0, 0, 0.1, 0, 0]), se3.from_rotvec([0.1, 0, 0]))
    np.testing.assert_allclose(validate_command(np.float32([0, 0.01, 0, 0])), se3.from_rotvec([0, 0, 0], [0, 0.01, 0]))
    rigid = se3.from_rotvec([0.1, -0.2, 0.3], [0.01, 0.0, 0.02])
    np.testing.assert_array_equal(validate_command(rigid), rigid)


def test_a_non_rigid_tcp_pose_holds_the_arm_still():
    report = SafetyLayer(LIMITS).check(with_translation(2 * np.eye(3), (0, 0, 0.3)), [0.001, 0, 0, 0])
    assert report.rejected and "TCP pose" in report.reasons[0]


def test_workspace_box_holds_the_target_at_its_boundary():
    near_floor = se3.from_rotvec([np.pi, 0, 0], [0.0, 0.0, 0.055])
    down_in_tcp = se3.from_rotvec([0, 0, 0], [0, 0, 0.01])  # TCP z points down: towards the floor
    report = SafetyLayer(LIMITS).check(near_floor, down_in_tcp)
    assert report.clipped and "workspace" in report.reasons[-1]
    target = (near_floor @ report.T_tcp_sent)[:3, 3]
    np.testing.assert_allclose(target, [0.0, 0.0, 0.05], atol=1e-9)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("position", [(0.0, 0.0, -0.45), (0.9, 0.0, 0.3), (0.0, -0.6, 0.3), (2.0, 2.0, 2.0)], ids=str)
@pytest.mark.parametrize("command", [[0, 0, 0, 0], [0.01, 0, 0, 0], [0, 0, 0.05, 0.3], [0, 0, -0.01, 0]], ids=str)
def test_from_outside_the_workspace_a_command_moves_at_most_one_step(mode, position, command):
    """A TCP outside the box (0.5 m below it, beside it, far off) returns by clipped steps, never in one jump."""
    T_base_tcp = se3.from_rotvec([np.pi, 0, 0], position)
    layer = SafetyLayer(LIMITS)
    for _ in range(3):  # several commands in a row: each one step at most, each getting closer
        report = layer.check(T_base_tcp, command, project=MODES[mode])
        assert not report.rejected
        assert se3.translation_norm(report.T_tcp_sent) <= LIMITS.max_step_translation_m + 1e-12
        assert se3.rotation_angle(report.T_tcp_sent) <= LIMITS.max_step_rotation_rad + 1e-12
        assert report.clipped and "outside the workspace" in report.reasons[-1]
        next_pose = T_base_tcp @ report.T_tcp_sent
        inside = np.clip(T_base_tcp[:3, 3], LIMITS.workspace_min_base_m, LIMITS.workspace_max_base_m)
        closer = np.linalg.norm(
            np.clip(next_pose[:3, 3], LIMITS.workspace_min_base_m, LIMITS.workspace_max_base_m) - next_pose[:3, 3]
        )
        assert closer < np.linalg.norm(inside - T_base_tcp[:3, 3])
        T_base_tcp = next_pose


def test_a_zero_command_inside_the_workspace_does_not_move():
    report = SafetyLayer(LIMITS).check(T_BASE_TCP, [0, 0, 0, 0])
    assert not report.clipped and not report.rejected
    np.testing.assert_array_equal(report.T_tcp_sent, np.eye(4))


@pytest.mark.parametrize("seed", range(5))
def test_random_commands_never_exceed_one_step(seed):
    rng = np.random.default_rng(seed)
    layer = SafetyLayer(LIMITS)
    for _ in range(200):
        position = rng.uniform(-1.5, 1.5, 3)
        T_base_tcp = se3.from_rotvec(rng.normal(size=3), position)
        command = np.concatenate([rng.normal(scale=0.5, size=3), rng.normal(scale=2.0, size=rng.choice([1, 3]))])
        for project in MODES.values():
            report = layer.check(T_base_tcp, command, project=project)
            assert se3.translation_norm(report.T_tcp_sent) <= LIMITS.max_step_translation_m + 1e-12
            assert se3.rotation_angle(report.T_tcp_sent) <= LIMITS.max_step_rotation_rad + 1e-12


def test_limits_are_validated():
    with pytest.raises(ValueError, match="positive"):
        SafetyLimits(max_step_translation_m=0.0)
    with pytest.raises(ValueError, match="positive"):
        SafetyLimits(max_step_rotation_rad=float("nan"))
    with pytest.raises(ValueError, match="finite"):
        SafetyLimits(workspace_max_base_m=(1.0, 1.0, float("inf")))
    with pytest.raises(ValueError, match="empty"):
        SafetyLimits(workspace_min_base_m=(0, 0, 1), workspace_max_base_m=(1, 1, 0.5))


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
