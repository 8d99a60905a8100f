"""How a run stops when it is asked to: SIGTERM as Ctrl-C, and its bookkeeping not cut short.

A batch scheduler that preempts a job, a closing session or ``kill PID`` sends SIGTERM, whose
default ends the process at once: the iteration in progress is lost (the stored ones survive,
writes are atomic) and the attempt is missing from ``budget.json``. ``interrupt_on_sigterm``
makes SIGTERM raise ``KeyboardInterrupt``, so the process stops as it does on Ctrl-C: a run
keeps its finished iterations, books the attempt and says how to continue.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator

_STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _main_thread() -> bool:
    return threading.current_thread() is threading.main_thread()  # only it may set handlers


def interrupt_on_sigterm() -> None:
    """From now on SIGTERM raises ``KeyboardInterrupt`` in this process, as SIGINT does."""
    if _main_thread():
        signal.signal(signal.SIGTERM, signal.default_int_handler)


@contextlib.contextmanager
def sigterm_interrupts() -> Iterator[None]:
    """``interrupt_on_sigterm`` inside the block only: the command line's ``main`` is also called
    as a function (tests, notebooks), and leaves its caller's handler as it found it."""
    if not _main_thread():
        yield
        return
    saved = signal.signal(signal.SIGTERM, signal.default_int_handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, saved)


@contextlib.contextmanager
def interrupts_held() -> Iterator[None]:
    """SIGINT and SIGTERM ignored inside the block. A run that is stopping writes its bookkeeping
    here: a sweep passes an interrupt on to its workers, so a worker that got the first signal
    (Ctrl-C or SIGTERM reach the whole process group) may get a second one while it writes."""
    if not _main_thread():
        yield
        return
    saved = {sig: signal.signal(sig, signal.SIG_IGN) for sig in _STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in saved.items():
            signal.signal(sig, handler)
