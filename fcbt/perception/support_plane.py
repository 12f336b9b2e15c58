"""The plane objects stand on (a table), fitted to points in the robot base frame, whose z axis points up."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcbt.errors import FcbtError


class NoSupportPlaneError(FcbtError, ValueError):
    """No near-horizontal plane holds enough of the points."""


@dataclass(frozen=True)
class PlaneFitConfig:
    """How the support plane is found: RANSAC ``iterations`` over at most ``max_points`` points, inliers
    within ``inlier_m``, normals at most ``max_tilt_deg`` from the base z axis; of the planes that hold at
    least ``min_share`` of the points (up to ``max_planes`` found in turn), the lowest is the support."""

    max_points: int = 60_000
    iterations: int = 200
    inlier_m: float = 0.004
    max_tilt_deg: float = 20.0
    min_share: float = 0.05
    max_planes: int = 4
    seed: int = 0


@dataclass(frozen=True)
class SupportPlane:
    """``height_m(p) = normal_base . p + offset_m``: metres above the plane (normal points up, unit length);
    ``noise_m``: the robust spread of the inliers' heights (1.4826 MAD), the depth noise at the plane."""

    normal_base: np.ndarray
    offset_m: float
    noise_m: float
    inliers: int

    def height_m(self, points_base: np.ndarray) -> np.ndarray:
        """Heights above the plane of ...x3 base-frame points."""
        return points_base @ self.normal_base + self.offset_m


def _plane_through(triples: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit normals (pointing up) and offsets of the planes through Kx3x3 point triples."""
    normals = np.cross(triples[:, 1] - triples[:, 0], triples[:, 2] - triples[:, 0])
    lengths = np.linalg.norm(normals, axis=1)
    normals = normals / np.where(lengths > 0, lengths, np.inf)[:, None]
    normals *= np.where(normals[:, 2] < 0, -1.0, 1.0)[:, None]
    return normals, -np.einsum("kj,kj->k", normals, triples[:, 0])


def _refined(points: np.ndarray, inliers: np.ndarray) -> tuple[np.ndarray, float]:
    """The least-squares plane of the inliers (normal up)."""
    chosen = points[inliers]
    centre = chosen.mean(axis=0)
    normal = np.linalg.svd(chosen - centre, full_matrices=False)[2][2]
    normal = -normal if normal[2] < 0 else normal
    return normal, float(-normal @ centre)


def _best_plane(
    points: np.ndarray, config: PlaneFitConfig, rng: np.random.Generator
) -> tuple[np.ndarray, float, np.ndarray]:
    """The near-horizontal plane with the most inliers among RANSAC hypotheses, refined, and its inliers."""
    triples = points[rng.integers(0, len(points), size=(config.iterations, 3))]
    normals, offsets = _plane_through(triples)
    level = normals[:, 2] >= np.cos(np.deg2rad(config.max_tilt_deg))
    if not level.any():
        return np.array([0.0, 0.0, 1.0]), 0.0, np.zeros(len(points), bool)
    normals, offsets = normals[level], offsets[level]
    test = points[rng.choice(len(points), size=min(len(points), 4000), replace=False)]
    counts = (np.abs(test @ normals.T + offsets) < config.inlier_m).sum(axis=0)
    best = int(np.argmax(counts))
    inliers = np.abs(points @ normals[best] + offsets[best]) < config.inlier_m
    normal, offset = _refined(points, inliers)
    if normal[2] < np.cos(np.deg2rad(config.max_tilt_deg)):
        return normal, offset, np.zeros(len(points), bool)
    return normal, offset, np.abs(points @ normal + offset) < config.inlier_m


def fit_support_plane(points_base: np.ndarray, config: PlaneFitConfig = PlaneFitConfig()) -> SupportPlane:
    """The lowest near-horizontal plane that holds a good share of the Nx3 base-frame points (a table seen
    past the objects on it, not the top of a large box); ``NoSupportPlaneError`` if there is none."""
    rng = np.random.default_rng(config.seed)
    points = np.asarray(points_base, float)
    if len(points) > config.max_points:
        points = points[rng.choice(len(points), size=config.max_points, replace=False)]
    if len(points) < 3:
        raise NoSupportPlaneError(f"{len(points)} points with depth: too few to find the table")
    remaining = np.ones(len(points), bool)
    found: list[tuple[np.ndarray, float, int]] = []
    for _ in range(config.max_planes):
        if remaining.sum() < max(3, config.min_share * len(points)):
            break
        normal, offset, inliers = _best_plane(points[remaining], config, rng)
        if inliers.sum() < config.min_share * len(points):
            break
        found.append((normal, offset, int(inliers.sum())))
        remaining[np.flatnonzero(remaining)[inliers]] = False
    if not found:
        raise NoSupportPlaneError(
            f"no near-horizontal plane (within {config.max_tilt_deg:g} deg of the base z axis) holds "
            f"{config.min_share:.0%} of the points: is the table in view, and does the base frame's z point up?"
        )
    centre = points.mean(axis=0)
    normal, offset, count = max(found, key=lambda plane: plane[0] @ centre + plane[1])  # the lowest
    heights = points @ normal + offset
    near = np.abs(heights) < config.inlier_m
    noise = 1.4826 * float(np.median(np.abs(heights[near] - np.median(heights[near]))))
    return SupportPlane(normal, offset, noise, count)
