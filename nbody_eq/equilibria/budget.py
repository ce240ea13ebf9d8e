"""Limits of an enumeration, checked from counts before anything is built.

Every family enumerator counts what it would build — branches (product of per-body placement counts),
special-class tuples (from the solved linear systems, before they are expanded by cosine signs),
homotopy paths, collinear fold patterns and tuples (from per-body candidate counts), the spatial
family's generic root count (no member of its family has more isolated solutions) — and asks a
:class:`Budget` before building.  A request over the limit is refused with a diagnostic and the family
is reported incomplete (exit 1), instead of the process being killed by the memory it would need.

The budget of a solve is the smaller of

- ``max_equilibria`` (default :data:`MAX_EQUILIBRIA`): attitude tuples, i.e. equilibria before classes
  of dynamical equivalence are merged (classes <= tuples), over all families together;
- the tuples that fit :func:`memory_limit` at :func:`bytes_per_tuple` for this many bodies.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

MAX_EQUILIBRIA = 50_000
"""Default of ``solve_system(max_equilibria=...)``: attitude tuples over all families.  Measured on the
2-core, 24 GB reference machine, with verdicts and JSON output: ~1.8 ms and ~36 kB (peak) per class at
11 and 14 bodies, so a run at the limit takes a few minutes and ~2 GB; raise it explicitly for bigger
runs (the memory bound below still applies)."""

MAX_BRANCHES = 4096
"""Planar branches per family (product of the bodies' placement counts), counted before any is built."""

MAX_SPECIAL_BODIES = 11
"""Special class: 2^n linear systems with up to 3^n right-hand sides per branch."""

MAX_SPECIAL_SUBSETS = 1 << 16
"""Special class: linear systems solved over all special branches of a family, Σ 2^n (~0.3 ms each:
~20 s at the limit); counted from the branches before any is solved."""

MAX_HOMOTOPY_BODIES = 8
"""General planar branches: 4^n / 2 paths each."""

MAX_HOMOTOPY_PATHS = 1 << 19
"""Homotopy paths over all general branches of a family (about 2 ms per path: ~20 minutes)."""

MAX_FOLD_PATTERNS = 1 << 14
"""Collinear fold patterns 2^(k−1) (k bodies with a line), each an eigen-decomposition per body."""

MEMORY_FRACTION = 0.5
"""Share of the machine's memory (or of the process's address-space limit) a solve may plan for."""


def memory_limit() -> int:
    """Bytes a solve may plan for: MEMORY_FRACTION of the smaller of physical memory and the process's
    RLIMIT_AS / RLIMIT_DATA.

    Returns
    -------
    int
        Bytes.
    """
    limits = []
    try:
        limits.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    try:
        import resource

        for which in (resource.RLIMIT_AS, resource.RLIMIT_DATA):
            soft, _ = resource.getrlimit(which)
            if soft not in (resource.RLIM_INFINITY, -1) and soft > 0:
                limits.append(soft)
    except (ImportError, ValueError, OSError):
        pass
    return int(MEMORY_FRACTION * min(limits)) if limits else 8 << 30


def bytes_per_tuple(n: int, stability: bool = True) -> int:
    """Planned peak bytes per attitude tuple of an n-body system: the rotations (72 n bytes) with their
    copies and the per-tuple checks (~600 n), and, per class, the verdict and its JSON (~5 kB per body,
    measured) — counted per tuple, as classes <= tuples.

    Parameters
    ----------
    n : int
        Number of bodies.
    stability : bool
        Whether verdicts are attached.

    Returns
    -------
    int
        Bytes.
    """
    return 600 * n + (5000 * n if stability else 1000 * n)


@dataclass
class Budget:
    """What one solve may still build, in attitude tuples."""

    limit: int
    reason: str
    used: int = 0

    @classmethod
    def for_system(cls, n: int, max_equilibria: int | None = None, stability: bool = True) -> Budget:
        """The budget of an n-body solve: ``max_equilibria`` or what fits the memory, the smaller.

        Parameters
        ----------
        n : int
            Number of bodies.
        max_equilibria : int, optional
            The user's cap (default MAX_EQUILIBRIA).
        stability : bool
            Whether verdicts are attached.

        Returns
        -------
        Budget
            The budget.
        """
        requested = MAX_EQUILIBRIA if max_equilibria is None else int(max_equilibria)
        if requested < 0:
            raise ValueError(f"max_equilibria must be >= 0; got {requested}")
        memory = memory_limit()
        fits = memory // bytes_per_tuple(n, stability)
        if fits < requested:
            return cls(int(fits), f"the memory a solve may plan for ({memory / 2**30:.1f} GiB at "
                                  f"~{bytes_per_tuple(n, stability)} bytes per tuple for {n} bodies)")
        return cls(requested, f"max_equilibria = {requested}")

    @property
    def remaining(self) -> int:
        return max(self.limit - self.used, 0)

    def admit(self, count: int) -> bool:
        """Reserve ``count`` tuples if they fit.

        Parameters
        ----------
        count : int
            Tuples asked for.

        Returns
        -------
        bool
            True when reserved; False (nothing reserved) if not.
        """
        if count > self.remaining:
            return False
        self.used += int(count)
        return True

    def release(self, count: int) -> None:
        """Give back tuples that were reserved but are not kept.

        Parameters
        ----------
        count : int
            Tuples given back.
        """
        self.used = max(self.used - int(count), 0)

    def refusal(self, what: str, count: int | str) -> str:
        """The diagnostic for a refused request.

        Parameters
        ----------
        what : str
            What asked (a family and branch).
        count : int or str
            How many tuples it needed.

        Returns
        -------
        str
            One sentence: the count, what is left of the limit, and the limit's reason.
        """
        return (f"{what}: not enumerated: {count} attitude tuples (counted before building) exceed the "
                f"{self.remaining} left of the limit of {self.limit} ({self.reason})")
