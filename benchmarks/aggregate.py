"""The teachers' bootstraps: rliable's statistics (the baseline) against the study's, inside the
same rliable stratified bootstrap, for the two tables beyond01 and SUMMARY bootstrap:

* P(X > Y) (``aggregate.improvement_table``): rliable's ``metrics.probability_of_improvement``
  against ``aggregate.probability_of_improvement`` (the same statistic counted at once);
* the aggregates (``aggregate.aggregate_table``: IQM, mean, median, optimality gap): rliable's
  four ``metrics.aggregate_*`` against ``aggregate._aggregates``, whose IQM is
  ``aggregate.trimmed_mean`` (scipy's trimmed mean without its per-call wrapper).

The notebook bootstraps each for every method or pair, 2000 resamples over (runs x tasks)
matrices; with rliable's statistics they were most of its time. Both run on the same matrices in
one process (the shape of the teacher grid: 5 runs x 7 tasks, 6 methods, 8 pairs, final coverage
drawn from a fixed seed), ``--repeats`` times alternating; each figure is rliable's seconds over
ours (medians), and the two tables must agree bit for bit.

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
from goalgan_core.study.stats import global_seed


def matrices(runs: int, tasks: int, methods: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    out = {f"m{i}": np.round(rng.uniform(0, 1, size=(runs, tasks)), 2) for i in range(methods)}
    out["m0"][:, 0] = out["m1"][:, 0]  # one task where two methods tie run for run
    return out


def table(inputs: dict, statistic, reps: int) -> tuple[float, dict]:
    """Seconds of ``aggregate._intervals``'s call with ``statistic``, and its points and intervals."""
    from rliable import library

    start = time.perf_counter()
    with global_seed(aggregate.SEED):
        points, intervals = library.get_interval_estimates(inputs, statistic, reps=reps,
                                                           random_state=np.random.RandomState(aggregate.SEED))
    return time.perf_counter() - start, {k: (np.asarray(points[k]).tobytes(), np.asarray(intervals[k]).tobytes())
                                         for k in points}


def rliable_aggregates(scores: np.ndarray) -> np.ndarray:
    """What ``aggregate._aggregates`` computes, from rliable's four metrics."""
    return np.array([metrics.aggregate_iqm(scores), metrics.aggregate_mean(scores),
                     metrics.aggregate_median(scores), metrics.aggregate_optimality_gap(scores, 1.0)])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    runs, tasks, methods, reps = (3, 3, 3, 50) if args.quick else (5, 7, 6, aggregate.REPS)
    data = matrices(runs, tasks, methods)
    pairs = [("m0", f"m{i}") for i in range(1, methods)] + [(f"m{i}", "m1") for i in range(2, methods)]
    cases = {"probability_of_improvement": ({f"{x},{y}": (data[x], data[y]) for x, y in pairs},
                                            metrics.probability_of_improvement, aggregate.probability_of_improvement),
             "aggregates": (data, rliable_aggregates, aggregate._aggregates)}
    result = {"shape": {"runs": runs, "tasks": tasks, "methods": methods, "pairs": len(pairs), "resamples": reps},
              "cpu": cpu_kind()}
    for name, (inputs, baseline, ours) in cases.items():
        times = {"rliable": [], "ours": []}
        for _ in range(1 if args.quick else args.repeats):
            t_lib, lib = table(inputs, baseline, reps)
            t_ours, got = table(inputs, ours, reps)
            if lib != got:
                raise SystemExit(f"{name}: the two statistics disagree: {lib} against {got}")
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
