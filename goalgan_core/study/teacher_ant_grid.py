"""The later teachers on the Ant Maze (``goalgan grid teacher-ant-grid``), where a curriculum
matters most: the runs of ``beyond02_teachers_ant`` (``figure_specs``: ALP-GMM, Covar-GMM, RIAC
and the MEGA-style selector at the quick scale and code profile, seeds 0-2, beside Goal GAN and
uniform sampling, whose seeds 0-1 the archive holds, so their seed 2 runs here), seed-major. The
best teacher of this grid goes to the paper-budget Ant queue afterwards (docs/ant.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional

from goalgan_core.study import sweep
from goalgan_core.study.figure_specs import spec as figure
from goalgan_core.study.grid import RunSpec, Step, run_name, standing

SCALE, PROFILE = "quick", "code"
FIGURE = "beyond02_teachers_ant"


def specs() -> list[RunSpec]:
    """Every run of the grid, seed-major: beyond02's runs at the quick scale."""
    return figure(FIGURE).runs(SCALE)


def status(results: str | Path) -> list[dict]:
    """Each run of the grid with its iterations done and total, in grid order."""
    return [{"run": run_name(spec), "spec": spec, **standing(results, spec, SCALE, PROFILE)} for spec in specs()]


def advance(results: str | Path, jobs: int = 1, threads: int = 1, deadline: Optional[float] = None,
            log: Callable[[str], None] = print, progress: bool = True) -> list[sweep.SweepReport]:
    """Advance the grid in order (``sweep.advance``) until ``deadline``."""
    return sweep.advance([Step("", tuple(specs()))], SCALE, PROFILE, results, jobs, threads, deadline, log, progress)
