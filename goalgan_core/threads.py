"""How many threads a run uses for its physics and its TRPO passes.

Speed only: the batched physics and the chunked TRPO give the same numbers at any thread count,
so the count is not part of the config. ``goalgan sweep`` gives each of its runs cores / jobs.
"""

from __future__ import annotations

import os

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
