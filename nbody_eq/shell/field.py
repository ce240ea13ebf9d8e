"""Gravity acting on the ball: homogeneous, or a planet under a "macro" shell (seed ch. 4-5).

For a planet the shell's axis stands vertically on the planet's surface, h is measured from that
surface and the planet neither rotates nor moves (ch. 4.1).  :meth:`Field.at` gives the local gravity
and the slope s_r of the surface measured against the local horizontal at a point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nbody_eq.shell.constants import G_NEWTON, G_STANDARD, PLANETS
from nbody_eq.shell.errors import ShellError


@dataclass(frozen=True)
class Field:
    """Homogeneous gravity ``g`` (m/s²), or a planet of radius ``planet_radius`` (m) and mass
    ``planet_mass`` (kg)."""

    g: float = G_STANDARD
    planet_radius: float | None = None
    planet_mass: float | None = None
    planet: str | None = None  # the planet's name, when chosen by name

    @property
    def is_planet(self) -> bool:
        return self.planet_radius is not None

    def at(self, x: float, z: float, s: float) -> tuple[float, float]:
        """Gravity at a point of the shell.

        Parameters
        ----------
        x : float
            Distance from the axis (m).
        z : float
            Height above the shell's bottom (m).
        s : float
            The surface's slope there.

        Returns
        -------
        tuple of float
            (g, s_r): the magnitude of gravity there and the surface's slope against it.
        """
        if not self.is_planet:
            return self.g, s
        H = z + self.planet_radius
        g = G_NEWTON * self.planet_mass / (H * H + x * x)  # ch. 4.1
        return g, (x + s * H) / (H - s * x)  # s_r = tan(atan s + atan(x/H)), ch. 4.1

    def describe(self) -> dict:
        """The field for the output document.

        Returns
        -------
        dict
            Its kind and parameters.
        """
        if not self.is_planet:
            return {"g": self.g}
        return {"planet": self.planet, "planet_radius": self.planet_radius, "planet_mass": self.planet_mass}


def make_field(g: float = G_STANDARD, planet: str | None = None, planet_radius: float | None = None,
               planet_mass: float | None = None, g_given: bool = False) -> Field:
    """The field from the command-line choices.

    Parameters
    ----------
    g : float
        A homogeneous field's acceleration (m/s²).
    planet : str, optional
        A planet by name (PLANETS).
    planet_radius, planet_mass : float, optional
        A planet by its data (m, kg).
    g_given : bool
        Whether g was set explicitly.

    Returns
    -------
    Field
        The homogeneous or the planet's field.
    """
    custom = planet_radius is not None or planet_mass is not None
    if planet is None and not custom:
        if not (math.isfinite(g) and g > 0):
            raise ShellError(f"--g must be positive, got {g:g}")
        return Field(g=g)
    if g_given:
        raise ShellError("--gravity does not apply on a planet: gravity follows from its radius and mass")
    if planet is not None and custom:
        raise ShellError("give --planet or --planet-radius with --planet-mass, not both")
    if custom:
        if planet_radius is None or planet_mass is None:
            raise ShellError("a custom planet needs both --planet-radius and --planet-mass")
        return Field(planet_radius=planet_radius, planet_mass=planet_mass)
    if planet not in PLANETS:
        raise ShellError(f"unknown planet {planet!r}; choose one of {', '.join(sorted(PLANETS))}")
    radius, mass = PLANETS[planet]
    return Field(planet_radius=radius, planet_mass=mass, planet=planet)


def macro_sphere(gamma: float, shell_radius: float, planet_radius: float, planet_mass: float,
                 delta: float = 1.0, mu: float = 0.0) -> dict[str, float]:
    """Closed forms of the macro sphere at an elevation, point ball: g (4.1), tilt alpha (4.2), v (4.3),
    omega (4.4), v_max (5.7), v_min (5.8).  The sphere touches the planet at its bottom.

    Parameters
    ----------
    gamma : float
        Elevation (rad).
    shell_radius, planet_radius : float
        Radii (m).
    planet_mass : float
        kg.
    delta : float
        The ball's δ.
    mu : float
        The friction coefficient.

    Returns
    -------
    dict
        The quantities above, SI units.
    """
    RK, A = shell_radius, planet_radius + shell_radius
    d2 = A * A + RK * RK - 2 * RK * A * math.cos(gamma)
    g = G_NEWTON * planet_mass / d2  # (4.1)
    alpha = math.acos((A * math.cos(gamma) - RK) / math.sqrt(d2))  # (4.2)
    v = math.sqrt(g * RK * math.sin(alpha) * math.tan(gamma))  # (4.3)
    w = math.sqrt(g * math.sin(alpha) / (RK * math.sin(gamma) * math.cos(gamma)))  # (4.4)
    den = delta / math.tan(gamma) - mu
    vmax = math.sqrt(g * RK * (math.cos(alpha) * mu + math.sin(alpha) * delta) / den) if den > 0 else math.inf
    vmin2 = g * RK * (math.sin(alpha) * delta - math.cos(alpha) * mu) / (mu + delta / math.tan(gamma))
    return {"g": g, "alpha": alpha, "v": v, "omega": w, "v_max": vmax, "v_min": math.sqrt(max(vmin2, 0.0))}
