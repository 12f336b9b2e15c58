"""FrameAlign's refinement on the live depth: a fit moved onto the live depth surface (depth_refine.py), at the
noise scale the fit's own consensus chose, and judged by it (decision.py, rule 4)."""

from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.align_result import AlignResult, AlignStatus, AlignTarget, LiveFrame
from fcbt.perception.appearance import AppearanceCheck
from fcbt.perception.decision import judge_depth
from fcbt.perception.depth_refine import DepthRefinement, refine_on_depth


class DepthStage:
    """Refines transforms on the live depth with the config's noise model and depth-edge test."""

    def __init__(self, config: FrameAlignConfig, appearance: AppearanceCheck) -> None:
        self.config, self.appearance = config, appearance

    def refine(
        self,
        target: AlignTarget,
        live: LiveFrame,
        T_live_demo: np.ndarray,
        noise_scale: float = 1.0,
        require_constrained: bool = False,
    ) -> tuple[DepthRefinement, float]:
        """A transform refined on the live depth, each point's threshold the noise model's times
        ``noise_scale``, and the appearance check's score of the refined one (NaN when there is none).
        With ``require_constrained`` (the depth alone must measure every motion) the normals are the live
        depth's own, as the test of whether it does is taken on them (the averaged surface serves the
        refinement of a fit the image has measured)."""
        config = self.config
        start = time.perf_counter()

        def thresholds(depth_demo: np.ndarray, depth_live: np.ndarray) -> np.ndarray:
            return noise_scale * config.inlier_thresholds(depth_demo, depth_live, config.ransac.inlier_threshold_m)

        def max_jump_m(depth: np.ndarray) -> np.ndarray:
            sigma_m = noise_scale * config.noise.sigma_m(depth)
            return np.maximum(config.edge_min_jump_m, config.edge_jump_sigmas * sigma_m)

        refine_config = config.depth_refine
        if require_constrained:
            refine_config = replace(refine_config, surface_mean=False)
        refined = refine_on_depth(
            target.points_demo,
            live.frame,
            T_live_demo,
            thresholds,
            refine_config,
            require_constrained,
            max_jump_m if config.drop_depth_edges else None,
        )
        ncc = float("nan")
        if refined.T_live_demo is not None:
            ncc = self.appearance.ncc(target, live.frame, refined.T_live_demo, live.gray)
        live.timings["depth_refine"] = live.timings.get("depth_refine", 0.0) + (time.perf_counter() - start) * 1e3
        return refined, ncc

    def refine_result(self, target: AlignTarget, live: LiveFrame, result: AlignResult) -> AlignResult:
        """The result refined on the live depth (stage "+depth"); unchanged where the refinement is
        declined, and inconsistent where the fit disagrees with the live depth."""
        config = self.config
        if config.depth_refine is None or not config.live_depth or not result.ok:
            return result
        refined, ncc = self.refine(target, live, result.T_live_demo, result.noise_scale)
        verdict = judge_depth(refined)
        if not verdict.ok:
            return replace(result, status=verdict.status, reason=verdict.reason, T_live_demo=None)
        if refined.T_live_demo is None or (config.min_appearance_ncc is not None and ncc < config.min_appearance_ncc):
            return result
        return replace(result, T_live_demo=refined.T_live_demo, stage=f"{result.stage}+depth", appearance_ncc=ncc)

    def prior_alone(self, target: AlignTarget, live: LiveFrame, prior: np.ndarray) -> AlignResult | None:
        """A warm start's fast path: the prior refined on the live depth alone, without flow (stage
        "prior:depth"), when the surface constrains every motion (on a plane the image must measure
        the in-plane ones), it agrees with the depth and the appearance check scores at least
        ``coarse_trigger_ncc``; None otherwise (the flow path runs instead)."""
        if self.config.depth_refine is None or not self.config.live_depth:
            return None
        refined, ncc = self.refine(target, live, prior, require_constrained=True)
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
