"""A rigid fit that weighs each correspondence's error along and across the live camera's ray apart.

A flow correspondence lifted with two depth maps is precise across the ray (the flow's pixel error times
the depth over the focal length) and imprecise along it (the depth noise of two depth maps, and any
colour-to-depth misregistration of the camera): on a noisy camera the two differ by one or two orders of
magnitude. An isotropic least-squares fit (Kabsch) lets the depth noise decide the motions that image
positions alone pin, worst the rotation and sideways translation that a distant scene confuses; weighting
the two parts by their own scales recovers them from the image's parallax. Both scales are estimated
from the inliers' own residuals (across the ray as an angle, along it relative to the depth-noise model's
shape), so no camera number enters, and a Cauchy weight keeps the remaining outliers from pulling.
"""

from __future__ import annotations

import numpy as np

from fcbt.perception import se3

GAUSS_NEWTON_STEPS = 4
CAUCHY_SCALE = 2.5
"""Whitened residual (in standard deviations) at which a correspondence's weight halves."""
RAYLEIGH_MEDIAN = 1.1774
"""Median of the norm of a 2D standard normal: the across-ray residual's median over its per-axis sigma."""
NORMAL_MEDIAN = 0.6745
"""Median of the absolute value of a standard normal."""


def _skew(vector: np.ndarray) -> np.ndarray:
    """The cross-product matrix [v]x of one vector."""
    x, y, z = vector
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _normal_equations(
    predicted: np.ndarray, residual: np.ndarray, ray: np.ndarray, across_weight: np.ndarray, along_extra: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The Gauss-Newton normal matrix (6x6) and gradient of residuals weighted by ``a I + e r r^T`` (``a``:
    ``across_weight``, ``e``: ``along_extra``, ``r``: the ray), for the motion (rotation, translation)
    whose Jacobian at a predicted point p is ``[-[p]x | I]``, summed in closed form over the points."""
    a, e = across_weight, along_extra
    p_cross_r = np.cross(predicted, ray)
    weighted_residual = a[:, None] * residual + (e * (residual * ray).sum(axis=1))[:, None] * ray
    squared_norms = (predicted**2).sum(axis=1)
    H_rr = (a * squared_norms).sum() * np.eye(3) - (a[:, None] * predicted).T @ predicted
    H_rr += (e[:, None] * p_cross_r).T @ p_cross_r
    H_rt = _skew((a[:, None] * predicted).sum(axis=0)) + (e[:, None] * p_cross_r).T @ ray
    H_tt = a.sum() * np.eye(3) + (e[:, None] * ray).T @ ray
    H = np.block([[H_rr, H_rt], [H_rt.T, H_tt]])
    g = np.concatenate([np.cross(predicted, weighted_residual).sum(axis=0), weighted_residual.sum(axis=0)])
    return H, g


def ray_weighted_fit(src: np.ndarray, dst: np.ndarray, T_dst_src: np.ndarray, axial_shape_m: np.ndarray) -> np.ndarray:
    """``T_dst_src`` refined on inlier correspondences (``dst`` in the camera frame whose rays are weighed),
    each residual split along and across the ray to ``dst``; ``axial_shape_m``: the depth-noise model's
    axial sigma of each correspondence, whose shape (not scale) the along-ray part follows."""
    T = np.asarray(T_dst_src, float)
    if len(src) < 6:
        return T
    depth = np.maximum(np.linalg.norm(dst, axis=1), 1e-6)
    ray = dst / depth[:, None]
    for _ in range(GAUSS_NEWTON_STEPS):
        predicted = se3.transform_points(T, src)
        residual = predicted - dst
        along = (residual * ray).sum(axis=1)
        across = residual - along[:, None] * ray
        across_norm = np.linalg.norm(across, axis=1)
        sigma_axial = max(np.median(np.abs(along) / axial_shape_m) / NORMAL_MEDIAN, 1e-9) * axial_shape_m
        sigma_lateral = max(np.median(across_norm / depth) / RAYLEIGH_MEDIAN, 1e-12) * depth
        whitened_sq = (along / sigma_axial) ** 2 + (across_norm / sigma_lateral) ** 2
        robust = 1.0 / (1.0 + whitened_sq / CAUCHY_SCALE**2)
        lateral_weight = robust / sigma_lateral**2
        axial_extra = robust / sigma_axial**2 - lateral_weight
        H, g = _normal_equations(predicted, residual, ray, lateral_weight, axial_extra)
        try:
            delta = -np.linalg.solve(H, g)
        except np.linalg.LinAlgError:
            return T
        T = se3.from_rotvec(delta[:3], delta[3:]) @ T
        if np.abs(delta).max() < 1e-7:
            break
    return T
