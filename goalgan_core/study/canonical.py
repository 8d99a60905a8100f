"""The canonical recompute (``goalgan grid canonical``, docs/figures.md): every stored run of the
quick-scale archive that was not computed the way a run of today's code computes it, recomputed
from its seed and put in its place, so that a run of the README's command gives the shipped
numbers and ``goalgan reproduce`` says identical for every shipped run on every CPU kind the pin
holds on.

A stored run is *stale* (``staleness.stale``) where its config.json records other numerics than
the pin of today or a config other than the one ``goalgan run`` builds for its (task, method,
seed) today where its method reads it, route keys included (the whole-batch point-mass TRPO,
torch's products or forward passes). A run that is current is left alone.

Each stale run is recomputed into the staging tree ``<results>/canonical/`` (the same layout),
one run after another, resumably, and the moment it finishes it replaces the stored run
(``promote``): until then every figure keeps drawing the stored run, never a partial one. The
order: the run the README's command reproduces (``FIRST``), the point-mass Goal GAN and uniform runs first (the teacher comparison reuses them), then
the point mass's other paper methods, the later teachers, and the Ant; within a group the
cheapest run first (by its stored seconds), so the spot check of ``make figures`` (the cheapest
Goal GAN run) is among the first recomputed.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path
from typing import Callable, Optional, Sequence

from goalgan_core.errors import GoalGANError
from goalgan_core.methods import BEYOND_METHODS, BEYOND_VARIANTS
from goalgan_core.results import RunStore
from goalgan_core.study import sweep
from goalgan_core.study.grid import RunSpec, config_of, run_name
from goalgan_core.study.results_tree import finished, numerics_of, route_of, run_path, stored_iterations, task_env_dim
from goalgan_core.study.staleness import defaults_drift, overrides, stale, why

SCALE, PROFILE = "quick", "code"

STAGING = "canonical"
"""The staging tree under a results tree: ``<results>/canonical/<scale>/<profile>/...``."""

ANT_TASKS = ("ant-maze", "free-ant")

MOVED = "moved.csv"
"""``<results>/canonical/moved.csv``: one row per promoted run, the stored run's final coverage
beside the recomputed one's, with the numerics and TRPO route the stored one was computed with
(``record_move``); docs/results.md's table of what the recompute moved is generated from it."""

MOVED_COLUMNS = ("scale", "profile", "task", "method", "seed", "outer_iterations", "stored_numerics",
                 "stored_route", "stored_defaults", "stored_final", "stored_last10", "recomputed_final",
                 "recomputed_last10")
"""``stored_defaults``: the config keys other than the route's that the stored run recorded
otherwise than today's code builds (``config_drift``, space-separated; empty where none): a
rerun under a teacher's changed default moves for that reason, not for the recompute's."""

FIRST = (RunSpec("point-maze", "goal-gan", 0),)
"""Recomputed before every other: the run the README's command reproduces and ``make figures``
spot-checks."""


def stored_specs(results: str | Path, scale: str = SCALE, profile: str = PROFILE) -> list[RunSpec]:
    """Every run stored under ``<results>/<scale>/<profile>``, as the spec it is a run of."""
    specs = []
    for config in sorted((Path(results) / scale / profile).glob("*/*/seed_*/config.json")):
        run = config.parent
        env, dim = task_env_dim(run.parent.parent.name)
        specs.append(RunSpec(env, run.parent.name, int(run.name.split("_", 1)[1]),
                             dim if env == "point-nd" else None))
    return specs


def _group(spec: RunSpec) -> int:
    if spec in FIRST:
        return -1
    if spec.env in ANT_TASKS:
        return 3
    if spec.method in ("goal-gan", "uniform"):
        return 0
    return 2 if spec.method in (*BEYOND_METHODS, *BEYOND_VARIANTS) else 1


def _stored_seconds(run_dir: Path) -> float:
    metrics = RunStore(run_dir).read_metrics()
    return float(metrics["wall_time_s"].iloc[-1]) if len(metrics) and "wall_time_s" in metrics else float("inf")


def specs(results: str | Path, scale: str = SCALE, profile: str = PROFILE,
          tasks: Optional[Sequence[str]] = None) -> list[RunSpec]:
    """The stale runs of the archive (of ``tasks`` only, where given), in the order they are
    recomputed (module docstring); a run already staged stays in the list until it is promoted."""
    out = []
    for spec in stored_specs(results, scale, profile):
        if tasks is not None and spec.task not in tasks:
            continue
        live = run_path(results, scale, profile, spec)
        if stale(live, spec, scale, profile):
            out.append((_group(spec), _stored_seconds(live), run_name(spec), spec))
    return [spec for *_, spec in sorted(out, key=lambda row: row[:3])]


def staging(results: str | Path) -> Path:
    return Path(results) / STAGING


def final_scores(run_dir: str | Path) -> tuple[float, float]:
    """A finished run's coverage at its last outer iteration and the mean of its last
    ``aggregate.FINAL_WINDOW`` evaluations (the teacher comparison's final score)."""
    from goalgan_core.study.aggregate import FINAL_WINDOW

    coverage = RunStore(run_dir).read_metrics().sort_values("outer_iteration")["coverage"]
    return float(coverage.iloc[-1]), float(coverage.iloc[-FINAL_WINDOW:].mean())


def record_move(results: str | Path, spec: RunSpec, stored: Path, recomputed: Path, scale: str = SCALE,
                profile: str = PROFILE) -> None:
    """Add (or replace) ``spec``'s row of ``MOVED``: the stored run's numbers and numerics beside
    the recomputed run's."""
    import pandas as pd

    from goalgan_core.results import atomic_write_bytes

    manifest = RunStore(stored).read_manifest()
    (old_final, old_last), (new_final, new_last) = final_scores(stored), final_scores(recomputed)
    row = {"scale": scale, "profile": profile, "task": spec.task, "method": spec.method, "seed": spec.seed,
           "outer_iterations": int(RunStore(recomputed).read_manifest()["config"]["run"]["outer_iterations"]),
           "stored_numerics": numerics_of(manifest), "stored_route": route_of(manifest),
           "stored_defaults": " ".join(defaults_drift(stored, spec, scale, profile)),
           "stored_final": round(old_final, 4), "stored_last10": round(old_last, 4),
           "recomputed_final": round(new_final, 4), "recomputed_last10": round(new_last, 4)}
    path = staging(results) / MOVED
    table = pd.read_csv(path, keep_default_na=False) if path.exists() else pd.DataFrame(columns=MOVED_COLUMNS)
    for column in MOVED_COLUMNS:  # a row recorded before the column existed: not recorded
        if column not in table:
            table[column] = ""
    key = ["scale", "profile", "task", "method", "seed"]
    same = (table[key].astype(str) == pd.Series({k: str(row[k]) for k in key})).all(axis=1)
    kept = table[~same]  # an empty table is not concatenated (pandas would drop its column dtypes)
    table = pd.concat([kept, pd.DataFrame([row])], ignore_index=True) if len(kept) else pd.DataFrame([row])
    table = table.sort_values(key).reset_index(drop=True)[list(MOVED_COLUMNS)]
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_bytes(path, table.to_csv(index=False).encode())


def promote(results: str | Path, spec: RunSpec, scale: str = SCALE, profile: str = PROFILE) -> Path:
    """Put a finished staged run in the place of the stored one: the stored directory is moved
    aside, the staged one renamed into its place, then the old one removed (a crash between the
    two renames leaves both, and the next call finishes the move). Its state.pt goes: a finished
    quick-scale run keeps no resumable state. Before the move the two runs' numbers go into
    ``MOVED`` (``record_move``)."""
    staged = run_path(staging(results), scale, profile, spec)
    live = run_path(results, scale, profile, spec)
    for name in ("state.pt", ".lock", ".progress.json"):
        (staged / name).unlink(missing_ok=True)
    aside = staging(results) / ".replaced" / run_name(spec)
    if live.exists() and staged.exists():
        record_move(results, spec, live, staged, scale, profile)
    if live.exists():
        if aside.exists():
            shutil.rmtree(aside)
        aside.parent.mkdir(parents=True, exist_ok=True)
        os.replace(live, aside)
    os.replace(staged, live)
    shutil.rmtree(aside, ignore_errors=True)
    return live


def stale_status(results: str | Path, scale: str = SCALE, profile: str = PROFILE,
                 tasks: Optional[Sequence[str]] = None) -> list[dict]:
    """Each stale run with its iterations recomputed so far, its total, and why it is stale (``why``),
    in recompute order."""
    rows = []
    for spec in specs(results, scale, profile, tasks):
        staged = run_path(staging(results), scale, profile, spec)
        stored = run_path(results, scale, profile, spec)
        extra = overrides(stored, spec, scale, profile)
        rows.append({"run": run_name(spec), "spec": spec, "done": max(0, stored_iterations(staged)),
                     "total": config_of(spec, scale, profile, extra).run.outer_iterations, "why": why(stored)})
    return rows


def recompute(results: str | Path, threads: int = 1, deadline: Optional[float] = None,
              log: Callable[[str], None] = print, progress: bool = True, scale: str = SCALE,
              profile: str = PROFILE, tasks: Optional[Sequence[str]] = None) -> list[sweep.SweepReport]:
    """Recompute the stale runs of ``<results>/<scale>/<profile>`` (of ``tasks`` only, where
    given) in order, one at a time, until ``deadline``; each finished run replaces the stored one
    at once. Returns one report per run started."""
    reports = []
    for spec in specs(results, scale, profile, tasks):
        staged = run_path(staging(results), scale, profile, spec)
        extra = overrides(run_path(results, scale, profile, spec), spec, scale, profile)
        total = config_of(spec, scale, profile, extra).run.outer_iterations
        if not finished(staged, total):
            report = sweep.run_sweep([spec], scale, profile, staging(results), jobs=1, threads=threads, log=log,
                                     progress=progress, overrides=extra, deadline=deadline)
            reports.append(report)
            if report.stopped or report.failed:
                break
        try:
            promote(results, spec, scale, profile)
        except (OSError, GoalGANError) as err:
            log(f"goalgan: error: could not put {staged} in place of the stored run: {err}")
            break
        log(f"promoted {run_name(spec)}: the recomputed run replaces the stored one")
    return reports


PARTS: tuple[tuple[str, Optional[tuple[str, ...]]], ...] = ((SCALE, None), ("paper", ("multi-path-maze",)))
"""What ``goalgan grid canonical`` recomputes, in order: every stale run of the quick-scale archive, then
the paper-budget multi-path maze runs (supp. Fig. 12). The paper-budget Ant runs are recomputed at
the end of the Ant queue (``ant_queue``), by the core that holds it."""


def status(results: str | Path) -> list[dict]:
    """Each stale run of ``PARTS`` with its iterations recomputed so far and its total."""
    return [{"scale": scale, **row} for scale, tasks in PARTS for row in stale_status(results, scale, PROFILE, tasks)]


def advance(results: str | Path, jobs: int = 1, threads: int = 1, deadline: Optional[float] = None,
            log: Callable[[str], None] = print, progress: bool = True) -> list[sweep.SweepReport]:
    """``goalgan grid canonical``: ``recompute`` each part of ``PARTS`` in turn until ``deadline``
    (``jobs`` is the queues' common argument: a run is promoted the moment it finishes, so they go
    one at a time)."""
    reports: list[sweep.SweepReport] = []
    for scale, tasks in PARTS:
        reports += recompute(results, threads, deadline, log, progress, scale, PROFILE, tasks)
        if reports and (reports[-1].stopped or reports[-1].failed):
            break
    return reports
