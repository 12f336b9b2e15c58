"""Geometric refinement of a rigid fit on the live depth: robust point-to-plane ICP with projective association.

Flow gives correspondences whose image positions are precise but whose depths carry the sensor's
noise and any colour-to-depth inconsistency of a real camera; starting from the flow fit, the demo
points are moved onto the live depth surface. Each demo point is projected into the live image by the
current transform, paired with the live point at that pixel and the surface normal there (from the
live depth's neighbours), and the transform is updated to reduce the point-to-plane distances, each
gated and weighted by the depth noise at its depth. Only the motions that the surface constrains are
corrected (a plane, for instance, lets points slide along it and turn about its normal: there the
flow fit is kept). On noisy depth the live normals scatter, and that scatter alone makes a plane seem
to constrain every motion: the refinement says it constrained every motion (``constrained``) only
where the surface's own shape does so beyond what that scatter would, so that a caller does not take
the depth alone for a measurement of a plane's slide. The scatter is measured on the live depth,
from the difference between each normal and the one taken over twice the distance (noise, unlike the
shape of a surface, changes a normal more the shorter its baseline). A fit that too few points agree
with, or that the depth would move implausibly far, disagrees with the live depth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property, partial

import numpy as np

from fcbt.perception import se3
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.window_depth import JumpLimit, WindowMeanDepth

DepthLookup = Callable[[np.ndarray, np.ndarray], np.ndarray]
"""The depth (metres, 0 = invalid) at integer pixels (u, v) inside the image."""


@dataclass(frozen=True)
class DepthRefineConfig:
    """Settings of the point-to-plane refinement.

    iterations: Gauss-Newton steps at most; converged_m: stop when a step moves the points less than this.
    converged_noise_step: stop, too, when a step is small against the depth noise: when the root sum of
        squares of its point-to-plane displacements, each over its inlier threshold, is below this (with
        three-sigma thresholds, 0.5 is a step of one and a half standard errors of the estimate; on noisy
        depth the re-association of the points makes the estimate jitter by a fraction of that from step
        to step, and further steps only follow the noise).
    normal_step_px: the live normal at a pixel is estimated from the depths this many pixels to each side.
    surface_mean: the live normals are taken from the live depth averaged over each pixel's neighbourhood
        as wide as the normal's baseline (``2 * normal_step_px + 1`` pixels square, over the pixels with
        depth, not across depth discontinuities: see ``WindowMeanDepth``), so that a normal spans the patch it
        is measured on rather than five single depths; on a noisy or coarsely quantised depth map those
        scatter or follow its steps. The points themselves keep their own depths (an average would pull
        them off a curved surface). False: normals from the depths as they are.
    min_inlier_ratio: fewer of the points that land in the live image within their thresholds of the
        live surface than this share: the fit disagrees with the live depth.
    min_conditioning: motions (eigenvectors of the scale-normalised normal matrix) whose eigenvalue is
        below this share of the largest are left as the flow fit has them: the surface does not
        constrain them.
    min_normal_signal: motions whose eigenvalue is below this many times the one the measured scatter
        of the live normals alone would give (a noisy plane's slide) are corrected, but do not count as
        constrained by the surface's shape.
    max_correction_deg, max_correction_m: a refinement that moves the fit by more than these means the
        fit disagrees with the live depth (it is not near the depth's answer).
    """

    iterations: int = 10
    converged_m: float = 3e-4
    converged_noise_step: float = 0.5
    normal_step_px: int = 2
    surface_mean: bool = True
    min_inlier_ratio: float = 0.3
    min_conditioning: float = 0.01
    min_normal_signal: float = 4.0
    max_correction_deg: float = 5.0
    max_correction_m: float = 0.1


@dataclass(frozen=True)
class DepthRefinement:
    """The refined ``T_live_demo`` (None when declined), the number of agreeing points, why it was
    declined, whether that is because the fit disagrees with the live depth, and whether the surface
    constrained every motion (when not, some of the transform is still the starting fit's)."""

    T_live_demo: np.ndarray | None
    n_inliers: int
    reason: str = ""
    disagrees: bool = False
    surface_test: Callable[[], bool] | None = field(default=None, repr=False, compare=False)

    @cached_property
    def constrained(self) -> bool:
        """Whether the surface at the final association constrains every motion (tested when first asked)."""
        return self.surface_test is not None and self.surface_test()


def live_surface(
    live: RGBDFrame,
    u: np.ndarray,
    v: np.ndarray,
    step: int,
    max_jump_m: JumpLimit | None = None,
    depth_at: DepthLookup | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Live points at the nearest pixels of (u, v), their unit surface normals (from the depths ``step``
    pixels to each side), and which have both. With ``max_jump_m`` (the largest depth step at each depth
    that is still one surface), a point whose five depths span more is not usable either: it lies at a
    depth discontinuity, where depth cameras return flying pixels between the two surfaces and its
    normal would join them. ``depth_at``: where the depths come from (the live depth map's own pixels
    when None; ``WindowMeanDepth.at`` for the averaged surface)."""
    ui, vi = np.rint(u).astype(np.intp), np.rint(v).astype(np.intp)
    height, width = live.depth.shape
    inside = (ui >= step) & (ui < width - step) & (vi >= step) & (vi < height - step)
    ui, vi = np.where(inside, ui, step), np.where(inside, vi, step)
    offsets_u = np.array([0, step, -step, 0, 0])[:, None]
    offsets_v = np.array([0, 0, 0, step, -step])[:, None]
    pixels_u, pixels_v = ui[None] + offsets_u, vi[None] + offsets_v
    if depth_at is None:
        z = live.depth.ravel().take(pixels_v * width + pixels_u).astype(float)
    else:
        z = depth_at(pixels_u, pixels_v)
    camera = live.camera
    x, y = (pixels_u - camera.cx) * z / camera.fx, (pixels_v - camera.cy) * z / camera.fy
    across = x[1] - x[2], y[1] - y[2], z[1] - z[2]
    down = x[3] - x[4], y[3] - y[4], z[3] - z[4]
    normal = np.empty((len(ui), 3))
    normal[:, 0] = across[1] * down[2] - across[2] * down[1]
    normal[:, 1] = across[2] * down[0] - across[0] * down[2]
    normal[:, 2] = across[0] * down[1] - across[1] * down[0]
    length = np.sqrt((normal**2).sum(axis=1))
    usable = inside & (z > 0).all(axis=0) & (length > 0)
    if max_jump_m is not None:
        usable &= z.max(axis=0) - z.min(axis=0) <= max_jump_m(z[0])
    normal /= np.where(length > 0, length, 1.0)[:, None]
    return np.stack([x[0], y[0], z[0]], axis=1), normal, usable


def normal_scatter(
    live: RGBDFrame, u: np.ndarray, v: np.ndarray, normal: np.ndarray, step: int, max_jump_m: JumpLimit | None = None
) -> float:
    """The variance (rad^2, per tangential component) of the live normals ``normal`` at (u, v), taken with
    ``step``, that the depth noise causes: from their differences to the normals over twice the step.
    With independent noise the wide normal's variance is a quarter of the narrow one's, so the
    difference's is 5/4 of it; a surface's own curvature adds to it too, which errs on the safe side. The
    median (of a two-component chi-square, ln 2 of its mean) keeps normals across depth edges out."""
    _, wide, usable = live_surface(live, u, v, 2 * step, max_jump_m)
    if not usable.any():
        return 0.0
    difference = ((normal[usable] - wide[usable]) ** 2).sum(axis=1)
    return float(np.median(difference)) / np.log(2.0) * 0.8 / 2.0


def _point_to_plane_jacobian(moved: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Each point-to-plane distance's derivative by a small motion (rotations about the points' centre,
    measured at their RMS radius so that they compare with translations), the centre and the radius."""
    centre = moved.mean(axis=0)
    arm = moved - centre
    radius = max(float(np.sqrt((arm**2).sum() / len(arm))), 1e-3)
    jacobian = np.empty((len(arm), 6))
    jacobian[:, 0] = arm[:, 1] * normal[:, 2] - arm[:, 2] * normal[:, 1]
    jacobian[:, 1] = arm[:, 2] * normal[:, 0] - arm[:, 0] * normal[:, 2]
    jacobian[:, 2] = arm[:, 0] * normal[:, 1] - arm[:, 1] * normal[:, 0]
    jacobian[:, :3] /= radius
    jacobian[:, 3:] = normal
    return jacobian, centre, radius


def normal_matrix_eigenvalues(moved: np.ndarray, normal: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """The eigenvalues (ascending) of the weighted point-to-plane normal matrix of points with normals."""
    jacobian, _, _ = _point_to_plane_jacobian(moved, normal)
    return np.linalg.eigvalsh((jacobian * weights[:, None]).T @ jacobian)


def _step(
    moved: np.ndarray,
    target: np.ndarray,
    normal: np.ndarray,
    weights: np.ndarray,
    min_conditioning: float,
) -> np.ndarray:
    """One weighted point-to-plane Gauss-Newton update (a small transform), restricted to the motions the
    surface constrains: the normal matrix's eigenvectors with eigenvalues of at least ``min_conditioning``
    of the largest."""
    jacobian, centre, radius = _point_to_plane_jacobian(moved, normal)
    residual = ((moved - target) * normal).sum(axis=1)
    weighted = jacobian * weights[:, None]
    normal_matrix = weighted.T @ jacobian
    eigenvalues, eigenvectors = np.linalg.eigh(normal_matrix)
    kept = eigenvalues >= min_conditioning * eigenvalues[-1]
    gradient = weighted.T @ residual
    delta = -eigenvectors[:, kept] @ ((eigenvectors[:, kept].T @ gradient) / eigenvalues[kept])
    about_centre = se3.from_rotvec(delta[:3] / radius, delta[3:])
    return se3.make_transform(translation=centre) @ about_centre @ se3.make_transform(translation=-centre)


def _constrains_every_motion(
    live: RGBDFrame,
    moved: np.ndarray,
    u: np.ndarray,
    v: np.ndarray,
    normal: np.ndarray,
    weights: np.ndarray,
    config: DepthRefineConfig,
    max_jump_m: JumpLimit | None,
) -> bool:
    """Whether the surface at the inliers (``moved``, at pixels u, v) with their live normals taken on the
    depths as they are constrains every motion beyond the normals' scatter: the normal matrix well
    conditioned and its smallest eigenvalue at least ``min_normal_signal`` times what that scatter alone
    would give."""
    eigenvalues = normal_matrix_eigenvalues(moved, normal, weights)
    if not (eigenvalues[-1] > 0 and eigenvalues[0] >= config.min_conditioning * eigenvalues[-1]):
        return False
    scatter = normal_scatter(live, u, v, normal, config.normal_step_px, max_jump_m)
    return bool(eigenvalues[0] >= config.min_normal_signal * float(weights.sum()) * scatter)


def refine_on_depth(
    points_demo: np.ndarray,
    live: RGBDFrame,
    T_live_demo: np.ndarray,
    thresholds: Callable[[np.ndarray, np.ndarray], np.ndarray],
    config: DepthRefineConfig = DepthRefineConfig(),
    require_constrained: bool = False,
    max_jump_m: JumpLimit | None = None,
) -> DepthRefinement:
    """Refine ``T_live_demo`` by point-to-plane ICP of the demo points onto the live depth (see the module
    docstring). thresholds(demo depths, live depths): each pair's inlier distance (the depth noise's).
    max_jump_m: live points at depth discontinuities are left out (see live_surface); None keeps them.
    require_constrained: decline (no transform, not disagreeing) as soon as the surface at the first
    step's association does not constrain every motion, for a caller that has no use for the rest."""
    T = np.asarray(T_live_demo, float)
    n_inliers = 0
    averaged = WindowMeanDepth(live.depth, config.normal_step_px, max_jump_m) if config.surface_mean else None
    for iteration in range(config.iterations):
        moved = se3.transform_points(T, points_demo)
        u, v = live.camera.project(moved)
        finite = np.isfinite(u) & np.isfinite(v)
        at_u, at_v = np.where(finite, u, -1), np.where(finite, v, -1)
        target, raw_normal, usable = live_surface(live, at_u, at_v, config.normal_step_px, max_jump_m)
        normal = raw_normal
        if averaged is not None:
            step = config.normal_step_px
            _, normal, usable_mean = live_surface(live, at_u, at_v, step, max_jump_m, averaged.at)
            usable &= usable_mean
        in_view = finite & (u >= 0) & (u <= live.camera.width - 1) & (v >= 0) & (v <= live.camera.height - 1)
        usable &= in_view
        limit = thresholds(points_demo[:, 2], target[:, 2])
        offset = moved - target
        inliers = usable & (np.abs((offset * normal).sum(axis=1)) < limit)
        inliers &= (offset**2).sum(axis=1) < (3 * limit) ** 2
        n_inliers = int(inliers.sum())
        if n_inliers < max(6, config.min_inlier_ratio * in_view.sum()):
            reason = f"{n_inliers} of the {in_view.sum()} points in view lie on the live surface"
            return DepthRefinement(None, n_inliers, reason, disagrees=True)
        weights = limit[inliers] ** -2.0
        update = _step(moved[inliers], target[inliers], normal[inliers], weights, config.min_conditioning)
        surface = (live, moved[inliers], u[inliers], v[inliers], raw_normal[inliers], weights)
        if require_constrained and iteration == 0 and not _constrains_every_motion(*surface, config, max_jump_m):
            return DepthRefinement(None, n_inliers, "the live surface does not constrain every motion")
        T = update @ T
        shift = se3.transform_points(update, moved[inliers]) - moved[inliers]
        normal_shift = (shift * normal[inliers]).sum(axis=1)
        if (
            np.abs(shift).max() < config.converged_m
            or np.sqrt((weights * normal_shift**2).sum()) < config.converged_noise_step
        ):
            break
    correction_rad, correction_m = se3.relative_error(T, T_live_demo)
    if np.rad2deg(correction_rad) > config.max_correction_deg or correction_m > config.max_correction_m:
        reason = f"the live depth moves the fit by {np.rad2deg(correction_rad):.1f} deg / {correction_m * 1e3:.0f} mm"
        return DepthRefinement(None, n_inliers, reason, disagrees=True)
    return DepthRefinement(T, n_inliers, surface_test=partial(_constrains_every_motion, *surface, config, max_jump_m))
