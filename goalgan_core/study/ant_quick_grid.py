"""The quick-scale Ant grid (``goalgan ant-quick-grid``, docs/ant.md): every method of the paper's
Ant figures besides Goal GAN and uniform sampling (whose runs the archive has), on both Ant tasks,
seeds 0 and 1, at the quick scale and code profile. It is the end-to-end check of each method on
the Ant, and what fig02 at the quick scale and supp08's Ant panels draw.

The order is method-major: a method joins fig02 only once its four runs (two tasks, two seeds)
are committed (``figures.ANT_METHODS_AT``), so each method's four come together, the methods with
the fewest core-hours left first and the oracle last (its labelling rollouts make an Ant Maze
run about two hours; docs/ant.md measures each method's outer iteration). Finished runs are
skipped, an interrupted one resumes; each call advances the grid until its stop condition.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from goalgan_core.study import sweep
from goalgan_core.study.grid import RunSpec, Step, run_name, standing

SCALE, PROFILE = "quick", "code"

METHODS = ("sagg-riac", "self-play", "gan-fit-all", "uniform-l2", "goal-gan-progress", "goal-gan-true-label",
           "oracle")
"""In the order they are run."""

TASKS = ("ant-maze", "free-ant")
SEEDS = (0, 1)


def specs() -> list[RunSpec]:
    """Every run of the grid, method-major."""
    return [RunSpec(task, method, seed) for method in METHODS for task in TASKS for seed in SEEDS]


def status(results: str | Path) -> list[dict]:
    """Each run of the grid with its iterations done and total, in grid order."""
    return [{"run": run_name(spec), **standing(results, spec, SCALE, PROFILE)} for spec in specs()]


def advance(results: str | Path, jobs: int = 1, threads: int = 1, deadline: Optional[float] = None,
            log: Callable[[str], None] = print, progress: bool = True) -> list[sweep.SweepReport]:
    """Advance the grid, one step of all its runs (``sweep.advance``, ``jobs`` runs at a time,
    ``threads`` each), until ``deadline`` (a ``time.time()`` value). Returns the step's report."""
    return sweep.advance([Step("", tuple(specs()))], SCALE, PROFILE, results, jobs, threads, deadline, log, progress)
