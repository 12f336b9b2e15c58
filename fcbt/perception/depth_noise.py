"""How noisy an RGB-D camera's depth is: an axial noise model, and depth-edge detection.

The axial (along the ray) noise of structured-light and stereo depth grows with the square of the
depth: ``sigma_z(z) = sigma_0_m + quadratic_per_m * z**2``. FrameAlign turns it into each
correspondence's inlier threshold and finds depth discontinuities (where depth cameras return
"flying pixels" between the foreground and the background) with it.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class DepthNoise:
    """Axial depth noise ``sigma_z(z) = sigma_0_m + quadratic_per_m * z**2`` (metres; z in metres).

    The defaults (0.5 mm + 2e-3 /m z^2: 1.3 mm at 0.4 m, 2.5 mm at 1 m, 8.5 mm at 2 m) lie at or above
    the common wrist and hand-held RGB-D cameras' noise, for a user who does not know their camera; a
    named camera's model is ``fcbt.hw.sensor.preset(name).depth_noise()``. ``DepthNoise(0, 0)``: perfect
    depth (the thresholds fall back to their millimetre floor).
    """

    sigma_0_m: float = 0.0005
    quadratic_per_m: float = 0.002

    def __post_init__(self) -> None:
        if self.sigma_0_m < 0 or self.quadratic_per_m < 0:
            raise ValueError(f"depth noise terms must be >= 0, got {self.sigma_0_m} and {self.quadratic_per_m}")

    def sigma_m(self, depth_m: np.ndarray) -> np.ndarray:
        """The axial noise (one standard deviation, metres) at each depth."""
        depth = np.asarray(depth_m, dtype=np.float64)
        return self.sigma_0_m + self.quadratic_per_m * depth**2


def depth_edges(depth: np.ndarray, noise: DepthNoise, min_jump_m: float, jump_sigmas: float) -> np.ndarray:
    """HxW mask of pixels at depth discontinuities: where the depth range over the pixel's 3x3
    neighbourhood exceeds ``max(min_jump_m, jump_sigmas * sigma_z(z))``. A neighbour without depth
    counts as a jump, so the rims of depth holes are edges too; invalid pixels are not edges."""
    valid = np.isfinite(depth) & (depth > 0)
    filled = np.where(valid, depth, np.float32(0.0)).astype(np.float32)
    kernel = np.ones((3, 3), np.uint8)
    highest = cv2.dilate(filled, kernel, borderType=cv2.BORDER_REPLICATE)
    lowest = cv2.erode(np.where(valid, filled, np.float32(np.inf)), kernel, borderType=cv2.BORDER_REPLICATE)
    hole_nearby = cv2.erode(valid.astype(np.uint8), kernel, borderType=cv2.BORDER_REPLICATE) == 0
    jump = np.maximum(np.float32(min_jump_m), np.float32(jump_sigmas) * noise.sigma_m(filled).astype(np.float32))
    return valid & ((highest - lowest > jump) | hole_nearby)
