"""Numerics shared by the inversions: the sampling grid of a surface, all roots of a function on it,
and the ends of the sets where a predicate holds.

Every function is sampled on :data:`~nbody_eq.shell.constants.GRID_POINTS` points (Chebyshev-clustered
on a finite range, logarithmic over ±:data:`~nbody_eq.shell.constants.UNBOUNDED_DECADES` decades of the
surface's length scale on an unbounded one); sign changes are refined by ``brentq``, changes of a
predicate by bisection, both to :data:`~nbody_eq.shell.constants.ROOT_RTOL`.  Features narrower than
the grid spacing can be missed.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from nbody_eq.shell.constants import (
    BISECTION_STEPS,
    BRENTQ_XTOL,
    GRID_POINTS,
    ROOT_RTOL,
    UNBOUNDED_DECADES,
)
from nbody_eq.shell.surfaces import EVERY, Radii, Surface, _Every


def grid(surface: Surface, n: int = GRID_POINTS) -> np.ndarray:
    """Sample radii inside the surface's valid range (end points only when the range is closed).

    Parameters
    ----------
    surface : Surface
        The shell.
    n : int
        How many (default GRID_POINTS).

    Returns
    -------
    numpy.ndarray
        The radii (m), increasing.
    """
    lo, hi = surface.r_lo, surface.r_hi
    if math.isinf(hi):
        base = max(lo, surface.scale * 10.0**-UNBOUNDED_DECADES)
        return np.geomspace(base, max(lo, surface.scale) * 10.0**UNBOUNDED_DECADES, n)[1:]
    t = np.linspace(0.0, 1.0, n)
    pts = lo + (hi - lo) * (1 - np.cos(np.pi * t)) / 2
    return pts[pts > 0] if surface.closed else pts[1:-1]


def safe(fun: Callable[[float], float], x: float) -> float:
    """fun(x), NaN where it cannot be evaluated (no orbit there, overflow, ...).

    Parameters
    ----------
    fun : callable
        A function of the radius.
    x : float
        The radius.

    Returns
    -------
    float
        The value or NaN.
    """
    from nbody_eq.shell.errors import NO_VALUE

    try:
        return float(fun(x))
    except NO_VALUE:
        return math.nan


def roots(fun: Callable[[float], float], surface: Surface, rtol: float) -> Radii | _Every:
    """All sign changes of ``fun`` on the grid, refined.

    Parameters
    ----------
    fun : callable
        A relative residual such as q(r)/target - 1.
    surface : Surface
        The shell.
    rtol : float
        |fun| at most this at every grid point means every radius.

    Returns
    -------
    list of float or EVERY
        The radii (m), or EVERY.
    """
    from scipy.optimize import brentq

    xs = grid(surface)
    with np.errstate(all="ignore"):
        ys = np.array([safe(fun, x) for x in xs])
    finite = np.isfinite(ys)
    if finite.all() and np.all(np.abs(ys) <= rtol):
        return EVERY
    found: Radii = []
    for i in range(len(xs) - 1):
        y0, y1 = ys[i], ys[i + 1]
        if not (finite[i] and finite[i + 1]):
            continue
        if y0 == 0:
            found.append(float(xs[i]))
        elif y1 != 0 and (y0 < 0) != (y1 < 0):  # a sign change (the product could overflow)
            found.append(float(brentq(fun, xs[i], xs[i + 1], xtol=BRENTQ_XTOL, rtol=ROOT_RTOL)))
    if finite[-1] and ys[-1] == 0:
        found.append(float(xs[-1]))
    return found


def boundary(pred: Callable[[float], bool], inside: float, outside: float) -> float:
    """The point between ``inside`` (pred true) and ``outside`` (pred false) where pred changes, by
    bisection.

    Parameters
    ----------
    pred : callable
        A predicate of the contact radius.
    inside, outside : float
        Radii where it holds and where it does not.

    Returns
    -------
    float
        The last point known to satisfy pred.
    """
    a, b = inside, outside
    for _ in range(BISECTION_STEPS):
        m = 0.5 * (a + b)
        if m in (a, b) or abs(b - a) <= ROOT_RTOL * max(abs(a), abs(b)):
            break
        if pred(m):
            a = m
        else:
            b = m
    return a


def true_sets(pred: Callable[[float], bool], surface: Surface) -> list[tuple[float, float, bool, bool]]:
    """The maximal runs of the grid where ``pred`` holds, refined by bisection to where pred changes, or the
    surface's end of range.

    Parameters
    ----------
    pred : callable
        A predicate of the contact radius.
    surface : Surface
        The shell.

    Returns
    -------
    list of tuple
        (lo, hi, lo_at_end, hi_at_end); ``*_at_end`` True at the surface's end of range.
    """
    xs = grid(surface)
    ok = [bool(pred(x)) for x in xs]
    runs: list[tuple[float, float, bool, bool]] = []
    i, n = 0, len(xs)
    while i < n:
        if not ok[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and ok[j + 1]:
            j += 1
        lo_end, hi_end = i == 0, j == n - 1
        lo = surface.r_lo if lo_end else boundary(pred, xs[i], xs[i - 1])
        hi = surface.r_hi if hi_end else boundary(pred, xs[j], xs[j + 1])
        runs.append((float(lo), float(hi), lo_end, hi_end))
        i = j + 1
    return runs
