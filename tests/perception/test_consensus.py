"""The consensus test decides from the correspondences themselves: a small real consensus is accepted, chance is
not, and the inlier threshold follows the data's own noise."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fcbt.perception import se3
from fcbt.perception.consensus import chance_probability, chance_residuals, most_significant
from fcbt.perception.rigid_fit import FitStatus, RansacConfig, ransac_rigid


def scene(rng: np.random.Generator, n: int, agreeing_share: float, noise_m: float):
    """Points on a bumpy 40 x 30 cm surface 0.5 m away, a share of them moved rigidly (with noise), the others
    paired with unrelated points of the same surface."""
    x, y = rng.uniform(-0.2, 0.2, n), rng.uniform(-0.15, 0.15, n)
    src = np.column_stack([x, y, 0.5 + 0.03 * np.sin(12 * x) * np.cos(9 * y)])
    T = se3.from_rotvec([0.05, -0.08, 0.3], [0.04, -0.02, 0.03])
    dst = se3.transform_points(T, src) + rng.normal(0, noise_m, (n, 3))
    agreeing = np.zeros(n, bool)
    agreeing[rng.permutation(n)[: round(agreeing_share * n)]] = True
    dst[~agreeing] = se3.transform_points(T, src[rng.permutation(n)])[~agreeing]
    return src, dst, T, agreeing


# From a quarter of the correspondences: below it, with 800 correspondences of which the rest are random,
# RANSAC's budget of 512 hypotheses misses the consensus or stops refitting it early on about 1 % of draws at
# 15-20 % (measured on 300 seeds), and the property failed in 6 of 40 runs of 25 examples from 15 %.
@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), agreeing_share=st.floats(0.25, 0.5))
def test_a_small_real_consensus_is_accepted_where_no_share_of_points_is_required(seed, agreeing_share):
    rng = np.random.default_rng(seed)
    src, dst, T, agreeing = scene(rng, 800, agreeing_share, 0.0005)
    fit = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=0.002, seed=seed % 1000))
    assert fit.ok, fit.reason
    assert fit.log10_nfa < -10
    rotation, translation = se3.relative_error(fit.T_dst_src, T)
    assert np.rad2deg(rotation) < 0.5 and translation < 0.003
    assert fit.inliers[agreeing].mean() > 0.9 and fit.inliers[~agreeing].mean() < 0.1


def test_correspondences_that_agree_only_by_chance_are_no_consensus():
    rng = np.random.default_rng(3)
    src, dst, _, _ = scene(rng, 600, 0.0, 0.0)
    fit = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=0.002))
    assert fit.status is FitStatus.NO_CONSENSUS and fit.T_dst_src is None
    assert fit.log10_nfa >= 0 and "chance" in fit.reason


@pytest.mark.parametrize("noise_factor", [0.3, 3.0, 6.0])
def test_the_inlier_threshold_follows_the_data_noise_and_never_drops_below_the_given_one(noise_factor):
    threshold = 0.003
    rng = np.random.default_rng(4)
    src, dst, T, agreeing = scene(rng, 800, 0.6, noise_factor * threshold / 3.0)
    fit = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=threshold))
    assert fit.ok, fit.reason
    assert fit.threshold_scale >= 1.0
    if noise_factor > 1:
        assert fit.threshold_scale > 0.5 * noise_factor
    assert fit.inliers[agreeing].mean() > 0.8
    fixed = ransac_rigid(src, dst, RansacConfig(inlier_threshold_m=threshold, max_threshold_scale=1.0))
    assert fixed.threshold_scale == 1.0
    if noise_factor > 3 and fixed.ok:
        assert fixed.inliers[agreeing].mean() < fit.inliers[agreeing].mean()


def test_chance_probability_grows_with_the_threshold_and_is_quadratic_below_the_sample():
    rng = np.random.default_rng(5)
    predicted, observed = rng.uniform(-1, 1, (500, 3)), rng.uniform(-1, 1, (500, 3))
    chance = chance_residuals(predicted, observed, np.ones(500), rng)
    thresholds = np.array([1e-4, 2e-4, 0.05, 0.5, 1.0, 5.0])
    alpha = chance_probability(thresholds, chance)
    assert np.all(np.diff(alpha) >= 0) and alpha[-1] == 1.0
    assert alpha[1] / alpha[0] == pytest.approx(4.0)


def test_most_significant_picks_the_knee_between_agreeing_and_unrelated_residuals():
    rng = np.random.default_rng(6)
    agreeing = np.abs(rng.normal(0, 1.0, 300))
    unrelated = rng.uniform(0, 40, 700)
    chance = np.sort(rng.uniform(0, 40, 4000))
    consensus = most_significant(np.concatenate([agreeing, unrelated]), chance, 3, 8.0)
    assert 1.0 < consensus.scale < 4.0  # the bulk of the agreeing residuals (|N(0, 1)|), few unrelated ones
    assert 250 < consensus.n_inliers < 350
    assert consensus.significant(1.0) and not consensus.significant(10.0 ** (consensus.log10_nfa - 1))
    assert most_significant(unrelated, chance, 3, 8.0).log10_nfa > 0
    assert consensus.significant(math.inf)
