"""Who runs a sweep's runs: a local process pool or Ray tasks, both calling ``worker.execute_run``.

The two differ only in who calls ``execute_run``, so they write the same result files (config,
metrics, arrays, checkpoints, state: byte-identical for the same config and seed; only
timing.parquet, budget.json and run.log measure the machine). Each run steps its physics and
TRPO on its share of the cores (``threads``). An executor passes an interrupt of the sweep on to
its runs, which stop where they are and keep their finished iterations.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
from typing import Optional

from goalgan_core.errors import ConfigError
from goalgan_core.interrupts import stop_once_on_interrupt
from goalgan_core.study.grid import RunSpec
from goalgan_core.study.worker import execute_run
from goalgan_core.threads import THREADS_VAR

EXECUTORS = ("local", "ray")


def cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def start_worker(threads: int, explicit: bool) -> None:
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
        from concurrent.futures import ProcessPoolExecutor

        self.pool = ProcessPoolExecutor(max_workers=jobs, mp_context=multiprocessing.get_context("spawn"),
                                        max_tasks_per_child=1, initializer=start_worker,
                                        initargs=(threads or max(1, cores() // jobs), threads is not None))

    def submit(self, spec: RunSpec, scale: str, profile: str, root: str, overrides=None, stop=(None, None, None)):
        """Start one run; ``stop`` is ``execute_run``'s (until_iteration, deadline, expected_seconds)."""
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
        alone (not its process group) would otherwise leave them running their runs to the end.
        The pool's workers are this process's multiprocessing children (the sweep starts no others)."""
        for process in multiprocessing.active_children():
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

    def submit(self, spec: RunSpec, scale: str, profile: str, root: str, overrides=None, stop=(None, None, None)):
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
