"""The certificate of a homotopy solve: how every path of the start system ended."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass


@dataclass
class Certificate:
    """Path accounting for one system.  ``bezout`` is the number of start solutions (the Bézout
    number for a total-degree start, the generic root count for a parameter homotopy); all counts
    are over that full set (each tracked path counts for its whole orbit under the sign symmetry,
    ``symmetry`` paths), except ``paths_tracked``.  ``complete``: finite_regular + singular +
    diverging = bezout, nothing failed, every regular endpoint distinct and verified.  *Diverging*
    means at infinity or numerically there (|x| > 1e3, see SolveOptions.inf_tol_rate): no real
    solution of the callers' systems (unit vectors, points on circles) can be among them."""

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

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def __getitem__(self, key: str):  # dict-style access
        return getattr(self, key)

