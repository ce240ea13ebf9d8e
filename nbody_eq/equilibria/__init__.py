"""Equilibrium families (SPEC §3).  Each enumerator returns a :class:`FamilyResult`: candidate
attitude tuples with their branch labels, continua, diagnostics, and whether it is complete."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

FAMILIES = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "spatial")


@dataclass
class FamilyResult:
    """What one family enumerator found."""

    family: str
    rotations: np.ndarray  # (m, n, 3, 3)
    branches: list[str]  # one label per tuple
    continua: list[dict] = field(default_factory=list)
    diagnostics: list[str] = field(default_factory=list)
    complete: bool = True
    summary: list[dict] = field(default_factory=list)  # per branch: label, count, method, certificate
    notes: list[str] = field(default_factory=list)  # information, not problems: why a family is impossible

    @classmethod
    def empty(cls, family: str, n: int, **kwargs) -> FamilyResult:
        return cls(family, np.zeros((0, n, 3, 3)), [], **kwargs)
