"""The iiwa's Cartesian impedance: a spring and damper about each motion's path, in the tool frame.

As the Sunrise bridge sets it: ``setCartImpCtrl kx ky kz ka kb kc damping`` (translational stiffness along
the tool's x, y and z in N/m, rotational stiffness about its z (A), y (B) and x (C) in Nm/rad, one damping
ratio) makes every motion after it run in the iiwa's Cartesian impedance control mode, ``resetCartImpCtrl``
returns to position control. KUKA's ranges: 0 to 5000 N/m, 0 to 300 Nm/rad, damping 0.1 to 1.0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

MAX_TRANSLATIONAL_N_M = 5000.0
MAX_ROTATIONAL_NM_RAD = 300.0
MIN_DAMPING, MAX_DAMPING = 0.1, 1.0
SET_COMMAND = "setCartImpCtrl"
RESET_COMMAND = "resetCartImpCtrl"


@dataclass(frozen=True)
class CartesianImpedance:
    """Stiffness along (N/m) and about (Nm/rad) the tool frame's x, y and z, and the damping ratio."""

    translational_n_m: tuple[float, float, float]
    rotational_nm_rad: tuple[float, float, float]
    damping: float = 0.7

    def __post_init__(self) -> None:
        for name, values, high in (
            ("translational stiffness", self.translational_n_m, MAX_TRANSLATIONAL_N_M),
            ("rotational stiffness", self.rotational_nm_rad, MAX_ROTATIONAL_NM_RAD),
        ):
            if len(values) != 3 or not all(np.isfinite(v) and 0.0 <= v <= high for v in values):
                raise ValueError(f"Cartesian impedance: the {name} must be 3 numbers from 0 to {high:g}, got {values}")
        if not MIN_DAMPING <= self.damping <= MAX_DAMPING:
            raise ValueError(
                f"Cartesian impedance: damping must be from {MIN_DAMPING:g} to {MAX_DAMPING:g}, got {self.damping}"
            )

    def command(self) -> str:
        """The bridge's command line that sets this impedance (rotations in KUKA's A, B, C order: z, y, x)."""
        kx, ky, kz = self.translational_n_m
        krx, kry, krz = self.rotational_nm_rad
        numbers = (kx, ky, kz, krz, kry, krx, self.damping)
        return SET_COMMAND + " " + " ".join(f"{value:g}" for value in numbers)

    @classmethod
    def from_command_values(cls, values: list[float]) -> CartesianImpedance:
        """The impedance a ``setCartImpCtrl`` line's seven numbers set, as the bridge reads them (a damping
        outside its range is 1.0); ValueError for stiffness outside KUKA's ranges."""
        kx, ky, kz, ka, kb, kc, damping = values
        if not MIN_DAMPING <= damping <= MAX_DAMPING:
            damping = 1.0
        return cls((kx, ky, kz), (kc, kb, ka), damping)

    def stiffness_in_base(self, R_base_tcp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The translational (N/m) and rotational (Nm/rad) stiffness matrices in the base frame, for a tool
        at orientation ``R_base_tcp``."""
        translational = R_base_tcp @ np.diag(self.translational_n_m) @ R_base_tcp.T
        rotational = R_base_tcp @ np.diag(self.rotational_nm_rad) @ R_base_tcp.T
        return translational, rotational
