"""The colour effects of a real camera applied to a rendered image, vectorised with numpy/OpenCV.

In order: motion blur along the image motion of the camera during the exposure, vignetting, exposure gain and
white balance (a slow per-frame drift), shot and read noise, 8-bit rounding and JPEG compression.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import cv2
import numpy as np
from scipy.special import ndtri

from fcbt.hw.sensor.presets import ColourEffects
from fcbt.perception import se3
from fcbt.perception.camera import CameraModel

BLUR_MIN_PX = 0.5  # image motion below this is not blurred
_FLOW_GRID_STEP_PX = 16


@dataclass(frozen=True)
class ColourDrift:
    """The current log exposure gain and per-channel log white-balance gains (0: as rendered)."""

    log_gain: float = 0.0
    log_white_balance: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def step(self, effects: ColourEffects, rng: np.random.Generator) -> ColourDrift:
        """The drift one frame later: AR(1) random walks that stay near 0."""
        r = effects.drift_mean_reversion
        noise = rng.standard_normal(4)
        gain = r * self.log_gain + effects.gain_drift_sigma * noise[0]
        white_balance = r * np.asarray(self.log_white_balance) + effects.white_balance_drift_sigma * noise[1:]
        return ColourDrift(float(gain), tuple(float(w) for w in white_balance))

    def channel_gains(self) -> np.ndarray:
        """The multiplicative gain of each of R, G, B."""
        return np.exp(self.log_gain + np.asarray(self.log_white_balance)).astype(np.float32)


def apply_colour(
    rgb: np.ndarray,
    effects: ColourEffects,
    drift: ColourDrift,
    blur_kernel: np.ndarray | None,
    rng: np.random.Generator,
) -> np.ndarray:
    """The colour image the camera would deliver for a rendered ``rgb`` (HxWx3 uint8 in and out)."""
    image = rgb if blur_kernel is None else blur(rgb, blur_kernel)
    height, width = rgb.shape[:2]
    gain = vignette(height, width, effects.vignetting)[:, :, None] * drift.channel_gains()[None, None, :]
    signal = image * gain
    signal += np.float32(0.5)
    out = np.clip(signal, 0, 255, out=signal).astype(np.uint8)
    if effects.full_well_e > 0:
        table = noisy_value_table(effects.full_well_e, effects.read_noise_e)
        out = np.take(table, (out.astype(np.uint16) << 8) | rng.integers(0, 256, out.shape, dtype=np.uint8))
    return out if effects.jpeg_quality is None else jpeg_round_trip(out, effects.jpeg_quality)


@lru_cache(maxsize=8)
def noisy_value_table(full_well_e: float, read_noise_e: float) -> np.ndarray:
    """Shot and read noise as a lookup: entry (value << 8) | k is ``value`` (0-255) plus its noise at the
    quantile (k + 1/2) / 256 of a normal distribution (Poisson in electrons, approximated as Gaussian), rounded.

    Noise is then clipped at 2.9 sigma; rounding the signal to 8 bits before it adds 0.29 DN of noise.
    """
    values = np.arange(256, dtype=np.float64)[:, None]
    quantiles = ndtri((np.arange(256) + 0.5) / 256)[None, :]
    dn_per_e = 255.0 / full_well_e
    sigma = np.sqrt(values * dn_per_e + (read_noise_e * dn_per_e) ** 2)
    table = np.clip(np.rint(values + sigma * quantiles), 0, 255).astype(np.uint8).ravel()
    table.setflags(write=False)
    return table


def blur(rgb: np.ndarray, kernel: np.ndarray) -> np.ndarray:
    """The image convolved with a blur kernel whose anchor is its centre, cropped to its non-zero part
    first (a line kernel filled in a square would cost its whole area)."""
    radius = kernel.shape[0] // 2
    rows, columns = np.nonzero(kernel)
    top, left = rows.min(), columns.min()
    cropped = np.ascontiguousarray(kernel[top : rows.max() + 1, left : columns.max() + 1])
    anchor = (int(radius - left), int(radius - top))
    return cv2.filter2D(rgb, -1, cropped, anchor=anchor, borderType=cv2.BORDER_REFLECT)


@lru_cache(maxsize=8)
def vignette(height: int, width: int, strength: float) -> np.ndarray:
    """Relative brightness over the image: 1 at the centre, 1 - strength at the corners (quadratic in radius)."""
    v, u = np.mgrid[0:height, 0:width].astype(np.float32)
    r2 = ((u - (width - 1) / 2) ** 2 + (v - (height - 1) / 2) ** 2) / (((width - 1) / 2) ** 2 + ((height - 1) / 2) ** 2)
    falloff = (1.0 - strength * r2).astype(np.float32)
    falloff.setflags(write=False)
    return falloff


def jpeg_round_trip(rgb: np.ndarray, quality: int) -> np.ndarray:
    """The image after JPEG compression at a quality (OpenCV's encoder, 4:2:0 chroma) and decompression."""
    ok, encoded = cv2.imencode(".jpg", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return cv2.cvtColor(cv2.imdecode(encoded, cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB)


def exposure_image_motion(depth: np.ndarray, camera: CameraModel, T_now_start: np.ndarray) -> np.ndarray:
    """Mean image motion (du, dv) in pixels of the scene between the start of the exposure and now.

    ``T_now_start`` is the camera pose at the start of the exposure in the current camera frame. Scene points
    are taken from the depth on a coarse grid (1 m where there is none).
    """
    grid = depth[::_FLOW_GRID_STEP_PX, ::_FLOW_GRID_STEP_PX]
    v, u = np.mgrid[0 : depth.shape[0] : _FLOW_GRID_STEP_PX, 0 : depth.shape[1] : _FLOW_GRID_STEP_PX]
    z = np.where(grid > 0, grid, 1.0).ravel()
    points_now = camera.unproject(u.ravel(), v.ravel(), z)
    u_start, v_start = camera.project(se3.transform_points(se3.invert(T_now_start), points_now))
    flow = np.stack([u_start - u.ravel(), v_start - v.ravel()], axis=1)
    flow = flow[np.all(np.isfinite(flow), axis=1)]
    return flow.mean(axis=0) if len(flow) else np.zeros(2)


def motion_blur_kernel(motion_px: np.ndarray) -> np.ndarray | None:
    """A linear blur kernel for an image that moved by ``motion_px`` (du, dv) during the exposure, or None
    below ``BLUR_MIN_PX``. The pixel at x integrates the scene seen at x - t * motion for t in [0, 1], so the
    blurred image is centred half-way through the exposure."""
    length = float(np.hypot(*motion_px))
    if length < BLUR_MIN_PX:
        return None
    radius = int(np.ceil(length)) + 1
    t = np.linspace(0.0, 1.0, int(np.ceil(2 * length)) + 2)
    x = radius - t * motion_px[0]
    y = radius - t * motion_px[1]
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = x - x0, y - y0
    kernel = np.zeros((2 * radius + 1, 2 * radius + 1), np.float32)
    for dx, dy, weight in ((0, 0, (1 - fx) * (1 - fy)), (1, 0, fx * (1 - fy)), (0, 1, (1 - fx) * fy), (1, 1, fx * fy)):
        np.add.at(kernel, (y0 + dy, x0 + dx), weight)
    return kernel / kernel.sum()
