"""A flat synthetic scene for the look-alike tests: a wood-coloured table seen from above, with red blocks."""

import numpy as np

from fcbt.perception.camera import CameraModel
from fcbt.perception.rgbd import RGBDFrame

CAMERA = CameraModel.from_fov(np.deg2rad(60), 160, 120)
TABLE_M, BLOCK_TOP_M = 0.30, 0.275
RED = (190, 40, 45)


def table_frame(seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A wood-coloured table with grain-like noise, 0.3 m below the camera."""
    rng = np.random.default_rng(seed)
    grain = rng.normal(0.0, 12.0, (120, 1, 1)) + rng.normal(0.0, 6.0, (120, 160, 1))
    rgb = np.clip(np.array([200.0, 160.0, 115.0]) + grain, 0, 255).astype(np.uint8)
    return rgb, np.full((120, 160), TABLE_M, np.float32)


def with_blocks(blocks: list[tuple[int, int, int]], seed: int = 0) -> tuple[RGBDFrame, np.ndarray]:
    """The table with red square blocks (column, row of their centre, half side in pixels); the frame and a
    mask of the first block."""
    rgb, depth = table_frame(seed)
    mask = np.zeros(depth.shape, bool)
    for index, (u, v, half) in enumerate(blocks):
        rows, cols = slice(v - half, v + half + 1), slice(u - half, u + half + 1)
        rgb[rows, cols] = RED
        depth[rows, cols] = BLOCK_TOP_M
        if index == 0:
            mask[rows, cols] = True
    return RGBDFrame(rgb, depth, CAMERA), mask


def centre_cam(u: float, v: float, z: float = BLOCK_TOP_M) -> np.ndarray:
    return np.array([(u - CAMERA.cx) * z / CAMERA.fx, (v - CAMERA.cy) * z / CAMERA.fy, z])
