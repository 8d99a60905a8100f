"""Aggregates across tasks and seeds with rliable (Agarwal, Schwarzer, Castro, Courville &
Bellemare, NeurIPS 2021, "Deep RL at the edge of the statistical precipice").

A method's scores are a (runs x tasks) matrix of final coverage, one column per task. rliable
gives the interquartile mean (IQM: the mean of the middle 50% of all runs of all tasks), the mean,
the median and the optimality gap, with stratified bootstrap intervals (runs resampled within
each task); performance profiles (the share of runs above each coverage); the probability that
one method improves on another (P(X > Y) per task, averaged over tasks); and sample-efficiency
curves (IQM coverage at fractions of each task's budget of outer iterations or of env steps).

Runs are exchangeable across seeds, so a task's column holds its first ``n`` finished runs, with
``n`` the fewest finished runs of any (task, method) pair in the comparison (``score_matrices``).
Below ``stats.MIN_SEEDS_FOR_CI`` runs per task, callers show the point estimates and each run,
not an interval (the issue of two seeds: a percentile interval over them is their range).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np
import pandas as pd

from goalgan_core.methods import BEYOND_METHODS, BEYOND_VARIANTS
from goalgan_core.study.stats import MIN_SEEDS_FOR_CI, REPS, SEED, interval_estimates

AGGREGATES = ("IQM", "mean", "median", "optimality gap")


FINAL_WINDOW = 10
"""A run's final score: the mean coverage of its last this many evaluations (outer iterations).
One evaluation of the N-dim tasks is 50 fresh goals x 1 rollout (a standard error near 0.07); the
paper's figures are per iteration, an aggregate of final scores is not."""


def final_scores(metrics: pd.DataFrame, window: int = FINAL_WINDOW) -> pd.DataFrame:
    """One row per finished run: task, method, seed and its final score, the mean coverage of its
    last ``window`` outer iterations (``FINAL_WINDOW``)."""
    done = metrics[metrics["finished"]] if "finished" in metrics else metrics
    ordered = done.sort_values("outer_iteration")
    last = ordered.groupby(["task", "method", "seed"], as_index=False).tail(window)
    scores = last.groupby(["task", "method", "seed"], as_index=False)["coverage"].mean()
    return scores[["task", "method", "seed", "coverage"]].reset_index(drop=True)


def finished_on(finals: pd.DataFrame, method: str, tasks: Sequence[str]) -> bool:
    """Whether ``method`` has a finished run on every one of ``tasks``."""
    return all(((finals["task"] == t) & (finals["method"] == method)).any() for t in tasks)


def score_matrices(finals: pd.DataFrame, methods: Sequence[str], tasks: Sequence[str] | None = None
                   ) -> tuple[dict[str, np.ndarray], list[str], int]:
    """{method: (n x tasks) final coverage}, the tasks used and n. ``tasks`` None: every task on
    which every method has a finished run. Each column takes the task's runs in seed order."""
    if tasks is None:
        tasks = [t for t in sorted(finals["task"].unique()) if all(finished_on(finals, m, [t]) for m in methods)]
    tasks = list(tasks)
    cells = {(t, m): finals[(finals["task"] == t) & (finals["method"] == m)].sort_values("seed")["coverage"].to_numpy()
             for t in tasks for m in methods}
    n = min((len(v) for v in cells.values()), default=0)
    return ({m: np.column_stack([cells[(t, m)][:n] for t in tasks]) if tasks else np.zeros((0, 0)) for m in methods},
            tasks, n)


def iqm(scores: Sequence[float]) -> float:
    """rliable's interquartile mean of one method's runs on one task (no interval)."""
    from rliable import metrics

    return float(metrics.aggregate_iqm(np.asarray(scores, dtype=np.float64)[:, None]))


def trimmed_mean(scores: np.ndarray, axis: int | None = None) -> np.ndarray:
    """``scipy.stats.trim_mean(scores, 0.25, axis)``, rliable's IQM (``aggregate_iqm`` is
    ``trim_mean(scores, 0.25, axis=None)``), with the same bits: scipy's function as its
    axis/nan-policy wrapper calls it (the reduced axis moved last, raveled where ``axis`` is None,
    then the wrapped function over axis -1), without the wrapper's per-call signature inspection,
    which costs several times the trimmed mean itself on the small arrays the bootstrap passes
    it 2000 times per method (``benchmarks/aggregate.py`` times the aggregates both ways;
    tests/test_aggregate.py holds the bits on random and tied scores). The scores hold no NaN
    (coverage), which is all the wrapper would treat otherwise."""
    from scipy.stats import trim_mean

    scores = np.asarray(scores, dtype=np.float64)
    moved = scores.ravel() if axis is None else np.moveaxis(scores, axis, -1)
    return trim_mean.__wrapped__(moved, 0.25, axis=-1)


def _aggregates(scores: np.ndarray) -> np.ndarray:
    from rliable import metrics

    return np.array([trimmed_mean(scores), metrics.aggregate_mean(scores),
                     metrics.aggregate_median(scores), metrics.aggregate_optimality_gap(scores, 1.0)])


def _aggregates_batched(scores: np.ndarray) -> np.ndarray:
    """``_aggregates`` of each resample of a (reps x runs x tasks) stack, (reps x 4), the same
    bits: rliable's IQM, mean, median and optimality gap over each resample's axes."""
    flat = scores.reshape(len(scores), -1)
    task_means = np.mean(scores, axis=1)
    return np.column_stack([trimmed_mean(flat, axis=-1), np.mean(task_means, axis=-1),
                            np.median(task_means, axis=-1), 1.0 - np.mean(np.minimum(flat, 1.0), axis=-1)])


def _intervals(score_dict: dict, func, batched) -> tuple[dict, dict]:
    """Points and 95% stratified bootstrap intervals (``stats.interval_estimates``: rliable's,
    the statistic over all resamples at once)."""
    return interval_estimates(score_dict, func, batched, reps=REPS, seed=SEED)


def aggregate_table(matrices: dict[str, np.ndarray]) -> pd.DataFrame:
    """Per method: IQM, mean, median and optimality gap of final coverage across the tasks, each
    with its 95% stratified bootstrap interval (``*_lo``, ``*_hi``)."""
    points, intervals = _intervals(matrices, _aggregates, _aggregates_batched)
    rows = []
    for method in matrices:
        row = {"method": method}
        for i, name in enumerate(AGGREGATES):
            row[name], row[f"{name}_lo"], row[f"{name}_hi"] = points[method][i], intervals[method][0, i], intervals[method][1, i]
        rows.append(row)
    return pd.DataFrame(rows)


def probability_of_improvement(scores_x: np.ndarray, scores_y: np.ndarray) -> float:
    """rliable's ``metrics.probability_of_improvement`` (P(X_m > Y_m), ties half, averaged over the
    tasks m), the same bits, counted at once for every pair of runs instead of through one
    ``scipy.stats.mannwhitneyu`` call per task: the bootstrap calls it 2000 times per pair, which
    made rliable's take two minutes of the teachers' notebook (``benchmarks/aggregate.py`` times
    both and checks they agree). U = #(x > y) + #(x = y) / 2 is a multiple of 1/2 below 2^52, exact
    either way; a task whose two columns are equal gets 0.5, as rliable gives it."""
    x, y = np.asarray(scores_x, dtype=np.float64), np.asarray(scores_y, dtype=np.float64)
    greater = (x[:, None, :] > y[None, :, :]).sum(axis=(0, 1))
    ties = (x[:, None, :] == y[None, :, :]).sum(axis=(0, 1))
    per_task = (greater + 0.5 * ties) / (x.shape[0] * y.shape[0])
    if x.shape[0] == y.shape[0]:
        per_task = np.where((x == y).all(axis=0), 0.5, per_task)
    return float(np.mean(list(per_task)))


def _improvement_batched(scores_x: np.ndarray, scores_y: np.ndarray) -> np.ndarray:
    """``probability_of_improvement`` of each resample of two (reps x runs x tasks) stacks, (reps,),
    the same bits (integer counts, then the same per-task operations and mean over tasks)."""
    x, y = scores_x[:, :, None, :], scores_y[:, None, :, :]
    greater, ties = (x > y).sum(axis=(1, 2)), (x == y).sum(axis=(1, 2))
    per_task = (greater + 0.5 * ties) / (scores_x.shape[1] * scores_y.shape[1])
    if scores_x.shape[1] == scores_y.shape[1]:
        per_task = np.where((scores_x == scores_y).all(axis=1), 0.5, per_task)
    return np.mean(per_task, axis=-1)


def improvement_table(matrices: dict[str, np.ndarray], pairs: Sequence[tuple[str, str]]) -> pd.DataFrame:
    """P(X > Y) for each pair (X, Y): the probability that a run of X on a task has higher final
    coverage than one of Y (ties count half), averaged over the tasks, with its interval."""
    data = {f"{x},{y}": (matrices[x], matrices[y]) for x, y in pairs}
    points, intervals = _intervals(data, probability_of_improvement, _improvement_batched)
    return pd.DataFrame([{"X": x, "Y": y, "P(X > Y)": float(np.squeeze(points[f"{x},{y}"])),
                          "lo": float(intervals[f"{x},{y}"][0].squeeze()), "hi": float(intervals[f"{x},{y}"][1].squeeze())}
                         for x, y in pairs])


def performance_profiles(matrices: dict[str, np.ndarray], thresholds: np.ndarray, reps: int = REPS
                         ) -> tuple[dict, dict]:
    """rliable's run-score distributions (``library.create_performance_profile``, whose bootstrap
    takes numpy's global generator as it stands, here seeded as every bootstrap is): per method, the
    share of runs (all tasks) whose final coverage exceeds each threshold, and its interval."""
    from rliable import library

    taus = np.asarray(thresholds, dtype=np.float64)

    def profile(scores: np.ndarray) -> np.ndarray:
        return library.score_distributions(scores, taus)

    def batched(scores: np.ndarray) -> np.ndarray:  # shares of runs: exact counts over the same n
        flat = scores.reshape(len(scores), -1)
        return np.mean(flat[:, :, None] > taus, axis=1)

    return interval_estimates(matrices, profile, batched, reps=reps, seed=SEED)


CURVE_AXES = ("outer_iteration", "env_steps")
"""What a sample-efficiency curve's budget counts: outer iterations, or training env steps."""


def budget_curves(metrics: pd.DataFrame, methods: Sequence[str], tasks: Sequence[str], n: int,
                  fractions: np.ndarray, x: str = "outer_iteration") -> tuple[dict, dict]:
    """Sample-efficiency curves: per method, the IQM across tasks and runs of the coverage at each
    fraction of every task's budget, and the intervals.

    ``x`` = ``outer_iteration``: a task's budget is its outer iterations, and a run's coverage is
    read at outer iteration round(f * budget). ``x`` = ``env_steps``: a task's budget is the fewest
    training env steps that any run of the comparison took on it (methods spend different steps on
    the same iterations, and a point beyond a run's last step would have no value), and a run's
    coverage at f * budget is that of its last outer iteration whose env steps do not exceed it
    (its first iteration's where none does)."""
    if x not in CURVE_AXES:
        raise ValueError(f"x={x!r}: choose one of {', '.join(CURVE_AXES)}")
    used = {}
    for task in tasks:
        for method in methods:
            rows = metrics[(metrics["task"] == task) & (metrics["method"] == method) & metrics["finished"]]
            for seed in sorted(rows["seed"].unique())[:n]:
                used[(task, method, seed)] = rows[rows["seed"] == seed].sort_values("outer_iteration")
    wanted = {}
    for task in tasks:
        budget = min(float(r[x].iloc[-1]) for k, r in used.items() if k[0] == task)
        wanted[task] = np.round(fractions * budget) if x == "outer_iteration" else fractions * budget
    curves = {}
    for method in methods:
        per_task = [np.stack([r["coverage"].to_numpy()[np.maximum(np.searchsorted(r[x].to_numpy(), wanted[task],
                                                                                  side="right") - 1, 0)]
                              for k, r in used.items() if k[:2] == (task, method)]) for task in tasks]
        curves[method] = np.stack(per_task, axis=1)  # runs x tasks x points
    # rliable's aggregate_iqm (scipy's 25% trimmed mean of all runs of all tasks), for every point at once
    return _intervals(curves, lambda s: trimmed_mean(s.reshape(-1, s.shape[-1]), axis=0),
                      lambda s: trimmed_mean(s.reshape(len(s), -1, s.shape[-1]), axis=1))


TEACHER_COMPARISON = ("goal-gan", *BEYOND_METHODS, *BEYOND_VARIANTS, "uniform")
"""The methods of the teachers' comparison (its P(X > Y) pairs: ``comparison_pairs``)."""
MAZES = ("point-maze", "multi-path-maze")
N_DIM = tuple(f"point-nd-{d}" for d in range(2, 7))
TASK_GROUPS: dict[str, tuple[str, ...]] = {
    "point-mass tasks (U-maze, multi-path maze, N-dim N = 2-6)": (*MAZES, *N_DIM),
    "mazes (U-maze, multi-path maze)": MAZES,
    "N-dim point mass, N = 2-6": N_DIM,
}
"""The groups of tasks the teachers' comparison aggregates across: all its tasks and each family
(on the N-dim tasks the uniform share of a teacher mostly lands where nothing can be reached, on
the mazes it does not). Every method with a finished run on every task of a group is aggregated
over it."""


def verdict(row: pd.Series, n: int) -> str:
    """What a P(X > Y) row supports: from ``stats.MIN_SEEDS_FOR_CI`` runs per task, 'X > Y' or
    'Y > X' where its interval excludes 0.5 and 'no reliable difference' where it contains it;
    below that, the point estimate only."""
    if n < MIN_SEEDS_FOR_CI:
        return f"point estimate ({n} run(s) per task)"
    if row["lo"] > 0.5:
        return f"{row['X']} > {row['Y']}"
    if row["hi"] < 0.5:
        return f"{row['Y']} > {row['X']}"
    return "no reliable difference"


def comparison_pairs(methods: Sequence[str]) -> list[tuple[str, str]]:
    """The pairs the comparison judges: Goal GAN against each later teacher and variant, each of
    them against uniform sampling, and each informed variant against its teacher."""
    from goalgan_core.methods import METHODS_BY_NAME

    later = [m for m in methods if m not in ("goal-gan", "uniform")]
    pairs = [("goal-gan", m) for m in later if "goal-gan" in methods]
    pairs += [(m, "uniform") for m in later if "uniform" in methods]
    pairs += [(m, METHODS_BY_NAME[m].variant_of) for m in later
              if m in METHODS_BY_NAME and METHODS_BY_NAME[m].variant_of in methods]
    return pairs


def family_tables(finals: pd.DataFrame, methods: Sequence[str]) -> dict[str, dict]:
    """Per task group of ``TASK_GROUPS``: the methods finished on all of its tasks, n (the fewest
    runs of any of them on any task), the aggregate table and the P(X > Y) table with each row's
    ``verdict``."""
    out = {}
    for group, tasks in TASK_GROUPS.items():
        present = [m for m in methods if finished_on(finals, m, tasks)]
        if len(present) < 2:
            continue
        matrices, _, n = score_matrices(finals, present, tasks)
        if n == 0:
            continue
        improvement = improvement_table(matrices, comparison_pairs(present))
        improvement["verdict"] = [verdict(row, n) for _, row in improvement.iterrows()]
        out[group] = {"tasks": list(tasks), "methods": present, "runs_per_task": n,
                      "aggregates": aggregate_table(matrices), "improvement": improvement}
    return out


def aggregate_markdown(metrics: pd.DataFrame) -> str:
    """SUMMARY.md's section of rliable aggregates: per task group, the methods finished on all of
    its tasks, with IQM, mean, median and optimality gap of final coverage. Each method takes its
    own first n runs per task (n: its fewest on any task of the group), so that a method with one
    seed so far does not cut another's five to one; intervals from ``stats.MIN_SEEDS_FOR_CI`` runs
    per task on."""
    from goalgan_core.study.plotting import METHOD_ORDER

    finals = final_scores(metrics)
    lines = ["# Aggregates across tasks (rliable)", "",
             "Final coverage of every finished run, aggregated across the tasks of a group with rliable: the "
             "interquartile mean (IQM), mean, median and optimality gap (1 - coverage, averaged), each method "
             "over its first n runs per task in seed order (n, in the table: its fewest on any task of the "
             f"group); from {MIN_SEEDS_FOR_CI} runs per task on, 95% stratified bootstrap intervals ({REPS} "
             f"resamples, random_state={SEED}).", ""]
    for group, tasks in TASK_GROUPS.items():
        methods = [m for m in METHOD_ORDER if finished_on(finals, m, tasks)]
        if not methods:
            continue
        matrices, runs = {}, {}
        for method in methods:
            own, _, runs[method] = score_matrices(finals, [method], tasks)
            matrices[method] = own[method]
        table = aggregate_table(matrices)
        lines += [f"## {group}", "", "| method | runs per task | " + " | ".join(AGGREGATES) + " |",
                  "| --- | --- |" + " --- |" * len(AGGREGATES)]
        for _, row in table.iterrows():
            n = runs[row["method"]]
            cells = [f"{row[a]:.3f} [{row[a + '_lo']:.3f}, {row[a + '_hi']:.3f}]" if n >= MIN_SEEDS_FOR_CI
                     else f"{row[a]:.3f}" for a in AGGREGATES]
            lines.append(f"| {row['method']} | {n} | " + " | ".join(cells) + " |")
        lines.append("")
        lines += _improvement_lines(finals, [m for m in methods if m in TEACHER_COMPARISON], tasks)
    return "\n".join(lines)


def _improvement_lines(finals: pd.DataFrame, methods: Sequence[str], tasks: Sequence[str]) -> list[str]:
    """The P(X > Y) rows of the teachers' comparison over a group's tasks, each with its verdict."""
    pairs = comparison_pairs(methods)
    matrices, _, n = score_matrices(finals, methods, tasks)
    if not pairs or n == 0:
        return []
    table = improvement_table(matrices, pairs)
    lines = [f"P(X > Y) over these tasks, {n} run(s) per task each; \"no reliable difference\" where the 95% "
             "interval contains 0.5:", "", "| X | Y | P(X > Y) | interval | verdict |", "| --- | --- | --- | --- | --- |"]
    for _, row in table.iterrows():
        interval = f"[{row['lo']:.2f}, {row['hi']:.2f}]" if n >= MIN_SEEDS_FOR_CI else ""
        lines.append(f"| {row['X']} | {row['Y']} | {row['P(X > Y)']:.2f} | {interval} | {verdict(row, n)} |")
    return lines + [""]
