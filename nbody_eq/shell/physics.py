"""Speeds of a ball circling inside a rotating shell of revolution (Schröer 2013; SPEC §5).

A shell of revolution is described by its inner profile h(r) (height above the lowest point,
r the distance from the axis) and the slope s = h'(r).  Everything follows from one balance of
forces along the surface tangent in the meridian plane; the special surfaces only supply h, s
and, where the seed derives them, closed-form inversions.  Equation numbers refer to the seed
``001_8648675f9dd47843.txt``.

Layers, all pure (no I/O, no click):

* :class:`Surface` and its subclasses -- h, s, h'' (complex-safe), the open interval of valid r,
  optional closed forms: radius from slope / speed / angular velocity / friction-band edge.
* :class:`Field` -- local gravity and tilt s_r: homogeneous (s_r = s) or a planet (ch. 4-5),
  with the buoyancy factor of a fluid medium.
* :class:`Friction` and :func:`decide_friction` -- rolling/sliding decision, delta and mu (ch. 2).
* :func:`orbit` -- one output row for one radius; :func:`invert` -- radii for a speed or rate;
  :func:`limit_radii` -- where the friction band opens up (v_min = 0) or becomes unbounded.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

G_STANDARD = 9.80665  # m/s^2
G_NEWTON = 6.67430e-11  # m^3 kg^-1 s^-2 (CODATA 2018)
DELTA_ROLLING = 5.0 / 7.0  # b = g sin(alpha) / (1 + J/(m R^2)), J = 2/5 m R^2  (2.1), (2.2)
SCHEMA = "nbody-eq/shell/1"

#: mean radius (m) and mass (kg)
PLANETS: dict[str, tuple[float, float]] = {
    "earth": (6.371e6, 5.9722e24),
    "moon": (1.7374e6, 7.342e22),
    "mars": (3.3895e6, 6.4171e23),
}


class ShellError(ValueError):
    """Bad input or a question without an answer; the message is one line meant for the user."""


class _Every:
    """Sentinel: every radius of the surface solves the inversion (the paraboloid's omega)."""

    def __repr__(self) -> str:
        return "EVERY"


EVERY = _Every()

Radii = list[float]


# --------------------------------------------------------------------------------------------
# Surfaces
# --------------------------------------------------------------------------------------------


class Surface:
    """A shell of revolution: profile h(r), slope s(r) = h'(r), valid r in (r_lo, r_hi).

    Subclasses override :meth:`h`, :meth:`s`, :meth:`s2` (all accepting numpy or complex input)
    and optionally the closed forms, which return ``None`` when they have none (then the caller
    root-finds on the general formula).
    """

    name = "profile"
    r_lo: float = 0.0
    r_hi: float = math.inf
    closed: bool = False  # True when the end points are valid (tabulated profiles)
    scale: float = 1.0  # a characteristic length, used to search unbounded ranges

    def h(self, r: Any) -> Any:
        raise NotImplementedError

    def s(self, r: Any) -> Any:
        raise NotImplementedError

    def s2(self, r: Any) -> Any:
        """Curvature term h''(r)."""
        raise NotImplementedError

    def describe_range(self) -> str:
        lo, hi = f"{self.r_lo:g} m", ("∞" if math.isinf(self.r_hi) else f"{self.r_hi:g} m")
        if self.closed:
            return f"{lo} <= r <= {hi}, r > 0"
        return f"{lo} < r < {hi}"

    def contains(self, r: float) -> bool:
        """Is r a point of the surface (always r > 0: on the axis there is no orbit)?"""
        if not (math.isfinite(r) and r > 0):
            return False
        if self.closed:
            return self.r_lo <= r <= self.r_hi
        return self.r_lo < r < self.r_hi

    # optional closed forms -------------------------------------------------------------
    def r_of_slope(self, s: float) -> Radii | None:
        """Radii where h'(r) = s."""
        return None

    def r_of_speed(self, v: float, g: float) -> Radii | None:
        """Radii where the frictionless speed sqrt(g r s) equals v."""
        return None

    def r_of_omega(self, w: float, g: float, rtol: float) -> Radii | _Every | None:
        """Radii where the frictionless rate sqrt(g s / r) equals w."""
        return None

    def r_of_band_edge(self, v: float, g: float, delta: float, mu: float, edge: str) -> Radii | None:
        """Radii where v equals v_max (edge 'v_max') or v_min (edge 'v_min') of the friction band."""
        return None


class Ellipsoid(Surface):
    """Oblate/prolate bowl: r²/a² + (b - h)²/b² = 1, lower half; a radial, b axial (§1.4)."""

    name = "ellipsoid"

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b = float(a), float(b)
        self.r_hi = self.a
        self.scale = self.a

    def h(self, r):
        return self.b - self.b / self.a * np.sqrt(self.a**2 - r**2)

    def s(self, r):
        return self.b / self.a * r / np.sqrt(self.a**2 - r**2)

    def s2(self, r):
        return self.b * self.a / (self.a**2 - r**2) ** 1.5

    def r_of_slope(self, s):
        # (b/a) r / sqrt(a² - r²) = s  ->  r = a² s / sqrt(b² + a² s²)   (§2.4 r_max, r_min)
        return [self.a**2 * s / math.hypot(self.b, self.a * s)]

    def r_of_speed(self, v, g):
        # (3.1): r⁴ + p r² - p a² = 0 with p = v⁴ a² / (b² g²); rationalised against cancellation
        p = v**4 * self.a**2 / (self.b**2 * g**2)
        return [math.sqrt(p * self.a**2 / (math.sqrt(p * self.a**2 + p * p / 4) + p / 2))]

    def r_of_omega(self, w, g, rtol):
        # (3.2): sqrt(a² - r²) = b g / (a w²)
        q = self.b * g / (self.a * w * w)
        return [math.sqrt(self.a**2 - q * q)] if q < self.a else []


class Sphere(Ellipsoid):
    """Spherical bowl of inner radius R_K: the ellipsoid with a = b = R_K (§1.1, §1.5)."""

    name = "sphere"

    def __init__(self, radius: float) -> None:
        super().__init__(radius, radius)
        self.radius = float(radius)

    # closed forms in the elevation angle gamma (r = R_K sin gamma) ------------------------
    def speed_at_elevation(self, gamma: float, g: float) -> tuple[float, float]:
        """(v, omega) at elevation gamma (rad): v = sqrt(g R_K sin γ tan γ), ω = sqrt(g/(R_K cos γ))."""
        return (math.sqrt(g * self.radius * math.sin(gamma) * math.tan(gamma)),
                math.sqrt(g / (self.radius * math.cos(gamma))))

    def band_at_elevation(self, gamma: float, g: float, delta: float, mu: float) -> tuple[float, float]:
        """(v_min, v_max) of §2.1; v_max = inf beyond tan γ = δ/μ, v_min = 0 below tan γ = μ/δ."""
        t, rs = math.tan(gamma), g * self.radius * math.sin(gamma)
        den = delta - mu * t
        vmax = math.sqrt(rs * (t * delta + mu) / den) if den > 0 else math.inf
        vmin = math.sqrt(max(rs * (delta * t - mu) / (delta + t * mu), 0.0))
        return vmin, vmax

    def elevation_of_omega(self, w: float, g: float) -> float | None:
        """§3.1: cos γ = g / (R_K ω²); None when ω² <= g/R_K."""
        c = g / (self.radius * w * w)
        return math.acos(c) if c < 1 else None

    def elevation_of_speed(self, v: float, g: float) -> float:
        """§3.1: cos γ = sqrt(1 + q²) - q with q = v²/(2 g R_K) (rationalised)."""
        q = v * v / (2 * g * self.radius)
        return math.acos(1.0 / (math.sqrt(1 + q * q) + q))


class Cone(Surface):
    """Cone of half-angle alpha from the axis: h = r / tan α, constant slope (§1.3)."""

    name = "cone"

    def __init__(self, half_angle: float) -> None:
        self.alpha = float(half_angle)
        self.t = math.tan(self.alpha)

    def h(self, r):
        return r / self.t

    def s(self, r):
        return r * 0 + 1 / self.t

    def s2(self, r):
        return r * 0

    def r_of_slope(self, s):
        return []  # the slope never changes: limits are angles, not radii

    def r_of_speed(self, v, g):
        return [v * v * self.t / g]  # §1.3

    def r_of_omega(self, w, g, rtol):
        return [g / (w * w * self.t)]  # §1.3

    def r_of_band_edge(self, v, g, delta, mu, edge):
        t = self.t
        if edge == "v_max":  # §3.2 r_min; v_max exists only while δ tan α > μ
            num = delta * t - mu
            return [num * v * v / (g * (delta + t * mu))] if num > 0 else []
        den = delta - mu * t  # §3.2 r_max; v_min > 0 only while δ > μ tan α
        return [(mu + delta * t) * v * v / (g * den)] if den > 0 else []

    def angle_limits(self, delta: float, mu: float) -> tuple[float | None, float | None]:
        """Half-angles bounding a two-sided friction band (rad).

        v_max is unbounded for α <= alpha_min = atan(μ/δ) (steep wall, s >= s_max = δ/μ); v_min is
        zero for α >= alpha_max = atan(δ/μ) (flat cone, s <= s_min = μ/δ).  The seed (§2.3) gives
        tan α_max = μ/δ, tan α_min = δ/μ: its labels are swapped relative to s_max/s_min (SPEC §5).
        """
        if mu == 0:
            return None, None
        return math.atan(mu / delta), math.atan(delta / mu)


class Paraboloid(Surface):
    """h = r² / (4 f), f the focal length: the orbit rate sqrt(g / 2f) is the same at every r (§1.6)."""

    name = "paraboloid"

    def __init__(self, focal_length: float) -> None:
        self.f = float(focal_length)
        self.scale = self.f

    def h(self, r):
        return r * r / (4 * self.f)

    def s(self, r):
        return r / (2 * self.f)

    def s2(self, r):
        return r * 0 + 1 / (2 * self.f)

    def omega0(self, g: float) -> float:
        return math.sqrt(g / (2 * self.f))

    def r_of_slope(self, s):
        return [2 * self.f * s]  # §2.6

    def r_of_speed(self, v, g):
        return [v * math.sqrt(2 * self.f / g)]  # §1.6

    def r_of_omega(self, w, g, rtol):
        return EVERY if abs(w / self.omega0(g) - 1) <= rtol else []

    def r_of_band_edge(self, v, g, delta, mu, edge):
        # §3.2: g δ r² ± (2 f μ g + μ v²) r - 2 f δ v² = 0, positive root
        B = (2 * self.f * mu * g + mu * v * v) / (2 * delta * g)
        root = math.sqrt(B * B + 2 * self.f * v * v / g)
        if edge == "v_max":
            r = (2 * self.f * v * v / g) / (root + B)  # = root - B, rationalised
            return [r] if delta - mu * r / (2 * self.f) > 0 else []
        return [root + B]


class Hyperboloid(Surface):
    """h = (a/b) sqrt(b² + r²): the slope tends to a/b and never exceeds it (§1.7)."""

    name = "hyperboloid"

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b = float(a), float(b)
        self.k = self.a / self.b
        self.scale = self.b

    def h(self, r):
        return self.k * np.sqrt(self.b**2 + r**2)

    def s(self, r):
        return self.k * r / np.sqrt(self.b**2 + r**2)

    def s2(self, r):
        return self.k * self.b**2 / (self.b**2 + r**2) ** 1.5

    def r_of_slope(self, s):
        # k r / sqrt(b² + r²) = s -> r = s b / sqrt(k² - s²): only while s < a/b.  The seed's
        # r_max = δ b² / sqrt(a² μ² - δ² b²) (§2.7) is real only if a/b > δ/μ, not "≈ b" (SPEC §5).
        return [s * self.b / math.sqrt(self.k**2 - s * s)] if s < self.k else []

    def r_of_speed(self, v, g):
        # §3.1: r⁴ - p r² - p b² = 0 with p = v⁴ b² / (a² g²)
        p = v**4 * self.b**2 / (self.a**2 * g**2)
        return [math.sqrt(math.sqrt(p * self.b**2 + p * p / 4) + p / 2)]

    def r_of_omega(self, w, g, rtol):
        # §3.1: sqrt(b² + r²) = a g / (b w²)
        q = self.a * g / (self.b * w * w)
        return [math.sqrt(q * q - self.b**2)] if q > self.b else []


class Profile(Surface):
    """A general profile given by callables h, h', h'' on (r_lo, r_hi): the reference formulas."""

    name = "profile"

    def __init__(self, h: Callable, s: Callable, s2: Callable, r_lo: float = 0.0, r_hi: float = math.inf,
                 closed: bool = False, scale: float = 1.0) -> None:
        self._h, self._s, self._s2 = h, s, s2
        self.r_lo, self.r_hi, self.closed, self.scale = r_lo, r_hi, closed, scale

    def h(self, r):
        return self._h(r)

    def s(self, r):
        return self._s(r)

    def s2(self, r):
        return self._s2(r)


def polynomial_profile(coeffs: Sequence[float]) -> Profile:
    """h = Σ c_k r^k (c_0 first), exact derivatives; valid for every r > 0."""
    from numpy.polynomial import Polynomial

    if not coeffs:
        raise ShellError("--profile-poly needs at least one coefficient")
    p = Polynomial(np.asarray(coeffs, dtype=float))
    dp, ddp = p.deriv(), p.deriv(2)
    return Profile(p, dp, ddp)


def table_profile(r: Sequence[float], h: Sequence[float]) -> Profile:
    """Cubic spline (not-a-knot) through tabulated (r, h); valid on [r_first, r_last]."""
    from scipy.interpolate import CubicSpline

    r_arr, h_arr = np.asarray(r, dtype=float), np.asarray(h, dtype=float)
    if r_arr.size < 4:
        raise ShellError(f"the profile table needs at least 4 rows, got {r_arr.size}")
    if not (np.all(np.isfinite(r_arr)) and np.all(np.isfinite(h_arr))):
        raise ShellError("the profile table contains NaN or infinite values")
    if r_arr[0] < 0 or np.any(np.diff(r_arr) <= 0):
        raise ShellError("the profile table's r column must be non-negative and strictly increasing")
    spline = CubicSpline(r_arr, h_arr)
    prof = Profile(spline, spline.derivative(1), spline.derivative(2), r_lo=float(r_arr[0]),
                   r_hi=float(r_arr[-1]), closed=True, scale=float(r_arr[-1]))
    return prof


# --------------------------------------------------------------------------------------------
# Gravity field and medium
# --------------------------------------------------------------------------------------------


def buoyancy_factor(fluid_density: float | None, ball_density: float | None) -> float:
    """g -> g (1 - ρ_F/ρ_K) in a fluid (ch. 1, generalisation b); negative: the shell is turned over."""
    if fluid_density is None and ball_density is None:
        return 1.0
    if fluid_density is None or ball_density is None:
        raise ShellError("give both --fluid-density and --ball-density (or neither)")
    if ball_density <= 0 or fluid_density < 0:
        raise ShellError("densities must be positive (fluid density may be 0 for vacuum)")
    factor = 1.0 - fluid_density / ball_density
    if factor == 0:
        raise ShellError("fluid density equals ball density: zero effective gravity, the ball floats")
    return factor


@dataclass(frozen=True)
class Field:
    """Gravity acting on the ball: homogeneous g, or a planet of radius R_p and mass m_p.

    ``factor`` is the buoyancy factor; its sign only says whether the shell is turned over, the
    formulas use |factor|.  For a planet the shell's axis stands vertically on the surface and h is
    measured from the planet's surface (ch. 4.1).
    """

    g: float = G_STANDARD
    planet_radius: float | None = None
    planet_mass: float | None = None
    factor: float = 1.0

    @property
    def turned_over(self) -> bool:
        return self.factor < 0

    @property
    def is_planet(self) -> bool:
        return self.planet_radius is not None

    def local(self, r: float, h: float, s: float) -> tuple[float, float]:
        """(g, s_r): local gravity magnitude and the slope measured against it."""
        if not self.is_planet:
            return self.g * abs(self.factor), s
        H = h + self.planet_radius
        g = G_NEWTON * self.planet_mass / (H * H + r * r) * abs(self.factor)  # ch. 4.1
        return g, (r + s * H) / (H - s * r)  # tan(atan s + atan(r/H)), ch. 4.1


# --------------------------------------------------------------------------------------------
# Friction (ch. 2)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class Friction:
    """delta: effective-mass factor (5/7 rolling, 1 otherwise); mu: the friction coefficient in use."""

    mode: str
    delta: float
    mu: float


FRICTIONLESS = Friction("frictionless", 1.0, 0.0)


def decide_friction(mu_static: float | None = None, mu_sliding: float | None = None,
                    rolling_resistance: float | None = None, ball_radius: float | None = None,
                    mu: float | None = None, rolling: bool | None = None) -> list[Friction]:
    """The friction regime(s) of ch. 2: one entry, or two when the decision stays open.

    Either ``mu`` with ``rolling`` True/False, or the material data: rolling when μ'/R < μ_H
    (μ = μ'/R, δ = 5/7), sliding when μ'/R > μ_H (μ = μ_G, δ = 1), both when μ'/R = μ_H ≠ 0
    ("undecided"), frictionless when everything vanishes.  Without μ_H: μ' alone means rolling,
    μ_G alone sliding.
    """
    for name, val in (("--mu-static", mu_static), ("--mu-sliding", mu_sliding), ("--mu", mu),
                      ("--rolling-resistance", rolling_resistance)):
        if val is not None and val < 0:
            raise ShellError(f"{name} must be >= 0, got {val:g}")
    if mu is not None:
        if any(x is not None for x in (mu_static, mu_sliding, rolling_resistance)):
            raise ShellError("--mu replaces --mu-static/--mu-sliding/--rolling-resistance; give one style")
        if rolling is None:
            raise ShellError("--mu needs --rolling or --sliding")
        if mu == 0:
            return [FRICTIONLESS]
        return [Friction("rolling", DELTA_ROLLING, mu) if rolling else Friction("sliding", 1.0, mu)]
    if rolling is not None:
        raise ShellError("--rolling/--sliding go with --mu")
    mu_roll = None
    if rolling_resistance is not None:
        if ball_radius is None:
            raise ShellError("--rolling-resistance (a length) needs --ball-radius")
        mu_roll = rolling_resistance / ball_radius
    if mu_static is None:
        if mu_roll is not None and mu_sliding is not None:
            raise ShellError("rolling or sliding? give --mu-static to decide between --rolling-resistance "
                             "and --mu-sliding")
        if mu_roll is not None:
            return [Friction("rolling", DELTA_ROLLING, mu_roll) if mu_roll > 0 else FRICTIONLESS]
        if mu_sliding is not None:
            return [Friction("sliding", 1.0, mu_sliding) if mu_sliding > 0 else FRICTIONLESS]
        return [FRICTIONLESS]
    mu_roll = mu_roll or 0.0
    if mu_roll == 0 and mu_static == 0:
        return [FRICTIONLESS]
    if mu_roll < mu_static:
        return [Friction("rolling", DELTA_ROLLING, mu_roll)]
    if mu_sliding is None:
        raise ShellError("the ball slides (mu'/R >= mu_static): give --mu-sliding")
    if mu_roll > mu_static:
        return [Friction("sliding", 1.0, mu_sliding)]
    # mu'/R = mu_H != 0: the seed leaves the decision open -- report both regimes
    return [Friction("undecided", DELTA_ROLLING, mu_roll), Friction("undecided", 1.0, mu_sliding)]


# --------------------------------------------------------------------------------------------
# The general formulas
# --------------------------------------------------------------------------------------------


def centripetal(r: float, s: float, g: float, s_r: float) -> float:
    """v²/r of the frictionless orbit: g s_r sqrt((1+s²)/(1+s_r²)) (4.1 ch.); = g s homogeneously (1.2)."""
    if s_r == s:
        return g * s
    return g * s_r * math.sqrt((1 + s * s) / (1 + s_r * s_r))


def band(r: float, s: float, g: float, s_r: float, delta: float, mu: float) -> tuple[float, float]:
    """(v_min, v_max) from |F_z - Z_z| <= F_R + Z_R: ch. 2.2, macro (5.3)/(5.4); v_max = inf if unbounded."""
    tilt = 1.0 if s_r == s else math.sqrt((1 + s * s) / (1 + s_r * s_r))
    den = delta - mu * s
    vmax = math.sqrt(r * g * tilt * (mu + s_r * delta) / den) if den > 0 else math.inf
    vmin2 = r * g * tilt * (s_r * delta - mu) / (mu * s + delta)
    return math.sqrt(vmin2) if vmin2 > 0 else 0.0, vmax


def contact_offset(r: float, s: float, ball_radius: float) -> float:
    """r_m = r - R s / sqrt(1 + s²): the radius of the ball's centre (1.2)."""
    return r - ball_radius * s / math.sqrt(1 + s * s)


def _fin(x: float) -> float | None:
    return x if math.isfinite(x) else None


def orbit(surface: Surface, r: float, field: Field = Field(), friction: Friction | None = None,
          ball_radius: float | None = None) -> dict[str, Any]:
    """One row for the orbit touching the shell at distance r from the axis.

    Keys: r, h, slope, [elevation], v, omega, period, rpm, g_eff, [turned_over], [s_r];
    with a ball radius r_m, v_m, omega_m, v_contact; with friction mode, delta, mu, v_min, v_max,
    omega_min, omega_max, s_min, s_max and the surface's limits (r_min/r_max, cone alpha_min/
    alpha_max, sphere elevation_min/elevation_max), plus v_m_min/v_m_max with a ball.  Angles in
    degrees, None where unbounded or absent.
    """
    if not surface.contains(r):
        raise ShellError(f"r = {r:g} m is outside the {surface.name} (need {surface.describe_range()})")
    h, s = float(surface.h(r)), float(surface.s(r))
    if not (math.isfinite(h) and math.isfinite(s)):
        raise ShellError(f"the {surface.name} profile is not finite at r = {r:g} m")
    g, s_r = field.local(r, h, s)
    if field.is_planet and not (s_r > 0 and field.planet_radius + h - s * r > 0):
        raise ShellError(f"at r = {r:g} m the shell does not rise against local gravity (s_r <= 0): no orbit")
    if s <= 0:
        raise ShellError(f"slope h'(r) = {s:g} <= 0 at r = {r:g} m: no orbit, the ball rolls back")
    a_c = centripetal(r, s, g, s_r)
    v, w = math.sqrt(a_c * r), math.sqrt(a_c / r)
    row: dict[str, Any] = {"r": r, "h": h, "slope": s}
    if isinstance(surface, Sphere):
        row["elevation"] = math.degrees(math.asin(r / surface.radius))
    row.update(v=v, omega=w, period=2 * math.pi / w, rpm=w * 30 / math.pi, g_eff=g)
    if field.factor != 1.0:
        row["turned_over"] = field.turned_over
    if field.is_planet:
        row["s_r"] = s_r
    r_m = None
    if ball_radius is not None:
        r_m = contact_offset(r, s, ball_radius)
        if r_m <= 0:
            raise ShellError(f"a ball of radius {ball_radius:g} m cannot touch the shell at r = {r:g} m")
        w_m = math.sqrt(a_c / r_m)  # the centre needs the same v²/r: v_m = sqrt(g r_m s)
        row.update(r_m=r_m, v_m=w_m * r_m, omega_m=w_m, v_contact=w_m * r)
    if friction is not None:
        vmin, vmax = band(r, s, g, s_r, friction.delta, friction.mu)
        row.update(mode=friction.mode, delta=friction.delta, mu=friction.mu, v_min=vmin, v_max=_fin(vmax),
                   omega_min=vmin / r, omega_max=_fin(vmax / r))
        s_min, s_max = slope_limits(friction, r, h, field)
        row.update(s_min=s_min, s_max=_fin(s_max))
        if isinstance(surface, Cone):
            lo, hi = surface.angle_limits(friction.delta, friction.mu)
            row.update(alpha_min=lo and math.degrees(lo), alpha_max=hi and math.degrees(hi))
        else:
            r_min, r_max = limit_radii(surface, friction, field)
            row.update(r_min=r_min, r_max=r_max)
            if isinstance(surface, Sphere):
                def elev(x):
                    return None if x is None else math.degrees(math.asin(x / surface.radius))
                row.update(elevation_min=elev(r_min), elevation_max=elev(r_max))
        if r_m is not None:
            scale = math.sqrt(r_m / r)
            row.update(v_m_min=vmin * scale, v_m_max=_fin(vmax * scale))
    return row


def slope_limits(friction: Friction, r: float, h: float, field: Field) -> tuple[float, float]:
    """(s_min, s_max): v_min = 0 for s <= s_min, v_max unbounded for s >= s_max (2.5), (2.6).

    On a planet s_max = δ/μ still, but v_min vanishes at s_r = μ/δ, i.e. s_min = (μ/δ H - r)/(μ/δ r + H)
    with H = h + R_p (ch. 5.1).
    """
    d, mu = friction.delta, friction.mu
    s_max = d / mu if mu > 0 else math.inf
    q = mu / d
    if field.is_planet:
        H = h + field.planet_radius
        return (q * H - r) / (q * r + H), s_max
    return q, s_max


def limit_radii(surface: Surface, friction: Friction,
                field: Field = Field()) -> tuple[float | None, float | None]:
    """(r_min, r_max): the smallest radius where v_min reaches 0 (s_r = μ/δ), and where v_max becomes
    unbounded (s = δ/μ); None when the slope never reaches the limit ("no limit")."""
    d, mu = friction.delta, friction.mu
    if mu == 0:
        return None, None
    if field.is_planet:
        def sr_fun(r):
            h, s = float(surface.h(r)), float(surface.s(r))
            return field.local(r, h, s)[1] / (mu / d) - 1
        r_min = _first(_roots(sr_fun, surface))
    else:
        r_min = _first(_slope_roots(surface, mu / d))
    r_max = _first(_slope_roots(surface, d / mu))
    return r_min, r_max


def _first(roots: Radii | _Every) -> float | None:
    if roots is EVERY or not roots:
        return None
    return min(roots)


def _slope_roots(surface: Surface, target: float) -> Radii:
    closed = surface.r_of_slope(target)
    if closed is not None:
        return [r for r in closed if surface.contains(r)]
    roots = _roots(lambda r: float(surface.s(r)) / target - 1, surface)
    return [] if roots is EVERY else roots


# --------------------------------------------------------------------------------------------
# Inversions (ch. 3)
# --------------------------------------------------------------------------------------------


def _grid(surface: Surface, n: int = 2001) -> np.ndarray:
    """Sample points for bracketing roots: Chebyshev-clustered on finite ranges, logarithmic to 10⁶
    scale lengths on unbounded ones."""
    lo, hi = surface.r_lo, surface.r_hi
    if math.isinf(hi):
        base = max(lo, surface.scale * 1e-6)
        return np.geomspace(base, max(lo, surface.scale) * 1e6, n)[1:]
    t = np.linspace(0.0, 1.0, n)
    pts = lo + (hi - lo) * (1 - np.cos(np.pi * t)) / 2
    return pts[pts > 0] if surface.closed else pts[1:-1]


def _roots(fun: Callable[[float], float], surface: Surface, rtol: float = 1e-9) -> Radii | _Every:
    """All sign changes of fun (a relative residual) on the sampling grid, refined by brentq;
    EVERY when |fun| <= rtol everywhere."""
    from scipy.optimize import brentq

    xs = _grid(surface)
    with np.errstate(all="ignore"):
        ys = np.array([_safe(fun, x) for x in xs])
    finite = np.isfinite(ys)
    if finite.all() and np.all(np.abs(ys) <= rtol):
        return EVERY
    roots: Radii = []
    for i in range(len(xs) - 1):
        y0, y1 = ys[i], ys[i + 1]
        if not (finite[i] and finite[i + 1]):
            continue
        if y0 == 0:
            roots.append(float(xs[i]))
        elif y0 * y1 < 0:
            roots.append(float(brentq(fun, xs[i], xs[i + 1], xtol=1e-300, rtol=4 * np.finfo(float).eps)))
    if finite[-1] and ys[-1] == 0:
        roots.append(float(xs[-1]))
    return roots


def _safe(fun: Callable[[float], float], x: float) -> float:
    try:
        return float(fun(x))
    except (ValueError, ZeroDivisionError, OverflowError):
        return math.nan


def _speed_fun(surface: Surface, field: Field, kind: str, friction: Friction | None, edge: str | None):
    """r -> the quantity of `kind` ('v' or 'omega') at r: frictionless, or an edge of the band."""

    def q(r: float) -> float:
        h, s = float(surface.h(r)), float(surface.s(r))
        g, s_r = field.local(r, h, s)
        if edge is None:
            a_c = centripetal(r, s, g, s_r)
            if a_c < 0:
                return math.nan
            v = math.sqrt(a_c * r)
        else:
            vmin, vmax = band(r, s, g, s_r, friction.delta, friction.mu)
            v = vmax if edge == "v_max" else vmin
        return v if kind == "v" else v / r

    return q


def invert(surface: Surface, kind: str, target: float, field: Field = Field(),
           friction: Friction | None = None, edge: str | None = None, rtol: float = 1e-6) -> Radii | _Every:
    """Radii where the frictionless speed (kind 'v') or rate ('omega') equals target, or -- with
    friction and edge 'v_max'/'v_min' -- where that edge of the band does.  Closed forms of ch. 3
    where the surface has them (homogeneous field), otherwise root-finding on the general formula.
    EVERY when every radius works (within rtol)."""
    if not (math.isfinite(target) and target > 0):
        raise ShellError(f"the target {kind} must be a positive finite number, got {target:g}")
    use_band = friction is not None and friction.mu > 0 and edge is not None
    closed: Radii | _Every | None = None
    if not field.is_planet:
        g = field.g * abs(field.factor)
        if use_band and kind == "v":
            closed = surface.r_of_band_edge(target, g, friction.delta, friction.mu, edge)
        elif not use_band:
            closed = surface.r_of_speed(target, g) if kind == "v" else surface.r_of_omega(target, g, rtol)
    if closed is EVERY:
        return EVERY
    if closed is not None:
        return sorted(r for r in closed if surface.contains(r))
    q = _speed_fun(surface, field, kind, friction if use_band else None, edge if use_band else None)
    roots = _roots(lambda r: q(r) / target - 1, surface, rtol)
    return roots if roots is EVERY else sorted(roots)


# --------------------------------------------------------------------------------------------
# The macro sphere with elevation angle (ch. 4.2, 5.2)
# --------------------------------------------------------------------------------------------


def macro_sphere(gamma: float, shell_radius: float, planet_radius: float, planet_mass: float,
                 delta: float = 1.0, mu: float = 0.0) -> dict[str, float]:
    """Closed forms of the macro sphere at elevation gamma (rad): g (4.1), tilt alpha (4.2),
    v (4.3), omega (4.4), v_max (5.7), v_min (5.8).  The sphere touches the planet at its bottom."""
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
