"""Sparse feature matching (SIFT or ORB) between a demo and a live image, for large motions and low overlap."""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np


@dataclass(frozen=True)
class FeatureConfig:
    """Feature detection and matching settings.

    detector: "sift" or "orb"; scale: image scale features are detected at; max_features: per image;
    ratio: Lowe's ratio test threshold; mask_dilation_px: the demo mask is grown by this much (at full
    resolution) before detection so that keypoints on the object's outline are kept;
    sift_contrast_threshold: SIFT's DoG contrast threshold (OpenCV's default is 0.04; lower keeps the
    weak-contrast keypoints that small or weakly textured objects have).
    """

    detector: str = "orb"
    scale: float = 1.0
    max_features: int = 3000
    ratio: float = 0.9
    mask_dilation_px: int = 9
    sift_contrast_threshold: float = 0.01

    def __post_init__(self) -> None:
        if self.detector not in ("sift", "orb"):
            raise ValueError(f"feature detector must be 'sift' or 'orb', got {self.detector!r}")
        if not 0.0 < self.scale <= 1.0:
            raise ValueError(f"feature scale must be in (0, 1], got {self.scale}")


@dataclass(frozen=True)
class Keypoints:
    """Keypoint pixel coordinates (Nx2, full resolution) and their descriptors."""

    uv: np.ndarray
    descriptors: np.ndarray | None


class FeatureMatcher:
    """Detects keypoints and matches them demo -> live with a ratio test."""

    def __init__(self, config: FeatureConfig = FeatureConfig()) -> None:
        self.config = config
        if config.detector == "sift":
            self._detector = cv2.SIFT_create(
                nfeatures=config.max_features, contrastThreshold=config.sift_contrast_threshold
            )
            self._matcher = cv2.BFMatcher(cv2.NORM_L2)
        else:
            self._detector = cv2.ORB_create(nfeatures=config.max_features)
            self._matcher = cv2.BFMatcher(cv2.NORM_HAMMING)

    def detect(self, rgb: np.ndarray, mask: np.ndarray | None = None) -> Keypoints:
        """Keypoints of an RGB image, inside ``mask`` (grown by the configured dilation) when given."""
        scale = self.config.scale
        gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
        detect_mask = None
        if mask is not None:
            size = 2 * self.config.mask_dilation_px + 1
            detect_mask = cv2.dilate(mask.astype(np.uint8), np.ones((size, size), np.uint8))
        if scale != 1.0:
            gray = cv2.resize(gray, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
            if detect_mask is not None:
                detect_mask = cv2.resize(detect_mask, gray.shape[::-1], interpolation=cv2.INTER_NEAREST)
        keypoints, descriptors = self._detector.detectAndCompute(gray, detect_mask)
        uv = np.array([k.pt for k in keypoints], dtype=float).reshape(-1, 2)
        uv = (uv + 0.5) / scale - 0.5
        return Keypoints(uv=uv, descriptors=descriptors)

    def match(self, demo: Keypoints, live: Keypoints) -> tuple[np.ndarray, np.ndarray]:
        """Matched pixel coordinates (demo Mx2, live Mx2) that pass the ratio test."""
        empty = np.zeros((0, 2))
        if demo.descriptors is None or live.descriptors is None or len(live.uv) < 2 or len(demo.uv) < 1:
            return empty, empty
        pairs = self._matcher.knnMatch(demo.descriptors, live.descriptors, k=2)
        good = [p[0] for p in pairs if len(p) == 2 and p[0].distance < self.config.ratio * p[1].distance]
        if not good:
            return empty, empty
        demo_index = np.array([m.queryIdx for m in good])
        live_index = np.array([m.trainIdx for m in good])
        return demo.uv[demo_index], live.uv[live_index]
