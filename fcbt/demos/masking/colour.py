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
    deep inside stay the object's, pixels beyond the band or inside another object stay not its. Pieces of
    ``undecided`` pixels (those without depth) near an object, out to ``margin_px``, and no larger than it are
    its or not by colour alone; a pixel two objects claim goes to the one whose mean colour is nearest."""
    if not config.enabled:
        return mask.copy()
    undecided = np.zeros(mask.shape, bool) if undecided is None else undecided & (mask == 0)
    pieces = _Pieces(undecided)
    refined = mask.copy()
    claims: dict[int, np.ndarray] = {}
    bgr = cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    for object_id in np.unique(mask[mask > 0]):
        chosen = _graph_cut(bgr, mask, int(object_id), pieces, config)
        if chosen is None:
            continue
        refined[(mask == object_id) & ~chosen] = 0
        claims[int(object_id)] = chosen & (mask == 0)
    _settle_claims(rgb, mask, refined, claims)
    return refined


def _graph_cut(
    bgr: np.ndarray, mask: np.ndarray, object_id: int, undecided: _Pieces, config: ColourRefineConfig
) -> np.ndarray | None:
    """The pixels GrabCut gives the object, from its depth mask (sure inside, probable at the boundary band and
    in the ``undecided`` gaps of it, sure not beyond them and on other objects); None if it has no inside."""
    kernel = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * config.band_px + 1, 2 * config.band_px + 1))
    mine = (mask == object_id).astype(np.uint8)
    rows, cols = _box(mine, config.margin_px + config.band_px)
    inner = cv2.erode(mine[rows, cols], kernel).astype(bool)
    if not inner.any():
        return None
    labels = np.full(inner.shape, cv2.GC_BGD, np.uint8)
    labels[cv2.dilate(mine[rows, cols], kernel).astype(bool)] = cv2.GC_PR_BGD
    labels[undecided.no_larger_than(np.count_nonzero(mine))[rows, cols]] = cv2.GC_PR_FGD
    labels[mine[rows, cols].astype(bool)] = cv2.GC_PR_FGD
    labels[inner] = cv2.GC_FGD
    labels[(mask[rows, cols] > 0) & (mask[rows, cols] != object_id)] = cv2.GC_BGD
    if not (labels == cv2.GC_BGD).any():
        return None
    background, foreground = np.zeros((1, 65)), np.zeros((1, 65))
    cv2.setRNGSeed(object_id)  # GrabCut's k-means starts from OpenCV's global generator
    cv2.grabCut(
        np.ascontiguousarray(bgr[rows, cols]),
        labels,
        None,
        background,
        foreground,
        config.iterations,
        cv2.GC_INIT_WITH_MASK,
    )
    chosen = np.zeros(mask.shape, bool)
    chosen[rows, cols] = (labels == cv2.GC_FGD) | (labels == cv2.GC_PR_FGD)
    return chosen


class _Pieces:
    """The connected pieces of a frame's undecided pixels and their sizes."""

    def __init__(self, undecided: np.ndarray) -> None:
        count, self.labels = cv2.connectedComponents(undecided.astype(np.uint8), connectivity=8)
        self.sizes = np.bincount(self.labels.reshape(-1), minlength=count)

    def no_larger_than(self, pixels: int) -> np.ndarray:
        """The pieces of at most ``pixels`` pixels (gaps in an object's depth, not a frame without depth)."""
        small = np.flatnonzero(self.sizes <= pixels)
        return np.isin(self.labels, small[small > 0])


def _settle_claims(rgb: np.ndarray, mask: np.ndarray, refined: np.ndarray, claims: dict[int, np.ndarray]) -> None:
    """Give each pixel that objects claimed beyond their depth masks to the one claimant whose mean colour (over
    its depth mask) is nearest the pixel's."""
    if not claims:
        return
    ids = list(claims)
    claimed = np.stack([claims[i] for i in ids])
    contested = claimed.any(axis=0)
    if not contested.any():
        return
    lab = cv2.cvtColor(rgb, cv2.COLOR_RGB2LAB).astype(np.float32)
    means = np.stack([lab[mask == i].mean(axis=0) for i in ids])
    distances = np.linalg.norm(lab[contested][None, :, :] - means[:, None, :], axis=2)
    distances[~claimed[:, contested]] = np.inf
    refined[contested] = np.array(ids, np.uint8)[np.argmin(distances, axis=0)]
