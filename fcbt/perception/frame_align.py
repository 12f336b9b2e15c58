"""FrameAlign: the rigid transform between a demo RGB-D frame (with a foreground mask) and a live frame.

Flow is computed demo -> live; each demo-mask pixel with valid depth whose flow lands on valid live
depth gives one 3D correspondence; a robust rigid fit over them gives ``T_live_demo``, which maps
points in the demo camera frame into the live camera frame (the demo camera's pose seen from the live
camera: moving the live camera by it brings it to where the demo camera was, relative to the object).

For large motions and low overlap, where dense flow breaks down, a coarse stage matches sparse
features, fits an initial transform, pre-warps the live image into the demo view and lets the dense
flow measure only the residual. It runs automatically when the flow-only fit looks poor.

Every fit is checked against the images: the live image is sampled where the fit says each demo-mask
pixel went, and a low normalised cross-correlation with the demo marks the fit as inconsistent (a
consistent but wrong flow, e.g. when the object left the flow's window, is otherwise undetectable).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from enum import StrEnum

import cv2
import numpy as np

from fcbt.perception import se3
from fcbt.perception.depth_noise import DepthNoise
from fcbt.perception.depth_refine import DepthRefineConfig, DepthRefinement, refine_on_depth
from fcbt.perception.features import FeatureConfig, FeatureMatcher, Keypoints
from fcbt.perception.flow import DISFlow, FlowBackend
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.rigid_fit import FitStatus, RansacConfig, RigidFit, ransac_rigid
from fcbt.perception.template_search import TemplateSearchConfig, search_template


class AlignStatus(StrEnum):
    """Outcome of one alignment."""

    OK = "ok"
    TOO_FEW_POINTS = "too_few_points"
    NO_CONSENSUS = "no_consensus"
    DEGENERATE = "degenerate"
    INCONSISTENT = "inconsistent"


class CoarseMode(StrEnum):
    """When the coarse (feature-based) stage runs: only when the flow-only fit is poor, never, or always."""

    AUTO = "auto"
    NEVER = "never"
    ALWAYS = "always"


class _FlowPass(StrEnum):
    """A kind of flow and the budget it runs at: the first, un-warped pass (``first_pass_flow_scale``); one on
    a live image pre-warped by the coarse stage's fit or a refinement pass (``max_flow_pixels``); a warm
    start's, pre-warped by the caller's prior (``warm_start_max_flow_pixels`` too)."""

    FIRST = "first"
    PREWARPED = "prewarped"
    WARM = "warm"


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
    inlier_sigmas: a correspondence is an inlier of a fit when its residual is below this many
        standard deviations of the depth noise of its two points (combined), or below the robust fit's
        ``inlier_threshold_m`` where that is larger (the floor for flow and calibration error).
    drop_depth_edges: the refinement on the depth (depth_refine) leaves out live points at depth
        discontinuities (where depth cameras return "flying pixels" between foreground and background)
        and beside depth holes: where the depths its normal is taken from span more than
        ``max(edge_min_jump_m, edge_jump_sigmas * sigma_z)`` or one is missing, as a point associated
        with one would take the depth of the wrong surface. The flow's correspondences keep them: the robust
        fit's noise thresholds reject the flying ones, and on a flat-coloured object the outline,
        where colour and depth edges coincide, is the only place flow can be measured.
    ransac: the robust fit of the final transform.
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
    coarse_ransac: the robust fit on sparse feature matches (fewer, noisier points than flow).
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
        default_factory=lambda: RansacConfig(inlier_threshold_m=0.01, min_points=6, min_inlier_ratio=0.3)
    )
    max_view_change_deg: float = 75.0
    min_appearance_ncc: float | None = 0.5
    appearance_min_contrast: float = 2.0
    appearance_blur_px: float = 1.0
    max_chroma_shift: float | None = None

    def __post_init__(self) -> None:
        if self.max_correspondences < self.ransac.min_points:
            raise ValueError("max_correspondences must be at least ransac.min_points")
        if not 0 < self.depth_min_m < self.depth_max_m:
            raise ValueError("need 0 < depth_min_m < depth_max_m")
        budgets = (self.max_flow_pixels, self.warm_start_max_flow_pixels)
        if self.inlier_sigmas <= 0 or any(budget is not None and budget < 64 for budget in budgets):
            raise ValueError("need inlier_sigmas > 0 and flow pixel budgets >= 64 (or None)")
        object.__setattr__(self, "coarse_mode", CoarseMode(self.coarse_mode))


@dataclass(frozen=True)
class AlignResult:
    """One alignment's result. ``T_live_demo`` is None unless status is OK.

    stage: what produced the result: "flow" (dense flow only), "prior" (pre-warped by a warm start) or
        "coarse:<method>" (sparse features, or the template search, first), with "+refine" when a
        refinement pass was kept and "+depth" when the refinement on the live depth was; "prior:depth"
        is a warm start refined on the live depth alone (no flow computed).
    flow: the demo -> live flow over the target's window that gave the correspondences (composite
        when pre-warped); None when no flow was computed.
    appearance_ncc: correlation of the demo-mask pixels with the live pixels the fit maps them to
        (NaN when not checked).
    timings_ms: wall time of the steps.
    chroma_shift: the colour check's shift between those pixels (NaN when not checked).
    """

    status: AlignStatus
    reason: str
    T_live_demo: np.ndarray | None
    n_correspondences: int
    n_inliers: int
    rms_m: float
    stage: str
    flow: np.ndarray | None = None
    median_flow_px: float = float("nan")
    appearance_ncc: float = float("nan")
    timings_ms: dict[str, float] = field(default_factory=dict)
    chroma_shift: float = float("nan")

    @property
    def ok(self) -> bool:
        return self.status is AlignStatus.OK

    @property
    def inlier_ratio(self) -> float:
        return self.n_inliers / self.n_correspondences if self.n_correspondences else 0.0

    @property
    def translation_m(self) -> float:
        """Length of the fitted translation (NaN without a fit)."""
        return se3.translation_norm(self.T_live_demo) if self.T_live_demo is not None else float("nan")

    @property
    def rotation_rad(self) -> float:
        """Angle of the fitted rotation (NaN without a fit)."""
        return se3.rotation_angle(self.T_live_demo) if self.T_live_demo is not None else float("nan")


@dataclass(frozen=True)
class AlignTarget:
    """A demo frame and mask prepared for repeated alignment (the demo-side work done once).

    prewarped_demo_rgb, warm_start_demo_rgb: the demo image over the flow window at the sizes the flows on
    a pre-warped live image run at (see _FlowPass)."""

    demo: RGBDFrame
    mask: np.ndarray
    window: tuple[slice, slice]
    u: np.ndarray
    v: np.ndarray
    points_demo: np.ndarray
    gray_demo: np.ndarray
    keypoints: tuple[Keypoints, ...]
    prewarped_demo_rgb: np.ndarray
    warm_start_demo_rgb: np.ndarray


@dataclass(frozen=True)
class _Live:
    """One alignment call's live frame, its grey image and the timings being collected."""

    frame: RGBDFrame
    gray: np.ndarray
    timings: dict[str, float]


def _status_from_fit(fit: RigidFit) -> AlignStatus:
    return {
        FitStatus.OK: AlignStatus.OK,
        FitStatus.TOO_FEW_POINTS: AlignStatus.TOO_FEW_POINTS,
        FitStatus.NO_CONSENSUS: AlignStatus.NO_CONSENSUS,
        FitStatus.DEGENERATE: AlignStatus.DEGENERATE,
    }[fit.status]


def _quality(result: AlignResult) -> tuple[bool, float, float, int]:
    """Ordering of candidate results: ok first, then the appearance checks' scores (correlation, then
    the smaller colour shift), then the inlier count."""
    ncc = result.appearance_ncc if np.isfinite(result.appearance_ncc) else -np.inf
    shift = result.chroma_shift if np.isfinite(result.chroma_shift) else np.inf
    return result.ok, ncc, -shift, result.n_inliers


def _scene_scale(demo: RGBDFrame, live: RGBDFrame) -> float:
    """How much larger the scene looks live than in the demo: the ratio of the median valid depths
    (1 when either has none), within [0.5, 2]."""
    demo_depth, live_depth = demo.depth[demo.valid_depth], live.depth[live.valid_depth]
    if not len(demo_depth) or not len(live_depth):
        return 1.0
    return float(np.clip(np.median(demo_depth) / np.median(live_depth), 0.5, 2.0))


def lift_matches(
    demo: RGBDFrame, live: RGBDFrame, demo_uv: np.ndarray, live_uv: np.ndarray, depth_min_m: float, depth_max_m: float
) -> tuple[np.ndarray, np.ndarray]:
    """3D points (demo camera frame, live camera frame) of pixel matches whose depths are both in range."""
    depth_demo = demo.depth_at(demo_uv[:, 0], demo_uv[:, 1])
    depth_live = live.depth_at(live_uv[:, 0], live_uv[:, 1])
    usable = (depth_demo >= depth_min_m) & (depth_demo <= depth_max_m)
    usable &= (depth_live >= depth_min_m) & (depth_live <= depth_max_m)
    points_demo = demo.camera.unproject(demo_uv[usable, 0], demo_uv[usable, 1], depth_demo[usable])
    points_live = live.camera.unproject(live_uv[usable, 0], live_uv[usable, 1], depth_live[usable])
    return points_demo, points_live


class FrameAlign:
    """Aligns live RGB-D frames to a demo frame's masked object. See the module docstring."""

    def __init__(self, config: FrameAlignConfig = FrameAlignConfig(), flow_backend: FlowBackend | None = None) -> None:
        self.config = config
        self._custom_flow_backend = flow_backend
        self._dis_backends: dict[float, DISFlow] = {}
        self._matchers = tuple(FeatureMatcher(feature_config) for feature_config in config.features)

    def prepare(self, demo: RGBDFrame, mask: np.ndarray) -> AlignTarget:
        """Precompute the demo side of the alignment: masked pixels, their 3D points and features."""
        if mask.shape != demo.depth.shape:
            raise ValueError(f"mask is {mask.shape[::-1]}, demo frame is {demo.depth.shape[::-1]}")
        config = self.config
        mask = mask.astype(bool)
        usable = mask & demo.valid_depth & (demo.depth >= config.depth_min_m) & (demo.depth <= config.depth_max_m)
        v, u = np.nonzero(usable)
        if len(u) > config.max_correspondences:
            keep = np.linspace(0, len(u) - 1, config.max_correspondences).round().astype(np.intp)
            u, v = u[keep], v[keep]
        points_demo = demo.camera.unproject(u, v, demo.depth[v, u])
        gray_demo = self._appearance_gray(demo.rgb)[v, u]
        keypoints = (
            () if config.coarse_mode is CoarseMode.NEVER else tuple(m.detect(demo.rgb, mask) for m in self._matchers)
        )
        window = self._flow_window(usable)
        prewarped, warm_start = (
            self._demo_window_rgb(demo, window, kind) for kind in (_FlowPass.PREWARPED, _FlowPass.WARM)
        )
        return AlignTarget(demo, mask, window, u, v, points_demo, gray_demo, keypoints, prewarped, warm_start)

    def _demo_window_rgb(self, demo: RGBDFrame, window: tuple[slice, slice], flow_pass: _FlowPass) -> np.ndarray:
        """The demo image over a window at the size a pre-warped flow of that kind runs at."""
        window_rgb = np.ascontiguousarray(demo.rgb[window])
        size = self._prewarped_flow_size(window, flow_pass)
        return (
            window_rgb
            if size == window_rgb.shape[1::-1]
            else cv2.resize(window_rgb, size, interpolation=cv2.INTER_AREA)
        )

    def _flow_scale(self, window: tuple[slice, slice], flow_pass: _FlowPass) -> float:
        """The image scale the default backend's flow of a kind runs at over a window (1 with the caller's)."""
        config = self.config
        if self._custom_flow_backend is not None:
            return 1.0
        scale = config.first_pass_flow_scale if flow_pass is _FlowPass.FIRST else 1.0
        rows, cols = window
        window_pixels = (rows.stop - rows.start) * (cols.stop - cols.start)
        budgets = (config.max_flow_pixels, config.warm_start_max_flow_pixels if flow_pass is _FlowPass.WARM else None)
        for budget in (budget for budget in budgets if budget is not None):
            scale = min(scale, math.sqrt(budget / window_pixels))
        return math.floor(scale * 100) / 100

    def _flow_backend(self, target: AlignTarget, flow_pass: _FlowPass) -> FlowBackend:
        """The flow backend for a target's window: the caller's, or DIS at the scale the config allows."""
        return self._backend_at(self._flow_scale(target.window, flow_pass))

    def _backend_at(self, scale: float) -> FlowBackend:
        """The caller's flow backend, or DIS at ``scale`` (made once per scale)."""
        if self._custom_flow_backend is not None:
            return self._custom_flow_backend
        if scale not in self._dis_backends:
            self._dis_backends[scale] = DISFlow(preset=self.config.dis_preset, scale=scale)
        return self._dis_backends[scale]

    def inlier_thresholds(self, depth_demo: np.ndarray, depth_live: np.ndarray, floor_m: float) -> np.ndarray:
        """Each correspondence's inlier threshold: ``inlier_sigmas`` times the combined depth noise of its
        demo and live depths, at least ``floor_m``."""
        noise = self.config.noise
        combined = np.hypot(noise.sigma_m(depth_demo), noise.sigma_m(depth_live))
        return np.maximum(floor_m, self.config.inlier_sigmas * combined)

    def _flow_window(self, usable: np.ndarray) -> tuple[slice, slice]:
        """Rows and columns flow is computed on: the usable mask's bounding box plus the margin."""
        height, width = usable.shape
        margin = self.config.flow_crop_margin_px
        if margin is None or not usable.any():
            return slice(0, height), slice(0, width)
        rows, cols = np.flatnonzero(usable.any(axis=1)), np.flatnonzero(usable.any(axis=0))
        return (
            slice(max(int(rows[0]) - margin, 0), min(int(rows[-1]) + margin + 1, height)),
            slice(max(int(cols[0]) - margin, 0), min(int(cols[-1]) + margin + 1, width)),
        )

    def align(self, demo: RGBDFrame, mask: np.ndarray, live: RGBDFrame) -> AlignResult:
        """``T_live_demo`` for the masked object (prepares the demo side on every call)."""
        return self.align_prepared(self.prepare(demo, mask), live)

    def align_prepared(
        self, target: AlignTarget, live_frame: RGBDFrame, T_live_demo_prior: np.ndarray | None = None
    ) -> AlignResult:
        """``T_live_demo`` for a prepared demo target and a live frame.

        T_live_demo_prior: an explicit warm start, e.g. the previous tick's estimate moved by the motion
        commanded since (``inv(T_live0_live1) @ T_live0_demo``). The live image is then pre-warped by it
        and only the residual is measured; a prior that does not hold up falls back to the full pipeline.
        """
        if live_frame.rgb.shape != target.demo.rgb.shape:
            raise ValueError(f"live frame is {live_frame.rgb.shape}, demo frame is {target.demo.rgb.shape}")
        if T_live_demo_prior is not None and not se3.is_rigid(np.asarray(T_live_demo_prior, float)):
            raise ValueError(f"T_live_demo_prior must be a finite rigid 4x4 transform, got {T_live_demo_prior!r}")
        config = self.config
        live = _Live(live_frame, self._appearance_gray(live_frame.rgb), {})
        if len(target.u) < config.ransac.min_points:
            return AlignResult(
                AlignStatus.TOO_FEW_POINTS,
                f"demo mask has {len(target.u)} pixels with valid depth, need {config.ransac.min_points}",
                None,
                len(target.u),
                0,
                float("inf"),
                "flow",
                timings_ms=live.timings,
            )
        candidates = []
        if T_live_demo_prior is not None:
            fast = self._prior_on_depth(target, live, np.asarray(T_live_demo_prior, float))
            if fast is not None:
                return fast
            candidates.append(self._fit_with_prior(target, live, T_live_demo_prior, "prior", _FlowPass.WARM))
        elif config.coarse_mode is not CoarseMode.ALWAYS:
            start = time.perf_counter()
            backend = self._flow_backend(target, _FlowPass.FIRST)
            live_window = np.ascontiguousarray(live_frame.rgb[target.window])
            flow = backend.flow(np.ascontiguousarray(target.demo.rgb[target.window]), live_window)
            live.timings["flow"] = (time.perf_counter() - start) * 1e3
            candidates.append(self._fit_flow(target, live, flow, backend, "flow"))
        poor = not candidates or self._is_poor(
            candidates[0], T_live_demo_prior is not None, self._flow_scale(target.window, _FlowPass.FIRST)
        )
        if poor and config.coarse_mode is not CoarseMode.NEVER:
            candidates.append(self._align_coarse(target, live))
        return self._refine_on_depth(target, live, self._refine(target, live, max(candidates, key=_quality)))

    def _on_depth(
        self, target: AlignTarget, live: _Live, T_live_demo: np.ndarray, require_constrained: bool = False
    ) -> tuple[DepthRefinement, float]:
        """A transform refined on the live depth (see depth_refine.py) and the appearance check's score of
        the refined one (NaN when there is none)."""
        config = self.config
        start = time.perf_counter()

        def thresholds(depth_demo: np.ndarray, depth_live: np.ndarray) -> np.ndarray:
            return self.inlier_thresholds(depth_demo, depth_live, config.ransac.inlier_threshold_m)

        def max_jump_m(depth: np.ndarray) -> np.ndarray:
            return np.maximum(config.edge_min_jump_m, config.edge_jump_sigmas * config.noise.sigma_m(depth))

        refined = refine_on_depth(
            target.points_demo,
            live.frame,
            T_live_demo,
            thresholds,
            config.depth_refine,
            require_constrained,
            max_jump_m if config.drop_depth_edges else None,
        )
        ncc = float("nan")
        if refined.T_live_demo is not None:
            ncc = self.appearance_ncc(target, live.frame, refined.T_live_demo, live.gray)
        live.timings["depth_refine"] = live.timings.get("depth_refine", 0.0) + (time.perf_counter() - start) * 1e3
        return refined, ncc

    def _prior_on_depth(self, target: AlignTarget, live: _Live, prior: np.ndarray) -> AlignResult | None:
        """A warm start's fast path: the prior refined on the live depth alone, without flow (stage
        "prior:depth"), when the surface constrains every motion (on a plane the image must measure
        the in-plane ones), it agrees with the depth and the appearance check scores at least
        ``coarse_trigger_ncc``; None otherwise (the flow path runs instead)."""
        if self.config.depth_refine is None:
            return None
        refined, ncc = self._on_depth(target, live, prior, require_constrained=True)
        if refined.T_live_demo is None or not refined.constrained or not ncc >= self.config.coarse_trigger_ncc:
            return None
        return AlignResult(
            AlignStatus.OK,
            "",
            refined.T_live_demo,
            len(target.u),
            refined.n_inliers,
            float("nan"),
            "prior:depth",
            appearance_ncc=ncc,
            timings_ms=live.timings,
        )

    def _refine_on_depth(self, target: AlignTarget, live: _Live, result: AlignResult) -> AlignResult:
        """The result refined on the live depth (stage "+depth"); unchanged where the refinement is
        declined, and inconsistent where the fit disagrees with the live depth."""
        config = self.config
        if config.depth_refine is None or not result.ok:
            return result
        refined, ncc = self._on_depth(target, live, result.T_live_demo)
        if refined.disagrees:
            reason = f"the fit disagrees with the live depth: {refined.reason}"
            return replace(result, status=AlignStatus.INCONSISTENT, reason=reason, T_live_demo=None)
        if refined.T_live_demo is None or (config.min_appearance_ncc is not None and ncc < config.min_appearance_ncc):
            return result
        return replace(result, T_live_demo=refined.T_live_demo, stage=f"{result.stage}+depth", appearance_ncc=ncc)

    def _is_poor(self, result: AlignResult, pre_warped: bool, flow_scale: float = 1.0) -> bool:
        """Whether a result calls for (more of) the coarse stage.

        A fit on un-warped flow is also poor when the flow was large or the appearance check is low (the
        flow is biased where the object moved against its background); a fit on pre-warped flow
        measured only a residual, so there only failure or a low inlier share count.
        """
        config = self.config
        if not result.ok or result.inlier_ratio < config.coarse_trigger_inlier_ratio:
            return True
        return not pre_warped and (
            result.median_flow_px * flow_scale > config.coarse_trigger_flow_px
            or result.appearance_ncc < config.coarse_trigger_ncc
        )

    def _refine(self, target: AlignTarget, live: _Live, result: AlignResult) -> AlignResult:
        """Re-fit on the residual flow after pre-warping by the current fit, keeping a pass only if it is better."""
        for _ in range(self.config.refine_passes):
            if not result.ok:
                break
            refined = self._fit_with_prior(target, live, result.T_live_demo, f"{result.stage}+refine")
            if _quality(refined) <= _quality(result):
                break
            result = refined
        return result

    def _fit_flow(
        self, target: AlignTarget, live: _Live, flow: np.ndarray, backend: FlowBackend, stage: str
    ) -> AlignResult:
        """Fit on the correspondences that a demo -> live flow over the target's window gives, then check it."""
        start = time.perf_counter()
        config = self.config
        rows, cols = target.window
        du, dv = flow[target.v - rows.start, target.u - cols.start].T
        u_live, v_live = target.u + du, target.v + dv
        depth_live = live.frame.depth_at(u_live, v_live)
        usable = (depth_live >= config.depth_min_m) & (depth_live <= config.depth_max_m)
        if config.forward_backward_check:
            window_rgb = np.ascontiguousarray(live.frame.rgb[target.window])
            backward = backend.flow(window_rgb, np.ascontiguousarray(target.demo.rgb[target.window]))
            map_u = (u_live - cols.start).astype(np.float32)[None]
            map_v = (v_live - rows.start).astype(np.float32)[None]
            back_u, back_v = cv2.remap(backward, map_u, map_v, cv2.INTER_LINEAR, borderValue=np.nan)[0].T
            usable &= np.hypot(du + back_u, dv + back_v) <= config.forward_backward_max_px
        points_live = live.frame.camera.unproject(u_live[usable], v_live[usable], depth_live[usable])
        median_flow = float(np.median(np.hypot(du, dv)))
        thresholds = self.inlier_thresholds(
            target.points_demo[usable, 2], depth_live[usable], config.ransac.inlier_threshold_m
        )
        fit = ransac_rigid(target.points_demo[usable], points_live, config.ransac, thresholds**-2, thresholds)
        status, reason, ncc = _status_from_fit(fit), fit.reason, float("nan")
        view_change_deg = float(np.rad2deg(np.arccos(np.clip(fit.T_dst_src[2, 2], -1.0, 1.0)))) if fit.ok else 0.0
        if view_change_deg > config.max_view_change_deg:
            status = AlignStatus.DEGENERATE
            reason = f"the fit turns the optical axis by {view_change_deg:.0f} deg > {config.max_view_change_deg}"
        elif fit.ok:
            ncc = self.appearance_ncc(target, live.frame, fit.T_dst_src, live.gray)
            if config.min_appearance_ncc is not None and ncc < config.min_appearance_ncc:
                status = AlignStatus.INCONSISTENT
                reason = f"the fit does not explain the live image (NCC {ncc:.2f} < {config.min_appearance_ncc})"
        shift = float("nan")
        if fit.ok and status is not AlignStatus.DEGENERATE and config.max_chroma_shift is not None:
            shift = self.chroma_shift(target, live.frame, fit.T_dst_src)
            if status is AlignStatus.OK and not shift <= config.max_chroma_shift:
                status = AlignStatus.INCONSISTENT
                reason = (
                    f"the fit maps the object onto other colours (chroma shift {shift:.2f} > {config.max_chroma_shift})"
                )
        live.timings[f"fit_{stage}"] = (time.perf_counter() - start) * 1e3
        return AlignResult(
            status,
            reason,
            fit.T_dst_src if status is AlignStatus.OK else None,
            int(usable.sum()),
            fit.n_inliers,
            fit.rms_m,
            stage,
            flow,
            median_flow,
            ncc,
            live.timings,
            shift,
        )

    @staticmethod
    def _mapped_into(
        target: AlignTarget, live: RGBDFrame, T_live_demo: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where ``T_live_demo`` puts the demo-mask points in the live image (u, v) and which land inside it."""
        u, v = live.camera.project(se3.transform_points(T_live_demo, target.points_demo))
        inside = np.isfinite(u) & (u >= 0) & (u <= live.camera.width - 1) & (v >= 0) & (v <= live.camera.height - 1)
        return u, v, inside

    def chroma_shift(self, target: AlignTarget, live: RGBDFrame, T_live_demo: np.ndarray) -> float:
        """L1 difference of the mean chromaticity of the demo-mask pixels and of the live pixels
        ``T_live_demo`` maps them to (NaN when fewer than ``ransac.min_points`` land in the image)."""
        u, v, inside = self._mapped_into(target, live, T_live_demo)
        if inside.sum() < self.config.ransac.min_points:
            return float("nan")
        demo_rgb = target.demo.rgb[target.v[inside], target.u[inside]].astype(np.float64)
        live_rgb = live.rgb[v[inside].round().astype(np.intp), u[inside].round().astype(np.intp)].astype(np.float64)

        def chromaticity(rgb: np.ndarray) -> np.ndarray:
            return (rgb / np.maximum(rgb.sum(axis=1, keepdims=True), 1.0)).mean(axis=0)

        return float(np.abs(chromaticity(demo_rgb) - chromaticity(live_rgb)).sum())

    def appearance_ncc(
        self, target: AlignTarget, live: RGBDFrame, T_live_demo: np.ndarray, live_gray: np.ndarray | None = None
    ) -> float:
        """Correlation of the demo-mask pixels with the live pixels ``T_live_demo`` maps them to.

        NaN when the demo pixels are too flat to tell (see ``appearance_min_contrast``) or fewer than
        ``ransac.min_points`` of them land in the live image.
        """
        if live_gray is None:
            live_gray = self._appearance_gray(live.rgb)
        u, v, inside = self._mapped_into(target, live, T_live_demo)
        if inside.sum() < self.config.ransac.min_points:
            return float("nan")
        demo_values = target.gray_demo[inside]
        if demo_values.std() < self.config.appearance_min_contrast:
            return float("nan")
        live_values = cv2.remap(
            live_gray, u[inside].astype(np.float32)[None], v[inside].astype(np.float32)[None], cv2.INTER_LINEAR
        )[0]
        demo_centred, live_centred = demo_values - demo_values.mean(), live_values - live_values.mean()
        denominator = float(np.sqrt((demo_centred**2).sum() * (live_centred**2).sum()))
        return float((demo_centred * live_centred).sum() / denominator) if denominator > 0 else 0.0

    def _appearance_gray(self, rgb: np.ndarray) -> np.ndarray:
        """The float32 grey image the appearance check compares, smoothed against aliasing and sub-pixel error."""
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
        sigma = self.config.appearance_blur_px
        return cv2.GaussianBlur(gray, (0, 0), sigma) if sigma > 0 else gray

    def _align_coarse(self, target: AlignTarget, live: _Live) -> AlignResult:
        """The best of the coarse fits: the feature detectors', stopping at the first that is good and
        whose appearance the correlation check confirmed, then the template search's. (On a flat-coloured
        object the correlation cannot confirm anything, and a wrong feature fit can look good, so there
        every method is tried and the appearance scores pick.)"""
        keypoints = target.keypoints or tuple(m.detect(target.demo.rgb, target.mask) for m in self._matchers)
        best = None
        for matcher, demo_keypoints in zip(self._matchers, keypoints, strict=True):
            result = self._align_features(target, live, matcher, demo_keypoints)
            if best is None or _quality(result) > _quality(best):
                best = result
            if not self._is_poor(best, pre_warped=True) and np.isfinite(best.appearance_ncc):
                return best
        if self.config.template_search is not None:
            result = self._align_template(target, live)
            if best is None or _quality(result) > _quality(best):
                best = result
        return best

    def _align_features(
        self, target: AlignTarget, live: _Live, matcher: FeatureMatcher, demo_keypoints: Keypoints
    ) -> AlignResult:
        """Sparse feature matches -> an initial transform -> a fit on the residual flow after pre-warping."""
        start = time.perf_counter()
        demo_uv, live_uv = matcher.match(demo_keypoints, matcher.detect(live.frame.rgb))
        method = matcher.config.detector
        return self._fit_matches(target, live, demo_uv, live_uv, method, start, self.config.coarse_ransac)

    def _align_template(self, target: AlignTarget, live: _Live) -> AlignResult:
        """The template search's placement -> an initial transform -> a fit on the residual flow after pre-warping."""
        start = time.perf_counter()
        config, expected_scale = self.config.template_search, _scene_scale(target.demo, live.frame)
        match = search_template(target.demo.rgb, target.mask, live.frame.rgb, config, expected_scale)
        if match is None:
            live.timings["features_template"] = (time.perf_counter() - start) * 1e3
            reason = "coarse stage (template): the object is not in the live image"
            return AlignResult(
                AlignStatus.NO_CONSENSUS, reason, None, 0, 0, float("inf"), "coarse:template", timings_ms=live.timings
            )
        demo_uv = np.stack([target.u, target.v], axis=1).astype(float)
        ransac = self.config.template_search.prior_ransac
        return self._fit_matches(target, live, demo_uv, match.live_uv(demo_uv), "template", start, ransac)

    def _fit_matches(
        self,
        target: AlignTarget,
        live: _Live,
        demo_uv: np.ndarray,
        live_uv: np.ndarray,
        method: str,
        start: float,
        ransac: RansacConfig,
    ) -> AlignResult:
        """A robust fit (``ransac``) on pixel matches lifted to 3D, refined on the residual flow after
        pre-warping by it."""
        config = self.config
        stage = f"coarse:{method}"
        src, dst = lift_matches(target.demo, live.frame, demo_uv, live_uv, config.depth_min_m, config.depth_max_m)
        thresholds = self.inlier_thresholds(src[:, 2], dst[:, 2], ransac.inlier_threshold_m)
        fit = ransac_rigid(src, dst, ransac, thresholds**-2, thresholds)
        live.timings[f"features_{method}"] = (time.perf_counter() - start) * 1e3
        if not fit.ok:
            reason = f"coarse stage ({method}): {fit.reason}"
            return AlignResult(
                _status_from_fit(fit), reason, None, len(src), 0, float("inf"), stage, timings_ms=live.timings
            )
        return self._fit_with_prior(target, live, fit.T_dst_src, stage)

    def _prewarped_flow_size(self, window: tuple[slice, slice], flow_pass: _FlowPass) -> tuple[int, int]:
        """Width and height a flow of a kind on a pre-warped live image runs at over a window (its size
        scaled as the flow's pixel budget asks)."""
        rows, cols = window
        scale = self._flow_scale(window, flow_pass)
        return max(round((cols.stop - cols.start) * scale), 1), max(round((rows.stop - rows.start) * scale), 1)

    def _fit_with_prior(
        self,
        target: AlignTarget,
        live: _Live,
        T_live_demo_prior: np.ndarray,
        stage: str,
        flow_pass: _FlowPass = _FlowPass.PREWARPED,
    ) -> AlignResult:
        """Fit on the flow from the demo to the live image pre-warped into the demo view by a prior transform.

        The live image is warped straight into the demo window at the size the flow's pixel budget
        allows (from the live image reduced by a whole factor first, against aliasing), the residual flow
        runs there, and the composite flow is brought to the window's full size."""
        start = time.perf_counter()
        rows, cols = target.window
        height, width = rows.stop - rows.start, cols.stop - cols.start
        demo_small = target.warm_start_demo_rgb if flow_pass is _FlowPass.WARM else target.prewarped_demo_rgb
        small_height, small_width = demo_small.shape[:2]
        window_u = (np.arange(small_width, dtype=np.float32) + 0.5) * np.float32(width / small_width) - 0.5
        window_v = (np.arange(small_height, dtype=np.float32) + 0.5) * np.float32(height / small_height) - 0.5
        live_u, live_v = self._predicted_positions(
            target.demo, T_live_demo_prior, window_u + cols.start, window_v + rows.start
        )
        reduction = max(math.floor(min(width / small_width, height / small_height)), 1)
        live_rgb, map_u, map_v = live.frame.rgb, live_u, live_v
        if reduction > 1:
            live_rgb = cv2.resize(live_rgb, None, fx=1 / reduction, fy=1 / reduction, interpolation=cv2.INTER_AREA)
            map_u, map_v = (live_u + 0.5) / reduction - 0.5, (live_v + 0.5) / reduction - 0.5
        live_warped = cv2.remap(live_rgb, map_u, map_v, cv2.INTER_LINEAR)
        residual = self._backend_at(1.0).flow(demo_small, live_warped)
        matched_u = np.arange(small_width, dtype=np.float32)[None] + residual[..., 0]
        matched_v = np.arange(small_height, dtype=np.float32)[:, None] + residual[..., 1]
        composite = np.empty_like(residual)
        for axis, (live_positions, demo_positions) in enumerate(
            ((live_u, window_u[None] + cols.start), (live_v, window_v[:, None] + rows.start))
        ):
            at_match = cv2.remap(
                live_positions, matched_u, matched_v, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE
            )
            composite[..., axis] = at_match - demo_positions
        if composite.shape[:2] != (height, width):
            composite = cv2.resize(composite, (width, height), interpolation=cv2.INTER_LINEAR)
        live.timings[f"flow_{stage}"] = (time.perf_counter() - start) * 1e3
        return self._fit_flow(target, live, composite, self._flow_backend(target, _FlowPass.PREWARPED), stage)

    @staticmethod
    def _predicted_positions(
        demo: RGBDFrame, T_live_demo: np.ndarray, demo_u: np.ndarray, demo_v: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Where a transform puts the demo pixels of a grid (columns ``demo_u`` x rows ``demo_v``, at their
        nearest pixels' depths) in the live image: float32 u and v, one row per ``demo_v``. Invalid demo
        depth is filled by the grid's median."""
        camera = demo.camera
        columns = np.clip(np.rint(demo_u).astype(np.intp), 0, camera.width - 1)
        lines = np.clip(np.rint(demo_v).astype(np.intp), 0, camera.height - 1)
        depth = demo.depth[lines[:, None], columns[None]]
        valid = np.isfinite(depth) & (depth > 0)
        depth = np.where(valid, depth, np.float32(np.median(depth[valid]) if valid.any() else 1.0))
        x = ((demo_u - np.float32(camera.cx)) / np.float32(camera.fx))[None]
        y = ((demo_v - np.float32(camera.cy)) / np.float32(camera.fy))[:, None]
        R, t = T_live_demo[:3, :3].astype(np.float32), T_live_demo[:3, 3].astype(np.float32)
        live_x = (R[0, 0] * x + R[0, 1] * y + R[0, 2]) * depth + t[0]
        live_y = (R[1, 0] * x + R[1, 1] * y + R[1, 2]) * depth + t[1]
        live_z = np.maximum((R[2, 0] * x + R[2, 1] * y + R[2, 2]) * depth + t[2], np.float32(1e-6))
        live_u = (np.float32(camera.fx) * live_x / live_z + np.float32(camera.cx)).astype(np.float32)
        live_v = (np.float32(camera.fy) * live_y / live_z + np.float32(camera.cy)).astype(np.float32)
        return live_u, live_v
