"""The certificate of a homotopy solve: how every path of the start system ended, the path
accounting that decides whether the solve is complete (:meth:`Certificate.of_paths`), and what the
α-certificates of its solutions prove on top of it (``certified_distinct``, ``proof``)."""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass


@dataclass
class Certificate:
    """Path accounting for one system.  ``bezout`` is the number of start solutions (the Bézout
    number for a total-degree start, the generic root count for a parameter homotopy); all counts
    are over that full set (each tracked path counts for its whole orbit under the sign symmetry,
    ``symmetry`` paths), except ``paths_tracked``.  ``complete``: finite_regular + singular +
    diverging = bezout, nothing failed, every regular endpoint distinct and verified.  *Diverging*
    means at infinity or numerically there (|x| > 1e3, see SolveOptions.inf_tol_rate): no real
    solution of the callers' systems (unit vectors, points on circles) can be among them.
    ``certified_distinct``: how many different solutions the α-certificates of the finite regular
    endpoints prove (:func:`~nbody_eq.homotopy.alpha.distinct_count`); ``proof``: what the solve
    proves (:func:`~nbody_eq.homotopy.alpha.proof_of`)."""

    bezout: int
    paths_tracked: int = 0
    finite_regular: int = 0
    singular: int = 0
    diverging: int = 0
    failed: int = 0
    retracked: int = 0
    duplicates: int = 0
    restarts: int = 0
    complete: bool = False
    reason: str = ""
    method: str = ""
    seed: int = 0
    symmetry: int = 1
    certified_distinct: int = 0
    proof: str = "none"

    @classmethod
    def of_paths(cls, *, bezout: int, finite_regular: int, singular: int, diverging: int, failed: int,
                 verified_regular: int, singular_real_points: int, notes: Sequence[str] = (),
                 **fields) -> Certificate:
        """The certificate of a solve from its path counts: complete when finite_regular + singular +
        diverging = bezout, no path failed, nothing is noted against the run (``notes``: path jumping
        left after re-tracking) and the ``verified_regular`` distinct verified solutions (orbits counted
        in full) are as many as the regular paths.  ``singular_real_points``: real points found on the
        singular components (for the reason).  ``fields``: the other counts and the description
        (``paths_tracked``, ``retracked``, ``duplicates``, ``restarts``, ``method``, ``seed``,
        ``symmetry``).

        Examples
        --------
        >>> c = Certificate.of_paths(bezout=4, finite_regular=2, singular=0, diverging=2, failed=0,
        ...                          verified_regular=2, singular_real_points=0)
        >>> c.complete, c.reason
        (True, 'all paths accounted for')
        >>> Certificate.of_paths(bezout=4, finite_regular=2, singular=0, diverging=1, failed=1,
        ...                      verified_regular=2, singular_real_points=0).reason
        '1 paths failed after re-tracking; finite_regular + singular + diverging = 3 != 4 start solutions'
        """
        total = finite_regular + singular + diverging
        reasons = list(notes)
        if failed:
            reasons.append(f"{failed} paths failed after re-tracking")
        if total != bezout:
            reasons.append(f"finite_regular + singular + diverging = {total} != {bezout} start solutions")
        if verified_regular != finite_regular and not reasons:
            reasons.append(f"{verified_regular} distinct verified regular solutions != "
                           f"{finite_regular} paths")
        complete = not reasons
        if singular:
            reasons.append(
                f"{singular} singular endpoints (positive-dimensional components or multiple roots); "
                f"{singular_real_points} real points on them (up to symmetry), not reported as isolated "
                "solutions")
        return cls(bezout=bezout, finite_regular=finite_regular, singular=singular, diverging=diverging,
                   failed=failed, complete=complete,
                   reason="; ".join(reasons) if reasons else "all paths accounted for", **fields)

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def __getitem__(self, key: str):  # dict-style access
        return getattr(self, key)

