"""The certificate of the mechanism as built (issue 20): interval branch-and-prune with the Krawczyk
operator over a compact fundamental domain of the configuration space (docs/physics.md, "The
certificate of the mechanism as built").

Coordinates.  x = (p, θ): the reference body's attitude in the Cayley chart

    R_0 = Cayley(p) = ((1 − pᵀp) I + 2 p pᵀ + 2 p̃) / (1 + pᵀp),   q = (1, p)/|(1, p)|,

(the unit quaternion whose scalar part is its largest component when |p_i| ≤ 1), and the angles θ of
every built hinge and universal joint, except the free-spin coordinates (held at 0: a continuum).  The
180° turns of the whole system about x1, x2, x3 leave V invariant and map the chart "q_0 largest"
onto the charts "q_k largest", so p ∈ [−1, 1]³ is a fundamental domain of the root attitude; the search
box is widened by CHART_MARGIN so that solutions on its faces (turns by 90° or 120°, common among
equilibria) lie inside it, and the copies found there are identified rigorously.  Angles: θ_s ∈
[rest_s − π, rest_s + π] with a spring (V is smooth inside, the spring measuring the smaller turn),
[−π − ANGLE_MARGIN, π + ANGLE_MARGIN] without (periodic; copies 2π apart are identified).

V in these coordinates.  With P_i the attitude of body i in body 0's axes (products of Rot(h, θ)·C along
the tree), M(θ) = Σ_ij P_i A_ij P_jᵀ and G(p) = R_0ᵀ diag(0, 1, −3) R_0,

    V = −½ Σ_ab M_ab G_ab + ½ Σ_s k_s (θ_s − rest_s)²

(−½ Σ_ij (u_iᵀ A_ij u_j − 3 w_iᵀ A_ij w_j) with u_i = P_iᵀ R_0ᵀ e2, w_i = P_iᵀ R_0ᵀ e3).  F = ∇V vanishes
exactly at the critical points; F and its Jacobian (the Hessian) come from one second-order jet
(:mod:`nbody_eq.equilibria.as_built_jets`), over floats or over interval boxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from nbody_eq.equilibria.as_built_jets import BALLS, FLOATS, Jet, Numbers, stack
from nbody_eq.model.as_built import Mechanism, State, wrap
from nbody_eq.model.rotations import skew
from nbody_eq.tolerances import ANGLE_MARGIN, CHART_MARGIN

GRAVITY_WEIGHTS = np.diag([0.0, 1.0, -3.0])  # G = R_0ᵀ diag(0, 1, −3) R_0
TURN_AXES = np.eye(3)  # the 180° turns of the whole system: about x1, x2, x3


class NotCertifiable(Exception):
    """The formulation does not cover this mechanism (the reason is the message)."""


def cayley(p: np.ndarray) -> np.ndarray:
    """R_0 = Cayley(p) for p (N, 3) -> (N, 3, 3)."""
    p = np.asarray(p, float)
    s = np.sum(p * p, axis=-1)[:, None, None]
    K = np.zeros((len(p), 3, 3))
    K[:, 0, 1], K[:, 0, 2], K[:, 1, 2] = -p[:, 2], p[:, 1], -p[:, 0]
    K = K - np.swapaxes(K, 1, 2)
    return ((1.0 - s) * np.eye(3) + 2.0 * p[:, :, None] * p[:, None, :] + 2.0 * K) / (1.0 + s)


def turn_quaternion_map(c: int) -> np.ndarray:
    """L (4, 4) with (w′, v′) = L (w, v): the quaternion of D_c R when (w, v) is R's, D_c the 180° turn
    about x_c (c = 1, 2, 3; c = 0: the identity).  Left multiplication by (0, e_c)."""
    if c == 0:
        return np.eye(4)
    e = TURN_AXES[c - 1]
    L = np.zeros((4, 4))
    L[0, 1:] = -e
    L[1:, 0] = e
    L[1:, 1:] = skew(e)
    return L


def chart_coordinates(R0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(p, c) per attitude (N, 3, 3): the turn c with D_c R_0 in the chart "q_0 largest" and its p."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(np.asarray(R0, float)).as_quat().reshape(-1, 4)
    q = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    c = np.argmax(np.abs(q), axis=1)
    out = np.zeros((len(q), 3))
    for k in range(4):
        sel = c == k
        qk = q[sel] @ turn_quaternion_map(k).T
        out[sel] = qk[:, 1:] / qk[:, :1]
    return out, c


@dataclass(frozen=True)
class Formulation:
    """F = ∇V over x = (p, θ) for one mechanism (module docstring); ``columns`` the mechanism's tangent
    columns of θ (the free spins left out)."""

    mech: Mechanism
    columns: tuple[int, ...]

    @staticmethod
    def of(mech: Mechanism, frozen: tuple[int, ...] = ()) -> Formulation:
        """The formulation of ``mech`` (free-spin columns ``frozen`` held at 0); raises
        :class:`NotCertifiable` for ball-type joints (a free or a built ball joint)."""
        balls = [mech.system.joints[s.joint].name for s in mech.slots if s.kind == "attitude"]
        if balls:
            raise NotCertifiable(f"joint(s) {', '.join(balls)} turn freely in 3-D (a ball joint, or a joint "
                                 "without 'built'): the certificate covers built hinges and universal joints")
        return Formulation(mech, tuple(c for c in range(3, mech.dim) if c not in frozen))

    @property
    def n(self) -> int:
        return 3 + len(self.columns)

    @property
    def names(self) -> list[str]:
        return ["p1", "p2", "p3"] + [self.mech.names[c] for c in self.columns]

    @property
    def springs(self) -> tuple[np.ndarray, np.ndarray]:
        """(k, rest) per angle variable."""
        k, rest = self.mech.spring
        cols = list(self.columns)
        return k[cols], rest[cols]

    @property
    def periodic(self) -> np.ndarray:
        """Which variables are angles without a spring (V 2π-periodic in them)."""
        k, _ = self.springs
        return np.concatenate([np.zeros(3, bool), k == 0.0])

    def domain(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) of the search box (module docstring)."""
        k, rest = self.springs
        low = np.concatenate([np.full(3, -1.0 - CHART_MARGIN), np.where(k > 0, rest - math.pi,
                                                                        -math.pi - ANGLE_MARGIN)])
        high = np.concatenate([np.full(3, 1.0 + CHART_MARGIN), np.where(k > 0, rest + math.pi,
                                                                        math.pi + ANGLE_MARGIN)])
        return low, high

    # ------------------------------------------------------------------ V as a jet
    def potential(self, x, nums: Numbers = FLOATS) -> tuple:
        """(V, ∇V, ∇²V)/ω0² at the points (or boxes) x (B, n) of number type ``nums``.

        The jets of M (in θ) and G (in p) are formed apart, and V = −½ ⟨M, G⟩ + springs assembled by
        blocks: ∂_p = −½⟨M, ∂G⟩, ∂_θ = −½⟨∂M, G⟩, ∂²_pp = −½⟨M, ∂²G⟩, ∂²_θθ = −½⟨∂²M, G⟩,
        ∂²_pθ = −½⟨∂G, ∂M⟩."""
        G = self._G(Jet.variables(x[:, :3], nums))
        m = len(self.columns)
        if m:
            M = self._M(Jet.variables(x[:, 3:], nums))
        else:
            M = Jet.variables(x[:, :1], nums)[0].constant_like(self.mech.system.A[:3, :3])
        Mv, Gv = M.v, G.v

        def dot(a, b):  # −½ ⟨a, b⟩ over the last two axes
            return (a * b).sum(axis=-1).sum(axis=-1) * -0.5

        value = dot(Mv, Gv)
        grad_p = dot(G.g, Mv[:, None])
        H_pp = dot(G.H, Mv[:, None, None])
        k, rest = self.springs
        if not m:
            return value, grad_p, H_pp
        grad_t = dot(M.g, Gv[:, None]) + (x[:, 3:] - rest) * k
        H_tt = dot(M.H, Gv[:, None, None]) + np.diag(k)
        H_pt = dot(G.g[:, :, None], M.g[:, None, :])
        d = x[:, 3:] - rest
        value = value + (d * d * k).sum(axis=-1) * 0.5
        grad = nums.concatenate([grad_p, grad_t], axis=1)
        H = nums.concatenate([nums.concatenate([H_pp, H_pt], axis=2),
                              nums.concatenate([nums.transpose(H_pt, (0, 2, 1)), H_tt], axis=2)], axis=1)
        return value, grad, H

    def _G(self, var: list[Jet]) -> Jet:
        """G(p) = R_0ᵀ diag(0, 1, −3) R_0 = R̂ᵀ D R̂ / (1 + pᵀp)², R̂ = (1 − pᵀp) I + 2 p pᵀ + 2 p̃."""
        p = var[:3]
        squares = [pi.mul(pi) for pi in p]
        s = squares[0] + squares[1] + squares[2]
        one_minus = -(s - 1.0)
        entries = []
        for a in range(3):
            row = []
            for b in range(3):
                e = p[a].mul(p[b]).scale(2.0)
                if a == b:
                    e = e + one_minus
                else:
                    c = 3 - a - b
                    sign = 1.0 if (a, b) in ((2, 1), (0, 2), (1, 0)) else -1.0  # p̃[a, b] = ∓ p_c
                    e = e + p[c].scale(2.0 * sign)
                row.append(e)
            entries.append(stack(row, axis=-1))
        Rhat = stack(entries, axis=-2)
        G = Rhat.T @ GRAVITY_WEIGHTS
        G = G @ Rhat
        d = s + 1.0
        nums = d.nums
        inv2 = d.apply(lambda t: _recip(t, nums) * _recip(t, nums),
                       lambda t: _recip(t, nums) * _recip(t, nums) * _recip(t, nums) * (-2.0),
                       lambda t: _recip(t, nums) * _recip(t, nums) * _recip(t, nums) * _recip(t, nums) * 6.0)
        return G.times_scalar(inv2)

    def _M(self, var: list[Jet]) -> Jet:
        """M(θ) = Σ_ij P_i A_ij P_jᵀ, P_i body i's attitude in body 0's axes."""
        mech, system = self.mech, self.mech.system
        where = {c: j for j, c in enumerate(self.columns)}
        one = var[0].constant_like(np.eye(3))
        P = [None] * system.n
        P[0] = one
        for a, near, far in mech.order:
            slot, joint = mech.slots[a], system.joints[a]
            rel = self._rot(var, where, slot.column, joint.axes[0], one) @ joint.built
            if joint.type == "universal":
                rel = rel @ self._rot(var, where, slot.column + 1, joint.axes[1], one)
            P[far] = P[near] @ (rel if joint.bodies[0] == near else rel.T)
        Pstack = stack(P, axis=-3).tail_transpose((1, 0, 2)).tail_reshape((3, 3 * system.n))
        return (Pstack @ system.A) @ Pstack.T

    @staticmethod
    def _rot(var: list[Jet], where: dict, column: int, axis: np.ndarray, one: Jet) -> Jet:
        """Rot(h, θ) = h hᵀ + cos θ (I − h hᵀ) + sin θ h̃ (the identity for a held coordinate)."""
        if column not in where:
            return one
        theta = var[where[column]]
        h = np.asarray(axis, float)
        hh = np.outer(h, h)
        return theta.cos().times_constant(np.eye(3) - hh) + theta.sin().times_constant(skew(h)) + hh

    # ------------------------------------------------------------------ F and its Jacobian
    def f_and_jacobian(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(F, J) = (∇V, ∇²V) at float points x (B, n)."""
        _, F, J = self.potential(np.asarray(x, float), FLOATS)
        return F, J

    def enclose(self, X):
        """(F(X), J(X)): enclosures of ∇V and ∇²V over the boxes X (a Ball (B, n))."""
        _, F, J = self.potential(X, BALLS)
        return F, J

    # ------------------------------------------------------------------ states
    def state(self, x: np.ndarray) -> State:
        """The mechanism's states at the points x (B, n) (held coordinates 0, angles wrapped)."""
        x = np.atleast_2d(np.asarray(x, float))
        angles = np.zeros((len(x), self.mech.n_angles))
        for j, c in enumerate(self.columns):
            angles[:, self._angle_index(c)] = x[:, 3 + j]
        return State(cayley(x[:, :3]), wrap(angles), np.zeros((len(x), 0, 3, 3)))

    def coordinates(self, state: State) -> np.ndarray:
        """x in the fundamental chart of each state (its root turned by the 180° turn that brings it
        there: the same critical point up to the symmetry), angles into the search box."""
        p, _ = chart_coordinates(state.root)
        low, high = self.domain()
        theta = np.stack([state.angles[:, self._angle_index(c)] for c in self.columns], axis=1) \
            if self.columns else np.zeros((len(state), 0))
        theta = theta - 2.0 * math.pi * np.floor((theta - low[3:]) / (2.0 * math.pi))
        return np.concatenate([p, theta], axis=1)

    def _angle_index(self, column: int) -> int:
        slot = next(s for s in self.mech.slots if s.column <= column < s.column + s.size)
        return slot.index + column - slot.column


def _recip(t, nums: Numbers):
    """1/t in the number type of t."""
    return nums.const(1.0) / t if nums is BALLS else 1.0 / t
