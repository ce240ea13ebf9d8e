"""A finite ball: its centre and its contact point turn about the axis at one rate.

Independent evidence: the ball's centre is a point mass on the *parallel surface* (the contact point moved
by a along the normal), so its circular orbit satisfies ω² ρ = g dZ/dρ with the slope dZ/dρ of that
surface -- computed here from a finite-difference parametrisation of the centre, not from the code's
r_m = r - a s/sqrt(1+s²) and its rate formula."""

import math

import numpy as np
import pytest

from nbody_eq import shell as ph

G = ph.G_STANDARD


def centre_curve(surface, a):
    """(ρ(u), Z(u)) of the ball's centre for contact radius u, built from h alone (numerical normal)."""
    def normal(u, du=1e-7):
        dh = (float(surface.h(u + du)) - float(surface.h(u - du))) / (2 * du)
        q = math.hypot(1.0, dh)
        return -dh / q, 1.0 / q

    def centre(u):
        nx, nz = normal(u)
        return u + a * nx, float(surface.h(u)) + a * nz

    return centre


def parallel_rate(surface, a, u, du=1e-5):
    """ω of a point mass circling on the centre's surface at the centre of contact radius u."""
    centre = centre_curve(surface, a)
    (r1, z1), (r2, z2) = centre(u - du), centre(u + du)
    rho, _ = centre(u)
    return math.sqrt(G * (z2 - z1) / (r2 - r1) / rho), rho


SURFACES = [ph.Sphere(0.5), ph.Ellipsoid(0.8, 0.3), ph.Cone(math.radians(35)), ph.Paraboloid(0.25),
            ph.Hyperboloid(0.7, 0.4)]


@pytest.mark.parametrize("surface", SURFACES, ids=lambda s: s.name)
def test_rate_is_that_of_the_centre_on_the_parallel_surface(surface):
    a = 0.03
    setup = ph.Setup(surface, ball_radius=a)
    for u in (0.15, 0.25, 0.35):
        row = ph.orbit(setup, u)
        w, rho = parallel_rate(surface, a, u)
        assert math.isclose(row["r_m"], rho, rel_tol=1e-9)
        assert math.isclose(row["omega"], w, rel_tol=1e-6)
        assert math.isclose(row["v"], w * rho, rel_tol=1e-6)  # the centre's speed
        assert math.isclose(row["v_contact"], w * u, rel_tol=1e-6)  # the contact point: same rate
    # the seed's model keeps the point-ball rate at the contact radius (§1.4-1.7): a different number
    seed = ph.orbit(ph.Setup(surface, ball_radius=a, theory="schroeer"), 0.25)
    assert not math.isclose(seed["omega"], parallel_rate(surface, a, 0.25)[0], rel_tol=1e-3)
    assert math.isclose(seed["omega"], ph.orbit(ph.Setup(surface), 0.25)["omega"], rel_tol=1e-12)


def test_issue_sphere_60_rpm():
    """SPEC §6: R = 0.5 m, a = 0.05 m, 60 rpm: the centre on the sphere of radius R - a,
    cos θ = g/(ω² (R - a)), θ = 56.49°; the seed's model says 60.21° (where the ball turns at 63.2 rpm)."""
    w = 2 * math.pi
    theta = math.acos(G / (w * w * 0.45))
    sol = ph.solve(ph.Setup(ph.Sphere(0.5), ball_radius=0.05), None, ph.Position("rpm", 60))
    (row,) = sol.rows
    assert math.isclose(row["elevation"], math.degrees(theta), rel_tol=1e-12)
    assert round(row["elevation"], 2) == 56.49 and round(row["r"], 4) == 0.4169
    assert math.isclose(row["rpm"], 60, rel_tol=1e-12)
    (seed,) = ph.solve(ph.Setup(ph.Sphere(0.5), ball_radius=0.05, theory="schroeer"), None,
                       ph.Position("rpm", 60)).rows
    assert round(seed["elevation"], 2) == 60.21
    # at the seed's radius the ball really turns at 60/sqrt(1 - a/R) = 63.2 rpm
    actual = ph.orbit(ph.Setup(ph.Sphere(0.5), ball_radius=0.05), seed["r"])
    assert round(actual["rpm"], 1) == 63.2


@pytest.mark.parametrize("surface", [ph.Sphere(0.5), ph.Cone(math.radians(35))], ids=lambda s: s.name)
def test_closed_forms_through_the_parallel_surface_equal_root_finding(surface):
    a = 0.04
    closed = ph.Setup(surface, ball_radius=a)
    general = ph.Setup(ph.Profile(surface.h, surface.s, surface.s2, r_lo=surface.r_lo, r_hi=surface.r_hi,
                                  scale=surface.scale), ball_radius=a)
    for kind in ("omega", "v"):
        for u in (0.12, 0.3):
            target = ph.orbit(closed, u)[kind]
            (x,) = ph.invert(closed, kind, target)
            (y,) = ph.invert(general, kind, target)
            assert math.isclose(x, u, rel_tol=1e-11) and math.isclose(y, u, rel_tol=1e-10)
    fr = ph.Friction("sliding", 1.0, 0.2)
    if isinstance(surface, ph.Cone):  # band edges (3.2) on the parallel cone
        for edge in ("max", "min"):
            (x,) = ph.band_edge_radii(closed, "v", 1.2, fr, edge)
            (y,) = ph.band_edge_radii(general, "v", 1.2, fr, edge)
            assert math.isclose(x, y, rel_tol=1e-10)
            assert math.isclose(ph.orbit(closed, x, fr)[f"v_{edge}"], 1.2, rel_tol=1e-12)


def test_speed_inversion_targets_the_centre():
    setup = ph.Setup(ph.Sphere(0.5), ball_radius=0.05)
    (row,) = ph.solve(setup, None, ph.Position("speed", 1.5)).rows
    assert math.isclose(row["v"], 1.5, rel_tol=1e-12) and row["v_contact"] > row["v"]


def test_paraboloid_rate_depends_on_radius_for_a_finite_ball():
    """ω² = g s/r_c with r_c < r: the finite ball turns faster than sqrt(g/2f), more so further up."""
    par = ph.Paraboloid(0.25)
    w0 = par.omega0(G)
    ws = [ph.orbit(ph.Setup(par, ball_radius=0.02), r)["omega"] for r in (0.05, 0.2, 0.6)]
    assert all(w > w0 for w in ws)
    assert ph.invert(ph.Setup(par, ball_radius=0.02), "omega", w0) == []  # no longer "every radius"
    target = 1.01 * w0
    (r,) = ph.invert(ph.Setup(par, ball_radius=0.02), "omega", target)
    assert math.isclose(ph.orbit(ph.Setup(par, ball_radius=0.02), r)["omega"], target, rel_tol=1e-10)


def test_ball_that_does_not_fit():
    with pytest.raises(ph.ShellError, match="smaller"):
        ph.Setup(ph.Sphere(0.5), ball_radius=0.5)
    with pytest.raises(ph.ShellError, match="curves tighter"):  # a bump of radius < a
        ph.orbit(ph.Setup(ph.polynomial_profile([0, 0, 20]), ball_radius=0.05), 0.01)
    with pytest.raises(ph.ShellError, match="cross the axis"):  # cone: r_c = r - a cos α
        ph.orbit(ph.Setup(ph.Cone(math.radians(30)), ball_radius=0.1), 0.05)


def test_friction_band_of_a_finite_ball_balances_at_the_centre():
    """At the band edges the centre's centripetal force c ω² r_c and gravity differ by exactly μ N."""
    setup = ph.Setup(ph.Sphere(0.5), ball_radius=0.05)
    fr = ph.Friction("rolling", 1.0, 0.05)
    row = ph.orbit(setup, 0.3, fr)
    alpha = math.atan(row["slope"])
    t = np.array([math.cos(alpha), math.sin(alpha)])
    n = np.array([-math.sin(alpha), math.cos(alpha)])
    for key in ("omega_min", "omega_max"):
        w = row[key]
        need = np.array([-w * w * row["r_m"], G])  # (centripetal accel) - (gravity), per unit mass
        assert math.isclose(abs(need @ t), fr.mu * (need @ n), rel_tol=1e-10)
