"""Equilibrium families (docs/physics.md §3) and what their enumerators hand to the pipeline.

Each enumerator (:mod:`single_body`, :mod:`planar`, :mod:`collinear`, :mod:`spatial`) returns a
:class:`FamilyResult`: candidate attitude tuples with their branch labels, continua, diagnostics, and
whether it is complete.  :mod:`enumerate` verifies them, merges classes of dynamical equivalence
(:mod:`equivalence`), numbers them canonically and attaches verdicts.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

import numpy as np

from nbody_eq.homotopy.alpha import PointCertificates


class Family(StrEnum):
    """The families of equilibria, in their canonical order (the order of equilibrium ids)."""

    SINGLE_BODY = "single-body"
    PLANAR_X1X2 = "planar-x1x2"  # the local horizontal plane (3.3)
    PLANAR_X1X3 = "planar-x1x3"  # the orbit plane (3.4)
    PLANAR_X2X3 = "planar-x2x3"  # the cross-track plane (3.5)
    COLLINEAR = "collinear"  # all CMs and joint points on one line (3.7)
    SPATIAL = "spatial"  # fully three-dimensional: none of the above

    def __str__(self) -> str:
        return self.value


FAMILIES = tuple(f.value for f in Family)
GEOMETRIC_FAMILIES = FAMILIES[:5]  # those defined by a geometric condition; spatial = none of them


@dataclass(frozen=True)
class FamilyResult:
    """What one family enumerator found (internal to the pipeline); immutable once built."""

    family: str
    rotations: np.ndarray  # (m, n, 3, 3)
    branches: list[str]  # one label per tuple
    continua: list[dict] = field(default_factory=list)
    diagnostics: list[str] = field(default_factory=list)
    complete: bool = True
    summary: list[dict] = field(default_factory=list)  # per branch: label, count, method, certificate
    notes: list[str] = field(default_factory=list)  # information, not problems: why a family is impossible
    unsearched: str | None = None  # why the family was not searched at all (a limit), for its scope
    certificates: PointCertificates | None = None  # per tuple (homotopy/alpha.py); None: none certified

    @classmethod
    def empty(cls, family: str, n: int, **kwargs) -> FamilyResult:
        return cls(family, np.zeros((0, n, 3, 3)), [], **kwargs)

    def tuple_certificates(self) -> PointCertificates:
        """The certificate of every tuple (method "none" where the enumerator gave none)."""
        m = len(self.branches)
        return self.certificates if self.certificates is not None else PointCertificates.none(m)
