"""The figure notebooks' side of the study: what a notebook (``notebooks/``, one per paper figure)
calls to find its folders, get its runs and save its figure.

Notebooks hold plotting and narrative only. They take their run list from the registry
(``figure_specs.FIGURES[name].runs``), get the runs' metrics from ``runs()`` (computed when
missing, otherwise read from the results tree, so a second execution only re-plots) and save
with ``save()`` (PNG + PDF + a JSON sidecar naming runs, seeds, scale, profile, statistic and git
revision). ``goalgan figures`` executes them (``notebook_runner``) and writes the reports
(``reports``).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Optional, Sequence

import pandas as pd

from goalgan_core.errors import ConfigError, GoalGANError
from goalgan_core.study.figure_files import save  # noqa: F401  (the notebooks' figures.save)
from goalgan_core.study.figure_specs import (  # noqa: F401  (the notebooks' tables)
    ANALOGUE_SEEDS, ANT_PANELS, ANT_SEEDS, DEFAULT_SEEDS, FIGURES, SCALES, VARIANT_ANT_TASKS_AT, VARIANTS,
    absent_ant_methods, default_seeds, spec)
from goalgan_core.study.grid import RunSpec
from goalgan_core.study.pointmass import run_study
from goalgan_core.study.results_tree import load_runs, numerics_label, outer_iterations, run_paths
from goalgan_core.study.status import duration


def repo_root() -> Path:
    """The checkout: goalgan_core/study/figures.py is three levels below it."""
    return Path(__file__).resolve().parents[2]


DEFAULT_SCALE = "quick"
"""The scale of the committed figures (``paper_figures/``); other scales write to a subfolder."""


def resolve(scale: Optional[str] = None, results_dir: str | Path | None = None,
            figure_dir: str | Path | None = None) -> tuple[str, Path, Path]:
    """A notebook's scale and folders, whatever the working directory (JupyterLab, papermill or
    nbconvert from the root or from ``notebooks/``): None takes $GOALGAN_SCALE /
    $GOALGAN_RESULTS / $GOALGAN_FIGURES, then the defaults; a relative path is taken from the
    repository. Figures of the default scale go to ``paper_figures/``, those of another scale
    to ``paper_figures/<scale>/``, so a smoke run never overwrites the committed figures."""
    scale = scale or os.environ.get("GOALGAN_SCALE") or DEFAULT_SCALE
    if scale not in SCALES:
        raise ConfigError(f"scale {scale!r} is unknown; choose one of {', '.join(SCALES)}")
    results = Path(results_dir or os.environ.get("GOALGAN_RESULTS") or "results")
    figure = figure_dir or os.environ.get("GOALGAN_FIGURES") or default_figure_dir(scale)
    return scale, _from_repo(results), _from_repo(Path(figure))


def setup(scale: Optional[str], seeds: Optional[Sequence[int]], profile: str, results_dir: str | Path | None,
          figure_dir: str | Path | None, seed_table: dict[str, list[int]] = DEFAULT_SEEDS
          ) -> tuple[str, list[int], Path, Path]:
    """A figure notebook's set-up from its parameters cell: the scale, the seeds (the scale's
    entry of ``seed_table`` unless given) and the folders (``resolve``), printed once."""
    scale, results_dir, figure_dir = resolve(scale, results_dir, figure_dir)
    seeds = default_seeds(scale, seeds, seed_table)
    print(f"scale={scale}, seeds={seeds}, profile={profile}, results {display_path(results_dir)}, "
          f"figures -> {display_path(figure_dir)}")
    return scale, seeds, results_dir, figure_dir


def default_figure_dir(scale: str) -> Path:
    """``paper_figures`` for the default scale, ``paper_figures/<scale>`` for the others."""
    return Path("paper_figures") if scale == DEFAULT_SCALE else Path("paper_figures") / scale


def _from_repo(path: Path) -> Path:
    return path if path.is_absolute() else repo_root() / path


def runs(specs: Sequence[RunSpec], scale: str, profile: str, results_dir: str | Path, jobs: int = 1,
         compute: bool = False, unfinished: bool = False, log=print) -> pd.DataFrame:
    """Metrics of the runs a figure needs. Finished runs are read. Missing (or interrupted) runs
    are computed ``jobs`` at a time when ``compute``, after a line with their count and projected
    cost; otherwise they are a one-line error saying how to compute them, unless ``unfinished``:
    then the runs are read as far as they got (``in_progress`` says which), and missing ones left
    out. A failed run raises."""
    from goalgan_core.study.budget import priced, states

    table = states(specs, scale, profile, results_dir)
    pending = (table["state"] != "done") if len(table) else pd.Series(dtype=bool)
    missing = int(pending.sum())
    if missing and unfinished and not compute:
        for row in table[pending].itertuples():
            log(f"{row.run}: {'not started' if row.state == 'new' else 'in progress'}, {row.iterations} outer iterations")
        metrics = load_runs(results_dir, scale, profile, runs=specs)
        if metrics.empty:
            raise GoalGANError(f"none of the {len(specs)} runs this figure needs has started in {results_dir}")
        return metrics
    if missing:  # priced only here: the projection reads every stored run of these tasks and methods
        seconds = float(priced(table[pending].reset_index(drop=True), [s for s, p in zip(specs, pending) if p],
                               scale, profile, results_dir)["projected_s"].sum())
    if missing and not compute:
        first = table.loc[pending, "run"].iloc[0]
        raise GoalGANError(
            f"{missing} of {len(specs)} runs this figure needs are not finished in {results_dir} ({scale} scale, "
            f"{profile} profile; first {first}): set compute = True in the parameters cell to compute them "
            f"(projected {duration(seconds)} of one core here), or run 'make figures'")
    if missing:
        log(f"computing {missing} of {len(specs)} runs ({scale} scale, {profile} profile): projected "
            f"{duration(seconds)} of one core, about {duration(seconds / max(1, jobs))} with {jobs} jobs")
        failures = run_study(specs, scale, profile, Path(results_dir), jobs=jobs, log=log)
        if failures:
            raise GoalGANError(f"{len(failures)} run(s) failed; first: {failures[0]}")
    return load_runs(results_dir, scale, profile, runs=specs)


def in_progress(metrics: pd.DataFrame) -> dict[str, str]:
    """'task/method/seed_s' -> 'K/N outer iterations' for each unfinished run of a ``runs()`` table
    (N: the run's own budget; the queue's oracle runs stop at the paper's 214 / 263)."""
    if metrics.empty:
        return {}
    out = {}
    for (task, method, seed), rows in metrics[~metrics["finished"]].groupby(["task", "method", "seed"]):
        out[f"{task}/{method}/seed_{seed}"] = f"{int(rows['outer_iteration'].max())}/{outer_iterations(rows['run_dir'].iloc[0])}"
    return out


def sidecar(metrics: pd.DataFrame, scale: str, profile: str, results_dir: str | Path, what: str,
            statistic: str | None = None, **extra) -> dict:
    """The JSON sidecar of a figure drawn from ``metrics`` (a ``runs()`` table): what it shows, its
    runs, seeds and statistic, and the numerics its runs were computed with (one label where all
    agree, else each run's)."""
    from goalgan_core.study.plotting import CI_METHOD

    info = {"what": what, "scale": scale, "profile": profile, "statistic": statistic or CI_METHOD, **extra}
    if not metrics.empty:
        info["seeds"] = sorted(int(s) for s in metrics["seed"].unique())
        info["runs"] = run_paths(metrics, display_path(Path(results_dir)), scale, profile)
        info["outer_iterations"] = int(metrics["outer_iteration"].max())
        if "run_dir" in metrics:  # which numerics each run drawn was computed with ('pin 2', 'native')
            labels = {str(display_path(Path(run))): numerics_label(run) for run in sorted(metrics["run_dir"].unique())}
            info["numerics"] = (next(iter(labels.values())) if len(set(labels.values())) == 1 else labels)
    return info


def display_path(path: Path) -> Path:
    """A path relative to the checkout when it lies inside it (sidecars, printed set-up lines and
    executed notebooks stay machine-independent)."""
    try:
        return path.resolve().relative_to(repo_root())
    except ValueError:
        return path
