import numpy as np
import pytest

from fcbt.perception import se3

pytestmark = pytest.mark.render


@pytest.fixture(scope="module")
def robot():
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteIIWA

    with RobosuiteIIWA() as sim_robot:
        sim_robot.reset(seed=0)
        yield sim_robot


@pytest.fixture(scope="module")
def robot_6dof():
    from fcbt.hw.sim.robosuite_iiwa import RobosuiteConfig, RobosuiteIIWA

    with RobosuiteIIWA(RobosuiteConfig(mode="6dof", width=64, height=48)) as sim_robot:
        sim_robot.reset(seed=0)
        yield sim_robot


def motion_in_tcp_frame(robot, command) -> np.ndarray:
    before = robot.observe().T_base_tcp
    report = robot.move_tcp(command)
    assert not report.rejected and not report.clipped, report.reasons
    return se3.invert(before) @ robot.observe().T_base_tcp


@pytest.mark.parametrize("fixture", ["robot", "robot_6dof"])
def test_plus_x_in_the_tcp_frame_moves_along_the_tcp_x_axis(request, fixture):
    sim_robot = request.getfixturevalue(fixture)
    command = [0.015, 0, 0, 0] if fixture == "robot" else [0.015, 0, 0, 0, 0, 0]
    moved = motion_in_tcp_frame(sim_robot, command)
    np.testing.assert_allclose(moved[:3, 3], [0.015, 0, 0], atol=0.001)
    assert np.rad2deg(se3.rotation_angle(moved)) < 0.5


def test_yaw_turns_about_the_tcp_z_axis_and_4dof_drops_roll(robot):
    moved = motion_in_tcp_frame(robot, se3.from_rotvec([0.1, 0.0, 0.08]))
    angle_about_z = np.arctan2(moved[1, 0], moved[0, 0])
    assert abs(angle_about_z - 0.08) < np.deg2rad(0.5)
    assert abs(moved[2, 1]) < 0.01 and abs(moved[2, 0]) < 0.01
    assert np.linalg.norm(moved[:3, 3]) < 0.001


def test_sub_millimetre_steps_are_carried_out_as_a_servo_near_its_goal_sends_them(robot):
    robot.hold(20)
    for step_m, least_share in ((0.0005, 0.75), (-0.0005, 0.75), (0.0003, 0.6), (-0.0003, 0.6)):
        moved = motion_in_tcp_frame(robot, [step_m, 0, 0, 0])
        assert moved[0, 3] / step_m > least_share, f"a {step_m * 1e3} mm step moved the TCP {moved[0, 3] * 1e3:.2f} mm"


def test_6dof_mode_rolls_about_the_tcp_x_axis(robot_6dof):
    moved = motion_in_tcp_frame(robot_6dof, [0, 0, 0, 0.1, 0, 0])
    np.testing.assert_allclose(moved[:3, :3], se3.from_rotvec([0.1, 0, 0])[:3, :3], atol=0.01)


def test_oversized_and_non_finite_commands_are_clipped_or_rejected(robot):
    before = robot.observe().T_base_tcp
    report = robot.move_tcp([0.2, 0, 0, 0])
    assert report.clipped and "clipped" in report.reasons[0]
    travelled = se3.translation_norm(se3.invert(before) @ robot.observe().T_base_tcp)
    assert travelled <= robot.config.limits.max_step_translation_m + 0.001
    held = robot.observe().T_base_tcp
    report = robot.move_tcp([np.nan, 0, 0, 0])
    assert report.rejected
    np.testing.assert_allclose(robot.observe().T_base_tcp, held, atol=1e-4)


def test_frames_change_when_the_arm_moves_and_depth_is_metric(robot):
    """Guards against the EGL frozen-frame bug: moving the camera up 2 cm must show in the new frame."""
    first = robot.observe()
    robot.move_tcp([0.0, 0.0, -0.02, 0.0])  # the TCP z axis points down, so this lifts the camera
    second = robot.observe()
    assert not np.array_equal(first.rgb, second.rgb)
    visible = (first.depth > 0) & (second.depth > 0)
    assert abs(np.median(second.depth[visible] - first.depth[visible]) - 0.02) < 0.003
    assert first.rgb.dtype == np.uint8 and first.depth.dtype == np.float32
    table_id = robot.object_ids["table"]
    points_cam, valid = second.camera.depth_to_points(second.depth)
    on_table = (second.segmentation == table_id)[valid]
    points_base = se3.transform_points(second.T_base_cam, points_cam[on_table])
    table_top_world_z = robot.env.table_offset[2]
    base_world_z = robot.env.sim.data.get_body_xpos("robot0_base")[2]
    assert on_table.sum() > 1000
    table_error = np.abs(points_base[:, 2] - (table_top_world_z - base_world_z))
    assert np.percentile(table_error, 99.5) < 0.002
    world = (second.segmentation == -1) & (second.depth > 0)
    nearest_table = second.depth[second.segmentation == table_id].min()
    assert not (second.depth[world] < nearest_table - 0.01).any(), "a marker or site is drawn into the depth map"


def test_camera_calibration_is_constant_and_the_cube_is_segmented(robot):
    assert np.abs(robot._measure_T_tcp_cam() - robot.T_tcp_cam).max() < 1e-9
    observation = robot.reset(seed=1)
    assert (observation.segmentation == robot.object_ids["cube_main"]).sum() > 50


def test_gripper_closes_and_opens(robot):
    robot.reset(seed=2)
    opened = robot.observe().gripper_width_m
    robot.close_gripper()
    robot.stop()
    for _ in range(10):
        robot.stop()
    closed = robot.observe().gripper_width_m
    robot.open_gripper()
    for _ in range(10):
        robot.stop()
    assert closed < opened - 0.02
    assert robot.observe().gripper_width_m > closed + 0.02


def test_the_third_person_camera_sees_the_arm_and_unknown_cameras_are_named(robot_6dof):
    from fcbt.hw.sim.scene_camera import SceneCameraConfig, SceneCameraError

    camera = robot_6dof.scene_camera(SceneCameraConfig(width=80, height=60))
    image = camera.render()
    assert image.shape == (60, 80, 3) and image.dtype == np.uint8
    assert image.std() > 10  # the world, not a blank frame
    before = image.copy()
    motion_in_tcp_frame(robot_6dof, [0, 0, -0.02, 0, 0, 0])
    assert np.abs(camera.render().astype(int) - before).mean() > 0.1  # rendered now, not once
    with pytest.raises(SceneCameraError, match="no camera 'nowhere'; it has .*sideview"):
        robot_6dof.scene_camera(SceneCameraConfig("nowhere"))
