"""The one safety layer every commanded TCP motion passes through, whatever the robot and its mode.

A motion is a relative TCP move ``T_tcp_tcpnext`` (in the current TCP frame), given as a 4-vector,
a 6-vector or a 4x4 transform. Every command is validated first, by ``validate_command``, before a
backend's mode may project it (the 4-DoF top-down mode): anything that is not a real, finite, rigid
motion is rejected and the robot holds still. A step over the per-step translation or rotation limit
is shortened to the limit; a target outside the workspace box is pulled back onto its boundary, and a
TCP that is already outside the box returns towards it by at most one step per command. Every change
is reported, never silently passed on.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fcbt.errors import FcbtError
from fcbt.perception import se3

COMMAND_SHAPES = ((4,), (6,), (4, 4))
MAX_COMMAND_MAGNITUDE = 1e3  # metres or radians: no single relative step is anywhere near this
RIGID_ATOL = 1e-6


class UnsafeCommandError(FcbtError, ValueError):
    """A motion command that is not a real, finite, rigid TCP motion; the message says what is wrong."""


@dataclass(frozen=True)
class SafetyLimits:
    """Per-step limits and the workspace box of the TCP position in the robot base frame (metres, radians)."""

    max_step_translation_m: float = 0.02
    max_step_rotation_rad: float = float(np.deg2rad(5.0))
    workspace_min_base_m: tuple[float, float, float] = (-1.0, -1.0, 0.0)
    workspace_max_base_m: tuple[float, float, float] = (1.0, 1.0, 1.5)

    def __post_init__(self) -> None:
        steps = np.array([self.max_step_translation_m, self.max_step_rotation_rad], dtype=float)
        if not np.all(np.isfinite(steps)) or np.any(steps <= 0):
            raise ValueError("safety step limits must be positive finite numbers")
        low, high = np.asarray(self.workspace_min_base_m, float), np.asarray(self.workspace_max_base_m, float)
        if low.shape != (3,) or high.shape != (3,) or not np.all(np.isfinite(low) & np.isfinite(high)):
            raise ValueError("the workspace box corners must be three finite numbers each")
        if np.any(low >= high):
            raise ValueError(
                f"workspace box is empty: min {self.workspace_min_base_m} is not below max {self.workspace_max_base_m}"
            )


@dataclass(frozen=True)
class MotionReport:
    """What the safety layer made of one command.

    T_tcp_requested: the command as a transform (as given if it was a real 4x4 matrix that failed the
    checks; None if it was not even that); T_tcp_sent: what may be sent (identity when rejected);
    clipped/rejected and the reasons why.
    """

    T_tcp_requested: np.ndarray | None
    T_tcp_sent: np.ndarray
    clipped: bool = False
    rejected: bool = False
    reasons: tuple[str, ...] = field(default_factory=tuple)


def _real_array(command: object) -> np.ndarray:
    """The command as a float array; UnsafeCommandError if it does not hold real numbers only."""
    try:
        array = np.asarray(command)
    except (ValueError, TypeError, OverflowError) as error:
        raise UnsafeCommandError(f"command is not an array of numbers ({error})") from None
    if array.dtype.kind == "c":
        raise UnsafeCommandError("command has complex values; a motion is real")
    if array.dtype.kind not in "iuf":
        raise UnsafeCommandError(f"command holds {array.dtype} values, not real numbers")
    return array.astype(float)


def _rigidity_problem(T: np.ndarray) -> str | None:
    """What keeps a finite 4x4 matrix from being a rigid transform, or None if it is one."""
    if se3.is_rigid(T, atol=RIGID_ATOL):
        return None
    if not np.allclose(T[3], [0.0, 0.0, 0.0, 1.0], atol=RIGID_ATOL):
        return f"its last row is {T[3].tolist()}, not [0, 0, 0, 1]"
    det = float(np.linalg.det(T[:3, :3]))
    if abs(det) < RIGID_ATOL:
        return "its rotation block is singular (determinant 0)"
    if det < 0:
        return f"its rotation block is a reflection (determinant {det:.3g})"
    return f"its rotation block is not orthonormal (a scale or shear; determinant {det:.3g})"


def validate_command(command: object) -> np.ndarray:
    """The rigid ``T_tcp_tcpnext`` a command stands for, or UnsafeCommandError saying why it is none.

    A command is [dx, dy, dz, dyaw] (4-DoF, yaw about the TCP z axis), [dx, dy, dz, droll, dpitch,
    dyaw] as a rotation vector's components (6-DoF), or a 4x4 rigid transform; metres and radians,
    real and finite, each component at most ``MAX_COMMAND_MAGNITUDE``.
    """
    array = _real_array(command)
    if array.shape not in COMMAND_SHAPES:
        raise UnsafeCommandError(
            f"command has shape {array.shape}; a motion is a 4-vector, a 6-vector or a 4x4 transform"
        )
    if not np.all(np.isfinite(array)):
        raise UnsafeCommandError("command is not finite (NaN or infinity)")
    if np.max(np.abs(array)) > MAX_COMMAND_MAGNITUDE:
        raise UnsafeCommandError(f"command has a component beyond {MAX_COMMAND_MAGNITUDE:g}: not one step")
    if array.shape == (4,):
        return se3.from_rotvec([0.0, 0.0, array[3]], array[:3])
    if array.shape == (6,):
        return se3.from_rotvec(array[3:], array[:3])
    problem = _rigidity_problem(array)
    if problem is not None:
        raise UnsafeCommandError(f"command is not a rigid transform: {problem}")
    return array


def _as_matrix(command: object) -> np.ndarray | None:
    """A rejected command for its report: the real 4x4 matrix it is, or None."""
    try:
        array = np.asarray(command)
    except (ValueError, TypeError, OverflowError):
        return None
    return array.astype(float) if array.shape == (4, 4) and array.dtype.kind in "iuf" else None


def _rejected(command: object, reason: str) -> MotionReport:
    return MotionReport(_as_matrix(command), np.eye(4), rejected=True, reasons=(reason,))


class SafetyLayer:
    """Validates, clips and reports relative TCP motions against ``SafetyLimits``."""

    def __init__(self, limits: SafetyLimits = SafetyLimits()) -> None:
        self.limits = limits

    def check(
        self,
        T_base_tcp: np.ndarray,
        command: object,
        project: Callable[[np.ndarray], np.ndarray] | None = None,
    ) -> MotionReport:
        """The safe version of moving the TCP, now at ``T_base_tcp``, by ``command`` (in the TCP frame).

        ``project`` maps a validated motion onto the degrees of freedom a backend's mode allows; it only
        ever sees commands that passed ``validate_command``.
        """
        try:
            motion = validate_command(command)
            step = motion if project is None else validate_command(project(motion))
        except UnsafeCommandError as error:
            return _rejected(command, str(error))
        pose = np.asarray(T_base_tcp, dtype=float)
        if pose.shape != (4, 4) or not se3.is_rigid(pose, atol=RIGID_ATOL):
            return _rejected(command, "the TCP pose is not a finite rigid transform: holding still")
        sent, reasons = self._clip_step(step)
        sent, reasons = self._keep_in_workspace(pose, sent, reasons)
        return MotionReport(motion, sent, clipped=bool(reasons), reasons=tuple(reasons))

    def _clip_step(self, step: np.ndarray) -> tuple[np.ndarray, list[str]]:
        """The step shortened to the per-step limits, and why if it was."""
        limits = self.limits
        sent, clipped = se3.clip_transform(step, limits.max_step_translation_m, limits.max_step_rotation_rad)
        if not clipped:
            return sent, []
        requested = f"{se3.translation_norm(step) * 1e3:.1f} mm / {np.rad2deg(se3.rotation_angle(step)):.1f} deg"
        limit = f"{limits.max_step_translation_m * 1e3:.1f} mm / {np.rad2deg(limits.max_step_rotation_rad):.1f} deg"
        return sent, [f"step of {requested} clipped to {limit}"]

    def _keep_in_workspace(
        self, T_base_tcp: np.ndarray, sent: np.ndarray, reasons: list[str]
    ) -> tuple[np.ndarray, list[str]]:
        """The step with its target held inside the workspace box; from outside the box, one step back at most."""
        limits = self.limits
        position = T_base_tcp[:3, 3]
        target_base = (T_base_tcp @ sent)[:3, 3]
        inside = np.clip(target_base, limits.workspace_min_base_m, limits.workspace_max_base_m)
        if np.allclose(inside, target_base):
            return sent, reasons
        sent = sent.copy()
        sent[:3, 3] = T_base_tcp[:3, :3].T @ (inside - position)
        start_outside = np.any(position < limits.workspace_min_base_m) or np.any(position > limits.workspace_max_base_m)
        if not start_outside:
            return sent, [
                *reasons,
                f"target {np.round(target_base, 3).tolist()} m outside the workspace, held at its boundary",
            ]
        length = float(np.linalg.norm(sent[:3, 3]))
        if length > limits.max_step_translation_m:
            sent[:3, 3] *= limits.max_step_translation_m / length
        return sent, [
            *reasons,
            f"TCP at {np.round(position, 3).tolist()} m is outside the workspace: returning towards it by "
            f"{min(length, limits.max_step_translation_m) * 1e3:.1f} mm (at most one step per command)",
        ]
