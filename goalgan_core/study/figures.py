"""The study's figures: one parameterized notebook per paper figure (``notebooks/``), executed
headlessly by papermill (``goalgan figures``) or opened in JupyterLab.

Notebooks hold plotting and narrative only. They get their runs from ``runs()`` (computed when
missing, otherwise read from the results tree, so a second execution only re-plots) and save with
``save()`` (PNG + PDF + a JSON sidecar naming runs, seeds, scale, profile, statistic and git
revision). ``run_figures`` executes them, keeps each executed notebook beside its figure, and
writes ``REPRODUCTION.md`` and ``SUMMARY.md``.
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Optional, Sequence

import pandas as pd

from goalgan_core.errors import ConfigError, GoalGANError
from goalgan_core.results import atomic_write_bytes
from goalgan_core.study.figure_files import save  # noqa: F401  (the notebooks' figures.save)
from goalgan_core.study.grid import RunSpec
from goalgan_core.study.pointmass import run_study
from goalgan_core.study.results_tree import load_runs, outer_iterations, run_paths
from goalgan_core.study.status import duration

FIGURES: dict[str, str] = {
    "fig01_environments": "paper Fig. 1: the tasks",
    "fig02_ant_learning_curves": "paper Fig. 2: coverage curves, Free Ant and Ant Maze, baselines and ablations",
    "fig03_antmaze_goals": "paper Figs. 3-4: Ant Maze training goals and coverage maps at three iterations",
    "fig05_multipath_goals": "paper Fig. 5 and supplement Fig. 11: multi-path maze goals (with and without replay)",
    "fig06_ndim_coverage": "paper Fig. 6: N-dim point mass, coverage vs dimension",
    "supp08_variants": "supplement Fig. 8: Goal GAN vs true label vs learning progress",
    "supp09_freeant_goals": "supplement Figs. 9-10: Free Ant goals and coverage maps",
    "supp12_multipath_curves": "supplement Fig. 12: multi-path maze learning curves",
    "supp13_sagg_riac": "supplement Figs. 13-14: SAGG-RIAC goals and regions",
    "beyond01_teachers": "beyond the paper: the later teachers (ALP-GMM, Covar-GMM, RIAC, MEGA) vs Goal GAN and "
                         "uniform on the point-mass tasks, rliable statistics",
}
"""Notebook name -> the paper figure it regenerates (``beyond*``: a comparison the paper does not make)."""

GRID_FIGURES = ("beyond01_teachers",)
"""Figures drawn from a grid too long for ``make figures`` to compute (``make grid NAME=teacher-grid``
advances it): above the smoke scale they draw the grid's finished runs and name the others."""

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
"""The methods fig02 draws at each scale. At ``paper`` every method of the figure that the
paper-budget queue has reached, as far as it got (``goalgan grid ant-queue``, docs/ant.md; drawn with
``unfinished``; ``ant_missing`` names the rest). At ``quick`` the methods whose quick-scale Ant
runs the archive holds for both seeds of each task the figure draws them on (SAGG-RIAC: the Ant
Maze), which is every method of the figure: the runs of ``goalgan grid ant-quick-grid`` are all
committed, so that ``make figures`` computes none."""


def in_ant_figure(method: str, env: str) -> bool:
    """Whether Fig. 2 has ``method`` on ``env``: every method on both tasks but SAGG-RIAC, which
    the paper runs on the Ant Maze only."""
    return not (method == "sagg-riac" and env == "free-ant")


def ant_figure_specs(scale: str, seeds: Sequence[int]) -> list[RunSpec]:
    """fig02's runs at a scale: each of its methods on both tasks (SAGG-RIAC on the Ant Maze only)."""
    return [RunSpec(env, method, s) for env in ("free-ant", "ant-maze") for method in ANT_METHODS_AT[scale]
            if in_ant_figure(method, env) for s in seeds]


def ant_missing(scale: str, metrics: pd.DataFrame) -> str:
    """What fig02's sidecar says of the figure's methods it does not draw, task by task: those of
    ``ANT_PANELS`` (SAGG-RIAC on the Ant Maze only) with no run in ``metrics``, the runs drawn. At
    ``paper`` the queue has not reached every method, so the panels' lists are read off the runs,
    not off ``ANT_METHODS_AT``."""
    wanted = dict.fromkeys(ANT_PANELS["baselines"] + ANT_PANELS["ablations"])
    drawn = metrics.groupby("env")["method"].unique()
    absent = {env: [m for m in wanted if in_ant_figure(m, env) and m not in drawn.get(env, [])]
              for env in ("free-ant", "ant-maze")}
    absent = {env: methods for env, methods in absent.items() if methods}
    if not absent:
        return "none: every method of the figure is drawn"
    listed = "; ".join(f"{env}: {', '.join(methods)}" for env, methods in absent.items())
    return (f"{listed}: no {scale}-scale runs in the archive yet (the quick-scale Ant grid and the paper-budget "
            "queue advance them: docs/ant.md); the paper's curves are drawn dashed instead")


VARIANT_ANT_TASKS_AT: dict[str, tuple[str, ...]] = {"smoke": ("ant-maze",), "quick": ("ant-maze", "free-ant"),
                                                   "paper": ()}
"""The Ant tasks on which supp08 draws our runs of Goal GAN and its two variants (true label,
learning progress) at each scale; on the others it draws the paper's curves only. At ``quick``
both Ant tasks, whose runs of all three the archive holds for both seeds (``goalgan
ant-quick-grid``), so that ``make figures`` computes none; at ``paper`` the queue has not reached
the variants (docs/ant.md)."""

VARIANTS = ("goal-gan", "goal-gan-true-label", "goal-gan-progress")
"""supp08's methods: Goal GAN and its two labelling variants."""


def variant_ant_specs(scale: str, seeds: Sequence[int]) -> list[RunSpec]:
    """supp08's Ant runs at a scale: the three variants on ``VARIANT_ANT_TASKS_AT[scale]``."""
    return [RunSpec(env, method, s) for env in VARIANT_ANT_TASKS_AT[scale] for method in VARIANTS for s in seeds]


def variant_ant_note(scale: str) -> str:
    """What supp08's sidecar says of its Ant panels at ``scale``."""
    ours = VARIANT_ANT_TASKS_AT[scale]
    paper_only = [env for env in ("free-ant", "ant-maze") if env not in ours]
    parts = [f"{', '.join(ours)}: our {scale}-scale runs (solid) with the paper's curves (dashed)"] if ours else []
    if paper_only:
        parts.append(f"{', '.join(paper_only)}: the paper's curves only (no {scale}-scale runs of all three variants "
                     "in the archive yet: docs/ant.md)")
    return "; ".join(parts)


def default_ant_seeds(scale: str, seeds: Optional[Sequence[int]] = None) -> list[int]:
    return default_seeds(scale, seeds, ANT_SEEDS)


def repo_root() -> Path:
    """The checkout: goalgan_core/study/figures.py is three levels below it."""
    return Path(__file__).resolve().parents[2]


def default_seeds(scale: str, seeds: Optional[Sequence[int]] = None,
                  table: dict[str, list[int]] = DEFAULT_SEEDS) -> list[int]:
    """``seeds`` if given, else the scale's entry of ``table`` (``DEFAULT_SEEDS``, ``ANALOGUE_SEEDS``)."""
    if scale not in SCALES:
        raise ConfigError(f"scale {scale!r} is unknown; choose one of {', '.join(SCALES)}")
    return list(seeds) if seeds is not None else list(table[scale])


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
    from goalgan_core.study.budget import dry_run

    table, seconds = dry_run(specs, scale, profile, results_dir)
    missing = int((table["state"] != "done").sum()) if len(table) else 0
    if missing and unfinished and not compute:
        for row in table[table["state"] != "done"].itertuples():
            log(f"{row.run}: {'not started' if row.state == 'new' else 'in progress'}, {row.iterations} outer iterations")
        metrics = load_runs(results_dir, scale, profile, runs=specs)
        if metrics.empty:
            raise GoalGANError(f"none of the {len(specs)} runs this figure needs has started in {results_dir}")
        return metrics
    if missing and not compute:
        first = table.loc[table["state"] != "done", "run"].iloc[0]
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
    """The JSON sidecar of a figure drawn from ``metrics`` (a ``runs()`` table)."""
    from goalgan_core.study.plotting import CI_METHOD

    info = {"what": what, "scale": scale, "profile": profile, "statistic": statistic or CI_METHOD, **extra}
    if not metrics.empty:
        info["seeds"] = sorted(int(s) for s in metrics["seed"].unique())
        info["runs"] = run_paths(metrics, display_path(Path(results_dir)), scale, profile)
        info["outer_iterations"] = int(metrics["outer_iteration"].max())
    return info


def display_path(path: Path) -> Path:
    """A path relative to the checkout when it lies inside it (sidecars, printed set-up lines and
    executed notebooks stay machine-independent)."""
    try:
        return path.resolve().relative_to(repo_root())
    except ValueError:
        return path


def run_figures(scale: str = "quick", only: Optional[Sequence[str]] = None, jobs: int = 2,
                results_dir: str | Path = "results", figure_dir: str | Path | None = None,
                notebook_dir: str | Path | None = None, log=print, compute: bool = True,
                unfinished: bool = False) -> list[str]:
    """Execute the figure notebooks with papermill, computing the runs they miss unless not
    ``compute``; ``unfinished``: notebooks that can draw runs in progress do. Returns the
    failures (name: error). ``figure_dir`` None: ``default_figure_dir(scale)``."""
    import papermill

    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ConfigError(f"--only {unknown[0]!r} is not a figure; choose from {', '.join(FIGURES)}")
    default_seeds(scale)
    notebook_dir = Path(notebook_dir) if notebook_dir else repo_root() / "notebooks"
    for name in names:  # before anything is written
        if not (notebook_dir / f"{name}.ipynb").exists():
            raise ConfigError(f"notebook {notebook_dir / f'{name}.ipynb'} is missing; run goalgan figures from a "
                              "goalgan checkout")
    results_dir = Path(results_dir).resolve()
    figure_dir = output_dir(scale, figure_dir)
    figure_dir.mkdir(parents=True, exist_ok=True)
    failures = []
    parameters = {"scale": scale, "results_dir": str(display_path(results_dir)),
                  "figure_dir": str(display_path(figure_dir)), "compute": compute,
                  **({"jobs": jobs} if compute else {}), **({"unfinished": True} if unfinished else {})}
    for name in names:
        given = notebook_parameters(name, scale, parameters)
        source = notebook_dir / f"{name}.ipynb"
        executed = figure_dir / f"{name}.ipynb"
        start = time.perf_counter()
        try:
            with _kernel_stderr(log):
                papermill.execute_notebook(str(source), str(executed), cwd=str(notebook_dir),
                                           parameters=_declared(source, given), kernel_name="python3",
                                           progress_bar=False)
            log(f"{name}: done in {time.perf_counter() - start:.0f} s")
        except Exception as err:  # report every failing notebook at the end
            failures.append(f"{name}: {str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__}")
            log(f"{name}: FAILED after {time.perf_counter() - start:.0f} s (executed notebook kept in {figure_dir})")
        if executed.exists():
            settle_executed(executed)
    write_reports(results_dir, scale, figure_dir, log, merge=bool(only))
    return failures


def output_dir(scale: str, figure_dir: str | Path | None = None) -> Path:
    """Where ``goalgan figures`` writes: ``figure_dir``, else $GOALGAN_FIGURES (the notebooks read
    the same), else the checkout's ``default_figure_dir``; a relative path is taken from the working
    directory."""
    chosen = figure_dir if figure_dir is not None else os.environ.get("GOALGAN_FIGURES")
    return Path(chosen).resolve() if chosen else (repo_root() / default_figure_dir(scale)).resolve()


def notebook_parameters(name: str, scale: str, parameters: dict) -> dict:
    """What ``run_figures`` passes a notebook: ``parameters``, except that a grid figure above the
    smoke scale computes nothing and draws the finished runs (``GRID_FIGURES``)."""
    if name in GRID_FIGURES and scale != "smoke":
        return {**{k: v for k, v in parameters.items() if k != "jobs"}, "compute": False, "unfinished": True}
    return parameters


def settle_executed(path: Path) -> None:
    """Drop from an executed notebook what differs between two executions on the same runs (the
    timestamps and durations papermill and the kernel record, the random id of the parameters
    cell papermill injects) and write the paths papermill records relative to the checkout, so
    a redraw from unchanged runs leaves the committed notebook byte-identical (and ``git status``
    clean)."""
    import nbformat

    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if "injected-parameters" in cell.metadata.get("tags", []):
            cell.id = "injected-parameters"  # papermill draws a random id for the cell it adds
    for meta in [notebook.metadata] + [cell.metadata for cell in notebook.cells]:
        meta.pop("execution", None)
        for key in ("start_time", "end_time", "duration"):
            meta.get("papermill", {}).pop(key, None)
    recorded = notebook.metadata.get("papermill", {})
    for key in ("input_path", "output_path"):
        if recorded.get(key):
            recorded[key] = str(display_path(Path(recorded[key])))
    atomic_write_bytes(path, nbformat.writes(notebook).encode() + b"\n")


def _declared(notebook: Path, parameters: dict) -> dict:
    """The parameters a notebook's parameters cell declares (papermill warns about others)."""
    import papermill

    return {k: v for k, v in parameters.items() if k in papermill.inspect_notebook(str(notebook))}


@contextlib.contextmanager
def _kernel_stderr(log):
    """Hold back what the notebook kernel and its runs write to the process's stderr (ipykernel's
    transport warnings and shutdown messages): shown, last lines only, if the notebook fails."""
    import sys
    import tempfile

    sys.stderr.flush()
    saved = os.dup(2)
    with tempfile.TemporaryFile(mode="w+b") as held:
        os.dup2(held.fileno(), 2)
        try:
            yield
        except BaseException:
            os.dup2(saved, 2)
            held.seek(0)
            tail = held.read().decode(errors="replace").strip().splitlines()[-15:]
            if tail:
                log("kernel stderr (last lines):\n  " + "\n  ".join(tail))
            raise
        finally:
            os.dup2(saved, 2)
            os.close(saved)


def write_reports(results_dir: Path, scale: str, figure_dir: Path, log=print, merge: bool = False) -> None:
    """REPRODUCTION.md (the paper's acceptance table vs ours) and SUMMARY.md (the final coverage
    of every finished run at this scale, per profile, then the code profile's rliable aggregates
    across tasks: ``aggregate.aggregate_markdown``), each rendered from its table, which is
    kept beside it as CSV. ``merge`` (``--only``): rows whose runs are not in the results tree
    are kept from the existing tables instead of becoming 'no runs'."""
    from goalgan_core.study.aggregate import aggregate_markdown
    from goalgan_core.study.reproduction import REPORT_KEY, keep_measured, reproduction_markdown, reproduction_table, scan_runs
    from goalgan_core.study.pointmass import SUMMARY_COLUMNS, SUMMARY_KEY, keep_other_rows, summary_markdown, summary_table

    report = reproduction_table(results_dir, scale)
    runs = {profile: scan_runs(results_dir, scale, profile) for profile in ("code", "supplement")}
    summaries = [summary_table(metrics, profile) for profile, metrics in runs.items() if not metrics.empty]
    summary = (pd.concat(summaries, ignore_index=True) if summaries
               else pd.DataFrame(columns=SUMMARY_KEY + SUMMARY_COLUMNS))
    paths = {name: figure_dir / name for name in ("REPRODUCTION.md", "REPRODUCTION.csv", "SUMMARY.md", "SUMMARY.csv")}
    if merge and paths["REPRODUCTION.csv"].exists():
        report = keep_measured(read_table(paths["REPRODUCTION.csv"]), report, REPORT_KEY)
    if merge and paths["SUMMARY.csv"].exists():
        summary = keep_other_rows(read_table(paths["SUMMARY.csv"]), summary)
    atomic_write_bytes(paths["REPRODUCTION.csv"], report.to_csv(index=False).encode())
    atomic_write_bytes(paths["REPRODUCTION.md"], reproduction_markdown(report, scale).encode())
    atomic_write_bytes(paths["SUMMARY.csv"], summary.to_csv(index=False).encode())
    aggregates = "\n" + aggregate_markdown(runs["code"]) if not runs["code"].empty else ""
    atomic_write_bytes(paths["SUMMARY.md"], (summary_markdown(summary, scale) + aggregates).encode())
    log(f"wrote {paths['REPRODUCTION.md']} and {paths['SUMMARY.md']} (tables: .csv beside them)")
    figures_root = repo_root() / "paper_figures"
    if Path(figure_dir).resolve() in (figures_root.resolve(), (figures_root / "paper").resolve()):
        from goalgan_core.study.readme_table import update

        if update(repo_root() / "README.md", figures_root):
            log("README.md: its results table rewritten from the summaries")


def read_table(path: Path) -> pd.DataFrame:
    """A report table as written by ``write_reports``: text cells, ``measured`` as booleans."""
    table = pd.read_csv(path, dtype=str, keep_default_na=False)
    if "measured" in table:
        table["measured"] = table["measured"] == "True"
    return table
