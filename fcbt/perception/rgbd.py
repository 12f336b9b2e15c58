"""An RGB-D frame from one camera, checked once on construction, and reading one from image files."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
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


def read_rgbd(rgb_path: str | Path, depth_path: str | Path, camera: CameraModel, depth_scale_m: float) -> RGBDFrame:
    """An RGB-D frame from a colour image file and a 16-bit depth image file (``depth_scale_m`` metres per
    unit); 0 and 65535 (a common "no reading" code) become invalid depth."""
    bgr = cv2.imread(str(rgb_path), cv2.IMREAD_COLOR)
    raw = cv2.imread(str(depth_path), cv2.IMREAD_UNCHANGED)
    if bgr is None or raw is None:
        raise FileNotFoundError(f"cannot read {rgb_path} or {depth_path}")
    if raw.dtype != np.uint16 or raw.ndim != 2:
        raise ValueError(f"{depth_path} is not a one-channel 16-bit depth image ({raw.dtype}, {raw.shape})")
    depth = np.where(raw == np.iinfo(np.uint16).max, 0, raw).astype(np.float32) * np.float32(depth_scale_m)
    return RGBDFrame(cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB), depth, camera)


def with_region_hidden(frame: RGBDFrame, region: np.ndarray, margin_px: int = 3) -> RGBDFrame:
    """The frame with a region (HxW bool), and ``margin_px`` around it, painted over from its surroundings and
    its depth made invalid: an alignment on it neither matches nor compares anything there."""
    size = 2 * margin_px + 1
    hidden = cv2.dilate(region.astype(np.uint8), np.ones((size, size), np.uint8))
    rgb = cv2.inpaint(frame.rgb, hidden, margin_px, cv2.INPAINT_TELEA)
    return RGBDFrame(rgb, np.where(hidden.astype(bool), np.float32(0.0), frame.depth), frame.camera)
