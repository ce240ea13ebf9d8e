"""Local worker processes that an interrupt ends.

Ctrl-C sends SIGINT to the whole foreground process group.  The workers ignore it: the parent alone
decides, and on an interrupt (or any other exception) it terminates its workers and reaps them
(:func:`close_pool` with ``terminate=True``) instead of waiting for their tasks, which may take minutes.
"""

from __future__ import annotations

import signal
import sys
from concurrent.futures import ProcessPoolExecutor

JOIN_TIMEOUT = 5.0  # seconds to wait for a terminated worker before killing it


def _ignore_interrupts() -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def process_pool(workers: int) -> ProcessPoolExecutor:
    """A pool of worker processes (forked where the platform allows) that ignore SIGINT.

    Parameters
    ----------
    workers : int
        Processes.

    Returns
    -------
    concurrent.futures.ProcessPoolExecutor
        The pool.
    """
    import multiprocessing

    ctx = multiprocessing.get_context("spawn" if sys.platform == "win32" else "fork")
    return ProcessPoolExecutor(workers, mp_context=ctx, initializer=_ignore_interrupts)


def close_pool(pool: ProcessPoolExecutor, *, terminate: bool = False) -> None:
    """Shut a pool down without waiting for queued tasks.

    Parameters
    ----------
    pool : concurrent.futures.ProcessPoolExecutor
        The pool.
    terminate : bool
        Also end the running ones: every worker process is terminated (killed after JOIN_TIMEOUT) and
        reaped.
    """
    processes = list((getattr(pool, "_processes", None) or {}).values()) if terminate else []
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(JOIN_TIMEOUT)
        if p.is_alive():
            p.kill()
            p.join()
    if terminate:
        pool.shutdown(wait=True)  # the pool's manager thread sees its workers gone and ends
