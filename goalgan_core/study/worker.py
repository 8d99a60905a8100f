"""One run of a sweep, in a process of its own: ``execute_run``, what every executor calls.

The run computes under its lock (``locks.RunLock``), from where it stopped, until it finishes
or meets its stop condition. A run that raises keeps its traceback in ``error.txt`` and its
output in ``run.log``; an interrupt is not an error: it leaves no ``error.txt``, only a line in
``run.log``. Each attempt adds its CPU and wall seconds to ``budget.json``.
"""

from __future__ import annotations

import contextlib
import json
import os
import socket
import time
import traceback
from pathlib import Path
from typing import Optional

from goalgan_core.results import atomic_write_bytes, machine
from goalgan_core.study.grid import RunSpec, config_of
from goalgan_core.study.locks import RunLock
from goalgan_core.study.results_tree import finished, run_path, stored_iterations


def execute_run(spec: RunSpec, scale: str, profile: str, root: str,
                overrides: Optional[dict[str, str]] = None, until_iteration: Optional[int] = None,
                deadline: Optional[float] = None, expected_seconds: Optional[float] = None) -> dict:
    """Run (or finish) one run under its lock. Returns {'status': done|stopped|skipped|busy|failed,
    ...}. ``overrides`` are ``--set`` values applied to every run of the sweep; ``until_iteration``
    and ``deadline`` are the stop conditions of ``run_experiment`` ('stopped': not finished, with
    'by' naming the condition that stopped it), and
    ``expected_seconds`` what the deadline projects an outer iteration of a new run to take."""
    import torch

    from goalgan_core.experiment import run_experiment

    torch.set_num_threads(1)
    out = run_path(root, scale, profile, spec)
    cfg = config_of(spec, scale, profile, overrides)
    lock = RunLock(out / ".lock")
    if not lock.acquire():
        return {"status": "busy"}
    try:
        if finished(out, cfg.run.outer_iterations):
            return {"status": "skipped"}
        total = cfg.run.outer_iterations

        def on_iteration(row: dict) -> None:
            progress = {"iteration": int(row["outer_iteration"]), "total": total, "coverage": float(row["coverage"])}
            atomic_write_bytes(out / ".progress.json", json.dumps(progress).encode())

        cpu0, wall0 = time.process_time(), time.perf_counter()
        with open(out / "run.log", "a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            print(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} pid {os.getpid()} on {socket.gethostname()}: "
                  f"{spec.task} {spec.method} seed {spec.seed} ({scale}, {profile}) from outer iteration "
                  f"{max(0, stored_iterations(out))}; machine {json.dumps(machine(), sort_keys=True)}", flush=True)
            try:
                metrics = run_experiment(cfg, out, resume=(out / "config.json").exists(), on_iteration=on_iteration,
                                         until_iteration=until_iteration, deadline=deadline,
                                         expected_seconds=expected_seconds)
            except KeyboardInterrupt:
                print(f"--- interrupted; {max(0, stored_iterations(out))} outer iterations stored", flush=True)
                raise
            except BaseException:
                traceback.print_exc()
                atomic_write_bytes(out / "error.txt", traceback.format_exc().encode())
                raise
            finally:
                add_budget(out, time.process_time() - cpu0, time.perf_counter() - wall0)
        with contextlib.suppress(FileNotFoundError):
            (out / "error.txt").unlink()
        last = int(metrics["outer_iteration"].iloc[-1])
        if last < total:
            reached = until_iteration is not None and last >= until_iteration
            return {"status": "stopped", "by": "until_iteration" if reached else "deadline"}
        return {"status": "done"}
    except Exception as err:
        last = str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__
        return {"status": "failed", "error": f"{type(err).__name__}: {last}", "dir": str(out)}
    finally:
        lock.release()


def add_budget(out: Path, cpu_s: float, wall_s: float) -> None:
    """Book one attempt's seconds in ``<run>/budget.json`` (the sweep's budget table reads them)."""
    path = out / "budget.json"
    budget = {"cpu_s": 0.0, "wall_s": 0.0, "attempts": 0}
    with contextlib.suppress(FileNotFoundError, json.JSONDecodeError):
        budget.update(json.loads(path.read_text()))
    budget = {"cpu_s": budget["cpu_s"] + cpu_s, "wall_s": budget["wall_s"] + wall_s, "attempts": budget["attempts"] + 1}
    atomic_write_bytes(path, json.dumps(budget).encode())
