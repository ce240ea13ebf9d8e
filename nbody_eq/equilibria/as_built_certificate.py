"""The certificate of the mechanism as built (issue 20): interval branch-and-prune with the Krawczyk
operator over a compact fundamental domain of the configuration space (docs/physics.md, "The
certificate of the mechanism as built").

Coordinates.  x = (v, θ): the reference body's attitude by the vector part v of its unit quaternion
q = (q_0, v), q_0 = √(1 − vᵀv) ≥ 0,

    R_0 = (1 − 2 vᵀv) I + 2 v vᵀ + 2 q_0 ṽ

(no division: every entry and derivative stays small, so interval enclosures stay tight — those of the
Cayley chart's rational form were 2–4 times wider), and the angles θ of every built hinge and universal
joint, except the free-spin coordinates (held at 0: a continuum). The 180° turns of the whole system
about x1, x2, x3 leave V invariant and map the quaternions with q_0 the largest component onto those
with q_k the largest, so {q_0 ≥ |q_k|} — inside |v_k| ≤ 1/√2, vᵀv ≤ 3/4 — is a fundamental domain of the
root attitude. The search box |v_k| ≤ 1/√2 + CHART_MARGIN, cut to vᵀv ≤ 3/4 + CHART_REGION_MARGIN, holds
it with room, so that solutions on its faces (turns by 90° or 120°, common among equilibria) lie inside;
the copies found there are identified rigorously. Angles: θ_s ∈ [rest_s − π, rest_s + π] with a spring
(V is smooth inside, the spring measuring the smaller turn), [−π − ANGLE_MARGIN, π + ANGLE_MARGIN]
without (periodic; copies 2π apart are identified).  A ball-type joint (a built ball, or a joint
without ``built``): Cᵀ Q = D_k · Cay(g) in four charts k side by side (g_1 shifted by k·BALL_CHART_STRIDE),
each the cube |g_i| ≤ 1 + BALL_CHART_MARGIN, its spring by :meth:`Formulation._ball_spring`; a freely
spinning one by the two coordinates of its swing (:class:`~nbody_eq.model.as_built.BallSpin`).

V in these coordinates.  With P_i the attitude of body i in body 0's axes (products of Rot(h, θ)·C along
the tree), M(θ) = Σ_ij P_i A_ij P_jᵀ and G(v) = R_0ᵀ diag(0, 1, −3) R_0,

    V = −½ Σ_ab M_ab G_ab + ½ Σ_s k_s (θ_s − rest_s)² + Σ_balls ½ Σ_i k_i φ_i²

(−½ Σ_ij (u_iᵀ A_ij u_j − 3 w_iᵀ A_ij w_j) with u_i = P_iᵀ R_0ᵀ e2, w_i = P_iᵀ R_0ᵀ e3).  F = ∇V vanishes
exactly at the critical points; F and its Jacobian (the Hessian) come from one second-order jet
(:mod:`nbody_eq.equilibria.as_built_jets`), over floats or over interval boxes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nbody_eq.equilibria.as_built_jets import BALLS, FLOATS, Jet, Numbers, stack
from nbody_eq.intervals import Ball
from nbody_eq.krawczyk import Outcome, identify_copies
from nbody_eq.model.as_built import HALF_TURNS, BallSpin, Mechanism, Slot, State, wrap
from nbody_eq.model.so3 import skew
from nbody_eq.tolerances import (
    ANGLE_MARGIN,
    BALL_CHART_MARGIN,
    CHART_MARGIN,
    CHART_REGION_MARGIN,
    EPS,
    ROUNDING_SLACK,
)

GRAVITY_WEIGHTS = np.diag([0.0, 1.0, -3.0])  # G = R_0ᵀ diag(0, 1, −3) R_0
TURN_AXES = np.eye(3)  # the 180° turns of the whole system: about x1, x2, x3
BALL_CHART_STRIDE = 4.0  # a ball's chart k lives at g_1 + k·this (the charts' boxes side by side, apart)
REACH_WORK = 150_000  # sub-boxes × terms of M's expansion evaluated at most to bound the largest gravity
# torque on the sprung angles (per round of :meth:`Formulation.spring_reach`: a quarter on a grid, then
# the branch and bound); 2 000 boxes for a bus with arrays and a boom (69 terms)
REACH_MIN_BOXES = 64
REACH_ROUNDS = 3  # rounds of that bound, each over the domain the previous one left, while it shrinks
REACH_SHRINK = 0.999  # ... by a factor below this
REACH_RTOL = 0.25  # a sub-box is settled when its torque bound is within this of the best value seen at a
# sub-box's centre (interval branch and bound of the largest torque); the others are halved
UP = 1.0 + ROUNDING_SLACK  # a float bound rounded outward
TINY = np.finfo(float).tiny


class NotCertifiable(Exception):
    """The formulation does not cover this mechanism (the reason is the message)."""


def attitude_of(v: np.ndarray) -> np.ndarray:
    """R_0 (N, 3, 3) of the unit quaternions (√(1 − vᵀv), v) for v (N, 3)."""
    v = np.asarray(v, float)
    s = np.sum(v * v, axis=-1)
    q0 = np.sqrt(np.maximum(1.0 - s, 0.0))[:, None, None]
    K = skew(v)
    return (1.0 - 2.0 * s)[:, None, None] * np.eye(3) + 2.0 * v[:, :, None] * v[:, None, :] + 2.0 * q0 * K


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
    """(v, c) per attitude (N, 3, 3): the turn c with D_c R_0 in the fundamental domain "q_0 largest",
    and the vector part v of its quaternion (q_0 > 0)."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(np.asarray(R0, float)).as_quat().reshape(-1, 4)
    q = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    c = np.argmax(np.abs(q), axis=1)
    out = np.zeros((len(q), 3))
    for k in range(4):
        sel = c == k
        qk = q[sel] @ turn_quaternion_map(k).T
        out[sel] = qk[:, 1:] * np.sign(qk[:, :1])
    return out, c


def _subdivide(low: np.ndarray, high: np.ndarray, most: int) -> tuple[np.ndarray, np.ndarray]:
    """Each box (k, m) cut into n^m equal sub-boxes, n ≥ 1 the largest with k·n^m ≤ ``most``."""
    k, m = low.shape
    n = 1
    while m and k * (n + 1) ** m <= most:
        n += 1
    grid = np.stack(np.meshgrid(*[np.arange(n)] * m, indexing="ij"), axis=-1).reshape(-1, m)
    step = (high - low)[:, None] / n
    lo = low[:, None] + step * grid[None]  # neighbours share their faces' floats exactly
    hi = np.where(grid[None] == n - 1, high[:, None], low[:, None] + step * (grid[None] + 1))
    return lo.reshape(-1, m), hi.reshape(-1, m)


@dataclass(frozen=True)
class Formulation:
    """F = ∇V over x = (p, θ) for one mechanism (module docstring); ``columns`` the mechanism's tangent
    columns of θ (the free spins left out)."""

    mech: Mechanism
    columns: tuple[int, ...]
    ball_spins: tuple[BallSpin, ...] = ()

    @staticmethod
    def of(mech: Mechanism, frozen: tuple[int, ...] = (), ball_spins: tuple[BallSpin, ...] = ()
           ) -> Formulation:
        """The formulation of ``mech``: free-spin columns ``frozen`` held at 0 (a ball-type joint held at
        Q = C as a whole), each of the ``ball_spins`` by the two coordinates of its swing (its spin
        held); raises :class:`NotCertifiable` for a ball with only some of its coordinates held."""
        for slot in mech.slots:
            held = [c for c in range(slot.column, slot.column + slot.size) if c in frozen]
            if slot.kind == "attitude" and 0 < len(held) < slot.size:
                raise NotCertifiable(f"joint {mech.system.joints[slot.joint].name}: the certificate holds a "
                                     "ball joint only as a whole")
        swing_only = {mech.slots[b.slot].column + 2 for b in ball_spins}  # the spin's third coordinate
        kept = tuple(c for c in range(3, mech.dim) if c not in frozen and c not in swing_only)
        return Formulation(mech, kept, tuple(ball_spins))

    @property
    def n(self) -> int:
        return 3 + len(self.columns)

    @property
    def names(self) -> list[str]:
        """A name per variable: v1…v3, the joint angles, a ball's Cayley vector g (its chart k shifts g1 by
        k·BALL_CHART_STRIDE)."""
        out = ["v1", "v2", "v3"]
        for c in self.columns:
            slot = self._slot(c)
            name = self.mech.system.joints[slot.joint].name
            if slot.kind == "angles":
                out.append(self.mech.names[c])
            else:
                out.append(f"{name}.{'swing' if self._spin_of(slot) else 'g'}{c - slot.column + 1}")
        return out

    @property
    def springs(self) -> tuple[np.ndarray, np.ndarray]:
        """(k, rest) per joint variable (a ball's k per axis of its rotation vector, rest 0)."""
        k, rest = self.mech.spring
        cols = list(self.columns)
        return k[cols], rest[cols]

    @property
    def is_angle(self) -> np.ndarray:
        """Which joint variables are hinge or universal angles (the others: balls' Cayley vectors)."""
        return np.array([self._slot(c).kind == "angles" for c in self.columns], bool)

    @property
    def periodic(self) -> np.ndarray:
        """Which variables are angles without a spring (V 2π-periodic in them)."""
        k, _ = self.springs
        return np.concatenate([np.zeros(3, bool), (k == 0.0) & self.is_angle])

    def _ball_slots(self) -> list[tuple[Slot, int]]:
        """The ball-type joints with three variables: (slot, index of its first one among the joint
        variables)."""
        where = {c: j for j, c in enumerate(self.columns)}
        return [(s, where[s.column]) for s in self.mech.slots
                if s.kind == "attitude" and s.column in where and self._spin_of(s) is None]

    def _spin_slots(self) -> list[tuple[BallSpin, Slot, int]]:
        """The freely spinning balls: (spin, slot, index of its first swing variable)."""
        where = {c: j for j, c in enumerate(self.columns)}
        return [(b, self.mech.slots[b.slot], where[self.mech.slots[b.slot].column]) for b in self.ball_spins]

    def _spin_of(self, slot: Slot) -> BallSpin | None:
        return next((b for b in self.ball_spins if self.mech.slots[b.slot] is slot), None)

    def _ball_sprung(self, slot: Slot) -> bool:
        return bool(np.any(self.mech.spring[0][slot.column:slot.column + 3] > 0))

    def _pieces(self, reach: np.ndarray) -> list[tuple[list[int], np.ndarray, np.ndarray]]:
        """Per joint: (its variables' indices among the joint ones, low (p, size), high): the boxes whose
        union holds its coordinates at every critical point.  An angle: one box (module docstring; a
        sprung one within ``reach`` of its rest angle).  A
        ball: its charts k = 0…3 side by side (g_1 shifted by k·BALL_CHART_STRIDE), each |g_i| ≤ 1 +
        BALL_CHART_MARGIN; with a spring, charts 1–3 cut at g_k = 0, the cut locus |φ| = π where the
        spring's energy is not smooth (each half has its own smooth formula)."""
        k, rest = self.springs
        side = 1.0 + BALL_CHART_MARGIN
        balls = {slot.column: (slot, j) for slot, j in self._ball_slots()}
        spins = {slot.column for _, slot, _ in self._spin_slots()}
        out = []
        for j, c in enumerate(self.columns):
            if c in spins:  # a swing: charts 0 and 1 side by side
                lows = np.array([[-side + chart * BALL_CHART_STRIDE, -side] for chart in (0, 1)])
                out.append(([j, j + 1], lows, lows + 2.0 * side))
            elif c in balls:
                slot, _ = balls[c]
                lows, highs = [], []
                for chart in range(4):
                    lo, hi = np.full(3, -side), np.full(3, side)
                    lo[0] += chart * BALL_CHART_STRIDE
                    hi[0] += chart * BALL_CHART_STRIDE
                    if chart and self._ball_sprung(slot):
                        a, b = lo.copy(), hi.copy()
                        cut = chart * BALL_CHART_STRIDE if chart == 1 else 0.0
                        a[chart - 1], b[chart - 1] = cut, cut
                        lows += [lo, b]
                        highs += [a, hi]
                    else:
                        lows.append(lo)
                        highs.append(hi)
                out.append(([j, j + 1, j + 2], np.array(lows), np.array(highs)))
            elif self._slot(c).kind == "angles":
                lo = rest[j] - reach[j] if k[j] > 0 else -math.pi - ANGLE_MARGIN
                hi = rest[j] + reach[j] if k[j] > 0 else math.pi + ANGLE_MARGIN
                out.append(([j], np.array([[lo]]), np.array([[hi]])))
        return out

    @cached_property
    def spring_reach(self) -> np.ndarray:
        """Per joint variable, a bound r_s on |θ_s − rest_s| at every critical point (π where none is
        proven, and for every variable without a spring): at a critical point the spring balances the
        gravity torque, k_s |θ_s − rest_s| = |∂U/∂θ_s| = ½ |⟨∂_s M, G⟩|, G = R_0ᵀ diag(0, 1, −3) R_0, whose
        largest value over all attitudes is ½ max(λ_1 − 3λ_3, 3λ_1 − λ_3), λ_1 ≥ λ_2 ≥ λ_3 the eigenvalues
        of ∂_s M (Schur–Horn: the diagonals of R_0 ∂_s M R_0ᵀ are the eigenvalues' mixtures).  Bounded
        over the domain by :meth:`_largest_torque`, in REACH_ROUNDS rounds, each over the domain the
        previous one left (the critical points lie in it)."""
        k, _ = self.springs
        reach = np.full(len(self.columns), math.pi)
        sprung = np.flatnonzero((k > 0) & self.is_angle)
        terms = len(self.trigonometric.keys) if self.trigonometric is not None else 9 ** len(self.columns)
        budget = max(REACH_MIN_BOXES, REACH_WORK // terms)
        for _ in range(REACH_ROUNDS if len(sprung) else 0):
            bound = self._largest_torque(*self._joint_boxes(reach), sprung, budget) / k[sprung] * UP
            new = reach.copy()
            new[sprung] = np.minimum(reach[sprung], np.where(np.isfinite(bound), bound, math.pi))
            shrunk = np.any(new < reach * REACH_SHRINK)
            reach = new
            if not shrunk:
                break
        return reach

    def domain(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high): the bounding box of the search domain (module docstring; with ball joints the
        domain is the union of :meth:`boxes`)."""
        low, high = self.boxes()
        return low.min(axis=0), high.max(axis=0)

    def boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) (k, n): the search boxes, root attitude × :meth:`joint_boxes`."""
        jlo, jhi = self.joint_boxes()
        side = math.sqrt(0.5) + CHART_MARGIN
        root = np.full((len(jlo), 3), side)
        return np.concatenate([-root, jlo], axis=1), np.concatenate([root, jhi], axis=1)

    def _torque_bounds(self, lo: np.ndarray, hi: np.ndarray, sprung: np.ndarray
                       ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(upper, at_mid, smear): max over attitudes of |∂U/∂θ_s| bounded over each box (B, s), its value
        at the box's centre c (a lower bound of the largest), and how much each side of the box widens
        the bound (B, m).  ∂_s M over the box lies in its enclosure and in the mean-value form
        ∂_s M(c) + Σ_j ∂_sj M(X)(X_j − c_j) (the tighter bound of the two is taken); the eigenvalues
        within ‖radius‖_F (Weyl) of the midpoint's, those from LAPACK widened by
        ROUNDING_SLACK·‖midpoint‖_F."""
        def largest(lam: np.ndarray, widen) -> np.ndarray:
            l1, l3 = lam[..., 2] + widen, lam[..., 0] - widen
            return 0.5 * np.maximum(l1 - 3.0 * l3, 3.0 * l1 - l3)

        def bound(mid: np.ndarray, rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            sym = 0.5 * (mid + np.swapaxes(mid, -1, -2))
            widen = (np.sqrt((rad ** 2).sum(axis=(-1, -2))) + np.abs(mid - sym).sum(axis=(-1, -2))
                     + ROUNDING_SLACK * np.sqrt((sym ** 2).sum(axis=(-1, -2)))) * UP
            lam = np.linalg.eigvalsh(sym)
            upper = largest(lam, widen) * UP
            return np.where(np.isfinite(upper), upper, np.inf), largest(lam, 0.0)

        c = 0.5 * (lo + hi)
        half = np.maximum(hi - c, c - lo) * UP
        over = self.joint_terms(Ball.from_bounds(lo, hi), BALLS)[0]
        direct, _ = bound(over.g.mid[:, sprung], over.g.rad[:, sprung])
        A = self.joint_terms(Ball(c), BALLS)[0].g[:, sprung]  # (B, s, 3, 3) at the centres
        Hmag = over.H.mag[:, sprung]  # (B, s, m, 3, 3)
        centred, at_mid = bound(A.mid, A.rad + np.einsum("bsjkl,bj->bskl", Hmag, half))
        upper = np.minimum(direct, centred)
        scale = np.maximum(upper, TINY)[:, :, None]
        smear = np.nan_to_num((np.sqrt((Hmag ** 2).sum(axis=(-1, -2))) * half[:, None] / scale).sum(axis=1),
                              nan=np.inf, posinf=np.inf)
        return upper, at_mid, smear

    def _largest_torque(self, low: np.ndarray, high: np.ndarray, sprung: np.ndarray, budget: int
                        ) -> np.ndarray:
        """An upper bound (s,) of max |∂U/∂θ_s| over the boxes (low, high) and every attitude: interval
        branch and bound — sub-boxes whose bound is within REACH_RTOL of the best value seen at a centre
        are settled, the others halved across the side that widens their bound most, while at most
        ``budget`` boxes are evaluated in all."""
        lo, hi = _subdivide(low, high, budget // 4)
        seen = np.zeros(len(sprung))
        settled = np.zeros(len(sprung))
        spent = 0
        while True:
            upper, at_mid, smear = self._torque_bounds(lo, hi, sprung)
            spent += len(lo)
            seen = np.maximum(seen, at_mid.max(axis=0))
            hot = np.any(upper > seen * (1.0 + REACH_RTOL), axis=1)
            if (~hot).any():
                settled = np.maximum(settled, upper[~hot].max(axis=0))
            if not hot.any():
                return np.maximum(settled, seen)
            if spent + 2 * hot.sum() > budget:
                return np.maximum(settled, upper[hot].max(axis=0))
            lo, hi, smear = lo[hot], hi[hot], smear[hot]
            side = np.argmax(np.where(np.isfinite(smear), smear, (hi - lo) * 1e300), axis=1)
            cut = np.take_along_axis(0.5 * (lo + hi), side[:, None], axis=1)[:, 0]
            one = np.eye(lo.shape[1], dtype=bool)[side]
            lo, hi = np.concatenate([lo, np.where(one, cut[:, None], lo)]), np.concatenate(
                [np.where(one, cut[:, None], hi), hi])

    @staticmethod
    def in_region(low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """Which boxes (k, n) may meet the searched region vᵀv ≤ 3/4 + CHART_REGION_MARGIN (the others lie
        wholly outside the fundamental domain, widened: no solution there needs finding)."""
        nearest = np.where(low[:, :3] > 0, low[:, :3], np.where(high[:, :3] < 0, high[:, :3], 0.0))
        return np.sum(nearest * nearest, axis=1) * (1.0 - 4.0 * EPS) <= 0.75 + CHART_REGION_MARGIN

    # ------------------------------------------------------------------ V as a jet
    def potential(self, x, nums: Numbers = FLOATS) -> tuple:
        """(V, ∇V, ∇²V)/ω0² at the points (or boxes) x (B, n) of number type ``nums``.

        The jets of M (in θ) and G (in p) are formed apart, and V = −½ ⟨M, G⟩ + springs assembled by
        blocks: ∂_p = −½⟨M, ∂G⟩, ∂_θ = −½⟨∂M, G⟩, ∂²_pp = −½⟨M, ∂²G⟩, ∂²_θθ = −½⟨∂²M, G⟩,
        ∂²_pθ = −½⟨∂G, ∂M⟩."""
        G = self._G(Jet.variables(x[:, :3], nums))
        m = len(self.columns)
        if m:
            M, S = self.joint_terms(x[:, 3:], nums)
        else:
            M = Jet.variables(x[:, :1], nums)[0].constant_like(self.deviatoric()[0][:3, :3])
        Mv, Gv = M.v, G.v

        def dot(a, b):  # −½ ⟨a, b⟩ over the last two axes
            return (a * b).sum(axis=-1).sum(axis=-1) * -0.5

        value = dot(Mv, Gv) + self.deviatoric()[1]
        grad_p = dot(G.g, Mv[:, None])
        H_pp = dot(G.H, Mv[:, None, None])
        if not m:
            return value, grad_p, H_pp
        grad_t = dot(M.g, Gv[:, None]) + S.g
        H_tt = dot(M.H, Gv[:, None, None]) + S.H
        H_pt = dot(G.g[:, :, None], M.g[:, None, :])
        value = value + S.v
        grad = nums.concatenate([grad_p, grad_t], axis=1)
        H = nums.concatenate([nums.concatenate([H_pp, H_pt], axis=2),
                              nums.concatenate([nums.transpose(H_pt, (0, 2, 1)), H_tt], axis=2)], axis=1)
        return value, grad, H

    def joint_terms(self, theta, nums: Numbers = FLOATS) -> tuple[Jet, Jet]:
        """(M, S): jets over the joint variables θ (B, m) — points or boxes of number type ``nums`` — of
        the frozen system's matrix M(θ) (V = −½⟨M, G⟩ + S, module docstring) and of the springs' energy
        S(θ) = ½ Σ_s k_s (θ_s − rest_s)² + Σ_balls ½ Σ_i k_i φ_i²; both over ω0², in the nondimensional
        units.  A box of a sprung ball that straddles its cut locus is not enclosed (S: the whole line)."""
        var = Jet.variables(theta, nums)
        k, rest = self.springs
        S = var[0].constant_like(0.0)
        for j, (kj, rj) in enumerate(zip(k, rest, strict=True)):
            if kj and self.is_angle[j]:
                S = S + (var[j] - float(rj)).square().scale(0.5 * float(kj))
        if self.trigonometric is not None:  # hinges and universal joints only: the tight expansion
            return self.trigonometric.jet(theta, nums), S
        one = var[0].constant_like(np.eye(3))
        balls = {}  # Cᵀ Q of each ball with variables, by its first column
        for slot, j in self._ball_slots():
            chart, g = _ball_chart(var[j:j + 3])
            balls[slot.column] = self._cayley(g, one).rows_matmul(HALF_TURNS[chart])
            if self._ball_sprung(slot):
                S = S + self._ball_spring(chart, g, self.mech.spring[0][slot.column:slot.column + 3])
        for spin, slot, j in self._spin_slots():
            chart, (a, b) = _ball_chart(var[j:j + 2])
            e, f = spin.frame
            S_ = self._cayley([a.scale(e[i]) + b.scale(f[i]) for i in range(3)], one)
            E = np.where(chart[:, None, None] == 1, spin.flip, np.eye(3))
            balls[slot.column] = S_.rows_matmul(E) if spin.leaf_first else S_.T.rows_matmul(E).T
        return self._M(var, balls), S

    @cached_property
    def trigonometric(self):
        """M(θ) as a trigonometric polynomial (:mod:`~nbody_eq.equilibria.as_built_fourier`) when every
        joint variable is a hinge or universal angle (None otherwise): enclosures over boxes about twenty
        times tighter than the products of the attitudes evaluated in interval arithmetic."""
        from nbody_eq.equilibria.as_built_fourier import NotTrigonometric, TrigonometricM

        try:
            return TrigonometricM.of(self)
        except NotTrigonometric:
            return None

    def joint_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) (k, m): boxes of the joint variables whose union holds every critical point's
        joint coordinates: the product of every joint's pieces (:meth:`_pieces`), a sprung angle within
        its :attr:`spring_reach` of its rest angle."""
        return self._joint_boxes(self.spring_reach)

    def _joint_boxes(self, reach: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        import itertools

        pieces = self._pieces(reach)
        m = len(self.columns)
        lows, highs = [], []
        for choice in itertools.product(*(range(len(p[1])) for p in pieces)):
            lo, hi = np.zeros(m), np.zeros(m)
            for (idx, plo, phi), c in zip(pieces, choice, strict=True):
                lo[idx], hi[idx] = plo[c], phi[c]
            lows.append(lo)
            highs.append(hi)
        return np.array(lows, float).reshape(len(lows), m), np.array(highs, float).reshape(len(highs), m)

    @staticmethod
    def _ball_spring(chart: np.ndarray, g: list[Jet], k: np.ndarray) -> Jet:
        """½ Σ_i k_i φ_i², φ the rotation vector (|φ| ≤ π) of Cᵀ Q = D_k · Cay(g) (docs/physics.md).

        Chart 0: φ = 2 u(|g|²) g, u(t) = arctan(√t)/√t.  Chart k: the quaternion of Cᵀ Q is
        ∓(−g_k, e_k + e_k × g)/√(1 + |g|²), the sign σ = sign(−g_k) making its scalar part ≥ 0; with
        w = (1 + |g|² − g_k²)^(−½), |φ| = π + 2σ arctan(g_k w) and φ = σ |φ| w (e_k + e_k × g) — smooth on
        each side of the cut locus g_k = 0, where a box that straddles it is not enclosed."""
        nums = g[0].nums
        t = g[0].square() + g[1].square() + g[2].square()
        u = t.atanc().scale(2.0)
        S0 = None
        for i in range(3):
            term = g[i].mul(u).square().scale(0.5 * float(k[i]))
            S0 = term if S0 is None else S0 + term
        which = np.where(chart == 0, 1, chart)  # chart 0's rows: any k (the result is not used there)
        onehot = np.eye(3)[which - 1]
        gk = g[0].rows(onehot[:, 0]) + g[1].rows(onehot[:, 1]) + g[2].rows(onehot[:, 2])
        across = g[0].square().rows(1.0 - onehot[:, 0]) + g[1].square().rows(1.0 - onehot[:, 1]) \
            + g[2].square().rows(1.0 - onehot[:, 2])
        w = (across + 1.0).rsqrt()
        middle = gk.v.mid if nums is BALLS else gk.v
        sigma = np.where(middle <= 0.0, 1.0, -1.0)
        length = gk.mul(w).arctan().rows(2.0 * sigma) + math.pi  # |φ|
        lw = length.mul(w)
        if np.all(k == k[0]):  # isotropic: Σ_i c_i² = 1/w², so S = ½ k |φ|²
            Sk = length.square().scale(0.5 * float(k[0]))
        else:
            E = np.stack([skew(np.eye(3)[c - 1]) for c in which])  # e_k ×
            Sk = None
            for i in range(3):
                c_i = g[0].rows(E[:, i, 0]) + g[1].rows(E[:, i, 1]) + g[2].rows(E[:, i, 2]) \
                    + onehot[:, i]
                term = lw.mul(c_i).square().scale(0.5 * float(k[i]))
                Sk = term if Sk is None else Sk + term
        S = S0.where(chart == 0, Sk)
        if nums is BALLS:
            straddles = (chart > 0) & (gk.v.lo < 0.0) & (gk.v.hi > 0.0)
            if straddles.any():
                S = S.unknown(straddles)
        return S

    @staticmethod
    def _cayley(g: list[Jet], one: Jet) -> Jet:
        """Cay(g) = I + 2 (g̃ + g̃²)/(1 + |g|²): the rotation of the quaternion (1, g)/√(1 + |g|²)."""
        zero = g[0].scale(0.0)
        K = stack([stack([zero, -g[2], g[1]], axis=-1), stack([g[2], zero, -g[0]], axis=-1),
                   stack([-g[1], g[0], zero], axis=-1)], axis=-2)
        r = (g[0].square() + g[1].square() + g[2].square() + 1.0).reciprocal().scale(2.0)
        return one + (K + K @ K).times_scalar(r)

    def _G(self, var: list[Jet]) -> Jet:
        """G = R_0ᵀ diag(0, 1, −3) R_0, R_0 = (1 − 2 vᵀv) I + 2 v vᵀ + 2 q_0 ṽ, q_0 = √(1 − vᵀv)."""
        v = var[:3]
        squares = [vi.square() for vi in v]
        s = squares[0] + squares[1] + squares[2]
        nums = s.nums
        q0 = (-(s - 1.0)).apply(nums.sqrt, lambda t: _recip(nums.sqrt(t), nums) * 0.5,
                                 lambda t: _recip(nums.sqrt(t) * t, nums) * -0.25)
        diagonal = -(s.scale(2.0) - 1.0)
        entries = []
        for a in range(3):
            row = []
            for b in range(3):
                e = v[a].mul(v[b]).scale(2.0)
                if a == b:
                    e = e + diagonal
                else:
                    c = 3 - a - b
                    sign = 1.0 if (a, b) in ((2, 1), (0, 2), (1, 0)) else -1.0  # ṽ[a, b] = ± v_c
                    e = e + q0.mul(v[c]).scale(2.0 * sign)
                row.append(e)
            entries.append(stack(row, axis=-1))
        R = stack(entries, axis=-2)
        return (R.T @ GRAVITY_WEIGHTS) @ R

    def _M(self, var: list[Jet], balls: dict | None = None) -> Jet:
        """M(θ) = Σ_ij P_i A_ij P_jᵀ, P_i body i's attitude in body 0's axes; ``balls``: the jet of Cᵀ Q
        of every ball-type joint with variables (by its first column)."""
        mech, system = self.mech, self.mech.system
        balls = balls or {}
        where = {c: j for j, c in enumerate(self.columns)}
        one = var[0].constant_like(np.eye(3))
        P = [None] * system.n
        P[0] = one
        for a, near, far in mech.order:
            slot, joint = mech.slots[a], system.joints[a]
            built = np.eye(3) if joint.built is None else joint.built
            if slot.kind == "attitude":
                if slot.column in balls:
                    rel = balls[slot.column].rmatmul(built)
                else:  # held at Q = C
                    rel = one @ built
            else:
                rel = self._rot(var, where, slot.column, joint.axes[0], one) @ joint.built
                if joint.type == "universal":
                    rel = rel @ self._rot(var, where, slot.column + 1, joint.axes[1], one)
            rel = rel if joint.bodies[0] == near else rel.T
            P[far] = rel if near == 0 else P[near] @ rel  # P_0 = I
        Pstack = stack(P, axis=-3).tail_transpose((1, 0, 2)).tail_reshape((3, 3 * system.n))
        return (Pstack @ self.deviatoric()[0]) @ Pstack.T

    def deviatoric(self) -> tuple[np.ndarray, float]:
        """(A with every diagonal block's isotropic part c_i I removed, Σ c_i).  Exact: P_i c_i I P_iᵀ =
        c_i I and ⟨I, G⟩ = tr diag(0, 1, −3) = −2, so V changes by the constant −Σ c_i — but the large
        isotropic parts (the augmented bodies' polar moments) no longer widen every interval enclosure."""
        A = np.array(self.mech.system.A, float)
        shift = 0.0
        for i in range(self.mech.system.n):
            block = A[3 * i:3 * i + 3, 3 * i:3 * i + 3]
            c = float(np.trace(block)) / 3.0
            block -= c * np.eye(3)
            shift += c
        return A, shift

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
        """The mechanism's states at the points x (B, n) (held coordinates 0 or Q = C, angles wrapped)."""
        x = np.atleast_2d(np.asarray(x, float))
        mech = self.mech
        angles = np.zeros((len(x), mech.n_angles))
        relative = np.zeros((len(x), mech.n_balls, 3, 3))
        for slot in mech.slots:
            if slot.kind == "attitude":
                relative[:, slot.index] = np.eye(3) if mech.system.joints[slot.joint].built is None \
                    else mech.system.joints[slot.joint].built
        balls = {slot.column: j for slot, j in self._ball_slots()}
        spins = {slot.column: spin for spin, slot, _ in self._spin_slots()}
        for j, c in enumerate(self.columns):
            slot = self._slot(c)
            if slot.kind == "angles":
                angles[:, self._angle_index(c)] = x[:, 3 + j]
            elif c in balls:
                chart, g = _ball_chart([x[:, 3 + j + i] for i in range(3)])
                cay = attitude_of_cayley(np.stack(g, axis=1))
                relative[:, slot.index] = relative[:, slot.index] @ HALF_TURNS[chart] @ cay
            elif c in spins:
                chart, ab = _ball_chart([x[:, 3 + j], x[:, 4 + j]])
                relative[:, slot.index] = relative[:, slot.index] @ spins[c].section(chart, np.stack(ab, 1))
        return State(attitude_of(x[:, :3]), wrap(angles), relative)

    def coordinates(self, state: State) -> np.ndarray:
        """x in the fundamental chart of each state (its root turned by the 180° turn that brings it
        there: the same critical point up to the symmetry), angles into the search box, each ball in the
        chart of its largest quaternion component."""
        return self.chart(state)[0]

    def chart(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """(x, turn): :meth:`coordinates` and the turn c with state = D_c · (the state at x)."""
        p, turn = chart_coordinates(state.root)
        low = np.concatenate([np.full(3, -np.inf), self._joint_boxes(np.full(self.n - 3, math.pi))[0].min(
            axis=0)])  # angles into one turn from the domain's low end (without the springs' reach)
        x = np.zeros((len(state), self.n))
        x[:, :3] = p
        balls = {slot.column for slot, _ in self._ball_slots()}
        spins = {slot.column: spin for spin, slot, _ in self._spin_slots()}
        for j, c in enumerate(self.columns):
            slot = self._slot(c)
            if slot.kind == "angles":
                theta = state.angles[:, self._angle_index(c)]
                x[:, 3 + j] = theta - 2.0 * math.pi * np.floor((theta - low[3 + j]) / (2.0 * math.pi))
                continue
            if c not in balls and c not in spins:
                continue
            built = self.mech.system.joints[slot.joint].built
            Qb = state.relative[:, slot.index]
            Qb = Qb if built is None else built.T @ Qb
            if c in balls:
                x[:, 3 + j:3 + j + 3] = cayley_chart(Qb)
            else:
                chart, ab = spins[c].section_coordinates(Qb)
                x[:, 3 + j:3 + j + 2] = ab + np.outer(chart * BALL_CHART_STRIDE, [1.0, 0.0])
        return x, turn

    def _slot(self, column: int) -> Slot:
        return next(s for s in self.mech.slots if s.column <= column < s.column + s.size)

    def _angle_index(self, column: int) -> int:
        slot = self._slot(column)
        return slot.index + column - slot.column


def _ball_chart(g1: list) -> tuple[np.ndarray, list]:
    """(chart per row, the Cayley vector g) of a ball's three variables (jets, floats or Balls): the chart
    k is read off g_1 + k·BALL_CHART_STRIDE (every box lies within one chart's slab)."""
    first = g1[0]
    value = first.v if isinstance(first, Jet) else first
    middle = value.mid if hasattr(value, "mid") else np.asarray(value)
    chart = np.clip(np.round(middle / BALL_CHART_STRIDE), 0, 3).astype(int)
    return chart, [first - chart * BALL_CHART_STRIDE] + list(g1[1:])


def attitude_of_cayley(g: np.ndarray) -> np.ndarray:
    """Cay(g) (N, 3, 3) = I + 2 (g̃ + g̃²)/(1 + |g|²) for g (N, 3)."""
    g = np.asarray(g, float)
    K = skew(g)
    return np.eye(3) + 2.0 * (K + K @ K) / (1.0 + np.sum(g * g, axis=-1))[:, None, None]


def cayley_chart(Q: np.ndarray) -> np.ndarray:
    """y (N, 3) of rotations Q (N, 3, 3) in the ball charts: k the largest component of Q's quaternion,
    Q = D_k · Cay(g), y = g + k·BALL_CHART_STRIDE·e_1 (|g_i| ≤ 1)."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(np.asarray(Q, float)).as_quat().reshape(-1, 4)
    q = np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1)
    k = np.argmax(np.abs(q), axis=1)
    out = np.zeros((len(q), 3))
    for c in range(4):
        sel = k == c
        p = q[sel] @ turn_quaternion_map(c)  # (0, −e_c) ⊗ q up to sign: Lᵀ = L⁻¹ (orthogonal)
        out[sel] = p[:, 1:] / p[:, :1]
        out[sel, 0] += c * BALL_CHART_STRIDE
    return out


def _recip(t, nums: Numbers):
    """1/t in the number type of t."""
    return nums.const(1.0) / t if nums is BALLS else 1.0 / t


# ----------------------------------------------------------------------------------------- the proof
@dataclass(frozen=True)
class AsBuiltCertificate:
    """What the Krawczyk certificate proved about a mechanism (in its nondimensional coordinates).

    ``states``: every certified critical point — the representatives found in the fundamental chart,
    then their images under the three 180° turns; ``radius`` per state: the half-width (∞-norm, in x)
    of a box holding exactly that one critical point.  ``undecided``: pairs of certified points neither
    proven the same nor proven distinct (0: all pairwise distinct).  ``outcome``: the branch and prune
    over the fundamental domain (boxes processed, excluded, left over)."""

    formulation: Formulation
    states: State
    points: np.ndarray  # x of the representatives (k, n)
    radius: np.ndarray
    outcome: Outcome
    copies: int  # certified boxes that were copies of another (chart faces, the angle seam)
    undecided: int
    seconds: float

    @property
    def complete(self) -> bool:
        """Every critical point is among ``states``, each certified and all pairwise distinct."""
        return self.outcome.complete and self.undecided == 0

    def reason(self) -> str | None:
        """Why the certificate is not complete, in words (None when it is)."""
        parts = []
        out = self.outcome
        if len(out.left_low):
            lo, hi = out.left_low.min(axis=0), out.left_high.max(axis=0)
            names = self.formulation.names
            where = ", ".join(f"{nm} in [{a:.4g}, {b:.4g}]" for nm, a, b in zip(names, lo, hi, strict=True))
            at_minimum = ("boxes at the minimum width: singular critical points, a continuum, or a zero "
                          "on the domain's edge")
            why = "the box budget ran out" if out.budget_spent else at_minimum
            parts.append(f"{len(out.left_low)} box(es) neither excluded nor certified ({why}; {where})")
        if self.undecided:
            parts.append(f"{self.undecided} pair(s) of certified points not proven distinct or equal")
        return "; ".join(parts) or None


def certify(system, *, frozen: tuple[int, ...] = (), max_boxes: int | None = None,
            ball_spins: tuple[BallSpin, ...] = ()) -> AsBuiltCertificate:
    """Every critical point of V for the (nondimensional) system's mechanism as built, by interval branch
    and prune with the Krawczyk operator over the fundamental domain (module docstring); raises
    :class:`NotCertifiable` when the formulation does not cover the mechanism."""
    import time

    from nbody_eq.equilibria.as_built import sign_images
    from nbody_eq.krawczyk import MAX_BOXES, branch_and_prune, refine

    start = time.perf_counter()
    form = Formulation.of(Mechanism(system), frozen, ball_spins)
    out = prune_boxes(form.enclose, *form.boxes(), max_boxes=max_boxes or MAX_BOXES, keep=form.in_region,
                      prune=branch_and_prune)
    cert = out.certified
    zlo, zhi = refine(form.enclose, cert.zero_low, cert.zero_high)
    x = polish(form, 0.5 * (zlo + zhi), cert.low, cert.high)
    same, undecided = _copies(form, zlo, zhi, cert.low, cert.high)
    keep = np.flatnonzero(same == np.arange(len(same)))
    radius = 0.5 * np.max(zhi - zlo, axis=1)[keep] if len(keep) else np.zeros(0)
    states = sign_images(form.state(x[keep])) if len(keep) else form.state(np.zeros((0, form.n)))
    return AsBuiltCertificate(form, states, x[keep], np.tile(radius, 4), out, int(len(same) - len(keep)),
                              undecided, time.perf_counter() - start)


def prune_boxes(enclose, low: np.ndarray, high: np.ndarray, *, max_boxes: int, keep, prune) -> Outcome:
    """``prune`` (:func:`nbody_eq.krawczyk.branch_and_prune`) over the union of the boxes [low, high]
    (k, n), one after the other within one budget of ``max_boxes``: the outcomes merged."""
    from nbody_eq.krawczyk import Certified

    parts, spent = [], 0
    for lo, hi in zip(low, high, strict=True):
        if spent >= max_boxes:
            n = len(lo)
            parts.append(Outcome(Certified(*(np.zeros((0, n)),) * 4), lo[None], hi[None], 0, 0, True))
            continue
        parts.append(prune(enclose, lo, hi, max_boxes=max_boxes - spent, keep=keep))
        spent += parts[-1].processed
    cert = Certified(*(np.concatenate([getattr(p.certified, f) for p in parts])
                       for f in ("low", "high", "zero_low", "zero_high")))
    left = [np.concatenate([getattr(p, f) for p in parts]) for f in ("left_low", "left_high")]
    return Outcome(cert, *left, sum(p.processed for p in parts), sum(p.excluded for p in parts),
                   any(p.budget_spent for p in parts))


def polish(form: Formulation, x: np.ndarray, low: np.ndarray, high: np.ndarray,
           iters: int = 3) -> np.ndarray:
    """Newton steps on F from x (float); a point that leaves its box [low, high] falls back to x."""
    y = np.array(x, float)
    for _ in range(iters):
        F, J = form.f_and_jacobian(y)
        try:
            y = y - np.linalg.solve(J, F[..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
    inside = np.all((y >= low) & (y <= high), axis=1) & np.all(np.isfinite(y), axis=1)
    return np.where(inside[:, None], y, x)


def _turned(form: Formulation, lo: np.ndarray, hi: np.ndarray, c: int):
    """The boxes [lo, hi] mapped by the 180° turn about x_c into the fundamental chart's coordinates, and
    where the image can meet the searched region at all (elsewhere it lies in another chart's domain).

    The turn maps q = (q_0, v) to ±(−v_c, q_0 e_c + e_c × v): the image's vector part has squared norm
    1 − v_c², so it can meet vᵀv ≤ 3/4 + margin only where v_c² ≥ 1/4 − margin; there the sign that
    makes its scalar part positive is that of −v_c (an image whose v_c may vanish is not enclosed)."""
    from nbody_eq.intervals import Ball, concatenate, sqrt, square

    v = Ball.from_bounds(lo[:, :3], hi[:, :3])
    e = TURN_AXES[c - 1]
    vc = v[:, c - 1]
    reach = vc.mag * vc.mag >= 0.25 - CHART_REGION_MARGIN
    s = square(v[:, 0]) + square(v[:, 1]) + square(v[:, 2])
    q0 = sqrt(-(s - 1.0))
    qv = (Ball(skew(e)) @ v[..., None])[..., 0] + Ball(np.broadcast_to(e, v.shape)) * q0[:, None]
    sign = np.where(vc.lo > 0, -1.0, np.where(vc.hi < 0, 1.0, np.nan))  # the sign of −v_c
    turned = qv * sign[:, None]
    rest = Ball.from_bounds(lo[:, 3:], hi[:, 3:])
    out = concatenate([turned, rest], axis=1)
    return out, reach


def _ball_turned(B, j: int, target: int):
    """The boxes B (a Ball (k, n)) with one ball's variables (columns j…j+2) mapped into its chart
    ``target``, and where the image can meet that chart's box at all.

    In chart c the ball's quaternion is q = L_c (1, g) (unnormalised; L_c the left multiplication by
    (0, e_c), L_0 = I), whose c-th component is 1; in chart t it is g′ = p_v/p_0 with p = L_tᵀ q, p_0 = q_t,
    so the image meets |g′_i| ≤ 1 + margin only where |q_t| ≥ 1/(1 + margin)."""
    from nbody_eq.intervals import Ball, concatenate

    chart, g = _ball_chart([B[:, j + i] for i in range(3)])
    ones = Ball(np.ones(len(B)))
    q = (Ball(np.stack([turn_quaternion_map(c) for c in chart])) @ concatenate(
        [ones[:, None]] + [gi[:, None] for gi in g], axis=1)[..., None])[..., 0]
    p = (Ball(turn_quaternion_map(target).T) @ q[..., None])[..., 0]
    reach = (chart != target) & (q[:, target].mag * (1.0 + BALL_CHART_MARGIN) >= 1.0)
    image = p[:, 1:] * p[:, 0].reciprocal()[:, None]
    image = concatenate([image[:, :1] + target * BALL_CHART_STRIDE, image[:, 1:]], axis=1)
    out = concatenate([B[:, :j], image, B[:, j + 3:]], axis=1)
    return out, reach


def _ball_cayley(g):
    """Cay(g) over Balls g (k, 3)."""
    from nbody_eq.intervals import Ball, square
    from nbody_eq.intervals import stack as bstack

    zero = Ball(np.zeros(len(g)))
    K = bstack([bstack([zero, -g[:, 2], g[:, 1]], axis=-1), bstack([g[:, 2], zero, -g[:, 0]], axis=-1),
                bstack([-g[:, 1], g[:, 0], zero], axis=-1)], axis=-2)
    r = (square(g[:, 0]) + square(g[:, 1]) + square(g[:, 2]) + 1.0).reciprocal() * 2.0
    return Ball(np.eye(3)) + (K + K @ K) * r[:, None, None]


def _spin_turned(B, j: int, spin: BallSpin, target: int):
    """The boxes B with a freely spinning ball's swing (columns j, j+1) mapped into its chart ``target``
    (the swing of the same orbit d, :class:`~nbody_eq.model.as_built.BallSpin`), and where the image
    can meet that chart's box: |g′| ≤ √2 (1 + margin) needs a·u ≥ (1 − s²)/(1 + s²), s = √2 (1 + margin)."""
    from nbody_eq.intervals import Ball, concatenate

    chart, (a, b) = _ball_chart([B[:, j], B[:, j + 1]])
    e, f = spin.frame
    g = a[:, None] * e + b[:, None] * f
    g = -g if spin.leaf_first else g  # Q_bᵀ a = Cay(−g)·(±a) (leaf first), Q_b a = Cay(g)·(±a)
    d = (_ball_cayley(g) @ Ball(spin.axis)[:, None])[..., 0] * np.where(chart == 0, 1.0, -1.0)[:, None]
    u = d * (1.0 if target == 0 else -1.0)
    au = (u * spin.axis).sum(axis=1)
    s2 = 2.0 * (1.0 + BALL_CHART_MARGIN) ** 2
    reach = (chart != target) & (au.hi >= (1.0 - s2) / (1.0 + s2))
    h = (Ball(np.broadcast_to(skew(spin.axis), (len(B), 3, 3))) @ u[..., None])[..., 0] \
        * (au + 1.0).reciprocal()[:, None]
    h = -h if spin.leaf_first else h
    alpha = (h * e).sum(axis=1) + target * BALL_CHART_STRIDE
    beta = (h * f).sum(axis=1)
    out = concatenate([B[:, :j], alpha[:, None], beta[:, None], B[:, j + 2:]], axis=1)
    return out, reach


def copy_images(form: Formulation, zlo: np.ndarray, zhi: np.ndarray, *, root: bool = True
                ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    """The enclosures [zlo, zhi] (k, n) of certified zeros — or (k, m) of joint variables only, with
    ``root=False`` — mapped by every combination of the symmetries that may leave a critical point in the
    search domain in other coordinates: the three 180° turns of the root (``root``), ±2π in each unsprung
    angle, each ball into its other charts; as (source indices, low, high), the identity left out.  An
    image that cannot be enclosed is kept (non-finite): it counts as undecided, never as distinct."""
    from nbody_eq.intervals import Ball

    k = len(zlo)
    offset = 3 if root else 0
    periodic = form.periodic if root else form.periodic[3:]
    current = [(np.arange(k), Ball.from_bounds(zlo, zhi), True)]

    def expand(options):
        nonlocal current
        out = []
        for src, B, ident in current:
            out.append((src, B, ident))
            if not len(src):
                continue
            for image, reach in options(B):
                out.append((src[reach], image[reach], False))
        current = out

    if root:
        expand(lambda B: [_turned(form, B.lo, B.hi, c) for c in (1, 2, 3)])
    for v in np.flatnonzero(periodic):
        def shifts(B, v=v):
            e = np.eye(B.shape[1])[v] * 2.0 * math.pi
            return [(B + d * e, np.ones(len(B), bool)) for d in (-1.0, 1.0)]
        expand(shifts)
    for _, j in form._ball_slots():
        expand(lambda B, j=j: [_ball_turned(B, offset + j, t) for t in range(4)])
    for spin, _, j in form._spin_slots():
        expand(lambda B, j=j, spin=spin: [_spin_turned(B, offset + j, spin, t) for t in range(2)])
    dlow, dhigh = form.domain()
    dlow, dhigh = dlow[3 - offset:], dhigh[3 - offset:]
    images = []
    for src, B, ident in current:
        if ident or not len(src):
            continue
        a, b = B.lo, B.hi
        finite = np.all(np.isfinite(a) & np.isfinite(b), axis=1)
        meets = np.all((b >= dlow) & (a <= dhigh), axis=1) | ~finite  # not enclosed: kept, undecided
        images.append((src[meets], a[meets], b[meets]))
    return images


def _copies(form: Formulation, zlo: np.ndarray, zhi: np.ndarray, low: np.ndarray, high: np.ndarray
            ) -> tuple[np.ndarray, int]:
    """Which certified zeros are copies of one another (the same critical point seen through a 180° turn
    that keeps it in the widened chart, 2π apart in an unsprung angle, or through another chart of a
    ball): ``same[j]`` the first zero j is a copy of (itself when none), and how many pairs could be
    neither identified nor separated (:func:`copy_images`).

    Rigour: zero j's enclosure, mapped, lies in the box where zero i is unique ⇒ they are one critical
    point; it misses zero i's enclosure ⇒ not that one.  (Two zeros in the same coordinates are distinct:
    their certified boxes have disjoint interiors and each zero lies inside its own.)"""
    if len(zlo) == 0:
        return np.arange(0), 0
    return identify_copies(copy_images(form, zlo, zhi), zlo, zhi, low, high)


# ----------------------------------------------------------------------------------------- one point
@dataclass(frozen=True)
class PointProofs:
    """Krawczyk proofs around computed critical points (chart coordinates x (k, n)): ``proven`` where a
    box of half-width ``radius`` about the polished ``points`` holds exactly one critical point, which
    lies in [``zero_low``, ``zero_high``]."""

    points: np.ndarray
    proven: np.ndarray
    radius: np.ndarray
    zero_low: np.ndarray
    zero_high: np.ndarray
    turn: np.ndarray  # per point: the 180° turn (0: none, c: about x_c) that maps it to its state

    def states(self, form: Formulation, *, centres: bool = False) -> State:
        """The critical points as states (the turns applied): at the polished points, or (``centres``) at
        the midpoints of the zeros' enclosures (where |zero − midpoint| ≤ the half-width is proven)."""
        st = form.state(0.5 * (self.zero_low + self.zero_high) if centres else self.points)
        root = HALF_TURNS[np.asarray(self.turn, dtype=int)] @ st.root if len(st) else st.root
        return State(root, st.angles, st.relative)


def prove_points(form: Formulation, x: np.ndarray, turn: np.ndarray | None = None) -> PointProofs:
    """Existence and uniqueness of a critical point near each x (k, n), by the Krawczyk test on the boxes
    of half-widths KRAWCZYK_POINT_RADII about its Newton-polished point, widest first; ``turn`` (k,): the
    180° turn that maps each chart point to the state meant (see :meth:`Formulation.chart`)."""
    from nbody_eq.intervals import Ball
    from nbody_eq.krawczyk import enclosures, krawczyk, refine
    from nbody_eq.tolerances import KRAWCZYK_POINT_RADII

    x = np.atleast_2d(np.asarray(x, float))
    k = len(x)
    y = polish(form, x, np.full_like(x, -np.inf), np.full_like(x, np.inf))
    proven, radius = np.zeros(k, bool), np.full(k, np.nan)
    zlo, zhi = np.full_like(y, np.nan), np.full_like(y, np.nan)
    for r in KRAWCZYK_POINT_RADII:
        todo = np.flatnonzero(~proven)
        if not len(todo):
            break
        X = Ball.from_bounds(y[todo] - r, y[todo] + r)
        _, JX = enclosures(form.enclose, X)
        Fy, _ = enclosures(form.enclose, Ball(X.mid))
        K, ok = krawczyk(X, Fy, JX)
        good = ok & np.all(K.interior_of(X), axis=1)
        idx = todo[good]
        proven[idx], radius[idx] = True, r
        zlo[idx], zhi[idx] = K.lo[good], K.hi[good]
    if proven.any():
        zlo[proven], zhi[proven] = refine(form.enclose, zlo[proven], zhi[proven])
    turn = np.zeros(k, int) if turn is None else np.asarray(turn, int)
    return PointProofs(y, proven, radius, zlo, zhi, turn)


def certificate_records(proofs: PointProofs) -> list[dict]:
    """The per-equilibrium certificate fields (docs/schema.md) of each point."""
    out = []
    for ok, r in zip(proofs.proven, proofs.radius, strict=True):
        out.append({"method": "krawczyk" if ok else "none", "alpha": None, "beta": None, "gamma": None,
                    "radius": float(r) if ok else None, "real": "proven" if ok else "numerical"})
    return out


def proven_distinct(form: Formulation, proofs: PointProofs) -> int:
    """How many of the proven points are proven pairwise distinct critical points: two are when the
    attitudes of every body at the midpoints of their zeros' enclosures differ (max norm) by more than
    (6/q_0 + angles + 2 · balls' variables) times the sum of the enclosures' half-widths, plus round-off:
    an entry of a body's attitude moves by at most |ω| ≤ 2|q̇| ≤ 2/q_0 per unit of one v_k (q̇ = (−v_k/q_0,
    e_k)), by 1 per unit of an angle (‖∂Rot/∂θ‖ = 1) and by 2 per unit of a ball's Cayley g_i (|ω| =
    2|ġ + g × ġ|/(1 + |g|²) ≤ 2|ġ|), with q_0 bounded below over the enclosure."""
    from nbody_eq.homotopy.alpha import distinct_count
    from nbody_eq.tolerances import EPS

    idx = np.flatnonzero(proofs.proven)
    if len(idx) < 2:
        return len(idx)
    keys = form.mech.attitudes(proofs.states(form, centres=True).take(idx)).reshape(len(idx), -1)
    half = 0.5 * np.max(proofs.zero_high[idx] - proofs.zero_low[idx], axis=1)
    largest = np.maximum(proofs.zero_high[idx, :3] ** 2, proofs.zero_low[idx, :3] ** 2)
    q0 = np.sqrt(np.maximum(1.0 - np.sum(largest, axis=1), EPS))  # a lower bound of q_0 over the enclosure
    balls = 3 * len(form._ball_slots()) + 2 * len(form._spin_slots())
    reach = (6.0 / q0 + (form.n - 3 - balls) + 2.0 * balls) * half + 1e3 * EPS
    _, alone = distinct_count(keys, reach)  # boxes B(key, reach) that meet no other box
    return int(alone.sum())
