"""The certificate of a homotopy solve: how every path of the start system ended."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass


@dataclass
class Certificate:
    """Path accounting for one system.  All counts are over the *full* set of 4^n paths (each
    tracked path counts for itself and its sigma-mirror), except ``paths_tracked``."""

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

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)

    def __getitem__(self, key: str):  # dict-style access
        return getattr(self, key)

