"""Aggregates over seeds with seeded bootstrap confidence intervals (rliable's).

Inputs are (runs x points) matrices: one row per seed, one column per outer iteration (or per
dimension N). Intervals come from rliable's stratified percentile bootstrap (the columns are the
strata: each column's runs resampled with replacement); ``random_state`` makes them reproducible.
Every bootstrap of the study, here and in ``aggregate``, goes through ``interval_estimates``:
rliable's resamples and bits, each statistic evaluated over all resamples at once.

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


def interval_estimates(score_dict: dict, statistic, batched, reps: int = REPS, size: float = 0.95,
                       seed: int = SEED) -> tuple[dict, dict]:
    """rliable's ``library.get_interval_estimates(score_dict, statistic, reps=reps,
    confidence_interval_size=size)`` (stratified percentile bootstrap) under ``global_seed(seed)``,
    with the same resamples and bits, but ``statistic`` evaluated over all resamples at once.

    rliable (through arch) calls ``statistic`` once per resample from a Python loop, which made its
    bootstraps most of ``goalgan figures``' time (``benchmarks/aggregate.py`` times both routes and
    holds their bits equal; tests/test_aggregate.py on random scores of each statistic used here).
    ``score_dict`` maps keys to a (runs x tasks x ...) array (one ``StratifiedBootstrap``) or to a
    sequence of them (a ``StratifiedIndependentBootstrap``: each array resampled on its own).
    ``batched(*resampled)`` takes each array with a leading axis of ``reps`` resamples and returns
    (reps,) or (reps, k): per resample what ``statistic`` returns, bit for bit. The resamples are
    rliable's own draws (``np.random.choice`` of run indices from numpy's global generator, per
    resample, per array, key after key), and the interval is arch's percentile rule."""
    points, intervals = {}, {}
    with global_seed(seed):
        for key, scores in score_dict.items():
            arrays = (scores,) if isinstance(scores, np.ndarray) else tuple(scores)
            points[key] = statistic(*arrays)
            resampled = [array[index] for array, index in zip(arrays, _resample_indices(arrays, reps))]
            values = np.asarray(batched(*resampled), dtype=np.float64).reshape(reps, -1)
            intervals[key] = _percentile_interval(values, size)
    return points, intervals


def _resample_indices(arrays: tuple[np.ndarray, ...], reps: int) -> list[tuple[np.ndarray, ...]]:
    """Each array's rliable resampling indices for ``reps`` resamples: run indices drawn by
    ``np.random.choice(runs, shape)`` for every resample (every array in turn within it), the
    other axes kept (``np.ogrid``), with a leading resample axis. One draw of (reps, ...) values
    is the same stream as ``reps`` draws of (...) each (the legacy generator fills an array value
    by value), so a single array, or arrays of one shape, are drawn at once."""
    shapes = [a.shape for a in arrays]
    if len(set(shapes)) == 1:
        runs = np.random.choice(shapes[0][0], (reps, len(arrays), *shapes[0]), replace=True)
        drawn = [runs[:, i] for i in range(len(arrays))]
    else:
        per_rep = [[np.random.choice(shape[0], shape, replace=True) for shape in shapes] for _ in range(reps)]
        drawn = [np.stack([rep[i] for rep in per_rep]) for i in range(len(arrays))]
    return [(runs, *np.ogrid[tuple(slice(n) for n in (0, *shape[1:]))][1:]) for runs, shape in zip(drawn, shapes)]


def _percentile_interval(values: np.ndarray, size: float) -> np.ndarray:
    """arch's percentile interval of bootstrap estimates (``conf_int(method='percentile')``, two
    tails): row 0 the lower ends, row 1 the upper, one column per parameter."""
    alpha = (1.0 - size) / 2
    lower, upper = np.zeros(values.shape[1]), np.zeros(values.shape[1])
    for i in range(values.shape[1]):
        lower[i], upper[i] = np.percentile(values[:, i], [100 * alpha, 100 * (1.0 - alpha)])
    return np.vstack((lower, upper))


def bootstrap_ci(scores: np.ndarray, statistic=np.mean, reps: int = REPS, ci: float = 0.95,
                 random_state: int = SEED) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Point estimate and (lower, upper) percentile-bootstrap interval per column.

    ``scores`` is (runs x points); each column's runs are resampled (``interval_estimates``).
    ``statistic`` reduces an axis (``np.mean``, ``np.median``). With one run the interval
    collapses to the point estimate.
    """
    scores = np.atleast_2d(np.asarray(scores, dtype=np.float64))
    point = statistic(scores, axis=0)
    if scores.shape[0] < 2:
        return point, point.copy(), point.copy()
    key = (scores.tobytes(), scores.shape, statistic, reps, ci, random_state)
    if key not in _INTERVALS:  # the reports ask for a third of theirs twice (a final value in both)
        _, intervals = interval_estimates({"scores": scores}, lambda x: statistic(x, axis=0),
                                          lambda x: statistic(x, axis=1), reps=reps, size=ci, seed=random_state)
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
