"""What an outer iteration of each method costs, measured from its stored runs.

For every (task, method) with runs in a results tree at one scale: seconds per outer iteration
(wall time over the iterations after iteration 0, from ``timing.parquet``) and the env steps an
iteration simulates, split into the policy's training batches (``env_steps``), the coverage
rollouts (``eval_env_steps``) and the method's own rollouts (``teacher_env_steps_iter``: true
label's and progress' labelling, the oracle's candidates, self-play's Alice). ``goalgan sweep
--dry-run`` projects from the same seconds on a core of its own (``budget.projection``): a run
that shared its core with other work took more wall time than it cost, and its ``budget.json``
says by how much (its CPU seconds over its wall seconds).

``goalgan costs --scale quick [--tasks ant-maze free-ant]`` prints the markdown table docs/ant.md
quotes.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Sequence

import pandas as pd

from goalgan_core.results import RunStore


def run_costs(path: str | Path) -> dict[str, float] | None:
    """One stored run's cost per outer iteration after iteration 0: ``seconds`` (wall time),
    ``core_seconds`` (the same on a core of its own: ``seconds`` times ``core_share``),
    ``training``, ``coverage`` and ``teacher`` (the method's own) env steps; None before its first
    outer iteration. ``goalgan sweep --dry-run`` projects from the same numbers."""
    metrics = RunStore(path).read_metrics()
    if metrics.empty or "wall_time_s" not in metrics or metrics["outer_iteration"].max() < 1:
        return None
    later = metrics[metrics["outer_iteration"] > 0]
    mean = (lambda c: float(later[c].mean())) if len(later) else (lambda c: float("nan"))
    seconds = float(metrics["wall_time_s"].diff().dropna().mean())
    return {"seconds": seconds, "core_seconds": seconds * core_share(path),
            "training": float(later["env_steps"].diff().dropna().mean()) if len(later) > 1 else float("nan"),
            "coverage": mean("eval_env_steps") if "eval_env_steps" in later else 0.0,
            "teacher": mean("teacher_env_steps_iter") if "teacher_env_steps_iter" in later else 0.0}


def core_share(path: str | Path) -> float:
    """The share of its wall time a run had a core to itself: its CPU seconds over its wall seconds
    as ``budget.json`` books them, at most 1 (a run at several threads uses more CPU than wall
    time, and its wall time is what a run at its threads costs); 1 where nothing is booked."""
    try:
        budget = json.loads((Path(path) / "budget.json").read_text())
        cpu, wall = float(budget["cpu_s"]), float(budget["wall_s"])
    except (FileNotFoundError, json.JSONDecodeError, KeyError, TypeError, ValueError):
        return 1.0
    return min(1.0, cpu / wall) if cpu > 0 and wall > 0 else 1.0


def method_costs(results: str | Path, scale: str, profile: str, tasks: Sequence[str]) -> pd.DataFrame:
    """One row per (task, method): runs, iterations measured, and ``run_costs`` averaged over its runs."""
    rows = []
    for (task, method), paths in _runs_by_method(results, scale, profile, tasks).items():
        costs = [(c, path) for path in paths if (c := run_costs(path)) is not None]
        if costs:
            iterations = sum(int(RunStore(p).read_metrics()["outer_iteration"].max()) for _, p in costs)
            mean = {k: _mean([c[k] for c, _ in costs]) for k in ("seconds", "training", "coverage", "teacher")}
            rows.append({"task": task, "method": method, "runs": len(costs), "iterations": iterations,
                         "s_per_iteration": mean["seconds"], "training_steps": mean["training"],
                         "coverage_steps": mean["coverage"], "teacher_steps": mean["teacher"]})
    return pd.DataFrame(rows)


def _runs_by_method(results, scale, profile, tasks) -> dict[tuple[str, str], list[Path]]:
    out: dict[tuple[str, str], list[Path]] = {}
    for task in tasks:
        for config in sorted((Path(results) / scale / profile / task).glob("*/seed_*/config.json")):
            out.setdefault((task, config.parent.parent.name), []).append(config.parent)
    return dict(sorted(out.items()))


def _mean(values: list[float]) -> float:
    values = [v for v in values if v == v]
    return sum(values) / len(values) if values else float("nan")


def markdown(table: pd.DataFrame) -> str:
    lines = ["| task | method | runs (iterations) | s / iteration | training steps | coverage steps | "
             "method's own steps |", "| --- | --- | --- | --- | --- | --- | --- |"]
    for r in table.itertuples():
        lines.append(f"| {r.task} | {r.method} | {r.runs} ({r.iterations}) | {r.s_per_iteration:.1f} | "
                     f"{r.training_steps:,.0f} | {r.coverage_steps:,.0f} | {r.teacher_steps:,.0f} |")
    return "\n".join(lines)
