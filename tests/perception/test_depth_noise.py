import numpy as np
import pytest

from fcbt.hw.sensor.presets import preset, preset_names
from fcbt.perception import se3
from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.camera import CameraModel
from fcbt.perception.depth_noise import DepthNoise
from fcbt.perception.depth_refine import live_surface, refine_on_depth
from fcbt.perception.frame_align import FrameAlign
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.rigid_fit import RansacConfig, ransac_rigid
from fcbt.perception.window_depth import WindowMeanDepth

CAMERA = CameraModel(K=np.array([[300.0, 0, 79.5], [0, 300.0, 59.5], [0, 0, 1]]), width=160, height=120)


def test_axial_noise_grows_with_the_square_of_depth():
    noise = DepthNoise(sigma_0_m=0.001, quadratic_per_m=0.002)
    np.testing.assert_allclose(noise.sigma_m(np.array([0.0, 1.0, 2.0])), [0.001, 0.003, 0.009])
    assert preset("ideal").depth_noise().sigma_m(3.0) == 0.0
    for name in preset_names():  # one source: the sensor model's axial noise is what FrameAlign is told
        effects = preset(name).depth
        if effects is not None:
            told = preset(name).depth_noise()
            assert (told.sigma_0_m, told.quadratic_per_m) == (effects.axial_sigma_a_m, effects.axial_sigma_b_per_m)
    with pytest.raises(ValueError):
        DepthNoise(sigma_0_m=-1.0)


def test_inlier_thresholds_follow_the_noise_at_each_depth_above_the_floor():
    align = FrameAlign(FrameAlignConfig(noise=DepthNoise(0.0, 0.002), inlier_sigmas=3.0))
    near, far = align.config.inlier_thresholds(np.array([0.3, 3.0]), np.array([0.3, 3.0]), 0.004)
    assert near == 0.004  # 3 * sqrt(2) * 0.18 mm is below the 4 mm floor
    assert far == pytest.approx(3 * np.sqrt(2) * 0.018)


def noisy_correspondences(rng, n=600):
    """Points from 0.5 to 3 m deep, moved rigidly; the moved copies get axial noise of 2e-3 z^2, and a
    fifth of them are replaced by gross outliers."""
    src = np.column_stack([rng.uniform(-1, 1, n), rng.uniform(-0.8, 0.8, n), rng.uniform(0.5, 3.0, n)])
    T = se3.from_rotvec([0.02, -0.05, 0.03], [0.05, -0.02, 0.03])
    dst = se3.transform_points(T, src)
    dst[:, 2] += rng.normal(size=n) * 0.002 * dst[:, 2] ** 2
    outliers = rng.random(n) < 0.2
    dst[outliers] += rng.uniform(-0.3, 0.3, (outliers.sum(), 3))
    return src, dst, T


def test_a_threshold_too_tight_for_the_noise_is_widened_by_the_data_and_the_noise_model_shapes_it():
    src, dst, T = noisy_correspondences(np.random.default_rng(0))
    fixed = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=0.004, max_threshold_scale=1.0))
    widened = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=0.004))
    assert fixed.ok and fixed.inlier_ratio < 0.5  # only the near points fit within 4 mm
    assert widened.ok and widened.threshold_scale > 2 and widened.inlier_ratio > fixed.inlier_ratio
    align = FrameAlign(FrameAlignConfig(noise=DepthNoise(0.0, 0.002)))
    thresholds = align.config.inlier_thresholds(src[:, 2], dst[:, 2], 0.004)
    fit = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=0.004), thresholds**-2, thresholds)
    assert fit.ok and fit.inlier_ratio > 0.7
    rotation, translation = se3.relative_error(fit.T_dst_src, T)
    assert np.rad2deg(rotation) < 0.3 and translation < 0.005


def step_depth() -> np.ndarray:
    """A wall at 1.5 m with a box face at 1.0 m in front of it (columns 60-99, rows 40-79)."""
    depth = np.full((120, 160), 1.5, np.float32)
    depth[40:80, 60:100] = 1.0
    return depth


def test_live_points_at_depth_edges_and_beside_holes_are_left_out_but_not_those_in_sensor_noise():
    noise = DepthNoise()
    depth = step_depth() + np.random.default_rng(1).normal(size=(120, 160)).astype(np.float32) * 0.002
    depth[10:14, 10:14] = 0.0
    frame = RGBDFrame(np.zeros((120, 160, 3), np.uint8), depth, CAMERA)
    v, u = np.mgrid[4:116, 4:156].reshape(2, -1)

    def max_jump_m(z: np.ndarray) -> np.ndarray:
        return np.maximum(0.01, 6.0 * noise.sigma_m(z))

    _, _, kept = live_surface(frame, u, v, 2)
    _, _, away_from_edges = live_surface(frame, u, v, 2, max_jump_m)
    usable = np.zeros((120, 160), bool)
    usable[v[away_from_edges], u[away_from_edges]] = True
    assert not usable[40:80, 58:62].any() and not usable[40:80, 98:102].any() and not usable[38:42, 60:100].any()
    assert not usable[8:16, 10:14].any()  # the hole and the two pixels beside it
    assert kept[(v == 60) & (u == 59)].all()  # without the jump limit, a normal across the edge is kept
    interior = np.ones_like(usable)
    interior[36:84, 56:104] = False
    interior[6:18, 6:18] = False
    interior[:4], interior[116:], interior[:, :4], interior[:, 156:] = False, False, False, False
    assert usable[interior].mean() > 0.998


def surface_frame(wavy: bool) -> RGBDFrame:
    """A live depth map of a surface 1.2 m away, wavy in both image directions (or flat)."""
    v, u = np.mgrid[0:120, 0:160].astype(np.float32)
    depth = np.full(u.shape, 1.2, np.float32)
    if wavy:
        depth += 0.08 * np.sin(u / 9.0) + 0.08 * np.cos(v / 7.0)
    return RGBDFrame(np.zeros((120, 160, 3), np.uint8), depth.astype(np.float32), CAMERA)


def demo_points_of(live: RGBDFrame, T_live_demo: np.ndarray) -> np.ndarray:
    """Points of the live surface (away from the border) expressed in a demo camera at T_live_demo."""
    v, u = np.mgrid[10:110:4, 10:150:4].reshape(2, -1)
    points_live = live.camera.unproject(u, v, live.depth[v, u])
    return se3.transform_points(se3.invert(T_live_demo), points_live)


def test_refinement_on_depth_pulls_a_perturbed_fit_onto_a_constraining_surface():
    live = surface_frame(wavy=True)
    T_live_demo = se3.from_rotvec([0.03, -0.02, 0.05], [0.02, 0.01, -0.03])
    start = se3.from_rotvec([0.0, 0.01, -0.01], [0.006, -0.004, 0.005]) @ T_live_demo
    refined = refine_on_depth(demo_points_of(live, T_live_demo), live, start, lambda a, b: np.full(len(a), 0.01))
    assert refined.T_live_demo is not None, refined.reason
    rotation, translation = se3.relative_error(refined.T_live_demo, T_live_demo)
    assert np.rad2deg(rotation) < 0.1 and translation < 0.001
    assert refined.constrained


def test_refinement_on_a_plane_corrects_only_the_motions_the_plane_constrains():
    live = surface_frame(wavy=False)
    T_live_demo = se3.from_rotvec([0.0, 0.0, 0.05], [0.02, 0.01, 0.0])
    start = se3.make_transform(translation=[0.005, 0.0, 0.008]) @ T_live_demo  # along the plane and off it
    refined = refine_on_depth(demo_points_of(live, T_live_demo), live, start, lambda a, b: np.full(len(a), 0.02))
    assert refined.T_live_demo is not None, refined.reason
    remaining = refined.T_live_demo @ se3.invert(T_live_demo)
    np.testing.assert_allclose(remaining[:3, 3], [0.005, 0.0, 0.0], atol=5e-4)  # the slide is kept, the offset gone
    assert not refined.constrained


def noisy(frame: RGBDFrame, sigma_m: float) -> RGBDFrame:
    noise = np.random.default_rng(3).normal(size=frame.depth.shape).astype(np.float32) * sigma_m
    return RGBDFrame(frame.rgb, frame.depth + noise, CAMERA)


def test_on_a_noisy_plane_the_normals_scatter_does_not_count_as_constraining_the_slide():
    clean = surface_frame(wavy=False)
    T_live_demo = se3.from_rotvec([0.0, 0.0, 0.05], [0.02, 0.01, 0.0])
    start = se3.make_transform(translation=[0.005, 0.0, 0.008]) @ T_live_demo
    refined = refine_on_depth(
        demo_points_of(clean, T_live_demo), noisy(clean, 0.004), start, lambda a, b: np.full(len(a), 0.012)
    )
    assert refined.T_live_demo is not None, refined.reason
    assert not refined.constrained  # the depth alone does not measure the slide
    remaining = refined.T_live_demo @ se3.invert(T_live_demo)
    assert abs(remaining[2, 3]) < 1e-3  # the offset off the plane is gone
    assert remaining[0, 3] > 0.003  # the noise moves the slide a little, the depth does not measure it


def test_a_noisy_surface_whose_shape_constrains_every_motion_still_does():
    clean = surface_frame(wavy=True)
    T_live_demo = se3.from_rotvec([0.03, -0.02, 0.05], [0.02, 0.01, -0.03])
    start = se3.from_rotvec([0.0, 0.01, -0.01], [0.006, -0.004, 0.005]) @ T_live_demo
    refined = refine_on_depth(
        demo_points_of(clean, T_live_demo), noisy(clean, 0.004), start, lambda a, b: np.full(len(a), 0.012)
    )
    assert refined.T_live_demo is not None and refined.constrained
    rotation, translation = se3.relative_error(refined.T_live_demo, T_live_demo)
    start_rotation, start_translation = se3.relative_error(start, T_live_demo)
    assert rotation < start_rotation / 4 and translation < start_translation / 3


def test_a_caller_that_needs_every_motion_constrained_is_declined_at_the_first_step_on_a_plane():
    plane, wavy = surface_frame(wavy=False), surface_frame(wavy=True)
    T_live_demo = se3.from_rotvec([0.0, 0.0, 0.05], [0.02, 0.01, 0.0])
    start = se3.make_transform(translation=[0.005, 0.0, 0.008]) @ T_live_demo
    thresholds = lambda a, b: np.full(len(a), 0.02)  # noqa: E731
    declined = refine_on_depth(demo_points_of(plane, T_live_demo), plane, start, thresholds, require_constrained=True)
    assert declined.T_live_demo is None and not declined.disagrees and not declined.constrained
    assert "does not constrain" in declined.reason
    refined = refine_on_depth(demo_points_of(wavy, T_live_demo), wavy, start, thresholds, require_constrained=True)
    assert refined.T_live_demo is not None and refined.constrained


def test_a_fit_far_from_the_live_surface_disagrees_with_it():
    live = surface_frame(wavy=True)
    T_live_demo = se3.from_rotvec([0.03, -0.02, 0.05], [0.02, 0.01, -0.03])
    wrong = se3.make_transform(translation=[0.0, 0.0, 0.3]) @ T_live_demo
    refined = refine_on_depth(demo_points_of(live, T_live_demo), live, wrong, lambda a, b: np.full(len(a), 0.01))
    assert refined.T_live_demo is None and refined.disagrees


def test_normals_on_the_averaged_surface_scatter_less_on_noisy_depth():
    clean = surface_frame(wavy=False)
    live = noisy(clean, 0.004)
    v, u = np.mgrid[10:110:4, 10:150:4].reshape(2, -1)
    _, raw_normals, raw_ok = live_surface(live, u, v, 2)
    _, mean_normals, mean_ok = live_surface(live, u, v, 2, depth_at=WindowMeanDepth(live.depth, 2).at)
    tilt = lambda normals: np.degrees(np.arccos(np.abs(normals[:, 2])))  # noqa: E731  (the plane faces the camera)
    assert np.median(tilt(mean_normals[mean_ok])) < np.median(tilt(raw_normals[raw_ok])) / 2
