"""The rolling ball: the steady orbit of :mod:`nbody_eq.shell.rolling` against an integration of the
non-holonomic Newton-Euler equations (:mod:`nbody_eq.shell.dynamics`, solve_ivp DOP853).

The integrator knows nothing of the steady-state formula: it is the vector system m dv/dt = F + m g,
J dΩ/dt = -a n × F with the no-slip constraint, solved for F at every step.  The steady speed is measured
from the integration itself: started at speed v, the ball's mean radius drifts up or down in proportion
to v - v*, and the zero of that drift (a secant through two speeds 1e-4 either side) is v*."""

import math

import numpy as np
import pytest

from nbody_eq import shell as ph
from nbody_eq.shell.dynamics import RollingBall

G = ph.G_STANDARD
A = 0.02  # ball radius (m)
CASES = {  # surface, contact radius
    "sphere": (ph.Sphere(0.5), 0.3),
    "cone": (ph.Cone(math.radians(35)), 0.3),
    "paraboloid": (ph.Paraboloid(0.25), 0.2),
}


def model_row(surface, r0, **kw):
    return ph.orbit(ph.Setup(surface, ball_radius=A, motion="rolling", **kw), r0)


def mean_drift(ball, r0, v, t_end):
    """Time-mean of (r(t) - r0)/r0 over [0, t_end], started at speed v with no spin about the normal."""
    _, ys = ball.integrate(ball.state(r0, v), t_end, samples=1500)
    return float(np.mean(ys[0] - r0) / r0)


def measured_steady_speed(ball, r0, v_guess, t_end, eps=1e-4):
    lo, hi = v_guess * (1 - eps), v_guess * (1 + eps)
    m_lo, m_hi = mean_drift(ball, r0, lo, t_end), mean_drift(ball, r0, hi, t_end)
    assert m_lo < 0 < m_hi  # slower sinks, faster climbs
    return lo - m_lo * (hi - lo) / (m_hi - m_lo)


@pytest.mark.parametrize("name", CASES)
def test_integration_confirms_the_steady_rolling_speed(name):
    """Acceptance: the default rolling model's steady speed agrees with the equations of motion to 1e-6."""
    surface, r0 = CASES[name]
    row = model_row(surface, r0)
    ball = RollingBall(surface, A)
    t_end = 3 * row["period"]
    v_star = measured_steady_speed(ball, r0, row["v"], t_end)
    assert abs(v_star / row["v"] - 1) < 1e-6, (v_star, row["v"])
    # the frictionless speed sqrt(g r_m s) -- the seed's for a rolling ball -- is far from it
    free = ph.orbit(ph.Setup(surface, ball_radius=A), r0)["v"]
    assert math.isclose(row["v"] / free, math.sqrt(5 / 7), rel_tol=1e-12)
    assert abs(mean_drift(ball, r0, free, t_end)) > 1e-2


@pytest.mark.parametrize("name", CASES)
def test_steady_state_stays_and_a_disturbance_stays_small(name):
    surface, r0 = CASES[name]
    row = model_row(surface, r0)
    ball = RollingBall(surface, A)
    t_end = 4 * row["period"]
    ts, ys = ball.integrate(ball.state(r0, row["v"]), t_end)
    assert np.max(np.abs(ys[0] - r0)) < 1e-9 * r0
    assert math.isclose(ys[1][-1] / t_end, row["omega"], rel_tol=1e-9)  # the rate of the table row
    # a kick: 1 % more speed and a little radial speed; the orbit oscillates about a nearby circle
    y0 = ball.state(r0, 1.01 * row["v"], radial_speed=0.005 * row["v"])
    ts, ys = ball.integrate(y0, 20 * row["period"], samples=6000)
    dev = np.abs(ys[0] - r0) / r0
    half = len(ts) // 2
    assert 1e-4 < dev.max() < 0.1
    assert dev[half:].max() < 1.5 * dev[:half].max()  # bounded: no growth
    energy = [ball.energy(y) for y in ys.T[:: len(ts) // 20]]
    assert np.ptp(energy) < 1e-9 * abs(energy[0])


@pytest.mark.parametrize("name", CASES)
def test_friction_needed_equals_the_contact_force_of_the_integrator(name):
    surface, r0 = CASES[name]
    row = model_row(surface, r0)
    ball = RollingBall(surface, A)
    normal, tangential = ball.contact_force(ball.state(r0, row["v"]))
    assert math.isclose(row["mu_needed"], tangential / normal, rel_tol=1e-10)
    s = row["slope"]
    assert math.isclose(row["mu_needed"], 2 * s / (7 + 5 * s * s), rel_tol=1e-12)  # k s/(1+k+s²), k = 2/5


def test_ball_spin_about_the_normal_is_conserved_on_a_sphere():
    """A property of rolling on a sphere (the torque from the contact is perpendicular to n): a check of
    the integrator itself, on a disturbed orbit with spin."""
    surface, r0 = CASES["sphere"]
    row = model_row(surface, r0)
    ball = RollingBall(surface, A)
    y0 = ball.state(r0, 0.9 * row["v"], spin=3.0, radial_speed=0.1)
    _, ys = ball.integrate(y0, 5 * row["period"], samples=50)
    spins = [np.dot(y[2:], ball.frame(y[0], y[1])[0]) for y in ys.T]
    assert np.ptp(spins) < 1e-8 * 3.0 and math.isclose(spins[0], 3.0, rel_tol=1e-12)


@pytest.mark.parametrize("kw,ball_kw", [
    (dict(inertia_ratio=2 / 3), dict(inertia_ratio=2 / 3)),
    (dict(fluid=ph.Fluid(1000.0, 2500.0, "still")),
     dict(buoyancy=1 - 1000 / 2500, centrifugal=1 + 0.5 * 1000 / 2500)),
], ids=["thin-walled", "still-water"])
def test_other_balls_and_still_fluid(kw, ball_kw):
    """ω² r_m = b g s / (c + k): a thin-walled ball (k = 2/3), and glass in still water (buoyancy, added mass)."""
    surface, r0 = CASES["sphere"]
    row = model_row(surface, r0, **kw)
    ball = RollingBall(surface, A, **ball_kw)
    v_star = measured_steady_speed(ball, r0, row["v"], 3 * row["period"])
    assert abs(v_star / row["v"] - 1) < 1e-6


def test_rolling_resistance_slows_the_ball_as_the_energy_balance_says():
    """Power lost to the resisting moment μ' N at spin v/a: d/dt ½ (c + k) m v² = -μ' N v / a."""
    surface, r0 = CASES["cone"]
    setup = ph.Setup(surface, ball_radius=A, motion="rolling",
                     contact=ph.rolling_contact(rolling_resistance=1e-4, ball_radius=A))
    row = ph.orbit(setup, r0)
    alpha = math.atan(row["slope"])
    a_c = row["omega"] ** 2 * row["r_m"]
    normal = G * math.cos(alpha) + a_c * math.sin(alpha)  # N/m from the steady orbit
    assert math.isclose(row["decel"], (1e-4 / A) * normal / (1 + 2 / 5), rel_tol=1e-12)


def test_rolling_contact_refuses_a_sliding_ball():
    for kw in (dict(mu=0.1, rolling=False), dict(mu_sliding=0.2),
               dict(mu_static=0.01, rolling_resistance=0.001, ball_radius=0.02)):
        with pytest.raises(ph.ShellError, match="slid"):
            ph.rolling_contact(**kw)
    with pytest.raises(ph.ShellError, match="not in Schröer"):
        ph.Setup(ph.Sphere(0.5), motion="rolling", theory="schroeer")
    with pytest.raises(ph.ShellError, match="still"):
        ph.Setup(ph.Sphere(0.5), motion="rolling", fluid=ph.Fluid(1000.0, 7800.0, "co-rotating"))


def test_rolling_inversion_and_slip_flag():
    setup = ph.Setup(ph.Paraboloid(0.25), motion="rolling", contact=ph.RollingContact(mu_static=0.1))
    w = math.sqrt(5 / 7 * G / 0.5)  # point ball on a paraboloid: one rate for every radius
    assert ph.invert(setup, "omega", w) is ph.EVERY
    rows = ph.solve(setup, None, ph.Position("r_range", (0.1, 0.7, 4))).rows
    # mu_needed = 2 s/(7 + 5 s²) rises with the slope s = r/2f up to s = sqrt(7/5)
    assert [row["slips"] for row in rows] == [row["mu_needed"] > 0.1 for row in rows]
    assert rows[0]["slips"] is False and rows[-1]["slips"] is True
