"""How a demo's depth and mask frames are stored inside LeRobot's image features, both ways, losslessly.

Depth is LeRobot's raw depth image: a single-channel float32 TIFF (metres); fcbt packs it as a deflate
TIFF with the floating-point predictor, which PIL (and so LeRobot) reads like the raw one.

A mask (schema 3) is a palette PNG: each pixel's index is its object id's code, the id's eight bits in
reverse order (``MASK_CODE``: 0 stays 0, the background; 1 is 128, 2 is 64, 3 is 192, ...), and the palette
gives each id its own colour (``MASK_COLOURS``). LeRobot's items give the codes (/ 255), which its viewer
shows as distinct greys, and whatever converts the PNG to RGB (its statistics, an image viewer) the colours;
fcbt reads the codes and turns them back into ids. Schema 2 stored the ids themselves, as 8-bit grey PNGs
(``decode_mask`` reads both).
"""

from __future__ import annotations

import colorsys
import io

import numpy as np
import PIL.Image

TIFF_PREDICTOR_TAG = 317
FLOATING_POINT_PREDICTOR = 3
MASK_CODE = np.array([int(f"{value:08b}"[::-1], 2) for value in range(256)], np.uint8)  # its own inverse
GOLDEN_HUE_STEP = 0.618034  # successive ids' hues as far apart as they can stay


def _id_colour(object_id: int) -> tuple[int, int, int]:
    if object_id == 0:
        return (0, 0, 0)
    red, green, blue = colorsys.hsv_to_rgb(((object_id - 1) * GOLDEN_HUE_STEP) % 1.0, 0.85, 1.0)
    return (round(red * 255), round(green * 255), round(blue * 255))


MASK_COLOURS = np.array([_id_colour(object_id) for object_id in range(256)], np.uint8)  # RGB of each id
MASK_PALETTE = MASK_COLOURS[MASK_CODE]  # RGB of each code, the PNG's palette


def depth_frame(depth: np.ndarray) -> np.ndarray:
    """A depth map (H, W) float32 metres as LeRobot's depth image frame (H, W, 1)."""
    return np.ascontiguousarray(np.asarray(depth, dtype=np.float32)[..., None])


def mask_frame(mask: np.ndarray) -> PIL.Image.Image:
    """A mask of object ids (H, W) as the palette image of their codes that LeRobot stores as PNG (the
    palette as long as the largest code needs)."""
    codes = MASK_CODE[np.asarray(mask, dtype=np.uint8)]
    image = PIL.Image.fromarray(np.ascontiguousarray(codes), mode="P")
    image.putpalette(MASK_PALETTE[: int(codes.max()) + 1].tobytes())
    return image


def ids_of_codes(codes: np.ndarray) -> np.ndarray:
    """The object ids (uint8) of stored mask codes (as LeRobot's items give them, times 255)."""
    return MASK_CODE[np.asarray(codes, dtype=np.uint8)]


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
    """A stored mask frame as object ids, uint8 (H, W): a palette image of codes, or (schema 2) an 8-bit grey
    image of ids; ValueError if it is neither."""
    with PIL.Image.open(io.BytesIO(png)) as image:
        if image.mode == "P":
            return ids_of_codes(np.array(image, dtype=np.uint8))
        if image.mode == "L":
            return np.array(image, dtype=np.uint8)
        raise ValueError(f"a mask frame is a {image.mode} image, expected a palette (mode P) or grey (mode L) one")
