"""A rigid fit from demo 3D points to live image positions alone (perspective-n-point), for views without live depth.

Inside a depth camera's minimum range (a wrist camera's last centimetres above an object) the live frame has
colour but no depth. The demo frame still has its depth, so each demo-mask pixel lifted to 3D in the demo
camera, paired with the live pixel its flow lands on, constrains ``T_live_demo`` through the live camera's
projection. The fit is robust (RANSAC over minimal samples, then a Levenberg-Marquardt refinement of the
reprojection error on the inliers), and whether its consensus is real, and at which pixel threshold, is
decided as for the 3D fit (consensus.py): from how densely unrelated live positions lie around the predictions.
"""

from __future__ import annotations

import math

import cv2
import numpy as np

from fcbt.perception import se3
from fcbt.perception.camera import CameraModel
from fcbt.perception.consensus import Consensus, chance_residuals, most_significant
from fcbt.perception.rigid_fit import FitStatus, RansacConfig, RigidFit, second_spread

HYPOTHESIS_SCALE = 4.0
"""RANSAC ranks its hypotheses at this many times the base pixel threshold (the widest the 3D fit scores at)."""


def _no_fit(status: FitStatus, reason: str, n: int, scale: float = 1.0, log10_nfa: float = math.nan) -> RigidFit:
    return RigidFit(status, reason, None, np.zeros(n, dtype=bool), math.inf, n, 0, scale, log10_nfa)


def _reprojection_px(T_live_demo: np.ndarray, points_demo: np.ndarray, camera: CameraModel) -> np.ndarray:
    """Where the demo points land in the live image under a transform (Nx2; NaN behind the camera)."""
    u, v = camera.project(se3.transform_points(T_live_demo, points_demo))
    return np.stack([u, v], axis=1)


def _refined(points: np.ndarray, pixels: np.ndarray, K: np.ndarray, rvec: np.ndarray, tvec: np.ndarray) -> np.ndarray:
    """The pose refined on the reprojection error of the given correspondences, as ``T_live_demo``."""
    rvec, tvec = cv2.solvePnPRefineLM(points, pixels, K, None, rvec.copy(), tvec.copy())
    return se3.from_rotvec(rvec.ravel(), tvec.ravel())


def _consensus_px(
    T_live_demo: np.ndarray,
    points: np.ndarray,
    pixels: np.ndarray,
    camera: CameraModel,
    limit_px: np.ndarray,
    config: RansacConfig,
) -> tuple[Consensus, np.ndarray, np.ndarray]:
    """A pose's most significant consensus (consensus.py, on reprojection errors over ``limit_px``), its inlier
    mask and every correspondence's reprojection error in pixels (infinite behind the camera)."""
    predicted = _reprojection_px(T_live_demo, points, camera)
    visible = np.all(np.isfinite(predicted), axis=1)
    predicted = np.where(visible[:, None], predicted, 0.0)
    residuals = np.where(visible, np.linalg.norm(predicted - pixels, axis=1), np.inf)
    chance = chance_residuals(predicted, pixels, limit_px, np.random.default_rng(config.seed + 1))
    consensus = most_significant(residuals / limit_px, chance, config.sample_size, config.max_threshold_scale)
    return consensus, residuals / limit_px < consensus.scale, residuals


def pnp_fit(
    points_demo: np.ndarray,
    live_uv: np.ndarray,
    camera: CameraModel,
    config: RansacConfig,
    threshold_px: float,
) -> RigidFit:
    """Robust ``T_live_demo`` (as ``RigidFit.T_dst_src``) from demo points (demo camera frame, Nx3) and the live
    pixels they were matched to (Nx2); ``threshold_px``: the matches' base inlier threshold, which the data may
    widen up to ``config.max_threshold_scale`` times. ``rms_m`` holds the inliers' RMS reprojection error in
    pixels."""
    points = np.ascontiguousarray(points_demo, dtype=np.float64)
    pixels = np.ascontiguousarray(live_uv, dtype=np.float64)
    n = len(points)
    finite = np.all(np.isfinite(points), axis=1) & np.all(np.isfinite(pixels), axis=1)
    index = np.flatnonzero(finite)
    if len(index) < config.min_points:
        return _no_fit(FitStatus.TOO_FEW_POINTS, f"{len(index)} valid correspondences, need {config.min_points}", n)
    points_ok, pixels_ok = points[index], pixels[index]
    spread = second_spread(points_ok)
    if spread < config.min_spread_m:
        return _no_fit(FitStatus.DEGENERATE, f"points are collinear (second spread {spread * 1e3:.2f} mm)", n)
    K = np.asarray(camera.K, dtype=np.float64)
    found, rvec, tvec, ransac_inliers = cv2.solvePnPRansac(
        points_ok,
        pixels_ok,
        K,
        None,
        iterationsCount=config.max_iterations,
        reprojectionError=HYPOTHESIS_SCALE * threshold_px,
        confidence=config.confidence,
        flags=cv2.SOLVEPNP_EPNP,
    )
    if not found or ransac_inliers is None or len(ransac_inliers) < 6:
        return _no_fit(FitStatus.NO_CONSENSUS, "no pose explains the matches", n)
    chosen = ransac_inliers.ravel()
    T = _refined(points_ok[chosen], pixels_ok[chosen], K, rvec, tvec)
    limit = np.full(len(index), threshold_px)
    consensus, inliers, residuals = _consensus_px(T, points_ok, pixels_ok, camera, limit, config)
    for _ in range(config.refine_iterations):
        if inliers.sum() < 6:
            break
        rvec, _ = cv2.Rodrigues(T[:3, :3])
        T = _refined(points_ok[inliers], pixels_ok[inliers], K, rvec, T[:3, 3].reshape(3, 1).copy())
        consensus, refined, residuals = _consensus_px(T, points_ok, pixels_ok, camera, limit, config)
        if np.array_equal(refined, inliers):
            break
        inliers = refined
    n_inliers = int(inliers.sum())
    if n_inliers < config.min_points or not consensus.significant(config.max_false_alarms):
        reason = (
            f"best pose has {n_inliers} inliers of {len(index)} within {consensus.scale * threshold_px:.1f} px, "
            f"need {config.min_points} and a consensus chance would give less than {config.max_false_alarms:g} times"
        )
        return _no_fit(FitStatus.NO_CONSENSUS, reason, n, consensus.scale, consensus.log10_nfa)
    inlier_mask = np.zeros(n, dtype=bool)
    inlier_mask[index[inliers]] = True
    rms_px = float(np.sqrt(np.mean(residuals[inliers] ** 2)))
    return RigidFit(
        FitStatus.OK, "", T, inlier_mask, rms_px, n, config.max_iterations, consensus.scale, consensus.log10_nfa
    )
