"""The units of a dimensionless system (:mod:`nbody_eq.model.scaling`): mass and length chosen from the
data.  Depends on nothing else in the package, so that the system and its factories can both use it."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from nbody_eq.model.system import System


@dataclass(frozen=True)
class Units:
    """The units of a dimensionless system, in the units of the configuration it came from."""

    mass: float
    length: float

    @property
    def inertia(self) -> float:
        """Unit of moments of inertia and of A, K: mass · length²."""
        return self.mass * self.length**2


def units_of(system: System) -> Units:
    """Mass and length units chosen from the data.

    Parameters
    ----------
    system : System
        Any system (its ``total_mass`` and ``length_scale`` are read).

    Returns
    -------
    Units
        Total mass and length scale.

    Raises
    ------
    ValueError
        When either is not finite and positive.
    """
    mass, length = float(system.total_mass), float(system.length_scale)
    if not (math.isfinite(mass) and mass > 0 and math.isfinite(length) and length > 0):
        raise ValueError(f"system '{system.name}' has no finite positive mass/length scale "
                         f"(mass {mass!r}, length {length!r})")
    return Units(mass=mass, length=length)
