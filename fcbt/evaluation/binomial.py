"""Confidence intervals on a success rate: the Wilson score interval of k successes in n episodes."""

from __future__ import annotations

import math
from dataclasses import dataclass
from statistics import NormalDist

CONFIDENCE = 0.95


@dataclass(frozen=True)
class RateInterval:
    """A success rate and its two-sided confidence interval (all in 0..1); ``rate`` is None for no episodes."""

    successes: int
    episodes: int
    confidence: float
    low: float
    high: float

    @property
    def rate(self) -> float | None:
        return self.successes / self.episodes if self.episodes else None


def wilson_interval(successes: int, episodes: int, confidence: float = CONFIDENCE) -> RateInterval:
    """The Wilson score interval of ``successes`` in ``episodes`` Bernoulli trials: unlike the normal
    approximation it stays within 0..1 and is not empty at 0 or all successes (0 episodes: 0..1)."""
    if not 0 <= successes <= episodes:
        raise ValueError(f"successes must be within 0..episodes, got {successes} of {episodes}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be between 0 and 1, got {confidence}")
    if episodes == 0:
        return RateInterval(0, 0, confidence, 0.0, 1.0)
    z = NormalDist().inv_cdf(0.5 + confidence / 2)
    p = successes / episodes
    denominator = 1 + z * z / episodes
    centre = (p + z * z / (2 * episodes)) / denominator
    half = z * math.sqrt(p * (1 - p) / episodes + z * z / (4 * episodes * episodes)) / denominator
    low = 0.0 if successes == 0 else max(0.0, centre - half)
    high = 1.0 if successes == episodes else min(1.0, centre + half)
    return RateInterval(successes, episodes, confidence, low, high)
