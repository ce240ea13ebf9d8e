"""Nondimensionalisation: every solver works on the system expressed in units chosen from its data.

Units (SPEC §3: the equilibrium conditions (2.3-1) are homogeneous in A, and A scales as
mass · length², so the solution set does not depend on them):

- mass unit   = the system's total mass M;
- length unit = the system's :attr:`~nbody_eq.model.system.System.length_scale` (the largest of the
  vectors B_ik and of the bodies' radii of gyration);
- inertia unit = mass unit · length unit².

The dimensionless system has total mass 1 and length scale 1; its A, K, B are O(1) whatever units the
configuration was written in (kg and m, t and km, ...), so every tolerance of the solvers, which are all
relative (:mod:`nbody_eq.tolerances`), means the same on every input.  Attitudes are unit-free: an
equilibrium of the dimensionless system is the same attitude tuple of the original one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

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
    """Mass and length units chosen from the data: total mass and length scale (both finite, > 0)."""
    mass, length = float(system.total_mass), float(system.length_scale)
    if not (math.isfinite(mass) and mass > 0 and math.isfinite(length) and length > 0):
        raise ValueError(f"system '{system.name}' has no finite positive mass/length scale "
                         f"(mass {mass!r}, length {length!r})")
    return Units(mass=mass, length=length)


def nondimensionalise(system: System) -> System:
    """The same system in the units of :func:`units_of`: masses / M, inertias / (M L²), joint points / L.

    Names, topology, joint types and axes are kept; joint springs and dampers are scaled with the
    inertia unit (they are torques per radian).  The result remembers its units
    (``result.units_from_original``) and is its own dimensionless form."""
    from nbody_eq.model.system import Body, Joint, System

    units = units_of(system)
    bodies = [Body(b.name, b.mass / units.mass, np.asarray(b.inertia, float) / units.inertia, b.normal)
              for b in system.bodies]
    joints = [Joint(j.name, j.bodies, tuple(np.asarray(p, float) / units.length for p in j.points), j.type,
                    j.axes, tuple(k / units.inertia for k in j.stiffness),
                    tuple(c / units.inertia for c in j.damping))
              for j in system.joints]
    out = System(system.name, bodies, joints, system.mean_motion)
    out.units_from_original = units
    out.__dict__["dimensionless"] = out  # idempotent: already in its own units
    return out
