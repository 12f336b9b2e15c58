"""The emulated iiwa behaves as a position-controlled arm: a relative motion is relative to the commanded pose
(where the previous motion ended), and once the arm reports a motion finished it rests at its goal, to a
fraction of a millimetre, and stays there. In Cartesian impedance mode its controller is as stiff as the
impedance, axis by axis, and in free space it still comes to rest at its goal."""

import time

import numpy as np
import pytest

from fcbt.hw.emulated.world import EmulatedWorld, EmulatedWorldConfig, osc_gains
from fcbt.hw.real.cartesian_impedance import CartesianImpedance
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

pytestmark = pytest.mark.render
AT_GOAL_M = 0.0003
AT_GOAL_RAD = float(np.deg2rad(0.2))
IMPEDANCE = CartesianImpedance((1500.0, 1500.0, 4000.0), (200.0, 200.0, 200.0), 0.7)
FACING_DOWN = np.diag([1.0, -1.0, -1.0])


@pytest.fixture
def world():
    camera = CameraModel.from_fov(np.deg2rad(42.0), 64, 48)
    world = EmulatedWorld(EmulatedWorldConfig("grasp", camera, seed=3, camera_fps=5.0))
    world.start()
    world.cartesian_velocity_m_s = 0.1
    yield world
    world.close()


def wait_until_finished(world: EmulatedWorld, timeout_s: float = 10.0) -> None:
    deadline = time.monotonic() + timeout_s
    while world.motion_progress() is not None or not world.arm_state().is_finished:
        assert time.monotonic() < deadline, "the motion did not finish"
        time.sleep(0.01)


def off_goal(world: EmulatedWorld, T_base_goal: np.ndarray) -> tuple[float, float]:
    """How far (rotation rad, translation m) the arm's TCP is from a goal now."""
    return se3.relative_error(world.arm_state().T_base_tcp, T_base_goal)


def test_relative_motions_chain_from_the_commanded_pose_and_the_arm_rests_at_each_goal(world):
    steps = [
        se3.from_rotvec([0.0, 0.0, np.deg2rad(5.0)], [0.02, -0.01, 0.005]),  # a servo's largest kind of step
        se3.from_rotvec([0.0, 0.0, 0.0], [0.0005, 0.0, 0.0]),  # the small steps near a servo's thresholds
        se3.from_rotvec([0.0, 0.0, np.deg2rad(0.3)], [0.0, 0.0, 0.0]),
        se3.from_rotvec([0.0, np.deg2rad(2.0), 0.0], [-0.01, 0.0, -0.01]),
    ]
    T_base_goal = world.arm_state().T_base_tcp
    for T_tcp_step in steps:
        T_base_goal = T_base_goal @ T_tcp_step  # each motion relative to the previous goal
        world.move_relative(T_tcp_step)
        wait_until_finished(world)
        finished_s = time.time()
        rotation, translation = off_goal(world, T_base_goal)
        assert translation < AT_GOAL_M and rotation < AT_GOAL_RAD, (translation, rotation)
        time.sleep(0.5)  # it stays there: no drift or oscillation once finished
        since = [T for t, T in list(world.true_poses) if t >= finished_s]
        assert since
        errors = np.array([se3.relative_error(T, T_base_goal) for T in since])
        assert errors[:, 1].max() < AT_GOAL_M and errors[:, 0].max() < AT_GOAL_RAD


def test_a_relative_motion_after_a_stop_starts_where_the_arm_stopped(world):
    world.move_relative(se3.from_rotvec([0.0, 0.0, 0.0], [0.03, 0.0, 0.0]))
    deadline = time.monotonic() + 10.0
    while (world.motion_progress() or 0.0) < 0.5:
        assert time.monotonic() < deadline
        time.sleep(0.005)
    world.stop_arm()
    wait_until_finished(world)
    time.sleep(0.5)
    T_base_stopped = world.arm_state().T_base_tcp
    T_tcp_step = se3.from_rotvec([0.0, 0.0, 0.0], [0.0, 0.01, 0.0])
    world.move_relative(T_tcp_step)
    wait_until_finished(world)
    rotation, translation = off_goal(world, T_base_stopped @ T_tcp_step)
    assert translation < 0.001 and rotation < AT_GOAL_RAD, (translation, rotation)


def test_the_controllers_gains_over_the_inertia_give_the_impedances_stiffness_axis_by_axis():
    lambda_pos = np.array([[9.8, 0.2, -7.8], [0.2, 10.1, -0.6], [-7.8, -0.6, 29.1]])  # the iiwa's, at its start
    lambda_ori = np.array([[2.8, 0.0, 0.3], [0.0, 0.86, 0.0], [0.3, 0.0, 0.54]])
    gains = osc_gains(IMPEDANCE, FACING_DOWN, lambda_pos, lambda_ori)
    np.testing.assert_allclose(gains[:3] * np.diag(lambda_pos), [1500.0, 1500.0, 4000.0])
    np.testing.assert_allclose(gains[3:] * np.diag(lambda_ori), [200.0, 200.0, 200.0])
    across = CartesianImpedance((500.0, 3000.0, 4000.0), (200.0, 200.0, 200.0))
    yawed = FACING_DOWN @ np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])
    gains = osc_gains(across, yawed, lambda_pos, lambda_ori)
    np.testing.assert_allclose(gains[:2] * np.diag(lambda_pos)[:2], [3000.0, 500.0], atol=1e-9)


def test_in_impedance_mode_free_motions_still_come_to_rest_at_their_goals(world):
    world.set_impedance(IMPEDANCE)
    T_base_goal = world.arm_state().T_base_tcp
    for T_tcp_step in (
        se3.from_rotvec([0.0, 0.0, np.deg2rad(5.0)], [0.02, -0.01, 0.005]),
        se3.from_rotvec([0.0, 0.0, 0.0], [0.002, 0.0, 0.0]),
    ):
        T_base_goal = T_base_goal @ T_tcp_step
        world.move_relative(T_tcp_step)
        wait_until_finished(world)
        time.sleep(0.5)
        rotation, translation = off_goal(world, T_base_goal)
        assert translation < 0.0005 and rotation < np.deg2rad(0.2), (translation, rotation)
    world.set_impedance(None)  # back to position control: as stiff and as close as before
    T_tcp_step = se3.from_rotvec([0.0, 0.0, 0.0], [0.0, 0.01, 0.0])
    T_base_goal = T_base_goal @ T_tcp_step
    world.move_relative(T_tcp_step)
    wait_until_finished(world)
    rotation, translation = off_goal(world, T_base_goal)
    assert translation < AT_GOAL_M and rotation < AT_GOAL_RAD, (translation, rotation)
