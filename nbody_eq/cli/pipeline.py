"""The one pipeline every command that needs equilibria goes through: load the file, then solve it or
read a saved result of it (``--from``)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from nbody_eq.cli.batch import load
from nbody_eq.equilibria.enumerate import SolveResult, solve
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


def equilibria_of(path: str, request: SolveRequest,
                  progress: Callable[[str], None] | None = None) -> tuple[System, SolveResult]:
    """The system in ``path`` and its equilibria (solved, or read from ``request.saved``)."""
    system = load(path, request.stdin)
    if request.saved:
        from nbody_eq.render.documents import read_saved

        result = read_saved(request.saved, system)
        if request.families:
            result = result.filtered(families=request.families)
        return system, result
    return system, solve(system, families=request.families or None, seed=request.seed,
                         stability=request.stability, spatial=request.spatial, skip=request.skip,
                         max_equilibria=request.max_equilibria, progress=progress)
