import numpy as np

from fcbt.perception import se3
from fcbt.perception.synthetic_scene import PairMotion, look_down_pose, render_pair, sample_pair

pytestmark = __import__("pytest").mark.render


def test_frames_change_when_the_camera_moves(rich_scene, rng):
    """Guards against the EGL frozen-frame bug: a new pose must give a new image."""
    T_world_cam = look_down_pose(rng, np.zeros(2))
    first, _ = rich_scene.render(T_world_cam)
    moved, _ = rich_scene.render(T_world_cam @ se3.from_rotvec([0, 0, 0.2], [0.02, 0, 0]))
    again, _ = rich_scene.render(T_world_cam)
    assert np.abs(first.rgb.astype(int) - moved.rgb.astype(int)).mean() > 5
    np.testing.assert_array_equal(first.rgb, again.rgb)


def test_depth_is_metric_z_in_the_opencv_camera_frame(rich_scene, rng):
    for index in range(rich_scene.config.n_blocks):
        rich_scene.set_block_pose(index, se3.from_rotvec([0, 0, 0], [5.0 + index, 5.0, 0.02]))
    T_world_cam = look_down_pose(rng, np.zeros(2), tilt_deg=20)
    frame, block_index = rich_scene.render(T_world_cam)
    assert (block_index == -1).all()
    points_cam, valid = frame.camera.depth_to_points(frame.depth)
    assert valid.mean() > 0.99
    table_z = se3.transform_points(T_world_cam, points_cam)[:, 2]
    assert np.abs(table_z).max() < 2e-4


def test_image_rows_run_top_down(rich_scene):
    """A block seen from a camera whose image 'down' (+y) points along world -y lands in the lower half."""
    for index in range(rich_scene.config.n_blocks):
        rich_scene.set_block_pose(index, se3.from_rotvec([0, 0, 0], [5.0 + index, 5.0, 0.02]))
    rich_scene.set_block_pose(0, se3.from_rotvec([0, 0, 0], [0.0, -0.08, 0.02]))
    T_world_cam = se3.make_transform(np.diag([1.0, -1.0, -1.0]), [0.0, 0.0, 0.4])
    _, block_index = rich_scene.render(T_world_cam)
    rows, cols = np.nonzero(block_index == 0)
    assert rows.mean() > 120 and abs(cols.mean() - 160) < 10


def test_sampled_pairs_have_their_target_in_view(rich_scene, rng):
    motion = PairMotion(rotation_max_deg=20, translation_max_m=0.08, min_overlap=0.5)
    pair = sample_pair(rich_scene, rng, motion)
    assert pair.demo_mask.sum() >= 200 and pair.overlap >= 0.5
    assert np.rad2deg(se3.rotation_angle(pair.T_live_demo)) < 20 + 10 + 1e-6


def test_ground_truth_maps_demo_object_points_onto_the_live_object(rich_scene, rng):
    rich_scene.place_blocks(rng)
    T_world_demo = look_down_pose(rng, rich_scene.block_pose(0)[:2, 3])
    pair = render_pair(
        rich_scene,
        T_world_demo,
        se3.from_rotvec([0.05, 0, 0.3], [0.03, -0.01, 0.02]),
        se3.from_rotvec([0, 0, 0.4], [0.02, 0, 0]),
    )
    points_demo, valid = pair.demo.camera.depth_to_points(pair.demo.depth)
    on_object = points_demo[pair.demo_mask[valid]]
    u, v = pair.live.camera.project(se3.transform_points(pair.T_live_demo, on_object))
    predicted_depth = se3.transform_points(pair.T_live_demo, on_object)[:, 2]
    measured_depth = pair.live.depth_at(u, v)
    visible = np.abs(measured_depth - predicted_depth) < 0.003
    assert visible.mean() > 0.9
