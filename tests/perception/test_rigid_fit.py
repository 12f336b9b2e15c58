import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from fcbt.perception import se3
from fcbt.perception.rigid_fit import FitStatus, RansacConfig, fit_rigid, kabsch_batch, ransac_rigid


def random_transform(rng, max_angle=np.pi, max_translation=0.3) -> np.ndarray:
    axis = rng.normal(size=3)
    return se3.from_rotvec(
        axis / np.linalg.norm(axis) * rng.uniform(0, max_angle), rng.uniform(-1, 1, 3) * max_translation
    )


def test_exact_fit_recovers_an_analytic_transform():
    src = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    T = se3.from_rotvec([0, 0, np.pi / 2], [1, 2, 3])
    fit = fit_rigid(src, se3.transform_points(T, src))
    assert fit.ok and fit.rms_m < 1e-12
    np.testing.assert_allclose(fit.T_dst_src, T, atol=1e-12)


def test_fit_never_returns_a_reflection():
    rng = np.random.default_rng(0)
    src = rng.normal(size=(50, 3))
    mirrored = src * [1, 1, -1]
    fit = fit_rigid(src, mirrored)
    assert fit.ok
    assert np.isclose(np.linalg.det(fit.T_dst_src[:3, :3]), 1.0)
    assert fit.rms_m > 0.1


def test_weights_pull_the_fit_towards_heavy_points():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(40, 3))
    T = se3.from_rotvec([0.2, 0.1, -0.3], [0.1, 0, 0])
    dst = se3.transform_points(T, src)
    dst[:10] += 0.5
    weights = np.ones(40)
    weights[:10] = 1e-9
    fit = fit_rigid(src, dst, weights=weights)
    assert se3.relative_error(fit.T_dst_src, T)[0] < 1e-6


def test_umeyama_scale():
    rng = np.random.default_rng(2)
    src = rng.normal(size=(1, 30, 3))
    R, t, scale = kabsch_batch(src, 2.5 * src + 1.0, with_scale=True)
    np.testing.assert_allclose(R[0], np.eye(3), atol=1e-9)
    np.testing.assert_allclose(scale, [2.5])
    np.testing.assert_allclose(t[0], [1, 1, 1], atol=1e-9)


@pytest.mark.parametrize("fitter", [fit_rigid, ransac_rigid])
def test_degenerate_inputs_say_no_fit_and_why(fitter):
    rng = np.random.default_rng(3)
    few = rng.normal(size=(2, 3))
    result = fitter(few, few)
    assert result.status is FitStatus.TOO_FEW_POINTS and result.T_dst_src is None and "valid" in result.reason

    line = np.outer(np.linspace(0, 1, 100), [1.0, 2.0, 0.5])
    result = fitter(line, line + 0.1)
    assert result.status is FitStatus.DEGENERATE and result.T_dst_src is None and "collinear" in result.reason

    nan_points = np.full((100, 3), np.nan)
    result = fitter(nan_points, nan_points)
    assert result.status is FitStatus.TOO_FEW_POINTS and not result.ok

    zeros = np.zeros((100, 3))
    result = fitter(zeros, zeros)
    assert result.status is FitStatus.DEGENERATE and not result.ok


def test_nan_rows_are_dropped_not_propagated():
    rng = np.random.default_rng(4)
    src = rng.normal(size=(100, 3)) * 0.1
    T = random_transform(rng)
    dst = se3.transform_points(T, src)
    dst[::7] = np.nan
    fit = ransac_rigid(src, dst)
    assert fit.ok and not fit.inliers[::7].any()
    assert se3.relative_error(fit.T_dst_src, T)[0] < 1e-9


def test_shape_mismatch_is_a_clear_error():
    with pytest.raises(ValueError, match="Nx3"):
        fit_rigid(np.zeros((10, 2)), np.zeros((10, 2)))
    with pytest.raises(ValueError, match="same shape"):
        ransac_rigid(np.zeros((10, 3)), np.zeros((11, 3)))


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), outlier_share=st.floats(0.0, 0.45), noise_mm=st.floats(0.0, 1.0))
@example(seed=1463, outlier_share=0.4375, noise_mm=0.0)  # a per-point draw made 201 of its 400 points outliers
def test_ransac_recovers_the_transform_despite_outliers(seed, outlier_share, noise_mm):
    rng = np.random.default_rng(seed)
    n = 400
    src = rng.uniform(-0.05, 0.05, (n, 3)) + [0, 0, 0.4]
    T = random_transform(rng)
    dst = se3.transform_points(T, src) + rng.normal(0, noise_mm * 1e-3, (n, 3))
    outliers = np.zeros(n, dtype=bool)
    outliers[rng.permutation(n)[: round(outlier_share * n)]] = True  # the share exactly
    dst[outliers] += rng.uniform(-0.1, 0.1, (outliers.sum(), 3)) + 0.02
    fit = ransac_rigid(src, dst, RansacConfig(seed=seed % 1000))
    assert fit.ok, fit.reason
    rotation_error, translation_error = se3.relative_error(fit.T_dst_src, T)
    assert rotation_error < np.deg2rad(0.5) and translation_error < 0.002
    assert fit.inliers[~outliers].mean() > 0.9


def test_ransac_reports_no_consensus_on_unrelated_points():
    rng = np.random.default_rng(5)
    src, dst = rng.uniform(-0.1, 0.1, (300, 3)), rng.uniform(-0.1, 0.1, (300, 3))
    fit = ransac_rigid(src, dst)
    assert fit.status is FitStatus.NO_CONSENSUS and fit.T_dst_src is None and "inliers" in fit.reason


def test_ransac_is_reproducible_for_a_seed():
    rng = np.random.default_rng(6)
    src = rng.normal(size=(200, 3)) * 0.1
    dst = se3.transform_points(random_transform(rng), src)
    dst[:80] = rng.normal(size=(80, 3))
    first, second = ransac_rigid(src, dst), ransac_rigid(src, dst)
    np.testing.assert_array_equal(first.T_dst_src, second.T_dst_src)
    np.testing.assert_array_equal(first.inliers, second.inliers)


def test_ransac_adapts_its_iteration_count():
    rng = np.random.default_rng(7)
    src = rng.normal(size=(500, 3)) * 0.1
    T = random_transform(rng)
    clean = ransac_rigid(src, se3.transform_points(T, src), RansacConfig(batch_size=16, max_iterations=4096))
    dirty_dst = se3.transform_points(T, src)
    dirty_dst[:250] = rng.normal(size=(250, 3))
    dirty = ransac_rigid(src, dirty_dst, RansacConfig(batch_size=16, max_iterations=4096))
    assert clean.ok and dirty.ok
    assert clean.iterations == 16
    assert dirty.iterations > clean.iterations


def test_bad_ransac_config_is_rejected():
    with pytest.raises(ValueError, match="sample_size"):
        RansacConfig(sample_size=2)
    with pytest.raises(ValueError, match="confidence"):
        RansacConfig(confidence=1.0)
