"""A depth map averaged over a square window around each pixel, evaluated only at the pixels asked for.

The depth refinement takes its live normals on the live depth averaged over each pixel's neighbourhood
(see ``DepthRefineConfig.surface_mean``). It needs that average at a few thousand pixels per step, not
over the whole frame: summed-area tables of the depths, their squares and the valid pixels make each
window's mean and spread four look-ups, after two passes over the frame.
"""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np

JumpLimit = Callable[[np.ndarray], np.ndarray]
"""The largest depth step (metres) between neighbouring pixels of one surface, at each depth."""


class WindowMeanDepth:
    """Each valid depth of a map replaced by the mean of the valid depths within ``radius_px`` (a square
    window, clipped at the image border). Pixels without depth stay without; with ``max_jump_m``, a window
    whose depths spread more than a quarter of the largest step of one surface there (it straddles a depth
    discontinuity, whose two sides must not be blended) keeps the pixel's own depth."""

    def __init__(self, depth: np.ndarray, radius_px: int, max_jump_m: JumpLimit | None = None) -> None:
        valid = depth > 0
        self.depth = np.where(valid, depth, np.float32(0.0)).astype(np.float32)
        self.radius_px, self.max_jump_m = radius_px, max_jump_m
        self._sums = cv2.integral(self.depth, sdepth=cv2.CV_64F)
        self._squares = cv2.integral(self.depth * self.depth, sdepth=cv2.CV_64F) if max_jump_m is not None else None
        self._counts = cv2.integral(valid.astype(np.uint8), sdepth=cv2.CV_32S)

    def at(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The averaged depth (float64 metres, 0 = invalid) at integer pixels (u, v) inside the image."""
        height, width = self.depth.shape
        r = self.radius_px
        u0, u1 = np.clip(u - r, 0, width), np.clip(u + r + 1, 0, width)
        v0, v1 = np.clip(v - r, 0, height), np.clip(v + r + 1, 0, height)
        row0, row1 = v0 * (width + 1), v1 * (width + 1)  # the tables are (height + 1, width + 1)
        corners = row1 + u1, row0 + u1, row1 + u0, row0 + u0

        def window(table: np.ndarray) -> np.ndarray:
            flat = table.ravel()
            return flat.take(corners[0]) - flat.take(corners[1]) - flat.take(corners[2]) + flat.take(corners[3])

        own = self.depth.ravel().take(v * width + u).astype(np.float64)
        count = np.maximum(window(self._counts), 1)
        mean = window(self._sums) / count
        smoothed = own > 0
        if self._squares is not None and self.max_jump_m is not None:
            spread = np.sqrt(np.maximum(window(self._squares) / count - mean * mean, 0.0))
            smoothed &= spread <= 0.25 * self.max_jump_m(mean)
        return np.where(smoothed, mean, own)
