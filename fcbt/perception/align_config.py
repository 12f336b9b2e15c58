"""FrameAlign's settings: every threshold and size, with its default and what it does."""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from fcbt.perception.depth_noise import DepthNoise
from fcbt.perception.depth_refine import DepthRefineConfig
from fcbt.perception.features import FeatureConfig
from fcbt.perception.rigid_fit import RansacConfig
from fcbt.perception.template_search import TemplateSearchConfig


class CoarseMode(StrEnum):
    """When the coarse (feature-based) stage runs: only when the flow-only fit is poor, never, or always."""

    AUTO = "auto"
    NEVER = "never"
    ALWAYS = "always"


@dataclass(frozen=True)
class FrameAlignConfig:
    """All FrameAlign thresholds and sizes.

    dis_preset: the default DIS backend's preset.
    first_pass_flow_scale: image scale of the default backend's first, un-warped pass (coarser is
        faster and follows larger motion); refinement passes and the coarse stage run at full scale
        (all of them lowered further where max_flow_pixels asks).
    max_flow_pixels: the default backend's flows run at a lower scale where the flow window has more
        pixels than this (a large window, e.g. a whole 640x480 frame, needs no more points than a
        small one, and its flow would cost several times the frame budget); None: never lowered.
    warm_start_max_flow_pixels: the same, lower, budget for a warm start's flow (on the live image
        pre-warped by the caller's prior, a servo loop's previous estimate): it measures a residual of a
        few pixels, the refinement on the depth follows it, and the loop's next step measures again. The
        coarse stage's and the refinement passes' pre-warped flows keep max_flow_pixels: a single
        alignment's accuracy rests on them. None: only max_flow_pixels holds.
    flow_crop_margin_px: flow is computed only in the demo mask's bounding box grown by this many
        pixels (both images cropped alike); the largest motion flow can follow is about this margin,
        beyond it the coarse stage takes over. None computes flow on the whole image.
    max_correspondences: correspondences kept (evenly spaced over the mask) before the fit.
    depth_min_m, depth_max_m: depths outside this range are treated as invalid.
    noise: the camera's axial depth noise model; the default suits common RGB-D cameras (see
        DepthNoise); ``fcbt.hw.sensor.preset(name).depth_noise()`` names a camera, ``DepthNoise(0, 0)``
        is perfect depth.
    inlier_sigmas: a correspondence's noise-model threshold is this many standard deviations of the depth
        noise of its two points (combined), or the robust fit's ``inlier_threshold_m`` where that is larger
        (the floor for flow and calibration error). The robust fit scores hypotheses against these
        thresholds and the consensus test widens them as far as the data's own residuals ask (up to
        ``ransac.max_threshold_scale``; see consensus.py): the noise model sets the shape over depth and a
        lower bound, not the camera's actual noise.
    drop_depth_edges: the refinement on the depth (depth_refine) leaves out live points at depth
        discontinuities (where depth cameras return "flying pixels" between foreground and background)
        and beside depth holes: where the depths its normal is taken from span more than
        ``max(edge_min_jump_m, edge_jump_sigmas * sigma_z)`` (``sigma_z`` the noise model's times the noise
        scale the fit's consensus chose) or one is missing, as a point associated
        with one would take the depth of the wrong surface. The flow's correspondences keep them: the robust
        fit's noise thresholds reject the flying ones, and on a flat-coloured object the outline,
        where colour and depth edges coincide, is the only place flow can be measured.
    ransac: the robust fit of the final transform; whether its consensus is real is decided by the
        a-contrario test of consensus.py (``max_false_alarms``), not by a share of agreeing points.
    depth_refine: the chosen fit is refined by point-to-plane ICP on the live depth (see
        depth_refine.py): kept when it is well constrained and passes the appearance check, and a fit
        that disagrees with the live depth becomes inconsistent; None: not refined.
    coarse_mode: when the coarse stage runs (see CoarseMode).
    coarse_trigger_inlier_ratio: in AUTO, a flow-only fit with a lower inlier share triggers it.
    coarse_trigger_flow_px: in AUTO, a median mask flow above this triggers it, in pixels at the scale the
        first pass's flow ran at (a flow at half scale follows motions twice as large in full-size pixels).
    coarse_trigger_ncc: in AUTO, a fit on un-warped flow whose appearance check scores below this
        triggers it (such flow is biased where the object moved against its background).
    features: the sparse features of the coarse stage, tried in order until one gives a good fit (the
        default: fast ORB first, then SIFT, slower but far better on small or weakly textured objects).
    template_search: the coarse stage's last resort when no feature detector gave a good fit: the demo
        mask's pixels searched for in the live image, turned in the image (see template_search.py);
        it finds small and flat-coloured objects that have too few features. None: not tried.
    coarse_ransac: the robust fit on sparse feature matches (fewer, noisier points than flow), at a fixed
        1 cm (widening it lets looser hypotheses win, and a looser prior is one the residual flow cannot
        finish); its consensus passes the same a-contrario test, and its fit is refined across the live
        camera's rays (ray_fit.py) before it pre-warps the live image.
    max_view_change_deg: a fit that turns the camera's optical axis by more than this is degenerate: the
        live camera would see the demo's surfaces from the side or behind (a planar object's points fit a
        flip about an axis in their plane as well as the true motion).
    min_appearance_ncc: a fit under which the demo-mask pixels and the live pixels they map to correlate
        less than this is inconsistent (and, in AUTO, triggers the coarse stage); None disables the check.
    appearance_min_contrast: the check is skipped (NaN score) when the demo-mask pixels' grey-level
        standard deviation is below this, as on a flat-coloured object.
    max_chroma_shift: a fit under which the mean chromaticity (r, g, b over their sum) of the demo-mask
        pixels and of the live pixels they map to differ by more than this (L1) is inconsistent; it
        ignores brightness, and suits flat-coloured objects, where the correlation check is mostly
        noise. None (default) disables it.
    appearance_blur_px: Gaussian sigma the grey images are smoothed with before the check.
    live_depth: False: the fit does not use the live depth, for views inside the camera's minimum range (a
        wrist camera's last centimetres above an object), where the live frame has colour alone: each demo
        point (from the demo's depth) is matched to the live pixel its flow lands on and the transform is the
        robust perspective-n-point fit of those (pnp_fit.py), judged by the same consensus test and
        appearance checks; the coarse stage and the refinement on the live depth, which need live depth, do
        not run, and a warm start pre-warps the live image as usual.
    pnp_inlier_px: without live depth, a match's base inlier threshold on its reprojection error (pixels of
        the live image; the consensus test widens it as the data asks, up to ``ransac.max_threshold_scale``).
    pnp_max_rotation_sigma_deg: without live depth, a fit that one shift of all its matches by their RMS
        reprojection error would turn by more than this is degenerate: a small or flat patch seen from afar
        trades its tilt against its translation, and its fit may be many degrees off while every match agrees.
    """

    dis_preset: str = "medium"
    first_pass_flow_scale: float = 1.0
    flow_crop_margin_px: int | None = 64
    max_flow_pixels: int | None = 80_000
    warm_start_max_flow_pixels: int | None = 20_000
    max_correspondences: int = 1000
    depth_min_m: float = 0.02
    depth_max_m: float = 5.0
    noise: DepthNoise = field(default_factory=DepthNoise)
    inlier_sigmas: float = 3.0
    drop_depth_edges: bool = True
    edge_min_jump_m: float = 0.01
    edge_jump_sigmas: float = 6.0
    forward_backward_check: bool = False
    forward_backward_max_px: float = 1.5
    refine_passes: int = 0
    ransac: RansacConfig = field(default_factory=RansacConfig)
    depth_refine: DepthRefineConfig | None = field(default_factory=DepthRefineConfig)
    coarse_mode: CoarseMode = CoarseMode.AUTO
    coarse_trigger_inlier_ratio: float = 0.6
    coarse_trigger_flow_px: float = 80.0
    coarse_trigger_ncc: float = 0.85
    features: tuple[FeatureConfig, ...] = (FeatureConfig(detector="orb"), FeatureConfig(detector="sift", ratio=0.8))
    template_search: TemplateSearchConfig | None = field(default_factory=TemplateSearchConfig)
    coarse_ransac: RansacConfig = field(
        default_factory=lambda: RansacConfig(inlier_threshold_m=0.01, min_points=6, max_threshold_scale=1.0)
    )
    max_view_change_deg: float = 75.0
    min_appearance_ncc: float | None = 0.5
    appearance_min_contrast: float = 2.0
    appearance_blur_px: float = 1.0
    max_chroma_shift: float | None = None
    live_depth: bool = True
    pnp_inlier_px: float = 1.0
    pnp_max_rotation_sigma_deg: float = 5.0

    def __post_init__(self) -> None:
        if self.max_correspondences < self.ransac.min_points:
            raise ValueError("max_correspondences must be at least ransac.min_points")
        if not 0 < self.depth_min_m < self.depth_max_m:
            raise ValueError("need 0 < depth_min_m < depth_max_m")
        budgets = (self.max_flow_pixels, self.warm_start_max_flow_pixels)
        if self.inlier_sigmas <= 0 or any(budget is not None and budget < 64 for budget in budgets):
            raise ValueError("need inlier_sigmas > 0 and flow pixel budgets >= 64 (or None)")
        if not (self.pnp_inlier_px > 0 and self.pnp_max_rotation_sigma_deg > 0):
            raise ValueError("pnp_inlier_px and pnp_max_rotation_sigma_deg must be positive")
        object.__setattr__(self, "coarse_mode", CoarseMode(self.coarse_mode))

    def inlier_thresholds(self, depth_demo: np.ndarray, depth_live: np.ndarray, floor_m: float) -> np.ndarray:
        """Each correspondence's noise-model threshold: ``inlier_sigmas`` times the combined depth noise of
        its demo and live depths, at least ``floor_m``."""
        return np.maximum(floor_m, self.inlier_sigmas * self.axial_sigmas(depth_demo, depth_live))

    def axial_sigmas(self, depth_demo: np.ndarray, depth_live: np.ndarray) -> np.ndarray:
        """Each correspondence's combined axial depth noise by the model (its shape over depth; a micrometre
        at least, so that a model of perfect depth still has one)."""
        return np.maximum(np.hypot(self.noise.sigma_m(depth_demo), self.noise.sigma_m(depth_live)), 1e-6)
