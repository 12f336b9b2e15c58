"""The appearance checks: does a fit explain the live image where it sends the demo-mask pixels?

A consistent but wrong flow (the object left the flow's window, or the flow locked onto the background)
passes every geometric test; sampling the live image where the fit sends each demo-mask pixel and comparing
it with the demo catches it. The grey-level correlation (NCC) suits textured objects; on a flat-coloured
object it is mostly noise, and the chromaticity shift (colour without brightness) takes its place.
"""

from __future__ import annotations

import cv2
import numpy as np

from fcbt.perception import se3
from fcbt.perception.align_result import AlignTarget
from fcbt.perception.rgbd import RGBDFrame


class AppearanceCheck:
    """Scores a fit against the live image. blur_px: the Gaussian sigma grey images are smoothed with;
    min_contrast: demo pixels flatter than this (grey-level std) give no correlation (NaN); min_points:
    fewer demo pixels landing in the live image than this give no score (NaN)."""

    def __init__(self, blur_px: float, min_contrast: float, min_points: int) -> None:
        self.blur_px, self.min_contrast, self.min_points = blur_px, min_contrast, min_points

    def gray(self, rgb: np.ndarray) -> np.ndarray:
        """The float32 grey image the correlation compares, smoothed against aliasing and sub-pixel error."""
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY).astype(np.float32)
        return cv2.GaussianBlur(gray, (0, 0), self.blur_px) if self.blur_px > 0 else gray

    @staticmethod
    def mapped_into(
        target: AlignTarget, live: RGBDFrame, T_live_demo: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Where ``T_live_demo`` puts the demo-mask points in the live image (u, v) and which land inside it."""
        u, v = live.camera.project(se3.transform_points(T_live_demo, target.points_demo))
        inside = np.isfinite(u) & (u >= 0) & (u <= live.camera.width - 1) & (v >= 0) & (v <= live.camera.height - 1)
        return u, v, inside

    def ncc(
        self, target: AlignTarget, live: RGBDFrame, T_live_demo: np.ndarray, live_gray: np.ndarray | None = None
    ) -> float:
        """Correlation of the demo-mask pixels with the live pixels ``T_live_demo`` maps them to (NaN when the
        demo pixels are too flat to tell or too few of them land in the live image)."""
        if live_gray is None:
            live_gray = self.gray(live.rgb)
        u, v, inside = self.mapped_into(target, live, T_live_demo)
        if inside.sum() < self.min_points:
            return float("nan")
        demo_values = target.gray_demo[inside]
        if demo_values.std() < self.min_contrast:
            return float("nan")
        live_values = cv2.remap(
            live_gray, u[inside].astype(np.float32)[None], v[inside].astype(np.float32)[None], cv2.INTER_LINEAR
        )[0]
        demo_centred, live_centred = demo_values - demo_values.mean(), live_values - live_values.mean()
        denominator = float(np.sqrt((demo_centred**2).sum() * (live_centred**2).sum()))
        return float((demo_centred * live_centred).sum() / denominator) if denominator > 0 else 0.0

    def chroma_shift(self, target: AlignTarget, live: RGBDFrame, T_live_demo: np.ndarray) -> float:
        """L1 difference of the mean chromaticity of the demo-mask pixels and of the live pixels
        ``T_live_demo`` maps them to (NaN when too few of them land in the image)."""
        u, v, inside = self.mapped_into(target, live, T_live_demo)
        if inside.sum() < self.min_points:
            return float("nan")
        demo_rgb = target.demo.rgb[target.v[inside], target.u[inside]].astype(np.float64)
        live_rgb = live.rgb[v[inside].round().astype(np.intp), u[inside].round().astype(np.intp)].astype(np.float64)

        def chromaticity(rgb: np.ndarray) -> np.ndarray:
            return (rgb / np.maximum(rgb.sum(axis=1, keepdims=True), 1.0)).mean(axis=0)

        return float(np.abs(chromaticity(demo_rgb) - chromaticity(live_rgb)).sum())
