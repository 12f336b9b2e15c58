"""Rigid transforms between corresponding 3D point sets: weighted Kabsch/Umeyama and a batched RANSAC.

``fit_rigid`` and ``ransac_rigid`` return ``T_dst_src`` (mapping source points onto destination
points) inside a ``RigidFit`` whose status says whether there is a fit at all and, if not, why.
Degenerate input never raises from inside numpy and never comes back as an identity marked ok.
Whether RANSAC's consensus is real, and at which multiple of the given thresholds, is decided from the
correspondences themselves (``consensus.py``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from fcbt.perception.consensus import Consensus, chance_residuals, most_significant


class FitStatus(StrEnum):
    """Outcome of a rigid fit."""

    OK = "ok"
    TOO_FEW_POINTS = "too_few_points"
    DEGENERATE = "degenerate"
    NO_CONSENSUS = "no_consensus"


@dataclass(frozen=True)
class RansacConfig:
    """RANSAC settings for rigid fits; distances in metres.

    sample_size: points per minimal hypothesis (3 is the minimum for a rigid transform).
    inlier_threshold_m: the noise model's inlier threshold of every correspondence (unless the caller gives
        each correspondence its own): hypotheses are scored against it, and the data may widen it.
    confidence: probability of drawing at least one all-inlier sample, drives the adaptive count.
    max_iterations: upper bound on hypotheses drawn (2048: the adaptive count at 99.9 % confidence for a
        consensus of 15 % of the correspondences, as low as the shares on real cameras' pairs go).
    batch_size: hypotheses evaluated together in one vectorised step.
    min_points: fewer valid correspondences (or inliers) than this is "too few points"/"no consensus".
    max_threshold_scale: the inlier thresholds the data may choose (see consensus.py), as a multiple of the
        given ones; 1 keeps them fixed. Hypotheses are scored at the given thresholds and at up to 4 times them.
    max_false_alarms: a consensus that unrelated correspondences would reach this often (the a-contrario
        NFA) is "no consensus"; infinity accepts any consensus of ``min_points``.
    min_spread_m: point sets whose second principal extent (RMS) is below this are degenerate (collinear).
    refine_iterations: rounds of refit-on-inliers and rescoring after the best hypothesis, at most, until the
        inliers settle (on the real pairs of docs/results.md 95 % of fits settle within 10 rounds, 56 % within
        3; from a rough hypothesis of a small consensus the rounds are what grow it to its true size).
    seed: seed of the sampler, so that a fit is reproducible.
    """

    sample_size: int = 3
    inlier_threshold_m: float = 0.004
    confidence: float = 0.999
    max_iterations: int = 2048
    batch_size: int = 64
    min_points: int = 32
    max_threshold_scale: float = 8.0
    max_false_alarms: float = 1.0
    min_spread_m: float = 0.002
    refine_iterations: int = 10
    seed: int = 0

    def __post_init__(self) -> None:
        if self.sample_size < 3:
            raise ValueError(f"RANSAC sample_size must be >= 3, got {self.sample_size}")
        if not 0.0 < self.confidence < 1.0:
            raise ValueError(f"RANSAC confidence must be in (0, 1), got {self.confidence}")
        if self.inlier_threshold_m <= 0:
            raise ValueError(f"RANSAC inlier_threshold_m must be positive, got {self.inlier_threshold_m}")
        if self.min_points < self.sample_size:
            raise ValueError("RANSAC min_points must be at least sample_size")
        if self.batch_size < 1 or self.max_iterations < 1:
            raise ValueError("RANSAC batch_size and max_iterations must be positive")
        if self.max_threshold_scale < 1.0 or not self.max_false_alarms > 0:
            raise ValueError("RANSAC needs max_threshold_scale >= 1 and max_false_alarms > 0")

    @property
    def score_scales(self) -> tuple[float, ...]:
        """The threshold multiples hypotheses are scored at (their truncated-quadratic costs added up)."""
        return (1.0,) if self.max_threshold_scale == 1.0 else (1.0, min(4.0, self.max_threshold_scale))


@dataclass(frozen=True)
class RigidFit:
    """A rigid fit's result. ``T_dst_src`` is None unless status is OK.

    threshold_scale: the inlier thresholds the consensus chose, as a multiple of the given ones (RANSAC);
    log10_nfa: how often chance would give that consensus, log10 (RANSAC; NaN otherwise)."""

    status: FitStatus
    reason: str
    T_dst_src: np.ndarray | None
    inliers: np.ndarray
    rms_m: float
    n_points: int
    iterations: int = 0
    threshold_scale: float = 1.0
    log10_nfa: float = float("nan")

    @property
    def ok(self) -> bool:
        return self.status is FitStatus.OK

    @property
    def n_inliers(self) -> int:
        return int(self.inliers.sum())

    @property
    def inlier_ratio(self) -> float:
        return self.n_inliers / self.n_points if self.n_points else 0.0


def _no_fit(
    status: FitStatus, reason: str, n: int, iterations: int = 0, consensus: Consensus | None = None
) -> RigidFit:
    scale, log10_nfa = (1.0, float("nan")) if consensus is None else (consensus.scale, consensus.log10_nfa)
    return RigidFit(status, reason, None, np.zeros(n, dtype=bool), math.inf, n, iterations, scale, log10_nfa)


def kabsch_batch(
    src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None = None, with_scale: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Weighted least-squares similarity/rigid fits for B sets of K correspondences at once.

    src, dst: (B, K, 3); weights: (B, K) or None. Returns rotations (B, 3, 3), translations (B, 3)
    and scales (B,) (all ones unless ``with_scale``), so that ``dst ~ s * R @ src + t``. Reflections
    are excluded by the determinant correction.
    """
    if weights is None:
        weights = np.ones(src.shape[:2])
    w = weights / weights.sum(axis=1, keepdims=True)
    centroid_src = (w[:, None] @ src)[:, 0]
    centroid_dst = (w[:, None] @ dst)[:, 0]
    src_c = src - centroid_src[:, None]
    dst_c = dst - centroid_dst[:, None]
    H = np.swapaxes(src_c * w[..., None], 1, 2) @ dst_c
    U, S, Vt = np.linalg.svd(H)
    d = np.sign(np.linalg.det(np.swapaxes(Vt, 1, 2) @ np.swapaxes(U, 1, 2)))
    d[d == 0] = 1.0
    D = np.ones((src.shape[0], 3))
    D[:, 2] = d
    R = np.swapaxes(Vt, 1, 2) @ (D[:, :, None] * np.swapaxes(U, 1, 2))
    if with_scale:
        variance_src = (w * (src_c**2).sum(axis=2)).sum(axis=1)
        scale = (S * D).sum(axis=1) / np.maximum(variance_src, 1e-300)
    else:
        scale = np.ones(src.shape[0])
    t = centroid_dst - scale[:, None] * (R @ centroid_src[..., None])[..., 0]
    return R, t, scale


def second_spread(points: np.ndarray, weights: np.ndarray | None = None) -> float:
    """RMS extent of a point set along its second principal axis (0 for collinear points)."""
    if weights is None:
        weights = np.ones(len(points))
    w = weights / weights.sum()
    centred = points - w @ points
    covariance = (centred * w[:, None]).T @ centred
    eigenvalues = np.linalg.eigvalsh(covariance)
    return float(np.sqrt(max(eigenvalues[1], 0.0)))


def _finite_rows(src: np.ndarray, dst: np.ndarray, weights: np.ndarray | None) -> np.ndarray:
    keep = np.all(np.isfinite(src), axis=1) & np.all(np.isfinite(dst), axis=1)
    if weights is not None:
        keep &= np.isfinite(weights) & (weights > 0)
    return keep


def _as_points(name: str, points: np.ndarray) -> np.ndarray:
    array = np.asarray(points, dtype=float)
    if array.ndim != 2 or array.shape[1] != 3:
        raise ValueError(f"{name} must be an Nx3 array, got shape {array.shape}")
    return array


def _transform(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = t
    return T


def fit_rigid(
    src: np.ndarray,
    dst: np.ndarray,
    weights: np.ndarray | None = None,
    min_points: int = 3,
    min_spread_m: float = 1e-6,
) -> RigidFit:
    """Least-squares rigid transform ``T_dst_src`` over all correspondences (no outlier rejection).

    Non-finite rows and non-positive weights are dropped first; ``inliers`` marks the rows used.
    """
    src, dst = _as_points("src", src), _as_points("dst", dst)
    if src.shape != dst.shape:
        raise ValueError(f"src and dst must have the same shape, got {src.shape} and {dst.shape}")
    n = len(src)
    keep = _finite_rows(src, dst, weights)
    n_valid = int(keep.sum())
    if n_valid < max(min_points, 3):
        return _no_fit(FitStatus.TOO_FEW_POINTS, f"{n_valid} valid correspondences, need {max(min_points, 3)}", n)
    w = None if weights is None else np.asarray(weights, float)[keep]
    spread = second_spread(src[keep], w)
    if spread < min_spread_m:
        return _no_fit(FitStatus.DEGENERATE, f"points are collinear (second spread {spread:.2e} m)", n)
    R, t, _ = kabsch_batch(src[keep][None], dst[keep][None], None if w is None else w[None])
    residuals = np.linalg.norm(src[keep] @ R[0].T + t[0] - dst[keep], axis=1)
    return RigidFit(FitStatus.OK, "", _transform(R[0], t[0]), keep, float(np.sqrt(np.mean(residuals**2))), n)


def _required_iterations(inlier_ratio: float, sample_size: int, confidence: float) -> float:
    p_good_sample = inlier_ratio**sample_size
    if p_good_sample >= 1.0:
        return 1.0
    if p_good_sample <= 0.0:
        return math.inf
    return math.log(1.0 - confidence) / math.log(1.0 - p_good_sample)


class _BatchResiduals:
    """Squared residuals |R s + t - d|^2 of N correspondences under B hypotheses, as a few matrix products.

    Expands the square (|R s|^2 = |s|^2 for a rotation) so that each batch costs one (N x 9) @ (9 x B)
    product instead of materialising B transformed copies of the point set. Points are centred first
    to keep the expansion well conditioned.
    """

    def __init__(self, src: np.ndarray, dst: np.ndarray) -> None:
        self.src_centre, self.dst_centre = src.mean(axis=0), dst.mean(axis=0)
        s, d = src - self.src_centre, dst - self.dst_centre
        self.s, self.d = s, d
        self.outer = (d[:, :, None] * s[:, None, :]).reshape(len(s), 9)
        self.norms = (s**2).sum(axis=1) + (d**2).sum(axis=1)

    def squared(self, R: np.ndarray, t: np.ndarray) -> np.ndarray:
        """(N, B) squared residuals for rotations (B, 3, 3) and translations (B, 3) in the original frames."""
        t_centred = t + (R @ self.src_centre) - self.dst_centre
        rotated_t = (np.swapaxes(R, 1, 2) @ t_centred[..., None])[..., 0]
        result = self.norms[:, None] + (t_centred**2).sum(axis=1)[None]
        result -= 2.0 * (self.d @ t_centred.T)
        result += 2.0 * (self.s @ rotated_t.T)
        result -= 2.0 * (self.outer @ R.reshape(len(R), 9).T)
        return np.maximum(result, 0.0)


def _best_hypothesis(
    s: np.ndarray, d: np.ndarray, inverse_limit_sq: np.ndarray, config: RansacConfig
) -> tuple[np.ndarray | None, np.ndarray | None, int]:
    """The best-scoring minimal-sample hypothesis (rotation, translation; None when every sample was
    collinear) and the number of hypotheses drawn. The score adds the truncated-quadratic (MSAC) costs at
    each of ``config.score_scales`` times the thresholds, so that a camera noisier than the thresholds
    assume still ranks the hypotheses; the adaptive count follows the inlier share at the widest scale."""
    residuals = _BatchResiduals(s, d)
    rng = np.random.default_rng(config.seed)
    n_valid = len(s)
    best_score, best_R, best_t = math.inf, None, None
    best_ratio = 0.0
    iterations = 0
    scales = config.score_scales
    required = float(config.max_iterations)
    while iterations < min(required, config.max_iterations):
        samples = rng.integers(0, n_valid, size=(config.batch_size, config.sample_size))
        sample_src, sample_dst = s[samples], d[samples]
        iterations += config.batch_size
        sample_c = sample_src - sample_src.mean(axis=1, keepdims=True)
        sample_spread = np.linalg.eigvalsh(np.swapaxes(sample_c, 1, 2) @ sample_c / config.sample_size)
        usable = sample_spread[:, 1] > config.min_spread_m**2
        if not usable.any():
            continue
        R, t, _ = kabsch_batch(sample_src[usable], sample_dst[usable])
        normalised_sq = residuals.squared(R, t) * inverse_limit_sq[:, None]
        scores = sum(np.minimum(normalised_sq * (1.0 / scale**2), 1.0).sum(axis=0) for scale in scales)
        best = int(np.argmin(scores))
        if scores[best] < best_score:
            best_score, best_R, best_t = scores[best], R[best], t[best]
            best_ratio = float((normalised_sq[:, best] < scales[-1] ** 2).mean())
            required = _required_iterations(best_ratio, config.sample_size, config.confidence)
    return best_R, best_t, iterations


def _consensus(
    s: np.ndarray, d: np.ndarray, R: np.ndarray, t: np.ndarray, limit: np.ndarray, config: RansacConfig
) -> tuple[Consensus, np.ndarray]:
    """A hypothesis's most significant consensus (consensus.py) and its inlier mask."""
    predicted = s @ R.T + t
    residuals = np.linalg.norm(predicted - d, axis=1) / limit
    chance = chance_residuals(predicted, d, limit, np.random.default_rng(config.seed + 1))
    consensus = most_significant(residuals, chance, config.sample_size, config.max_threshold_scale)
    return consensus, residuals < consensus.scale


def _refit_on_inliers(
    s: np.ndarray,
    d: np.ndarray,
    w: np.ndarray | None,
    R: np.ndarray,
    t: np.ndarray,
    limit: np.ndarray,
    config: RansacConfig,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, Consensus]:
    """Rounds of (weighted) refit on the consensus of a hypothesis and its re-selection, until they settle:
    the final rotation, translation, inlier mask and consensus."""
    consensus, inliers = _consensus(s, d, R, t, limit, config)
    for _ in range(config.refine_iterations):
        if inliers.sum() < config.sample_size or second_spread(s[inliers]) < config.min_spread_m:
            break
        R_new, t_new, _ = kabsch_batch(s[inliers][None], d[inliers][None], None if w is None else w[inliers][None])
        R, t = R_new[0], t_new[0]
        consensus, refined = _consensus(s, d, R, t, limit, config)
        if np.array_equal(refined, inliers):
            break
        inliers = refined
    return R, t, inliers, consensus


def ransac_rigid(
    src: np.ndarray,
    dst: np.ndarray,
    config: RansacConfig = RansacConfig(),
    weights: np.ndarray | None = None,
    thresholds_m: np.ndarray | None = None,
) -> RigidFit:
    """Robust rigid transform ``T_dst_src`` by RANSAC over minimal samples, then refit on the inliers.

    Hypotheses are drawn and scored in vectorised batches (MSAC score: each squared residual over its
    squared threshold, truncated at 1, added over the score scales); the number of batches adapts to the
    best inlier ratio found so far. The best one's consensus and the threshold scale are chosen by the
    a-contrario test (consensus.py), which also decides whether there is a consensus at all.
    thresholds_m: each correspondence's own noise-model threshold (e.g. from the depth noise at its
    depth), instead of ``config.inlier_threshold_m`` for all.
    """
    src, dst = _as_points("src", src), _as_points("dst", dst)
    if src.shape != dst.shape:
        raise ValueError(f"src and dst must have the same shape, got {src.shape} and {dst.shape}")
    n = len(src)
    keep = _finite_rows(src, dst, weights)
    if thresholds_m is not None:
        thresholds_m = np.asarray(thresholds_m, float)
        if thresholds_m.shape != (n,):
            raise ValueError(f"thresholds_m must have one entry per correspondence, got shape {thresholds_m.shape}")
        keep &= np.isfinite(thresholds_m) & (thresholds_m > 0)
    index = np.flatnonzero(keep)
    n_valid = len(index)
    if n_valid < config.min_points:
        return _no_fit(FitStatus.TOO_FEW_POINTS, f"{n_valid} valid correspondences, need {config.min_points}", n)
    s, d = src[index], dst[index]
    w = None if weights is None else np.asarray(weights, float)[index]
    limit = np.full(n_valid, config.inlier_threshold_m) if thresholds_m is None else thresholds_m[index]
    spread = second_spread(s, w)
    if spread < config.min_spread_m:
        return _no_fit(FitStatus.DEGENERATE, f"points are collinear (second spread {spread * 1e3:.2f} mm)", n)
    best_R, best_t, iterations = _best_hypothesis(s, d, 1.0 / limit**2, config)
    if best_R is None:
        return _no_fit(FitStatus.DEGENERATE, "every minimal sample was collinear", n, iterations)
    R, t, inliers, consensus = _refit_on_inliers(s, d, w, best_R, best_t, limit, config)
    n_inliers = int(inliers.sum())
    if n_inliers < config.min_points or not consensus.significant(config.max_false_alarms):
        return _no_fit(
            FitStatus.NO_CONSENSUS,
            f"best hypothesis has {n_inliers} inliers of {n_valid} within {consensus.scale:.1f}x the thresholds, "
            f"need {config.min_points} and a consensus chance would give less than {config.max_false_alarms:g} "
            f"times (it would {10 ** min(consensus.log10_nfa, 300):.2g} times)",
            n,
            iterations,
            consensus,
        )
    inlier_spread = second_spread(s[inliers])
    if inlier_spread < config.min_spread_m:
        return _no_fit(FitStatus.DEGENERATE, f"inliers are collinear (second spread {inlier_spread * 1e3:.2f} mm)", n)
    residuals = np.linalg.norm(s[inliers] @ R.T + t - d[inliers], axis=1)
    inlier_mask = np.zeros(n, dtype=bool)
    inlier_mask[index[inliers]] = True
    rms = float(np.sqrt(np.mean(residuals**2)))
    return RigidFit(
        FitStatus.OK, "", _transform(R, t), inlier_mask, rms, n, iterations, consensus.scale, consensus.log10_nfa
    )
