"""What a sweep prints while it runs: one status line for the grid, and each run's progress.

A running run writes its last iteration and coverage to ``<run>/.progress.json``
(``worker.execute_run``); the status line reads it, and the time left is the budget's projection
(``budget.projection``) of what is not done, spread over the jobs.
"""

from __future__ import annotations

import json
from typing import Optional

from goalgan_core.results import RunStore
from goalgan_core.study.grid import RunSpec, run_name
from goalgan_core.study.results_tree import run_path


def last_coverage(root: str, scale: str, profile: str, spec: RunSpec) -> str:
    """The coverage of a run's last stored iteration, as printed when it is done."""
    metrics = RunStore(run_path(root, scale, profile, spec)).read_metrics()
    return f"{metrics['coverage'].iloc[-1]:.3f}" if not metrics.empty else "?"


def run_progress(root: str, scale: str, profile: str, spec: RunSpec) -> Optional[dict]:
    """A running run's ``.progress.json`` (iteration, total, coverage), None before its first one."""
    try:
        p = json.loads((run_path(root, scale, profile, spec) / ".progress.json").read_text())
        return p if {"iteration", "total", "coverage"} <= set(p) else None
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def status_line(done: int, failed: int, running, busy, root: str, scale: str, profile: str,
                total: Optional[int] = None, eta_s: Optional[float] = None) -> str:
    """'3/12 done, 2 running, 1 waiting for a lock, 0 failed, about 25 min left | task/method/seed
    itr 12/60 cov 0.41 | ...': ``done`` runs finished or skipped as finished, ``failed`` runs that
    raised (the time left: ``dry_run``'s projection of what is not done, spread over the jobs)."""
    parts = []
    for spec in running:
        p = run_progress(root, scale, profile, spec)
        parts.append(f"{run_name(spec)} starting" if p is None else
                     f"{run_name(spec)} itr {p['iteration']}/{p['total']} cov {p['coverage']:.2f}")
    head = (f"{done}{'' if total is None else f'/{total}'} done, {len(parts)} running, {len(busy)} waiting for a lock, "
            f"{failed} failed" + ("" if eta_s is None else f", about {duration(eta_s)} left"))
    return " | ".join([head] + parts)


def duration(seconds: float) -> str:
    """'25 min', '3.4 h'."""
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{max(1, round(seconds / 60))} min"
