"""Physical constants, model constants and every numerical tolerance of :mod:`nbody_eq.shell`, each with
its meaning.  Nothing here depends on anything else in the package."""

from __future__ import annotations

# --- physics ----------------------------------------------------------------------------------
G_STANDARD = 9.80665  # standard gravity, m/s^2
G_NEWTON = 6.67430e-11  # gravitational constant, m^3 kg^-1 s^-2 (CODATA 2018)
INERTIA_SOLID = 2.0 / 5.0  # J/(m a^2) of a uniform ball
INERTIA_HOLLOW = 2.0 / 3.0  # J/(m a^2) of a thin spherical shell (a ping-pong ball); the largest possible
ADDED_MASS_SPHERE = 0.5  # added-mass coefficient of a sphere in unbounded ideal fluid: m_a = C_a rho_f V

#: mean radius (m) and mass (kg) of the planets offered by name
PLANETS: dict[str, tuple[float, float]] = {
    "earth": (6.371e6, 5.9722e24),
    "moon": (1.7374e6, 7.342e22),
    "mars": (3.3895e6, 6.4171e23),
}

# --- output -----------------------------------------------------------------------------------
SCHEMA = "nbody-eq/shell/2"  # version of the JSON/JSONL/CSV contract (docs/shell.md)
JSON_DIGITS = 12  # significant digits of every float in JSON, JSONL and CSV
TABLE_DIGITS = 6  # significant digits in tables

# --- numerics ---------------------------------------------------------------------------------
EVERY_RTOL = 1e-6  # an inversion holds "at every radius" when |q(r)/target - 1| <= this on the whole grid
GRID_POINTS = 2001  # sample points when bracketing roots / interval ends on a surface's radius range
UNBOUNDED_DECADES = 6  # an unbounded range is sampled from 10^-6 to 10^6 characteristic lengths
ROOT_RTOL = 4 * 2.0**-52  # relative precision of brentq and of the bisection of interval ends
BRENTQ_XTOL = 1e-300  # brentq's absolute tolerance: none to speak of, the relative ROOT_RTOL decides
BISECTION_STEPS = 200  # upper bound on bisection steps for an interval end (reached only for denormals)
#: an interval end is named after a band edge when that edge matches the target this closely (the end is
#: found by bisection to ROOT_RTOL, so a genuine edge matches to ~1e-15; anything else is a domain limit)
EDGE_MATCH_RTOL = 1e-9
INTEGRATION_RTOL = 1e-11  # relative tolerance of the rolling ball's equations of motion (DOP853)
INTEGRATION_ATOL = 1e-13  # absolute tolerance, times the state's scale (radius, 1 rad, spin)
PLOT_SAMPLES = 400  # points of a drawn curve, whatever the number of table rows
MAX_RANGE_COUNT = 100_000  # the largest COUNT of --r-range
MAX_PROFILE_BYTES = 1_000_000  # the largest profile table read (bytes actually read, not the size claimed)
MAX_PROFILE_ROWS = 100_000  # the largest number of data rows in a profile table
