"""Fast seeded Gaussian noise for whole images: the inverse normal CDF tabulated at 2^16 quantiles.

``numpy.random.Generator.standard_normal`` needs about 25 ns a value here, too slow for a 640x480 colour frame
at 30 Hz; drawing 16-bit integers and looking their quantile up costs a tenth of that. The table's values are
the quantiles at (k + 1/2) / 2^16 rescaled to unit variance, so the samples are Gaussian to within the
table's resolution and their tails end at 4.3 sigma.
"""

from __future__ import annotations

import numpy as np
from scipy.special import ndtri

QUANTILE_BITS = 16


def _unit_normal_quantiles(bits: int) -> np.ndarray:
    table = ndtri((np.arange(2**bits) + 0.5) / 2**bits)
    table /= table.std()
    table = table.astype(np.float32)
    table.setflags(write=False)
    return table


NORMAL_QUANTILES = _unit_normal_quantiles(QUANTILE_BITS)


def fast_normal(rng: np.random.Generator, shape: tuple[int, ...]) -> np.ndarray:
    """float32 standard-normal samples of a shape, from ``rng``."""
    return np.take(NORMAL_QUANTILES, rng.integers(0, 2**QUANTILE_BITS, shape, dtype=np.uint16))
