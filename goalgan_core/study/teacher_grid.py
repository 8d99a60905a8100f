"""The runs of the beyond-the-paper comparison (``goalgan grid teacher-grid``, docs/results.md): every
later teacher (``methods.BEYOND_METHODS``) and the two methods each is compared with, Goal GAN and
uniform sampling, on the point-mass tasks of the paper, 5 seeds, at the scale and profile of the
archive's runs of those tasks (``quick``, ``code``: the U-maze's 60 outer iterations, the paper's
budget on the multi-path maze and the N-dim point mass), so that every teacher compares one to
one with the committed runs of the paper's methods. On the N-dim tasks the informed variants
(``methods.BEYOND_VARIANTS``: ALP-GMM's and RIAC's random share drawn from the achieved goals) run
beside them: there the box is mostly infeasible, and they tell a teacher's own merit from its
knowing where the agent has been.

The order is seed-major: every task and method of seed 0 first, then seed 1, and so on, so that a
grid stopped part way still holds whole seeds to compare. Finished runs are skipped, an
interrupted one resumes; each call advances the grid until its stop condition.
"""

from __future__ import annotations

from pathlib import Path
from typing import Callable, Optional, Sequence

from goalgan_core.study import sweep
from goalgan_core.study.figure_specs import spec as figure
from goalgan_core.study.grid import RunSpec, Step, standing
from goalgan_core.study.results_tree import run_path

SCALE, PROFILE = "quick", "code"
FIGURE = "beyond01_teachers"
"""The figure whose runs this grid computes (``figure_specs``: tasks, methods, seeds)."""


def specs(scale: str = SCALE, seeds: Optional[Sequence[int]] = None) -> list[RunSpec]:
    """Every run of the comparison, seed-major (beyond01's runs at ``scale``)."""
    return figure(FIGURE).runs(scale, seeds)


def status(results: str | Path) -> list[dict]:
    """Each run of the grid with its iterations done and total, in grid order."""
    return [{"run": str(run_path(results, SCALE, PROFILE, spec).relative_to(Path(results))), "spec": spec,
             **standing(results, spec, SCALE, PROFILE)} for spec in specs()]


def advance(results: str | Path, jobs: int = 1, threads: int = 1, deadline: Optional[float] = None,
            log: Callable[[str], None] = print, progress: bool = True) -> list[sweep.SweepReport]:
    """Advance the grid, one step of all its runs (``sweep.advance``, ``jobs`` runs at a time,
    ``threads`` each), until ``deadline`` (a ``time.time()`` value). Returns the step's report."""
    return sweep.advance([Step("", tuple(specs()))], SCALE, PROFILE, results, jobs, threads, deadline, log, progress)
