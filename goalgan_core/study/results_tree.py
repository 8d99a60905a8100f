"""The study's results tree: ``<results>/<scale>/<profile>/<task>/<method>/seed_<s>/``.

The one place that knows the layout and what "finished" means:

* ``run_path`` builds a run's directory (from a ``grid.RunSpec`` or any row with task, method and
  seed), ``run_paths`` the directories of a metrics table (the figures' sidecars);
* ``stored_iterations`` and ``finished``: a run is finished when all of its outer iterations are
  stored (its config's count, or the count a caller is about to run it to);
* ``numerics_of`` and ``route_of``: how a stored run computed (the pin it ran under, its TRPO
  route), which the reports state beside its numbers;
* ``load_runs`` reads the runs of a tree (all of them, or those of a grid) as one metrics table
  with the columns that name each run and whether it is finished.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Iterable, Optional

import pandas as pd

from goalgan_core.results import RunStore


def run_path(results: str | Path, scale: str, profile: str, run: Any) -> Path:
    """The directory of one run: ``run`` has ``task`` (the env name, ``point-nd-<N>`` for the N-dim
    point mass), ``method`` and ``seed``, as a ``grid.RunSpec`` or a row of a metrics table does."""
    return Path(results) / scale / profile / run.task / run.method / f"seed_{int(run.seed)}"


def run_paths(metrics: pd.DataFrame, results: str | Path, scale: str, profile: str) -> list[str]:
    """The directories of the runs a metrics table (task, method, seed columns) holds, sorted."""
    runs = metrics[["task", "method", "seed"]].drop_duplicates().sort_values(["task", "method", "seed"])
    return [str(run_path(results, scale, profile, r)) for r in runs.itertuples()]


def task_env_dim(task: str) -> tuple[str, int]:
    """The env and dimension of a task directory name (``point-nd-<N>`` is the N-dim point mass)."""
    if task.startswith("point-nd-") and task.rsplit("-", 1)[1].isdigit():
        return "point-nd", int(task.rsplit("-", 1)[1])
    return task, 2


def stored_iterations(run_dir: str | Path) -> int:
    """The last outer iteration a run directory holds; -1 where it holds none."""
    store = RunStore(run_dir)
    if not store.metrics_path.exists():
        return -1
    metrics = store.read_metrics()
    return int(metrics["outer_iteration"].max()) if len(metrics) else -1


def outer_iterations(run_dir: str | Path) -> int:
    """The outer iterations a stored run is to reach, from its ``config.json`` (the raw manifest:
    a plugin task's config would need its module to validate)."""
    return int(RunStore(run_dir).read_manifest()["config"]["run"]["outer_iterations"])


def finished(run_dir: str | Path, total: Optional[int] = None) -> bool:
    """All of a run's outer iterations are stored: ``total`` of them, or where None the count its
    own config asks for (a run with no config has not started)."""
    if total is None:
        if not (Path(run_dir) / "config.json").exists():
            return False
        total = outer_iterations(run_dir)
    return _all_stored(stored_iterations(run_dir), total)


def numerics_of(manifest: dict) -> str:
    """'pin N', or 'native' for a run stored without the pin. A pinned run that records no version
    ran under pin 1 (the version came with pin 2); a run that went on under a later pin
    (``numerics.upgrades``) says from which outer iteration: 'pin 1, pin 2 from iteration 167'."""
    recorded = manifest.get("numerics") or {}
    if recorded.get("mode") != "pinned":
        return "native"
    pin = recorded.get("pin", 1)
    label = f"pin {pin}"
    for resumed in manifest.get("resumed") or []:
        later = resumed.get("numerics") or {}
        if later.get("mode") == "pinned" and later.get("pin", 1) > pin:
            pin = later.get("pin", 1)
            label += f", pin {pin} from iteration {resumed['from_outer_iteration']}"
    return label


def route_of(manifest: dict) -> str:
    """The TRPO route a stored config records (``config.ROUTE_KEYS``, a missing key read as the
    value runs stored before it computed with): 'whole batch', or the chunked route's products
    and forward passes."""
    from goalgan_core.config import with_stored_route

    trpo = with_stored_route(manifest["config"])["trpo"]
    if int(trpo["chunk_rows"]) == 0:
        return "whole batch"
    return f"chunked, products {trpo['products']}, forward {trpo['forward']}"


def numerics_label(run_dir: str | Path) -> str:
    """'pin N' or 'native': the numerics a stored run records (``numerics_of``)."""
    return numerics_of(RunStore(run_dir).read_manifest())


def _all_stored(last_iteration: int, total: int) -> bool:
    return last_iteration >= total


def load_runs(results_dir: str | Path, scale: Optional[str] = None, profile: Optional[str] = None,
              finished_only: bool = False, runs: Optional[Iterable[Any]] = None) -> pd.DataFrame:
    """Metrics of the runs in a results tree, one row per stored outer iteration, with columns
    scale, profile, task, env, dim, method, seed, finished (``finished``) and the run's
    ``run_dir``. ``runs`` (with ``scale`` and ``profile``): only these runs (``run_path``), in
    their order; otherwise every run under the tree, sorted by directory."""
    if runs is not None:
        if scale is None or profile is None:
            raise ValueError("load_runs(runs=...) needs the scale and profile of the runs")
        paths = [run_path(results_dir, scale, profile, r) / "metrics.parquet" for r in runs]
    else:
        paths = sorted(Path(results_dir).glob(f"{scale or '*'}/{profile or '*'}/*/*/seed_*/metrics.parquet"))
    frames = []
    for metrics_path in paths:
        run = metrics_path.parent
        seed_text = run.name.split("_", 1)[1]
        if not seed_text.isdigit() or not metrics_path.exists():
            continue
        frame = RunStore(run).read_metrics()
        if frame.empty:
            continue
        done = _all_stored(int(frame["outer_iteration"].max()), outer_iterations(run))
        if finished_only and not done:
            continue
        task = run.parent.parent.name
        env, dim = task_env_dim(task)
        frames.append(frame.assign(scale=run.parents[3].name, profile=run.parents[2].name, task=task, env=env,
                                   dim=dim, method=run.parent.name, seed=int(seed_text), finished=done,
                                   run_dir=str(run)))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()
