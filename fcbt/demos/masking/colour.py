"""Refine object masks at their boundary with a graph cut on colour (OpenCV's GrabCut)."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class ColourRefineConfig:
    """``band_px``: how far from a depth mask's boundary the colour may move it, either way; ``iterations``
    of GrabCut; ``margin_px`` of context around each object for its colour models; ``enabled``: False
    keeps the depth masks as they are."""

    enabled: bool = True
    band_px: int = 3
    iterations: int = 2
    margin_px: int = 40


def _box(mask: np.ndarray, margin: int) -> tuple[slice, slice]:
    rows, cols = np.nonzero(mask)
    height, width = mask.shape
    return (
        slice(max(0, rows.min() - margin), min(height, rows.max() + margin + 1)),
        slice(max(0, cols.min() - margin), min(width, cols.max() + margin + 1)),
    )


def refine_with_colour(
    rgb: np.ndarray,
    mask: np.ndarray,
    config: ColourRefineConfig = ColourRefineConfig(),
    undecided: np.ndarray | None = None,
) -> np.ndarray:
    """The object-id ``mask`` with each object's boundary moved to the colour edge within ``band_px``: pixels
    deep inside stay the object's, pixels beyond the band or inside another object stay not its. ``undecided``
    pixels (those without depth) near an object, out to ``margin_px``, are its or not by colour alone."""
    if not config.enabled:
        return mask.copy()
    refined = mask.copy()
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * config.band_px + 1, 2 * config.band_px + 1))
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    for object_id in np.unique(mask[mask > 0]):
        mine = (mask == object_id).astype(np.uint8)
        rows, cols = _box(mine, config.margin_px + config.band_px)
        inner = cv2.erode(mine[rows, cols], kernel).astype(bool)
        outer = cv2.dilate(mine[rows, cols], kernel).astype(bool)
        others = (mask[rows, cols] > 0) & (mask[rows, cols] != object_id)
        if not inner.any():
            continue
        labels = np.full(inner.shape, cv2.GC_BGD, np.uint8)
        labels[outer] = cv2.GC_PR_BGD
        if undecided is not None:
            labels[undecided[rows, cols] & (mask[rows, cols] == 0)] = cv2.GC_PR_BGD
        labels[mine[rows, cols].astype(bool)] = cv2.GC_PR_FGD
        labels[inner] = cv2.GC_FGD
        labels[others] = cv2.GC_BGD
        if not (labels == cv2.GC_BGD).any():
            continue
        background, foreground = np.zeros((1, 65)), np.zeros((1, 65))
        cv2.setRNGSeed(int(object_id))  # GrabCut's k-means starts from OpenCV's global generator
        cv2.grabCut(
            np.ascontiguousarray(bgr[rows, cols]),
            labels,
            None,
            background,
            foreground,
            config.iterations,
            cv2.GC_INIT_WITH_MASK,
        )
        chosen = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
        window = refined[rows, cols]
        window[(window == object_id) & ~chosen] = 0
        window[chosen & (window == 0)] = object_id
    return refined
