"""Aggregates over seeds with seeded bootstrap confidence intervals (rliable-style, numpy only).

Inputs are (runs x points) matrices: one row per seed, one column per outer iteration (or per
dimension N). Intervals resample runs with replacement; ``random_state`` makes them reproducible.
"""

from __future__ import annotations

import numpy as np


def iqm(scores: np.ndarray, axis: int = 0) -> np.ndarray:
    """Interquartile mean: the mean of the middle 50% (25% trimmed on each side)."""
    scores = np.sort(np.asarray(scores, dtype=np.float64), axis=axis)
    n = scores.shape[axis]
    lo, hi = int(np.floor(0.25 * n)), n - int(np.floor(0.25 * n))
    return np.take(scores, np.arange(lo, hi), axis=axis).mean(axis=axis)


def bootstrap_ci(scores: np.ndarray, statistic=np.mean, reps: int = 2000, ci: float = 0.95,
                 random_state: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point estimate and (lower, upper) percentile-bootstrap interval per column.

    ``scores`` is (runs x points); rows are resampled. With one run the interval collapses to
    the point estimate.
    """
    scores = np.atleast_2d(np.asarray(scores, dtype=np.float64))
    point = statistic(scores, axis=0)
    n = scores.shape[0]
    if n < 2:
        return point, point.copy(), point.copy()
    rng = np.random.default_rng(random_state)
    idx = rng.integers(n, size=(reps, n))
    boots = np.stack([statistic(scores[i], axis=0) for i in idx])
    alpha = (1 - ci) / 2
    return point, np.quantile(boots, alpha, axis=0), np.quantile(boots, 1 - alpha, axis=0)


def mean_and_interval(values: np.ndarray, digits: int) -> tuple[float, str | None]:
    """Mean over seeds of one number per seed and its bootstrap interval as text ("[lo, hi]"),
    or None from a single seed, whose collapsed interval would read as certainty."""
    mean, lo, hi = bootstrap_ci(np.asarray(values, dtype=np.float64)[:, None])
    interval = f"[{lo[0]:.{digits}f}, {hi[0]:.{digits}f}]" if len(values) > 1 else None
    return float(mean[0]), interval
