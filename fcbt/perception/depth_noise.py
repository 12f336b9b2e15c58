"""How noisy an RGB-D camera's depth is: an axial noise model.

The axial (along the ray) noise of structured-light and stereo depth grows with the square of the
depth: ``sigma_z(z) = sigma_0_m + quadratic_per_m * z**2``. FrameAlign turns it into each
correspondence's inlier threshold and tells depth discontinuities (where depth cameras return
"flying pixels" between the foreground and the background) from noise with it.
"""

from __future__ import annotations

from dataclasses import dataclass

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
