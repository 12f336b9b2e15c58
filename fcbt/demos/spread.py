"""Placements to record several demos of one task at, spread around the nominal one, for ``choose_demo``."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Spread:
    """Where the object a task's first view is on stands in each demo of a spread recording: episode 0 at its
    nominal spot and yaw; the others turned by yaws spread evenly over +-``yaw_deg`` (alternating sides,
    nearest first) and, with ``position_mm``, moved by that much along a ring of directions."""

    yaw_deg: float = 60.0
    position_mm: float = 0.0

    def __post_init__(self) -> None:
        if not (np.isfinite(self.yaw_deg) and 0.0 <= self.yaw_deg <= 180.0):
            raise ValueError(f"the spread's yaw must be within 0..180 degrees, got {self.yaw_deg}")
        if not (np.isfinite(self.position_mm) and 0.0 <= self.position_mm <= 200.0):
            raise ValueError(f"the spread's position must be within 0..200 mm, got {self.position_mm}")

    def offsets(self, episodes: int) -> list[tuple[float, float, float]]:
        """Per episode, the (x m, y m, yaw rad) added to the nominal placement."""
        others = episodes - 1
        per_side = max((others + 1) // 2, 1)
        placed = [(0.0, 0.0, 0.0)]
        for index in range(1, episodes):
            rank, side = (index + 1) // 2, 1.0 if index % 2 else -1.0
            yaw = side * np.deg2rad(self.yaw_deg) * rank / per_side
            direction = 2 * np.pi * (index - 1) / max(others, 1)
            shift = self.position_mm * 1e-3 * np.array([np.cos(direction), np.sin(direction)])
            placed.append((float(shift[0]), float(shift[1]), float(yaw)))
        return placed
