"""Carry object masks into the pixels of a frame that have no depth, along the optical flow from the
neighbouring frames (a camera too near for its minimum range, or dropouts on dark or shiny surfaces)."""

from __future__ import annotations

import cv2
import numpy as np

from fcbt.perception.flow import DISFlow

MAX_ROUND_TRIP_PX = 3.0


def _sampled(image: np.ndarray, flow: np.ndarray, interpolation: int) -> np.ndarray:
    """``image`` at each pixel plus its flow (0 beyond the border)."""
    height, width = flow.shape[:2]
    u, v = np.meshgrid(np.arange(width, dtype=np.float32), np.arange(height, dtype=np.float32))
    return cv2.remap(
        image, u + flow[..., 0], v + flow[..., 1], interpolation, borderMode=cv2.BORDER_CONSTANT, borderValue=0
    )


def _carried(mask: np.ndarray, there: np.ndarray, back: np.ndarray) -> np.ndarray:
    """A neighbouring frame's ``mask`` seen from this one, where the flow there and back returns within
    ``MAX_ROUND_TRIP_PX`` (elsewhere 0: no texture to follow, or hidden in one of the frames)."""
    round_trip = there + _sampled(back, there, cv2.INTER_LINEAR)
    reliable = np.linalg.norm(round_trip, axis=2) <= MAX_ROUND_TRIP_PX
    return np.where(reliable, _sampled(mask, there, cv2.INTER_NEAREST), 0).astype(mask.dtype)


def propagate_into_missing_depth(rgbs: list[np.ndarray], masks: np.ndarray, depth_valid: np.ndarray) -> np.ndarray:
    """The (N, H, W) masks with each frame's unlabelled pixels without depth given the id their flow finds in
    the previous frame, in time order, then from the next frame, in reverse (each pass sees the last one's);
    only where the flow is consistent both ways."""
    flow = DISFlow(preset="medium")
    flows: dict[tuple[int, int], np.ndarray] = {}

    def flow_of(a: int, b: int, last_use: bool) -> np.ndarray:
        """The flow from frame ``a`` to frame ``b``, computed once: the forward pass keeps it for the backward
        pass, which uses it last."""
        if (a, b) not in flows:
            flows[a, b] = flow.flow(rgbs[a], rgbs[b])
        return flows.pop((a, b)) if last_use else flows[a, b]

    result = masks.copy()
    count = len(result)
    for order in (range(1, count), range(count - 2, -1, -1)):
        for index in order:
            neighbour = index - 1 if order.step == 1 else index + 1
            missing = ~depth_valid[index] & (result[index] == 0)
            if not missing.any() or not result[neighbour].any():
                continue
            backward = order.step == -1
            there, back = flow_of(index, neighbour, backward), flow_of(neighbour, index, backward)
            carried = _carried(result[neighbour], there, back)
            result[index][missing] = carried[missing]
    return result
