"""How a run stops when it is asked to: SIGTERM as Ctrl-C, and its bookkeeping not cut short.

A batch scheduler that preempts a job, a closing session or ``kill PID`` sends SIGTERM, whose
default ends the process at once: the iteration in progress is lost (the stored ones survive,
writes are atomic) and the attempt is missing from ``budget.json``. Here SIGTERM raises
``KeyboardInterrupt`` instead, so the process stops as it does on Ctrl-C: a run keeps its
finished iterations, books the attempt and says how to continue.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()  # only it may set handlers


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """SIGTERM raises ``KeyboardInterrupt`` inside the block, as SIGINT does. The command line's
    ``main`` is also called as a function (tests, notebooks): it leaves the caller's handler as
    it found it."""
    if not _main_thread():
        yield
        return
    saved = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, saved)


def _stop(signum, frame) -> None:
    for sig in _STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    raise KeyboardInterrupt


def stop_once_on_interrupt() -> None:
    """For a process that runs one run and exits (a sweep's local worker): the first SIGINT or
    SIGTERM raises ``KeyboardInterrupt`` and every later one is ignored. A sweep passes an
    interrupt on to its workers, and Ctrl-C or a scheduler's SIGTERM reach the whole process
    group, so a worker gets the signal twice; the second must not cut its bookkeeping short."""
    if _main_thread():
        for sig in _STOP_SIGNALS:
            signal.signal(sig, _stop)
