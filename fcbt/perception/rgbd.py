"""An RGB-D frame from one camera, checked once on construction."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcbt.perception.camera import CameraModel


@dataclass(frozen=True)
class RGBDFrame:
    """An RGB image (HxWx3 uint8), its depth map (HxW float32 metres, 0 = invalid) and the camera."""

    rgb: np.ndarray
    depth: np.ndarray
    camera: CameraModel

    def __post_init__(self) -> None:
        if self.rgb.ndim != 3 or self.rgb.shape[2] != 3 or self.rgb.dtype != np.uint8:
            raise ValueError(f"RGB must be HxWx3 uint8, got {self.rgb.shape} {self.rgb.dtype}")
        if self.depth.ndim != 2 or self.depth.dtype != np.float32:
            raise ValueError(f"depth must be HxW float32 metres, got {self.depth.shape} {self.depth.dtype}")
        self.camera.check_image(self.rgb, "RGB")
        self.camera.check_image(self.depth, "depth")

    def depth_at(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Depth at the nearest pixel of sub-pixel positions; 0 outside the image or where invalid."""
        height, width = self.depth.shape
        ui, vi = np.rint(u).astype(np.intp), np.rint(v).astype(np.intp)
        inside = (ui >= 0) & (ui < width) & (vi >= 0) & (vi < height)
        result = np.zeros(len(ui), np.float32)
        result[inside] = self.depth[vi[inside], ui[inside]]
        return np.where(np.isfinite(result), result, np.float32(0.0))

    @property
    def valid_depth(self) -> np.ndarray:
        """HxW mask of pixels with a usable depth."""
        return np.isfinite(self.depth) & (self.depth > 0)
