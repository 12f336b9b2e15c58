import numpy as np
import pytest

from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from fcbt.perception.pnp_fit import pnp_fit
from fcbt.perception.rigid_fit import FitStatus, RansacConfig

CAMERA = CameraModel.from_fov(np.deg2rad(60.0), 320, 240)
T_LIVE_DEMO = se3.from_rotvec([0.02, -0.03, 0.12], [0.01, -0.015, 0.005])


def demo_points(rng: np.random.Generator, n: int = 600) -> np.ndarray:
    """Points seen by the demo camera 12-18 cm away, over the whole image."""
    u, v = rng.uniform(0, CAMERA.width - 1, n), rng.uniform(0, CAMERA.height - 1, n)
    return CAMERA.unproject(u, v, rng.uniform(0.12, 0.18, n))


def live_pixels(points: np.ndarray, rng: np.random.Generator, noise_px: float = 0.3) -> np.ndarray:
    u, v = CAMERA.project(se3.transform_points(T_LIVE_DEMO, points))
    return np.stack([u, v], axis=1) + noise_px * rng.standard_normal((len(points), 2))


def test_the_pose_is_recovered_from_pixels_with_outliers():
    rng = np.random.default_rng(0)
    points = demo_points(rng)
    pixels = live_pixels(points, rng)
    outliers = rng.choice(len(points), 150, replace=False)
    pixels[outliers] = rng.uniform(0, CAMERA.width - 1, (150, 2))
    fit = pnp_fit(points, pixels, CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.ok, fit.reason
    rotation_rad, translation_m = se3.relative_error(fit.T_dst_src, T_LIVE_DEMO)
    assert np.rad2deg(rotation_rad) < 0.05 and translation_m < 2e-4
    assert not fit.inliers[outliers].any() or fit.inliers[outliers].mean() < 0.05
    assert fit.inliers.sum() >= 0.9 * (len(points) - 150)
    assert fit.rms_m < 1.0


def test_noisier_matches_widen_the_threshold():
    rng = np.random.default_rng(1)
    points = demo_points(rng)
    fit = pnp_fit(points, live_pixels(points, rng, noise_px=1.5), CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.ok, fit.reason
    assert fit.threshold_scale > 2.0
    rotation_rad, translation_m = se3.relative_error(fit.T_dst_src, T_LIVE_DEMO)
    assert np.rad2deg(rotation_rad) < 0.3 and translation_m < 1e-3


def test_unrelated_matches_have_no_consensus():
    rng = np.random.default_rng(2)
    points = demo_points(rng)
    pixels = np.stack([rng.uniform(0, 319, len(points)), rng.uniform(0, 239, len(points))], axis=1)
    fit = pnp_fit(points, pixels, CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.status is FitStatus.NO_CONSENSUS and fit.T_dst_src is None
    assert not fit.inliers.any()


@pytest.mark.parametrize("n", [0, 10])
def test_too_few_matches_are_too_few_points(n):
    rng = np.random.default_rng(3)
    points = demo_points(rng, n)
    fit = pnp_fit(points, live_pixels(points, rng), CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.status is FitStatus.TOO_FEW_POINTS and fit.T_dst_src is None


def test_collinear_points_are_degenerate():
    rng = np.random.default_rng(4)
    line = np.linspace(-0.02, 0.02, 100)
    points = np.stack([line, 0.5 * line, np.full(100, 0.15)], axis=1)
    fit = pnp_fit(points, live_pixels(points, rng), CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.status is FitStatus.DEGENERATE


def test_non_finite_matches_are_left_out():
    rng = np.random.default_rng(5)
    points = demo_points(rng)
    pixels = live_pixels(points, rng)
    pixels[:50] = np.nan
    fit = pnp_fit(points, pixels, CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.ok and not fit.inliers[:50].any()


def test_a_small_distant_patch_does_not_pin_its_tilt():
    """Matches on a 2 cm patch 0.5 m away: a shift of them all by their error would tilt the fit by degrees."""
    rng = np.random.default_rng(6)
    u, v = rng.uniform(150, 170, 400), rng.uniform(110, 130, 400)
    points = CAMERA.unproject(u, v, np.full(400, 0.5))
    fit = pnp_fit(points, live_pixels(points, rng), CAMERA, RansacConfig(), 1.0, 5.0)
    assert fit.status is FitStatus.DEGENERATE and "do not pin the pose" in fit.reason
