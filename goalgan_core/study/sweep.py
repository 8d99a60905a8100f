"""Sweeps: a grid of (env, method, seed) runs, in parallel on this machine or on a Ray cluster.

Every run lives in the study layout ``<out>/<scale>/<profile>/<task>/<method>/seed_<s>/`` (so
notebooks and ``goalgan figures`` find sweep results) and is executed by ``execute_run`` in a
process of its own: a local process pool (``local``) or a Ray task (``ray``). The two differ
only in who calls ``execute_run``, so they write the same result files (config, metrics, arrays,
checkpoints, state: byte-identical for the same config and seed; only timing.parquet,
budget.json and run.log measure the machine).

* Finished runs are skipped, interrupted ones resume from their last stored iteration.
* A run is executed only under an exclusive ``fcntl`` lock on ``<run>/.lock``. The kernel drops
  the lock when its holder dies (even by SIGKILL), so a lock left by a killed sweep is never
  mistaken for a live one, and two sweeps on one directory never run the same run at once: a run
  locked by another process is retried until that process finishes it.
* A run that raises keeps its traceback in ``error.txt`` and its output in ``run.log``; the
  others go on, and the failures are listed at the end.
* An interrupted sweep (SIGINT or SIGTERM to its process or its process group: Ctrl-C, ``kill``,
  a scheduler's preemption) passes the interrupt on to its local workers and waits for them:
  each running run stops where it is, keeps its finished iterations, books the attempt in
  ``budget.json`` and is continued by the same command. An interrupt is not an error: it
  leaves no ``error.txt``, only a line in ``run.log``.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
import signal
import socket
import sys
import time
import traceback
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Callable, Optional, Sequence

import pandas as pd

from goalgan_core.config import SCALES
from goalgan_core.errors import ConfigError, ResultsError
from goalgan_core.interrupts import stop_once_on_interrupt
from goalgan_core.results import RunStore, atomic_write_bytes, machine
from goalgan_core.study.results_tree import run_path
from goalgan_core.threads import THREADS_VAR

EXECUTORS = ("local", "ray")



# ---------------------------------------------------------------------- the grid
@dataclass(frozen=True)
class RunSpec:
    """One run of a grid; its directory is ``run_dir(results, scale, profile, spec)``."""

    env: str
    method: str
    seed: int
    dim: Optional[int] = None

    @property
    def task(self) -> str:
        return f"{self.env}-{self.dim}" if self.dim is not None else self.env


def run_dir(results: Path, scale: str, profile: str, spec: RunSpec) -> Path:
    """The directory of a spec's run (``results_tree.run_path``)."""
    return run_path(results, scale, profile, spec.task, spec.method, spec.seed)


def parse_seeds(text: str) -> list[int]:
    """'0-9', '0,3,7', '4' or a mix ('0-2,5') -> sorted unique seeds."""
    seeds: set[int] = set()
    for part in str(text).replace(" ", "").split(","):
        if not part:
            continue
        try:
            if "-" in part:
                lo, hi = part.split("-", 1)
                if int(hi) < int(lo):
                    raise ValueError
                seeds.update(range(int(lo), int(hi) + 1))
            else:
                seeds.add(int(part))
        except ValueError:
            raise ConfigError(f"--seeds {text!r}: use a range like 0-9 or a list like 0,3,7") from None
    if not seeds or min(seeds) < 0:
        raise ConfigError(f"--seeds {text!r}: give at least one non-negative seed")
    return sorted(seeds)


def expand_grid(envs: Sequence[str], methods: Sequence[str], seeds: Sequence[int],
                dims: Sequence[int] = (2, 3, 4, 5, 6)) -> list[RunSpec]:
    """One RunSpec per (env, [dim,] method, seed); point-nd expands over ``dims``."""
    from goalgan_core.config import METHODS
    from goalgan_core.tasks import task_spec

    for env in envs:
        if not task_spec(env).in_sweeps:
            raise ConfigError(f"env {env!r} needs a maze file per run; sweeps take the built-in mazes and point-nd")
    for method in methods:
        if method not in METHODS:
            raise ConfigError(f"method {method!r} is unknown; choose from {', '.join(METHODS)}")
    specs = []
    for env in envs:
        for dim in (dims if task_spec(env).takes_dim else [None]):
            specs += [RunSpec(env, m, s, dim) for m in methods for s in seeds]
    return specs


def config_of(spec: RunSpec, scale: str, profile: str, overrides: Optional[dict[str, str]] = None):
    from goalgan_core.profiles import build_config

    return build_config(spec.env, spec.method, spec.seed, scale, profile, dim=spec.dim, overrides=overrides)


def iterations_done(path: Path) -> int:
    store = RunStore(path)
    if not store.metrics_path.exists():
        return -1
    return int(store.read_metrics()["outer_iteration"].max())


# ---------------------------------------------------------------------- one run, in its own process
class RunLock:
    """Exclusive, non-blocking lock on ``<run>/.lock``, released by the kernel if the holder dies."""

    def __init__(self, path: Path) -> None:
        self.path, self.fd = path, None

    def acquire(self) -> bool:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            return False
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(), "since": time.time()}).encode())
        self.fd = fd
        return True

    def held_elsewhere(self) -> bool:
        """True if another open file holds the lock now (a cheap probe; the worker still checks)."""
        if not self.path.exists():
            return False
        fd = os.open(self.path, os.O_RDWR)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            fcntl.flock(fd, fcntl.LOCK_UN)
            return False
        except BlockingIOError:
            return True
        finally:
            os.close(fd)

    def release(self) -> None:
        if self.fd is not None:
            fcntl.flock(self.fd, fcntl.LOCK_UN)
            os.close(self.fd)
            self.fd = None


def execute_run(spec: RunSpec, scale: str, profile: str, root: str,
                overrides: Optional[dict[str, str]] = None, until_iteration: Optional[int] = None,
                deadline: Optional[float] = None) -> dict:
    """Run (or finish) one run under its lock. Returns {'status': done|stopped|skipped|busy|failed,
    ...}. ``overrides`` are ``--set`` values applied to every run of the sweep; ``until_iteration``
    and ``deadline`` are the stop conditions of ``run_experiment`` ('stopped': not finished)."""
    import torch

    from goalgan_core.experiment import run_experiment

    torch.set_num_threads(1)
    out = run_dir(Path(root), scale, profile, spec)
    cfg = config_of(spec, scale, profile, overrides)
    lock = RunLock(out / ".lock")
    if not lock.acquire():
        return {"status": "busy"}
    try:
        if iterations_done(out) >= cfg.run.outer_iterations:
            return {"status": "skipped"}
        total = cfg.run.outer_iterations

        def on_iteration(row: dict) -> None:
            progress = {"iteration": int(row["outer_iteration"]), "total": total, "coverage": float(row["coverage"])}
            atomic_write_bytes(out / ".progress.json", json.dumps(progress).encode())

        cpu0, wall0 = time.process_time(), time.perf_counter()
        with open(out / "run.log", "a") as log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
            print(f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} pid {os.getpid()} on {socket.gethostname()}: "
                  f"{spec.task} {spec.method} seed {spec.seed} ({scale}, {profile}) from outer iteration "
                  f"{max(0, iterations_done(out))}; machine {json.dumps(machine(), sort_keys=True)}", flush=True)
            try:
                metrics = run_experiment(cfg, out, resume=(out / "config.json").exists(), on_iteration=on_iteration,
                                         until_iteration=until_iteration, deadline=deadline)
            except KeyboardInterrupt:
                print(f"--- interrupted; {max(0, iterations_done(out))} outer iterations stored", flush=True)
                raise
            except BaseException:
                traceback.print_exc()
                atomic_write_bytes(out / "error.txt", traceback.format_exc().encode())
                raise
            finally:
                _add_budget(out, time.process_time() - cpu0, time.perf_counter() - wall0)
        with contextlib.suppress(FileNotFoundError):
            (out / "error.txt").unlink()
        if int(metrics["outer_iteration"].iloc[-1]) < total:
            return {"status": "stopped"}
        return {"status": "done"}
    except Exception as err:
        last = str(err).strip().splitlines()[-1] if str(err).strip() else type(err).__name__
        return {"status": "failed", "error": f"{type(err).__name__}: {last}", "dir": str(out)}
    finally:
        lock.release()


def _add_budget(out: Path, cpu_s: float, wall_s: float) -> None:
    path = out / "budget.json"
    budget = {"cpu_s": 0.0, "wall_s": 0.0, "attempts": 0}
    with contextlib.suppress(FileNotFoundError, json.JSONDecodeError):
        budget.update(json.loads(path.read_text()))
    budget = {"cpu_s": budget["cpu_s"] + cpu_s, "wall_s": budget["wall_s"] + wall_s, "attempts": budget["attempts"] + 1}
    atomic_write_bytes(path, json.dumps(budget).encode())


# ---------------------------------------------------------------------- executors
def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def _start_worker(threads: int, explicit: bool) -> None:
    """A local worker's start-up: its share of the cores, and the first SIGINT or SIGTERM stops
    its run while later ones are ignored (``interrupts``)."""
    stop_once_on_interrupt()
    _share_cores(threads, explicit)


def _share_cores(threads: int, explicit: bool) -> None:
    """Runs side by side split the cores, so each steps its physics and TRPO on ``threads``
    threads (unless the user set GOALGAN_THREADS and no --threads); speed only."""
    if explicit:
        os.environ[THREADS_VAR] = str(threads)
    else:
        os.environ.setdefault(THREADS_VAR, str(threads))


class LocalExecutor:
    """A process pool sized to the cores; each run in a fresh (spawned) process."""

    def __init__(self, jobs: int, threads: Optional[int] = None) -> None:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                                        max_tasks_per_child=1, initializer=_start_worker,
                                        initargs=(threads or max(1, _cores() // jobs), threads is not None))

    def submit(self, spec: RunSpec, scale: str, profile: str, root: str, overrides=None, stop=(None, None)):
        return self.pool.submit(execute_run, spec, scale, profile, root, overrides, *stop)

    def wait(self, handles: list, timeout: float) -> tuple[list, list]:
        from concurrent.futures import FIRST_COMPLETED, wait

        done, rest = wait(handles, timeout=timeout, return_when=FIRST_COMPLETED)
        return list(done), list(rest)

    def result(self, handle) -> dict:
        try:
            return handle.result()
        except Exception as err:  # the worker process died (e.g. killed)
            return {"status": "failed", "error": f"worker process died ({type(err).__name__})"}

    def interrupt(self, handles: list) -> None:
        """Pass an interrupt of the sweep on to the workers: a SIGINT sent to the sweep's process
        alone (not its process group) would otherwise leave them running their runs to the end."""
        for process in list(self.pool._processes.values()):  # the pool's worker processes
            with contextlib.suppress(ProcessLookupError):
                os.kill(process.pid, signal.SIGINT)

    def close(self) -> None:
        self.pool.shutdown(wait=True, cancel_futures=True)


def ray_task_options(threads: int) -> dict:
    """Ray resources of one run: as many CPUs as the threads it steps its physics and TRPO on,
    and those threads set in the task's environment (Ray places the task on a node with that
    many free CPUs, so runs sharing a node never oversubscribe it). The driver's PYTHONPATH goes
    along, so a ``module:factory`` task imports in the workers as it does here."""
    env_vars = {THREADS_VAR: str(threads)}
    if os.environ.get("PYTHONPATH"):
        env_vars["PYTHONPATH"] = os.environ["PYTHONPATH"]
    return {"num_cpus": threads, "max_retries": 0, "runtime_env": {"env_vars": env_vars}}


class RayExecutor:
    """Each run a Ray task of ``threads`` CPUs (``ray_task_options``). ``address``: an existing
    cluster ('auto' or host:port); None starts a local Ray instance with ``jobs`` x ``threads`` CPUs."""

    def __init__(self, jobs: int, address: Optional[str], threads: Optional[int] = None) -> None:
        try:
            import ray
        except ImportError:
            raise ConfigError("the ray executor needs Ray: pip install 'goalgan[cluster]'") from None
        self.ray = ray
        if not ray.is_initialized():
            if address:
                ray.init(address=address, log_to_driver=False)
            else:
                ray.init(num_cpus=jobs * (threads or 1), include_dashboard=False, log_to_driver=False)
        self.remote = ray.remote(**ray_task_options(threads or 1))(execute_run)

    def submit(self, spec: RunSpec, scale: str, profile: str, root: str, overrides=None, stop=(None, None)):
        return self.remote.remote(spec, scale, profile, root, overrides, *stop)

    def wait(self, handles: list, timeout: float) -> tuple[list, list]:
        if not handles:
            return [], []
        return self.ray.wait(handles, num_returns=1, timeout=timeout)

    def result(self, handle) -> dict:
        try:
            return self.ray.get(handle)
        except Exception as err:
            return {"status": "failed", "error": f"ray task failed ({type(err).__name__})"}

    def interrupt(self, handles: list) -> None:
        """Cancel the running tasks: Ray raises KeyboardInterrupt in each, as SIGINT does locally."""
        for handle in handles:
            self.ray.cancel(handle)

    def close(self) -> None:
        pass


# ---------------------------------------------------------------------- the sweep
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
    each run's stop conditions (``run_experiment``); after the deadline no run is started."""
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
    queue = list(specs)
    running: dict = {}
    busy: list[tuple[float, RunSpec]] = []
    last_line = 0.0
    per_itr = seconds_per_iteration(specs, scale, profile, root) if progress else {}
    # iterations stored when the sweep starts: a waiting run's count changes only once it runs,
    # a running one's is read from its progress file
    done_at_start = ({s: max(0, iterations_done(run_dir(Path(root), scale, profile, s))) for s in specs}
                     if progress else {})
    try:
        while queue or running or busy:
            now = time.time()
            queue += [s for t, s in busy if now - t >= retry_busy_after]
            busy = [(t, s) for t, s in busy if now - t < retry_busy_after]
            if deadline is not None and time.time() >= deadline:
                report.stopped += queue + [s for _, s in busy]  # not started: past the deadline
                queue, busy = [], []
            while queue and len(running) < jobs:
                spec = queue.pop(0)
                path = run_dir(Path(root), scale, profile, spec)
                if RunLock(path / ".lock").held_elsewhere():
                    busy.append((time.time(), spec))  # another sweep runs it: look again later
                elif _complete(path, totals[spec]):
                    report.skipped.append(spec)
                else:
                    running[pool.submit(spec, scale, profile, root, overrides, stop)] = spec
            if progress and time.time() - last_line >= refresh and (running or busy):
                left = list(queue) + list(running.values()) + [s for _, s in busy]
                done_now = {**done_at_start, **{s: p["iteration"] for s in running.values()
                                                if (p := _progress(root, scale, profile, s)) is not None}}
                eta = sum(max(0, totals[s] - done_now[s]) * per_itr[s] for s in left) / min(jobs, max(1, len(left)))
                log(status_line(report, running.values(), busy, root, scale, profile, len(specs), eta))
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
                    log(f"done    {_name(spec)}: coverage {_last_coverage(root, scale, profile, spec)}")
                elif status == "stopped":
                    report.stopped.append(spec)
                    log(f"stopped {_name(spec)} by the stop condition: continue with the same command")
                elif status == "skipped":
                    report.skipped.append(spec)
                elif status == "busy":  # another process holds its lock: retry later
                    busy.append((time.time(), spec))
                else:
                    report.failed.append((spec, result.get("error", "unknown error")))
                    log(f"FAILED  {_name(spec)}: {result.get('error')} (see {result.get('dir', '')}/error.txt)")
    except KeyboardInterrupt:
        pool.interrupt(list(running))
        raise
    finally:
        pool.close()
    return report


def _complete(path: Path, total: int) -> bool:
    try:
        return iterations_done(path) >= total
    except ResultsError:  # a damaged run: its worker reports the problem
        return False


def _name(spec: RunSpec) -> str:
    return f"{spec.task}/{spec.method}/seed_{spec.seed}"


def _last_coverage(root: str, scale: str, profile: str, spec: RunSpec) -> str:
    metrics = RunStore(run_dir(Path(root), scale, profile, spec)).read_metrics()
    return f"{metrics['coverage'].iloc[-1]:.3f}" if not metrics.empty else "?"


def _progress(root: str, scale: str, profile: str, spec: RunSpec) -> Optional[dict]:
    """A running run's ``.progress.json`` (iteration, total, coverage), None before its first one."""
    try:
        p = json.loads((run_dir(Path(root), scale, profile, spec) / ".progress.json").read_text())
        return p if {"iteration", "total", "coverage"} <= set(p) else None
    except (FileNotFoundError, json.JSONDecodeError):
        return None


def status_line(report: SweepReport, running, busy, root: str, scale: str, profile: str,
                total: Optional[int] = None, eta_s: Optional[float] = None) -> str:
    """'3/12 done, 2 running, 1 waiting for a lock, 0 failed, about 25 min left | task/method/seed
    itr 12/60 cov 0.41 | ...' (the time left: ``dry_run``'s projection of what is not done,
    spread over the jobs)."""
    parts = []
    for spec in running:
        p = _progress(root, scale, profile, spec)
        parts.append(f"{_name(spec)} starting" if p is None else
                     f"{_name(spec)} itr {p['iteration']}/{p['total']} cov {p['coverage']:.2f}")
    done = len(report.done) + len(report.skipped)
    head = (f"{done}{'' if total is None else f'/{total}'} done, {len(parts)} running, {len(busy)} waiting for a lock, "
            f"{len(report.failed)} failed" + ("" if eta_s is None else f", about {duration(eta_s)} left"))
    return " | ".join([head] + parts)


def duration(seconds: float) -> str:
    """'25 min', '3.4 h'."""
    return f"{seconds / 3600:.1f} h" if seconds >= 3600 else f"{max(1, round(seconds / 60))} min"


# ---------------------------------------------------------------------- reports
def budget_table(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path) -> pd.DataFrame:
    """Per (env, method): runs, env steps (training and teacher), CPU and wall time."""
    rows = []
    for spec in specs:
        path = run_dir(Path(out), scale, profile, spec)
        metrics = RunStore(path).read_metrics()
        if metrics.empty:
            continue
        budget = {"cpu_s": float("nan"), "wall_s": float("nan")}
        with contextlib.suppress(FileNotFoundError, json.JSONDecodeError):
            budget.update(json.loads((path / "budget.json").read_text()))
        last = metrics.iloc[-1]
        rows.append({"env": spec.task, "method": spec.method, "runs": 1, "env_steps": int(last["env_steps"]),
                     "teacher_env_steps": int(last.get("teacher_env_steps", 0) or 0),
                     "cpu_s": budget["cpu_s"], "wall_s": budget["wall_s"]})
    if not rows:
        return pd.DataFrame(columns=["env", "method", "runs", "env_steps", "teacher_env_steps", "cpu_s", "wall_s"])
    table = pd.DataFrame(rows).groupby(["env", "method"], as_index=False).sum(min_count=1)
    total = table.sum(numeric_only=True, min_count=1)
    table = pd.concat([table, pd.DataFrame([{"env": "total", "method": "", **total.to_dict()}])], ignore_index=True)
    return table.astype({"runs": int, "env_steps": int, "teacher_env_steps": int})


def dry_run(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path,
            overrides: Optional[dict[str, str]] = None) -> tuple[pd.DataFrame, float]:
    """The run list with each run's state and projected seconds, and the projected total
    (``projection``: measured here, priced by its env steps from another scale, or the task's table)."""
    per_itr, sources = projection(specs, scale, profile, out)
    rows = []
    for spec in specs:
        total = config_of(spec, scale, profile, overrides).run.outer_iterations
        done = max(0, iterations_done(run_dir(Path(out), scale, profile, spec)))
        state = "done" if done >= total else ("partial" if done > 0 else "new")
        rows.append({"run": _name(spec), "state": state, "iterations": f"{done}/{total}",
                     "projected_s": max(0, total - done) * per_itr[spec], "source": sources[spec]})
    table = pd.DataFrame(rows)
    return table, float(table["projected_s"].sum()) if len(table) else 0.0


def _measured(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path) -> dict[tuple[str, str], dict]:
    """Per (task, method), from its first run stored in ``out`` at ``scale``: ``costs.run_costs``."""
    from goalgan_core.study.costs import run_costs

    measured: dict[tuple[str, str], dict] = {}
    for spec in specs:
        if (spec.task, spec.method) not in measured:
            costs = run_costs(run_dir(Path(out), scale, profile, spec))
            if costs is not None:
                measured[(spec.task, spec.method)] = costs
    return measured


def projection(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path
               ) -> tuple[dict[RunSpec, float], dict[RunSpec, str]]:
    """Each run's projected seconds per outer iteration and where the number comes from:

    * ``measured here``: runs of its task and method at this scale in ``out``;
    * ``steps from <scale>``: its method measured at another scale, priced at this scale's
      seconds per env step of a method measured here on the same task (Goal GAN first): the
      method's training steps at this scale (its config's TRPO budget), the coverage steps
      measured here, and its own rollouts per iteration as measured at the other scale (the Ant
      oracle's labelling settings do not change with the scale; true label's and progress'
      labelling grows with the goals per iteration, so theirs project low);
    * ``default table``: the task's ``TaskSpec.seconds_per_iteration``.
    """
    from goalgan_core.tasks import task_spec

    anchors = ("goal-gan", "uniform")
    wanted = [replace(s, method=m, seed=seed) for s in specs for m in dict.fromkeys((s.method,) + anchors)
              for seed in range(10)]
    by_scale = {sc: _measured(wanted, sc, profile, out) for sc in SCALES}
    per_itr, sources = {}, {}
    for spec in specs:
        key = (spec.task, spec.method)
        if key in by_scale[scale]:
            per_itr[spec], sources[spec] = by_scale[scale][key]["seconds"], "measured here"
            continue
        per_itr[spec], sources[spec] = task_spec(spec.env).seconds_per_iteration, "default table"
        anchor = next((by_scale[scale][(spec.task, m)] for m in anchors if (spec.task, m) in by_scale[scale]), None)
        other = next((sc for sc in SCALES if sc != scale and key in by_scale[sc]), None)
        if anchor is None or other is None:
            continue
        cfg = config_of(spec, scale, profile)
        training = cfg.trpo.inner_iterations * cfg.trpo.batch_size * (1 if cfg.trpo.batch_unit == "steps" else cfg.env.horizon)
        steps = training + anchor["coverage"] + by_scale[other][key]["teacher"]
        per_step = anchor["seconds"] / (anchor["training"] + anchor["coverage"] + anchor["teacher"])
        per_itr[spec], sources[spec] = per_step * steps, f"steps from {other}"
    return per_itr, sources


def seconds_per_iteration(specs: Sequence[RunSpec], scale: str, profile: str, out: str | Path) -> dict[RunSpec, float]:
    """Each run's projected seconds per outer iteration (``projection``)."""
    return projection(specs, scale, profile, out)[0]


def print_table(frame: pd.DataFrame, file=sys.stdout) -> None:
    print(frame.to_string(index=False, float_format=lambda v: f"{v:,.1f}"), file=file)
