"""One visual-servo step: from an alignment's ``T_live_demo`` to the TCP motion to send, and back to a prior.

Used by the ``servo`` leaf and by every program that servos a camera with FrameAlign, so that the
convergence test, the gain, the step limits and the warm start are the same everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fcbt.perception import se3

AXES = ("x", "y", "z", "roll", "pitch", "yaw")


@dataclass(frozen=True)
class ServoGains:
    """How a servo step moves: the fraction ``gain`` of the remaining motion, at most ``max_step_mm`` /
    ``max_step_deg`` per step, converged under ``threshold_mm`` and ``threshold_deg``; only the TCP-frame
    ``axes`` are servoed, and ``copy_height`` brings the TCP's base-frame height to the demo's instead."""

    gain: float
    threshold_mm: float
    threshold_deg: float
    max_step_mm: float
    max_step_deg: float
    axes: tuple[str, ...] = AXES
    copy_height: bool = False


@dataclass(frozen=True)
class ServoStep:
    """One step: the remaining TCP motion ``T_tcp_goal`` and its size, whether that is under the
    thresholds, and the gain-scaled, clipped ``T_tcp_step`` to send (``clipped``: a limit cut it)."""

    T_tcp_goal: np.ndarray
    error_mm: float
    error_deg: float
    converged: bool
    T_tcp_step: np.ndarray
    clipped: bool


def restrict_to_axes(T_tcp_motion: np.ndarray, axes: tuple[str, ...]) -> np.ndarray:
    """A TCP motion with the translation and rotation-vector components of the other axes removed."""
    keep = np.array([axis in axes for axis in AXES])
    rotvec = se3.rotvec_of(T_tcp_motion)
    translation = T_tcp_motion[:3, 3].copy()
    translation[~keep[:3]] = 0.0
    rotvec[~keep[3:]] = 0.0
    return se3.from_rotvec(rotvec, translation)


def goal_motion(
    T_live_demo: np.ndarray,
    T_tcp_cam: np.ndarray,
    gains: ServoGains,
    T_base_tcp_live: np.ndarray | None = None,
    T_base_tcp_demo: np.ndarray | None = None,
) -> np.ndarray:
    """The TCP motion ``T_tcp_tcpgoal`` that brings the camera to the demo's view, restricted to the
    servoed axes (and with the demo's height copied when asked: then both base poses are needed)."""
    T_tcp_goal = restrict_to_axes(T_tcp_cam @ T_live_demo @ se3.invert(T_tcp_cam), gains.axes)
    rotvec = se3.rotvec_of(T_tcp_goal)
    translation = T_tcp_goal[:3, 3].copy()
    if gains.copy_height:
        if T_base_tcp_live is None or T_base_tcp_demo is None:
            raise ValueError("copy_height needs the live and the demo TCP poses in the base frame")
        R_base_tcp = T_base_tcp_live[:3, :3]
        translation_base = R_base_tcp @ translation
        translation_base[2] = T_base_tcp_demo[2, 3] - T_base_tcp_live[2, 3]
        translation = R_base_tcp.T @ translation_base
    return se3.from_rotvec(rotvec, translation)


def servo_step(
    T_live_demo: np.ndarray,
    T_tcp_cam: np.ndarray,
    gains: ServoGains,
    T_base_tcp_live: np.ndarray | None = None,
    T_base_tcp_demo: np.ndarray | None = None,
) -> ServoStep:
    """The step towards the demo view for an alignment ``T_live_demo`` (see ``goal_motion``)."""
    T_tcp_goal = goal_motion(T_live_demo, T_tcp_cam, gains, T_base_tcp_live, T_base_tcp_demo)
    error_mm = se3.translation_norm(T_tcp_goal) * 1e3
    error_deg = float(np.rad2deg(se3.rotation_angle(T_tcp_goal)))
    T_tcp_step, clipped = se3.clip_transform(
        se3.scale_transform(T_tcp_goal, gains.gain),
        gains.max_step_mm * 1e-3,
        float(np.deg2rad(gains.max_step_deg)),
    )
    converged = error_mm < gains.threshold_mm and error_deg < gains.threshold_deg
    return ServoStep(T_tcp_goal, error_mm, error_deg, converged, T_tcp_step, clipped)


def prior_after_step(T_live_demo: np.ndarray, T_tcp_sent: np.ndarray, T_tcp_cam: np.ndarray) -> np.ndarray:
    """The alignment expected after the TCP moved by ``T_tcp_sent``: the next alignment's warm start."""
    T_cam_sent = se3.invert(T_tcp_cam) @ T_tcp_sent @ T_tcp_cam
    return se3.invert(T_cam_sent) @ T_live_demo


def is_motion(T: np.ndarray | None) -> bool:
    """Whether an alignment's transform can be moved by: a finite rigid 4x4 (anything else holds still)."""
    if T is None:
        return False
    T = np.asarray(T)
    return T.shape == (4, 4) and bool(np.all(np.isfinite(T))) and se3.is_rigid(T, atol=1e-4)
