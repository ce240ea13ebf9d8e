"""Friction that holds a ball at rest relative to a rotating shell: the band [ω_min, ω_max] (ch. 2).

In the frame turning with the shell the ball is at rest; along the meridian the downhill pull of
gravity, b g sin α_r, and the uphill pull of the centrifugal force, c ω² r_c cos α, differ by a force
that something must hold.  With a ball (it can roll) that is the rolling resistance: at rest the
friction force f at the contact equals the net pull, and its moment f·a about the centre must be
balanced by the rolling-resistance moment, at most μ'·N.  So the ball stays if

    |b g sin α_r - c ω² r_c cos α| <= μ (b g cos α_r + c ω² r_c sin α),   μ = min(μ_H, μ'/a),

-- a *static* balance, in which the ball's moment of inertia plays no part (δ = 1).  The seed (ch. 2)
multiplies the two pulls by δ = 5/7 when the ball rolls (the factor of a ball *accelerating* down an
incline, (2.1)/(2.2)), which is the same as a rolling resistance 7/5 as large; and it uses the sliding
coefficient μ_G where the ball is limited by static friction μ_H.  ``theory="schroeer"`` follows the
seed, ``theory="physics"`` the balance above.

Edges: v_max² = r g (δ s + μ)/(δ - μ s) (unbounded for s >= s_max = δ/μ), v_min² = r g (δ s - μ)/(μ s + δ)
(0 for s <= s_min = μ/δ), on a planet (5.3)/(5.4).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nbody_eq.shell.constants import INERTIA_SOLID
from nbody_eq.shell.errors import ShellError


@dataclass(frozen=True)
class Friction:
    """mode: which mechanism limits the holding; delta: the seed's effective-mass factor (1 in the
    physics model); mu: the friction coefficient in use."""

    mode: str
    delta: float
    mu: float


FRICTIONLESS = Friction("frictionless", 1.0, 0.0)


def check_friction_options(mu_static: float | None, mu_sliding: float | None,
                           rolling_resistance: float | None, ball_radius: float | None, mu: float | None,
                           rolling: bool | None) -> float | None:
    """Refuse negative coefficients and mixed styles (``mu`` with ``rolling``, or material data).

    Parameters
    ----------
    mu_static, mu_sliding : float, optional
        μ_H and μ_G.
    rolling_resistance : float, optional
        μ' (a length, m).
    ball_radius : float, optional
        a (m).
    mu : float, optional
        The coefficient in use (with ``rolling``).
    rolling : bool, optional
        Whether the ball rolls (with ``mu``).

    Returns
    -------
    float or None
        μ'/a when a rolling resistance is given.
    """
    for name, val in (("mu-static", mu_static), ("mu-sliding", mu_sliding), ("mu", mu),
                      ("rolling-resistance", rolling_resistance)):
        if val is not None and not (math.isfinite(val) and val >= 0):
            raise ShellError(f"--{name} must be >= 0, got {val:g}")
    if mu is not None:
        if any(x is not None for x in (mu_static, mu_sliding, rolling_resistance)):
            raise ShellError("--mu replaces --mu-static/--mu-sliding/--rolling-resistance; give one style")
        if rolling is None:
            raise ShellError("--mu needs --rolling or --sliding")
        return None
    if rolling is not None:
        raise ShellError("--rolling/--sliding go with --mu")
    if rolling_resistance is None:
        return None
    if ball_radius is None:
        raise ShellError("--rolling-resistance (a length) needs --ball-radius")
    return rolling_resistance / ball_radius


def decide_friction(mu_static: float | None = None, mu_sliding: float | None = None,
                    rolling_resistance: float | None = None, ball_radius: float | None = None,
                    mu: float | None = None, rolling: bool | None = None, theory: str = "physics",
                    inertia_ratio: float = INERTIA_SOLID) -> list[Friction]:
    """The friction regime(s) holding a carried ball: one entry, or two when the seed leaves it open.

    * seed (ch. 2): rolling when μ'/a < μ_H (μ = μ'/a, δ = 1/(1 + J/(m a²)) = 5/7 for a solid ball),
      sliding when μ'/a > μ_H (μ = μ_G, δ = 1), both ("undecided") when equal and non-zero.
    * physics: δ = 1; with μ_H known the holding coefficient is min(μ_H, μ'/a) (mode "rolling" when the
      rolling resistance is the smaller, else "sliding"), and μ_G is not needed.

    Without μ_H: μ' alone means rolling, μ_G alone sliding; a ball without rolling resistance is held by
    nothing (frictionless).

    Parameters
    ----------
    mu_static, mu_sliding : float, optional
        μ_H and μ_G.
    rolling_resistance : float, optional
        μ' (a length, m).
    ball_radius : float, optional
        a (m).
    mu : float, optional
        The coefficient in use (with ``rolling``).
    rolling : bool, optional
        Whether the ball rolls (with ``mu``).
    theory : str
        "schroeer" (the seed's balance) or "physics".
    inertia_ratio : float
        J/(m a²) of the ball.

    Returns
    -------
    list of Friction
        The regime(s).
    """
    mu_roll = check_friction_options(mu_static, mu_sliding, rolling_resistance, ball_radius, mu, rolling)
    d_roll = 1.0 / (1.0 + inertia_ratio) if theory == "schroeer" else 1.0  # (2.1)

    def regime(mode: str, value: float) -> Friction:
        if value == 0:
            return FRICTIONLESS
        return Friction(mode, d_roll if mode == "rolling" else 1.0, value)

    if mu is not None:
        return [regime("rolling" if rolling else "sliding", mu)]
    if mu_static is None:
        if mu_roll is not None and mu_sliding is not None:
            raise ShellError("rolling or sliding? give --mu-static to decide between --rolling-resistance "
                             "and --mu-sliding")
        if mu_roll is not None:
            return [regime("rolling", mu_roll)]
        if mu_sliding is not None:
            return [regime("sliding", mu_sliding)]
        return [FRICTIONLESS]
    mu_roll = mu_roll or 0.0
    if theory != "schroeer":
        return [regime("rolling" if mu_roll <= mu_static else "sliding", min(mu_roll, mu_static))]
    if mu_roll < mu_static:
        return [regime("rolling", mu_roll)]
    if mu_sliding is None:
        raise ShellError("the ball slides (mu'/R >= mu_static): give --mu-sliding")
    if mu_roll > mu_static:
        return [regime("sliding", mu_sliding)]
    # mu'/R = mu_H != 0: the seed leaves the decision open -- both regimes
    return [Friction("undecided", d_roll, mu_roll), Friction("undecided", 1.0, mu_sliding)]


def band_accel(g: float, s: float, s_r: float, delta: float, mu: float) -> tuple[float, float]:
    """The range of the centripetal acceleration ω² r held by friction, for effective gravity g; (5.3)/(5.4)
    divided by r, ch. 2.2 when s_r = s.

    Parameters
    ----------
    g : float
        m/s².
    s, s_r : float
        The surface's slope, and against gravity.
    delta : float
        The ball's δ.
    mu : float
        The friction coefficient.

    Returns
    -------
    tuple of float
        (a_min, a_max) in m/s²; a_max = inf where unbounded.
    """
    tilt = 1.0 if s_r == s else math.sqrt((1 + s * s) / (1 + s_r * s_r))
    den = delta - mu * s
    a_max = g * tilt * (mu + s_r * delta) / den if den > 0 else math.inf
    a_min = g * tilt * (s_r * delta - mu) / (mu * s + delta)
    return max(a_min, 0.0), a_max


def slope_limits(friction: Friction, x: float, z: float, planet_radius: float | None) -> tuple[float, float]:
    """v_min = 0 for s <= s_min, v_max unbounded for s >= s_max (2.5), (2.6).  On a planet s_max = δ/μ still,
    but v_min vanishes at s_r = μ/δ, i.e. s_min = (μ/δ H - x)/(μ/δ x + H) with H = z + R_p (ch. 5.1), at
    the point (x, z) where gravity acts.

    Parameters
    ----------
    friction : Friction
        The friction regime.
    x, z : float
        The point (m).
    planet_radius : float or None
        R_p (None: a homogeneous field).

    Returns
    -------
    tuple of float
        (s_min, s_max).
    """
    d, mu = friction.delta, friction.mu
    s_max = d / mu if mu > 0 else math.inf
    q = mu / d
    if planet_radius is not None:
        H = z + planet_radius
        return (q * H - x) / (q * x + H), s_max
    return q, s_max
