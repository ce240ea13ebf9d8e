"""A ball in a fluid-filled shell: each model against an explicit force balance on the ball.

Forces written out as vectors in the meridian plane (x outward, z up), per unit ball volume:
weight -ρ_b g ẑ; the fluid's pressure force -∇p, with p the hydrostatic pressure of a fluid turning
rigidly at ω (co-rotating: ∇p = ρ_f (-g ẑ + ω² x x̂)) or at rest (still: ∇p = -ρ_f g ẑ); the ball's
inertia ρ_b a (plus the added mass ½ ρ_f a in still fluid); the contact force along the normal.  The
steady frictionless orbit has no force left along the surface's tangent."""

import math

import numpy as np
import pytest

from nbody_eq import shell as ph

G = ph.G_STANDARD
PAR = ph.Paraboloid(0.25)
WATER = 1000.0


def tangential_residual(row, rho_f, rho_b, kind):
    """Force along the up-slope tangent left over at the row's ω (per unit volume), and the normal force."""
    w, x, s = row["omega"], row["r_m"] if "r_m" in row else row["r"], row["slope"]
    t = np.array([1.0, s]) / math.hypot(1, s)
    n = np.array([-s, 1.0]) / math.hypot(1, s)
    weight = np.array([0.0, -rho_b * G])
    grad_p = rho_f * np.array([w * w * x, -G]) if kind == "co-rotating" else rho_f * np.array([0.0, -G])
    mass = rho_b + (0.5 * rho_f if kind == "still" else 0.0)
    accel = np.array([-w * w * x, 0.0])
    contact = mass * accel - weight + grad_p  # what the shell must supply
    return float(contact @ t), float(contact @ n)


@pytest.mark.parametrize("kind", ["co-rotating", "still"])
@pytest.mark.parametrize("rho_b", [7800.0, 2500.0, 1200.0])
@pytest.mark.parametrize("ball", [None, 0.02])
def test_orbit_balances_the_forces(kind, rho_b, ball):
    setup = ph.Setup(PAR, ball_radius=ball, fluid=ph.Fluid(WATER, rho_b, kind))
    row = ph.orbit(setup, 0.15)
    f_t, f_n = tangential_residual(row, WATER, rho_b, kind)
    assert abs(f_t) < 1e-12 * abs(f_n) and f_n > 0


def test_co_rotating_rate_does_not_depend_on_the_densities():
    vacuum = ph.orbit(ph.Setup(PAR), 0.1)["omega"]
    for rho_b in (1001.0, 2500.0, 7800.0, 19300.0):
        row = ph.orbit(ph.Setup(PAR, fluid=ph.Fluid(WATER, rho_b, "co-rotating")), 0.1)
        assert math.isclose(row["omega"], vacuum, rel_tol=1e-14)
    # the friction band too: every force on the ball scales with (ρ_b - ρ_f)
    fr = ph.Friction("rolling", 1.0, 0.1)
    a = ph.orbit(ph.Setup(PAR), 0.1, fr)
    b = ph.orbit(ph.Setup(PAR, fluid=ph.Fluid(WATER, 2500.0, "co-rotating")), 0.1, fr)
    assert math.isclose(a["omega_min"], b["omega_min"]) and math.isclose(a["omega_max"], b["omega_max"])


def test_issue_numbers_steel_in_water():
    """Issue 15: steel in water on the f = 0.25 m paraboloid: the seed's 4.135 rad/s, co-rotating 4.429."""
    steel = dict(fluid_density=WATER, ball_density=7800.0)
    seed = ph.orbit(ph.Setup(PAR, fluid=ph.make_fluid(**steel, kind=None), theory="schroeer"), 0.1)
    assert round(seed["omega"], 3) == 4.135
    assert math.isclose(seed["omega"], math.sqrt(G * (1 - 1000 / 7800) / 0.5), rel_tol=1e-14)
    co = ph.orbit(ph.Setup(PAR, fluid=ph.make_fluid(**steel, kind="co-rotating")), 0.1)
    assert round(co["omega"], 3) == 4.429
    still = ph.orbit(ph.Setup(PAR, fluid=ph.make_fluid(**steel, kind="still")), 0.1)
    assert math.isclose(still["omega"], math.sqrt(G / 0.5 * 6800 / 8300), rel_tol=1e-14)


def test_lighter_ball():
    """A ping-pong ball (84 kg/m³): the seed turns the shell over (14.62 rad/s); in a co-rotating fluid
    it rises to the axis; in still fluid it circles on the turned-over shell, slowed by its added mass."""
    seed = ph.orbit(ph.Setup(PAR, fluid=ph.Fluid(WATER, 84.0), theory="schroeer"), 0.1)
    assert round(seed["omega"], 2) == 14.62 and seed["turned_over"] is True
    with pytest.raises(ph.ShellError, match="rises to the axis"):
        ph.Setup(PAR, fluid=ph.Fluid(WATER, 84.0, "co-rotating"))
    still = ph.orbit(ph.Setup(PAR, fluid=ph.Fluid(WATER, 84.0, "still")), 0.1)
    assert still["turned_over"] is True
    # mirror image of the balance: (ρ_b + ½ρ_f) ω² x = (ρ_f - ρ_b) g s
    assert math.isclose(still["omega"] ** 2 * 0.1 * (84 + 500), (1000 - 84) * G * 0.2, rel_tol=1e-13)


def test_make_fluid_refuses():
    for args, fragment in (((1000.0, None, None), "both"), ((None, None, "still"), "needs --fluid-density"),
                           ((1000.0, 1000.0, None), "as dense"), ((-1.0, 1000.0, None), "positive")):
        with pytest.raises(ph.ShellError, match=fragment):
            ph.make_fluid(*args)
    assert ph.make_fluid(None, None, None) is None
    assert ph.make_fluid(1000.0, 7800.0, None).kind == "co-rotating"
