"""Sweep benchmark: the per-seed cost of running seeds of one cheap config side by side.

Measures, in one run, the point-maze Goal GAN at the paper's per-iteration budget (code profile:
5 TRPO iterations of 20 000 steps, 300 GAN iterations, 10 000 on-policy replay states) for
``--iterations`` outer iterations:
    single - one run alone, in this process
    sweep  - ``--seeds`` seeds through ``goalgan_core.study.sweep.run_sweep`` (one process per run,
             ``--jobs`` at a time)
and prints the per-seed cost of the sweep relative to the single run, and the projected wall time
of the paper budget (300 outer iterations) for 10 seeds at that cost.

It also measures what batching K seeds into one process could gain, on the two hot paths of an
outer iteration: collecting K seeds' episodes in one collector call (K x the slots) vs K calls,
and one TRPO step over K x the rows vs K steps (an upper bound for stacked per-seed policies,
whose Fisher products cost the same FLOPs).

Run: ``python benchmarks/sweep.py [--quick]`` (also part of ``make bench``); writes
benchmarks/sweep_results.json (not with --quick, which only checks that it runs).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import tempfile
import time
from pathlib import Path

import goalgan_core  # noqa: F401  (registers the gymnasium ids)
import torch

from goalgan_core.numerics import cpu_kind
from goalgan_core.threads import pin_blas
from goalgan_core.experiment import Experiment, run_experiment
from goalgan_core.rollouts import GoalSchedule, collect
from goalgan_core.profiles import build_config
from goalgan_core.study.grid import RunSpec
from goalgan_core.study.sweep import run_sweep

PAPER_ITERATIONS = 300


def batching_gain(k: int, steps: int = 20000) -> dict[str, float]:
    """Time of K separate (collect, TRPO step) pairs over the time of one K-times-larger pair."""
    cfg = build_config("point-maze", "goal-gan", 0, "paper", "code")
    exp = Experiment(cfg)
    goals = exp.task.sample_feasible(300 * k, exp.rng)

    def one(n_goals: int, budget: int, slots: int) -> tuple[float, float]:
        t0 = time.perf_counter()
        batch = collect(exp.task, exp.policy.numpy_actor(), goals[:n_goals], GoalSchedule(n_goals, exp.rng), exp.rng,
                        budget=budget, unit="steps", n_slots=slots)
        t1 = time.perf_counter()
        exp.policy_update(batch)
        return t1 - t0, time.perf_counter() - t1

    one(300, steps, 128)  # warm-up
    separate = [one(300, steps, 128) for _ in range(k)]
    joint = one(300 * k, steps * k, 128 * k)
    return {f"collect_{k}_separate_over_joint": sum(c for c, _ in separate) / joint[0],
            f"trpo_{k}_separate_over_joint": sum(t for _, t in separate) / joint[1]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--iterations", type=int, default=3)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--quick", action="store_true", help="smoke scale, 1 iteration, 2 seeds (a check that it "
                                                             "runs; writes nothing)")
    args = parser.parse_args()
    if args.quick:
        args.iterations, args.seeds = 1, 2
    scale = "smoke" if args.quick else "paper"
    pin_blas()  # as inside every run (goalgan_core.threads.one_blas_thread)
    torch.set_num_threads(1)
    overrides = {"run.outer_iterations": str(args.iterations)}
    cfg = build_config("point-maze", "goal-gan", 0, scale, "code", overrides=overrides)
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_experiment(cfg, Path(tmp) / "single")
        single = time.perf_counter() - start
        specs = [RunSpec("point-maze", "goal-gan", s) for s in range(args.seeds)]
        start = time.perf_counter()
        report = run_sweep(specs, scale, "code", Path(tmp) / "sweep", jobs=args.jobs, progress=False,
                           log=lambda _: None, overrides=overrides)
        sweep = time.perf_counter() - start
    assert len(report.done) == args.seeds and not report.failed
    per_seed = sweep / args.seeds
    projected_10 = 10 * per_seed / args.iterations * PAPER_ITERATIONS
    results = {"single_run_s": single, "sweep_s": sweep, "per_seed_s": per_seed,
               "per_seed_over_single": per_seed / single,
               "projected_10_seeds_paper_budget_min": projected_10 / 60,
               **batching_gain(2 if args.quick else 4, 2000 if args.quick else 20000)}
    for key, value in results.items():
        print(f"{key:40s} {value:10.2f}")
    out = {"results": results, "iterations": args.iterations, "seeds": args.seeds, "jobs": args.jobs,
           "config": "point-maze goal-gan, code profile, paper per-iteration budget", "cpu": cpu_kind(),
           "machine": platform.platform(),
           "cpus": os.cpu_count(), "torch": torch.__version__}
    if not args.quick:
        Path(__file__).with_name("sweep_results.json").write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
