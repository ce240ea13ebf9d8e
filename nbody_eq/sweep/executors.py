"""Where a sweep's tasks run: in this process (``jobs=1``), in local worker processes (``jobs>1``), or
on an existing Dask cluster (``dask_scheduler``).  The driver only submits tasks and waits for any of
them to finish, so the output does not depend on the executor (tasks are deterministic functions of
their inputs and the driver orders everything by sample)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, Future
from typing import Any

from nbody_eq.errors import UsageError

CLUSTER_HINT = "--dask-scheduler needs dask.distributed: pip install 'nbody-eq[cluster]'"


class Executor:
    """The interface: ``submit(fn, *args) -> future``, ``wait(futures) -> finished futures``,
    ``result(future)``, ``close()``."""

    name = "serial"
    capacity = 1  # tasks in flight at a time

    def submit(self, fn: Callable, *args: Any) -> Any:
        """Run ``fn(*args)`` now, in this process.

        Parameters
        ----------
        fn : callable
            A picklable function.
        *args
            Its arguments.

        Returns
        -------
        Future
            Its result or exception, when done.
        """
        fut: Future = Future()
        try:
            fut.set_result(fn(*args))
        except BaseException as exc:  # noqa: BLE001 - delivered through the future
            if isinstance(exc, KeyboardInterrupt):
                raise
            fut.set_exception(exc)
        return fut

    def wait(self, futures: Iterable[Any]) -> list[Any]:
        """The futures that are done (here: all).

        Parameters
        ----------
        futures : iterable of Future
            Futures of :meth:`submit`.

        Returns
        -------
        list of Future
            Those done (at least one, when any is pending).
        """
        return [f for f in futures if f.done()]

    def result(self, future: Any) -> Any:
        """A finished task's result.

        Parameters
        ----------
        future : Future
            A future of :meth:`submit`.

        Returns
        -------
        object
            Its result (its exception is raised).
        """
        return future.result()

    def close(self, *, terminate: bool = False) -> None:
        """Release the workers.

        Parameters
        ----------
        terminate : bool
            Also end running tasks (an interrupt, an error).
        """

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type: Any, *exc: Any) -> None:
        self.close(terminate=exc_type is not None)


class ProcessExecutor(Executor):
    """``jobs`` local worker processes (fork where available) that ignore SIGINT: an interrupt reaches
    the driver, which ends them (:mod:`nbody_eq.workers`)."""

    name = "processes"

    def __init__(self, jobs: int):
        from nbody_eq.workers import process_pool

        self.jobs = jobs
        self.capacity = 2 * jobs
        self.pool = process_pool(jobs)

    def submit(self, fn: Callable, *args: Any) -> Any:
        """Run ``fn(*args)`` in a worker process (a broken pool is replaced once).

        Parameters
        ----------
        fn : callable
            A picklable function.
        *args
            Its arguments.

        Returns
        -------
        Future
            Its result or exception, when done.
        """
        from concurrent.futures.process import BrokenProcessPool

        from nbody_eq.workers import close_pool, process_pool

        try:
            return self.pool.submit(fn, *args)
        except BrokenProcessPool:  # a worker died (the OS killed it): its tasks fail, the rest go on
            close_pool(self.pool)
            self.pool = process_pool(self.jobs)
            return self.pool.submit(fn, *args)

    def wait(self, futures: Iterable[Any]) -> list[Any]:
        """Wait until at least one of the futures is done.

        Parameters
        ----------
        futures : iterable of Future
            Futures of :meth:`submit`.

        Returns
        -------
        list of Future
            Those done (at least one, when any is pending).
        """
        from concurrent.futures import wait

        futures = list(futures)
        return list(wait(futures, return_when=FIRST_COMPLETED).done) if futures else []

    def close(self, *, terminate: bool = False) -> None:
        """End the worker processes.

        Parameters
        ----------
        terminate : bool
            Also end running tasks (an interrupt, an error).
        """
        from nbody_eq.workers import close_pool

        close_pool(self.pool, terminate=terminate)


class DaskExecutor(Executor):
    """The workers of an existing Dask cluster (``dask.distributed.Client(address)``).  The workers must
    be able to import ``nbody_eq`` (install the package on them)."""

    name = "dask"

    def __init__(self, address: str):
        try:
            from distributed import Client
        except ImportError:
            raise UsageError(CLUSTER_HINT) from None
        try:
            self.client = Client(address, timeout="10s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise UsageError(
                f"--dask-scheduler {address}: cannot connect ({exc.__class__.__name__}: {exc})"
            ) from None

    def submit(self, fn: Callable, *args: Any) -> Any:
        """Run ``fn(*args)`` on the Dask cluster (never cached: ``pure=False``).

        Parameters
        ----------
        fn : callable
            A picklable function.
        *args
            Its arguments.

        Returns
        -------
        Future
            Its result or exception, when done.
        """
        return self.client.submit(fn, *args, pure=False)

    def wait(self, futures: Iterable[Any]) -> list[Any]:
        """Wait until at least one of the futures is done.

        Parameters
        ----------
        futures : iterable of Future
            Futures of :meth:`submit`.

        Returns
        -------
        list of Future
            Those done (at least one, when any is pending).
        """
        from distributed import wait

        futures = list(futures)
        if not futures:
            return []
        with self.client.as_current():
            return list(wait(futures, return_when="FIRST_COMPLETED").done)

    def close(self, *, terminate: bool = False) -> None:
        """Close the connection to the cluster (its workers stay).

        Parameters
        ----------
        terminate : bool
            Also end running tasks (an interrupt, an error).
        """
        self.client.close()


def make_executor(jobs: int = 1, dask_scheduler: str | None = None) -> Executor:
    """Where a sweep's solves run.

    Parameters
    ----------
    jobs : int
        Worker processes (1: in this process).
    dask_scheduler : str, optional
        The address of a Dask scheduler (then ``jobs`` is not used).

    Returns
    -------
    Executor
        A Dask, process-pool or in-process executor.
    """
    if dask_scheduler:
        return DaskExecutor(dask_scheduler)
    if jobs > 1:
        return ProcessExecutor(jobs)
    return Executor()
