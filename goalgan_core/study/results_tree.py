"""The study's results tree: ``<results>/<scale>/<profile>/<task>/<method>/seed_<s>/``.

The one place that knows the layout: ``run_path`` builds a run's directory (``sweep.run_dir``
for a ``RunSpec``), ``run_paths`` the directories of a metrics table (the figures' sidecars),
``load_runs`` reads every run under a tree with the columns that name it and whether it is
finished, so every loader agrees on what "finished" means (all of the config's outer
iterations stored).
"""

from __future__ import annotations

from pathlib import Path
from typing import Optional

import pandas as pd

from goalgan_core.results import RunStore


def run_path(results: str | Path, scale: str, profile: str, task: str, method: str, seed: int) -> Path:
    """The directory of one run (``task``: the env name, ``point-nd-<N>`` for the N-dim point mass)."""
    return Path(results) / scale / profile / task / method / f"seed_{seed}"


def run_paths(metrics: pd.DataFrame, results: str | Path, scale: str, profile: str) -> list[str]:
    """The directories of the runs a metrics table (task, method, seed columns) holds, sorted."""
    runs = metrics[["task", "method", "seed"]].drop_duplicates().sort_values(["task", "method", "seed"])
    return [str(run_path(results, scale, profile, r.task, r.method, int(r.seed))) for r in runs.itertuples()]


def task_env_dim(task: str) -> tuple[str, int]:
    """The env and dimension of a task directory name (``point-nd-<N>`` is the N-dim point mass)."""
    if task.startswith("point-nd-") and task.rsplit("-", 1)[1].isdigit():
        return "point-nd", int(task.rsplit("-", 1)[1])
    return task, 2


def load_runs(results_dir: str | Path, scale: Optional[str] = None, profile: Optional[str] = None,
              finished_only: bool = False) -> pd.DataFrame:
    """Metrics of every run in a results tree, one row per stored outer iteration, with columns
    scale, profile, task, env, dim, method, seed, finished (and the run's ``run_dir``)."""
    frames = []
    pattern = f"{scale or '*'}/{profile or '*'}/*/*/seed_*/metrics.parquet"
    for metrics_path in sorted(Path(results_dir).glob(pattern)):
        run = metrics_path.parent
        seed_text = run.name.split("_", 1)[1]
        if not seed_text.isdigit():
            continue
        store = RunStore(run)
        frame = store.read_metrics()
        if frame.empty:
            continue
        # the raw manifest: a plugin task's config would need its module to validate
        total = store.read_manifest()["config"]["run"]["outer_iterations"]
        finished = bool(frame["outer_iteration"].max() >= total)
        if finished_only and not finished:
            continue
        task = run.parent.parent.name
        env, dim = task_env_dim(task)
        frames.append(frame.assign(scale=run.parents[3].name, profile=run.parents[2].name, task=task, env=env,
                                   dim=dim, method=run.parent.name, seed=int(seed_text), finished=finished,
                                   run_dir=str(run)))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
