"""The probability of improvement's bootstrap: rliable's ``metrics.probability_of_improvement``
(the baseline) against ``aggregate.probability_of_improvement`` (the same statistic counted at
once), inside the same rliable stratified bootstrap (``aggregate.improvement_table``'s call).

The teachers' notebook (beyond01) bootstraps P(X > Y) for its pairs of methods, 2000 resamples
each over (runs x tasks) matrices; with rliable's statistic that was most of the notebook's time.
Both run on the same matrices in one process (the shape of the teacher grid: 5 runs x 7 tasks,
8 pairs, final coverage drawn from a fixed seed), ``--repeats`` times alternating; the figure is
rliable's seconds over ours (medians), and the two tables must agree bit for bit.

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

from goalgan_core.study import aggregate
from goalgan_core.study.stats import global_seed


def matrices(runs: int, tasks: int, methods: int) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(0)
    out = {f"m{i}": np.round(rng.uniform(0, 1, size=(runs, tasks)), 2) for i in range(methods)}
    out["m0"][:, 0] = out["m1"][:, 0]  # one task where two methods tie run for run
    return out


def table(data: dict, pairs, statistic, reps: int) -> tuple[float, dict]:
    from rliable import library

    start = time.perf_counter()
    with global_seed(aggregate.SEED):
        points, intervals = library.get_interval_estimates(
            {f"{x},{y}": (data[x], data[y]) for x, y in pairs}, statistic, reps=reps,
            random_state=np.random.RandomState(aggregate.SEED))
    return time.perf_counter() - start, {k: (float(np.squeeze(points[k])), *map(float, np.squeeze(intervals[k])))
                                         for k in points}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    runs, tasks, methods, reps = (3, 3, 3, 50) if args.quick else (5, 7, 6, aggregate.REPS)
    data = matrices(runs, tasks, methods)
    pairs = [("m0", f"m{i}") for i in range(1, methods)] + [(f"m{i}", "m1") for i in range(2, methods)]
    times = {"rliable": [], "ours": []}
    for _ in range(1 if args.quick else args.repeats):
        t_lib, lib = table(data, pairs, metrics.probability_of_improvement, reps)
        t_ours, ours = table(data, pairs, aggregate.probability_of_improvement, reps)
        if lib != ours:
            raise SystemExit(f"the two statistics disagree: {lib} against {ours}")
        times["rliable"].append(t_lib)
        times["ours"].append(t_ours)
    result = {"shape": {"runs": runs, "tasks": tasks, "pairs": len(pairs), "resamples": reps},
              "rliable_s": statistics.median(times["rliable"]), "ours_s": statistics.median(times["ours"]),
              "times": times, "identical": True}
    result["speedup"] = result["rliable_s"] / result["ours_s"]
    print(json.dumps(result, indent=2))
    if not args.quick:
        (Path(__file__).parent / "aggregate.json").write_text(json.dumps(result, indent=2) + "\n")


if __name__ == "__main__":
    main()
