"""Tracker threads: the homotopy's row-wise work in the compiled kernel (tracking chunks of paths, Newton
at t = 1, refinement) spread over threads of this process, with the same answer.

Every piece of that work treats each row (a path, a point) on its own, so cutting the rows into
consecutive chunks and running the chunks at once changes nothing in any row; the chunks' results are
put back in their order.  The compiled kernel runs without the GIL (``nogil``), so the chunks do run at
once.  The α-tests stay on one thread: they are numpy and BLAS, whose results under concurrent calls
are not what a certificate should rest on.  The number of threads is a setting of the calling context
(:func:`tracker_threads`, default 1); ``solve --jobs N`` on one file sets N.
"""

from __future__ import annotations

import contextlib
import contextvars
from collections.abc import Callable, Iterator
from concurrent.futures import ThreadPoolExecutor
from typing import TypeVar

__all__ = ["chunks", "current", "run_chunks", "tracker_threads"]

T = TypeVar("T")

_THREADS = contextvars.ContextVar("tracker_threads", default=1)


@contextlib.contextmanager
def tracker_threads(n: int) -> Iterator[None]:
    """Inside the block, the homotopy's row-wise work runs on up to ``n`` threads (default 1).  The
    answer does not depend on ``n``; the CPU time does not either, only the wall time.

    >>> with tracker_threads(2):
    ...     current()
    2
    """
    if int(n) < 1:
        raise ValueError(f"tracker threads: expected at least 1, got {n}")
    token = _THREADS.set(int(n))
    try:
        yield
    finally:
        _THREADS.reset(token)


def current() -> int:
    """The number of threads :func:`tracker_threads` allows here (1 outside it)."""
    return _THREADS.get()


def chunks(work: Callable[[int, int], T], rows: int, size: int,
           threads: int | None = None) -> Iterator[tuple[int, int, T]]:
    """``work(lo, hi)`` for the consecutive row ranges [lo, hi) of ``size`` rows covering ``rows``,
    yielded as (lo, hi, result) in row order as each completes, on up to ``threads`` threads (default
    :func:`current`; one chunk or one thread: here, in order).  ``work`` on different ranges must not
    share mutable state (writing its own rows of a shared array is fine)."""
    bounds = [(lo, min(rows, lo + size)) for lo in range(0, rows, size)]
    n = min(current() if threads is None else threads, len(bounds))
    if n <= 1:
        for lo, hi in bounds:
            yield lo, hi, work(lo, hi)
        return
    with ThreadPoolExecutor(n, thread_name_prefix="tracker") as pool:
        futures = [pool.submit(work, lo, hi) for lo, hi in bounds]
        try:
            for (lo, hi), f in zip(bounds, futures, strict=True):
                yield lo, hi, f.result()
        finally:
            for f in futures:
                f.cancel()


def run_chunks(work: Callable[[int, int], object], rows: int, size: int) -> None:
    """:func:`chunks` for work done for its effect on its own rows (results dropped), to the end."""
    for _ in chunks(work, rows, size):
        pass
