"""The quick-scale Ant grid (``goalgan grid ant-quick-grid``, docs/ant.md): every method of the
paper's Ant figures besides Goal GAN and uniform sampling (whose runs the archive has), on the Ant
tasks each figure draws it on (SAGG-RIAC: the Ant Maze), seeds 0 and 1, at the quick scale and code profile. It is the end-to-end check of each method on
the Ant, and what fig02 at the quick scale and supp08's Ant panels draw.

The order is method-major: a method joins fig02 only once its four runs (two tasks, two seeds)
are committed (``figure_specs.ANT_METHODS_AT``), so each method's four come together, the methods with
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
"""The order the methods are run in (the oracle last: its labelling makes it the longest)."""

SEEDS = (0, 1)


def specs() -> list[RunSpec]:
    """Every run of the grid, method-major: the quick-scale runs fig02 and supp08 draw
    (``figure_specs.ant_figure_specs``, ``figure_specs.variant_ant_specs``) but Goal GAN's and uniform's, which
    the archive holds; so the grid runs nothing a figure does not draw."""
    from goalgan_core.study.figure_specs import ant_figure_specs, variant_ant_specs

    drawn = {s for s in ant_figure_specs(SCALE, SEEDS) + variant_ant_specs(SCALE, SEEDS)
             if s.method not in ("goal-gan", "uniform")}
    rank = {m: i for i, m in enumerate(METHODS)}
    return sorted(drawn, key=lambda s: (rank[s.method], s.env != "ant-maze", s.seed))


def status(results: str | Path) -> list[dict]:
    """Each run of the grid with its iterations done and total, in grid order."""
    return [{"run": run_name(spec), "spec": spec, **standing(results, spec, SCALE, PROFILE)} for spec in specs()]


def advance(results: str | Path, jobs: int = 1, threads: int = 1, deadline: Optional[float] = None,
            log: Callable[[str], None] = print, progress: bool = True) -> list[sweep.SweepReport]:
    """Advance the grid, one step of all its runs (``sweep.advance``, ``jobs`` runs at a time,
    ``threads`` each), until ``deadline`` (a ``time.time()`` value). Returns the step's report."""
    return sweep.advance([Step("", tuple(specs()))], SCALE, PROFILE, results, jobs, threads, deadline, log, progress)
