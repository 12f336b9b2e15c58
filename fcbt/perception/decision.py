"""FrameAlign's decision: whether a fit is returned, and if not, why. Every accept and decline rule is here.

A fit is returned only when all of these hold, in this order; the first that fails is the status and reason:

1. **A real consensus** (``no_consensus`` otherwise): the robust fit's inliers are a consensus that chance
   would give less than ``ransac.max_false_alarms`` times (the a-contrario test of consensus.py, at the
   inlier threshold the correspondences' own residuals chose), and at least ``ransac.min_points`` of them.
   No camera-specific number decides: the threshold follows the data, and no share of the correspondences
   has to agree. (Too few correspondences, or collinear ones, are ``too_few_points`` and ``degenerate``.)
   Without live depth the fit is pnp_fit.py's, with the same test on reprojection errors; it is also
   ``degenerate`` where its matches do not pin the pose (a small or flat patch, its tilt traded against its
   translation).
2. **A plausible view** (``degenerate`` otherwise): the fit turns the optical axis by at most
   ``max_view_change_deg`` (the points of a planar object fit a flip about an axis in their plane as well as
   the true motion).
3. **The live image agrees** (``inconsistent`` otherwise): the demo-mask pixels correlate with the live pixels
   the fit sends them to at least ``min_appearance_ncc`` (skipped on flat-coloured pixels), and, where
   ``max_chroma_shift`` is set, keep their colour (appearance.py). A consistent but wrong flow fails here.
4. **The live depth agrees** (``inconsistent`` otherwise; not asked without live depth): refined on the
   live depth (depth_refine.py) at the same data-chosen noise scale, enough of the points in view lie on the
   live surface and the depth moves the fit by no more than ``depth_refine.max_correction_deg`` /
   ``max_correction_m``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcbt.perception.align_config import FrameAlignConfig
from fcbt.perception.align_result import AlignStatus, AlignTarget, status_from_fit
from fcbt.perception.appearance import AppearanceCheck
from fcbt.perception.depth_refine import DepthRefinement
from fcbt.perception.rgbd import RGBDFrame
from fcbt.perception.rigid_fit import RigidFit


@dataclass(frozen=True)
class Verdict:
    """A fit's status and reason, with the appearance checks' scores (NaN where not measured)."""

    status: AlignStatus
    reason: str
    appearance_ncc: float = float("nan")
    chroma_shift: float = float("nan")

    @property
    def ok(self) -> bool:
        return self.status is AlignStatus.OK


def view_change_deg(T_live_demo: np.ndarray) -> float:
    """How far a transform turns the optical axis, degrees."""
    return float(np.rad2deg(np.arccos(np.clip(T_live_demo[2, 2], -1.0, 1.0))))


def judge_fit(
    fit: RigidFit,
    T_live_demo: np.ndarray | None,
    target: AlignTarget,
    live: RGBDFrame,
    live_gray: np.ndarray,
    appearance: AppearanceCheck,
    config: FrameAlignConfig,
) -> Verdict:
    """Rules 1 to 3 for a robust fit whose (refined) transform is ``T_live_demo``."""
    if not fit.ok or T_live_demo is None:
        return Verdict(status_from_fit(fit), fit.reason)
    turned = view_change_deg(T_live_demo)
    if turned > config.max_view_change_deg:
        reason = f"the fit turns the optical axis by {turned:.0f} deg > {config.max_view_change_deg}"
        return Verdict(AlignStatus.DEGENERATE, reason)
    ncc = appearance.ncc(target, live, T_live_demo, live_gray)
    shift = float("nan")
    if config.max_chroma_shift is not None:
        shift = appearance.chroma_shift(target, live, T_live_demo)
    if config.min_appearance_ncc is not None and ncc < config.min_appearance_ncc:
        reason = f"the fit does not explain the live image (NCC {ncc:.2f} < {config.min_appearance_ncc})"
        return Verdict(AlignStatus.INCONSISTENT, reason, ncc, shift)
    if config.max_chroma_shift is not None and not shift <= config.max_chroma_shift:
        reason = f"the fit maps the object onto other colours (chroma shift {shift:.2f} > {config.max_chroma_shift})"
        return Verdict(AlignStatus.INCONSISTENT, reason, ncc, shift)
    return Verdict(AlignStatus.OK, "", ncc, shift)


def judge_depth(refinement: DepthRefinement) -> Verdict:
    """Rule 4: whether the live depth lets a fit stand."""
    if refinement.disagrees:
        return Verdict(AlignStatus.INCONSISTENT, f"the fit disagrees with the live depth: {refinement.reason}")
    return Verdict(AlignStatus.OK, "")
