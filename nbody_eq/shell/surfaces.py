"""Shells of revolution: profile h(r), slope s = h'(r), curvature term h''(r), closed-form inversions.

A surface knows only its geometry.  The closed forms take the effective gravity ``g`` of the question
(buoyancy, added mass and rolling inertia already folded in, see :mod:`nbody_eq.shell.physics`) and
return ``None`` when the surface has none, so that the caller root-finds on the general formula.
Equation numbers refer to Schröer (2013), summarised in docs/physics.md §5.

A ball of radius a touching the surface at radius r has its centre on the *parallel surface* at distance
a along the normal: r_c = r - a s/sqrt(1+s²) (1.2).  For the sphere and the cone the parallel surface is
again a sphere (radius R_K - a) and a cone (same half-angle): :meth:`Surface.parallel` returns it, with
the map from the centre's radius back to the contact radius, so the closed forms serve a finite ball too.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from nbody_eq.shell.errors import ShellError


class _Every:
    """Sentinel: every radius of the surface solves the inversion (the paraboloid's omega)."""

    def __repr__(self) -> str:
        return "EVERY"


EVERY = _Every()

Radii = list[float]
#: (surface of the ball's centre, map from the centre's radius to the contact radius)
Parallel = tuple["Surface", Callable[[float], float]]


class Surface:
    """A shell of revolution: profile h(r), slope s(r) = h'(r), valid r in (r_lo, r_hi).

    Subclasses override :meth:`h`, :meth:`s`, :meth:`s2` (all accepting numpy or complex input)
    and optionally the closed forms, which return ``None`` when they have none.
    """

    name = "profile"
    r_lo: float = 0.0
    r_hi: float = math.inf
    closed: bool = False  # True when the end points are valid (tabulated profiles)
    scale: float = 1.0  # a characteristic length (m), used to sample unbounded ranges

    def h(self, r: Any) -> Any:
        """Height of the inner surface above its lowest point.

        Parameters
        ----------
        r : float or numpy.ndarray
            Radius (m), real, numpy or complex.

        Returns
        -------
        float or numpy.ndarray
            h(r) (m).
        """
        raise NotImplementedError

    def s(self, r: Any) -> Any:
        """Slope h'(r).

        Parameters
        ----------
        r : float or numpy.ndarray
            Radius (m), real, numpy or complex.

        Returns
        -------
        float or numpy.ndarray
            Dimensionless.
        """
        raise NotImplementedError

    def s2(self, r: Any) -> Any:
        """Curvature term h''(r).

        Parameters
        ----------
        r : float or numpy.ndarray
            Radius (m), real, numpy or complex.

        Returns
        -------
        float or numpy.ndarray
            1/m.
        """
        raise NotImplementedError

    def params(self) -> dict[str, Any]:
        """The shape parameters, SI units (for the output document).

        Returns
        -------
        dict
            Parameter name -> value.
        """
        return {}

    def describe_range(self) -> str:
        """The valid radii, for messages.

        Returns
        -------
        str
            ``lo < r < hi`` (``lo <= r <= hi`` for a tabulated profile).
        """
        lo, hi = f"{self.r_lo:g} m", ("∞" if math.isinf(self.r_hi) else f"{self.r_hi:g} m")
        if self.closed:
            return f"{lo} <= r <= {hi}, r > 0"
        return f"{lo} < r < {hi}"

    def contains(self, r: float) -> bool:
        """Whether r is a point of the surface (always r > 0: on the axis there is no orbit).

        Parameters
        ----------
        r : float
            Radius (m).

        Returns
        -------
        bool
            Whether it is.
        """
        if not (math.isfinite(r) and r > 0):
            return False
        if self.closed:
            return self.r_lo <= r <= self.r_hi
        return self.r_lo < r < self.r_hi

    def parallel(self, ball_radius: float) -> Parallel | None:
        """The surface traced by the centre of a ball of this radius, when it has a closed form.

        Parameters
        ----------
        ball_radius : float
            The ball's radius (m).

        Returns
        -------
        tuple or None
            (the parallel surface, the map from its radius to the contact radius), or None.
        """
        return None

    # optional closed forms (point ball, homogeneous field) ----------------------------------------
    def r_of_slope(self, s: float) -> Radii | None:
        """Radii where h'(r) = s.

        Parameters
        ----------
        s : float
            The slope.

        Returns
        -------
        list of float or None
            The radii (m), possibly none; None when the surface has no closed form for it.
        """
        return None

    def r_of_speed(self, v: float, g: float) -> Radii | None:
        """Radii where the frictionless speed sqrt(g r s) equals v.

        Parameters
        ----------
        v : float
            Speed (m/s).
        g : float
            The field's acceleration (m/s²).

        Returns
        -------
        list of float or None
            The radii (m), possibly none; None when the surface has no closed form for it.
        """
        return None

    def r_of_omega(self, w: float, g: float, rtol: float) -> Radii | _Every | None:
        """Radii where the frictionless rate sqrt(g s / r) equals w.

        Parameters
        ----------
        w : float
            Rate (rad/s).
        g : float
            The field's acceleration (m/s²).
        rtol : float
            Relative tolerance of "at every radius".

        Returns
        -------
        list of float, EVERY or None
            The radii; EVERY when it holds (within rtol) at every radius; None without a closed form.
        """
        return None

    def r_of_band_edge(self, v: float, g: float, delta: float, mu: float, edge: str) -> Radii | None:
        """Radii where v equals v_max (edge 'max') or v_min (edge 'min') of the friction band.

        Parameters
        ----------
        v : float
            Speed (m/s).
        g : float
            The field's acceleration (m/s²).
        delta : float
            The ball's δ (rolling geometry).
        mu : float
            The friction coefficient.
        edge : str
            'max' or 'min'.

        Returns
        -------
        list of float or None
            The radii (m), possibly none; None when the surface has no closed form for it.
        """
        return None


class Ellipsoid(Surface):
    """Oblate/prolate bowl: r²/a² + (b - h)²/b² = 1, lower half; a radial, b axial (§1.4)."""

    name = "ellipsoid"

    def __init__(self, a: float, b: float) -> None:
        self.a, self.b = float(a), float(b)
        self.r_hi = self.a
        self.scale = self.a

    def params(self) -> dict[str, Any]:
        return {"a": self.a, "b": self.b}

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

    def params(self) -> dict[str, Any]:
        return {"shell_radius": self.radius}

    def parallel(self, ball_radius):
        # the centre stays at R_K - a from the sphere's centre, on the same ray as the contact point (1.1)
        inner = self.radius - ball_radius
        return Sphere(inner), lambda rho: rho * self.radius / inner

    def elevation(self, r: float) -> float:
        """Elevation angle γ of the contact point, r = R_K sin γ (§1.1).

        Parameters
        ----------
        r : float
            Radius (m).

        Returns
        -------
        float
            γ in degrees.
        """
        return math.degrees(math.asin(min(r / self.radius, 1.0)))

    # closed forms in the elevation angle gamma (r = R_K sin gamma) ------------------------
    def speed_at_elevation(self, gamma: float, g: float) -> tuple[float, float]:
        """Speed and rate at an elevation: v = sqrt(g R_K sin γ tan γ), ω = sqrt(g/(R_K cos γ)).

        Parameters
        ----------
        gamma : float
            Elevation (rad).
        g : float
            The field's acceleration (m/s²).

        Returns
        -------
        tuple of float
            (v in m/s, ω in rad/s).
        """
        return (math.sqrt(g * self.radius * math.sin(gamma) * math.tan(gamma)),
                math.sqrt(g / (self.radius * math.cos(gamma))))

    def band_at_elevation(self, gamma: float, g: float, delta: float, mu: float) -> tuple[float, float]:
        """The friction band of §2.1 at an elevation.

        Parameters
        ----------
        gamma : float
            Elevation (rad).
        g : float
            The field's acceleration (m/s²).
        delta : float
            The ball's δ.
        mu : float
            The friction coefficient.

        Returns
        -------
        tuple of float
            (v_min, v_max); v_max = inf beyond tan γ = δ/μ, v_min = 0 below tan γ = μ/δ.
        """
        t, rs = math.tan(gamma), g * self.radius * math.sin(gamma)
        den = delta - mu * t
        vmax = math.sqrt(rs * (t * delta + mu) / den) if den > 0 else math.inf
        vmin = math.sqrt(max(rs * (delta * t - mu) / (delta + t * mu), 0.0))
        return vmin, vmax

    def elevation_of_omega(self, w: float, g: float) -> float | None:
        """§3.1: cos γ = g / (R_K ω²).

        Parameters
        ----------
        w : float
            Rate (rad/s).
        g : float
            The field's acceleration (m/s²).

        Returns
        -------
        float or None
            γ (rad); None when ω² <= g/R_K.
        """
        c = g / (self.radius * w * w)
        return math.acos(c) if c < 1 else None

    def elevation_of_speed(self, v: float, g: float) -> float:
        """§3.1: cos γ = sqrt(1 + q²) - q with q = v²/(2 g R_K) (rationalised).

        Parameters
        ----------
        v : float
            Speed (m/s).
        g : float
            The field's acceleration (m/s²).

        Returns
        -------
        float
            γ (rad).
        """
        q = v * v / (2 * g * self.radius)
        return math.acos(1.0 / (math.sqrt(1 + q * q) + q))


class Cone(Surface):
    """Cone of half-angle alpha from the axis: h = r / tan α, constant slope (§1.3)."""

    name = "cone"

    def __init__(self, half_angle: float) -> None:
        self.alpha = float(half_angle)
        self.t = math.tan(self.alpha)

    def params(self) -> dict[str, Any]:
        return {"half_angle": math.degrees(self.alpha)}

    def h(self, r):
        return r / self.t

    def s(self, r):
        return r * 0 + 1 / self.t

    def s2(self, r):
        return r * 0

    def parallel(self, ball_radius):
        # the centre runs on a cone of the same half-angle, r_c = r - a cos α (§1.3)
        shift = ball_radius * math.cos(self.alpha)
        return Cone(self.alpha), lambda rho: rho + shift

    def r_of_slope(self, s):
        return []  # the slope never changes: limits are angles, not radii

    def r_of_speed(self, v, g):
        return [v * v * self.t / g]  # §1.3

    def r_of_omega(self, w, g, rtol):
        return [g / (w * w * self.t)]  # §1.3

    def r_of_band_edge(self, v, g, delta, mu, edge):
        t = self.t
        if edge == "max":  # §3.2 "r_min"; v_max exists only while δ tan α > μ
            num = delta * t - mu
            return [num * v * v / (g * (delta + t * mu))] if num > 0 else []
        den = delta - mu * t  # §3.2 "r_max"; v_min > 0 only while δ > μ tan α
        return [(mu + delta * t) * v * v / (g * den)] if den > 0 else []

    def angle_limits(self, delta: float, mu: float) -> tuple[float | None, float | None]:
        """The half-angle limits, with the meaning of r_min/r_max on the other surfaces: alpha_min is where
        v_min reaches 0 (s = s_min = μ/δ, tan α = δ/μ; v_min = 0 for α >= alpha_min), alpha_max where v_max
        becomes unbounded (s = s_max = δ/μ, tan α = μ/δ; for α <= alpha_max).  These are the seed's labels
        (§2.3).  A steeper cone has a *smaller* half-angle, so alpha_max < alpha_min whenever μ < δ.

        Parameters
        ----------
        delta : float
            The ball's δ.
        mu : float
            The friction coefficient.

        Returns
        -------
        tuple of float or None
            (alpha_min, alpha_max) in radians (None where there is no limit).
        """
        if mu == 0:
            return None, None
        return math.atan(delta / mu), math.atan(mu / delta)


class Paraboloid(Surface):
    """h = r² / (4 f), f the focal length: the orbit rate sqrt(g / 2f) is the same at every r (§1.6)."""

    name = "paraboloid"

    def __init__(self, focal_length: float) -> None:
        self.f = float(focal_length)
        self.scale = self.f

    def params(self) -> dict[str, Any]:
        return {"focal_length": self.f}

    def h(self, r):
        return r * r / (4 * self.f)

    def s(self, r):
        return r / (2 * self.f)

    def s2(self, r):
        return r * 0 + 1 / (2 * self.f)

    def omega0(self, g: float) -> float:
        """The rate sqrt(g / 2f) of every frictionless point-ball orbit (§1.6).

        Parameters
        ----------
        g : float
            The field's acceleration (m/s²).

        Returns
        -------
        float
            rad/s.
        """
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
        if edge == "max":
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

    def params(self) -> dict[str, Any]:
        return {"a": self.a, "b": self.b}

    def h(self, r):
        return self.k * np.sqrt(self.b**2 + r**2)

    def s(self, r):
        return self.k * r / np.sqrt(self.b**2 + r**2)

    def s2(self, r):
        return self.k * self.b**2 / (self.b**2 + r**2) ** 1.5

    def r_of_slope(self, s):
        # k r / sqrt(b² + r²) = s -> r = s b / sqrt(k² - s²): only while s < a/b.  The seed's
        # r_max = δ b² / sqrt(a² μ² - δ² b²) (§2.7) is real only if a/b > δ/μ, not "≈ b" (docs/physics.md §5).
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
                 closed: bool = False, scale: float = 1.0, source: dict[str, Any] | None = None) -> None:
        self._h, self._s, self._s2 = h, s, s2
        self.r_lo, self.r_hi, self.closed, self.scale = r_lo, r_hi, closed, scale
        self._source = source or {}

    def params(self) -> dict[str, Any]:
        return dict(self._source)

    # Out of the floating-point range a profile's values are inf or NaN, quietly: the callers check
    # finiteness and say which quantity at which radius (physics.locate), never a numpy warning.
    def h(self, r):
        with np.errstate(all="ignore"):
            return self._h(r)

    def s(self, r):
        with np.errstate(all="ignore"):
            return self._s(r)

    def s2(self, r):
        with np.errstate(all="ignore"):
            return self._s2(r)


def polynomial_profile(coeffs: Sequence[float]) -> Profile:
    """h = Σ c_k r^k, exact derivatives; valid for every r > 0.

    Parameters
    ----------
    coeffs : sequence of float
        c_0 first (SI units).

    Returns
    -------
    Profile
        The surface.
    """
    from numpy.polynomial import Polynomial

    if not coeffs:
        raise ShellError("--profile-poly needs at least one coefficient")
    p = Polynomial(np.asarray(coeffs, dtype=float))
    with np.errstate(over="ignore"):
        d1, d2 = p.deriv(), p.deriv(2)
    if not (np.all(np.isfinite(d1.coef)) and np.all(np.isfinite(d2.coef))):
        raise ShellError("--profile-poly: coefficients too large: the derivatives k c_k and k (k-1) c_k "
                         "exceed the floating-point range (about 1.8e308)")
    return Profile(p, d1, d2, source={"poly": [float(c) for c in coeffs]})


def table_profile(r: Sequence[float], h: Sequence[float], source: str | None = None) -> Profile:
    """Cubic spline (not-a-knot) through tabulated (r, h); valid on [r_first, r_last].

    Parameters
    ----------
    r, h : sequence of float
        The table (m), r increasing.
    source : str, optional
        Where the table came from, for the output document.

    Returns
    -------
    Profile
        The surface.
    """
    from scipy.interpolate import CubicSpline

    r_arr, h_arr = np.asarray(r, dtype=float), np.asarray(h, dtype=float)
    if r_arr.size < 4:
        raise ShellError(f"the profile table needs at least 4 rows, got {r_arr.size}")
    if not (np.all(np.isfinite(r_arr)) and np.all(np.isfinite(h_arr))):
        raise ShellError("the profile table contains NaN or infinite values")
    if r_arr[0] < 0 or np.any(np.diff(r_arr) <= 0):
        raise ShellError("the profile table's r column must be non-negative and strictly increasing")
    spline = CubicSpline(r_arr, h_arr)
    return Profile(spline, spline.derivative(1), spline.derivative(2), r_lo=float(r_arr[0]),
                   r_hi=float(r_arr[-1]), closed=True, scale=float(r_arr[-1]),
                   source={"table": source, "rows": int(r_arr.size)} if source else {"rows": int(r_arr.size)})


SURFACE_PARAMS: dict[str, tuple[str, ...]] = {
    "sphere": ("shell_radius",),
    "cone": ("half_angle",),
    "ellipsoid": ("a", "b"),
    "paraboloid": ("focal_length",),
    "hyperboloid": ("a", "b"),
}


OPTION_NAMES = {"a": "semi-axis-a", "b": "semi-axis-b"}  # shape parameter -> its command-line name


def option_flag(name: str) -> str:
    """The command-line option of a shape parameter (``a`` -> ``--semi-axis-a``; ``--a`` is its alias).

    Parameters
    ----------
    name : str
        The parameter (``shell_radius``, ``half_angle``, ``a``, ``b``, ``focal_length``).

    Returns
    -------
    str
        The option, e.g. ``--shell-radius``.
    """
    return "--" + OPTION_NAMES.get(name, name).replace("_", "-")


def make_surface(kind: str, shell_radius: float | None = None, half_angle: float | None = None,
                 a: float | None = None, b: float | None = None,
                 focal_length: float | None = None) -> Surface:
    """A closed-form surface from its parameters (SI units; the cone's half-angle in degrees).

    Parameters
    ----------
    kind : str
        sphere, cone, ellipsoid, paraboloid or hyperboloid.
    shell_radius, half_angle, a, b, focal_length : float, optional
        The parameters the kind needs (and no others).

    Returns
    -------
    Surface
        The surface.

    Raises
    ------
    ShellError
        For an unknown kind, a missing, foreign or out-of-range parameter, naming the command-line
        flags.
    """
    given = {"shell_radius": shell_radius, "half_angle": half_angle, "a": a, "b": b,
             "focal_length": focal_length}
    if kind not in SURFACE_PARAMS:
        raise ShellError(f"unknown surface {kind!r}; choose one of {', '.join(SURFACE_PARAMS)}")

    foreign = sorted(k for k, v in given.items() if v is not None and k not in SURFACE_PARAMS[kind])
    if foreign:
        raise ShellError(f"{', '.join(option_flag(k) for k in foreign)} does not apply to --surface {kind}")
    missing = [k for k in SURFACE_PARAMS[kind] if given[k] is None]
    if missing:
        raise ShellError(f"--surface {kind} needs {' and '.join(option_flag(k) for k in missing)}")
    for k in SURFACE_PARAMS[kind]:
        if k != "half_angle" and not (math.isfinite(given[k]) and given[k] > 0):
            raise ShellError(f"{option_flag(k)} must be a positive length, got {given[k]:g}")
    if kind == "sphere":
        return Sphere(shell_radius)
    if kind == "cone":
        if not 0 < half_angle < 90:
            raise ShellError(f"--half-angle must lie strictly between 0 and 90 degrees, got {half_angle:g}")
        return Cone(math.radians(half_angle))
    if kind == "ellipsoid":
        return Ellipsoid(a, b)
    if kind == "paraboloid":
        return Paraboloid(focal_length)
    return Hyperboloid(a, b)
