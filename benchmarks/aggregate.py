"""The study's bootstraps: rliable's (the baseline) against the study's, for the tables beyond01
and SUMMARY bootstrap:

* rliable: ``library.get_interval_estimates`` (``library.create_performance_profile`` for the
  profiles), whose stratified bootstrap calls the statistic once per resample from a Python loop
  (through arch), with rliable's statistics (``metrics.probability_of_improvement``, the four
  ``metrics.aggregate_*``, ``library.score_distributions``);
* ours: ``stats.interval_estimates``, the same resamples drawn from the same generator, each
  statistic evaluated over all resamples at once (``aggregate._improvement_batched``,
  ``aggregate._aggregates_batched``, the profiles' batched shares), arch's percentile rule.

Both run on the same matrices in one process (the shape of the teacher grid: 5 runs x 7 tasks,
6 methods, 9 pairs, 41 thresholds, final coverage drawn from a fixed seed), ``--repeats`` times
alternating; each figure is rliable's seconds over ours (medians), and the points and intervals
must agree bit for bit.

Run: ``python benchmarks/aggregate.py [--repeats N] [--quick]``; writes benchmarks/aggregate.json
(not with --quick, which runs one small repeat and only checks that they agree).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import goalgan_core  # noqa: F401  (the numerics pin before numpy loads)
import numpy as np
from rliable import metrics

from goalgan_core.numerics import cpu_kind
from goalgan_core.study import aggregate
from goalgan_core.study.stats import REPS, SEED, global_seed, interval_estimates


def matrices(runs: int, tasks: int, methods: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    out = {f"m{i}": np.round(rng.uniform(0, 1, size=(runs, tasks)), 2) for i in range(methods)}
    out["m0"][:, 0] = out["m1"][:, 0]  # one task where two methods tie run for run
    return out


def digest(points: dict, intervals: dict) -> dict:
    return {k: (np.asarray(points[k]).tobytes(), np.asarray(intervals[k]).tobytes()) for k in points}


def timed(call) -> tuple[float, dict]:
    start = time.perf_counter()
    points, intervals = call()
    return time.perf_counter() - start, digest(points, intervals)


def rliable_intervals(inputs: dict, statistic, reps: int):
    from rliable import library

    with global_seed(SEED):
        return library.get_interval_estimates(inputs, statistic, reps=reps, random_state=np.random.RandomState(SEED))


def rliable_profiles(inputs: dict, taus: np.ndarray, reps: int):
    from rliable import library

    with global_seed(SEED):
        return library.create_performance_profile(inputs, taus, reps=reps)


def rliable_aggregates(scores: np.ndarray) -> np.ndarray:
    """What ``aggregate._aggregates`` computes, from rliable's four metrics."""
    return np.array([metrics.aggregate_iqm(scores), metrics.aggregate_mean(scores),
                     metrics.aggregate_median(scores), metrics.aggregate_optimality_gap(scores, 1.0)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    runs, tasks, methods, reps = (3, 3, 3, 50) if args.quick else (5, 7, 6, REPS)
    data = matrices(runs, tasks, methods)
    pairs = [("m0", f"m{i}") for i in range(1, methods)] + [(f"m{i}", "m1") for i in range(2, methods)]
    compared = {f"{x},{y}": (data[x], data[y]) for x, y in pairs}
    taus = np.linspace(0, 1, 41)
    cases = {
        "probability_of_improvement": (
            lambda: rliable_intervals(compared, metrics.probability_of_improvement, reps),
            lambda: interval_estimates(compared, aggregate.probability_of_improvement, aggregate._improvement_batched,
                                       reps=reps)),
        "aggregates": (lambda: rliable_intervals(data, rliable_aggregates, reps),
                       lambda: interval_estimates(data, aggregate._aggregates, aggregate._aggregates_batched, reps=reps)),
        "performance_profiles": (lambda: rliable_profiles(data, taus, reps),
                                 lambda: aggregate.performance_profiles(data, taus, reps)),
    }
    result = {"shape": {"runs": runs, "tasks": tasks, "methods": methods, "pairs": len(pairs), "thresholds": len(taus),
                        "resamples": reps}, "cpu": cpu_kind()}
    for name, (baseline, ours) in cases.items():
        times = {"rliable": [], "ours": []}
        for _ in range(1 if args.quick else args.repeats):
            t_lib, lib = timed(baseline)
            t_ours, got = timed(ours)
            if lib != got:
                raise SystemExit(f"{name}: the two bootstraps disagree")
            times["rliable"].append(t_lib)
            times["ours"].append(t_ours)
        result[name] = {"rliable_s": statistics.median(times["rliable"]), "ours_s": statistics.median(times["ours"]),
                        "times": times, "identical": True}
        result[name]["speedup"] = result[name]["rliable_s"] / result[name]["ours_s"]
    print(json.dumps(result, indent=2))
    if not args.quick:
        (Path(__file__).parent / "aggregate.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
