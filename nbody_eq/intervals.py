"""Midpoint–radius interval arithmetic over numpy arrays (the certificates' number type).

A :class:`Ball` ``Ball(mid, rad)`` is the set of arrays x with |x − mid| ≤ rad elementwise.  Every
operation returns a Ball that contains the exact result for *every* choice of its arguments inside
their Balls: the midpoint is computed in floating point and the radius carries, besides the spread of
the arguments, an upper bound of the rounding error of that computation (Rump's midpoint–radius
arithmetic, "Fast and parallel interval arithmetic", BIT 39, 1999).  Operations vectorise and
broadcast over leading axes like numpy's, and ``@`` is a batched matrix product done by BLAS.

What is rigorous, and on what it rests:

- ``+ − × ÷``, sums and matrix products assume IEEE-754 binary64 arithmetic rounded to nearest
  (numpy's default; BLAS with or without FMA satisfies the bound γ_k = k·u/(1 − k·u) of a k-term dot
  product).  Every radius is inflated by such a bound and rounded up by a relative margin
  (:data:`~nbody_eq.tolerances.INTERVAL_RADIUS_MARGIN` ulps) so that the radius' own rounding is
  covered.
- ``sin cos sqrt arctan atanc`` additionally assume numpy's libm is within
  :data:`~nbody_eq.tolerances.LIBM_ULPS` ulp of the exact value (true of glibc's double-precision
  routines, which are correctly rounded or within 1 ulp).
- Underflow is covered by an absolute term of the smallest normal number per operation.

Examples
--------
>>> x = Ball(1.0, 1e-3)
>>> y = x * x - 1.0
>>> bool(y.contains(0.0)), bool(y.rad >= 2e-3)
(True, True)
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from nbody_eq.tolerances import INTERVAL_RADIUS_MARGIN, LIBM_ULPS

_U = np.finfo(float).eps / 2.0  # unit roundoff of binary64, 2⁻⁵³
_ETA = np.finfo(float).tiny  # smallest normal number: an absolute bound for underflow
_UP = 1.0 + INTERVAL_RADIUS_MARGIN * _U  # rounds a radius computed in a few operations upward


def _gamma(k: int) -> float:
    """γ_k = k·u/(1 − k·u), the relative error bound of a k-term sum or dot product."""
    return k * _U / (1.0 - k * _U)


def _down(x: np.ndarray, ulps: int = 1) -> np.ndarray:
    """A number ≤ every real within ``ulps`` ulp below x (outward rounding of a lower bound); ±inf stay
    (np.spacing(inf) is NaN: an infinite bound must not turn into NaN), and NaN — a bound lost to
    0·inf or inf − inf — becomes −inf: "could be anything", never "empty"."""
    with np.errstate(invalid="ignore"):
        out = np.where(np.isinf(x), x, x - (ulps + 1) * np.abs(np.spacing(x)) - _ETA)
    return np.where(np.isnan(out), -np.inf, out)


def _up(x: np.ndarray, ulps: int = 1) -> np.ndarray:
    """A number ≥ every real within ``ulps`` ulp above x (outward rounding of an upper bound); ±inf stay,
    NaN becomes +inf."""
    with np.errstate(invalid="ignore"):
        out = np.where(np.isinf(x), x, x + (ulps + 1) * np.abs(np.spacing(x)) + _ETA)
    return np.where(np.isnan(out), np.inf, out)


def _as_ball(x: Ball | np.ndarray | float) -> Ball:
    return x if isinstance(x, Ball) else _ball(np.asarray(x, dtype=float), 0.0)


def _ball(mid: np.ndarray, rad: np.ndarray | float = 0.0) -> Ball:
    """A Ball from arrays already known to be valid (no checks, no copies unless shapes differ)."""
    b = object.__new__(Ball)
    mid, rad = np.asarray(mid), np.asarray(rad)
    if mid.shape != rad.shape:
        mid, rad = np.broadcast_arrays(mid, rad)
    b.mid, b.rad = mid, rad
    return b


class Ball:
    """An array of intervals [mid − rad, mid + rad], with outward-rounded arithmetic.

    Parameters
    ----------
    mid : array_like
        Midpoints (converted to float64).
    rad : array_like, optional
        Radii, ≥ 0, broadcast against ``mid`` (default 0: the exact floating-point numbers ``mid``).
    """

    __slots__ = ("mid", "rad")
    __array_ufunc__ = None  # ndarray ⊕ Ball defers to Ball's reflected operators

    def __init__(self, mid, rad=0.0):
        mid = np.asarray(mid, dtype=float)
        rad = np.asarray(rad, dtype=float)
        if np.any(rad < 0.0):
            raise ValueError("Ball radius must be non-negative")
        if np.any(np.isnan(mid)):
            raise ValueError("Ball midpoint must not be NaN")
        mid, rad = np.broadcast_arrays(mid, rad)
        self.mid, self.rad = np.array(mid), np.array(rad)  # own, writable copies

    @classmethod
    def from_bounds(cls, lo, hi) -> Ball:
        """The smallest (up to rounding) Ball containing [lo, hi]; an empty pair gives a NaN Ball."""
        lo, hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        mid = 0.5 * lo + 0.5 * hi
        rad = np.maximum(hi - mid, mid - lo)
        bad = np.isnan(rad)
        return _ball(np.where(bad, 0.0, mid), np.where(bad, np.inf, _up(np.maximum(rad, 0.0))))

    # --- views -------------------------------------------------------------------------------
    @property
    def lo(self) -> np.ndarray:
        """Rigorous lower bounds (rounded down)."""
        return _down(self.mid - self.rad)

    @property
    def hi(self) -> np.ndarray:
        """Rigorous upper bounds (rounded up)."""
        return _up(self.mid + self.rad)

    @property
    def mag(self) -> np.ndarray:
        """Upper bounds of |x|."""
        return _up(np.abs(self.mid) + self.rad)

    @property
    def mig(self) -> np.ndarray:
        """Lower bounds of |x| (0 where the Ball contains 0)."""
        return np.maximum(_down(np.abs(self.mid) - self.rad), 0.0)

    @property
    def shape(self) -> tuple[int, ...]:
        return self.mid.shape

    @property
    def ndim(self) -> int:
        return self.mid.ndim

    def __len__(self) -> int:
        return len(self.mid)

    def __getitem__(self, idx) -> Ball:
        return _ball(self.mid[idx], self.rad[idx])

    @property
    def T(self) -> Ball:
        """The Ball with its last two axes swapped (a batch of transposed matrices)."""
        return _ball(np.swapaxes(self.mid, -1, -2), np.swapaxes(self.rad, -1, -2))

    def transpose(self, axes: Sequence[int]) -> Ball:
        return _ball(np.transpose(self.mid, axes), np.transpose(self.rad, axes))

    def reshape(self, *shape) -> Ball:
        return _ball(self.mid.reshape(*shape), self.rad.reshape(*shape))

    def __repr__(self) -> str:
        return f"Ball(mid={self.mid!r}, rad={self.rad!r})"

    # --- arithmetic --------------------------------------------------------------------------
    def __neg__(self) -> Ball:
        return _ball(-self.mid, self.rad)

    def __add__(self, other) -> Ball:
        o = _as_ball(other)
        mid = self.mid + o.mid
        return _ball(mid, (self.rad + o.rad + _U * np.abs(mid)) * _UP + _ETA)

    __radd__ = __add__

    def __sub__(self, other) -> Ball:
        return self + (-_as_ball(other))

    def __rsub__(self, other) -> Ball:
        return _as_ball(other) + (-self)

    def __mul__(self, other) -> Ball:
        o = _as_ball(other)
        mid = self.mid * o.mid
        with np.errstate(invalid="ignore"):  # 0·inf: a NaN radius, read as "anything" by lo/hi
            spread = np.abs(self.mid) * o.rad + self.rad * (np.abs(o.mid) + o.rad)
        return _ball(mid, (spread + _U * np.abs(mid)) * _UP + _ETA)

    __rmul__ = __mul__

    def sqr(self) -> Ball:
        """x² (tighter than x·x: one factor, not two independent ones)."""
        mid = self.mid * self.mid
        spread = self.rad * (2.0 * np.abs(self.mid) + self.rad)
        return _ball(mid, (spread + _U * mid) * _UP + _ETA)

    def __pow__(self, n: int) -> Ball:
        if n != 2:
            raise NotImplementedError("Ball supports only ** 2")
        return self.sqr()

    def reciprocal(self) -> Ball:
        """1/x; where the Ball may contain 0 the result is the whole line (radius inf)."""
        mig = self.mig
        ok = mig > 0.0
        m = np.where(ok, self.mid, 1.0)
        mid = np.where(ok, 1.0 / m, 0.0)
        with np.errstate(divide="ignore", invalid="ignore"):
            spread = self.rad / (np.abs(m) * np.where(ok, mig, 1.0))  # |1/x − 1/m| ≤ r/(|m|·mig)
        rad = (spread + _U * np.abs(mid)) * _UP + _ETA
        return _ball(mid, np.where(ok, rad, np.inf))

    def __truediv__(self, other) -> Ball:
        return self * _as_ball(other).reciprocal()

    def __rtruediv__(self, other) -> Ball:
        return _as_ball(other) * self.reciprocal()

    def __matmul__(self, other) -> Ball:
        o = _as_ball(other)
        k = self.shape[-1]
        mid = self.mid @ o.mid
        am, bm = np.abs(self.mid), np.abs(o.mid)
        with np.errstate(invalid="ignore"):
            spread = am @ o.rad + self.rad @ (bm + o.rad)
        rounding = _gamma(k + 1) * (am @ bm)
        return _ball(mid, (spread + rounding) * (1.0 + 2.0 * _gamma(k + 3)) + k * _ETA)

    def __rmatmul__(self, other) -> Ball:
        return _as_ball(other) @ self

    def sum(self, axis: int | None = None) -> Ball:
        """Sum over ``axis`` (all elements when None)."""
        k = self.mid.size if axis is None else self.shape[axis]
        mid = self.mid.sum(axis=axis)
        bound = self.rad.sum(axis=axis) + _gamma(k) * np.abs(self.mid).sum(axis=axis)
        return _ball(mid, bound * (1.0 + 2.0 * _gamma(k + 1)) + k * _ETA)

    # --- set operations ----------------------------------------------------------------------
    def contains(self, x) -> np.ndarray:
        """Elementwise: x lies in the Ball (x a float array, or a Ball: wholly inside)."""
        if isinstance(x, Ball):
            return (x.lo >= self.lo) & (x.hi <= self.hi)
        x = np.asarray(x, dtype=float)
        return (x >= self.lo) & (x <= self.hi)

    def interior_of(self, other: Ball) -> np.ndarray:
        """Elementwise: this Ball lies strictly inside ``other``."""
        inner_lo, inner_hi = _up(other.mid - other.rad), _down(other.mid + other.rad)
        return (self.lo > inner_lo) & (self.hi < inner_hi)

    def intersect(self, other: Ball) -> tuple[Ball, np.ndarray]:
        """The intersection (rounded outward) and where it is non-empty."""
        lo = np.maximum(self.lo, other.lo)
        hi = np.minimum(self.hi, other.hi)
        nonempty = lo <= hi
        return Ball.from_bounds(lo, np.where(nonempty, hi, lo)), nonempty

    # --- norms -------------------------------------------------------------------------------
    def norm_inf(self) -> np.ndarray:
        """Upper bounds of the ∞-norm of every vector in the Ball (over the last axis)."""
        return self.mag.max(axis=-1)

    def opnorm_inf(self) -> np.ndarray:
        """Upper bounds of the ∞-operator norm (max row sum) of every matrix in the Ball."""
        k = self.shape[-1]
        return (self.mag.sum(axis=-1) * (1.0 + 2.0 * _gamma(k + 1))).max(axis=-1)


# --- elementary functions ------------------------------------------------------------------------
def _clamp_unit(mid: np.ndarray, rad: np.ndarray) -> Ball:
    """Intersect a Ball of sines or cosines with [−1, 1]."""
    b = _ball(mid, rad)
    return Ball.from_bounds(np.maximum(b.lo, -1.0), np.minimum(b.hi, 1.0))


def sin(x: Ball) -> Ball:
    """sin over a Ball: |sin ξ − sin m| ≤ r·min(1, |cos m| + r) (mean value theorem)."""
    mid, slope = np.sin(x.mid), np.minimum(1.0, np.abs(np.cos(x.mid)) + x.rad + LIBM_ULPS * _U)
    rad = (x.rad * slope + 2.0 * LIBM_ULPS * _U * np.abs(mid)) * _UP + _ETA
    return _clamp_unit(mid, rad)


def cos(x: Ball) -> Ball:
    """cos over a Ball: |cos ξ − cos m| ≤ r·min(1, |sin m| + r)."""
    mid, slope = np.cos(x.mid), np.minimum(1.0, np.abs(np.sin(x.mid)) + x.rad + LIBM_ULPS * _U)
    rad = (x.rad * slope + 2.0 * LIBM_ULPS * _U * np.abs(mid)) * _UP + _ETA
    return _clamp_unit(mid, rad)


def _monotone(f, x: Ball, lo_clip: float | None = None) -> Ball:
    lo, hi = x.lo, x.hi
    if lo_clip is not None:
        lo = np.maximum(lo, lo_clip)
    with np.errstate(invalid="ignore"):
        return Ball.from_bounds(_down(f(lo), LIBM_ULPS), _up(f(hi), LIBM_ULPS))


def sqrt(x: Ball) -> Ball:
    """√ over the non-negative part of a Ball (a Ball wholly below 0 gives NaN bounds → radius inf)."""
    return _monotone(np.sqrt, x, lo_clip=0.0)


def arctan(x: Ball) -> Ball:
    """arctan over a Ball (monotone: the image of its bounds)."""
    return _monotone(np.arctan, x)


ATANC_SERIES_BELOW = 0.25  # atanc by its power series below this t (the closed forms cancel there)
ATANC_TERMS = 40  # terms of that series: the first omitted one is below 4⁻⁴⁰·(a few) < 10⁻²²


def _atanc_points(t: np.ndarray, derivative: int) -> Ball:
    """Enclosures of u^(d)(t), u(t) = arctan(√t)/√t, at exact float points t ≥ 0 (inf allowed: 0).

    Below ATANC_SERIES_BELOW the alternating series u^(d)(t) = Σ_{n≥d} (−1)^n n!/(n−d)! t^(n−d)/(2n+1)
    (terms decreasing: the first omitted one bounds the rest); above, the closed forms
    u = arctan(s)/s (s = √t), u′ = (1/(1 + t) − u)/(2t), u″ = (−1/(1 + t)² − 3u′)/(2t), in Ball arithmetic."""
    t = np.asarray(t, float)
    small = t < ATANC_SERIES_BELOW
    ts = Ball(np.where(small, t, 0.0))
    top = derivative + ATANC_TERMS

    def coefficient(n: int) -> float:
        falling = float(np.prod(np.arange(n - derivative + 1, n + 1, dtype=float)))
        return (-1.0) ** n * falling / (2 * n + 1)

    series = Ball(np.full(t.shape, coefficient(top - 1)))
    for n in range(top - 2, derivative - 1, -1):  # Horner in t
        series = series * ts + coefficient(n)
    tail = abs(coefficient(top)) * np.where(small, t, 0.0) ** ATANC_TERMS
    series = _ball(series.mid, _up(series.rad + tail))
    finite = np.isfinite(t)
    tb = Ball(np.where(small | ~finite, 1.0, t))
    s = sqrt(tb)
    u = arctan(s) / s
    a = (tb + 1.0).reciprocal()
    closed = u
    if derivative >= 1:
        du = (a - u) / (tb * 2.0)
        closed = du if derivative == 1 else (-(a.sqr()) - du * 3.0) / (tb * 2.0)
    mid = np.where(small, series.mid, np.where(finite, closed.mid, 0.0))
    rad = np.where(small, series.rad, np.where(finite, closed.rad, 0.0))
    return _ball(mid, rad)


def atanc(t: Ball, derivative: int = 0) -> Ball:
    """u(t) = arctan(√t)/√t (u(0) = 1), or its ``derivative``-th derivative (0, 1, 2), over the
    non-negative part of a Ball t.  u(t) = ∫₀¹ ds/(1 + t s²) is completely monotone ((−1)^d u^(d) ≥ 0
    and decreasing), so each is monotone and its image is spanned by the values at the Ball's ends.
    (The rotation angle of the Cayley vector g is 2 arctan|g| = 2|g| u(|g|²), a smooth function of g.)"""
    if derivative not in (0, 1, 2):
        raise ValueError("atanc: derivative must be 0, 1 or 2")
    lo, hi = np.maximum(t.lo, 0.0), np.maximum(t.hi, 0.0)
    at_lo, at_hi = _atanc_points(lo, derivative), _atanc_points(hi, derivative)
    if derivative == 1:  # increasing (u′ < 0 rising to 0)
        return Ball.from_bounds(at_lo.lo, at_hi.hi)
    return Ball.from_bounds(at_hi.lo, at_lo.hi)  # u, u″ decreasing


def square(x: Ball) -> Ball:
    """x² as the interval [mig², mag²] (rounded outward): never below 0, unlike ``x.sqr()``, whose
    midpoint–radius form gives [−1, 1] for x ∈ [−1, 1]."""
    low = np.maximum(_down(x.mig * x.mig), 0.0)
    return Ball.from_bounds(low, _up(x.mag * x.mag))


def prod(x: Ball, axis: int = -1) -> Ball:
    """The product of the Balls along ``axis``: {Π x_j} ⊆ Π m_j ± (Π(|m_j| + r_j) − Π|m_j|), the
    floating-point products' errors (γ_k relative) added."""
    k = x.shape[axis]
    g = _gamma(k + 1)
    mid = np.prod(x.mid, axis=axis)
    am = np.abs(x.mid)
    with np.errstate(invalid="ignore"):
        p1 = np.prod(am + x.rad, axis=axis)
        p0 = np.prod(am, axis=axis)
        rad = (p1 * (1.0 + g) - p0 * (1.0 - g) + g * (1.0 + g) * p0) * _UP + k * _ETA
    return _ball(mid, _up(rad))


def hull(a: Ball, b: Ball) -> Ball:
    """The smallest Ball (up to rounding) containing both."""
    return Ball.from_bounds(np.minimum(a.lo, b.lo), np.maximum(a.hi, b.hi))


def stack(balls: Sequence[Ball], axis: int = 0) -> Ball:
    """numpy.stack for Balls."""
    return _ball(np.stack([b.mid for b in balls], axis=axis), np.stack([b.rad for b in balls], axis=axis))


def concatenate(balls: Sequence[Ball], axis: int = 0) -> Ball:
    """numpy.concatenate for Balls."""
    return _ball(np.concatenate([b.mid for b in balls], axis=axis),
                np.concatenate([b.rad for b in balls], axis=axis))


# --- linear algebra ------------------------------------------------------------------------------
def _approximate_inverse(M: np.ndarray) -> np.ndarray:
    """inv(M) for a batch, with zeros where a matrix is singular (its bounds then come out inf)."""
    try:
        return np.linalg.inv(M)
    except np.linalg.LinAlgError:
        flat = M.reshape(-1, *M.shape[-2:])
        out = np.zeros_like(flat)
        for i, m in enumerate(flat):
            try:
                out[i] = np.linalg.inv(m)
            except np.linalg.LinAlgError:
                pass
        return out.reshape(M.shape)


def _contraction(A: Ball) -> tuple[np.ndarray, Ball]:
    """Y ≈ mid(A)⁻¹ and the Ball E ∋ I − Y·A for every A in the Ball."""
    Y = _approximate_inverse(A.mid)
    n = A.shape[-1]
    E = _ball(np.broadcast_to(np.eye(n), A.shape)) - _ball(Y) @ A
    return Y, E


def inverse_norm_bound(A: Ball | np.ndarray) -> np.ndarray:
    """Upper bounds of ‖A⁻¹‖_∞ valid for every matrix in the Ball ``A`` (…, n, n).

    With Y ≈ mid(A)⁻¹ and e ≥ ‖I − YA‖_∞: if e < 1, every A in the Ball is invertible and
    ‖A⁻¹‖ ≤ ‖Y‖/(1 − e) (a Neumann series).  Where e ≥ 1 the bound is inf (nothing proven).
    """
    A = _as_ball(A)
    return _inverse_norm_from(*_contraction(A))


def _inverse_norm_from(Y: np.ndarray, E: Ball) -> np.ndarray:
    e = E.opnorm_inf()
    y = _ball(Y).opnorm_inf()
    with np.errstate(divide="ignore"):
        bound = _up(y / _down(1.0 - e))
    return np.where(e < 1.0, bound, np.inf)


def solve_enclosure(A: Ball | np.ndarray, b: Ball | np.ndarray) -> Ball:
    """A Ball containing A⁻¹b for every A and b in their Balls (A: (…, n, n), b: (…, n)).

    x̃ = Y·mid(b), r ∋ b − A·x̃; then x − x̃ = Y r + E (x − x̃) with E ∋ I − YA, so with
    δ = ‖Y r‖/(1 − ‖E‖) ≥ ‖x − x̃‖_∞ the components obey |x − x̃|_i ≤ |Y r|_i + (|E|·1)_i δ.
    Where ‖E‖_∞ ≥ 1 the radius is inf.
    """
    A, b = _as_ball(A), _as_ball(b)
    return _solve_from(A, b, *_contraction(A))


def solve_and_inverse_norm(A: Ball | np.ndarray, b: Ball | np.ndarray) -> tuple[Ball, np.ndarray]:
    """``solve_enclosure(A, b)`` and ``inverse_norm_bound(A)`` at once, from one approximate inverse and
    one contraction bound (half the work of the two calls; the same results)."""
    A, b = _as_ball(A), _as_ball(b)
    Y, E = _contraction(A)
    return _solve_from(A, b, Y, E), _inverse_norm_from(Y, E)


def _solve_from(A: Ball, b: Ball, Y: np.ndarray, E: Ball) -> Ball:
    x0 = np.einsum("...ij,...j->...i", Y, b.mid)
    r = b - (A @ _ball(x0)[..., None])[..., 0]
    Yr = (_ball(Y) @ r[..., None])[..., 0]
    e_rows = E.mag.sum(axis=-1) * (1.0 + 2.0 * _gamma(A.shape[-1] + 1))
    e = e_rows.max(axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        delta = _up(Yr.norm_inf() / _down(1.0 - e))
        rad = _up(Yr.mag + e_rows * delta[..., None])
    return _ball(x0, np.where((e < 1.0)[..., None], rad, np.inf))
