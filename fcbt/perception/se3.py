"""SE(3) helpers on 4x4 homogeneous matrices.

Convention: ``T_a_b`` maps points expressed in frame b into frame a, and transforms compose left to
right (``T_a_c = T_a_b @ T_b_c``). Quaternions are xyzw (scipy's order); angles are radians.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation


def make_transform(rotation: np.ndarray | None = None, translation: np.ndarray | None = None) -> np.ndarray:
    """A 4x4 transform from a 3x3 rotation matrix and a 3-vector translation (defaults: identity, zero)."""
    T = np.eye(4)
    if rotation is not None:
        T[:3, :3] = rotation
    if translation is not None:
        T[:3, 3] = translation
    return T


def from_rotvec(rotvec: np.ndarray, translation: np.ndarray | None = None) -> np.ndarray:
    """A 4x4 transform from an axis-angle vector (radians) and a translation."""
    return make_transform(Rotation.from_rotvec(np.asarray(rotvec, float)).as_matrix(), translation)


def from_quat_xyzw(quat_xyzw: np.ndarray, translation: np.ndarray | None = None) -> np.ndarray:
    """A 4x4 transform from an xyzw quaternion and a translation."""
    return make_transform(Rotation.from_quat(np.asarray(quat_xyzw, float)).as_matrix(), translation)


def to_quat_xyzw(T: np.ndarray) -> np.ndarray:
    """The rotation of a 4x4 transform as an xyzw quaternion."""
    return Rotation.from_matrix(T[:3, :3]).as_quat()


def invert(T: np.ndarray) -> np.ndarray:
    """The inverse of a rigid 4x4 transform (``T_b_a`` from ``T_a_b``)."""
    R = T[:3, :3]
    inverse = np.eye(4)
    inverse[:3, :3] = R.T
    inverse[:3, 3] = -R.T @ T[:3, 3]
    return inverse


def transform_points(T_a_b: np.ndarray, points_b: np.ndarray) -> np.ndarray:
    """Map Nx3 points from frame b into frame a."""
    return points_b @ T_a_b[:3, :3].T + T_a_b[:3, 3]


def rotation_angle(T: np.ndarray) -> float:
    """The rotation magnitude of a transform in radians, in [0, pi] (accurate for tiny angles too)."""
    R = T[:3, :3]
    sin_angle = np.linalg.norm([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]]) / 2.0
    cos_angle = (np.trace(R) - 1.0) / 2.0
    return float(np.arctan2(sin_angle, cos_angle))


def translation_norm(T: np.ndarray) -> float:
    """The length of a transform's translation in metres."""
    return float(np.linalg.norm(T[:3, 3]))


def relative_error(T_estimate: np.ndarray, T_truth: np.ndarray) -> tuple[float, float]:
    """Rotation (rad) and translation (m) magnitudes of ``inv(T_truth) @ T_estimate``."""
    T_error = invert(T_truth) @ T_estimate
    return rotation_angle(T_error), translation_norm(T_error)


def is_rigid(T: np.ndarray, atol: float = 1e-6) -> bool:
    """Whether a 4x4 matrix is finite, has an orthonormal right-handed rotation and a [0 0 0 1] last row."""
    if T.shape != (4, 4) or not np.all(np.isfinite(T)):
        return False
    R = T[:3, :3]
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(
            np.allclose(R.T @ R, np.eye(3), atol=atol)
            and np.isclose(np.linalg.det(R), 1.0, atol=atol)
            and np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=atol)
        )


def rotvec_of(T: np.ndarray) -> np.ndarray:
    """The rotation of a transform as a rotation vector (radians)."""
    return Rotation.from_matrix(T[:3, :3]).as_rotvec()


def scale_transform(T: np.ndarray, gain: float) -> np.ndarray:
    """The fraction ``gain`` of a transform: its rotation vector and translation both scaled."""
    rotvec = Rotation.from_matrix(T[:3, :3]).as_rotvec()
    return from_rotvec(rotvec * gain, T[:3, 3] * gain)


def clip_transform(T: np.ndarray, max_translation_m: float, max_rotation_rad: float) -> tuple[np.ndarray, bool]:
    """A transform shortened so that its translation and rotation stay within limits, and whether it was."""
    rotvec = Rotation.from_matrix(T[:3, :3]).as_rotvec()
    translation = T[:3, 3].copy()
    angle, length = float(np.linalg.norm(rotvec)), float(np.linalg.norm(translation))
    clipped = False
    if angle > max_rotation_rad:
        rotvec *= max_rotation_rad / angle
        clipped = True
    if length > max_translation_m:
        translation *= max_translation_m / length
        clipped = True
    return from_rotvec(rotvec, translation), clipped
