"""What a grid costs: the budget its stored runs spent, and the projection of what is left.

``budget_table`` sums each (task, method)'s env steps and ``budget.json`` seconds; ``dry_run``
lists each run's state and projected seconds (``projection``: measured here, priced by its env
steps from another scale, or the task's default table) for ``goalgan sweep --dry-run``, the
sweep's status line and the figures' set-up line.
"""

from __future__ import annotations

import contextlib
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Optional, Sequence

import pandas as pd

from goalgan_core.config import SCALES
from goalgan_core.results import RunStore
from goalgan_core.study.grid import RunSpec, config_of, run_name
from goalgan_core.study.results_tree import run_path, stored_iterations


def budget_table(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path) -> pd.DataFrame:
    """Per (env, method): runs, env steps (training and teacher), CPU and wall time."""
    rows = []
    for spec in specs:
        path = run_path(out, scale, profile, spec)
        metrics = RunStore(path).read_metrics()
        if metrics.empty:
            continue
        budget = {"cpu_s": float("nan"), "wall_s": float("nan")}
        with contextlib.suppress(FileNotFoundError, json.JSONDecodeError):
            budget.update(json.loads((path / "budget.json").read_text()))
        last = metrics.iloc[-1]
        rows.append({"env": spec.task, "method": spec.method, "runs": 1, "env_steps": int(last["env_steps"]),
                     "teacher_env_steps": int(last.get("teacher_env_steps", 0) or 0),
                     "cpu_s": budget["cpu_s"], "wall_s": budget["wall_s"]})
    if not rows:
        return pd.DataFrame(columns=["env", "method", "runs", "env_steps", "teacher_env_steps", "cpu_s", "wall_s"])
    table = pd.DataFrame(rows).groupby(["env", "method"], as_index=False).sum(min_count=1)
    total = table.sum(numeric_only=True, min_count=1)
    table = pd.concat([table, pd.DataFrame([{"env": "total", "method": "", **total.to_dict()}])], ignore_index=True)
    return table.astype({"runs": int, "env_steps": int, "teacher_env_steps": int})


def dry_run(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path,
            overrides: Optional[dict[str, str]] = None) -> tuple[pd.DataFrame, float]:
    """The run list with each run's state and projected seconds, and the projected total
    (``projection``: measured here, priced by its env steps from another scale, or the task's table)."""
    table = priced(states(specs, scale, profile, out, overrides), specs, scale, profile, out)
    return table, float(table["projected_s"].sum()) if len(table) else 0.0


def priced(table: pd.DataFrame, specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path
           ) -> pd.DataFrame:
    """``states``' table of ``specs`` with each run's projected seconds for the iterations it has
    left (``projected_s``, the ``left`` column consumed) and where its price comes from (``source``)."""
    if not len(table):
        return table
    per_itr, sources = projection(specs, scale, profile, out)
    table = table.copy()
    table["projected_s"] = [left * per_itr[spec] for spec, left in zip(specs, table.pop("left"))]
    table["source"] = [sources[spec] for spec in specs]
    return table


def states(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path,
           overrides: Optional[dict[str, str]] = None) -> pd.DataFrame:
    """Each run's state ('done', 'partial', 'new'), outer iterations stored of its total, and
    iterations left (``left``), without ``dry_run``'s pricing, which reads every stored run of the
    tasks and methods concerned (a figure whose runs are all finished needs none of it)."""
    rows = []
    for spec in specs:
        total = config_of(spec, scale, profile, overrides).run.outer_iterations
        done = max(0, stored_iterations(run_path(out, scale, profile, spec)))
        state = "done" if done >= total else ("partial" if done > 0 else "new")
        rows.append({"run": run_name(spec), "state": state, "iterations": f"{done}/{total}", "left": max(0, total - done)})
    return pd.DataFrame(rows)


def measured(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path) -> dict[tuple[str, str], dict]:
    """Per (task, method), from its first run stored in ``out`` at ``scale``: ``costs.run_costs``;
    a run computed as today's code computes it first (today's numerics pin and config, routes
    included: ``staleness.stale``), since a run on an older route or with older defaults may have
    been slower or faster, and the canonical recompute prices its rerun."""
    from goalgan_core.study.costs import run_costs

    runs: dict[tuple[str, str], dict[Path, RunSpec]] = {}
    for spec in specs:
        path = run_path(out, scale, profile, spec)
        if (path / "config.json").exists():
            runs.setdefault((spec.task, spec.method), {}).setdefault(path, spec)
    measured: dict[tuple[str, str], dict] = {}
    for key, items in runs.items():
        current = (run_costs(path) for path, spec in items.items() if _current(path, spec, scale, profile))
        costs = next((c for c in current if c is not None), None)
        if costs is None:
            costs = next((c for c in map(run_costs, items) if c is not None), None)
        if costs is not None:
            measured[key] = costs
    return measured


def _current(path: Path, spec: RunSpec, scale: str, profile: str) -> bool:
    """Whether a stored run was computed as today's code computes its spec (not ``staleness.stale``);
    False for a run whose config today's code cannot read."""
    from goalgan_core.errors import GoalGANError
    from goalgan_core.study.staleness import stale

    try:
        return not stale(path, spec, scale, profile)
    except (GoalGANError, KeyError, TypeError, ValueError, OSError):
        return False


def projection(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path
               ) -> tuple[dict[RunSpec, float], dict[RunSpec, str]]:
    """Each run's projected seconds per outer iteration on a core of its own (``core_seconds``:
    a stored run that shared its core is priced at its CPU share of its wall time) and where the
    number comes from:

    * ``measured here``: runs of its task and method at this scale in ``out``;
    * ``steps from <scale>``: its method measured at another scale, priced at this scale's
      seconds per env step of a method measured here on the same task (Goal GAN first): the
      method's training steps at this scale (its config's TRPO budget), the coverage steps
      measured here, and its own rollouts per iteration as measured at the other scale (the Ant
      oracle's labelling settings do not change with the scale; true label's and progress'
      labelling grows with the goals per iteration, so theirs project low);
    * ``default table``: the task's ``TaskSpec.seconds_per_iteration``.
    """
    from goalgan_core.tasks import task_spec

    anchors = ("goal-gan", "uniform")
    wanted = [replace(s, method=m, seed=seed) for s in specs for m in dict.fromkeys((s.method,) + anchors)
              for seed in range(10)]
    by_scale = {sc: measured(wanted, sc, profile, out) for sc in SCALES}
    per_itr, sources = {}, {}
    for spec in specs:
        key = (spec.task, spec.method)
        if key in by_scale[scale]:
            per_itr[spec], sources[spec] = by_scale[scale][key]["core_seconds"], "measured here"
            continue
        per_itr[spec], sources[spec] = task_spec(spec.env).seconds_per_iteration, "default table"
        anchor = next((by_scale[scale][(spec.task, m)] for m in anchors if (spec.task, m) in by_scale[scale]), None)
        other = next((sc for sc in SCALES if sc != scale and key in by_scale[sc]), None)
        if anchor is None or other is None:
            continue
        cfg = config_of(spec, scale, profile)
        training = cfg.trpo.inner_iterations * cfg.trpo.batch_size * (1 if cfg.trpo.batch_unit == "steps" else cfg.env.horizon)
        steps = training + anchor["coverage"] + by_scale[other][key]["teacher"]
        per_step = anchor["core_seconds"] / (anchor["training"] + anchor["coverage"] + anchor["teacher"])
        per_itr[spec], sources[spec] = per_step * steps, f"steps from {other}"
    return per_itr, sources


def seconds_per_iteration(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path) -> dict[RunSpec, float]:
    """Each run's projected seconds per outer iteration (``projection``)."""
    return projection(specs, scale, profile, out)[0]


def print_table(frame: pd.DataFrame, file=sys.stdout) -> None:
    print(frame.to_string(index=False, float_format=lambda v: f"{v:,.1f}"), file=file)
