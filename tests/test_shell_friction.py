"""Friction inversions: the allowed radius set {r : ω_min(r) <= target <= ω_max(r)} as a list of intervals.

Checked against a brute-force scan of the seed's own closed-form band (§2.7, typed in here) on a fine
grid, against the closed-form band edges of the cone (§3.2), and against the issue's numbers."""

import math

import numpy as np
import pytest

from nbody_eq import shell as ph

G = ph.G_STANDARD
HYP = ph.Hyperboloid(0.2, 0.1)


def hyperboloid_band_omega(r, a, b, delta, mu):
    """§2.7 closed forms, divided by r: (ω_min, ω_max)."""
    w = np.sqrt(b * b + r * r)
    up, den = r * G * (delta * a * r + mu * b * w), delta * b * w - mu * r * a
    lo = r * G * (delta * a * r - mu * b * w) / (mu * a * r + delta * b * w)
    return np.sqrt(np.maximum(lo, 0)) / r, np.where(den > 0, np.sqrt(np.abs(up / den)), np.inf) / r


def scanned_ends(a, b, delta, mu, target, hi=2.0, n=400_001):
    r = np.linspace(hi / n, hi, n)
    lo_w, hi_w = hyperboloid_band_omega(r, a, b, delta, mu)
    ok = (lo_w <= target) & (target <= hi_w)
    flips = np.nonzero(np.diff(ok.astype(int)))[0]
    return ok[0], r[flips], hi / n


@pytest.mark.parametrize("theory,delta", [("schroeer", 5 / 7), ("physics", 1.0)])
def test_hyperboloid_has_two_intervals(theory, delta):
    frictions = ph.decide_friction(mu=0.1, rolling=True, theory=theory)
    sol = ph.solve(ph.Setup(HYP, theory=theory), frictions, ph.Position("omega", 8.0))
    assert len(sol.intervals) == 2
    first_ok, flips, step = scanned_ends(0.2, 0.1, delta, 0.1, 8.0)
    assert first_ok and len(flips) == 3  # allowed from the axis, then out, in, out
    ends = [sol.intervals[0].hi, sol.intervals[1].lo, sol.intervals[1].hi]
    assert np.allclose(ends, flips, atol=2 * step, rtol=0)
    assert sol.intervals[0].lo == 0 and not sol.intervals[0].lo_closed and sol.intervals[0].hi_closed
    assert [iv.text() for iv in sol.intervals][1].startswith("[")
    # one row per band-edge end, and the rows show the target, not the frictionless rate
    assert [row["edge"] for row in sol.rows] == ["omega_min", "omega_min", "omega_max"]
    for row in sol.rows:
        assert row["omega"] == 8.0 and math.isclose(row[row["edge"]], 8.0, rel_tol=1e-12)
        assert row["omega"] != ph.orbit(ph.Setup(HYP, theory=theory), row["r"])["omega"]


def test_issue_hyperboloid_numbers_in_the_seeds_model():
    """Issue 15: (0, 0.0106] ∪ [0.2025, 0.4406] with the seed's δ = 5/7."""
    frictions = ph.decide_friction(mu=0.1, rolling=True, theory="schroeer")
    sol = ph.solve(ph.Setup(HYP, theory="schroeer"), frictions, ph.Position("omega", 8.0))
    got = [(round(iv.lo, 4), round(iv.hi, 4)) for iv in sol.intervals]
    assert got == [(0.0, 0.0106), (0.2025, 0.4406)]


def test_cone_interval_ends_equal_the_closed_forms():
    cone, fr = ph.Cone(math.radians(40)), ph.Friction("sliding", 1.0, 0.2)
    setup = ph.Setup(cone)
    sol = ph.solve(setup, [fr], ph.Position("speed", 1.3))
    (iv,) = sol.intervals
    t, v, d, mu = math.tan(cone.alpha), 1.3, 1.0, 0.2
    r_lo = (d * t - mu) * v * v / (G * (d + t * mu))  # §3.2 "r_min": v_max = v
    r_hi = (mu + d * t) * v * v / (G * (d - mu * t))  # §3.2 "r_max": v_min = v
    assert math.isclose(iv.lo, r_lo, rel_tol=1e-13) and math.isclose(iv.hi, r_hi, rel_tol=1e-13)
    assert (iv.lo_edge, iv.hi_edge) == ("v_max", "v_min") and iv.lo_closed and iv.hi_closed
    for row in sol.rows:
        assert row["v"] == 1.3


def test_finite_ball_on_a_cone_opens_at_the_domain_limit():
    """With a ball the orbit needs r > a cos α: an interval may start there (open, no band edge).  With
    s = 1/tan α < μ < 1/s, ω_min = 0 and ω_max (finite) grows without bound as the centre nears the axis."""
    cone, fr = ph.Cone(math.radians(60)), ph.Friction("sliding", 1.0, 0.8)
    setup = ph.Setup(cone, ball_radius=0.05)
    (iv,) = ph.allowed_intervals(setup, "omega", 30.0, fr)
    assert math.isclose(iv.lo, 0.05 * math.cos(cone.alpha), rel_tol=1e-12)
    assert iv.lo_edge is None and not iv.lo_closed and iv.hi_edge == "omega_max"


def test_every_radius_inside_the_band():
    """A cone's band in ω falls like 1/sqrt(r) on both edges; with μ large enough that v_max is unbounded
    everywhere (tan α <= μ/δ) and a tiny target, only v_min matters -- still an edge, not everywhere."""
    steep = ph.Cone(math.radians(5))
    sol = ph.solve(ph.Setup(steep), [ph.Friction("sliding", 1.0, 0.2)], ph.Position("omega", 1.0))
    (iv,) = sol.intervals
    assert iv.lo_edge == "omega_min" and math.isinf(iv.hi)
    flat = ph.Cone(math.radians(85))  # tan α >= δ/μ: v_min = 0 and v_max unbounded at every radius
    sol = ph.solve(ph.Setup(flat), [ph.Friction("sliding", 1.0, 12.0)], ph.Position("omega", 1.0))
    assert sol.message and "everywhere" in sol.message and not sol.rows


def test_no_radius_holds():
    """A paraboloid cut to 0.1 <= r <= 0.5 m holds the ball only near sqrt(g/2f) = 4.43 rad/s."""
    rs = np.linspace(0.1, 0.5, 41)
    cut = ph.table_profile(rs, rs**2 / (4 * 0.25))
    fr = [ph.Friction("sliding", 1.0, 0.05)]
    with pytest.raises(ph.ShellError, match="never contains"):
        ph.solve(ph.Setup(cut), fr, ph.Position("omega", 10.0))
    assert "everywhere" in ph.solve(ph.Setup(cut), fr, ph.Position("omega", 4.5)).message
    (iv,) = ph.solve(ph.Setup(cut), fr, ph.Position("omega", 4.9)).intervals
    assert iv.lo == 0.1 and iv.lo_closed and iv.lo_edge is None and iv.hi_edge == "omega_max" and iv.hi_closed


def test_undecided_regimes_each_get_intervals():
    frictions = ph.decide_friction(mu_static=0.1, mu_sliding=0.3, rolling_resistance=0.001, ball_radius=0.01,
                                   theory="schroeer")
    setup = ph.Setup(ph.Sphere(0.5), ball_radius=0.01, theory="schroeer")
    sol = ph.solve(setup, frictions, ph.Position("rpm", 60))
    assert {(iv.mode, iv.mu) for iv in sol.intervals} == {("undecided", 0.1), ("undecided", 0.3)}


def test_physics_band_is_the_static_balance():
    """δ = 1: at ω_max the centrifugal pull up the slope exceeds gravity's by exactly μ N (SPEC ch. 2
    corrected); the seed's 5/7 makes the band wider, as if the rolling resistance were 7/5 as large."""
    sph = ph.Sphere(0.5)
    phys = ph.orbit(ph.Setup(sph), 0.3, ph.decide_friction(mu=0.05, rolling=True)[0])
    seed = ph.orbit(ph.Setup(sph, theory="schroeer"), 0.3,
                    ph.decide_friction(mu=0.05, rolling=True, theory="schroeer")[0])
    alpha = math.atan(phys["slope"])
    w = phys["omega_max"]
    pull = w * w * 0.3 * math.cos(alpha) - G * math.sin(alpha)
    normal = w * w * 0.3 * math.sin(alpha) + G * math.cos(alpha)
    assert math.isclose(pull, 0.05 * normal, rel_tol=1e-12)
    wider = ph.orbit(ph.Setup(sph), 0.3, ph.Friction("rolling", 1.0, 0.05 * 7 / 5))
    assert math.isclose(seed["omega_max"], wider["omega_max"], rel_tol=1e-12)
    assert seed["omega_min"] < phys["omega_min"] < phys["omega_max"] < seed["omega_max"]
