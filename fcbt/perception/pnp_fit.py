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


def _squared_error_px(T_live_demo: np.ndarray, points: np.ndarray, pixels: np.ndarray, camera: CameraModel) -> float:
    """The sum of squared reprojection errors (pixels^2; infinite when a point falls behind the camera)."""
    error = np.linalg.norm(_reprojection_px(T_live_demo, points, camera) - pixels, axis=1)
    return float((error**2).sum()) if np.all(np.isfinite(error)) else math.inf


def _least_error_pose(
    T_live_demo: np.ndarray, points: np.ndarray, pixels: np.ndarray, camera: CameraModel
) -> np.ndarray:
    """The pose of least reprojection error among the fit, the demo's own view and the two poses a planar
    object's matches allow (IPPE), each refined on the inliers: a flat patch's matches have two minima, its
    tilt either way, and the refinement keeps whichever it starts in."""
    K = np.asarray(camera.K, dtype=np.float64)
    found, rvecs, tvecs, _ = cv2.solvePnPGeneric(points, pixels, K, None, flags=cv2.SOLVEPNP_IPPE)
    candidates = [T_live_demo, _refined(points, pixels, K, np.zeros((3, 1)), np.zeros((3, 1)))]
    for rvec, tvec in zip(rvecs if found else (), tvecs if found else (), strict=True):
        candidates.append(_refined(points, pixels, K, rvec, tvec))
    errors = [_squared_error_px(T, points, pixels, camera) for T in candidates]
    return candidates[int(np.argmin(errors))]


def pose_sigmas(
    T_live_demo: np.ndarray, points: np.ndarray, pixels: np.ndarray, camera: CameraModel, variance_px2: float
) -> tuple[float, float]:
    """The largest standard deviations of a pose fitted to matches with that reprojection noise: of its
    rotation (radians) and of the translation of the points' centre (metres)."""
    moved = se3.transform_points(T_live_demo, points)
    x, y, z = moved.T
    zeros = np.zeros_like(z)
    jacobians = []
    for derivative in (
        np.stack([camera.fx / z, zeros, -camera.fx * x / z**2], axis=1),
        np.stack([zeros, camera.fy / z, -camera.fy * y / z**2], axis=1),
    ):
        jacobians.append(np.concatenate([np.cross(moved, derivative), derivative], axis=1))
    jacobian = np.concatenate(jacobians)
    covariance = variance_px2 * np.linalg.pinv(jacobian.T @ jacobian)
    cx, cy, cz = moved.mean(axis=0)
    centre_motion = np.array(
        [[0.0, cz, -cy, 1.0, 0.0, 0.0], [-cz, 0.0, cx, 0.0, 1.0, 0.0], [cy, -cx, 0.0, 0.0, 0.0, 1.0]]
    )
    rotation = np.linalg.eigvalsh(covariance[:3, :3])[-1]
    centre = np.linalg.eigvalsh(centre_motion @ covariance @ centre_motion.T)[-1]
    return float(np.sqrt(max(rotation, 0.0))), float(np.sqrt(max(centre, 0.0)))


def pnp_fit(
    points_demo: np.ndarray,
    live_uv: np.ndarray,
    camera: CameraModel,
    config: RansacConfig,
    threshold_px: float,
    max_rotation_sigma_deg: float,
) -> RigidFit:
    """Robust ``T_live_demo`` (as ``RigidFit.T_dst_src``) from demo points (demo camera frame, Nx3) and the live
    pixels they were matched to (Nx2); ``threshold_px``: the matches' base inlier threshold, which the data may
    widen up to ``config.max_threshold_scale`` times; ``max_rotation_sigma_deg``: a pose that one coherent
    shift of every inlier by their RMS reprojection error would turn by more than this is degenerate (flow
    errors are correlated over an object, so they do not average out as independent noise would). ``rms_m``
    holds the inliers' RMS reprojection error in pixels."""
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
    if n_inliers >= config.min_points:
        T = _least_error_pose(T, points_ok[inliers], pixels_ok[inliers], camera)
        consensus, inliers, residuals = _consensus_px(T, points_ok, pixels_ok, camera, limit, config)
        n_inliers = int(inliers.sum())
    if n_inliers < config.min_points or not consensus.significant(config.max_false_alarms):
        reason = (
            f"best pose has {n_inliers} inliers of {len(index)} within {consensus.scale * threshold_px:.1f} px, "
            f"need {config.min_points} and a consensus chance would give less than {config.max_false_alarms:g} times"
        )
        return _no_fit(FitStatus.NO_CONSENSUS, reason, n, consensus.scale, consensus.log10_nfa)
    variance_px2 = float((residuals[inliers] ** 2).sum()) / max(2 * n_inliers - 6, 1)
    sigma_rad = pose_sigmas(T, points_ok[inliers], pixels_ok[inliers], camera, variance_px2)[0]
    coherent_deg = float(np.rad2deg(sigma_rad) * np.sqrt(2 * n_inliers))
    if coherent_deg > max_rotation_sigma_deg:
        reason = (
            f"the matches do not pin the pose: one shift of them all by their RMS error would turn it by "
            f"{coherent_deg:.1f} deg > {max_rotation_sigma_deg:g} (a small or flat patch trades its tilt "
            "against its translation)"
        )
        return _no_fit(FitStatus.DEGENERATE, reason, n, consensus.scale, consensus.log10_nfa)
    inlier_mask = np.zeros(n, dtype=bool)
    inlier_mask[index[inliers]] = True
    rms_px = float(np.sqrt(np.mean(residuals[inliers] ** 2)))
    return RigidFit(
        FitStatus.OK, "", T, inlier_mask, rms_px, n, config.max_iterations, consensus.scale, consensus.log10_nfa
    )
