"""Second-order forward-mode jets (value, gradient, Hessian), generic over the number type.

A :class:`Jet` of a tensor quantity of shape S, batched over B points (or boxes) and n variables, holds

    v (B, *S),   g (B, n, *S) = ∂v/∂x_k,   H (B, n, n, *S) = ∂²v/∂x_k∂x_l.

Its components are numpy arrays (:data:`FLOATS`) or midpoint–radius enclosures
(:class:`nbody_eq.intervals.Ball`, :data:`BALLS`); every operation is written once over the small
namespace :class:`Numbers` (constants, sin, cos, stack), so the same code evaluates the potential of the
mechanism as built at float points (Newton steps, tests) and encloses it over boxes (the Krawczyk
certificate, :mod:`nbody_eq.equilibria.as_built_certificate`).  The tensor axes are always the
trailing ones, so matrix products are plain ``@`` on (…, m, k) arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


class Numbers:
    """The operations a jet needs from its number type (numpy floats: this class)."""

    name = "floats"

    def const(self, x) -> Any:
        """An exact constant of this number type."""
        return np.asarray(x, float)

    def sin(self, x):
        return np.sin(x)

    def cos(self, x):
        return np.cos(x)

    def stack(self, items: list, axis: int):
        return np.stack(items, axis=axis)

    def square(self, x):
        return x * x

    def sqrt(self, x):
        return np.sqrt(x)

    def transpose(self, x, axes: tuple[int, ...]):
        return x.transpose(axes)

    def concatenate(self, items: list, axis: int):
        return np.concatenate(items, axis=axis)

    def reciprocal(self, x):
        return 1.0 / x

    def arctan(self, x):
        return np.arctan(x)

    def atanc(self, t, derivative: int):
        """u^(d)(t), u(t) = arctan(√t)/√t (:func:`nbody_eq.intervals.atanc`), at float points."""
        from nbody_eq.intervals import _atanc_points

        return _atanc_points(np.maximum(t, 0.0), derivative).mid

    def where(self, mask, a, b):
        """Per element: a where ``mask``, else b (``mask`` broadcasting against the leading axes)."""
        return np.where(_lead(mask, a), a, b)

    def anything(self, shape):
        """An unknown value of this shape (floats: NaN)."""
        return np.full(shape, np.nan)


def _lead(mask, x):
    """``mask`` (B,) given the trailing unit axes to broadcast against x (B, …)."""
    mask = np.asarray(mask)
    return mask.reshape(mask.shape + (1,) * (np.ndim(getattr(x, "mid", x)) - mask.ndim))


class BallNumbers(Numbers):
    """Midpoint–radius enclosures (:mod:`nbody_eq.intervals`): every result encloses the exact one."""

    name = "balls"

    def const(self, x):
        from nbody_eq.intervals import Ball

        return Ball(np.asarray(x, float))

    def sin(self, x):
        from nbody_eq.intervals import sin

        return sin(x)

    def cos(self, x):
        from nbody_eq.intervals import cos

        return cos(x)

    def square(self, x):
        from nbody_eq.intervals import square

        return square(x)

    def sqrt(self, x):
        from nbody_eq.intervals import sqrt

        return sqrt(x)

    def stack(self, items: list, axis: int):
        from nbody_eq.intervals import stack

        return stack(items, axis=axis)

    def concatenate(self, items: list, axis: int):
        from nbody_eq.intervals import concatenate

        return concatenate(items, axis=axis)

    def reciprocal(self, x):
        return x.reciprocal()

    def arctan(self, x):
        from nbody_eq.intervals import arctan

        return arctan(x)

    def atanc(self, t, derivative: int):
        from nbody_eq.intervals import atanc

        return atanc(t, derivative)

    def where(self, mask, a, b):
        from nbody_eq.intervals import Ball

        m = _lead(mask, a.mid)
        return Ball(np.where(m, a.mid, b.mid), np.where(m, a.rad, b.rad))

    def anything(self, shape):
        """The whole line (an enclosure that proves nothing)."""
        from nbody_eq.intervals import Ball

        return Ball(np.zeros(shape), np.inf)


FLOATS = Numbers()
BALLS = BallNumbers()


@dataclass(frozen=True)
class Jet:
    """Value, gradient and Hessian of a tensor quantity (module docstring); ``nums`` its number type."""

    v: Any
    g: Any
    H: Any
    nums: Numbers

    # ------------------------------------------------------------------ construction
    @staticmethod
    def variables(x, nums: Numbers) -> list[Jet]:
        """The coordinate functions x_k (k < n) at the points ``x`` (B, n), one scalar jet each."""
        B, n = x.shape
        eye = np.eye(n)
        zero = nums.const(np.zeros((B, n, n)))
        return [Jet(x[:, k], nums.const(np.broadcast_to(eye[k], (B, n))), zero, nums) for k in range(n)]

    def constant_like(self, value) -> Jet:
        """A constant tensor (no dependence on x), shaped to combine with this jet."""
        value = np.asarray(value, float)
        B, n = self.g.shape[0], self.g.shape[1]
        shape = value.shape
        return Jet(self.nums.const(np.broadcast_to(value, (B,) + shape)),
                   self.nums.const(np.zeros((B, n) + shape)), self.nums.const(np.zeros((B, n, n) + shape)),
                   self.nums)

    @property
    def shape(self) -> tuple[int, ...]:
        """The tensor shape S."""
        return tuple(self.v.shape[1:])

    # ------------------------------------------------------------------ tail helpers
    def _tail(self, k: int) -> tuple:
        """Index that adds k unit axes after the batch (or derivative) axes, before the tensor axes."""
        return (slice(None),) + (None,) * k

    def _tensor(self, value, lead: int) -> Any:
        """Broadcast a tensor of shape S to a component with ``lead`` leading axes."""
        return value[(slice(None),) + (None,) * (lead - 1)]

    # ------------------------------------------------------------------ arithmetic
    def __add__(self, other) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.v + other.v, self.g + other.g, self.H + other.H, self.nums)
        return Jet(self.v + other, self.g, self.H, self.nums)

    def __sub__(self, other) -> Jet:
        if isinstance(other, Jet):
            return Jet(self.v - other.v, self.g - other.g, self.H - other.H, self.nums)
        return Jet(self.v - other, self.g, self.H, self.nums)

    def __neg__(self) -> Jet:
        return Jet(-self.v, -self.g, -self.H, self.nums)

    def scale(self, c) -> Jet:
        """This jet times a constant (a float, or an ndarray broadcasting against the tensor shape)."""
        c = c if np.isscalar(c) else np.asarray(c, float)
        return Jet(self.v * c, self.g * c, self.H * c, self.nums)

    def mul(self, other: Jet) -> Jet:
        """The elementwise product (tensor shapes broadcast)."""
        a, b = self, other
        v = a.v * b.v
        g = a.g * b.v[:, None] + a.v[:, None] * b.g
        H = (a.H * b.v[:, None, None] + a.v[:, None, None] * b.H
             + a.g[:, :, None] * b.g[:, None, :] + a.g[:, None, :] * b.g[:, :, None])
        return Jet(v, g, H, self.nums)

    def square(self) -> Jet:
        """The square of a scalar jet (its value enclosed tightly: never below 0)."""
        v2 = self.v * 2.0
        g = self.g * v2[:, None]
        H = self.H * v2[:, None, None] + (self.g[:, :, None] * self.g[:, None, :]) * 2.0
        return Jet(self.nums.square(self.v), g, H, self.nums)

    def rows(self, c) -> Jet:
        """This jet times a constant per batch row: c (B,) or (B, *S)."""
        c = np.asarray(c, float)
        c = c.reshape(c.shape + (1,) * (len(self.shape) + 1 - c.ndim))
        return Jet(self.v * c, self.g * c[:, None], self.H * c[:, None, None], self.nums)

    def rows_matmul(self, M) -> Jet:
        """A constant matrix per batch row (B, k, l) times this matrix jet on the left: M @ self."""
        M = np.asarray(M, float)
        return Jet(M @ self.v, M[:, None] @ self.g, M[:, None, None] @ self.H, self.nums)

    def where(self, mask, other: Jet) -> Jet:
        """Per batch row: this jet where ``mask`` (B,), else ``other``."""
        n = self.nums
        return Jet(n.where(mask, self.v, other.v), n.where(mask, self.g, other.g),
                   n.where(mask, self.H, other.H), n)

    def unknown(self, mask) -> Jet:
        """This jet with the rows ``mask`` (B,) replaced by "anything" (not enclosed: proves nothing)."""
        n = self.nums
        return Jet(*(n.where(mask, n.anything(c.shape), c) for c in (self.v, self.g, self.H)), n)

    def times_constant(self, M) -> Jet:
        """This scalar jet times a constant tensor M: a tensor jet of M's shape."""
        M = np.asarray(M, float)
        ex = (Ellipsis,) + (None,) * M.ndim
        return Jet(self.v[ex] * M, self.g[ex] * M, self.H[ex] * M, self.nums)

    def times_scalar(self, s: Jet) -> Jet:
        """This tensor jet times a scalar jet ``s``."""
        k = len(self.shape)
        ex = (Ellipsis,) + (None,) * k
        return Jet(s.v[ex], s.g[ex], s.H[ex], self.nums).mul(self)

    def __matmul__(self, other) -> Jet:
        """The matrix product with a jet or a constant matrix (tensor shapes (…, m, k) @ (…, k, l))."""
        a = self
        if not isinstance(other, Jet):
            M = np.asarray(other, float)
            return Jet(a.v @ M, a.g @ M, a.H @ M, self.nums)
        b = other
        v = a.v @ b.v
        g = a.g @ b.v[:, None] + a.v[:, None] @ b.g
        H = (a.H @ b.v[:, None, None] + a.v[:, None, None] @ b.H
             + a.g[:, :, None] @ b.g[:, None, :] + a.g[:, None, :] @ b.g[:, :, None])
        return Jet(v, g, H, self.nums)

    def rmatmul(self, M) -> Jet:
        """The constant matrix M times this jet: M @ self."""
        Mt = np.swapaxes(np.asarray(M, float), -1, -2)
        return (self.T @ Mt).T

    @property
    def T(self) -> Jet:
        """Swap the last two tensor axes."""
        return Jet(*(self._swap(c) for c in (self.v, self.g, self.H)), self.nums)

    def _swap(self, c):
        axes = list(range(c.ndim))
        axes[-1], axes[-2] = axes[-2], axes[-1]
        return self.nums.transpose(c, tuple(axes))

    def tail_transpose(self, perm: tuple[int, ...]) -> Jet:
        """Permute the tensor axes."""
        out = []
        for lead, c in zip((1, 2, 3), (self.v, self.g, self.H), strict=True):
            out.append(self.nums.transpose(c, tuple(range(lead)) + tuple(lead + p for p in perm)))
        return Jet(*out, self.nums)

    def tail_reshape(self, shape: tuple[int, ...]) -> Jet:
        """Reshape the tensor axes."""
        out = [c.reshape(tuple(c.shape[:lead]) + tuple(shape))
               for lead, c in zip((1, 2, 3), (self.v, self.g, self.H), strict=True)]
        return Jet(*out, self.nums)

    def total(self) -> Jet:
        """The sum over every tensor axis (a scalar jet)."""
        k = len(self.shape)
        if k == 0:
            return self
        v, g, H = self.v, self.g, self.H
        for _ in range(k):
            v, g, H = v.sum(axis=-1), g.sum(axis=-1), H.sum(axis=-1)
        return Jet(v, g, H, self.nums)

    def apply(self, f, df, d2f) -> Jet:
        """f of a scalar jet, given f, f′ and f″ evaluated by the caller's number type."""
        fv, d1, d2 = f(self.v), df(self.v), d2f(self.v)
        g = self.g * d1[:, None]
        H = self.H * d1[:, None, None] + (self.g[:, :, None] * self.g[:, None, :]) * d2[:, None, None]
        return Jet(fv, g, H, self.nums)

    def sin(self) -> Jet:
        n = self.nums
        return self.apply(n.sin, n.cos, lambda x: -n.sin(x))

    def cos(self) -> Jet:
        n = self.nums
        return self.apply(n.cos, lambda x: -n.sin(x), lambda x: -n.cos(x))

    def reciprocal(self) -> Jet:
        """1/x of a scalar jet (x bounded away from 0 by the caller)."""
        n = self.nums

        def f(x):
            return n.reciprocal(x)

        return self.apply(f, lambda x: -n.square(f(x)), lambda x: f(x) * n.square(f(x)) * 2.0)

    def rsqrt(self) -> Jet:
        """1/√x of a scalar jet (x bounded away from 0 by the caller)."""
        n = self.nums

        def f(x):
            return n.reciprocal(n.sqrt(x))

        return self.apply(f, lambda x: f(x) * n.square(f(x)) * -0.5,
                          lambda x: f(x) * n.square(n.square(f(x))) * 0.75)

    def arctan(self) -> Jet:
        n = self.nums

        def d1(x):
            return n.reciprocal(n.square(x) + 1.0)

        return self.apply(n.arctan, d1, lambda x: x * n.square(d1(x)) * -2.0)

    def atanc(self) -> Jet:
        """u(t) = arctan(√t)/√t of a scalar jet t ≥ 0."""
        n = self.nums
        return self.apply(lambda t: n.atanc(t, 0), lambda t: n.atanc(t, 1), lambda t: n.atanc(t, 2))


def stack(jets: list[Jet], axis: int) -> Jet:
    """Stack tensor jets along a new tensor axis ``axis`` (counted from the end when negative)."""
    nums = jets[0].nums
    k = len(jets[0].shape)
    ax = axis if axis < 0 else axis - k - 1  # as a negative axis of the tensor part
    out = [nums.stack([getattr(j, name) for j in jets], axis=ax) for name in ("v", "g", "H")]
    return Jet(*out, nums)
