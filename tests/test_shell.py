"""Point-ball physics of nbody_eq.shell: closed forms against the general profile, integration of the
equations of motion, the friction band against a direct force balance, macro shells."""

import math

import numpy as np
import pytest

from nbody_eq import shell as ph

DELTA_SEED = 5 / 7  # the seed's rolling factor (2.2), typed in independently of the code

G = ph.G_STANDARD
REL = 1e-12


def cs(f, step=1e-30):
    """Complex-step derivative: numerically independent of any closed-form slope."""
    return lambda r: np.imag(f(np.asarray(r, dtype=float) + 1j * step)) / step


def reference(surface):
    """The general profile with this surface's h(r) and complex-step derivatives, no closed forms."""
    return ph.Profile(surface.h, cs(surface.h), cs(surface.s),
                      r_lo=surface.r_lo, r_hi=surface.r_hi, scale=surface.scale)


SURFACES = {
    "sphere": ph.Sphere(0.5),
    "ellipsoid_oblate": ph.Ellipsoid(0.8, 0.3),
    "ellipsoid_prolate": ph.Ellipsoid(0.3, 0.9),
    "cone": ph.Cone(math.radians(35)),
    "paraboloid": ph.Paraboloid(0.25),
    "hyperboloid": ph.Hyperboloid(0.7, 0.4),
}


def radii(surface, n=5):
    hi = surface.r_hi if math.isfinite(surface.r_hi) else 3 * surface.scale
    return list(np.linspace(0.05, 0.95, n) * hi)


def close(a, b, rel=REL):
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=rel, abs_tol=0.0)


# --- closed forms vs the general profile ---------------------------------------------------


@pytest.mark.parametrize("name", SURFACES)
def test_slope_and_curvature_equal_complex_step(name):
    surf = SURFACES[name]
    for r in radii(surf):
        assert close(float(surf.s(r)), float(cs(surf.h)(r)))
        assert math.isclose(float(surf.s2(r)), float(cs(surf.s)(r)), rel_tol=REL, abs_tol=1e-14)


@pytest.mark.parametrize("name", SURFACES)
def test_rows_equal_general_profile(name):
    surf, ref = SURFACES[name], reference(SURFACES[name])
    for fr in (None, ph.Friction("sliding", 1.0, 0.15), ph.Friction("rolling", DELTA_SEED, 0.04)):
        for r in radii(surf):
            a = ph.orbit(ph.Setup(surf, ball_radius=0.01), r, fr)
            b = ph.orbit(ph.Setup(ref, ball_radius=0.01), r, fr)
            for key in ("h", "slope", "v", "omega", "r_m", "v_contact", "v_min", "v_max", "omega_min", "omega_max"):
                if key in b:
                    assert close(a[key], b[key]), (key, r)
            if fr is not None and name != "cone":  # closed-form limit radii vs root finding
                assert close(a["r_min"], b["r_min"], 1e-10) and close(a["r_max"], b["r_max"], 1e-10)


def seed_speed(surf, r, g=G):
    """The seed's per-surface speed formulas, transcribed: (1.3), §1.3, §1.6, (1.6)."""
    if isinstance(surf, ph.Ellipsoid):
        a, b = surf.a, surf.b
        return r * math.sqrt(b * g / (a * math.sqrt(a * a - r * r)))
    if isinstance(surf, ph.Cone):
        return math.sqrt(g * r / math.tan(surf.alpha))
    if isinstance(surf, ph.Paraboloid):
        return r * math.sqrt(g / (2 * surf.f))
    a, b = surf.a, surf.b
    return r * math.sqrt(a * g / (b * math.sqrt(b * b + r * r)))


def seed_band(surf, r, d, mu, g=G):
    """§2.3-2.7 closed forms of (v_min, v_max); None for an unbounded v_max."""
    if isinstance(surf, ph.Ellipsoid):
        a, b, w = surf.a, surf.b, math.sqrt(surf.a**2 - r * r)
        up, den = r * g * (d * b * r + mu * a * w), d * a * w - b * mu * r
        lo = r * g * (d * b * r - mu * a * w) / (mu * b * r + d * a * w)
    elif isinstance(surf, ph.Cone):
        t = math.tan(surf.alpha)
        up, den = r * g * (d + t * mu), d * t - mu
        lo = r * g * (d - mu * t) / (mu + d * t)
    elif isinstance(surf, ph.Paraboloid):
        f = surf.f
        up, den = r * g * (d * r + 2 * f * mu), 2 * f * d - mu * r
        lo = r * g * (d * r - 2 * f * mu) / (mu * r + 2 * f * d)
    else:
        a, b, w = surf.a, surf.b, math.sqrt(surf.b**2 + r * r)
        up, den = r * g * (d * a * r + mu * b * w), d * b * w - mu * r * a
        lo = r * g * (d * a * r - mu * b * w) / (mu * a * r + d * b * w)
    return math.sqrt(max(lo, 0.0)), (math.sqrt(up / den) if den > 0 else None)


@pytest.mark.parametrize("name", SURFACES)
def test_seed_speed_and_band_formulas_equal_general(name):
    surf, ref = SURFACES[name], reference(SURFACES[name])
    for r in radii(surf):
        row = ph.orbit(ph.Setup(ref), r, ph.Friction("sliding", 1.0, 0.3))
        assert close(seed_speed(surf, r), row["v"])
        vmin, vmax = seed_band(surf, r, 1.0, 0.3)
        assert close(vmin, row["v_min"]) if vmin > 0 else row["v_min"] == 0
        assert close(vmax, row["v_max"])


def test_sphere_elevation_closed_forms():
    sph = ph.Sphere(0.5)
    ref = reference(sph)
    for gam in np.radians([5, 30, 60, 85]):
        r = sph.radius * math.sin(gam)
        row = ph.orbit(ph.Setup(ref), r, ph.Friction("rolling", DELTA_SEED, 0.1))
        v, w = sph.speed_at_elevation(gam, G)
        assert close(v, row["v"]) and close(w, row["omega"])
        vmin, vmax = sph.band_at_elevation(gam, G, DELTA_SEED, 0.1)
        assert close(vmin, row["v_min"]) if vmin > 0 else row["v_min"] == 0
        assert close(vmax if math.isfinite(vmax) else None, row["v_max"])
        assert close(sph.elevation_of_omega(w, G), gam) and close(sph.elevation_of_speed(v, G), gam)
    # elevation limits tan γ = μ/δ and δ/μ (§2.1), γ_min + γ_max = 90°
    row = ph.orbit(ph.Setup(sph), 0.2, ph.Friction("sliding", 1.0, 0.2))
    assert close(math.radians(row["elevation_min"]), math.atan(0.2))
    assert close(row["elevation_min"] + row["elevation_max"], 90.0)


def test_sphere_equals_ellipsoid_with_a_equal_b():
    sph, ell = ph.Sphere(0.7), ph.Ellipsoid(0.7, 0.7)
    for fr in (None, ph.Friction("sliding", 1.0, 0.2)):
        for r in radii(sph):
            a = ph.orbit(ph.Setup(sph, ball_radius=0.02), r, fr)
            b = ph.orbit(ph.Setup(ell, ball_radius=0.02), r, fr)
            a.pop("elevation"), a.pop("elevation_min", None), a.pop("elevation_max", None)
            assert a.keys() == b.keys()
            assert all(close(a[k], b[k]) if isinstance(a[k], float) else a[k] == b[k] for k in a)
    # the seed's §1.5 special forms, and r_m = r (1 - R/R_K) (1.1)
    r = 0.4
    assert close(ph.orbit(ph.Setup(sph), r)["v"], r * math.sqrt(G / math.sqrt(0.49 - r * r)))
    assert close(ph.orbit(ph.Setup(sph, ball_radius=0.05), r)["r_m"], r * (1 - 0.05 / 0.7))


def test_polynomial_profile_equals_paraboloid():
    f = 0.25
    par, poly = ph.Paraboloid(f), ph.polynomial_profile([0, 0, 1 / (4 * f)])
    for r in (0.01, 0.1, 0.7, 3.0):
        a = ph.orbit(ph.Setup(par, ball_radius=0.005), r, ph.Friction("sliding", 1, 0.1))
        b = ph.orbit(ph.Setup(poly, ball_radius=0.005), r, ph.Friction("sliding", 1, 0.1))
        assert all(close(a[k], b[k], 1e-10 if k.startswith("r_m") else REL) if isinstance(a[k], float)
                   else a[k] == b[k] for k in a)
    w0 = par.omega0(G)
    assert ph.invert(ph.Setup(poly), "omega", w0) is ph.EVERY and ph.invert(ph.Setup(par), "omega", w0) is ph.EVERY
    assert ph.invert(ph.Setup(poly), "omega", 2 * math.pi) == [] == ph.invert(ph.Setup(par), "omega", 2 * math.pi)


# --- inversions -----------------------------------------------------------------------------


@pytest.mark.parametrize("name", SURFACES)
def test_inversions_round_trip_closed_and_general(name):
    surf, ref = SURFACES[name], reference(SURFACES[name])
    for r in radii(surf):
        row = ph.orbit(ph.Setup(surf), r)
        for kind in ("v", "omega"):
            if kind == "omega" and name == "paraboloid":
                continue
            closed, general = ph.invert(ph.Setup(surf), kind, row[kind]), ph.invert(ph.Setup(ref), kind, row[kind])
            assert len(closed) == 1 and close(closed[0], r, 1e-11), (kind, r, closed)
            assert len(general) == 1 and close(general[0], closed[0], REL), (kind, r, general)


@pytest.mark.parametrize("name", ["cone", "paraboloid"])
def test_band_edge_inversions_closed_equal_root_finding(name):
    surf, ref = SURFACES[name], reference(SURFACES[name])
    fr = ph.Friction("sliding", 1.0, 0.2)
    for v in (0.5, 1.3, 2.5):
        for edge in ("max", "min"):
            closed = ph.band_edge_radii(ph.Setup(surf), "v", v, fr, edge)
            general = ph.band_edge_radii(ph.Setup(ref), "v", v, fr, edge)
            assert len(closed) == len(general) == 1
            assert close(closed[0], general[0], REL)
            row = ph.orbit(ph.Setup(surf), closed[0], fr)
            assert close(row["v_" + edge], v, 1e-12)


def test_profile_table_round_trip(tmp_path):
    rs = np.linspace(0, 0.5, 26)
    prof = ph.table_profile(rs, rs**2 / (4 * 0.25))
    row = ph.orbit(ph.Setup(prof), 0.3)
    assert math.isclose(row["v"], ph.orbit(ph.Setup(ph.Paraboloid(0.25)), 0.3)["v"], rel_tol=1e-9)
    assert close(ph.invert(ph.Setup(prof), "v", row["v"])[0], 0.3, 1e-10)


def test_sphere_omega_inversion_has_threshold():
    sph = ph.Sphere(1.0)
    assert ph.invert(ph.Setup(sph), "omega", 0.99 * math.sqrt(G)) == []  # ω² must exceed g/R_K
    assert ph.invert(ph.Setup(reference(sph)), "omega", 0.99 * math.sqrt(G)) == []


# --- frictionless check by integration ------------------------------------------------------


def radial_drift(surf, r0, v0, revolutions=10):
    """Point mass on z = h(r): L = ½(ṙ²(1+s²) + r²θ̇²) - g h, ℓ = r²θ̇ conserved, so
    r̈ (1 + s²) = ℓ²/r³ - g s - ṙ² s h''.  Returns max |r - r0| / r0."""
    from scipy.integrate import solve_ivp

    ell = r0 * v0

    def rhs(t, y):
        r, rd = y
        s, s2 = float(surf.s(r)), float(surf.s2(r))
        return [rd, (ell**2 / r**3 - G * s - rd * rd * s * s2) / (1 + s * s)]

    t_end = revolutions * 2 * math.pi * r0 / v0
    sol = solve_ivp(rhs, (0, t_end), [r0, 0.0], method="DOP853", rtol=1e-12, atol=1e-14 * r0,
                    dense_output=True)
    rs = sol.sol(np.linspace(0, t_end, 4000))[0]
    return float(np.max(np.abs(rs - r0)) / r0)


@pytest.mark.parametrize("name", SURFACES)
def test_integration_keeps_radius_at_computed_speed(name):
    surf = SURFACES[name]
    r0 = radii(surf, 3)[1]
    v = ph.orbit(ph.Setup(surf), r0)["v"]
    assert radial_drift(surf, r0, v) < 1e-6
    assert radial_drift(surf, r0, 1.01 * v) > 1e-4


# --- friction band --------------------------------------------------------------------------


def force_components(r, h, s, v, field):
    """Per unit mass, in the meridian plane (x outward, z up): gravity and centrifugal force
    resolved along the up-slope tangent and the inward normal.  Returns (F_z, Z_z, N)."""
    t = np.array([1.0, s]) / math.hypot(1, s)
    n = np.array([-s, 1.0]) / math.hypot(1, s)
    if field.is_planet:
        pos = np.array([r, h + field.planet_radius])  # from the planet's centre
        grav = -ph.G_NEWTON * field.planet_mass * pos / np.linalg.norm(pos) ** 3
    else:
        grav = np.array([0.0, -field.g])
    cent = np.array([v * v / r, 0.0])
    return -grav @ t, cent @ t, -(grav + cent) @ n


FIELDS = [ph.Field(), ph.Field(planet_radius=3.0, planet_mass=3.0**2 * G / ph.G_NEWTON)]


@pytest.mark.parametrize("field", FIELDS, ids=["homogeneous", "small-planet"])
@pytest.mark.parametrize("name", SURFACES)
def test_band_edges_balance_tangential_forces(name, field):
    surf = SURFACES[name]
    for fr in (ph.Friction("sliding", 1.0, 0.25), ph.Friction("rolling", DELTA_SEED, 0.08)):
        for r in radii(surf):
            row = ph.orbit(ph.Setup(surf, field), r, fr)
            for edge in ("v_min", "v_max"):
                v = row[edge]
                if v is None or v == 0:
                    continue
                F_z, Z_z, N = force_components(r, row["h"], row["slope"], v, field)
                # |F_z - Z_z| = F_R + Z_R with the seed's δ on the driving components (ch. 2)
                assert math.isclose(fr.delta * abs(F_z - Z_z), fr.mu * N, rel_tol=1e-9)
                assert (Z_z > F_z) == (edge == "v_max")
            F_z, Z_z, _ = force_components(r, row["h"], row["slope"], row["v"], field)
            assert math.isclose(F_z, Z_z, rel_tol=1e-9)  # the frictionless orbit balances exactly


@pytest.mark.parametrize("name", SURFACES)
def test_band_collapses_as_mu_vanishes(name):
    surf = SURFACES[name]
    for r in radii(surf):
        v = ph.orbit(ph.Setup(surf), r)["v"]
        exact = ph.orbit(ph.Setup(surf), r, ph.Friction("sliding", 1.0, 0.0))
        assert close(exact["v_min"], v, 1e-14) and close(exact["v_max"], v, 1e-14)
        widths = []
        for mu in (1e-3, 1e-6, 1e-9):
            row = ph.orbit(ph.Setup(surf), r, ph.Friction("rolling", DELTA_SEED, mu))
            assert row["v_min"] < v < row["v_max"]
            widths.append((row["v_max"] - row["v_min"]) / v)
        assert widths[0] > widths[1] > widths[2] and widths[2] < 1e-7


# --- the seed's slips (SPEC §5) -------------------------------------------------------------


def test_hyperboloid_r_max_exists_only_if_a_over_b_exceeds_delta_over_mu():
    d, mu = 1.0, 0.1  # δ/μ = 10
    steep = ph.Hyperboloid(12.0, 1.0)  # a/b = 12 > 10
    r_min, r_max = ph.limit_radii(ph.Setup(steep), ph.Friction("sliding", d, mu))
    a, b = 12.0, 1.0
    assert close(r_max, d * b * b / math.sqrt(a * a * mu * mu - d * d * b * b))
    assert close(r_min, mu * b * b / math.sqrt(a * a * d * d - mu * mu * b * b))
    row = ph.orbit(ph.Setup(steep), 1.01 * r_max, ph.Friction("sliding", d, mu))
    assert row["v_max"] is None
    # the seed's "r_max ≈ b for small μ" is wrong: with a/b <= δ/μ there is no upper limit at all
    for hyp in (ph.Hyperboloid(1.0, 1.0), ph.Hyperboloid(10.0, 1.0)):
        assert ph.limit_radii(ph.Setup(hyp), ph.Friction("sliding", d, mu))[1] is None
        assert ph.orbit(ph.Setup(hyp), 1e4, ph.Friction("sliding", d, mu))["v_max"] is not None
    assert ph.orbit(ph.Setup(ph.Hyperboloid(1.0, 1.0)), 1.0, ph.Friction("sliding", d, mu))["r_max"] is None


def test_cone_angle_limits_mean_what_r_min_and_r_max_mean():
    """alpha_min, like r_min, is where v_min reaches 0 (s = mu/delta); alpha_max, like r_max, where v_max
    becomes unbounded (s = delta/mu).  A cone's slope falls as its half-angle grows."""
    d, mu = 1.0, 0.3
    fr = ph.Friction("sliding", d, mu)
    alpha_min, alpha_max = ph.Cone(1.0).angle_limits(d, mu)
    assert close(math.tan(alpha_min), d / mu) and close(math.tan(alpha_max), mu / d)

    def band_at(alpha):
        row = ph.orbit(ph.Setup(ph.Cone(alpha)), 0.5, fr)
        return row["v_min"], row["v_max"]

    assert band_at(0.99 * alpha_max)[1] is None  # steeper than alpha_max: v_max unbounded, as beyond r_max
    assert band_at(1.01 * alpha_min)[0] == 0.0  # flatter than alpha_min: v_min = 0, as below r_min
    vmin, vmax = band_at(0.5 * (alpha_min + alpha_max))
    assert 0 < vmin < vmax < math.inf
    # the same meaning on a surface with radii: on a sphere v_min = 0 below r_min, v_max unbounded beyond r_max
    sph = ph.Setup(ph.Sphere(1.0))
    r_min, r_max = ph.limit_radii(sph, fr)
    assert ph.orbit(sph, 0.99 * r_min, fr)["v_min"] == 0 and ph.orbit(sph, 1.01 * r_max, fr)["v_max"] is None
    row = ph.orbit(ph.Setup(ph.Cone(0.7)), 0.5, fr)
    assert math.isclose(row["alpha_min"], math.degrees(alpha_min)) and row["alpha_max"] < row["alpha_min"]


# --- macro shells ---------------------------------------------------------------------------


def planet_with_surface_gravity(radius, g=G):
    return ph.Field(planet_radius=radius, planet_mass=g * radius**2 / ph.G_NEWTON)


@pytest.mark.parametrize("name", SURFACES)
def test_macro_reduces_to_homogeneous(name):
    surf = SURFACES[name]
    fr = ph.Friction("sliding", 1.0, 0.2)
    r = radii(surf, 3)[1]
    hom = ph.orbit(ph.Setup(surf), r, fr)
    errors = []
    for Rp in (1e4, 1e7, 1e10):
        mac = ph.orbit(ph.Setup(surf, planet_with_surface_gravity(Rp)), r, fr)
        errors.append(max(abs(mac[k] / hom[k] - 1) for k in ("v", "omega", "v_min", "v_max", "g_eff")
                          if hom[k]))
        assert math.isclose(mac["s_r"], hom["slope"], rel_tol=10 * r / Rp + 1e-14)
    assert errors[0] > errors[1] > errors[2] or errors[2] < 1e-12
    assert errors[2] < 1e-8


@pytest.mark.slow
def test_macro_sphere_closed_forms_equal_general_macro():
    RK, Rp = 2.0, 5.0
    field = planet_with_surface_gravity(Rp)
    sph = ph.Sphere(RK)
    for gam in np.radians([10, 40, 70]):
        for d, mu in ((1.0, 0.0), (1.0, 0.2), (DELTA_SEED, 0.05)):
            closed = ph.macro_sphere(gam, RK, Rp, field.planet_mass, d, mu)
            row = ph.orbit(ph.Setup(reference(sph), field), RK * math.sin(gam), ph.Friction("x", d, mu))
            assert close(closed["g"], row["g_eff"], 1e-12) and close(closed["v"], row["v"], 1e-12)
            assert close(closed["omega"], row["omega"], 1e-12)
            assert close(math.tan(closed["alpha"]), row["s_r"], 1e-12)
            assert close(closed["v_min"], row["v_min"], 1e-12) if row["v_min"] else closed["v_min"] == 0
            assert close(closed["v_max"] if math.isfinite(closed["v_max"]) else None, row["v_max"], 1e-12)


def test_macro_inversion_round_trip():
    field = ph.Field(planet_radius=1.0, planet_mass=G / ph.G_NEWTON)
    for surf in (ph.Paraboloid(0.25), ph.Cone(0.6), ph.Sphere(0.5)):
        r = 0.2
        row = ph.orbit(ph.Setup(surf, field), r)
        roots = ph.invert(ph.Setup(surf, field), "v", row["v"])
        assert any(close(x, r, 1e-10) for x in roots)
    # the paraboloid's rate depends on r on a small planet: it is no longer "every radius"
    par = ph.Paraboloid(0.25)
    w = ph.orbit(ph.Setup(par, field), 0.2)["omega"]
    roots = ph.invert(ph.Setup(par, field), "omega", w)
    assert roots is not ph.EVERY and any(close(x, 0.2, 1e-10) for x in roots)


# --- friction decision -------------------------------------------------------------------------


def test_decide_friction_as_the_seed_does():
    seed = {"theory": "schroeer"}
    assert ph.decide_friction(**seed) == [ph.FRICTIONLESS]
    (roll,) = ph.decide_friction(mu_static=0.5, mu_sliding=0.3, rolling_resistance=0.001, ball_radius=0.01, **seed)
    assert roll.mode == "rolling" and roll.delta == 5 / 7 and close(roll.mu, 0.1)
    (slide,) = ph.decide_friction(mu_static=0.05, mu_sliding=0.3, rolling_resistance=0.001, ball_radius=0.01, **seed)
    assert slide.mode == "sliding" and slide.delta == 1 and slide.mu == 0.3
    both = ph.decide_friction(mu_static=0.1, mu_sliding=0.3, rolling_resistance=0.001, ball_radius=0.01, **seed)
    assert [f.mode for f in both] == ["undecided"] * 2 and {f.delta for f in both} == {5 / 7, 1.0}
    assert ph.decide_friction(mu=0.2, rolling=False, **seed) == [ph.Friction("sliding", 1.0, 0.2)]
    # (2.1) with another moment of inertia: delta = 1/(1 + J/(m a^2))
    (hollow,) = ph.decide_friction(mu=0.1, rolling=True, inertia_ratio=2 / 3, **seed)
    assert close(hollow.delta, 3 / 5)
    for bad in (dict(mu=-0.1, rolling=True), dict(mu_sliding=-1), dict(mu=0.1),
                dict(rolling_resistance=0.001)):
        with pytest.raises(ph.ShellError):
            ph.decide_friction(**bad, **seed)


def test_decide_friction_physics_holds_with_the_smaller_limit():
    """At rest the friction force equals the net pull and its moment is carried by rolling resistance:
    the ball stays while |pull| <= min(mu_H, mu'/a) N; mu_G plays no part, delta = 1."""
    (roll,) = ph.decide_friction(mu_static=0.5, rolling_resistance=0.001, ball_radius=0.01)
    assert roll == ph.Friction("rolling", 1.0, roll.mu) and close(roll.mu, 0.1)
    (slide,) = ph.decide_friction(mu_static=0.05, rolling_resistance=0.001, ball_radius=0.01)
    assert slide == ph.Friction("sliding", 1.0, 0.05)
    (equal,) = ph.decide_friction(mu_static=0.1, mu_sliding=0.3, rolling_resistance=0.001, ball_radius=0.01)
    assert close(equal.mu, 0.1) and equal.delta == 1.0
    # a ball without rolling resistance is held by nothing
    assert ph.decide_friction(mu_static=0.5) == [ph.FRICTIONLESS]
    assert ph.decide_friction(mu=0.1, rolling=True) == [ph.Friction("rolling", 1.0, 0.1)]
