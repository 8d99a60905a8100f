"""The study's long grids, one registry: ``goalgan grid NAME [--status | --dry-run | --minutes N]``
and ``make grid NAME=... MINUTES=...``.

Each grid is a fixed, ordered list of runs too long for one stretch of work: a call advances it,
one run at a time per job at one thread, until its stop condition; the next call (on any machine,
from the committed results tree) resumes where it stopped. The lists themselves live with what
they serve: the figures' specs (``figure_specs``, from which ``ant_quick_grid`` and ``teacher_grid`` derive theirs), the Ant
queue (``ant_queue``), the canonical recompute (``canonical``). Every module exposes ``status``
(a row per run: ``run``, ``done``, ``total``, and ``spec``) and ``advance``.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import ModuleType

from goalgan_core.errors import ConfigError
from goalgan_core.study import ant_queue, ant_quick_grid, canonical, teacher_ant_grid, teacher_grid


@dataclass(frozen=True)
class Grid:
    name: str
    module: ModuleType
    """The module that holds its ordered runs and stop rule (``status``, ``advance``)."""
    scale: str
    description: str

    def load(self) -> ModuleType:
        return self.module

    def status(self, results: str | Path) -> list[dict]:
        """Each run with iterations done and total, in order, and the core-hours left at its
        method's measured seconds per outer iteration on its task (``budget.projection``)."""
        from goalgan_core.study.budget import seconds_per_iteration

        rows = self.load().status(results)
        per_itr = {}
        for scale in {r.get("scale", self.scale) for r in rows}:
            specs = [r["spec"] for r in rows if r.get("scale", self.scale) == scale]
            per_itr.update({(scale, s): v for s, v in seconds_per_iteration(specs, scale, "code", results).items()})
        return [{**{k: v for k, v in r.items() if k != "spec"},
                 "left_h": round(max(0, r["total"] - r["done"]) * per_itr[(r.get("scale", self.scale), r["spec"])]
                                 / 3600, 2)} for r in rows]

    def advance(self, results: str | Path, jobs: int, threads: int, deadline: float | None, progress: bool):
        return self.load().advance(results, jobs, threads, deadline, progress=progress)


GRIDS: dict[str, Grid] = {grid.name: grid for grid in (
    Grid("canonical", canonical, "quick",
         "recompute every stale run of the shipped archive (other numerics than today's pin, or another config or "
         "route than goalgan run gives today) and put it in the stored run's place once it finishes (docs/figures.md)"),
    Grid("teacher-grid", teacher_grid, "quick",
         "the later teachers' comparison: every teacher (and on the N-dim tasks its informed variant), Goal GAN and "
         "uniform on the point-mass tasks, 5 seeds, seed-major (docs/results.md)"),
    Grid("teacher-ant-grid", teacher_ant_grid, "quick",
         "beyond02's runs: the later teachers on the Ant Maze at the quick scale, seeds 0-2, beside Goal GAN and uniform (their "
         "seed 2), seed-major"),
    Grid("ant-quick-grid", ant_quick_grid, "quick",
         "the quick-scale Ant runs of fig02 and supp08 besides Goal GAN and uniform, seeds 0-1, a method's runs "
         "together (docs/ant.md)"),
    Grid("ant-queue", ant_queue, "paper",
         "the paper-budget Ant queue: every method of the paper's Ant figures in a fixed order, then the pinned "
         "recomputes of the older paper-budget Ant runs (docs/ant.md)"),
)}


def grid(name: str) -> Grid:
    if name not in GRIDS:
        raise ConfigError(f"grid {name!r} is unknown; choose one of {', '.join(GRIDS)}")
    return GRIDS[name]
