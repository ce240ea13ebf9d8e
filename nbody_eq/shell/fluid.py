"""A ball in a fluid-filled shell: buoyancy, the rotating fluid's pressure gradient, added mass.

Per unit ball mass m (volume V, fluid mass m_f = ρ_f V), the steady balance on the ball's centre reads

    c · ω² r_c (centrifugal side)  =  b · g s  (gravity side, homogeneous field),

with b = 1 - ρ_f/ρ_b the buoyant weight (Archimedes) and c the coefficient of the centrifugal term:

* **co-rotating** fluid (turning with the shell as a rigid body, the steady state of a fluid-filled
  rotating shell): its pressure gradient ρ_f (g ẑ - ω² r r̂) pushes the ball up *and inwards*, so
  c = 1 - ρ_f/ρ_b = b and ω does not depend on the densities at all.  A ball lighter than the fluid
  (b < 0) is pushed up and towards the axis, on a turned-over shell as well: it rises to the axis and
  no orbit exists at r > 0.
* **still** fluid (the ball circles through fluid at rest, e.g. in a resting shell): only the
  hydrostatic part acts on the weight, and the fluid dragged along adds inertia:
  c = 1 + C_a ρ_f/ρ_b with C_a = 1/2 for a sphere (ideal fluid, far from walls).  Drag is not in the
  balance: a ball in still fluid loses speed unless driven.  A lighter ball circles on a turned-over
  shell (b < 0).
* the seed (ch. 1, generalisation b) uses c = 1: g -> g (1 - ρ_f/ρ_b).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nbody_eq.shell.constants import ADDED_MASS_SPHERE
from nbody_eq.shell.errors import ShellError

FLUID_KINDS = ("co-rotating", "still")


@dataclass(frozen=True)
class Fluid:
    """The fluid filling the shell: density, the ball's density (kg/m³) and how the fluid moves."""

    density: float
    ball_density: float
    kind: str = "co-rotating"

    @property
    def ratio(self) -> float:
        """ρ_f / ρ_b."""
        return self.density / self.ball_density

    @property
    def buoyancy(self) -> float:
        """b = 1 - ρ_f/ρ_b: the ball's weight less the displaced fluid's, per unit ball weight."""
        return 1.0 - self.ratio

    def centrifugal(self, theory: str) -> float:
        """c: the coefficient of m ω² r_c in the balance (see the module docstring).

        Parameters
        ----------
        theory : str
            "schroeer" (the seed's balance) or "physics".

        Returns
        -------
        float
            c.
        """
        if theory == "schroeer":
            return 1.0
        if self.kind == "co-rotating":
            return self.buoyancy
        return 1.0 + ADDED_MASS_SPHERE * self.ratio

    def describe(self) -> dict:
        """The fluid for the output document.

        Returns
        -------
        dict
            Its kind and densities.
        """
        return {"kind": self.kind, "density": self.density, "ball_density": self.ball_density}


def make_fluid(fluid_density: float | None, ball_density: float | None, kind: str | None,
               default_kind: str = "co-rotating") -> Fluid | None:
    """The fluid from the command-line choices; refuses half-given data.

    Parameters
    ----------
    fluid_density, ball_density : float or None
        kg/m³.
    kind : str or None
        "co-rotating" or "still".
    default_kind : str
        The kind when densities are given without one.

    Returns
    -------
    Fluid or None
        The fluid, or None (no fluid).
    """
    if fluid_density is None and ball_density is None:
        if kind is not None:
            raise ShellError(f"--fluid {kind} needs --fluid-density and --ball-density")
        return None
    if fluid_density is None or ball_density is None:
        raise ShellError("give both --fluid-density and --ball-density (or neither)")
    if not (math.isfinite(ball_density) and ball_density > 0 and math.isfinite(fluid_density)
            and fluid_density >= 0):
        raise ShellError("densities must be positive (the fluid density may be 0 for vacuum)")
    kind = kind or default_kind
    if kind not in FLUID_KINDS:
        raise ShellError(f"--fluid must be one of {', '.join(FLUID_KINDS)}, got {kind!r}")
    if fluid_density == ball_density:
        raise ShellError(f"the ball is as dense as the fluid ({ball_density:g} kg/m³): no net weight, "
                         "it floats wherever it is put")
    return Fluid(float(fluid_density), float(ball_density), kind)


def check_orbit_possible(fluid: Fluid | None, theory: str) -> None:
    """Refuse the co-rotating fluid with a ball lighter than it: it rises to the axis.

    Parameters
    ----------
    fluid : Fluid or None
        The fluid.
    theory : str
        "schroeer" (the seed's balance) or "physics".

    Raises
    ------
    ShellError
        When no orbit is possible.
    """
    if fluid is None or theory == "schroeer" or fluid.kind != "co-rotating" or fluid.buoyancy > 0:
        return
    raise ShellError(f"the ball ({fluid.ball_density:g} kg/m³) is lighter than the fluid "
                     f"({fluid.density:g} kg/m³): in a co-rotating fluid it rises to the axis, "
                     "so there is no orbit at r > 0 (a turned-over shell does not help)")
