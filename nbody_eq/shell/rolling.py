"""A ball rolling without slipping around a shell at rest: the steady circular orbit (Newton-Euler).

Ball of radius a, mass m, moment of inertia J = k m a² (k = 2/5 solid, 2/3 thin-walled), centre
circling at radius r_c with rate ω.  Unit vectors at the contact: n along the normal towards the centre,
t up the meridian, e_φ along the orbit; tan α = s.  Rolling without slipping on the resting surface,
v_c + Ω × (-a n) = 0, makes the ball's angular velocity Ω = p n - (ω r_c / a) t, with p the spin about
the normal.  In a steady orbit both components are constant while n and t turn with ω about the axis,
so dΩ/dt = ω ẑ × Ω = ω (-(ω r_c/a) cos α - p sin α) e_φ -- the gyroscopic rate of change of the rolling
spin.  Euler's equation J dΩ/dt = (-a n) × F needs the friction component f_t along t:

    f_t = k m ω (ω r_c cos α + a p sin α),

while Newton's equation along t gives f_t = m (b g sin α_r - c ω² r_c cos α) (buoyancy b, centrifugal
coefficient c, see :mod:`nbody_eq.shell.fluid`).  With no spin about the normal (p = 0, the state a ball
reaches when set rolling without twisting; on a sphere Ω·n is conserved) the two give

    ω² r_c = b g s / (c + k)          (homogeneous field; 5/7 g s for a solid ball in vacuum)

-- a single speed, *slower* than the frictionless √(g r_c s) by √(1/(1+k)), and the friction needed
f_t/N = k s / (c + k + c s²) (vacuum: 2 s/(7 + 5 s²), at most 0.169 for a solid ball).  A spin p ≠ 0
shifts the orbit: ω² r_c (c + k) + k a p ω s = b g s (not offered on the command line).

Rolling resistance μ' (moment μ' N against the rolling) does not hold the height of a rolling ball; it
takes speed: dv/dt = -(μ'/a) (N/m) / (c + k), and adds |f_φ|/N = (μ'/a) c/(c + k) to the friction needed.
The steady state is checked by integrating the non-holonomic equations of motion
(:mod:`nbody_eq.shell.dynamics`) in ``tests/test_shell_rolling.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from nbody_eq.shell.errors import ShellError
from nbody_eq.shell.friction import check_friction_options


@dataclass(frozen=True)
class RollingContact:
    """What the friction data say about a rolling ball: μ_H to check against the friction needed, and
    the rolling resistance μ'/a that slows it down (None when not given)."""

    mu_static: float | None = None
    mu_roll: float | None = None


def rolling_contact(mu_static: float | None = None, mu_sliding: float | None = None,
                    rolling_resistance: float | None = None, ball_radius: float | None = None,
                    mu: float | None = None, rolling: bool | None = None) -> RollingContact:
    """The friction options read for a ball rolling around a resting shell.

    Parameters
    ----------
    mu_static, mu_sliding : float, optional
        μ_H and μ_G.
    rolling_resistance : float, optional
        μ' (m).
    ball_radius : float, optional
        a (m).
    mu : float, optional
        The coefficient in use (with ``rolling``).
    rolling : bool, optional
        Whether the ball rolls.

    Returns
    -------
    RollingContact
        What the contact offers.
    """
    mu_roll = check_friction_options(mu_static, mu_sliding, rolling_resistance, ball_radius, mu, rolling)
    sliding = ("a sliding ball loses speed to friction: no steady orbit in a resting shell "
               "(--motion rolling is for a ball that rolls)")
    if mu is not None:
        if not rolling:
            raise ShellError(sliding)
        return RollingContact(mu_roll=mu)
    if mu_sliding is not None and (mu_static is None or (mu_roll is not None and mu_roll > mu_static)):
        raise ShellError(sliding)
    if mu_static is not None and mu_roll is not None and mu_roll > mu_static:
        raise ShellError(f"mu'/a = {mu_roll:g} exceeds mu_static = {mu_static:g}: the ball slides, "
                         "no steady orbit in a resting shell")
    return RollingContact(mu_static=mu_static, mu_roll=mu_roll)


def friction_needed(a_c: float, g: float, s: float, s_r: float, buoyancy: float, centrifugal: float,
                    inertia_ratio: float, mu_roll: float | None = None) -> tuple[float, float]:
    """The steady rolling orbit's needs: the static friction coefficient the contact must offer, and the
    normal force per unit ball mass.  Signs are taken for the shell the ball presses on (a turned-over
    shell when b < 0).

    Parameters
    ----------
    a_c : float
        Centripetal acceleration ω² r_c (m/s²).
    g : float
        Gravity (m/s²).
    s, s_r : float
        The surface's slope, and against gravity.
    buoyancy : float
        b: the weight net of buoyancy, per unit mass of g.
    centrifugal : float
        c: the coefficient of m ω² r_c.
    inertia_ratio : float
        J/(m a²).
    mu_roll : float, optional
        μ'/a.

    Returns
    -------
    tuple of float
        (|f|/N, N/m).
    """
    b, c, k = abs(buoyancy), abs(centrifugal), inertia_ratio
    cos_a, sin_a = 1 / math.hypot(1, s), s / math.hypot(1, s)
    cos_r = 1 / math.hypot(1, s_r)
    f_t = k * a_c * cos_a  # Euler, p = 0; equals b g sin α_r - c a_c cos α in the steady state
    normal = b * g * cos_r + c * a_c * sin_a
    f_phi = (mu_roll or 0.0) * normal * c / (c + k)
    return math.hypot(f_t, f_phi) / normal, normal


def deceleration(normal: float, centrifugal: float, inertia_ratio: float, mu_roll: float) -> float:
    """How fast a ball rolling against rolling resistance slows.

    Parameters
    ----------
    normal : float
        N/m (m/s²).
    centrifugal : float
        c of the balance.
    inertia_ratio : float
        J/(m a²).
    mu_roll : float
        μ'/a.

    Returns
    -------
    float
        dv/dt (m/s², positive = slowing).
    """
    return mu_roll * normal / (abs(centrifugal) + inertia_ratio)
