"""The notebook runner: ``goalgan figures`` executes the figure notebooks (``figure_specs.FIGURES``)
headlessly with papermill, keeps each executed notebook beside its figure, settles what differs
between two executions on the same runs, and then writes the reports (``reports``).
"""

from __future__ import annotations

import contextlib
import os
import time
from pathlib import Path
from typing import Optional, Sequence

from goalgan_core.errors import ConfigError
from goalgan_core.results import atomic_write_bytes
from goalgan_core.study.figure_specs import FIGURES, default_seeds
from goalgan_core.study.figures import default_figure_dir, display_path, repo_root
from goalgan_core.study.reports import write_reports


def run_figures(scale: str = "quick", only: Optional[Sequence[str]] = None, jobs: int = 2,
                results_dir: str | Path = "results", figure_dir: str | Path | None = None,
                notebook_dir: str | Path | None = None, log=print, compute: bool = True,
                unfinished: bool = False) -> list[str]:
    """Execute the figure notebooks with papermill, computing the runs they miss unless not
    ``compute``; ``unfinished``: notebooks that can draw runs in progress do; then the reports
    (``write_reports``). Where no notebook has a run to compute, ``jobs`` notebooks and the
    reports execute at a time (``_computes_runs``); otherwise one at a time, each notebook
    computing ``jobs`` runs at a time. Returns the failures (name: error).
    ``figure_dir`` None: ``default_figure_dir(scale)``."""

    names = list(FIGURES) if not only else list(only)
    unknown = [n for n in names if n not in FIGURES]
    if unknown:
        raise ConfigError(f"--only {unknown[0]!r} is not a figure; choose from {', '.join(FIGURES)}")
    default_seeds(scale)  # an unknown scale is refused here, before anything is written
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
    tasks = [(name, str(notebook_dir / f"{name}.ipynb"), str(figure_dir / f"{name}.ipynb"), str(notebook_dir),
              _declared(notebook_dir / f"{name}.ipynb", notebook_parameters(name, scale, parameters)))
             for name in names]
    workers = min(jobs, len(tasks) + 1) if not _computes_runs(names, scale, parameters, results_dir) else 1
    outcomes = {}
    if workers <= 1:
        for task in tasks:
            outcomes[task[0]] = _outcome(log, *_execute(*task))
        write_reports(results_dir, scale, figure_dir, log, merge=bool(only))
    else:  # nothing to compute: the notebooks only draw, so they and the reports (read from the runs, not
        # from the figures) go side by side, one kernel per worker
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed

        with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            longest_first = sorted(tasks, key=lambda task: not FIGURES[task[0]].grid)  # a grid figure draws the most
            futures = [pool.submit(_execute, *task) for task in longest_first]
            reports = pool.submit(_reports, results_dir, scale, figure_dir, bool(only))
            for future in as_completed(futures):
                result = future.result()
                outcomes[result[0]] = _outcome(log, *result)
            for line in reports.result():
                log(line)
    for name in names:
        if outcomes[name]:
            failures.append(outcomes[name])
            log(f"{name}: executed notebook kept in {figure_dir}")
        if (figure_dir / f"{name}.ipynb").exists():
            settle_executed(figure_dir / f"{name}.ipynb")
    return failures


def _computes_runs(names: Sequence[str], scale: str, parameters: dict, results_dir: Path) -> bool:
    """Whether a notebook of ``names`` would compute a run: one passed ``compute`` that draws a run
    not finished in ``results_dir``. Such notebooks run one after another, so that two never
    compute the same run at once; notebooks that only draw run side by side."""
    from goalgan_core.study.figure_specs import drawn_runs
    from goalgan_core.study.results_tree import finished, run_path

    computing = [n for n in names if notebook_parameters(n, scale, parameters).get("compute")]
    return bool(computing) and any(not finished(run_path(results_dir, scale, "code", spec))
                                   for spec in drawn_runs(scale, computing))


def _execute(name: str, source: str, executed: str, cwd: str, parameters: dict
             ) -> tuple[str, Optional[str], float, list[str]]:
    """Execute one notebook with papermill (in this process or a worker): its name, the error
    (None where it ran), its seconds, and what the kernel wrote to stderr where it failed."""
    import papermill

    held: list[str] = []
    start = time.perf_counter()
    try:
        with _kernel_stderr(held.append):
            papermill.execute_notebook(source, executed, cwd=cwd, parameters=parameters, kernel_name="python3",
                                       progress_bar=False)
        return name, None, time.perf_counter() - start, held
    except Exception as err:  # report every failing notebook at the end
        return name, str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__, \
            time.perf_counter() - start, held


def _reports(results_dir: Path, scale: str, figure_dir: Path, merge: bool) -> list[str]:
    """``write_reports`` in a worker: the lines it logged."""
    lines: list[str] = []
    write_reports(results_dir, scale, figure_dir, lines.append, merge=merge)
    return lines


def _outcome(log, name: str, error: Optional[str], seconds: float, held: list[str]) -> Optional[str]:
    """Log one notebook's outcome; its failure line ('name: error'), or None."""
    for line in held:
        log(line)
    if error is None:
        log(f"{name}: done in {seconds:.0f} s")
        return None
    log(f"{name}: FAILED after {seconds:.0f} s")
    return f"{name}: {error}"


def output_dir(scale: str, figure_dir: str | Path | None = None) -> Path:
    """Where ``goalgan figures`` writes: ``figure_dir``, else $GOALGAN_FIGURES (the notebooks read
    the same), else the checkout's ``default_figure_dir``; a relative path is taken from the working
    directory."""
    chosen = figure_dir if figure_dir is not None else os.environ.get("GOALGAN_FIGURES")
    return Path(chosen).resolve() if chosen else (repo_root() / default_figure_dir(scale)).resolve()


def notebook_parameters(name: str, scale: str, parameters: dict) -> dict:
    """What ``run_figures`` passes a notebook: ``parameters``, except that a grid figure above the
    smoke scale computes nothing and draws the finished runs (``FigureSpec.grid``)."""
    if FIGURES[name].grid and scale != "smoke":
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


