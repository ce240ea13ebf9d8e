"""M(θ) of the mechanism as built as a trigonometric polynomial, for tight enclosures over boxes.

Every body's attitude in the reference body's axes is a product, along the tree, of
Rot(h, θ) = h hᵀ + cos θ (I − h hᵀ) + sin θ h̃ and constant matrices C: linear in (cos θ_j, sin θ_j) for
each joint angle on the body's path.  So M(θ) = Σ_ij P_i A_ij P_jᵀ (as_built_certificate._M) is of degree
two in each angle, and in the Fourier basis {1, cos θ, sin θ, cos 2θ, sin 2θ} per angle

    M(θ) = Σ_t M_t Π_j φ_{t_j}(θ_j).

The coefficients M_t are formed once, in interval arithmetic (they enclose the exact ones).  Their point:
the parts of M a hinge does not change (a wing's moments about its own axis) are constant terms here,
where the interval evaluation of the products P_i A P_jᵀ over a box counts them in every factor — about
twenty times wider on the buses of benchmarks/as_built.py.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from nbody_eq.equilibria.as_built_jets import Jet, Numbers
from nbody_eq.intervals import Ball, cos, prod, sin, stack
from nbody_eq.model.so3 import skew

# the product of two linear factors in one angle, (1, cos, sin) × (1, cos, sin), in the Fourier basis
# (0: 1, 1: cos θ, 2: sin θ, 3: cos 2θ, 4: sin 2θ): a list of (basis function, weight)
_PRODUCT = {
    (0, 0): ((0, 1.0),), (0, 1): ((1, 1.0),), (0, 2): ((2, 1.0),),
    (1, 0): ((1, 1.0),), (2, 0): ((2, 1.0),),
    (1, 1): ((0, 0.5), (3, 0.5)), (1, 2): ((4, 0.5),), (2, 1): ((4, 0.5),),
    (2, 2): ((0, 0.5), (3, -0.5)),
}


class NotTrigonometric(Exception):
    """The mechanism has joint variables other than hinge and universal angles."""


def _mul_linear(a: dict, b: dict, transpose_b: bool = False) -> dict:
    """The product of two polynomials in disjoint angles (keys per angle 0: 1, 1: cos, 2: sin)."""
    out: dict = {}
    for ka, A in a.items():
        for kb, B in b.items():
            key = tuple(x + y for x, y in zip(ka, kb, strict=True))
            term = A @ (B.T if transpose_b else B)
            out[key] = out[key] + term if key in out else term
    return out


@dataclass(frozen=True)
class TrigonometricM:
    """M(θ) = Σ_t M_t Π_j φ_{t_j}(θ_j): ``keys`` (T, m) the basis function per angle, ``coefficients`` a
    Ball (T, 3, 3)."""

    keys: np.ndarray
    coefficients: Ball

    @staticmethod
    def of(form) -> TrigonometricM:
        """The expansion of the M of ``form`` (an ``as_built_certificate.Formulation``)."""
        mech, system = form.mech, form.mech.system
        m = len(form.columns)
        where = {c: j for j, c in enumerate(form.columns)}
        zero = (0,) * m

        def rot(column: int, axis) -> dict:
            if column not in where:  # a held coordinate: the identity
                return {zero: Ball(np.eye(3))}
            h = np.asarray(axis, float)
            hh = np.outer(h, h)
            j = where[column]
            kc = tuple(1 if i == j else 0 for i in range(m))
            ks = tuple(2 if i == j else 0 for i in range(m))
            return {zero: Ball(hh), kc: Ball(np.eye(3)) - Ball(hh), ks: Ball(skew(h))}

        for slot in mech.slots:
            if slot.kind != "angles":
                raise NotTrigonometric(f"joint '{system.joints[slot.joint].name}' is a ball-type joint")
        P: list = [None] * system.n
        P[0] = {zero: Ball(np.eye(3))}
        for a, near, far in mech.order:
            slot, joint = mech.slots[a], system.joints[a]
            rel = _mul_linear(rot(slot.column, joint.axes[0]), {zero: Ball(np.asarray(joint.built, float))})
            if joint.type == "universal":
                rel = _mul_linear(rel, rot(slot.column + 1, joint.axes[1]))
            if joint.bodies[0] != near:
                rel = {k: v.T for k, v in rel.items()}
            P[far] = _mul_linear(P[near], rel)
        A = form.deviatoric()[0]
        terms: dict = {}
        for i, j in itertools.product(range(system.n), repeat=2):
            block = Ball(A[3 * i:3 * i + 3, 3 * j:3 * j + 3])
            if not np.any(block.mid):
                continue
            for ki, Pi in P[i].items():
                left = Pi @ block
                for kj, Pj in P[j].items():
                    term = left @ Pj.T
                    per_angle = [_PRODUCT[(x, y)] for x, y in zip(ki, kj, strict=True)]
                    for combo in itertools.product(*per_angle):
                        key = tuple(f for f, _ in combo)
                        weight = float(np.prod([w for _, w in combo]))  # a power of ½: exact
                        t = term * weight
                        terms[key] = terms[key] + t if key in terms else t
        keys = np.array(list(terms), dtype=int).reshape(len(terms), m)
        coef = stack(list(terms.values()), axis=0)
        return TrigonometricM(keys, coef)

    def jet(self, theta, nums: Numbers, *, order: int = 2) -> Jet:
        """M, ∂M, ∂²M at the points or boxes θ (B, m) — a Jet of number type ``nums``.  A derivative in
        θ_i takes only the terms that depend on θ_i (the others are constant in it).  ``order`` 0: M alone,
        1: M and ∂M (the derivatives not asked for are zeros, not computed)."""
        balls = nums.name == "balls"
        X = theta if balls else Ball(np.asarray(theta, float))
        B, m = X.shape
        keys, T = self.keys, len(self.keys)
        basis = []  # per angle: the 5 basis functions' value, first and second derivative, Balls (B, 5)
        for j in range(m):
            t = X[:, j]
            c1, s1 = cos(t), sin(t)
            c2, s2 = cos(t * 2.0), sin(t * 2.0)
            zero, one = Ball(np.zeros(B)), Ball(np.ones(B))
            basis.append((stack([one, c1, s1, c2, s2], axis=1),
                          stack([zero, -s1, c1, s2 * -2.0, c2 * 2.0], axis=1),
                          stack([zero, -c1, -s1, c2 * -4.0, s2 * -4.0], axis=1)))
        coef = self.coefficients.reshape(T, 9)

        def term_sum(orders: dict) -> Ball:
            """Σ_t M_t ∂^orders Π_j φ_{t_j}(θ_j) (B, 3, 3)."""
            sel = np.flatnonzero(np.all(keys[:, list(orders)] != 0, axis=1)) if orders else np.arange(T)
            if not len(sel):
                return Ball(np.zeros((B, 3, 3)))
            active = [j for j in range(m) if np.any(keys[sel, j] != 0)]
            if not active:
                return (Ball(np.ones((B, len(sel)))) @ coef[sel]).reshape(B, 3, 3)
            factors = stack([basis[j][orders.get(j, 0)][:, keys[sel, j]] for j in active], axis=-1)
            return (prod(factors, axis=-1) @ coef[sel]).reshape(B, 3, 3)

        value = term_sum({})
        if order == 0 or m == 0:  # M alone, or M of no variable
            g, H = Ball(np.zeros((B, m, 3, 3))), Ball(np.zeros((B, m, m, 3, 3)))
        else:
            g = stack([term_sum({i: 1}) for i in range(m)], axis=1)
            if order == 1:
                H = Ball(np.zeros((B, m, m, 3, 3)))
            else:
                pairs = {(i, k): term_sum({i: 2} if i == k else {i: 1, k: 1}) for i in range(m)
                         for k in range(i, m)}
                H = stack([stack([pairs[min(i, k), max(i, k)] for k in range(m)], axis=1)
                           for i in range(m)], axis=1)
        if balls:
            return Jet(value, g, H, nums)
        return Jet(value.mid, g.mid, H.mid, nums)
