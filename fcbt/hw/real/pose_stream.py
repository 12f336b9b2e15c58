"""The arm's recent TCP poses, each with the time it arrived, and the pose at any moment between them.

The Sunrise application streams its pose every 100 ms without a timestamp; the driver stamps each record
when it arrives and keeps the last few seconds here, so that a camera frame taken between two records is
paired with the pose interpolated at the frame's timestamp (translation linearly, rotation along the
shortest arc) rather than with whatever pose came last.
"""

from __future__ import annotations

import bisect
from collections import deque

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from fcbt.perception import se3

KEPT_S = 5.0


class PoseStream:
    """Timestamped ``T_base_tcp`` records (seconds, ``time.time``'s clock), oldest first; not thread-safe."""

    def __init__(self, kept_s: float = KEPT_S) -> None:
        self.kept_s = kept_s
        self._times: deque[float] = deque()
        self._poses: deque[np.ndarray] = deque()

    def add(self, time_s: float, T_base_tcp: np.ndarray) -> None:
        """Add a record (records arrive in time order; one older than the newest is ignored)."""
        if self._times and time_s < self._times[-1]:
            return
        self._times.append(time_s)
        self._poses.append(T_base_tcp)
        while self._times and self._times[0] < time_s - self.kept_s:
            self._times.popleft()
            self._poses.popleft()

    @property
    def newest_s(self) -> float | None:
        return self._times[-1] if self._times else None

    @property
    def oldest_s(self) -> float | None:
        return self._times[0] if self._times else None

    def __len__(self) -> int:
        return len(self._times)

    def at(self, time_s: float) -> np.ndarray:
        """The pose at ``time_s``: interpolated between the records around it; the oldest or newest one
        beyond them (ValueError when there is none)."""
        if not self._times:
            raise ValueError("no pose has arrived yet")
        times = self._times
        index = bisect.bisect_right(times, time_s)
        if index == 0:
            return self._poses[0]
        if index == len(times):
            return self._poses[-1]
        t0, t1 = times[index - 1], times[index]
        T0, T1 = self._poses[index - 1], self._poses[index]
        fraction = (time_s - t0) / (t1 - t0) if t1 > t0 else 1.0
        rotation = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([T0[:3, :3], T1[:3, :3]])))([fraction])
        translation = (1.0 - fraction) * T0[:3, 3] + fraction * T1[:3, 3]
        return se3.make_transform(rotation.as_matrix()[0], translation)

    def resting(self, position_tolerance_m: float = 1e-4, rotation_tolerance_rad: float = 1e-3) -> bool:
        """Whether the last two records show the same pose (the arm standing still)."""
        if len(self._poses) < 2:
            return False
        rotation, translation = se3.relative_error(self._poses[-1], self._poses[-2])
        return translation <= position_tolerance_m and rotation <= rotation_tolerance_rad
