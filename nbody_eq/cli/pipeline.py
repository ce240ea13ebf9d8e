"""The one pipeline every command that needs equilibria goes through: load the file, then solve it or
read a saved result of it (``--from``).  Loading is separate from solving so that a command can check
its options against the system (joint names, ids) before the work."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from nbody_eq.cli.batch import load
from nbody_eq.equilibria.enumerate import SolveResult, solve
from nbody_eq.errors import UsageError
from nbody_eq.model import System


@dataclass(frozen=True)
class SolveRequest:
    """How to obtain the equilibria of a file (the options shared by solve, stability and plot)."""

    seed: int = 0
    families: tuple[str, ...] = ()
    spatial: bool | None = None
    skip: tuple[str, ...] = ()
    saved: str | None = None  # a saved solve document to reuse instead of solving
    stability: bool = True
    max_equilibria: int | None = None
    stdin: str | None = None  # standard input's text, read once by the parent: "-" in a worker process
    workers: int = 1  # worker processes for one file's as-built search and proofs (solve --jobs, one file)
    dask_scheduler: str | None = None  # or a Dask cluster for them (solve --dask-scheduler)
    proof_budget: int | None = None  # boxes for the as-built proof of completeness

    def check(self, *, seed_given: bool = False) -> None:
        """Refuse, before any work, solver options that a saved result (``--from``) would silently ignore: it
        is used as it was solved.

        Parameters
        ----------
        seed_given : bool
            Whether ``--seed`` was given on the command line.

        Raises
        ------
        UsageError
            Naming the first such option.
        """
        if not self.saved:
            return
        ignored = [name for name, given in (("--seed", seed_given), ("--spatial/--no-spatial",
                                            self.spatial is not None), ("--skip", bool(self.skip)),
                                           ("--max-equilibria", self.max_equilibria is not None),
                                           ("--dask-scheduler", bool(self.dask_scheduler)),
                                           ("--proof-budget", self.proof_budget is not None)) if given]
        if ignored:
            raise UsageError(f"{ignored[0]} has no effect with --from (the saved result is used as it was "
                             "solved; only --family filters it)")


def equilibria_of(path: str, request: SolveRequest,
                  progress: Callable[[str], None] | None = None) -> tuple[System, SolveResult]:
    """The system in a file and its equilibria (solved, or read from ``request.saved``).

    Parameters
    ----------
    path : str
        The configuration file (or ``-``).
    request : SolveRequest
        How to obtain the equilibria.
    progress : callable, optional
        Receives short messages about long work.

    Returns
    -------
    tuple
        (System, SolveResult).
    """
    system = load(path, request.stdin)
    return system, equilibria_for(system, request, progress)


def equilibria_for(system: System, request: SolveRequest,
                   progress: Callable[[str], None] | None = None) -> SolveResult:
    """The equilibria of a loaded system: solved, or read from ``request.saved`` and verified against it
    (:func:`nbody_eq.render.saved.read_saved`).

    Parameters
    ----------
    system : System
        The loaded system.
    request : SolveRequest
        How to obtain the equilibria.
    progress : callable, optional
        Receives short messages about long work.

    Returns
    -------
    SolveResult
        Filtered by ``request.families`` when read from a file.
    """
    if request.saved:
        from nbody_eq.render.saved import read_saved

        result = read_saved(request.saved, system)
        return result.filtered(families=request.families) if request.families else result

    def run(executor=None) -> SolveResult:
        from nbody_eq.homotopy.threads import tracker_threads

        with tracker_threads(request.workers):  # solve --jobs N on one file: N tracker threads too
            return solve(system, families=request.families or None, seed=request.seed,
                         stability=request.stability, spatial=request.spatial, skip=request.skip,
                         max_equilibria=request.max_equilibria, progress=progress, executor=executor,
                         proof_budget=request.proof_budget)

    if system.as_built and (request.dask_scheduler or request.workers > 1):  # the same answer, spread
        from nbody_eq.sweep.executors import make_executor

        with make_executor(request.workers, request.dask_scheduler) as executor:
            return run(executor)
    return run()
