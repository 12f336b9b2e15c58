import numpy as np
import pytest

from fcbt.perception.window_depth import WindowMeanDepth


def averaged_map(depth: np.ndarray, radius_px: int, max_jump_m=None) -> np.ndarray:
    v, u = np.mgrid[0 : depth.shape[0], 0 : depth.shape[1]]
    return WindowMeanDepth(depth, radius_px, max_jump_m).at(u, v)


def test_the_surface_the_normals_are_taken_on_averages_noise_but_not_across_a_depth_step():
    rng = np.random.default_rng(3)
    depth = np.full((120, 160), 1.0, np.float32)
    depth[:, 80:] = 1.3  # a step of 30 cm between two planes
    noisy_depth = (depth + rng.normal(0.0, 0.004, depth.shape)).astype(np.float32)
    noisy_depth[10:14, 10:14] = 0.0  # a hole stays a hole
    jump = lambda z: np.full(np.shape(z), 0.05)  # noqa: E731
    mean = averaged_map(noisy_depth, 2, jump)
    assert (mean[10:14, 10:14] == 0).all()
    inside = np.s_[20:100, 20:70]
    assert np.std(mean[inside] - depth[inside]) < np.std(noisy_depth[inside] - depth[inside]) / 3
    np.testing.assert_array_equal(mean[:, 78:82], noisy_depth[:, 78:82])  # beside the step: the own depth
    assert np.abs(averaged_map(noisy_depth, 2)[:, 79] - 1.0).max() > 0.05  # without the limit it is blended


def test_the_window_mean_is_the_mean_of_the_valid_depths_in_the_window_clipped_at_the_border():
    rng = np.random.default_rng(4)
    depth = rng.uniform(0.5, 0.6, (17, 23)).astype(np.float32)
    depth[rng.random(depth.shape) < 0.3] = 0.0
    depth[2, 3] = np.nan  # not a depth: counts as invalid
    mean = averaged_map(depth, 2)
    for v in range(depth.shape[0]):
        for u in range(depth.shape[1]):
            window = depth[max(v - 2, 0) : v + 3, max(u - 2, 0) : u + 3]
            valid = window[window > 0]
            expected = valid.mean() if depth[v, u] > 0 else 0.0
            assert mean[v, u] == pytest.approx(expected, abs=1e-6), (u, v)
