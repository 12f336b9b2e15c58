"""Procedural textures (PNG bytes) for MuJoCo scenes that optical flow can lock on to."""

from __future__ import annotations

import cv2
import numpy as np


def fractal_noise(rng: np.random.Generator, size: int, octaves: int = 6, persistence: float = 0.6) -> np.ndarray:
    """A size x size field in [0, 1] of summed, smoothly upsampled random octaves (1/f-like)."""
    field = np.zeros((size, size), np.float32)
    amplitude, total = 1.0, 0.0
    for octave in range(octaves):
        cells = 2 ** (octave + 2)
        coarse = rng.random((cells, cells)).astype(np.float32)
        field += amplitude * cv2.resize(coarse, (size, size), interpolation=cv2.INTER_CUBIC)
        total += amplitude
        amplitude *= persistence
    field /= total
    return (field - field.min()) / max(float(np.ptp(field)), 1e-6)


def colour_texture(
    rng: np.random.Generator, size: int = 512, contrast: float = 1.0, marks: int = 60, mark_size: int | None = None
) -> np.ndarray:
    """An HxWx3 uint8 texture: fractal noise between two random colours, with random strokes and dots.

    contrast scales how far the pattern departs from the mean colour (1 = rich, 0 = flat colour);
    mark_size is the largest dot radius in texels (strokes run up to four times as long), size // 24 by default.
    """
    mark_size = mark_size or max(size // 24, 3)
    noise = fractal_noise(rng, size)
    colour_a, colour_b = rng.uniform(30, 230, size=3), rng.uniform(30, 230, size=3)
    image = colour_a * (1 - noise[..., None]) + colour_b * noise[..., None]
    canvas = image.astype(np.float32)
    for _ in range(marks):
        colour = tuple(float(c) for c in rng.uniform(0, 255, size=3))
        centre = tuple(int(c) for c in rng.integers(0, size, size=2))
        if rng.random() < 0.5:
            end = tuple(int(c) for c in np.array(centre) + rng.integers(-4 * mark_size, 4 * mark_size, size=2))
            cv2.line(canvas, centre, end, colour, int(rng.integers(1, 6)), cv2.LINE_AA)
        else:
            cv2.circle(canvas, centre, int(rng.integers(2, mark_size)), colour, -1, cv2.LINE_AA)
    mean = canvas.reshape(-1, 3).mean(axis=0)
    canvas = mean + contrast * (canvas - mean)
    return np.clip(canvas, 0, 255).astype(np.uint8)


def png_bytes(rgb: np.ndarray) -> bytes:
    """PNG encoding of an RGB image."""
    ok, encoded = cv2.imencode(".png", cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR))
    if not ok:
        raise ValueError("PNG encoding failed")
    return encoded.tobytes()
