"""The depth effects of a real RGB-D sensor applied to rendered (noise-free) depth, vectorised with numpy/OpenCV.

In order: sideways jitter and flying (mixed) pixels at depth edges, axial noise growing with depth (optionally
correlated over a matching window), quantisation (disparity steps, then the output depth unit), missing depth
(outside the range, occlusion shadows of the projector or second imager, very dark, saturated or texture-less
surfaces, random dropout) and a small shift of depth against colour. Depth is float32 metres, 0 = invalid.
"""

from __future__ import annotations

import cv2
import numpy as np

from fcbt.hw.sensor.noise import fast_normal
from fcbt.hw.sensor.presets import DepthEffects
from fcbt.perception.camera import CameraModel

_SQUARE_3X3 = np.ones((3, 3), np.uint8)


def apply_depth(
    depth: np.ndarray, rgb: np.ndarray, camera: CameraModel, effects: DepthEffects, rng: np.random.Generator
) -> np.ndarray:
    """The depth map the sensor would report for a noise-free ``depth`` (and the colour image seen with it)."""
    ideal = np.where(np.isfinite(depth) & (depth > 0), depth, 0.0).astype(np.float32)
    valid = ideal > 0
    scale = camera.width / effects.native_width
    z = edge_effects(ideal, valid, effects, scale, rng)
    z = add_axial_noise(z, effects, scale, rng)
    z = quantise(z, effects)
    missing = ~valid | (z < effects.min_range_m) | (z > effects.max_range_m)
    if effects.shadow_baseline_m != 0.0:
        missing |= occlusion_shadow(ideal, camera.fx, effects.shadow_baseline_m, effects.shadow_needs_second_view_fov)
    missing |= appearance_dropout(rgb, effects, scale, rng)
    z = np.where(missing, np.float32(0.0), z).astype(np.float32)
    return shift_image(z, np.asarray(effects.registration_shift_px) * scale)


def edge_effects(
    z: np.ndarray, valid: np.ndarray, effects: DepthEffects, scale: float, rng: np.random.Generator
) -> np.ndarray:
    """Depth with its edges jittered sideways (lateral noise) and some edge pixels between the two surfaces."""
    z_far = cv2.dilate(z, _SQUARE_3X3)
    z_near = cv2.erode(np.where(valid, z, np.float32(np.inf)), _SQUARE_3X3)
    edge = valid & (z_far - z_near > effects.edge_jump_fraction * z)
    if not edge.any():
        return z
    out = z.copy()
    sigma_px = effects.lateral_sigma_px * scale
    if sigma_px > 0:
        reach = max(1, int(np.ceil(2.0 * sigma_px)))
        band = cv2.dilate(edge.view(np.uint8), np.ones((2 * reach + 1, 2 * reach + 1), np.uint8)).astype(bool)
        v, u = np.nonzero(band)
        dv, du = np.rint(rng.standard_normal((2, v.size), dtype=np.float32) * sigma_px).astype(np.intp)
        out[v, u] = z[np.clip(v + dv, 0, z.shape[0] - 1), np.clip(u + du, 0, z.shape[1] - 1)]
    if effects.flying_pixel_fraction > 0:
        v, u = np.nonzero(edge)
        fly = rng.random(v.size, dtype=np.float32) < effects.flying_pixel_fraction
        v, u = v[fly], u[fly]
        mix = rng.random(v.size, dtype=np.float32)
        out[v, u] = z_near[v, u] + mix * (z_far[v, u] - z_near[v, u])
    return out


def add_axial_noise(z: np.ndarray, effects: DepthEffects, scale: float, rng: np.random.Generator) -> np.ndarray:
    """Depth plus zero-mean noise of standard deviation a + b z^2, correlated over the sensor's window.

    The correlated field is unit-variance white noise box-filtered over k x k pixels and multiplied by k.
    """
    if effects.axial_sigma_a_m == 0.0 and effects.axial_sigma_b_per_m == 0.0:
        return z
    noise = fast_normal(rng, z.shape)
    window = max(1, int(round(effects.noise_correlation_px * scale)))
    if window > 1:
        noise = cv2.blur(noise, (window, window), borderType=cv2.BORDER_REFLECT) * np.float32(window)
    sigma = np.float32(effects.axial_sigma_a_m) + np.float32(effects.axial_sigma_b_per_m) * z * z
    return np.where(z > 0, z + sigma * noise, np.float32(0.0)).astype(np.float32)


def quantise(z: np.ndarray, effects: DepthEffects) -> np.ndarray:
    """Depth rounded to the sensor's disparity steps (1/z on a grid), then to its output depth unit."""
    out = z
    if effects.inverse_depth_step_per_m > 0:
        step, offset = np.float32(effects.inverse_depth_step_per_m), np.float32(effects.inverse_depth_offset_per_m)
        with np.errstate(divide="ignore", invalid="ignore"):
            inverse = offset + np.rint((1.0 / out - offset) / step) * step
            out = np.where((out > 0) & (inverse > 0), 1.0 / inverse, np.float32(0.0)).astype(np.float32)
    if effects.depth_unit_m > 0:
        unit = np.float32(effects.depth_unit_m)
        out = (np.rint(out / unit) * unit).astype(np.float32)
    return out


def occlusion_shadow(z: np.ndarray, fx: float, baseline_m: float, needs_fov: bool) -> np.ndarray:
    """Pixels a second viewpoint ``baseline_m`` along the camera's x axis cannot see (same intrinsics).

    With the viewpoint on +x a point at column u appears at u - fx b / z there; it is hidden when a pixel to
    its right maps to a column at or left of it (a running minimum from the right). A viewpoint on -x is the
    mirror image. ``needs_fov``: points that fall outside the second image are missing too.
    """
    if baseline_m < 0:
        return occlusion_shadow(z[:, ::-1], fx, -baseline_m, needs_fov)[:, ::-1]
    valid = z > 0
    seen_at = np.divide(np.float32(fx * baseline_m), z, out=np.zeros_like(z), where=valid)
    np.subtract(np.arange(z.shape[1], dtype=np.float32)[None, :], seen_at, out=seen_at)
    seen_at[~valid] = np.inf
    min_right_of = np.minimum.accumulate(seen_at[:, :0:-1], axis=1)[:, ::-1]  # over columns u+1 ... W-1
    hidden = np.zeros_like(valid)
    hidden[:, :-1] = valid[:, :-1] & (seen_at[:, :-1] >= min_right_of)
    if needs_fov:
        hidden |= valid & (seen_at < -0.5)
    return hidden


def appearance_dropout(rgb: np.ndarray, effects: DepthEffects, scale: float, rng: np.random.Generator) -> np.ndarray:
    """Pixels that lose depth because of how they look (very dark, saturated, texture-less) or at random.

    One uniform draw per pixel decides every cause, so each cause drops exactly its probability.
    """
    draw = rng.random(rgb.shape[:2], dtype=np.float32)
    missing = draw < effects.dropout_fraction
    if effects.dark_dropout > 0 or effects.textureless_dropout > 0:
        luma = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        if effects.dark_dropout > 0:
            missing |= (luma < effects.dark_luma) & (draw < effects.dark_dropout)
        if effects.textureless_dropout > 0:
            missing |= (local_std(luma, effects.textureless_window_px * scale) < effects.textureless_contrast) & (
                draw < effects.textureless_dropout
            )
    if effects.saturated_dropout > 0:
        brightest = np.maximum(np.maximum(rgb[:, :, 0], rgb[:, :, 1]), rgb[:, :, 2])
        missing |= (brightest >= effects.saturated_level) & (draw < effects.saturated_dropout)
    return missing


def local_std(image: np.ndarray, window_px: float) -> np.ndarray:
    """Standard deviation of an image over a square window around each pixel (box filters)."""
    window = max(3, int(round(window_px)) | 1)
    values = image.astype(np.float32)
    mean = cv2.blur(values, (window, window))
    mean_sq = cv2.blur(values * values, (window, window))
    return np.sqrt(np.maximum(mean_sq - mean * mean, 0.0))


def shift_image(image: np.ndarray, shift_px: np.ndarray) -> np.ndarray:
    """The image moved by (du, dv) pixels, nearest neighbour, 0 where nothing moves in: the value shown at
    pixel (u, v) is the one at (u - du, v - dv)."""
    if not np.any(shift_px):
        return image
    M = np.array([[1.0, 0.0, shift_px[0]], [0.0, 1.0, shift_px[1]]])
    size = (image.shape[1], image.shape[0])
    return cv2.warpAffine(image, M, size, flags=cv2.INTER_NEAREST, borderMode=cv2.BORDER_CONSTANT, borderValue=0)
