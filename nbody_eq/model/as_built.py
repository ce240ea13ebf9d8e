"""The mechanism as built (issue 20, docs/physics.md "The mechanism as built").

A joint with ``built`` is fixed in both bodies: the second body's axes in the first's are

- hinge (axis h, first body's axes):              Rot(h, θ) · C
- universal (axes a in the first, b in the second): Rot(a, θ1) · C · Rot(b, θ2)
- ball:                                             a free Q, its spring energy ½ Σ k_s (φ_s − rest_s)²,
                                                    φ the rotation vector of Cᵀ Q

and a hinge or universal joint stores ½ Σ k_s (θ_s − rest_s)², θ_s − rest_s taken in (−π, π] (the spring
measures the smaller turn).  A joint *without* ``built`` keeps its
meaning (relaxed wherever it is): for the equilibria a free ball joint, whatever its type.

The configuration is the reference body's attitude (body 0) × every joint's coordinates; a point of it
is a :class:`State` (batched over a leading axis).  Tangent vectors q are ordered as the reference
body's small rotation ψ about the orbit axes (R_0 -> exp(ψ̃) R_0), then every joint in index order:
its angles (hinge 1, universal 2) or the small rotation δ of a ball-type joint's Q in the second body's
axes (Q -> Q exp(δ̃)).  Each coordinate turns the bodies beyond the joint (seen from body 0) about an
orbit-frame axis g, so small motions of the bodies are φ = N q with N's columns g on those bodies, and

    ∂V/∂q = Nᵀ f + spring torques,   f_i = R_i τ_i,

τ_i the residual of (2.3-1) (the gradient of U/ω0² under body-axes rotations of body i,
:func:`~nbody_eq.equilibria.residual.torques`).  U/ω0² itself is −½ Σ_ij (u_iᵀ A_ij u_j − 3 w_iᵀ A_ij
w_j) up to a constant (u_i, w_i: x2, x3 in body-i axes).  Energies are in units of ω0² (springs k/ω0²,
as in the linearisation).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nbody_eq.model import so3
from nbody_eq.model.joints import FREE_AXES
from nbody_eq.model.system import System
from nbody_eq.tolerances import AS_BUILT_HESSIAN_STEP, AS_BUILT_REACH_TOL, LOG_SERIES_BELOW, TINY

HESSIAN_STEP = AS_BUILT_HESSIAN_STEP  # central differences of the analytic gradient (radians)


HALF_TURNS = np.array([np.diag(d) for d in ((1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1))], float)
"""The identity and the 180° turns of the whole system about x1, x2, x3 (orbit axes): V is invariant
under them (U is quadratic in x2 and x3, springs see relative attitudes only)."""


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles into (−π, π]."""
    return angle - 2.0 * np.pi * np.ceil((angle - np.pi) / (2.0 * np.pi))


def _inverse_right_jacobian(phi: np.ndarray) -> np.ndarray:
    """J_r⁻¹(φ) (N, 3, 3): d log(Q exp(δ̃)) = J_r⁻¹(φ) δ at φ = log Q."""
    t = np.linalg.norm(phi, axis=-1)
    K = so3.skew(phi)
    small = t < LOG_SERIES_BELOW
    ts = np.where(small, 1.0, t)
    coef = np.where(small, 1.0 / 12.0 + t**2 / 720.0,
                    1.0 / ts**2 - (1.0 + np.cos(ts)) / (2.0 * ts * np.sin(np.where(small, 1.0, ts))))
    return np.eye(3) + 0.5 * K + coef[:, None, None] * (K @ K)


@dataclass(frozen=True)
class State:
    """Points of the configuration space, batched: the reference body's attitude ``root`` (N, 3, 3),
    the hinge/universal angles ``angles`` (N, n_angles) and the ball-type joints' relative attitudes
    ``relative`` (N, n_balls, 3, 3) (the second body's axes in the first's)."""

    root: np.ndarray
    angles: np.ndarray
    relative: np.ndarray

    def __len__(self) -> int:
        return len(self.root)

    def take(self, idx) -> State:
        """The states at ``idx`` (an index array or mask)."""
        return State(self.root[idx], self.angles[idx], self.relative[idx])

    @staticmethod
    def concat(parts: list[State]) -> State:
        fields = ("root", "angles", "relative")
        return State(*(np.concatenate([getattr(p, f) for p in parts]) for f in fields))


@dataclass(frozen=True)
class Slot:
    """Where one joint's coordinates live: ``kind`` 'angles' (built hinge/universal) or 'attitude'
    (a ball-type joint: built ball, or any joint not built); ``index`` into State.angles (first angle) or
    State.relative; ``column`` its first tangent coordinate; ``size`` how many."""

    joint: int
    kind: str
    index: int
    column: int
    size: int


class Mechanism:
    """The mechanism as built of a system (use its dimensionless form: energies in units of ω0²·mass·
    length²).  ``V``, its gradient and Hessian on :class:`State`; body attitudes; the map N."""

    def __init__(self, system: System):
        self.system = system
        slots, column, n_angles, n_balls = [], 3, 0, 0
        for a, joint in enumerate(system.joints):
            if joint.built is not None and joint.type in ("hinge", "universal"):
                size = FREE_AXES[joint.type]
                slots.append(Slot(a, "angles", n_angles, column, size))
                n_angles += size
            else:
                slots.append(Slot(a, "attitude", n_balls, column, 3))
                n_balls += 1
            column += slots[-1].size
        self.slots = tuple(slots)
        self.dim = column
        self.n_angles, self.n_balls = n_angles, n_balls
        self.order = self._walk()

    def _walk(self) -> tuple[tuple[int, int, int], ...]:
        """(joint, nearer body, farther body) from body 0 outwards."""
        out, done, stack = [], {0}, [0]
        while stack:
            i = stack.pop()
            for a in self.system.joints_of[i]:
                k = self.system.joints[a].other(i)
                if k not in done:
                    out.append((a, i, k))
                    done.add(k)
                    stack.append(k)
        return tuple(out)

    @cached_property
    def beyond(self) -> np.ndarray:
        """beyond[a, i]: body i lies beyond joint a, seen from body 0."""
        mask = np.zeros((len(self.system.joints), self.system.n), dtype=bool)
        for a, near, _ in self.order:
            mask[a] = self.system.via_joint[near] == a
        return mask

    @cached_property
    def spring(self) -> tuple[np.ndarray, np.ndarray]:
        """(k, rest) per tangent coordinate (dimensionless k/ω0²; zero where nothing is built or sprung)."""
        from nbody_eq.stability.reduction import stiffness_scale

        ks, _ = stiffness_scale(self.system)
        k, rest = np.zeros(self.dim), np.zeros(self.dim)
        for slot in self.slots:
            joint = self.system.joints[slot.joint]
            if joint.built is None:
                continue
            cols = slice(slot.column, slot.column + slot.size)
            k[cols] = np.broadcast_to(np.asarray(joint.stiffness or (0.0,), float), (slot.size,)) * ks
            rest[cols] = np.asarray(joint.rest or (0.0,) * slot.size, float)
        return k, rest

    @property
    def names(self) -> list[str]:
        """A name per tangent coordinate (JSON: joint angles per equilibrium)."""
        out = ["root.x1", "root.x2", "root.x3"]
        for slot in self.slots:
            name = self.system.joints[slot.joint].name
            out += [name] if slot.size == 1 else [f"{name}[{s}]" for s in range(slot.size)]
        return out

    # ------------------------------------------------------------------------------- configuration
    def relative_attitude(self, state: State, slot: Slot) -> np.ndarray:
        """The second body's axes in the first's for one joint, (N, 3, 3)."""
        joint = self.system.joints[slot.joint]
        if slot.kind == "attitude":
            return state.relative[:, slot.index]
        theta = state.angles[:, slot.index:slot.index + slot.size]
        P = so3.rodrigues(joint.axes[0], theta[:, 0]) @ joint.built
        if joint.type == "universal":
            P = P @ so3.rodrigues(joint.axes[1], theta[:, 1])
        return P

    def attitudes(self, state: State) -> np.ndarray:
        """R_i of every body (N, n, 3, 3): body-i axes -> orbit axes."""
        R = np.zeros((len(state), self.system.n, 3, 3))
        R[:, 0] = state.root
        for a, near, far in self.order:
            P = self.relative_attitude(state, self.slots[a])
            R[:, far] = R[:, near] @ P if self.system.joints[a].bodies[0] == near \
                else R[:, near] @ np.swapaxes(P, 1, 2)
        return R

    def joint_angles(self, state: State) -> np.ndarray:
        """Every joint's coordinates as numbers (N, dim − 3): angles (radians) of built hinges and
        universal joints, the rotation vector of Cᵀ Q (or of Q when not built) of a ball-type joint."""
        out = np.zeros((len(state), self.dim - 3))
        for slot in self.slots:
            cols = slice(slot.column - 3, slot.column - 3 + slot.size)
            if slot.kind == "angles":
                out[:, cols] = state.angles[:, slot.index:slot.index + slot.size]
            else:
                out[:, cols] = self._ball_phi(state, slot)
        return out

    def _ball_phi(self, state: State, slot: Slot) -> np.ndarray:
        joint = self.system.joints[slot.joint]
        Q = state.relative[:, slot.index]
        return so3.log(Q if joint.built is None else np.swapaxes(joint.built, 0, 1)[None] @ Q)

    def axes_map(self, state: State) -> np.ndarray:
        """N (N, 3n, dim): φ = N q, the small rotations of the bodies about the orbit axes."""
        R = self.attitudes(state)
        n = self.system.n
        N = np.zeros((len(state), n, 3, self.dim))
        N[:, :, :, 0:3] = np.eye(3)
        for slot in self.slots:
            joint = self.system.joints[slot.joint]
            first, second = joint.bodies
            sign = 1.0 if self.beyond[slot.joint, second] else -1.0
            if slot.kind == "attitude":
                G = R[:, second]  # columns: the second body's axes
            else:
                G = (R[:, first] @ joint.axes[0])[:, :, None]
                if slot.size == 2:
                    G = np.concatenate([G, (R[:, second] @ joint.axes[1])[:, :, None]], axis=2)
            body = self.beyond[slot.joint]
            N[:, body, :, slot.column:slot.column + slot.size] = sign * G[:, None]
        return N.reshape(len(state), 3 * n, self.dim)

    def retract(self, state: State, dq: np.ndarray) -> State:
        """The state moved by the tangent vectors dq (N, dim)."""
        root = so3.exp(dq[:, 0:3]) @ state.root
        angles, relative = state.angles.copy(), state.relative.copy()
        for slot in self.slots:
            d = dq[:, slot.column:slot.column + slot.size]
            if slot.kind == "angles":
                angles[:, slot.index:slot.index + slot.size] += d
            else:
                relative[:, slot.index] = relative[:, slot.index] @ so3.exp(d)
        return State(root, angles, relative)

    # ------------------------------------------------------------------------------- energy
    def gravity(self, state: State) -> np.ndarray:
        """U/ω0² (N,), up to a constant: −½ Σ_ij (u_iᵀ A_ij u_j − 3 w_iᵀ A_ij w_j)."""
        R = self.attitudes(state)
        u = R[:, :, 1, :].reshape(len(state), -1)
        w = R[:, :, 2, :].reshape(len(state), -1)
        A = self.system.A
        return -0.5 * (np.einsum("na,ab,nb->n", u, A, u) - 3.0 * np.einsum("na,ab,nb->n", w, A, w))

    def springs(self, state: State) -> np.ndarray:
        """Spring energy /ω0² (N,)."""
        k, _ = self.spring
        return 0.5 * np.einsum("c,nc->n", k[3:], self.spring_strain(state) ** 2)

    def spring_strain(self, state: State) -> np.ndarray:
        """How far each joint coordinate is from its spring's rest (N, dim − 3): θ − rest taken in
        (−π, π] for hinges and universal joints (the spring measures the smaller turn, as a ball's
        rotation vector |φ| ≤ π does), φ for a built ball."""
        _, rest = self.spring
        d = self.joint_angles(state) - rest[3:]
        for slot in self.slots:
            if slot.kind == "angles":
                cols = slice(slot.column - 3, slot.column - 3 + slot.size)
                d[:, cols] = wrap(d[:, cols])
        return d

    def potential(self, state: State) -> np.ndarray:
        """V/ω0² = U/ω0² + springs (N,)."""
        return self.gravity(state) + self.springs(state)

    def spring_torques(self, state: State) -> np.ndarray:
        """∂(springs)/∂q (N, dim): k (θ − rest) per angle; J_r⁻ᵀ(φ) k φ for a built ball."""
        k, _ = self.spring
        out = np.zeros((len(state), self.dim))
        strain = self.spring_strain(state)
        for slot in self.slots:
            if self.system.joints[slot.joint].built is None:
                continue
            cols = slice(slot.column, slot.column + slot.size)
            phi = strain[:, slot.column - 3:slot.column - 3 + slot.size]
            load = k[cols] * phi
            if slot.kind == "attitude":
                load = np.einsum("nba,nb->na", _inverse_right_jacobian(phi), load)
            out[:, cols] = load
        return out

    def gradient(self, state: State) -> np.ndarray:
        """∂V/∂q (N, dim) = Nᵀ f + spring torques, f_i = R_i τ_i."""
        return self.gradient_parts(state)[0]

    def gradient_parts(self, state: State) -> tuple[np.ndarray, np.ndarray]:
        """(∂V/∂q, scale): the scale is the size of the terms it is made of (for relative residuals)."""
        from nbody_eq.equilibria.residual import _torques_and_scale

        R = self.attitudes(state)
        tau, size = _torques_and_scale(self.system, R)
        f = np.einsum("nixy,niy->nix", R, tau).reshape(len(state), -1)
        N = self.axes_map(state)
        springs = self.spring_torques(state)
        grad = np.einsum("nac,na->nc", N, f) + springs
        scale = self.system.n * np.max(size, axis=1)[:, None] + np.abs(springs)
        return grad, scale

    def residual(self, state: State) -> np.ndarray:
        """max_c |∂V/∂q_c| / (the size of its terms) (N,): dimensionless, zero at an equilibrium."""
        grad, scale = self.gradient_parts(state)
        return np.max(np.abs(grad) / np.maximum(scale, TINY), axis=1)

    def hessian(self, state: State, step: float = HESSIAN_STEP, *, central: bool = True,
                gradient: np.ndarray | None = None) -> np.ndarray:
        """∂²V/∂q² (N, dim, dim) by central differences of the gradient along the retraction, made
        symmetric (exact at a critical point up to O(step²)); ``central=False``: forward differences
        from ``gradient`` (the gradient at ``state``), half the work, O(step) — for Newton steps."""
        N = len(state)
        H = np.zeros((N, self.dim, self.dim))
        here = None if central else (self.gradient(state) if gradient is None else gradient)
        for c in range(self.dim):
            dq = np.zeros((N, self.dim))
            dq[:, c] = step
            ahead = self.gradient(self.retract(state, dq))
            if central:
                H[:, :, c] = (ahead - self.gradient(self.retract(state, -dq))) / (2.0 * step)
            else:
                H[:, :, c] = (ahead - here) / step
        return 0.5 * (H + np.swapaxes(H, 1, 2))

    # ------------------------------------------------------------------------------- building states
    def state_from_attitudes(self, rotations: np.ndarray) -> State:
        """The state of body attitudes R (N, n, 3, 3) that the built joints allow (angles read off;
        raises ValueError where a built joint cannot take that relative attitude)."""
        state, error = self.state_and_reach(rotations)
        if np.max(error, initial=0.0) > AS_BUILT_REACH_TOL:
            raise ValueError(f"attitudes not reachable through the built joints (|ΔR| = {np.max(error):.2g})")
        return state

    def state_and_reach(self, rotations: np.ndarray) -> tuple[State, np.ndarray]:
        """The state the built joints allow nearest each attitude tuple R (N, n, 3, 3), and how far (N,)
        its attitudes are from R (max |ΔR|: 0 up to round-off where R is reachable)."""
        R = np.asarray(rotations, float).reshape(-1, self.system.n, 3, 3)
        angles = np.zeros((len(R), self.n_angles))
        relative = np.zeros((len(R), self.n_balls, 3, 3))
        for slot in self.slots:
            joint = self.system.joints[slot.joint]
            first, second = joint.bodies
            P = np.swapaxes(R[:, first], 1, 2) @ R[:, second]
            if slot.kind == "attitude":
                relative[:, slot.index] = P
                continue
            theta = _angles_of(joint, P)
            angles[:, slot.index:slot.index + slot.size] = theta
        state = State(R[:, 0].copy(), angles, relative)
        return state, np.max(np.abs(self.attitudes(state) - R), axis=(1, 2, 3))


def cayley(g: np.ndarray) -> np.ndarray:
    """Cay(g) (N, 3, 3) = I + 2 (g̃ + g̃²)/(1 + |g|²): the rotation of the quaternion (1, g)/√(1 + |g|²)."""
    g = np.asarray(g, float)
    K = so3.skew(g)
    return np.eye(3) + 2.0 * (K + K @ K) / (1.0 + np.sum(g * g, axis=-1))[:, None, None]


@dataclass(frozen=True)
class BallSpin:
    """A ball-type joint (unsprung) whose farther body is a leaf axisymmetric about the line through
    the joint point and its CM: it turns freely about that line, a circle of equilibria.

    With Q_b = Cᵀ Q (C = ``built`` or I) the orbits are Q_b ~ Q_b Rot(a, ψ) when the leaf is the
    joint's second body (a = the line in its axes) and Q_b ~ Rot(a, −ψ) Q_b when it is the first (a =
    Cᵀ · the line in its axes), so an orbit is the direction d = Q_b a (resp. Q_bᵀ a) and the swings
    are a section of them: Q_b = Cay(g) E_j (resp. E_j Cay(g)) with g ⟂ a, chart j = 0 for a·d ≥ 0 and
    j = 1 (E_1 the half-turn about e ⟂ a) for the other hemisphere.  g = α e + β f ((e, f, a) a right
    frame), |g| = tan(swing/2)."""

    slot: int  # index into Mechanism.slots
    axis: np.ndarray  # a (3,)
    leaf_first: bool
    body: int

    @property
    def frame(self) -> tuple[np.ndarray, np.ndarray]:
        """(e, f): a right orthonormal frame (e, f, a) of the plane across the axis."""
        e = _perpendicular(self.axis)
        return e, np.cross(self.axis, e)

    @property
    def flip(self) -> np.ndarray:
        """E_1: the half-turn about e (maps a to −a)."""
        e, _ = self.frame
        return 2.0 * np.outer(e, e) - np.eye(3)

    def direction(self, Qb: np.ndarray) -> np.ndarray:
        """d (N, 3): the orbit of each Q_b (N, 3, 3)."""
        M = np.swapaxes(Qb, 1, 2) if self.leaf_first else Qb
        return M @ self.axis

    def section_coordinates(self, Qb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(chart j (N,), (α, β) (N, 2)) of the swing in each Q_b's orbit."""
        d = self.direction(Qb)
        j = (d @ self.axis < 0.0).astype(int)
        u = np.where(j[:, None] == 1, -d, d)
        h = np.cross(self.axis, u) / (1.0 + u @ self.axis)[:, None]
        g = -h if self.leaf_first else h
        e, f = self.frame
        return j, np.stack([g @ e, g @ f], axis=1)

    def section(self, j: np.ndarray, ab: np.ndarray) -> np.ndarray:
        """Q_b (N, 3, 3) of the swings at chart j, coordinates (α, β)."""
        e, f = self.frame
        S = cayley(ab[:, :1] * e + ab[:, 1:2] * f)
        E = np.where(np.asarray(j)[:, None, None] == 1, self.flip, np.eye(3))
        return E @ S if self.leaf_first else S @ E

    def canonical(self, Qb: np.ndarray) -> np.ndarray:
        """The swing in the orbit of each Q_b: one representative per circle of equilibria."""
        return self.section(*self.section_coordinates(Qb))

    def tangent(self, Q: np.ndarray, built: np.ndarray | None) -> np.ndarray:
        """The spin's direction (N, 3) in the joint's tangent coordinates δ (Q -> Q exp(δ̃))."""
        if not self.leaf_first:
            return np.broadcast_to(self.axis, (len(Q), 3))
        Qb = Q if built is None else built.T @ Q
        return np.swapaxes(Qb, 1, 2) @ self.axis


def _angles_of(joint, P: np.ndarray) -> np.ndarray:
    """The joint angles with Rot(h, θ)·C = P (hinge) or Rot(a, θ1)·C·Rot(b, θ2) = P (universal), (N, size)."""
    C = joint.built
    if joint.type == "hinge":
        Rh = P @ C.T  # Rot(h, θ)
        h = joint.axes[0]
        e = _perpendicular(h)
        x, y = np.einsum("x,nxy,y->n", e, Rh, e), np.einsum("x,nxy,y->n", np.cross(h, e), Rh, e)
        return np.arctan2(y, x)[:, None]
    a, b = joint.axes
    # Rot(a, θ1) C Rot(b, θ2) b = Rot(a, θ1) C b: C b ⟂ a turns about a by θ1
    cb = C @ b
    x = np.einsum("x,nx->n", cb, P @ b)
    y = np.einsum("x,nx->n", np.cross(a, cb), P @ b)
    t1 = np.arctan2(y, x)
    rest = np.swapaxes(C, 0, 1)[None] @ np.swapaxes(so3.rodrigues(a, t1), 1, 2) @ P  # Rot(b, θ2)
    e = _perpendicular(b)
    t2 = np.arctan2(np.einsum("x,nxy,y->n", np.cross(b, e), rest, e), np.einsum("x,nxy,y->n", e, rest, e))
    return np.stack([t1, t2], axis=1)


def _perpendicular(h: np.ndarray) -> np.ndarray:
    e = np.eye(3)[int(np.argmin(np.abs(h)))]
    e = e - (e @ h) * h
    return e / np.linalg.norm(e)


__all__ = ["HALF_TURNS", "BallSpin", "Mechanism", "Slot", "State", "cayley"]
