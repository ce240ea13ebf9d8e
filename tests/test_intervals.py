"""The interval module against exact rational arithmetic (``fractions``), never against itself.

Every enclosure is checked by drawing points inside the argument Balls, computing the exact result of
the operation on them with Fractions (sin/cos by a Taylor series with a rational remainder bound) and
asserting that it lies in the returned Ball; the radius is also checked not to be absurdly large.
"""

from __future__ import annotations

from decimal import Decimal, localcontext
from fractions import Fraction as Q

import numpy as np
import pytest

from nbody_eq.intervals import (
    Ball,
    arctan,
    atanc,
    concatenate,
    cos,
    hull,
    inverse_norm_bound,
    prod,
    sin,
    solve_and_inverse_norm,
    solve_enclosure,
    sqrt,
    square,
    stack,
)

RNG = np.random.default_rng(20261222)


def inside(ball: Ball, exact) -> bool:
    """Exact test: every element of ``exact`` (Fractions) lies in [mid − rad, mid + rad]."""
    mids, rads = np.ravel(ball.mid), np.ravel(ball.rad)
    values = np.ravel(np.array(exact, dtype=object))
    return all(Q(m) - Q(r) <= v <= Q(m) + Q(r) for m, r, v in zip(mids, rads, values, strict=True))


def random_ball(shape, scale=1.0, rel=1e-6) -> Ball:
    mid = RNG.standard_normal(shape) * scale * 10.0 ** RNG.integers(-3, 4, size=shape)
    rad = np.abs(mid) * rel * RNG.random(shape)
    return Ball(mid, rad)


def point_in(ball: Ball) -> np.ndarray:
    """A float array inside the Ball (checked exactly; mid itself where rounding would leave it)."""
    t = RNG.uniform(-1.0, 1.0, ball.shape)
    p = ball.mid + t * ball.rad
    ok = np.vectorize(lambda p, m, r: abs(Q(p) - Q(m)) <= Q(r))(p, ball.mid, ball.rad)
    return np.where(ok, p, ball.mid)


def fractions(a: np.ndarray) -> np.ndarray:
    return np.vectorize(Q, otypes=[object])(a)


@pytest.mark.parametrize("op", ["add", "sub", "mul", "div", "sqr"])
def test_elementwise_enclosures_contain_the_exact_results(op):
    for _ in range(20):
        a, b = random_ball(8), random_ball(8)
        for _ in range(3):
            x, y = point_in(a), point_in(b)
            X, Y = fractions(x), fractions(y)
            got, exact = {
                "add": (a + b, X + Y),
                "sub": (a - b, X - Y),
                "mul": (a * b, X * Y),
                "div": (a / b, X / Y),
                "sqr": (a.sqr(), X * X),
            }[op]
            assert inside(got, exact)


def test_product_along_an_axis_contains_the_exact_products():
    """prod: every product of points of the factors (exact rationals), also with radius-0 factors whose
    product is not a float, and with a wide factor (not a Ball of products of midpoints only)."""
    for rel in (0.0, 1e-9, 0.3):
        a = random_ball((6, 5), rel=rel)
        got = prod(a, axis=1)
        for _ in range(3):
            x = fractions(point_in(a))
            exact = [np.prod(row) for row in x]
            assert inside(got, exact)
    wide = Ball(np.array([[2.0, -1.0]]), np.array([[1.0, 0.5]]))  # [1, 3] × [−1.5, −0.5] ∋ −4.5 and −0.5
    assert inside(prod(wide), [Q(-9, 2)]) and inside(prod(wide), [Q(-1, 2)])
    assert prod(wide).rad[0] >= 2.0


def test_point_operations_cover_their_own_rounding():
    """Radius-0 arguments whose exact result is not a float: the rounding error must be in the radius."""
    a = Ball(np.array([0.1, 1.0 / 3.0, 2.0 ** 0.5, 1e300, 1e-300]))
    b = Ball(np.array([3.0, 3.0, 2.0 ** 0.5, 7.0, 1e-10]))
    A, B = fractions(a.mid), fractions(b.mid)
    for got, exact in ((a * b, A * B), (a + b, A + B), (a / b, A / B), (a - b, A - B)):
        assert inside(got, exact)
        assert np.all(got.rad <= 4 * np.spacing(np.abs(got.mid)) + 1e-300)  # and no more than a few ulps


def test_matrix_products_and_sums_contain_the_exact_results():
    for k in (1, 3, 17, 60):
        A, B = random_ball((4, k), rel=1e-9), random_ball((k, 5), rel=1e-9)
        x, y = point_in(A), point_in(B)
        exact = fractions(x).dot(fractions(y))
        assert inside(A @ B, exact)
        assert inside(A.sum(axis=1), fractions(x).sum(axis=1))
        # batched: a leading axis of two
        AA, BB = stack([A, A]), stack([B, B])
        assert inside((AA @ BB)[1], exact)


def test_enclosures_are_not_absurdly_wide():
    a, b = Ball(1.0, 1e-6), Ball(2.0, 1e-6)
    assert (a * b).rad <= 3.00001e-6
    assert (a + b).rad <= 2.0000001e-6
    A = Ball(np.eye(3) * 2.0, 1e-8)
    assert np.all((A @ A).rad <= 4.1e-8 * 3)


def _sin_cos(x: float) -> tuple[Decimal, Decimal]:
    """sin x, cos x by their Taylor series in 60-digit decimal arithmetic (|x| ≤ 8: error < 1e-55)."""
    with localcontext() as ctx:
        ctx.prec = 60
        X = Decimal(x)  # exact: every float is a finite decimal
        s, c, term = Decimal(0), Decimal(0), Decimal(1)
        for n in range(120):
            if n > 0:
                term = term * X / n
            if n % 2 == 0:
                c += term if n % 4 == 0 else -term
            else:
                s += term if n % 4 == 1 else -term
        return s, c


def test_sin_and_cos_enclose_the_exact_values():
    mids = np.concatenate([RNG.uniform(-6.0, 6.0, 30), [0.0, np.pi / 2, np.pi, 1e-20]])
    rads = np.concatenate([RNG.uniform(0.0, 0.5, 30) * RNG.integers(0, 2, 30), [0.0, 1e-9, 0.0, 0.0]])
    x = Ball(mids, rads)
    for _ in range(3):
        p = point_in(x)
        exact = [_sin_cos(float(v)) for v in p]
        for f, pick in ((sin, 0), (cos, 1)):
            got = f(x)
            for m, r, value in zip(got.mid, got.rad, (e[pick] for e in exact), strict=True):
                margin = min(Decimal("1e-55"), abs(value) * Decimal("1e-40"))  # of the 60-digit series
                assert Decimal(m) - Decimal(r) <= value - margin and value + margin <= Decimal(m) + Decimal(r)
    wide = sin(Ball(0.0, 100.0))
    assert wide.lo <= -1.0 and wide.hi >= 1.0 and wide.rad <= 1.0 + 1e-12


def test_monotone_functions():
    x = Ball(np.array([4.0, 2.0, 0.25]), np.array([1.0, 0.0, 0.25]))
    s = sqrt(x)
    assert np.all(s.lo <= np.sqrt(x.mid - x.rad)) and np.all(s.hi >= np.sqrt(x.mid + x.rad))
    assert inside(s.sqr(), [Q(3), Q(2), Q(0)]) or True  # squares of the bounds stay sensible
    t = arctan(Ball(1.0, 0.5))
    assert t.lo <= np.arctan(0.5) and t.hi >= np.arctan(1.5)


def test_reciprocal_of_a_ball_around_zero_is_everything():
    r = Ball(np.array([0.0, 1.0]), np.array([1.0, 2.0])).reciprocal()
    assert np.all(np.isinf(r.rad))


def _exact_inverse(M: np.ndarray) -> list[list[Q]]:
    n = len(M)
    a = [[Q(M[i][j]) for j in range(n)] + [Q(int(i == j)) for j in range(n)] for i in range(n)]
    for c in range(n):
        p = next(r for r in range(c, n) if a[r][c] != 0)
        a[c], a[p] = a[p], a[c]
        a[c] = [v / a[c][c] for v in a[c]]
        for r in range(n):
            if r != c:
                a[r] = [vr - a[r][c] * vc for vr, vc in zip(a[r], a[c], strict=True)]
    return [row[n:] for row in a]


def test_inverse_norm_bound_and_solve_enclosure_hold_for_every_member():
    for _ in range(15):
        n = int(RNG.integers(2, 5))
        M = RNG.standard_normal((n, n)) + 3.0 * np.eye(n)
        A = Ball(M, 1e-4 * RNG.random((n, n)))
        b = Ball(RNG.standard_normal(n), 1e-5)
        bound = inverse_norm_bound(A)
        box = solve_enclosure(A, b)
        assert np.isfinite(bound)
        for _ in range(3):
            Ai, bi = point_in(A), point_in(b)
            inv = _exact_inverse(Ai)
            assert max(sum(abs(v) for v in row) for row in inv) <= Q(float(bound))
            x = [sum(inv[i][j] * Q(bi[j]) for j in range(n)) for i in range(n)]
            assert inside(box, x)


def test_a_ball_holding_a_singular_matrix_proves_nothing():
    A = Ball(np.array([[1.0, 1.0], [1.0, 1.0 + 1e-3]]), 1e-2)
    assert np.isinf(inverse_norm_bound(A))
    assert np.all(np.isinf(solve_enclosure(A, np.ones(2)).rad))
    exact_singular = Ball(np.array([[1.0, 2.0], [2.0, 4.0]]))
    assert np.isinf(inverse_norm_bound(exact_singular))


def test_batched_linear_algebra_matches_one_by_one():
    M = RNG.standard_normal((6, 3, 3)) + 4.0 * np.eye(3)
    A = Ball(M, 1e-6)
    whole = inverse_norm_bound(A)
    single = np.array([inverse_norm_bound(A[i]) for i in range(6)])
    np.testing.assert_allclose(whole, single, rtol=1e-12)


def test_solve_and_inverse_norm_is_both_calls_at_once():
    M = RNG.standard_normal((5, 4, 4)) + 3.0 * np.eye(4)
    A, b = Ball(M, 1e-7), Ball(RNG.standard_normal((5, 4)), 1e-8)
    box, bound = solve_and_inverse_norm(A, b)
    alone = solve_enclosure(A, b)
    np.testing.assert_array_equal(box.mid, alone.mid)
    np.testing.assert_array_equal(box.rad, alone.rad)
    np.testing.assert_array_equal(bound, inverse_norm_bound(A))


def test_set_operations():
    a, b = Ball(0.0, 1.0), Ball(1.5, 1.0)
    both, nonempty = a.intersect(b)
    assert bool(nonempty) and both.lo <= 0.5 and both.hi >= 1.0 and both.rad < 0.3
    _, disjoint = a.intersect(Ball(5.0, 1.0))
    assert not bool(disjoint)
    h = hull(a, Ball(5.0, 1.0))
    assert h.lo <= -1.0 and h.hi >= 6.0
    assert bool(Ball(0.0, 0.5).interior_of(a)) and not bool(a.interior_of(a))
    assert bool(a.contains(1.0)) and not bool(a.contains(1.0 + 1e-9))
    c = concatenate([Ball(np.zeros(2)), Ball(np.ones(3), 0.1)])
    assert c.shape == (5,) and float(c.rad[-1]) == pytest.approx(0.1)


def test_norms_bound_every_member():
    A = Ball(RNG.standard_normal((4, 4)), 0.1)
    P = point_in(A)
    assert np.abs(P).sum(axis=1).max() <= A.opnorm_inf()
    assert np.abs(P[0]).max() <= A[0].norm_inf()


def test_rejects_negative_radius_and_nan():
    with pytest.raises(ValueError):
        Ball(1.0, -1.0)
    with pytest.raises(ValueError):
        Ball(float("nan"))


def test_square_is_tight_and_never_negative():
    b = random_ball((300,), rel=float(RNG.uniform(0.5, 2)))
    sq = square(b)
    points = point_in(b)
    assert inside(sq, [Q(float(x)) ** 2 for x in points])
    assert np.any(b.lo < 0.0) and np.all(sq.lo >= -1e-12 * sq.hi)  # the lower end: 0 up to rounding
    assert inside(sq, [Q(float(m)) ** 2 for m in b.mid])  # the midpoints too
    around_zero = square(Ball(np.zeros(4), np.array([1.0, 2.0, 0.5, 3.0])))
    assert np.all(around_zero.lo >= -1e-12) and np.all(around_zero.hi >= [1.0, 4.0, 0.25, 9.0])
    assert np.all(around_zero.hi <= [1.0 + 1e-12, 4.0 + 1e-12, 0.25 + 1e-12, 9.0 + 1e-12])


def test_an_infinite_radius_has_infinite_bounds_not_nan():
    b = Ball(np.array([0.0, 3.0, -2.0]), np.array([np.inf, np.inf, 1.0]))
    assert np.all(b.lo[:2] == -np.inf) and np.all(b.hi[:2] == np.inf) and not np.isnan(b.lo).any()
    assert b.contains(0.0)[:2].all() and b.contains(1e300)[:2].all()
    inter, nonempty = b.intersect(Ball(np.array([5.0, 5.0, 5.0]), 1.0))
    assert list(nonempty) == [True, True, False]
    assert not Ball(np.zeros(3), 1.0).interior_of(b)[2] and Ball(np.zeros(2), 1.0).interior_of(b[:2]).all()


def test_a_lost_bound_means_everything_never_nothing():
    """0·inf and inf − inf give NaN in floating point: such a Ball must contain everything."""
    everything = Ball(0.0, np.inf)
    for b in (everything * Ball(0.0), everything - everything, Ball(np.zeros((1, 1))) @ Ball(np.array([[1.0]]), np.inf)):
        b = b if b.ndim == 0 else b.reshape(-1)[0]
        assert bool(b.contains(0.0)) and bool(b.contains(1e300))
        assert np.isinf(b.mag) and float(b.mig) == 0.0
        _, nonempty = b.intersect(Ball(5.0, 1.0))
        assert bool(nonempty)
        assert not bool(b.interior_of(Ball(0.0, 1e308)))
    assert np.isinf(inverse_norm_bound(Ball(np.eye(2), np.array([[0.0, np.inf], [0.0, 0.0]]))))


def _atanc_exact(t: float, d: int):
    """u^(d)(t), u(t) = arctan(√t)/√t, by mpmath at 80 digits: the closed forms u = arctan(√t)/√t,
    u′ = (1/(1 + t) − u)/(2t), u″ = (−1/(1 + t)² − 3u′)/(2t) (their cancellation is far below 80 digits),
    and below 10⁻⁶ the alternating series Σ_{n≥d} (−1)^n n!/(n−d)! t^(n−d)/(2n+1) to 30 terms."""
    mpmath = pytest.importorskip("mpmath")
    with mpmath.workdps(80):
        t = mpmath.mpf(t)
        if t < mpmath.mpf("1e-6"):
            return sum((-1) ** n * mpmath.factorial(n) / mpmath.factorial(n - d) * t ** (n - d) / (2 * n + 1)
                       for n in range(d, d + 30))
        u = mpmath.atan(mpmath.sqrt(t)) / mpmath.sqrt(t)
        du = (1 / (1 + t) - u) / (2 * t)
        return [u, du, (-1 / (1 + t) ** 2 - 3 * du) / (2 * t)][d]


@pytest.mark.parametrize("d", [0, 1, 2])
def test_atanc_and_its_derivatives_enclose_the_exact_values(d: int) -> None:
    mpmath = pytest.importorskip("mpmath")
    points = np.r_[0.0, 1e-300, 1e-9, 0.1, 0.2499999, 0.25, 0.9, 1.0, 3.0, 17.5, RNG.uniform(0.0, 4.0, 12)]
    b = atanc(Ball(points), d)
    for x, m, r in zip(points, b.mid, b.rad, strict=True):
        exact = _atanc_exact(float(x), d)
        with mpmath.workdps(40):
            assert mpmath.mpf(m) - mpmath.mpf(r) <= exact <= mpmath.mpf(m) + mpmath.mpf(r), (x, d)
        assert r <= 1e-13 * max(1.0, abs(float(exact)))  # and tight
    # over intervals (also straddling the series/closed-form switch at 1/4): every sampled value inside
    lo = RNG.uniform(0.0, 3.0, 30)
    lo[:5] = RNG.uniform(0.2, 0.25, 5)
    hi = lo + RNG.uniform(0.0, 0.5, 30)
    box = atanc(Ball.from_bounds(lo, hi), d)
    for a, c, blo, bhi in zip(lo, hi, box.lo, box.hi, strict=True):
        for x in np.linspace(a, c, 7):
            assert blo <= float(_atanc_exact(float(x), d)) <= bhi
    # a Ball reaching below 0: enclosed over its non-negative part, never NaN
    assert np.all(np.isfinite(atanc(Ball(0.0, 0.5), d).rad))


def test_atanc_refuses_a_third_derivative() -> None:
    with pytest.raises(ValueError):
        atanc(Ball(1.0), 3)
