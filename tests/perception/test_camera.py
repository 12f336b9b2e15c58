import numpy as np
import pytest

from fcbt.perception.camera import CameraModel
from fcbt.perception.rgbd import RGBDFrame


def make_camera() -> CameraModel:
    return CameraModel(K=np.array([[300.0, 0, 159.5], [0, 310.0, 119.5], [0, 0, 1]]), width=320, height=240)


def test_unproject_project_round_trip(rng):
    camera = make_camera()
    u, v = rng.uniform(0, 319, 100), rng.uniform(0, 239, 100)
    depth = rng.uniform(0.1, 2.0, 100)
    points = camera.unproject(u, v, depth)
    np.testing.assert_allclose(points[:, 2], depth)
    u2, v2 = camera.project(points)
    np.testing.assert_allclose(u2, u, atol=1e-9)
    np.testing.assert_allclose(v2, v, atol=1e-9)


def test_principal_point_unprojects_onto_the_optical_axis():
    camera = make_camera()
    np.testing.assert_allclose(camera.unproject(np.array([159.5]), np.array([119.5]), np.array([0.7])), [[0, 0, 0.7]])


def test_project_behind_camera_is_nan():
    u, v = make_camera().project(np.array([[0.1, 0.1, -1.0], [0.0, 0.0, 0.0]]))
    assert np.all(np.isnan(u)) and np.all(np.isnan(v))


def test_from_fov_and_scaled_keep_the_field_of_view():
    camera = CameraModel.from_fov(np.deg2rad(75.0), 640, 480)
    assert np.isclose(camera.fy, 240 / np.tan(np.deg2rad(37.5)))
    assert (camera.cx, camera.cy) == (319.5, 239.5)
    half = camera.scaled(320, 240)
    assert np.isclose(half.fy, camera.fy / 2) and (half.cx, half.cy) == (159.5, 119.5)
    ray_full = camera.unproject(np.array([0.0]), np.array([0.0]), np.array([1.0]))
    ray_half = half.unproject(np.array([-0.25]), np.array([-0.25]), np.array([1.0]))
    np.testing.assert_allclose(ray_full, ray_half, atol=1e-12)


def test_depth_to_points_skips_invalid_depth():
    camera = make_camera()
    depth = np.zeros((240, 320), np.float32)
    depth[10, 20] = 0.5
    depth[11, 21] = np.nan
    points, valid = camera.depth_to_points(depth)
    assert points.shape == (1, 3) and valid.sum() == 1
    np.testing.assert_allclose(points[0], camera.unproject(np.array([20]), np.array([10]), np.array([0.5]))[0])


@pytest.mark.parametrize(
    "K, width, height",
    [(np.eye(2), 10, 10), (np.array([[0.0, 0, 1], [0, 1, 1], [0, 0, 1]]), 10, 10), (np.eye(3), 0, 10)],
)
def test_bad_camera_is_a_clear_error(K, width, height):
    with pytest.raises(ValueError, match="camera"):
        CameraModel(K=K, width=width, height=height)


def test_rgbd_frame_validates_types_and_sizes():
    camera = make_camera()
    rgb = np.zeros((240, 320, 3), np.uint8)
    depth = np.ones((240, 320), np.float32)
    frame = RGBDFrame(rgb, depth, camera)
    np.testing.assert_array_equal(frame.depth_at(np.array([-1.0, 5.2, 400.0]), np.array([0.0, 3.7, 0.0])), [0, 1, 0])
    with pytest.raises(ValueError, match="float32"):
        RGBDFrame(rgb, depth.astype(np.float64), camera)
    with pytest.raises(ValueError, match="uint8"):
        RGBDFrame(rgb.astype(np.float32), depth, camera)
    with pytest.raises(ValueError, match="camera is 320x240"):
        RGBDFrame(rgb[:100], depth[:100], camera)
