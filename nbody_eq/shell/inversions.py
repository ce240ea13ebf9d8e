"""Which radii answer a question (seed ch. 3): a position given directly, or the radii -- and, with
friction, the radius *intervals* -- where the ball turns at a given rate or speed.

Targets always refer to the ball's own motion: ``omega`` its rate about the axis, ``v`` the speed of its
centre (for a point ball, of the ball).  Closed forms of ch. 3 are used where the surface has them
(homogeneous field; a finite ball through the parallel surface of the sphere and the cone), otherwise
the general formula is root-found (:mod:`nbody_eq.shell.roots`).  With friction the answer is the set
{r : q_min(r) <= target <= q_max(r)}, a union of intervals (two or more on a hyperboloid, say), each
end either a band edge (closed) or the end of the surface / of the orbit's domain (open).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from nbody_eq.shell.constants import EDGE_MATCH_RTOL, EVERY_RTOL, MAX_RANGE_COUNT
from nbody_eq.shell.errors import NO_VALUE, RAISE, ShellError, no_value
from nbody_eq.shell.friction import FRICTIONLESS, Friction
from nbody_eq.shell.physics import Setup, band_limits, locate, omega_of, orbit, quantity
from nbody_eq.shell.roots import grid, roots, safe, true_sets
from nbody_eq.shell.surfaces import EVERY, Paraboloid, Radii, Sphere, _Every

POSITIONS = ("r", "r_range", "elevation", "speed", "omega", "rpm")
UNITS = {"speed": "m/s", "omega": "rad/s", "rpm": "rpm"}


@dataclass(frozen=True)
class Position:
    """What the user asked: ``kind`` one of :data:`POSITIONS`; ``value`` a number, or (start, stop,
    count) for ``r_range``."""

    kind: str
    value: Any

    @property
    def is_inversion(self) -> bool:
        return self.kind in ("speed", "omega", "rpm")

    @property
    def target_kind(self) -> str:
        """'v' or 'omega': the row quantity an inversion matches."""
        return "v" if self.kind == "speed" else "omega"

    @property
    def target(self) -> float:
        """The target in SI units (rad/s for an rpm)."""
        return self.value * math.pi / 30 if self.kind == "rpm" else self.value

    def shown(self) -> str:
        """The position as typed, with its unit.

        Returns
        -------
        str
            Value and unit.
        """
        return f"{self.value:g} {UNITS[self.kind]}"


@dataclass
class Interval:
    """Allowed contact radii [lo, hi] for one friction regime; ``lo_edge``/``hi_edge`` name the band edge
    at that end ('omega_max', 'v_min', ...), None at the end of the surface or of the orbit's domain."""

    mode: str
    mu: float
    lo: float
    hi: float
    lo_edge: str | None
    hi_edge: str | None
    lo_closed: bool
    hi_closed: bool

    def text(self) -> str:
        """The interval in mathematical notation, ``[lo, hi)`` and the like.

        Returns
        -------
        str
            The text.
        """
        hi = "∞" if math.isinf(self.hi) else f"{self.hi:.6g}"
        return f"{'[' if self.lo_closed else '('}{self.lo:.6g}, {hi}{']' if self.hi_closed else ')'}"

    def as_dict(self) -> dict[str, Any]:
        """The interval as the document holds it.

        Returns
        -------
        dict
            Mode, μ, ends (None for an unbounded upper end), what each end is and whether it is included.
        """
        return {"mode": self.mode, "mu": self.mu, "r_lo": self.lo,
                "r_hi": None if math.isinf(self.hi) else self.hi, "lo_edge": self.lo_edge,
                "hi_edge": self.hi_edge, "lo_closed": self.lo_closed, "hi_closed": self.hi_closed}


@dataclass
class Solution:
    """Rows to tabulate, the allowed intervals (friction inversions), a message when every radius
    works (then there may be no rows), and notes."""

    rows: list[dict[str, Any]] = field(default_factory=list)
    intervals: list[Interval] = field(default_factory=list)
    message: str | None = None
    notes: list[str] = field(default_factory=list)


# --------------------------------------------------------------------------------------------
# Frictionless (or rolling) inversions
# --------------------------------------------------------------------------------------------


def _closed_radii(setup: Setup, kind: str, target: float, rtol: float, friction: Friction | None = None,
                  edge: str | None = None) -> Radii | _Every | None:
    """Contact radii from the surface's closed forms, or None when there are none for this question."""
    if setup.field.is_planet:
        return None
    surface, a = setup.surface, setup.ball_radius
    back = None
    if a is not None:
        if setup.rate_at_centre:
            par = surface.parallel(a)
            if par is None:
                return None
            surface, back = par
        elif kind != "omega":  # seed: ω at the contact radius is the point formula, v = r_m ω is not
            return None
    if edge is None:
        g = setup.field.g * abs(setup.kappa)
        closed = surface.r_of_speed(target, g) if kind == "v" else surface.r_of_omega(target, g, rtol)
    else:
        if kind != "v":
            return None
        g = setup.field.g * abs(setup.buoyancy / setup.centrifugal)
        closed = surface.r_of_band_edge(target, g, friction.delta, friction.mu, edge)
    if closed is None or closed is EVERY:
        return closed
    return [back(r) for r in closed] if back else list(closed)


def _feasible(setup: Setup, r: float) -> bool:
    try:
        locate(setup, r)
    except ShellError:
        return False
    return True


def invert(setup: Setup, kind: str, target: float, rtol: float = EVERY_RTOL) -> Radii | _Every:
    """Contact radii where the ball's frictionless (or rolling) rate or centre speed equals the target.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    kind : str
        'omega' (the ball's rate) or 'v' (its centre's speed).
    target : float
        The rate (rad/s) or speed (m/s).
    rtol : float
        Relative tolerance of "every radius" (default EVERY_RTOL).

    Returns
    -------
    list of float or EVERY
        The radii (m); EVERY when every radius works within rtol.
    """
    if not (math.isfinite(target) and target > 0):
        raise ShellError(f"the target {kind} must be a positive finite number, got {target:g}")
    closed = _closed_radii(setup, kind, target, rtol)
    if closed is EVERY:
        return EVERY
    if closed is not None:
        return sorted(r for r in closed if setup.surface.contains(r) and _feasible(setup, r))
    found = roots(lambda r: quantity(setup, r, kind) / target - 1, setup.surface, rtol)
    return found if found is EVERY else sorted(found)


def band_edge_radii(setup: Setup, kind: str, target: float, friction: Friction, edge: str) -> Radii:
    """Contact radii where a band edge equals the target (closed form or root finding).

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    kind : str
        'omega' (the ball's rate) or 'v' (its centre's speed).
    target : float
        The rate (rad/s) or speed (m/s).
    friction : Friction
        The friction regime.
    edge : str
        'max' or 'min'.

    Returns
    -------
    list of float
        The radii (m).
    """
    closed = _closed_radii(setup, kind, target, 0.0, friction, edge)
    if closed is not None and closed is not EVERY:
        return sorted(r for r in closed if setup.surface.contains(r) and _feasible(setup, r))
    found = roots(lambda r: quantity(setup, r, kind, friction, edge) / target - 1, setup.surface, 0.0)
    return [] if found is EVERY else sorted(found)


# --------------------------------------------------------------------------------------------
# Friction: the allowed intervals
# --------------------------------------------------------------------------------------------


def _band_q(setup: Setup, r: float, kind: str, friction: Friction) -> tuple[float, float]:
    p = locate(setup, r)
    lo, hi = band_limits(setup, p, friction)
    w_lo, w_hi = omega_of(setup, p, lo), omega_of(setup, p, hi)
    return (w_lo, w_hi) if kind == "omega" else (w_lo * p.r_c, w_hi * p.r_c)


def allowed_intervals(setup: Setup, kind: str, target: float, friction: Friction) -> list[Interval]:
    """The contact radii where friction holds the ball at this rate or speed: q_min <= target <= q_max.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    kind : str
        'omega' (the ball's rate) or 'v' (its centre's speed).
    target : float
        The rate (rad/s) or speed (m/s).
    friction : Friction
        The friction regime.

    Returns
    -------
    list of Interval
        In increasing radius.
    """
    def inside(r: float) -> bool:
        try:
            lo, hi = _band_q(setup, r, kind, friction)
        except NO_VALUE:
            return False
        return lo <= target <= hi

    def edge_at(r: float) -> str | None:
        lo, hi = _band_q(setup, r, kind, friction)
        if math.isfinite(hi) and abs(hi / target - 1) <= EDGE_MATCH_RTOL:
            return f"{kind}_max"
        if lo > 0 and abs(lo / target - 1) <= EDGE_MATCH_RTOL:
            return f"{kind}_min"
        return None

    surface = setup.surface
    out = []
    for lo, hi, lo_end, hi_end in true_sets(inside, surface):
        lo_edge = None if lo_end else edge_at(lo)
        hi_edge = None if hi_end else edge_at(hi)
        lo_closed = lo_edge is not None or (lo_end and surface.closed and lo > 0)
        hi_closed = hi_edge is not None or (hi_end and surface.closed)
        out.append(Interval(friction.mode, friction.mu, lo, hi, lo_edge, hi_edge, lo_closed, hi_closed))
    return out


# --------------------------------------------------------------------------------------------
# Messages
# --------------------------------------------------------------------------------------------


def _every_message(setup: Setup, shown: str) -> str:
    surface = setup.surface
    if isinstance(surface, Paraboloid) and setup.ball_radius is None:
        return (f"every radius works: on a paraboloid (f = {surface.f:g} m) the orbit rate is "
                f"sqrt(g/2f) = {shown} at every r; use --r or --r-range to tabulate")
    return f"every radius works: {shown} all over this surface; use --r-range to tabulate"


def range_text(setup: Setup, kind: str) -> str:
    """Where the frictionless (rolling) rate or speed lives on this surface, for a 'no radius' message.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    kind : str
        'omega' (the ball's rate) or 'v' (its centre's speed).

    Returns
    -------
    str
        The range in words.
    """
    surface, unit = setup.surface, ("rad/s" if kind == "omega" else "m/s")
    g = setup.field.g * abs(setup.kappa)
    if kind == "omega" and not setup.field.is_planet:
        if isinstance(surface, Sphere):
            a = setup.ball_radius if (setup.ball_radius and setup.rate_at_centre) else 0.0
            w0 = math.sqrt(g / (surface.radius - a))
            what = "sqrt(g/(R_K - a))" if a else "sqrt(g/R_K)"
            return (f"the rate is at least {what} = {w0:.6g} rad/s ({w0 * 30 / math.pi:.6g} rpm), "
                    "approached at the bottom")
        if isinstance(surface, Paraboloid) and setup.ball_radius is None:
            w0 = surface.omega0(g)
            return (f"on a paraboloid (f = {surface.f:g} m) the orbit rate is {w0:.6g} rad/s "
                    f"({w0 * 30 / math.pi:.6g} rpm) at every radius")
    values = [q for q in (safe(lambda r: quantity(setup, r, kind), x) for x in grid(surface))
              if math.isfinite(q)]
    if not values:
        return "no orbit exists on this surface"
    return f"{kind} ranges from {min(values):.6g} to {max(values):.6g} {unit} on this surface"


# --------------------------------------------------------------------------------------------
# The solver: position -> rows
# --------------------------------------------------------------------------------------------


def range_radii(start: float, stop: float, count: int) -> list[float]:
    """COUNT evenly spaced radii from START to STOP, both included.

    Parameters
    ----------
    start, stop : float
        The ends (m).
    count : int
        How many.

    Returns
    -------
    list of float
        The radii.
    """
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ShellError("--r-range START and STOP must be finite")
    if count < 1:
        raise ShellError(f"--r-range COUNT must be >= 1, got {count}")
    if count > MAX_RANGE_COUNT:
        raise ShellError(f"--r-range COUNT {count} is more than the limit of {MAX_RANGE_COUNT}")
    if count == 1:
        return [start]
    step = (stop - start) / (count - 1)
    return [start + i * step for i in range(count - 1)] + [stop]


def position_radii(setup: Setup, position: Position) -> list[float]:
    """The contact radii of a direct position (r, r_range, elevation).

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    position : Position
        The position.

    Returns
    -------
    list of float
        The radii (m).
    """
    if position.kind == "r":
        return [position.value]
    if position.kind == "r_range":
        return range_radii(*position.value)
    if position.kind == "elevation":
        surface = setup.surface
        if not isinstance(surface, Sphere):
            raise ShellError("--elevation applies to --surface sphere only")
        if not 0 < position.value < 90:
            raise ShellError(f"--elevation must lie strictly between 0 and 90 degrees, "
                             f"got {position.value:g}")
        return [surface.radius * math.sin(math.radians(position.value))]
    raise ShellError(f"not a direct position: {position.kind}")


def _tabulate(setup: Setup, radii: list[float], regimes: list[Friction | None],
              keep_going: bool) -> list[dict]:
    rows = []
    for r in radii:
        for fr in regimes:
            try:
                rows.append(orbit(setup, r, fr))
            except NO_VALUE as exc:
                if not keep_going:
                    raise no_value(exc, r) from None
                rows.append({"r": r, "error": str(no_value(exc, r))})
    return rows


def solve(setup: Setup, frictions: list[Friction] | None, position: Position,
          rtol: float = EVERY_RTOL) -> Solution:
    """Rows (and intervals) answering ``position`` for each friction regime.

    A direct position tabulates its radii; one bad radius of an ``r_range`` is reported in its row (key
    ``error``), any other failure raises :class:`ShellError`.  An inversion without friction lists every
    radius with the target rate/speed; with friction the allowed intervals and one row per interval end
    that is a band edge, showing the target (not the frictionless) rate.  Values beyond the
    floating-point range are errors (numpy's error state :data:`~nbody_eq.shell.errors.RAISE`), never
    numpy warnings.

    Parameters
    ----------
    setup : Setup
        The shell, the ball, the field and the model.
    frictions : list of Friction or None
        The friction regimes (None: frictionless).
    position : Position
        What was asked.
    rtol : float
        Relative tolerance of "every radius".

    Returns
    -------
    Solution
        The rows, the intervals and a message.
    """
    with np.errstate(**RAISE):
        try:
            return _solve(setup, frictions, position, rtol)
        except NO_VALUE as exc:
            raise no_value(exc) from None


def _solve(setup: Setup, frictions: list[Friction] | None, position: Position, rtol: float) -> Solution:
    if position.kind not in POSITIONS:
        raise ShellError(f"unknown position {position.kind!r}")
    carried = setup.motion == "carried"
    regimes: list[Friction | None] = list(frictions) if (frictions and carried) else [None]
    if not position.is_inversion:
        radii = position_radii(setup, position)
        rows = _tabulate(setup, radii, regimes, keep_going=position.kind == "r_range")
        if all("error" in row for row in rows):
            raise ShellError(rows[0]["error"])
        return Solution(rows=rows)

    kind, target, shown = position.target_kind, position.target, position.shown()
    sol = Solution()
    for fr in regimes:
        if fr is None or fr.mu == 0:
            found = invert(setup, kind, target, rtol)
            if found is EVERY:
                return Solution(message=_every_message(setup, shown))
            sol.rows += [orbit(setup, r, fr) for r in found]
            continue
        intervals = allowed_intervals(setup, kind, target, fr)
        if len(intervals) == 1 and intervals[0].lo_edge is None and intervals[0].hi_edge is None:
            iv = intervals[0]
            if iv.lo <= setup.surface.r_lo and iv.hi >= setup.surface.r_hi:
                return Solution(message=f"every radius works: {shown} is inside the friction band everywhere")
        sol.intervals += intervals
        for iv in intervals:
            for r, edge in ((iv.lo, iv.lo_edge), (iv.hi, iv.hi_edge)):
                if edge is None:
                    continue
                p = locate(setup, r)
                w = target if kind == "omega" else target / p.r_c
                sol.rows.append(orbit(setup, r, fr, omega=w, edge=edge))
    if not sol.rows and not sol.intervals:
        if any(fr is not None and fr.mu > 0 for fr in regimes):
            raise ShellError(f"no radius on the {setup.surface.name} holds the ball at {shown}: "
                             f"the friction band never contains it")
        raise ShellError(f"no radius on the {setup.surface.name} gives {shown}: {range_text(setup, kind)}")
    sol.rows.sort(key=lambda row: row["r"])
    return sol


__all__ = ["FRICTIONLESS", "POSITIONS", "Interval", "Position", "Solution", "allowed_intervals",
           "band_edge_radii", "invert", "position_radii", "range_radii", "range_text", "solve"]
