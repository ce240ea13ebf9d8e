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
without (periodic; copies 2π apart are identified).

V in these coordinates.  With P_i the attitude of body i in body 0's axes (products of Rot(h, θ)·C along
the tree), M(θ) = Σ_ij P_i A_ij P_jᵀ and G(v) = R_0ᵀ diag(0, 1, −3) R_0,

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
from nbody_eq.krawczyk import Outcome
from nbody_eq.model.as_built import HALF_TURNS, Mechanism, State, wrap
from nbody_eq.model.so3 import skew
from nbody_eq.tolerances import ANGLE_MARGIN, CHART_MARGIN, CHART_REGION_MARGIN, EPS

GRAVITY_WEIGHTS = np.diag([0.0, 1.0, -3.0])  # G = R_0ᵀ diag(0, 1, −3) R_0
TURN_AXES = np.eye(3)  # the 180° turns of the whole system: about x1, x2, x3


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
        return ["v1", "v2", "v3"] + [self.mech.names[c] for c in self.columns]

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
        side = math.sqrt(0.5) + CHART_MARGIN
        low = np.concatenate([np.full(3, -side), np.where(k > 0, rest - math.pi, -math.pi - ANGLE_MARGIN)])
        high = np.concatenate([np.full(3, side), np.where(k > 0, rest + math.pi, math.pi + ANGLE_MARGIN)])
        return low, high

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
        S(θ) = ½ Σ_s k_s (θ_s − rest_s)²; both over ω0², in the nondimensional units."""
        var = Jet.variables(theta, nums)
        k, rest = self.springs
        S = var[0].constant_like(0.0)
        for j, (kj, rj) in enumerate(zip(k, rest, strict=True)):
            if kj:
                S = S + (var[j] - float(rj)).square().scale(0.5 * float(kj))
        return self._M(var), S

    def joint_boxes(self) -> tuple[np.ndarray, np.ndarray]:
        """(low, high) (k, m): boxes of the joint variables whose union holds every critical point's
        joint coordinates (one box today: :meth:`domain`'s angle part)."""
        low, high = self.domain()
        return low[None, 3:], high[None, 3:]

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
        """The mechanism's states at the points x (B, n) (held coordinates 0, angles wrapped)."""
        x = np.atleast_2d(np.asarray(x, float))
        angles = np.zeros((len(x), self.mech.n_angles))
        for j, c in enumerate(self.columns):
            angles[:, self._angle_index(c)] = x[:, 3 + j]
        return State(attitude_of(x[:, :3]), wrap(angles), np.zeros((len(x), 0, 3, 3)))

    def coordinates(self, state: State) -> np.ndarray:
        """x in the fundamental chart of each state (its root turned by the 180° turn that brings it
        there: the same critical point up to the symmetry), angles into the search box."""
        return self.chart(state)[0]

    def chart(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """(x, turn): :meth:`coordinates` and the turn c with state = D_c · (the state at x)."""
        p, turn = chart_coordinates(state.root)
        low, high = self.domain()
        theta = np.stack([state.angles[:, self._angle_index(c)] for c in self.columns], axis=1) \
            if self.columns else np.zeros((len(state), 0))
        theta = theta - 2.0 * math.pi * np.floor((theta - low[3:]) / (2.0 * math.pi))
        return np.concatenate([p, theta], axis=1), turn

    def _angle_index(self, column: int) -> int:
        slot = next(s for s in self.mech.slots if s.column <= column < s.column + s.size)
        return slot.index + column - slot.column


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


def certify(system, *, frozen: tuple[int, ...] = (), max_boxes: int | None = None) -> AsBuiltCertificate:
    """Every critical point of V for the (nondimensional) system's mechanism as built, by interval branch
    and prune with the Krawczyk operator over the fundamental domain (module docstring); raises
    :class:`NotCertifiable` when the formulation does not cover the mechanism."""
    import time

    from nbody_eq.equilibria.as_built import sign_images
    from nbody_eq.krawczyk import MAX_BOXES, branch_and_prune, refine

    start = time.perf_counter()
    form = Formulation.of(Mechanism(system), frozen)
    low, high = form.domain()
    out = branch_and_prune(form.enclose, low, high, max_boxes=max_boxes or MAX_BOXES, keep=form.in_region)
    cert = out.certified
    zlo, zhi = refine(form.enclose, cert.zero_low, cert.zero_high)
    x = polish(form, 0.5 * (zlo + zhi), cert.low, cert.high)
    same, undecided = _copies(form, zlo, zhi, cert.low, cert.high)
    keep = np.flatnonzero(same == np.arange(len(same)))
    radius = 0.5 * np.max(zhi - zlo, axis=1)[keep] if len(keep) else np.zeros(0)
    states = sign_images(form.state(x[keep])) if len(keep) else form.state(np.zeros((0, form.n)))
    return AsBuiltCertificate(form, states, x[keep], np.tile(radius, 4), out, int(len(same) - len(keep)),
                              undecided, time.perf_counter() - start)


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


def _copies(form: Formulation, zlo: np.ndarray, zhi: np.ndarray, low: np.ndarray, high: np.ndarray
            ) -> tuple[np.ndarray, int]:
    """Which certified zeros are copies of one another (the same critical point seen through a 180° turn
    that keeps it in the widened chart, or 2π apart in an unsprung angle): ``same[j]`` the first zero j
    is a copy of (itself when none), and how many pairs could be neither identified nor separated.

    Rigour: zero j's enclosure, mapped, lies in the box where zero i is unique ⇒ they are one critical
    point; it misses zero i's enclosure ⇒ not that one.  (Two zeros in the same coordinates are distinct:
    their certified boxes have disjoint interiors and each zero lies inside its own.)"""
    from nbody_eq.intervals import Ball

    k = len(zlo)
    same = np.arange(k)
    if k == 0:
        return same, 0
    dlow, dhigh = form.domain()
    images = []  # (source index, Ball of the image)
    for c in range(4):
        if c == 0:
            img, reach = Ball.from_bounds(zlo, zhi), np.ones(k, bool)
        else:
            img, reach = _turned(form, zlo, zhi, c)
        idx = np.flatnonzero(reach)
        lo, hi, src = img.lo[idx], img.hi[idx], idx
        shifts = [np.zeros(form.n)]
        for v in np.flatnonzero(form.periodic):
            shifts = [s + d * np.eye(form.n)[v] for s in shifts for d in (-2.0 * math.pi, 0.0, 2.0 * math.pi)]
        for s in shifts:
            if c == 0 and not np.any(s):
                continue
            a, b = lo + s, hi + s
            finite = np.all(np.isfinite(a) & np.isfinite(b), axis=1)
            meets = np.all((b >= dlow) & (a <= dhigh), axis=1) | ~finite  # not enclosed: kept, undecided
            images.append((src[meets], a[meets], b[meets]))
    undecided = 0
    for src, a, b in images:
        for j, lo_j, hi_j in zip(src, a, b, strict=True):
            if not (np.all(np.isfinite(lo_j)) and np.all(np.isfinite(hi_j))):
                undecided += 1  # an image not enclosed: it might be any other zero
                continue
            hit = np.all((hi_j >= zlo) & (lo_j <= zhi), axis=1)
            hit[j] = False
            for i in np.flatnonzero(hit):
                if np.all((lo_j > low[i]) & (hi_j < high[i])):
                    si, sj = same[i], same[j]
                    same[(same == si) | (same == sj)] = min(si, sj)
                else:
                    undecided += 1
    return same, undecided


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
    (6/q_0 + angles) times the sum of the enclosures' half-widths, plus round-off: an entry of a body's
    attitude moves by at most |ω| ≤ 2|q̇| ≤ 2/q_0 per unit of one v_k (q̇ = (−v_k/q_0, e_k)) and by 1 per
    unit of an angle (‖∂Rot/∂θ‖ = 1), with q_0 bounded below over the enclosure."""
    from nbody_eq.homotopy.alpha import distinct_count
    from nbody_eq.tolerances import EPS

    idx = np.flatnonzero(proofs.proven)
    if len(idx) < 2:
        return len(idx)
    keys = form.mech.attitudes(proofs.states(form, centres=True).take(idx)).reshape(len(idx), -1)
    half = 0.5 * np.max(proofs.zero_high[idx] - proofs.zero_low[idx], axis=1)
    largest = np.maximum(proofs.zero_high[idx, :3] ** 2, proofs.zero_low[idx, :3] ** 2)
    q0 = np.sqrt(np.maximum(1.0 - np.sum(largest, axis=1), EPS))  # a lower bound of q_0 over the enclosure
    reach = (6.0 / q0 + (form.n - 3)) * half + 1e3 * EPS
    _, alone = distinct_count(keys, reach)  # boxes B(key, reach) that meet no other box
    return int(alone.sum())
