"""Aggregates over seeds with seeded bootstrap confidence intervals (rliable's).

Inputs are (runs x points) matrices: one row per seed, one column per outer iteration (or per
dimension N). Intervals come from rliable's stratified percentile bootstrap (the columns are the
strata: each column's runs resampled with replacement); ``random_state`` makes them reproducible.
Aggregates across tasks are in ``aggregate``.

rliable's stratified bootstrap draws its resamples from numpy's global random generator
(``StratifiedBootstrap.update_indices`` calls ``np.random.choice``; the ``random_state`` it takes
seeds only arch's own generator, which that method does not use). So every bootstrap here runs
under ``global_seed``, which seeds the global generator for the call and puts its state back
after it: an interval does not depend on what the process computed before.
"""

from __future__ import annotations

import contextlib
import warnings
from typing import Iterator

import numpy as np


@contextlib.contextmanager
def global_seed(seed: int) -> Iterator[None]:
    """What every rliable bootstrap here runs under: numpy's global random generator seeded with
    ``seed`` inside the block and restored after it, and arch's notice that RandomState will give
    way to Generator silenced."""
    state = np.random.get_state()
    np.random.seed(seed)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", FutureWarning)
            yield
    finally:
        np.random.set_state(state)


REPS = 2000
"""Bootstrap resamples of every interval of the study (rliable's default is 50 000; 2000 keeps a
notebook's cell in seconds and the intervals' ends stable to about 0.005 on coverage)."""

SEED = 0
"""The bootstrap's seed (``global_seed``), so that every interval is reproducible."""

BOOTSTRAP = f"95% percentile bootstrap, {REPS} resamples, random_state={SEED}"
"""How the reports and figures name the intervals."""


def bootstrap_ci(scores: np.ndarray, statistic=np.mean, reps: int = REPS, ci: float = 0.95,
                 random_state: int = SEED) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point estimate and (lower, upper) percentile-bootstrap interval per column.

    ``scores`` is (runs x points); each column's runs are resampled. With one run the interval
    collapses to the point estimate.
    """
    scores = np.atleast_2d(np.asarray(scores, dtype=np.float64))
    point = statistic(scores, axis=0)
    if scores.shape[0] < 2:
        return point, point.copy(), point.copy()
    key = (scores.tobytes(), scores.shape, statistic, reps, ci, random_state)
    if key not in _INTERVALS:  # the reports ask for a third of theirs twice (a final value in both)
        from rliable import library

        with global_seed(random_state):
            _, intervals = library.get_interval_estimates({"scores": scores}, lambda x: statistic(x, axis=0),
                                                          reps=reps, confidence_interval_size=ci,
                                                          random_state=np.random.RandomState(random_state))
        _INTERVALS[key] = (intervals["scores"][0], intervals["scores"][1])
    lower, upper = _INTERVALS[key]
    return point, lower.copy(), upper.copy()


_INTERVALS: dict[tuple, tuple[np.ndarray, np.ndarray]] = {}
"""``bootstrap_ci``'s intervals by their inputs: a seeded bootstrap of the same scores gives the
same interval, so a second request (REPRODUCTION and SUMMARY both state a run set's final
coverage) reads the first's."""


MIN_SEEDS_FOR_CI = 5
"""Below this many seeds a report states the seeds' range, not a bootstrap interval: a
percentile bootstrap over two seeds is just [min, max], and over a few it is little more."""


def mean_and_band(scores: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean over runs per column and its band: the 95% bootstrap interval (``bootstrap_ci``)
    from ``MIN_SEEDS_FOR_CI`` runs on, else the runs' range (min, max)."""
    scores = np.atleast_2d(np.asarray(scores, dtype=np.float64))
    if scores.shape[0] >= MIN_SEEDS_FOR_CI:
        return bootstrap_ci(scores)
    return scores.mean(axis=0), scores.min(axis=0), scores.max(axis=0)


def mean_and_interval(values: np.ndarray, digits: int) -> tuple[float, str | None]:
    """Mean over seeds of one number per seed and its band as text: "[lo, hi]" (95% bootstrap
    interval) from ``MIN_SEEDS_FOR_CI`` seeds on, "range [min, max]" below, None from a single
    seed, whose collapsed interval would read as certainty."""
    values = np.asarray(values, dtype=np.float64)
    mean, lo, hi = mean_and_band(values[:, None])
    if len(values) < 2:
        return float(mean[0]), None
    prefix = "" if len(values) >= MIN_SEEDS_FOR_CI else "range "
    return float(mean[0]), f"{prefix}[{lo[0]:.{digits}f}, {hi[0]:.{digits}f}]"
