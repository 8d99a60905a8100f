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
    ``compute``; ``unfinished``: notebooks that can draw runs in progress do. Returns the
    failures (name: error). ``figure_dir`` None: ``default_figure_dir(scale)``."""
    import papermill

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


