"""How a demo's depth and mask frames are stored inside LeRobot's image features, both ways, losslessly.

Depth is LeRobot's raw depth image: a single-channel float32 TIFF (metres); fcbt packs it as a deflate
TIFF with the floating-point predictor, which PIL (and so LeRobot) reads like the raw one. Masks are
8-bit grey PNGs of object ids, which LeRobot reads as any single-channel image (ids / 255).
"""

from __future__ import annotations

import io

import numpy as np
import PIL.Image

TIFF_PREDICTOR_TAG = 317
FLOATING_POINT_PREDICTOR = 3


def depth_frame(depth: np.ndarray) -> np.ndarray:
    """A depth map (H, W) float32 metres as LeRobot's depth image frame (H, W, 1)."""
    return np.ascontiguousarray(np.asarray(depth, dtype=np.float32)[..., None])


def mask_frame(mask: np.ndarray) -> PIL.Image.Image:
    """A mask of object ids (H, W) as the 8-bit grey image LeRobot stores as PNG."""
    return PIL.Image.fromarray(np.ascontiguousarray(np.asarray(mask, dtype=np.uint8)), mode="L")


def compact_depth_tiff(tiff: bytes) -> bytes:
    """The same float32 depth frame as a deflate TIFF with the floating-point predictor (bit-exact)."""
    depth = decode_depth(tiff)
    packed = io.BytesIO()
    PIL.Image.fromarray(depth).save(
        packed,
        format="TIFF",
        compression="tiff_adobe_deflate",
        tiffinfo={TIFF_PREDICTOR_TAG: FLOATING_POINT_PREDICTOR},
    )
    if not np.array_equal(decode_depth(packed.getvalue()).view(np.uint32), depth.view(np.uint32)):
        raise ValueError("a depth frame did not survive TIFF packing bit for bit")
    return packed.getvalue()


def decode_depth(tiff: bytes) -> np.ndarray:
    """A stored depth frame as float32 (H, W); ValueError if it is not a single-channel float image."""
    with PIL.Image.open(io.BytesIO(tiff)) as image:
        if image.mode != "F":
            raise ValueError(f"a depth frame is a {image.mode} image, expected float32 (mode F)")
        return np.array(image, dtype=np.float32)


def decode_mask(png: bytes) -> np.ndarray:
    """A stored mask frame as uint8 (H, W); ValueError if it is not an 8-bit grey image."""
    with PIL.Image.open(io.BytesIO(png)) as image:
        if image.mode != "L":
            raise ValueError(f"a mask frame is a {image.mode} image, expected 8-bit grey (mode L)")
        return np.array(image, dtype=np.uint8)
