"""How a table-top world places and shows its objects (``TableWorld``), and the named variations of it that
the built-in worlds offer."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

TEXTURES = ("textured", "plain")


@dataclass(frozen=True)
class TableWorld:
    """Randomisation and appearance of a table-top world.

    position_range_m, yaw_range_rad: each object is placed uniformly within +-these of its nominal
    spot and yaw; light_range: each reset scales the lights' brightness by a factor drawn from
    [1 - light_range, 1 + light_range] (0: fixed lighting); colour_range: each reset tints every
    geom of the manipulated object by per-channel factors drawn likewise (0: fixed colour);
    size_range: each reset scales the manipulated object (its geoms' sizes and offsets) by a factor
    drawn likewise, and sets it down on the table (0: fixed size); texture: "textured" or "plain";
    offset: (x m, y m, yaw rad) added to the placement of the object the task's first view is on (the
    manipulated object, or the fixture where the episode starts holding it), e.g. to record demos at
    spread placements. extras: the names of extra free boxes the scene adds (for perturbations such as
    distractors and occluders, ``fcbt.hw.sim.perturb``), parked on the floor away from the table at every
    reset until something sizes, colours and places them.
    """

    position_range_m: float = 0.04
    yaw_range_rad: float = float(np.deg2rad(20.0))
    light_range: float = 0.0
    colour_range: float = 0.0
    size_range: float = 0.0
    texture: str = "textured"
    offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    extras: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if len(set(self.extras)) != len(self.extras) or not all(isinstance(name, str) and name for name in self.extras):
            raise ValueError(f"extras must be distinct non-empty names, got {self.extras}")
        if len(self.offset) != 3 or not np.all(np.isfinite(self.offset)):
            raise ValueError(f"offset must be three finite numbers (x m, y m, yaw rad), got {self.offset}")
        if self.texture not in TEXTURES:
            raise ValueError(f"world texture must be one of {TEXTURES}, got {self.texture!r}")
        for name in ("light_range", "colour_range", "size_range"):
            if not 0.0 <= getattr(self, name) < 1.0:
                raise ValueError(f"{name} must be in [0, 1), got {getattr(self, name)}")


TABLE_VARIATIONS = {
    "default": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0))},
    "wide": {"position_range_m": 0.08, "yaw_range_rad": float(np.deg2rad(45.0))},
    "extreme": {"position_range_m": 0.12, "yaw_range_rad": float(np.deg2rad(90.0))},
    "lighting": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0)), "light_range": 0.3},
    "colour": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0)), "colour_range": 0.4},
    "size": {"position_range_m": 0.04, "yaw_range_rad": float(np.deg2rad(20.0)), "size_range": 0.2},
}
