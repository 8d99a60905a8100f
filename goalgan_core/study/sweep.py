"""Sweeps: a grid of (env, method, seed) runs, in parallel on this machine or on a Ray cluster.

Every run lives in the study layout ``<out>/<scale>/<profile>/<task>/<method>/seed_<s>/``
(``results_tree``; so notebooks and ``goalgan figures`` find sweep results) and is executed by
``worker.execute_run`` in a process of its own, through an executor (``executors``: a local
process pool or Ray tasks).

* Finished runs are skipped, interrupted ones resume from their last stored iteration.
* A run is executed only under its lock (``locks.RunLock``): two sweeps on one directory never
  run the same run at once; a run locked by another process is retried until that process
  finishes it.
* A run that raises keeps its traceback in ``error.txt`` (``worker``); the others go on, and
  the failures are listed at the end.
* An interrupted sweep (SIGINT or SIGTERM to its process or its process group: Ctrl-C, ``kill``,
  a scheduler's preemption) passes the interrupt on to its workers and waits for them: each
  running run stops where it is, keeps its finished iterations, books the attempt in
  ``budget.json`` and is continued by the same command.

The grid (``grid``), the status line (``status``) and the budget reports (``budget``) are
modules of their own.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Optional, Sequence

from goalgan_core.errors import ConfigError, ResultsError
from goalgan_core.study.budget import seconds_per_iteration
from goalgan_core.study.executors import EXECUTORS, LocalExecutor, RayExecutor
from goalgan_core.study.grid import RunSpec, Step, config_of, run_name
from goalgan_core.study.locks import RunLock
from goalgan_core.study.results_tree import finished, run_path, stored_iterations
from goalgan_core.study.status import last_coverage, run_progress, status_line


@dataclass
class SweepReport:
    done: list[RunSpec] = field(default_factory=list)
    skipped: list[RunSpec] = field(default_factory=list)
    stopped: list[RunSpec] = field(default_factory=list)
    failed: list[tuple[RunSpec, str]] = field(default_factory=list)


def run_sweep(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path, executor: str = "local",
              jobs: int = 2, ray_address: Optional[str] = None, log: Callable[[str], None] = print,
              progress: bool = True, retry_busy_after: float = 2.0, refresh: float = 10.0,
              overrides: Optional[dict[str, str]] = None, threads: Optional[int] = None,
              until_iteration: Optional[int] = None, deadline: Optional[float] = None) -> SweepReport:
    """Run every spec not yet complete in ``out``; see the module docstring. ``threads``: per
    run (default: the cores / jobs locally, 1 on Ray). ``until_iteration`` and ``deadline`` are
    each run's stop conditions (``run_experiment``); once a run's next outer iteration, at its
    projected seconds (``budget.projection``), would end after the deadline, neither it nor any
    run after it in ``specs`` is started; nor is any once a run has stopped by the deadline."""
    if executor not in EXECUTORS:
        raise ConfigError(f"--executor {executor!r} is unknown; choose one of {', '.join(EXECUTORS)}")
    if jobs < 1:
        raise ConfigError(f"--jobs {jobs} must be >= 1")
    root = str(Path(out).resolve())
    # validate every config before starting anything
    totals = {spec: config_of(spec, scale, profile, overrides).run.outer_iterations for spec in specs}
    pool = LocalExecutor(jobs, threads) if executor == "local" else RayExecutor(jobs, ray_address, threads)
    stop = (until_iteration, deadline)
    report = SweepReport()
    queue = []
    for spec in specs:  # runs finished already count as done from the first status line on
        (report.skipped if _finished(run_path(root, scale, profile, spec), totals[spec]) else queue).append(spec)
    running: dict = {}
    busy: list[tuple[float, RunSpec]] = []
    last_line = 0.0
    per_itr = seconds_per_iteration(specs, scale, profile, root) if progress or deadline is not None else {}
    # iterations stored when the sweep starts: a waiting run's count changes only once it runs,
    # a running one's is read from its progress file
    done_at_start = ({s: max(0, stored_iterations(run_path(root, scale, profile, s))) for s in specs}
                     if progress else {})
    try:
        while queue or running or busy:
            now = time.time()
            queue += [s for t, s in busy if now - t >= retry_busy_after]
            busy = [(t, s) for t, s in busy if now - t < retry_busy_after]
            while queue and len(running) < jobs:
                spec = queue.pop(0)
                path = run_path(root, scale, profile, spec)
                if deadline is not None and time.time() + _known(per_itr.get(spec)) > deadline:
                    # its next iteration would not end in time (past the deadline: none would):
                    # neither it nor any run after it is started, so the grid keeps its order
                    report.stopped += [spec] + queue + [s for _, s in busy]
                    queue, busy = [], []
                elif RunLock(path / ".lock").held_elsewhere():
                    busy.append((time.time(), spec))  # another sweep runs it: look again later
                elif _finished(path, totals[spec]):
                    report.skipped.append(spec)
                else:
                    # a new run's first iteration is projected as the sweep projects it, not at 0
                    running[pool.submit(spec, scale, profile, root, overrides, (*stop, _known(per_itr.get(spec))))] = spec
            if progress and time.time() - last_line >= refresh and (running or busy):
                left = list(queue) + list(running.values()) + [s for _, s in busy]
                done_now = {**done_at_start, **{s: p["iteration"] for s in running.values()
                                                if (p := run_progress(root, scale, profile, s)) is not None}}
                eta = sum(max(0, totals[s] - done_now[s]) * per_itr[s] for s in left) / min(jobs, max(1, len(left)))
                log(status_line(len(report.done) + len(report.skipped), len(report.failed), running.values(), busy,
                                root, scale, profile, len(specs), eta))
                last_line = time.time()
            if not running:
                if busy:
                    time.sleep(min(1.0, retry_busy_after))
                continue
            finished, _ = pool.wait(list(running), timeout=1.0)
            for handle in finished:
                spec = running.pop(handle)
                result = pool.result(handle)
                status = result["status"]
                if status == "done":
                    report.done.append(spec)
                    log(f"done    {run_name(spec)}: coverage {last_coverage(root, scale, profile, spec)}")
                elif status == "stopped":
                    report.stopped.append(spec)
                    log(f"stopped {run_name(spec)} by the stop condition: continue with the same command")
                    if result.get("by") == "deadline":
                        # the deadline has come for this run, so no later one is started either,
                        # though a short first iteration might fit: the grid keeps its order
                        report.stopped += queue + [s for _, s in busy]
                        queue, busy = [], []
                elif status == "skipped":
                    report.skipped.append(spec)
                elif status == "busy":  # another process holds its lock: retry later
                    busy.append((time.time(), spec))
                else:
                    report.failed.append((spec, result.get("error", "unknown error")))
                    log(f"FAILED  {run_name(spec)}: {result.get('error')} (see {result.get('dir', '')}/error.txt)")
    except KeyboardInterrupt:
        pool.interrupt(list(running))
        raise
    finally:
        pool.close()
    return report


def advance(steps: Sequence[Step], scale: str, profile: str, results: str | Path, jobs: int = 1, threads: int = 1,
            deadline: Optional[float] = None, log: Callable[[str], None] = print,
            progress: bool = True) -> list[SweepReport]:
    """Advance a fixed list of runs (``goalgan grid NAME``):
    each step's unfinished runs through ``run_sweep`` (``jobs`` at a time, ``threads`` each), in
    order, until ``deadline`` (a ``time.time()`` value): no outer iteration is started that would
    end after it. A step the deadline stops, or one with a failed run, is the last one started, so
    a later step never runs ahead of an earlier one. Returns the steps' reports."""
    reports = []
    for step in steps:
        if step.name:
            log(step.name)
        report = run_sweep(step.specs, scale, profile, results, jobs=jobs, threads=threads, log=log,
                           progress=progress, overrides=step.overrides, deadline=deadline)
        reports.append(report)
        if report.stopped or report.failed:  # the deadline came, or a run needs looking at
            break
    return reports


def _known(seconds: Optional[float]) -> float:
    """A projected duration, 0 where there is none."""
    return seconds if seconds is not None and seconds == seconds else 0.0


def _finished(path: Path, total: int) -> bool:
    try:
        return finished(path, total)
    except ResultsError:  # a damaged run: its worker reports the problem
        return False
