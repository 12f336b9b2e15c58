"""The faults the emulated devices can inject: latency, jitter, dropped and malformed records, a disconnect
mid-motion, an error state, stale, dropped or stopped camera frames.

Every fault is off by default. Motion counts start at 1 (the first ``MoveXYZABC`` the arm executes), frame
counts at 1 (the first frame the camera delivers after the emulated world started).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields


@dataclass(frozen=True)
class FaultConfig:
    """What goes wrong in the emulated cell, and when.

    latency_s, jitter_s: every state record of the arm leaves this late, plus a uniform random extra of up
    to ``jitter_s``; drop_records: the fraction of state records never sent; malformed_at_motion: from
    that motion on, the pose records hold no numbers; disconnect_at_motion: the arm closes its
    connection half-way through that motion; error_at_motion: the arm stops half-way through that motion
    and reports ``hasError``. drop_frames: the fraction of camera frames never delivered;
    stale_after_frames: from that frame on, the camera delivers its last frame again and again (with its
    old timestamp); camera_stops_after_frames: the camera delivers no frame after that many. seed: for
    the random drops and jitter.
    """

    latency_s: float = 0.0
    jitter_s: float = 0.0
    drop_records: float = 0.0
    malformed_at_motion: int = 0
    disconnect_at_motion: int = 0
    error_at_motion: int = 0
    drop_frames: float = 0.0
    stale_after_frames: int = 0
    camera_stops_after_frames: int = 0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("latency_s", "jitter_s"):
            value = getattr(self, name)
            if not math.isfinite(value) or not 0.0 <= value <= 10.0:
                raise ValueError(f"{name} must be between 0 and 10 s, got {value}")
        for name in ("drop_records", "drop_frames"):
            value = getattr(self, name)
            if not math.isfinite(value) or not 0.0 <= value < 1.0:
                raise ValueError(f"{name} is a fraction of the records: at least 0 and below 1, got {value}")
        counts = ("malformed_at_motion", "disconnect_at_motion", "error_at_motion", "stale_after_frames")
        for name in (*counts, "camera_stops_after_frames"):
            if getattr(self, name) < 0:
                raise ValueError(f"{name} must be 0 (never) or a count from 1, got {getattr(self, name)}")

    @property
    def active(self) -> list[str]:
        """The names of the faults that are on."""
        return [f.name for f in fields(self) if f.name != "seed" and getattr(self, f.name)]
