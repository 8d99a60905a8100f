"""How many threads a run uses for its physics and its TRPO passes, and BLAS at one thread.

Speed only: the batched physics and the chunked TRPO give the same numbers at any thread count,
so the count is not part of the config. ``goalgan sweep`` gives each of its runs cores / jobs.
numpy's BLAS is held at one thread while a run runs (``one_blas_thread``): the hot path is many
tiny matrix products (batched policy forwards), where BLAS threads only add synchronisation and
fight parallel runs for the cores. Importing the library leaves the process's BLAS alone.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from typing import Iterator

from goalgan_core.errors import ConfigError

THREADS_VAR = "GOALGAN_THREADS"
"""Environment variable setting the threads of a run's process; unset: the cores it may use."""


def run_threads() -> int:
    """$GOALGAN_THREADS, else the cores this process may use (at most 8)."""
    value = os.environ.get(THREADS_VAR, "").strip()
    if value:
        if not value.isdigit() or int(value) < 1:
            raise ConfigError(f"{THREADS_VAR}={value!r} must be a positive integer (or unset: the cores)")
        return int(value)
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    return max(1, min(cores, 8))


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """numpy's BLAS at one thread inside the block (threadpoolctl), as before it afterwards."""
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield


def pin_blas() -> None:
    """numpy's BLAS at one thread for the rest of the process (benchmark and test processes)."""
    from threadpoolctl import threadpool_limits

    threadpool_limits(limits=1, user_api="blas")
