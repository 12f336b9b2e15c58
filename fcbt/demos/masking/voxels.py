"""A dense voxel grid over a box of space: which voxel a point falls in, in how many frames each voxel was
seen, and the connected groups of occupied voxels."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage


@dataclass(frozen=True)
class VoxelGrid:
    """Voxels of ``size_m`` from ``origin`` (the corner of voxel 0, 0, 0), ``shape`` voxels along x, y, z."""

    origin: np.ndarray
    size_m: float
    shape: tuple[int, int, int]

    @classmethod
    def around(cls, points: np.ndarray, size_m: float, margin: int = 2) -> VoxelGrid:
        """The grid that holds Nx3 ``points`` with ``margin`` voxels to spare on every side."""
        if len(points) == 0:
            return cls(np.zeros(3), size_m, (1, 1, 1))
        low = points.min(axis=0) - margin * size_m
        shape = np.ceil((points.max(axis=0) + margin * size_m - low) / size_m).astype(int) + 1
        return cls(low, size_m, (int(shape[0]), int(shape[1]), int(shape[2])))

    def flat_index(self, points: np.ndarray) -> np.ndarray:
        """The flat voxel index of each Nx3 point; -1 outside the grid."""
        cells = np.floor((points - self.origin) / self.size_m).astype(np.int64)
        inside = np.all((cells >= 0) & (cells < np.array(self.shape)), axis=1)
        flat = np.full(len(points), -1, np.int64)
        flat[inside] = np.ravel_multi_index(cells[inside].T, self.shape)
        return flat

    def lookup(self, values: np.ndarray, points: np.ndarray, outside=0) -> np.ndarray:
        """The grid ``values`` (an array of ``shape``) at each Nx3 point; ``outside`` beyond the grid."""
        flat = self.flat_index(points)
        result = np.full(len(points), outside, values.dtype)
        inside = flat >= 0
        result[inside] = values.reshape(-1)[flat[inside]]
        return result

    def centres(self, flat: np.ndarray) -> np.ndarray:
        """The Nx3 centres of voxels given by flat index."""
        cells = np.stack(np.unravel_index(flat, self.shape), axis=1)
        return self.origin + (cells + 0.5) * self.size_m


class FrameSupport:
    """How many frames saw each voxel of a grid (a point adds its voxel once per frame)."""

    def __init__(self, grid: VoxelGrid) -> None:
        self.grid = grid
        self._counts = np.zeros(grid.shape, np.int16)

    def add(self, points: np.ndarray) -> None:
        """One frame's points."""
        flat = np.unique(self.grid.flat_index(points))
        self._counts.reshape(-1)[flat[flat >= 0]] += 1

    def tolerant(self) -> np.ndarray:
        """The counts, each voxel's the largest among its 26 neighbours' and its own (a surface seen again
        with depth noise falls into a neighbouring voxel)."""
        return ndimage.maximum_filter(self._counts, size=3, mode="constant")


def connected_groups(occupied: np.ndarray, min_voxels: int) -> tuple[np.ndarray, int]:
    """Labels 1..n of the 26-connected groups of ``occupied`` voxels with at least ``min_voxels`` each (0
    elsewhere), and n."""
    labels, count = ndimage.label(occupied, structure=np.ones((3, 3, 3), bool))
    sizes = np.bincount(labels.reshape(-1), minlength=count + 1)
    keep = np.flatnonzero(sizes >= min_voxels)
    keep = keep[keep > 0]
    relabel = np.zeros(count + 1, np.int32)
    relabel[keep] = np.arange(1, len(keep) + 1)
    return relabel[labels], len(keep)
