"""The point-mass study: many runs (env x method x seed) into one results tree, then figures.

Results tree: ``<results>/<scale>/<profile>/<task>/<method>/seed_<s>/`` (``results_tree``). Finished runs are reused,
interrupted ones resumed, so ``make figures`` can be rerun cheaply and continues after a crash.
Quick-look figures (``goalgan study``) land in ``study_figures/`` with JSON sidecars; the paper's
figures come from the notebooks (``goalgan figures``, ``figures.py``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import pandas as pd

from goalgan_core.results import RunStore
from goalgan_core.study.figure_files import save
from goalgan_core.study.grid import RunSpec
from goalgan_core.study.results_tree import run_path, run_paths
from goalgan_core.study.stats import BOOTSTRAP
from goalgan_core.study.sweep import run_sweep

NDIM_DIMS = (2, 3, 4, 5, 6)


def point_mass_specs(seeds: Sequence[int], methods: Sequence[str] = ("goal-gan", "uniform"),
                     dims: Sequence[int] = NDIM_DIMS) -> list[RunSpec]:
    specs = [RunSpec(env, m, s) for env in ("point-maze", "multi-path-maze") for m in methods for s in seeds]
    specs += [RunSpec("point-nd", m, s, d) for d in dims for m in methods for s in seeds]
    return specs


def run_study(specs: Sequence[RunSpec], scale: str, profile: str, results: Path, jobs: int = 1,
              log=print) -> list[str]:
    """Run every spec not yet complete, ``jobs`` at a time, through the sweep machinery (one
    process per run, run locks); failures are collected and returned, the others go on."""
    report = run_sweep(specs, scale, profile, results, jobs=jobs, log=log, progress=False)
    return [f"{spec}: {error}" for spec, error in report.failed]


def point_mass_figures(metrics: pd.DataFrame, scale: str, profile: str, results: Path, figures: Path) -> list[Path]:
    """Coverage curves of the two mazes and final coverage vs dimension of the N-dim point mass."""
    import matplotlib.pyplot as plt

    from goalgan_core.study.plotting import CI_METHOD, plot_coverage_curves, plot_coverage_vs_dim

    written = []
    titles = {"point-maze": "Point-mass U-maze", "multi-path-maze": "Multi-path point-mass maze"}
    for env, title in titles.items():
        sub = metrics[metrics["env"] == env]
        if sub.empty:
            continue
        fig, ax = plt.subplots(figsize=(5, 3.6))
        plot_coverage_curves(sub, ax=ax, title=f"{title} ({scale} scale, {profile} profile)")
        written += save(fig, f"coverage_{env.replace('-', '_')}", figures,
                        _sidecar(sub, scale, profile, results, CI_METHOD, f"coverage vs outer iteration, {title}"))
        plt.close(fig)
    if not metrics[(metrics["env"] == "point-maze") & (metrics["method"] == "goal-gan")].empty:
        paths = goal_snapshots_figure(metrics, scale, profile, results, figures)
        written += paths
    nd = metrics[metrics["env"] == "point-nd"]
    if not nd.empty:
        last = nd.loc[nd.groupby(["task", "method", "seed"])["outer_iteration"].idxmax()]
        fig, ax = plt.subplots(figsize=(5, 3.6))
        iters = int(last["outer_iteration"].max())
        plot_coverage_vs_dim(last, ax=ax, title=f"N-dim point mass, coverage after {iters} itr ({scale} scale)")
        written += save(fig, "coverage_vs_dim_point_nd", figures,
                        _sidecar(last, scale, profile, results, CI_METHOD, f"coverage after {iters} outer iterations vs dimension N"))
        plt.close(fig)
    return written


def goal_snapshots_figure(metrics: pd.DataFrame, scale: str, profile: str, results: Path, figures: Path,
                          env: str = "point-maze") -> list[Path]:
    """Goals trained on (top) and coverage maps (bottom) of one Goal GAN run at three iterations:
    the point-mass analogue of the paper's Ant Maze Figs. 3 and 4."""
    import matplotlib.pyplot as plt

    from goalgan_core.study.plotting import goal_snapshot_grid, snapshot_iterations
    from goalgan_core.study.snapshots import goal_snapshots

    runs = metrics[(metrics["env"] == env) & (metrics["method"] == "goal-gan")]
    seed = int(runs["seed"].min())
    last = int(runs[runs["seed"] == seed]["outer_iteration"].max())
    if last < 3:
        return []
    store = RunStore(run_path(results, scale, profile, RunSpec(env, "goal-gan", seed)))
    if not (store.dir / "config.json").exists():
        return []
    iterations = snapshot_iterations(last)
    fig = goal_snapshot_grid(goal_snapshots(store, iterations), f"Goal GAN on the {env} (seed {seed}, {scale} scale, {profile} profile)")
    sidecar = {"what": "training goals (green high reward, blue GOID, red low reward, grey < 2 attempts) "
               "and per-goal success (jet 0-1, 3 rollouts each)", "scale": scale, "profile": profile,
               "seeds": [seed], "iterations": iterations, "runs": [str(store.dir)]}
    paths = save(fig, f"goals_coverage_{env.replace('-', '_')}", figures, sidecar)
    plt.close(fig)
    return paths


SUMMARY_KEY = ["profile", "task", "method"]


def summary_table(metrics: pd.DataFrame, profile: str) -> pd.DataFrame:
    """Final coverage per task and method of one profile's runs: mean, interval (``stats.mean_and_interval``),
    per-seed values and the mean wall time of a run (text cells, as SUMMARY.md shows them)."""
    from goalgan_core.study.stats import mean_and_interval

    rows = []
    last = metrics.loc[metrics.groupby(["task", "method", "seed"])["outer_iteration"].idxmax()]
    for (task, method), group in last.groupby(["task", "method"], sort=True):
        group = group.sort_values("seed")
        mean, interval = mean_and_interval(group["coverage"].to_numpy(), 3)
        rows.append({"profile": profile, "task": task, "method": method,
                     "outer iterations": str(int(group["outer_iteration"].min())), "coverage (mean)": f"{mean:.3f}",
                     "interval": str(interval or "- (one seed)"),
                     "per seed": ", ".join(f"{int(s)}: {c:.3f}" for s, c in zip(group["seed"], group["coverage"])),
                     "wall time per run (s)": f"{group['wall_time_s'].mean():.0f}"})
    return pd.DataFrame(rows, columns=SUMMARY_KEY + SUMMARY_COLUMNS)


SUMMARY_COLUMNS = ["outer iterations", "coverage (mean)", "interval", "per seed", "wall time per run (s)"]


def keep_other_rows(old: pd.DataFrame, new: pd.DataFrame) -> pd.DataFrame:
    """``new`` plus the rows of ``old`` whose (profile, task, method) ``new`` lacks: a partial
    results tree (``goalgan figures --only``) adds or updates its runs' rows only. The result has
    ``new``'s columns: a column the summary no longer writes does not live on in the kept rows."""
    keys = set(map(tuple, new[SUMMARY_KEY].to_numpy()))
    kept = old[[tuple(k) not in keys for k in old[SUMMARY_KEY].to_numpy()]]
    kept = kept[[c for c in new.columns if c in kept.columns]]
    return pd.concat([new, kept], ignore_index=True).sort_values(SUMMARY_KEY).reset_index(drop=True)[new.columns]


def summary_markdown(table: pd.DataFrame, scale: str) -> str:
    """SUMMARY.md from ``summary_table`` rows: a section per profile (code first)."""
    parts = []
    for profile in sorted(table["profile"].unique(), key=lambda p: (p != "code", p)):
        rows = table[table["profile"] == profile].sort_values(["task", "method"])
        lines = [f"# Final coverage of every run ({scale} scale, {profile} profile)", "",
                 "Generated from the runs in the results tree; mean over seeds with an interval: from 5 seeds "
                 f"on a bootstrap interval ({BOOTSTRAP}), with 2-4 seeds their range.", "",
                 "| task | method | " + " | ".join(SUMMARY_COLUMNS) + " |", "| --- | --- |" + " --- |" * len(SUMMARY_COLUMNS)]
        lines += ["| " + " | ".join(str(r[c]) for c in ["task", "method", *SUMMARY_COLUMNS]) + " |"
                  for _, r in rows.iterrows()]
        parts.append("\n".join(lines) + "\n")
    return "\n".join(parts or ["# No finished runs\n"])


def _sidecar(frame: pd.DataFrame, scale: str, profile: str, results: Path, ci: str, what: str) -> dict:
    return {"what": what, "scale": scale, "profile": profile, "statistic": ci,
            "seeds": sorted(int(s) for s in frame["seed"].unique()),
            "runs": run_paths(frame, results, scale, profile), "outer_iterations": int(frame["outer_iteration"].max())}
