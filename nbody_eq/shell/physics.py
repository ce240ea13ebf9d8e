"""One orbit of a ball in a shell of revolution: the model choices and the row of numbers at a radius.

The question (:class:`Setup`) is a surface, a gravity field, a ball (radius, or a point), a fluid,
the *theory* and the *motion*:

* ``theory="physics"`` (default): the ball's centre circles at r_c = r - a s/sqrt(1+s²) (1.2) and every
  force on the ball acts through it or at the contact point, so the centre's balance sets the rate:
  ω² r_c = g_eff s -- the centre and the contact point turn about the axis at the same ω.  Friction
  holds with δ = 1 (:mod:`nbody_eq.shell.friction`), fluids as in :mod:`nbody_eq.shell.fluid`.
* ``theory="schroeer"``: the seed as written -- ω = sqrt(g s / r) at the contact radius ("die
  Winkelgeschwindigkeit bleibt dieselbe", §1.4-1.7), v_m = r_m ω, δ = 5/7 for a rolling ball (ch. 2),
  g -> g (1 - ρ_f/ρ_b) in a fluid.
* ``motion="carried"`` (default): the ball is at rest relative to the rotating shell (the seed's
  setting); friction widens the one rate into a band.  ``motion="rolling"``: the ball rolls without
  slipping around a shell at rest (:mod:`nbody_eq.shell.rolling`); it has one speed, and friction
  only decides whether it can roll (μ_H) and how fast it slows down (μ').

Every row is computed from one centripetal acceleration a = ω² r_rate of the ball's centre: the
frictionless one (:func:`free_accel`), or the edges of the friction band (:func:`band_limits`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from dataclasses import field as dc_field
from functools import cached_property
from typing import Any, NamedTuple

from nbody_eq.shell.constants import INERTIA_HOLLOW, INERTIA_SOLID
from nbody_eq.shell.errors import ShellError
from nbody_eq.shell.field import Field
from nbody_eq.shell.fluid import Fluid, check_orbit_possible
from nbody_eq.shell.friction import Friction, band_accel, slope_limits
from nbody_eq.shell.rolling import RollingContact, deceleration, friction_needed
from nbody_eq.shell.roots import roots
from nbody_eq.shell.surfaces import EVERY, Cone, Sphere, Surface

THEORIES = ("physics", "schroeer")
MOTIONS = ("carried", "rolling")


@dataclass(frozen=True)
class Setup:
    """Everything that fixes the answer except the radius and the friction regime."""

    surface: Surface
    field: Field = dc_field(default_factory=Field)
    ball_radius: float | None = None
    fluid: Fluid | None = None
    theory: str = "physics"
    motion: str = "carried"
    inertia_ratio: float = INERTIA_SOLID  # J/(m a²): rolling (physics), δ = 1/(1+k) (schroeer)
    contact: RollingContact = dc_field(default_factory=RollingContact)  # friction data of a rolling ball

    def __post_init__(self) -> None:
        if self.theory not in THEORIES:
            raise ShellError(f"--model must be one of {', '.join(THEORIES)}, got {self.theory!r}")
        if self.motion not in MOTIONS:
            raise ShellError(f"--motion must be one of {', '.join(MOTIONS)}, got {self.motion!r}")
        a = self.ball_radius
        if a is not None and not (math.isfinite(a) and a > 0):
            raise ShellError(f"--ball-radius must be positive, got {a:g}")
        if a is not None and isinstance(self.surface, Sphere) and a >= self.surface.radius:
            raise ShellError("--ball-radius must be smaller than --shell-radius")
        if not (0 < self.inertia_ratio <= INERTIA_HOLLOW):
            raise ShellError(f"--inertia-ratio J/(m a²) must lie in (0, 2/3] (2/5 solid, 2/3 thin shell), "
                             f"got {self.inertia_ratio:g}")
        if self.motion == "rolling":
            if self.theory == "schroeer":
                raise ShellError("--motion rolling is not in Schröer's document (its rolling model is the "
                                 "5/7 friction band of a carried ball); use --model physics")
            if self.fluid is not None and self.fluid.kind == "co-rotating":
                raise ShellError("a ball rolls around a resting shell, whose fluid is at rest: "
                                 "use --fluid still with --motion rolling")
        check_orbit_possible(self.fluid, self.theory)

    # --- the coefficients of the balance c ω² r_c (+ rolling k ω² r_c) = b g s ---------------------
    @cached_property
    def buoyancy(self) -> float:
        """b = 1 - ρ_f/ρ_b (1 without fluid); negative: the shell must be turned over."""
        return 1.0 if self.fluid is None else self.fluid.buoyancy

    @cached_property
    def centrifugal(self) -> float:
        """c, the coefficient of m ω² r_c (1 without fluid)."""
        return 1.0 if self.fluid is None else self.fluid.centrifugal(self.theory)

    @cached_property
    def rolling_inertia(self) -> float:
        """k in the balance: the rolling ball's spin inertia (0 for a carried ball)."""
        return self.inertia_ratio if self.motion == "rolling" else 0.0

    @cached_property
    def kappa(self) -> float:
        """g_eff / g of the orbit: b / (c + k)."""
        return self.buoyancy / (self.centrifugal + self.rolling_inertia)

    @cached_property
    def turned_over(self) -> bool:
        return self.kappa < 0

    @cached_property
    def rate_at_centre(self) -> bool:
        """True: ω = sqrt(a / r_c) (physics); False: ω = sqrt(a / r) at the contact radius (seed §1.4-1.7)."""
        return self.theory == "physics"


class Point(NamedTuple):
    """The geometry at contact radius r: height, slope, centre (r_c, z_c), local gravity g and the
    slope s_r against it (where gravity acts: the centre in physics, the contact point in the seed)."""

    r: float
    h: float
    s: float
    r_c: float
    z_c: float
    g: float
    s_r: float


def locate(setup: Setup, r: float) -> Point:
    """The orbit at one contact radius.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    r : float
        Contact radius (m).

    Returns
    -------
    Point
        The point.

    Raises
    ------
    ShellError
        One line: why there is no orbit there.
    """
    surface, a = setup.surface, setup.ball_radius
    if not surface.contains(r):
        raise ShellError(f"r = {r:g} m is outside the {surface.name} (need {surface.describe_range()})")
    h, s = float(surface.h(r)), float(surface.s(r))
    for what, value in (("height h(r)", h), ("slope h'(r)", s)):
        if not math.isfinite(value):
            raise ShellError(f"the {surface.name}'s {what} is not finite at r = {r:g} m (beyond the "
                             "floating-point range)")
    if s <= 0:
        raise ShellError(f"slope h'(r) = {s:g} <= 0 at r = {r:g} m: no orbit, the ball rolls back")
    r_c, z_c = r, h
    if a is not None:
        root = math.hypot(1.0, s)
        r_c, z_c = r - a * s / root, h + a / root  # (1.2)
        s2 = float(surface.s2(r))
        if not math.isfinite(s2):
            raise ShellError(f"the {surface.name}'s curvature h''(r) is not finite at r = {r:g} m (beyond "
                             "the floating-point range)")
        kappa_m = s2 / root / root / root  # curvature of the meridian (root**3 could overflow)
        if a * kappa_m >= 1:
            raise ShellError(f"at r = {r:g} m the meridian curves tighter (radius {1 / kappa_m:.4g} m) than "
                             f"the ball ({a:g} m): it cannot touch at one point")
        if r_c <= 0:
            raise ShellError(f"a ball of radius {a:g} m cannot touch the shell at r = {r:g} m "
                             f"(its centre would cross the axis)")
    x, z = (r_c, z_c) if setup.rate_at_centre else (r, h)
    g, s_r = setup.field.at(x, z, s)
    if setup.field.is_planet and not (s_r > 0 and setup.field.planet_radius + z - s * x > 0):
        raise ShellError(f"at r = {r:g} m the shell does not rise against local gravity (s_r <= 0): no orbit")
    return Point(r, h, s, r_c, z_c, g, s_r)


def centripetal(s: float, g: float, s_r: float) -> float:
    """v²/r of the frictionless point ball: g s_r sqrt((1+s²)/(1+s_r²)) (ch. 4.1); g s when homogeneous
    (1.2).

    Parameters
    ----------
    s : float
        The slope at the contact point.
    g : float
        The field's acceleration (m/s²).
    s_r : float
        The field's slope (equal to ``s`` in a homogeneous field).

    Returns
    -------
    float
        v²/r (m/s²).
    """
    if s_r == s:
        return g * s
    return g * s_r * math.sqrt((1 + s * s) / (1 + s_r * s_r))


def free_accel(setup: Setup, p: Point) -> float:
    """ω² r_rate of the ball without friction (carried) or rolling without slipping (rolling).

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    p : Point
        The orbit at one contact radius (:func:`locate`).

    Returns
    -------
    float
        m/s².
    """
    return abs(setup.kappa) * centripetal(p.s, p.g, p.s_r)


def band_limits(setup: Setup, p: Point, friction: Friction) -> tuple[float, float]:
    """The centripetal accelerations friction can hold (carried ball).

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    p : Point
        The orbit at one contact radius (:func:`locate`).
    friction : Friction
        The friction regime.

    Returns
    -------
    tuple of float
        (a_min, a_max) of ω² r_rate (m/s²); a_max = inf where unbounded.
    """
    g_band = p.g * abs(setup.buoyancy / setup.centrifugal)
    return band_accel(g_band, p.s, p.s_r, friction.delta, friction.mu)


def rate_radius(setup: Setup, p: Point) -> float:
    """The radius the rate is measured at: the ball's centre's or the contact point's.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    p : Point
        The orbit at one contact radius (:func:`locate`).

    Returns
    -------
    float
        m.
    """
    return p.r_c if setup.rate_at_centre else p.r


def omega_of(setup: Setup, p: Point, accel: float) -> float:
    """The ball's rate about the axis for a centripetal acceleration.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    p : Point
        The orbit at one contact radius (:func:`locate`).
    accel : float
        ω² r_rate (m/s²).

    Returns
    -------
    float
        ω (rad/s).
    """
    return math.sqrt(accel / rate_radius(setup, p)) if math.isfinite(accel) else math.inf


def quantity(setup: Setup, r: float, kind: str, friction: Friction | None = None,
             edge: str | None = None) -> float:
    """The ball's ω or centre speed v = ω r_c at contact radius r: frictionless or at a band edge.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    r : float
        Contact radius (m).
    kind : str
        'omega' (the ball's rate) or 'v' (its centre's speed).
    friction : Friction, optional
        The friction regime (for a band edge).
    edge : str, optional
        None (frictionless), 'min' or 'max'.

    Returns
    -------
    float
        rad/s or m/s.
    """
    p = locate(setup, r)
    if edge is None:
        w = omega_of(setup, p, free_accel(setup, p))
    else:
        lo, hi = band_limits(setup, p, friction)
        w = omega_of(setup, p, hi if edge == "max" else lo)
    return w if kind == "omega" else w * p.r_c


def _nullable(x: float) -> float | None:
    return x if math.isfinite(x) else None


def orbit(setup: Setup, r: float, friction: Friction | None = None, omega: float | None = None,
          edge: str | None = None) -> dict[str, Any]:
    """One row for the ball touching the shell at contact radius r.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    r : float
        Contact radius (m).
    friction : Friction, optional
        The friction regime.
    omega : float, optional
        Replaces the frictionless rate (an inversion's target on a band edge).
    edge : str, optional
        The band edge ``omega`` equals.

    Returns
    -------
    dict
        Keys in docs/shell.md; angles in degrees, None where unbounded or absent.
    """
    p = locate(setup, r)
    surface = setup.surface
    row: dict[str, Any] = {"r": r}
    if isinstance(surface, Sphere):
        row["elevation"] = surface.elevation(r)
    row.update(h=p.h, slope=p.s)
    if setup.field.is_planet:
        row["s_r"] = p.s_r
    if setup.ball_radius is not None:
        row["r_m"] = p.r_c
    a_free = free_accel(setup, p)
    w = omega_of(setup, p, a_free) if omega is None else omega
    row.update(omega=w, rpm=w * 30 / math.pi, period=2 * math.pi / w, v=w * p.r_c)
    if setup.ball_radius is not None:
        row["v_contact"] = w * p.r
    row["g_eff"] = p.g * abs(setup.kappa)
    if setup.fluid is not None:
        row["turned_over"] = setup.turned_over
    if setup.motion == "rolling":
        _rolling_columns(setup, p, a_free, row)
    elif friction is not None:
        _band_columns(setup, p, friction, row)
    if edge is not None:
        row["edge"] = edge
    return row


def _rolling_columns(setup: Setup, p: Point, a_free: float, row: dict[str, Any]) -> None:
    mu_roll = setup.contact.mu_roll
    need, normal = friction_needed(a_free, p.g, p.s, p.s_r, setup.buoyancy, setup.centrifugal,
                                   setup.inertia_ratio, mu_roll)
    row["mu_needed"] = need
    if setup.contact.mu_static is not None:
        row["slips"] = need > setup.contact.mu_static
    if mu_roll:
        row["decel"] = deceleration(normal, setup.centrifugal, setup.inertia_ratio, mu_roll)


def _band_columns(setup: Setup, p: Point, friction: Friction, row: dict[str, Any]) -> None:
    a_min, a_max = band_limits(setup, p, friction)
    w_min, w_max = omega_of(setup, p, a_min), omega_of(setup, p, a_max)
    row.update(mode=friction.mode, mu=friction.mu)
    if setup.theory == "schroeer":
        row["delta"] = friction.delta
    row.update(omega_min=w_min, omega_max=_nullable(w_max), v_min=w_min * p.r_c,
               v_max=_nullable(w_max * p.r_c))
    x, z = (p.r_c, p.z_c) if setup.rate_at_centre else (p.r, p.h)
    s_min, s_max = slope_limits(friction, x, z, setup.field.planet_radius)
    row.update(s_min=s_min, s_max=_nullable(s_max))
    surface = setup.surface
    if isinstance(surface, Cone):
        lo, hi = surface.angle_limits(friction.delta, friction.mu)
        row.update(alpha_min=None if lo is None else math.degrees(lo),
                   alpha_max=None if hi is None else math.degrees(hi))
        return
    r_min, r_max = limit_radii(setup, friction)
    row.update(r_min=r_min, r_max=r_max)
    if isinstance(surface, Sphere):
        row.update(elevation_min=None if r_min is None else surface.elevation(r_min),
                   elevation_max=None if r_max is None else surface.elevation(r_max))


@functools.lru_cache(maxsize=64)
def limit_radii(setup: Setup, friction: Friction) -> tuple[float | None, float | None]:
    """The smallest contact radius where v_min reaches 0 (s_r = μ/δ) and where v_max becomes unbounded
    (s = δ/μ).

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    friction : Friction
        The friction regime.

    Returns
    -------
    tuple of float or None
        (r_min, r_max); None when the slope never reaches the limit ("no limit").
    """
    d, mu = friction.delta, friction.mu
    if mu == 0:
        return None, None
    surface = setup.surface
    if setup.field.is_planet:
        def sr_fun(r: float) -> float:
            return locate(setup, r).s_r / (mu / d) - 1
        found = roots(sr_fun, surface, 0.0)
        r_min = None if found is EVERY or not found else min(found)
    else:
        r_min = _first_slope_root(surface, mu / d)
    return r_min, _first_slope_root(surface, d / mu)


def _first_slope_root(surface: Surface, target: float) -> float | None:
    closed = surface.r_of_slope(target)
    if closed is not None:
        found = [r for r in closed if surface.contains(r)]
    else:
        found = roots(lambda r: float(surface.s(r)) / target - 1, surface, 0.0)
        found = [] if found is EVERY else found
    return min(found) if found else None
