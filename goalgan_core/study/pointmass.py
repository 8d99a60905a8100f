"""The point-mass study: many runs (env x method x seed) into one results tree, then figures.

Results tree: ``<results>/<scale>/<profile>/<task>/<method>/seed_<s>/`` (``results_tree``). Finished runs are reused,
interrupted ones resumed, so ``make figures`` can be rerun cheaply and continues after a crash.
Quick-look figures (``goalgan study``) land in ``study_figures/`` with JSON sidecars; the paper's
figures come from the notebooks (``goalgan figures``: ``figure_specs``, ``notebook_runner``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Sequence

import pandas as pd

from goalgan_core.results import RunStore
from goalgan_core.study.figure_files import save
from goalgan_core.study.figure_specs import NDIM_DIMS
from goalgan_core.study.grid import RunSpec
from goalgan_core.study.results_tree import run_path, run_paths
from goalgan_core.study.sweep import run_sweep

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


def _sidecar(frame: pd.DataFrame, scale: str, profile: str, results: Path, ci: str, what: str) -> dict:
    return {"what": what, "scale": scale, "profile": profile, "statistic": ci,
            "seeds": sorted(int(s) for s in frame["seed"].unique()),
            "runs": run_paths(frame, results, scale, profile), "outer_iterations": int(frame["outer_iteration"].max())}
