"""Equations of motion of a ball rolling without slipping on a resting surface of revolution.

The non-holonomic Newton-Euler system, in the fixed frame, per unit ball mass (J = k m a²):

    c dv_c/dt = b g_vec + F/m,     k a² dΩ/dt = -a n × F/m,     v_c = a Ω × n   (no slip),

with n the unit normal at the contact towards the ball's centre, b the buoyancy and c the centrifugal
(inertia) coefficient of :mod:`nbody_eq.shell.fluid` (1 and 1 in vacuum).  Differentiating the
constraint and eliminating the contact force F gives the tangential acceleration

    (k + c) a_tan = b g_tan + k a (Ω × dn/dt)_tan,    a_n = a (Ω × dn/dt)·n,

and then F and dΩ/dt.  The state is y = (r, φ, Ω_x, Ω_y, Ω_z): the *contact* radius and azimuth
(the centre's velocity follows from Ω).  Conserved: E = ½ c v_c² + ½ k a² |Ω|² + b g z_c.

This is a general integrator, independent of the steady-state formulas of
:mod:`nbody_eq.shell.rolling`; the tests use it to confirm them.  Homogeneous gravity only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nbody_eq.shell.constants import G_STANDARD, INERTIA_SOLID, INTEGRATION_ATOL, INTEGRATION_RTOL
from nbody_eq.shell.surfaces import Surface

Vec = tuple[float, float, float]


def _cross(u: Vec, v: Vec) -> Vec:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _dot(u: Vec, v: Vec) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


@dataclass(frozen=True)
class RollingBall:
    """A ball of radius ``a`` rolling on ``surface`` under gravity ``g`` (m/s²)."""

    surface: Surface
    a: float
    inertia_ratio: float = INERTIA_SOLID
    g: float = G_STANDARD
    buoyancy: float = 1.0
    centrifugal: float = 1.0

    def frame(self, r: float, phi: float) -> tuple[Vec, Vec, Vec, float, float]:
        """The local frame at a contact point; t points up the meridian.

        Parameters
        ----------
        r : float
            Contact radius (m).
        phi : float
            Azimuth (rad).

        Returns
        -------
        tuple
            (n, t, e_φ, sin α, cos α).
        """
        s = float(self.surface.s(r))
        q = math.hypot(1.0, s)
        sa, ca = s / q, 1.0 / q
        c, sn = math.cos(phi), math.sin(phi)
        n = (-sa * c, -sa * sn, ca)
        t = (ca * c, ca * sn, sa)
        return n, t, (-sn, c, 0.0), sa, ca

    def centre(self, r: float, phi: float) -> Vec:
        """The ball's centre.

        Parameters
        ----------
        r : float
            Contact radius (m).
        phi : float
            Azimuth (rad).

        Returns
        -------
        numpy.ndarray
            (3,) in m.
        """
        s = float(self.surface.s(r))
        q = math.hypot(1.0, s)
        rho, z = r - self.a * s / q, float(self.surface.h(r)) + self.a / q
        return (rho * math.cos(phi), rho * math.sin(phi), z)

    def velocity(self, y) -> Vec:
        """The centre's velocity v_c = a Ω × n.

        Parameters
        ----------
        y : sequence of float
            The state (r, φ, Ω_x, Ω_y, Ω_z).

        Returns
        -------
        numpy.ndarray
            (3,) in m/s.
        """
        n = self.frame(y[0], y[1])[0]
        return tuple(self.a * x for x in _cross((y[2], y[3], y[4]), n))

    def _solve(self, y) -> tuple[float, float, Vec, Vec]:
        """(dr/dt, dφ/dt, F/m, n) at state y: the constraint solved for the contact force."""
        r, phi = y[0], y[1]
        omega: Vec = (y[2], y[3], y[4])
        a, k, c = self.a, self.inertia_ratio, self.centrifugal
        n, tt, ep, sa, ca = self.frame(r, phi)
        s, s2 = float(self.surface.s(r)), float(self.surface.s2(r))
        alpha_r = s2 / (1 + s * s)  # dα/dr
        v = tuple(a * x for x in _cross(omega, n))
        rho = r - a * sa
        stretch = (1 - a * ca * alpha_r) / ca  # |d(centre)/dr| along t
        r_dot = _dot(v, tt) / stretch
        phi_dot = _dot(v, ep) / rho
        n_dot = tuple(-alpha_r * r_dot * tt[i] - sa * phi_dot * ep[i] for i in range(3))
        w = _cross(omega, n_dot)
        w_n = _dot(w, n)
        grav = (0.0, 0.0, -self.buoyancy * self.g)
        g_n = _dot(grav, n)
        acc = tuple((grav[i] - g_n * n[i] + k * a * (w[i] - w_n * n[i])) / (k + c) + a * w_n * n[i]
                    for i in range(3))
        force = tuple(c * acc[i] - grav[i] for i in range(3))  # F/m
        return r_dot, phi_dot, force, n

    def rhs(self, t: float, y) -> list[float]:
        """The equations of motion.

        Parameters
        ----------
        t : float
            Time (s; the equations are autonomous).
        y : sequence of float
            The state (r, φ, Ω_x, Ω_y, Ω_z).

        Returns
        -------
        list of float
            dy/dt.
        """
        r_dot, phi_dot, force, n = self._solve(y)
        spin = _cross(n, force)
        return [r_dot, phi_dot, *(-x / (self.inertia_ratio * self.a) for x in spin)]

    def contact_force(self, y) -> tuple[float, float]:
        """The contact force per unit ball mass.

        Parameters
        ----------
        y : sequence of float
            The state (r, φ, Ω_x, Ω_y, Ω_z).

        Returns
        -------
        tuple of float
            (normal, tangential magnitude) in m/s².
        """
        _, _, force, n = self._solve(y)
        normal = _dot(force, n)
        tangential = math.sqrt(max(_dot(force, force) - normal * normal, 0.0))
        return normal, tangential

    def energy(self, y) -> float:
        """½ c v² + ½ k a² |Ω|² + b g z_c per unit mass.

        Parameters
        ----------
        y : sequence of float
            The state (r, φ, Ω_x, Ω_y, Ω_z).

        Returns
        -------
        float
            J/kg (conserved: a check of the integration).
        """
        v = self.velocity(y)
        z = self.centre(y[0], y[1])[2]
        om2 = y[2] ** 2 + y[3] ** 2 + y[4] ** 2
        return 0.5 * self.centrifugal * _dot(v, v) + 0.5 * self.inertia_ratio * self.a**2 * om2 \
            + self.buoyancy * self.g * z

    def state(self, r: float, speed: float, spin: float = 0.0, radial_speed: float = 0.0) -> list[float]:
        """The state at contact radius r, φ = 0, from v_c = a Ω × n, Ω = (n × v_c)/a + spin n.

        Parameters
        ----------
        r : float
            Contact radius (m).
        speed : float
            The centre's speed along e_φ (m/s).
        spin : float
            The ball's spin about the normal (rad/s).
        radial_speed : float
            The centre's speed up the meridian (m/s).

        Returns
        -------
        list of float
            y = (r, φ, Ω_x, Ω_y, Ω_z).
        """
        n, t, ep, _, _ = self.frame(r, 0.0)
        # v_c = a Ω × n: Ω = (n × v_c)/a + p n
        vel = tuple(speed * ep[i] + radial_speed * t[i] for i in range(3))
        om = tuple(x / self.a for x in _cross(n, vel))
        return [r, 0.0, *(om[i] + spin * n[i] for i in range(3))]

    def integrate(self, y0, t_end: float, samples: int = 2000, rtol: float = INTEGRATION_RTOL,
                  atol: float = INTEGRATION_ATOL) -> tuple[np.ndarray, np.ndarray]:
        """The motion from y0 (DOP853, dense output).

        Parameters
        ----------
        y0 : sequence of float
            The initial state (:meth:`state`).
        t_end : float
            The end time (s).
        samples : int
            Equally spaced times from 0 to t_end.
        rtol, atol : float
            The integrator's tolerances (INTEGRATION_RTOL, INTEGRATION_ATOL).

        Returns
        -------
        tuple of numpy.ndarray
            (t, y).
        """
        from scipy.integrate import solve_ivp

        scale = np.array([y0[0], 1.0, *([max(abs(x) for x in y0[2:])] * 3)])
        sol = solve_ivp(self.rhs, (0.0, t_end), y0, method="DOP853", rtol=rtol, atol=atol * scale,
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(sol.message)
        ts = np.linspace(0.0, t_end, samples)
        return ts, sol.sol(ts)

