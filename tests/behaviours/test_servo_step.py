"""The one servo step: converged under the thresholds, a step never above the limits, and the warm
start after a step."""

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from fcbt.behaviours.servo_step import ServoGains, is_motion, prior_after_step, servo_step
from fcbt.perception import se3

GAINS = ServoGains(gain=0.8, threshold_mm=1.0, threshold_deg=0.5, max_step_mm=20.0, max_step_deg=5.0)
T_TCP_CAM = se3.from_rotvec([0.0, 0.0, 0.3], [0.0, 0.05, -0.1])


def camera_motion(rotvec_deg, translation_mm):
    """A camera-frame ``T_live_demo`` whose TCP-frame motion is the given one."""
    T_tcp_motion = se3.from_rotvec(np.deg2rad(rotvec_deg), np.asarray(translation_mm) * 1e-3)
    return se3.invert(T_TCP_CAM) @ T_tcp_motion @ T_TCP_CAM


def test_converged_under_both_thresholds_only():
    assert servo_step(camera_motion([0, 0, 0.2], [0.5, 0, 0]), T_TCP_CAM, GAINS).converged
    assert not servo_step(camera_motion([0, 0, 0.2], [1.5, 0, 0]), T_TCP_CAM, GAINS).converged
    assert not servo_step(camera_motion([0, 0, 0.7], [0.5, 0, 0]), T_TCP_CAM, GAINS).converged


def test_the_error_is_the_tcp_motion_and_a_small_step_is_the_gain_times_it():
    step = servo_step(camera_motion([0, 0, 2.0], [3.0, 4.0, 0.0]), T_TCP_CAM, GAINS)
    assert np.isclose(step.error_mm, 5.0) and np.isclose(step.error_deg, 2.0)
    assert not step.clipped
    assert np.isclose(se3.translation_norm(step.T_tcp_step), 0.8 * 5e-3)
    assert np.isclose(np.rad2deg(se3.rotation_angle(step.T_tcp_step)), 0.8 * 2.0)


def test_axes_not_servoed_are_not_moved():
    gains = ServoGains(1.0, 1.0, 0.5, 100.0, 90.0, axes=("x", "y", "z", "yaw"))
    step = servo_step(camera_motion([3.0, 0, 2.0], [3.0, 4.0, 5.0]), T_TCP_CAM, gains)
    np.testing.assert_allclose(se3.rotvec_of(step.T_tcp_goal)[:2], 0.0, atol=1e-12)


def test_copy_height_brings_the_tcp_to_the_demo_height():
    gains = ServoGains(1.0, 1.0, 0.5, 100.0, 90.0, copy_height=True)
    T_base_tcp_live = se3.from_rotvec([np.pi, 0, 0], [0.5, 0.0, 0.30])
    T_base_tcp_demo = se3.from_rotvec([np.pi, 0, 0], [0.5, 0.0, 0.25])
    step = servo_step(camera_motion([0, 0, 0], [0, 0, 0]), T_TCP_CAM, gains, T_base_tcp_live, T_base_tcp_demo)
    assert np.isclose((T_base_tcp_live @ step.T_tcp_goal)[2, 3], 0.25)


@settings(max_examples=200, deadline=None)
@given(
    rotvec=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
    translation=st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3),
    gain=st.floats(0.05, 1.0),
    max_step_mm=st.floats(0.1, 50.0),
    max_step_deg=st.floats(0.1, 20.0),
)
def test_a_step_never_exceeds_the_limits(rotvec, translation, gain, max_step_mm, max_step_deg):
    gains = ServoGains(gain, 1.0, 0.5, max_step_mm, max_step_deg)
    step = servo_step(se3.from_rotvec(rotvec, translation), T_TCP_CAM, gains)
    assert se3.translation_norm(step.T_tcp_step) <= max_step_mm * 1e-3 * (1 + 1e-9)
    assert se3.rotation_angle(step.T_tcp_step) <= np.deg2rad(max_step_deg) * (1 + 1e-6)


def test_the_prior_after_a_full_step_is_the_identity_and_after_none_the_alignment():
    T_live_demo = camera_motion([1.0, -2.0, 3.0], [4.0, 5.0, -6.0])
    full = ServoGains(1.0, 1.0, 0.5, 1000.0, 180.0)
    step = servo_step(T_live_demo, T_TCP_CAM, full)
    np.testing.assert_allclose(prior_after_step(T_live_demo, step.T_tcp_step, T_TCP_CAM), np.eye(4), atol=1e-9)
    np.testing.assert_allclose(prior_after_step(T_live_demo, np.eye(4), T_TCP_CAM), T_live_demo, atol=1e-12)


def test_only_a_finite_rigid_transform_is_a_motion():
    assert is_motion(np.eye(4))
    assert not is_motion(None)
    assert not is_motion(np.full((4, 4), np.nan))
    assert not is_motion(2 * np.eye(4))
