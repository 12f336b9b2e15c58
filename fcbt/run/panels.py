"""Tiles of a run's video, as RGB images: a title bar over each, mask outlines, the flow in colour with
its key, and a tile of text."""

from __future__ import annotations

import cv2
import numpy as np

TITLE_HEIGHT = 18
FONT = cv2.FONT_HERSHEY_SIMPLEX
OUTLINE_RGB = (0, 255, 255)  # cyan: stands out on the red, green and blue objects of the worlds
TITLE_BAR_RGB = (40, 40, 40)


def titled(image: np.ndarray, title: str, size: tuple[int, int]) -> np.ndarray:
    """``image`` (RGB) scaled to ``size`` (width, height) under a title bar."""
    width, height = size
    if image.shape[1] != width or image.shape[0] != height:
        image = cv2.resize(image, (width, height), interpolation=cv2.INTER_AREA)
    bar = np.empty((TITLE_HEIGHT, width, 3), np.uint8)
    bar[:] = TITLE_BAR_RGB
    cv2.putText(bar, fit_text(title, width), (4, TITLE_HEIGHT - 5), FONT, 0.4, (255, 255, 255), 1, cv2.LINE_AA)
    return np.vstack([bar, image])


def fit_text(text: str, width: int, scale: float = 0.4) -> str:
    """``text`` cut (with an ellipsis) to fit ``width`` pixels at ``scale``."""
    if cv2.getTextSize(text, FONT, scale, 1)[0][0] <= width - 8:
        return text
    while text and cv2.getTextSize(text + "...", FONT, scale, 1)[0][0] > width - 8:
        text = text[:-1]
    return text + "..."


def outlined(rgb: np.ndarray, mask: np.ndarray) -> np.ndarray:
    """A copy of ``rgb`` with the mask's outline drawn in a dark halo and the outline colour."""
    contours, _ = cv2.findContours(mask.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
    out = np.ascontiguousarray(rgb).copy()
    cv2.drawContours(out, contours, -1, (0, 0, 0), 3)
    cv2.drawContours(out, contours, -1, OUTLINE_RGB, 1)
    return out


def _colour(angle: np.ndarray, brightness: np.ndarray) -> np.ndarray:
    """RGB of hue ``angle`` (radians) and ``brightness`` (0..1, clipped), fully saturated."""
    hsv = np.empty((*angle.shape, 3), np.uint8)
    hsv[..., 0] = (angle * 90 / np.pi).astype(np.uint8)
    hsv[..., 1] = 255
    hsv[..., 2] = (np.clip(brightness, 0, 1) * 255).astype(np.uint8)
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2RGB)


def flow_colours(flow: np.ndarray) -> tuple[np.ndarray, float]:
    """A flow field (HxWx2, pixels) in colour: hue the direction, brightness the length up to its 99th
    percentile, which is returned with it (pixels, at least 1)."""
    magnitude, angle = cv2.cartToPolar(flow[..., 0].astype(np.float32), flow[..., 1].astype(np.float32))
    scale = max(float(np.percentile(magnitude, 99)), 1.0)
    return _colour(angle, magnitude / scale), scale


def flow_key(radius: int) -> np.ndarray:
    """The colour key of ``flow_colours``: a disc whose colour at each point is that of a flow pointing
    from the centre to it (image axes, y down), full brightness at the rim; black outside."""
    y, x = np.mgrid[-radius : radius + 1, -radius : radius + 1].astype(np.float32)
    magnitude, angle = cv2.cartToPolar(x, y)
    key = _colour(angle, magnitude / radius)
    key[magnitude > radius] = 0
    return key


def flow_tile(
    flow: np.ndarray | None, window: tuple[slice, slice] | None, shape: tuple[int, int], why_none: str = ""
) -> np.ndarray:
    """A demo -> live flow field in colour (``flow_colours``) placed at the window it was computed over,
    with its colour key and scale in the corner; where there is none, black with ``why_none`` written on it."""
    tile = np.zeros((*shape, 3), np.uint8)
    if flow is None or window is None:
        return text_tile(["no flow:", why_none], shape) if why_none else tile
    colours, scale = flow_colours(flow)
    tile[window] = colours
    radius = max(min(shape) // 10, 6)
    key = flow_key(radius)
    top, left = shape[0] - 2 * radius - 6, shape[1] - 2 * radius - 6
    region = tile[top : top + 2 * radius + 1, left : left + 2 * radius + 1]
    inside = key.any(axis=2)
    region[inside] = key[inside]
    label = f"rim {scale:.1f} px"
    (text_width, _), _ = cv2.getTextSize(label, FONT, 0.35, 1)
    cv2.putText(tile, label, (left - text_width - 4, shape[0] - 8), FONT, 0.35, (255, 255, 255), 1, cv2.LINE_AA)
    return tile


def text_tile(lines: list[str], shape: tuple[int, int]) -> np.ndarray:
    """Lines of white text on black, each cut to the tile's width."""
    tile = np.zeros((*shape, 3), np.uint8)
    for i, line in enumerate(lines):
        position = (6, 18 + 17 * i)
        if position[1] > shape[0] - 4:
            break
        cv2.putText(tile, fit_text(line, shape[1]), position, FONT, 0.42, (255, 255, 255), 1, cv2.LINE_AA)
    return tile
