"""The one safety layer every commanded TCP motion passes through, whatever the robot.

A motion is a relative TCP move ``T_tcp_tcpnext`` (in the current TCP frame). Non-finite or
non-rigid commands are rejected (the robot holds still); a step over the per-step translation or
rotation limit is shortened to the limit; a target outside the workspace box is pulled back onto
its boundary. Every change is reported, never silently passed on.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fcbt.perception import se3


@dataclass(frozen=True)
class SafetyLimits:
    """Per-step limits and the workspace box of the TCP position in the robot base frame (metres, radians)."""

    max_step_translation_m: float = 0.02
    max_step_rotation_rad: float = float(np.deg2rad(5.0))
    workspace_min_base_m: tuple[float, float, float] = (-1.0, -1.0, 0.0)
    workspace_max_base_m: tuple[float, float, float] = (1.0, 1.0, 1.5)

    def __post_init__(self) -> None:
        if self.max_step_translation_m <= 0 or self.max_step_rotation_rad <= 0:
            raise ValueError("safety step limits must be positive")
        if np.any(np.asarray(self.workspace_min_base_m) >= np.asarray(self.workspace_max_base_m)):
            raise ValueError(
                f"workspace box is empty: min {self.workspace_min_base_m} is not below max {self.workspace_max_base_m}"
            )


@dataclass(frozen=True)
class MotionReport:
    """What the safety layer made of one command.

    T_tcp_requested: the command as given (None if it was not a 4x4 matrix); T_tcp_sent: what may be
    sent (identity when rejected); clipped/rejected and the reasons why.
    """

    T_tcp_requested: np.ndarray | None
    T_tcp_sent: np.ndarray
    clipped: bool = False
    rejected: bool = False
    reasons: tuple[str, ...] = field(default_factory=tuple)


class SafetyLayer:
    """Checks, clips and reports relative TCP motions against ``SafetyLimits``."""

    def __init__(self, limits: SafetyLimits = SafetyLimits()) -> None:
        self.limits = limits

    def check(self, T_base_tcp: np.ndarray, T_tcp_motion: np.ndarray) -> MotionReport:
        """The safe version of moving the TCP, now at ``T_base_tcp``, by ``T_tcp_motion`` (in the TCP frame)."""
        motion = np.asarray(T_tcp_motion, dtype=float)
        if motion.shape != (4, 4):
            return MotionReport(None, np.eye(4), rejected=True, reasons=(f"command has shape {motion.shape}, not 4x4",))
        if not np.all(np.isfinite(motion)):
            return MotionReport(motion, np.eye(4), rejected=True, reasons=("command is not finite",))
        if not se3.is_rigid(motion, atol=1e-6):
            return MotionReport(motion, np.eye(4), rejected=True, reasons=("command is not a rigid transform",))
        limits = self.limits
        reasons = []
        sent, clipped = se3.clip_transform(motion, limits.max_step_translation_m, limits.max_step_rotation_rad)
        if clipped:
            requested = (
                f"{se3.translation_norm(motion) * 1e3:.1f} mm / {np.rad2deg(se3.rotation_angle(motion)):.1f} deg"
            )
            limit = f"{limits.max_step_translation_m * 1e3:.1f} mm / {np.rad2deg(limits.max_step_rotation_rad):.1f} deg"
            reasons.append(f"step of {requested} clipped to {limit}")
        target_base = (T_base_tcp @ sent)[:3, 3]
        inside = np.clip(target_base, limits.workspace_min_base_m, limits.workspace_max_base_m)
        if not np.allclose(inside, target_base):
            reasons.append(f"target {np.round(target_base, 3).tolist()} m outside the workspace, held at its boundary")
            sent = sent.copy()
            sent[:3, 3] = T_base_tcp[:3, :3].T @ (inside - T_base_tcp[:3, 3])
            clipped = True
        return MotionReport(motion, sent, clipped=clipped, reasons=tuple(reasons))
