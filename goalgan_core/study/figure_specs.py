"""The figure registry: one ``FigureSpec`` per notebook, naming the paper figure it regenerates
and the runs it draws at each scale.

Everything that decides which runs exist lives here: the notebooks take their runs from
``FIGURES[name].runs(scale, seeds, ant_seeds)``, and the grids that compute them
(``ant_quick_grid``, ``teacher_grid``) are derived from the same specs, so that no grid runs
what no figure draws. What a figure *says* about its runs is the notebook's: a spec holds data,
never a sentence.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping, Optional, Sequence

import pandas as pd

from goalgan_core.errors import ConfigError
from goalgan_core.study.grid import RunSpec

SCALES = ("smoke", "quick", "paper")

DEFAULT_SEEDS = {"smoke": [0], "quick": [0, 1, 2, 3, 4], "paper": [0, 1, 2, 3, 4]}
"""Seeds a figure uses when its ``seeds`` parameter is None: at ``quick`` the N-dim and multi-path
figures run the paper's budget (``profiles.PAPER_BUDGET_AT_QUICK``) with 5 seeds."""

ANALOGUE_SEEDS = {"smoke": [0], "quick": [0, 1, 2], "paper": [0, 1, 2, 3, 4]}
"""Seeds of the point-mass U-maze analogues of Ant figures (supplement Fig. 8) when ``seeds`` is
None: at ``quick`` (60 outer iterations, 5-10 min a run) three seeds keep ``make figures`` shorter."""

ANT_SEEDS = {"smoke": [0], "quick": [0, 1], "paper": [0, 1, 2]}
"""Seeds of the Ant runs a figure uses when its ``ant_seeds`` parameter is None: an Ant run at the
quick scale takes 10-30 min here, so the quick figures use two seeds (the snapshot figures the
first); at the paper's budget the queue's three seeds (docs/ant.md), drawn as far as they got:
the curves average a method's finished seeds and draw a seed in progress apart
(``plotting._mean_with_band``), the snapshot figures draw seed 0."""

TEACHER_SEEDS = {"smoke": [0], "quick": [0, 1, 2, 3, 4], "paper": [0, 1, 2, 3, 4]}
"""Seeds of the teacher comparison (beyond01, ``goalgan grid teacher-grid``)."""


def default_seeds(scale: str, seeds: Optional[Sequence[int]] = None,
                  table: Mapping[str, list[int]] = DEFAULT_SEEDS) -> list[int]:
    """``seeds`` if given, else the scale's entry of ``table``."""
    if scale not in SCALES:
        raise ConfigError(f"scale {scale!r} is unknown; choose one of {', '.join(SCALES)}")
    return list(seeds) if seeds is not None else list(table[scale])


# --- the Ant figures' tables -------------------------------------------------------------------

ANT_TASKS = ("free-ant", "ant-maze")

ANT_PANELS: dict[str, tuple[str, ...]] = {
    "baselines": ("goal-gan", "uniform", "uniform-l2", "self-play", "sagg-riac"),
    "ablations": ("goal-gan", "gan-fit-all", "oracle"),
}
"""The methods of each row of Fig. 2 (SAGG-RIAC only on the Ant Maze, as in the paper)."""

ANT_METHODS_AT: dict[str, tuple[str, ...]] = {
    "smoke": ("goal-gan", "uniform"),
    "quick": ("goal-gan", "uniform", "uniform-l2", "sagg-riac", "self-play", "gan-fit-all", "oracle"),
    "paper": ("goal-gan", "uniform", "uniform-l2", "self-play", "sagg-riac", "gan-fit-all", "oracle"),
}
"""The methods fig02 draws at each scale. At ``paper`` every method of the figure, as far as the
paper-budget queue got (``goalgan grid ant-queue``, docs/ant.md; drawn with ``unfinished``). At
``quick`` every method of the figure, whose runs ``goalgan grid ant-quick-grid`` computed and the
archive holds, so that ``make figures`` computes none."""

VARIANTS = ("goal-gan", "goal-gan-true-label", "goal-gan-progress")
"""supp08's methods: Goal GAN and its two labelling variants."""

VARIANT_ANT_TASKS_AT: dict[str, tuple[str, ...]] = {"smoke": ("ant-maze",), "quick": ("ant-maze", "free-ant"),
                                                   "paper": ()}
"""The Ant tasks on which supp08 draws our runs of its three methods at each scale; on the others
it draws the paper's curves only. At ``paper`` the queue has not reached the variants."""


def in_ant_figure(method: str, env: str) -> bool:
    """Whether Fig. 2 has ``method`` on ``env``: every method on both tasks but SAGG-RIAC, which
    the paper runs on the Ant Maze only."""
    return not (method == "sagg-riac" and env == "free-ant")


def ant_figure_specs(scale: str, seeds: Sequence[int]) -> list[RunSpec]:
    """fig02's runs at a scale: each of its methods on both tasks (SAGG-RIAC on the Ant Maze only)."""
    return [RunSpec(env, method, s) for env in ANT_TASKS for method in ANT_METHODS_AT[scale]
            if in_ant_figure(method, env) for s in seeds]


def variant_ant_specs(scale: str, seeds: Sequence[int]) -> list[RunSpec]:
    """supp08's Ant runs at a scale: the three variants on ``VARIANT_ANT_TASKS_AT[scale]``."""
    return [RunSpec(env, method, s) for env in VARIANT_ANT_TASKS_AT[scale] for method in VARIANTS for s in seeds]


def absent_ant_methods(metrics: pd.DataFrame) -> dict[str, list[str]]:
    """Task -> the methods of Fig. 2's panels (SAGG-RIAC on the Ant Maze only) with no run in
    ``metrics``, the runs drawn; tasks that miss none are left out."""
    wanted = dict.fromkeys(ANT_PANELS["baselines"] + ANT_PANELS["ablations"])
    drawn = metrics.groupby("env")["method"].unique() if len(metrics) else {}
    absent = {env: [m for m in wanted if in_ant_figure(m, env) and m not in drawn.get(env, [])] for env in ANT_TASKS}
    return {env: methods for env, methods in absent.items() if methods}


# --- the registry ------------------------------------------------------------------------------

Draws = Callable[[str, list[int], list[int]], list[RunSpec]]
"""(scale, seeds, ant_seeds) -> the runs a figure draws."""


@dataclass(frozen=True)
class FigureSpec:
    name: str
    """The notebook's name (``notebooks/<name>.ipynb``) and its figure files' stem."""
    caption: str
    """The paper figure it regenerates (``beyond*``: a comparison the paper does not make)."""
    draws: Draws
    seed_table: Mapping[str, list[int]] = None  # type: ignore[assignment]
    """Its ``seeds`` parameter's defaults per scale (``DEFAULT_SEEDS`` when None)."""
    grid: Optional[str] = None
    """The grid (``grids.GRIDS``) that computes its runs when they are too long for ``make
    figures``: above the smoke scale the figure draws the grid's finished runs and names the others."""

    def seeds(self, scale: str, seeds: Optional[Sequence[int]] = None) -> list[int]:
        return default_seeds(scale, seeds, self.seed_table or DEFAULT_SEEDS)

    def runs(self, scale: str, seeds: Optional[Sequence[int]] = None,
             ant_seeds: Optional[Sequence[int]] = None) -> list[RunSpec]:
        """The runs it draws at ``scale`` (``seeds`` / ``ant_seeds`` None: the defaults)."""
        return self.draws(scale, self.seeds(scale, seeds), default_seeds(scale, ant_seeds, ANT_SEEDS))


NDIM_DIMS = (2, 3, 4, 5, 6)


def _ndim(scale: str, seeds: list[int], _ant: list[int]) -> list[RunSpec]:
    return [RunSpec("point-nd", m, s, d) for d in NDIM_DIMS
            for m in ("goal-gan", "gan-fit-all", "uniform", "oracle-feasible") for s in seeds]


def _variants(scale: str, seeds: list[int], ant: list[int]) -> list[RunSpec]:
    return [RunSpec("point-maze", m, s) for m in VARIANTS for s in seeds] + variant_ant_specs(scale, ant)


def _sagg_riac(scale: str, seeds: list[int], ant: list[int]) -> list[RunSpec]:
    """The Ant Maze run, and below the paper scale the point-mass U-maze analogue beside it."""
    return [RunSpec("ant-maze", "sagg-riac", ant[0])] + ([RunSpec("point-maze", "sagg-riac", seeds[0])]
                                                         if scale != "paper" else [])


TEACHER_TASKS: tuple[tuple[str, Optional[int]], ...] = (("point-maze", None), ("multi-path-maze", None),
                                                        *(("point-nd", d) for d in NDIM_DIMS))
"""The tasks (and N-dim dimensions) of the teacher comparison; at ``smoke`` two N-dim tasks, so
that there is something to aggregate across."""

TEACHER_SMOKE_TASKS: tuple[tuple[str, Optional[int]], ...] = (("point-nd", 2), ("point-nd", 3))

TEACHER_BASELINES = ("goal-gan", "uniform")
"""What every later teacher is compared with."""


def _teachers(scale: str, seeds: list[int], _ant: list[int]) -> list[RunSpec]:
    """Every later teacher (``methods.BEYOND_METHODS``; on the N-dim tasks also the informed
    variants, ``BEYOND_VARIANTS``) and both baselines on every task, seed-major: a grid stopped
    part way still holds whole seeds to compare."""
    from goalgan_core.methods import BEYOND_METHODS, BEYOND_VARIANTS

    tasks = TEACHER_SMOKE_TASKS if scale == "smoke" else TEACHER_TASKS
    return [RunSpec(task, method, seed, dim) for seed in seeds for task, dim in tasks
            for method in (*BEYOND_METHODS, *(BEYOND_VARIANTS if task == "point-nd" else ()), *TEACHER_BASELINES)]


TEACHER_ANT_SEEDS = {"smoke": [0], "quick": [0, 1, 2], "paper": [0]}
"""Seeds of the teachers on the Ant Maze (beyond02, ``goalgan grid teacher-ant-grid``): at
``quick`` three, the archive's Goal GAN and uniform seeds 0-1 and a seed 2 of each; at ``paper``
the one seed the Ant queue gives the best of them."""

TEACHER_ANT_SMOKE_METHODS = ("alp-gmm", "mega")
"""The later teachers of the smoke-scale Ant figure (one mixture teacher and MEGA: the check that
every step runs on the Ant, at two short runs beside fig02's Goal GAN and uniform ones)."""


def _teachers_ant(scale: str, seeds: list[int], _ant: list[int]) -> list[RunSpec]:
    """Every later teacher (at ``smoke`` two) and both baselines on the Ant Maze, seed-major."""
    from goalgan_core.methods import BEYOND_METHODS

    teachers = TEACHER_ANT_SMOKE_METHODS if scale == "smoke" else BEYOND_METHODS
    return [RunSpec("ant-maze", method, seed) for seed in seeds for method in (*teachers, *TEACHER_BASELINES)]


FIGURES: dict[str, FigureSpec] = {spec.name: spec for spec in (
    FigureSpec("fig01_environments", "paper Fig. 1: the tasks", lambda *_: []),
    FigureSpec("fig02_ant_learning_curves",
               "paper Fig. 2: coverage curves, Free Ant and Ant Maze, baselines and ablations",
               lambda scale, _s, ant: ant_figure_specs(scale, ant)),
    FigureSpec("fig03_antmaze_goals", "paper Figs. 3-4: Ant Maze training goals and coverage maps at three iterations",
               lambda scale, _s, ant: [RunSpec("ant-maze", "goal-gan", ant[0])]),
    FigureSpec("fig05_multipath_goals",
               "paper Fig. 5 and supplement Fig. 11: multi-path maze goals (with and without replay)",
               lambda scale, seeds, _a: [RunSpec("multi-path-maze", "goal-gan", seeds[0])]),
    FigureSpec("fig06_ndim_coverage", "paper Fig. 6: N-dim point mass, coverage vs dimension", _ndim),
    FigureSpec("supp08_variants", "supplement Fig. 8: Goal GAN vs true label vs learning progress", _variants,
               ANALOGUE_SEEDS),
    FigureSpec("supp09_freeant_goals", "supplement Figs. 9-10: Free Ant goals and coverage maps",
               lambda scale, _s, ant: [RunSpec("free-ant", "goal-gan", ant[0])]),
    FigureSpec("supp12_multipath_curves", "supplement Fig. 12: multi-path maze learning curves",
               lambda scale, seeds, _a: [RunSpec("multi-path-maze", m, s) for m in ("goal-gan", "uniform")
                                         for s in seeds]),
    FigureSpec("supp13_sagg_riac", "supplement Figs. 13-14: SAGG-RIAC goals and regions", _sagg_riac),
    FigureSpec("beyond01_teachers", "beyond the paper: the later teachers (ALP-GMM, Covar-GMM, RIAC, MEGA) vs "
               "Goal GAN and uniform on the point-mass tasks, rliable statistics", _teachers, TEACHER_SEEDS,
               grid="teacher-grid"),
    FigureSpec("beyond02_teachers_ant", "beyond the paper: the later teachers vs Goal GAN and uniform on the Ant Maze, "
               "learning curves and final scores over seeds", _teachers_ant, TEACHER_ANT_SEEDS,
               grid="teacher-ant-grid"),
)}
"""Notebook name -> its spec, in the order ``goalgan figures`` executes them."""


def spec(name: str) -> FigureSpec:
    if name not in FIGURES:
        raise ConfigError(f"{name!r} is not a figure; choose from {', '.join(FIGURES)}")
    return FIGURES[name]


def drawn_runs(scale: str, names: Optional[Sequence[str]] = None) -> list[RunSpec]:
    """Every run the figures (``names``, default all) draw at ``scale`` with their default seeds,
    each once, in registry order."""
    return list(dict.fromkeys(s for name in (names or FIGURES) for s in spec(name).runs(scale)))
