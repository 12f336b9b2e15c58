"""FrameAlign: the rigid transform between a demo RGB-D frame (with a foreground mask) and a live frame.

``T_live_demo`` maps points in the demo camera frame into the live camera frame (the demo camera's pose
seen from the live camera: moving the live camera by it brings it to where the demo camera was, relative
to the object). One alignment runs these stages, each a module of its own:

1. the dense stage (flow_stage.py): flow demo -> live over the mask's window, each demo-mask pixel with
   depth whose flow lands on live depth one 3D correspondence, a robust fit (rigid_fit.py, with the
   consensus test of consensus.py) refined across the live camera's rays (ray_fit.py);
2. where that fit looks poor, the coarse stage (coarse_stage.py): sparse features or a template search
   give an initial transform, which pre-warps the live image for the dense stage to measure the residual;
3. the refinement on the live depth (depth_stage.py);
4. with a warm start (a servo loop's previous estimate), the prior refined on the depth alone where the
   surface pins every motion, else the dense stage on the live image pre-warped by the prior.

Without live depth (``live_depth`` False: a view inside the camera's minimum range) the dense stage fits the
demo points to the live pixels (pnp_fit.py), and the coarse stage and the refinement on the depth do not run.

Whether a fit is returned is decided in one place, decision.py; a result that is not ``ok`` has no
transform. Settings: align_config.py; the demo side is prepared once per demo frame (``prepare``).
"""

from __future__ import annotations

import numpy as np

from fcbt.perception import se3
from fcbt.perception.align_config import CoarseMode, FrameAlignConfig
from fcbt.perception.align_result import AlignResult, AlignStatus, AlignTarget, DemoFeatures, LiveFrame, quality
from fcbt.perception.appearance import AppearanceCheck
from fcbt.perception.coarse_stage import CoarseStage, needs_coarse
from fcbt.perception.depth_stage import DepthStage
from fcbt.perception.feature_cache import FeatureCache, shared_cache
from fcbt.perception.features import FeatureMatcher
from fcbt.perception.flow import FlowBackend
from fcbt.perception.flow_stage import FlowPass, FlowStage
from fcbt.perception.rgbd import RGBDFrame


class FrameAlign:
    """Aligns live RGB-D frames to a demo frame's masked object. See the module docstring.

    feature_cache: where the demo frames' sparse features are kept (default: the process's shared cache,
    backed by the user's cache folder; see feature_cache.py)."""

    def __init__(
        self,
        config: FrameAlignConfig = FrameAlignConfig(),
        flow_backend: FlowBackend | None = None,
        feature_cache: FeatureCache | None = None,
    ) -> None:
        self.config = config
        self.appearance = AppearanceCheck(
            config.appearance_blur_px, config.appearance_min_contrast, config.ransac.min_points
        )
        self.flow_stage = FlowStage(config, self.appearance, flow_backend)
        matchers = tuple(FeatureMatcher(feature_config) for feature_config in config.features)
        self.coarse_stage = CoarseStage(config, self.flow_stage, matchers)
        self.depth_stage = DepthStage(config, self.appearance)
        self._feature_cache = feature_cache

    def prepare(self, demo: RGBDFrame, mask: np.ndarray) -> AlignTarget:
        """Precompute the demo side of the alignment: masked pixels, their 3D points, the flow window and
        its images; the sparse features are detected when the coarse stage first needs them."""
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
        gray_demo = self.appearance.gray(demo.rgb)[v, u]
        cache = self._feature_cache if self._feature_cache is not None else shared_cache()
        features = DemoFeatures(self.coarse_stage.matchers, demo.rgb, mask, cache)
        window = self.flow_stage.window(usable)
        prewarped, warm_start = (
            self.flow_stage.demo_window_rgb(demo, window, kind) for kind in (FlowPass.PREWARPED, FlowPass.WARM)
        )
        return AlignTarget(demo, mask, window, u, v, points_demo, gray_demo, features, prewarped, warm_start)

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
        live = LiveFrame(live_frame, self.appearance.gray(live_frame.rgb), {})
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
            prior = np.asarray(T_live_demo_prior, float)
            fast = self.depth_stage.prior_alone(target, live, prior)
            if fast is not None:
                return fast
            candidates.append(self.flow_stage.fit_with_prior(target, live, prior, "prior", FlowPass.WARM))
        elif config.coarse_mode is not CoarseMode.ALWAYS:
            candidates.append(self.flow_stage.first_pass(target, live))
        first_scale = self.flow_stage.flow_scale(target.window, FlowPass.FIRST)
        poor = not candidates or needs_coarse(candidates[0], config, T_live_demo_prior is not None, first_scale)
        if poor and config.coarse_mode is not CoarseMode.NEVER and config.live_depth:
            candidates.append(self.coarse_stage.align(target, live))
        best = self._refine(target, live, max(candidates, key=quality))
        return self.depth_stage.refine_result(target, live, best)

    def _refine(self, target: AlignTarget, live: LiveFrame, result: AlignResult) -> AlignResult:
        """Re-fit on the residual flow after pre-warping by the current fit, keeping a pass only if it is better."""
        for _ in range(self.config.refine_passes):
            if not result.ok:
                break
            refined = self.flow_stage.fit_with_prior(target, live, result.T_live_demo, f"{result.stage}+refine")
            if quality(refined) <= quality(result):
                break
            result = refined
        return result
