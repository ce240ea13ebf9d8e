"""The mechanism as built (issue 20), from the parsed configuration alone (test oracle, not production
code; nothing of ``nbody_eq`` is imported).

Model.  Body 0 is the root; its attitude R_root maps body axes to orbit axes (x1 along-track, x2 orbit
normal, x3 radial up).  A joint with ``built`` C (columns: the second body's axes in the first's at
joint angle 0) fixes the relative attitude Q = R_firstᵀ R_second:

- hinge, ``axis`` h (first body's axes):            Q = Rot(h, θ) C
- universal, ``axes`` [a (first), b (second)]:       Q = Rot(a, θ1) C Rot(b, θ2)
- ball:                                              Q free, spring ½ Σ k_a φ_a², φ = rotation vector of CᵀQ

with springs ½ Σ k_i (θ_i − rest_i)² on hinges and universal joints (θ − rest taken in [−π, π): the
spring measures the smaller turn, as the ball's |φ| ≤ π does).  A joint *without* ``built`` keeps
today's meaning — its springs are relaxed at every equilibrium — so for equilibria it is a free (ball)
joint with no spring.  Joint points coincide; CM positions follow by walking the tree from the root.

Potential (divided by ω0², i.e. in units of mass·length²): V = U + springs/ω0² with

    U = ½ ∫ [(ρ·x2)² − 3 (ρ·x3)²] dm = ½ (J22 − 3 J33),   J = Σ_i m_i r_i r_iᵀ + R_i (½ tr I_i E − I_i) R_iᵀ,

ρ relative to the system CM (the second moment J of the whole system in orbit axes; no barycentres,
no A matrix).  Stiffness in N·m/rad is divided by ω0² when the configuration gives an orbit (time in
units of 1/ω0), read in units of ω0²·mass·length² when it does not.

Search.  :func:`critical_points` runs Newton on ∇V from many random starts, in local coordinates at
the current point — the root turned by exp(ψ̃) about orbit axes, joint angles directly, free rotations
Q turned to Q exp(φ̃) — and deduplicates what converged.  The gradient is
analytic (each coordinate turns the bodies beyond it about a line through its joint point, and the
CM's shift drops out at first order), checked against central differences of V; the Hessian is its
central difference.  Optionally a second route (SPEC §6): Newton on the joint coordinates alone with
the root on the system's principal axes, for each of the 6 axis assignments.  Every point found is
completed by its images under the 180° turns of the whole system.  Evidence of completeness, not proof.

Motion.  :func:`simulate` integrates Kane's equations of the constrained mechanism in its reduced
coordinates (root rotation vector, joint angles, ball rotation vectors) in inertial terms written in
orbit components: the partial velocities of every body (complex-step derivatives of the tree walk),
inertial accelerations with the orbit rate's Coriolis and centripetal terms, the linearised tidal
force m (3 (r·x3) x3 − r) and torque 3 x3 × J x3, spring and damper torques; joint reactions do no
work and never appear.  :func:`jacobi` is its conserved Jacobi integral T_rel + U + springs (without
dampers): a self-test of the integrator and of U against the forces.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.integrate import solve_ivp
from scipy.spatial.transform import Rotation

EARTH_MU = 3.986004418e14
CS = 1e-30  # complex step
X2, X3 = np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
OMEGA = X2  # the orbit frame turns at ω0 = 1 about x2

__all__ = ["AsBuilt", "Configuration", "Critical", "Motion", "critical_points", "jacobi", "search", "simulate"]


# ------------------------------------------------------------------------------------------ rotations
def skew(v: np.ndarray) -> np.ndarray:
    """ṽ for v (..., 3)."""
    z = np.zeros_like(v[..., 0])
    return np.stack([np.stack([z, -v[..., 2], v[..., 1]], -1), np.stack([v[..., 2], z, -v[..., 0]], -1),
                     np.stack([-v[..., 1], v[..., 0], z], -1)], -2)


def rot(axis: np.ndarray, angle: np.ndarray) -> np.ndarray:
    """Rot(axis, angle) by Rodrigues' formula, batched over ``angle`` (...); complex-step safe."""
    angle = np.asarray(angle)[..., None, None]
    H = skew(np.asarray(axis, float))
    return np.eye(3) + np.sin(angle) * H + (1 - np.cos(angle)) * (H @ H)


def expm_so3(phi: np.ndarray) -> np.ndarray:
    """exp(φ̃) for φ (..., 3), any size of φ; complex-step safe (a series near 0)."""
    t2 = (phi * phi).sum(axis=-1)
    small = np.abs(t2) < 1e-6
    t = np.sqrt(np.where(small, 1.0, t2))
    a = np.where(small, 1 - t2 / 6 + t2 * t2 / 120, np.sin(t) / t)
    b = np.where(small, 0.5 - t2 / 24 + t2 * t2 / 720, (1 - np.cos(t)) / np.where(small, 1.0, t2))
    P = skew(phi)
    return np.eye(3) + a[..., None, None] * P + b[..., None, None] * (P @ P)


def rotvec(Q: np.ndarray) -> np.ndarray:
    """The rotation vector (|φ| ≤ π) of rotation matrices Q (..., 3, 3)."""
    shape = Q.shape[:-2]
    return Rotation.from_matrix(Q.reshape(-1, 3, 3)).as_rotvec().reshape(*shape, 3)


def _angle_about(axis: np.ndarray, M: np.ndarray) -> np.ndarray:
    """θ of M = Rot(axis, θ) (..., 3, 3), from its skew part along the axis and its trace."""
    vee = np.stack([M[..., 2, 1] - M[..., 1, 2], M[..., 0, 2] - M[..., 2, 0], M[..., 1, 0] - M[..., 0, 1]], -1)
    return np.arctan2(0.5 * vee @ axis, 0.5 * (np.trace(M, axis1=-2, axis2=-1) - 1))


def wrap(a: np.ndarray) -> np.ndarray:
    """Angles into [−π, π)."""
    return (a + np.pi) % (2 * np.pi) - np.pi


# --------------------------------------------------------------------------------------------- model
def _inertia(body: dict) -> np.ndarray:
    """Central inertia (body axes) from ``inertia`` (3 moments or 3×3) or a homogeneous ``shape``."""
    m = float(body["mass"])
    if "inertia" in body:
        I = np.asarray(body["inertia"], float)
        return np.diag(I) if I.shape == (3,) else 0.5 * (I + I.T)
    (kind, size), = body["shape"].items()
    if kind == "box":
        a, b, c = (float(x) for x in size)
        return np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) * m / 12
    if kind == "cylinder":  # axis along e1
        r, length = float(size["radius"]), float(size["length"])
        return np.diag([m * r * r / 2, m * (3 * r * r + length * length) / 12, m * (3 * r * r + length * length) / 12])
    return np.eye(3) * 0.4 * m * float(size["radius"]) ** 2  # sphere


def _unit(v) -> np.ndarray:
    v = np.asarray(v, float)
    return v / np.linalg.norm(v)


def _built(value) -> np.ndarray:
    """C from a 3×3 matrix or ``{axis, angle (deg)}``; must be a proper rotation."""
    C = (rot(_unit(value["axis"]), np.radians(float(value["angle"]))) if isinstance(value, dict)
         else np.asarray(value, float))
    if C.shape != (3, 3) or np.abs(C.T @ C - np.eye(3)).max() > 1e-9 or np.linalg.det(C) < 0:
        raise ValueError(f"built is not a rotation matrix: {value!r}")
    return C


def _per_axis(value, count: int) -> np.ndarray:
    v = np.atleast_1d(np.asarray(0.0 if value is None else value, float))
    return np.broadcast_to(v, (count,)).copy() if v.size == 1 else v


def _mean_motion(orbit: dict | None) -> float | None:
    if not orbit:
        return None
    if "period" in orbit:
        return 2 * np.pi / float(orbit["period"])
    if "mean_motion" in orbit:
        return float(orbit["mean_motion"])
    return float(np.sqrt(float(orbit.get("mu", EARTH_MU)) / float(orbit["radius"]) ** 3))


@dataclass(frozen=True)
class Joint:
    """One joint, in the oracle's terms.  ``kind``: 'hinge', 'universal', 'ball' (built) or 'free'
    (no ``built``: today's meaning, a free relative rotation without spring).  ``angles``: slice of the
    configuration's joint angles (hinge, universal), ``ball``: index into its free rotations."""

    name: str
    first: int
    second: int
    points: tuple[np.ndarray, np.ndarray]
    kind: str
    axes: tuple[np.ndarray, ...]
    C: np.ndarray
    rest: np.ndarray  # radians, per angle
    k: np.ndarray  # dimensionless stiffness per free axis (units of ω0²·mass·length²)
    c: np.ndarray  # dimensionless damping per free axis
    angles: slice | None = None
    ball: int = -1

    @property
    def dof(self) -> int:
        return {"hinge": 1, "universal": 2}.get(self.kind, 3)

    def relative(self, angles: np.ndarray, balls: np.ndarray) -> np.ndarray:
        """Q = R_firstᵀ R_second (..., 3, 3) of this joint."""
        if self.kind == "hinge":
            return rot(self.axes[0], angles[..., self.angles.start]) @ self.C
        if self.kind == "universal":
            a, b = self.angles.start, self.angles.start + 1
            return rot(self.axes[0], angles[..., a]) @ self.C @ rot(self.axes[1], angles[..., b])
        return balls[..., self.ball, :, :]


@dataclass(frozen=True)
class Configuration:
    """Configurations batched over leading axes: ``root`` (..., 3, 3) the root's attitude, ``angles``
    (..., na) the hinge and universal angles (radians), ``balls`` (..., nb, 3, 3) the free relative
    rotations Q of ball and free joints."""

    root: np.ndarray
    angles: np.ndarray
    balls: np.ndarray

    def __getitem__(self, idx) -> Configuration:
        return Configuration(self.root[idx], self.angles[idx], self.balls[idx])

    def __len__(self) -> int:
        return len(self.root)


class AsBuilt:
    """A tree of rigid bodies with its joints as built, from a configuration dict (the parsed YAML)."""

    def __init__(self, config: dict):
        bodies = config["bodies"]
        self.names = [b["name"] for b in bodies]
        self.n = len(bodies)
        self.masses = np.array([float(b["mass"]) for b in bodies])
        self.inertias = np.array([_inertia(b) for b in bodies])
        self.second_moments = 0.5 * np.trace(self.inertias, axis1=1, axis2=2)[:, None, None] * np.eye(3) - self.inertias
        self.mean_motion = _mean_motion(config.get("orbit"))
        ks, cs = (1 / self.mean_motion**2, 1 / self.mean_motion) if self.mean_motion else (1.0, 1.0)
        index = {name: i for i, name in enumerate(self.names)}
        joints, na, nb = [], 0, 0
        for a, raw in enumerate(config.get("joints") or []):
            kind = raw.get("type", "ball") if "built" in raw else "free"
            if kind == "hinge":
                axes = (_unit(raw["axis"]),)
            elif kind == "universal":
                axes = tuple(_unit(x) for x in raw["axes"])
            else:
                axes = ()
            C = _built(raw["built"]) if "built" in raw else np.eye(3)
            if kind == "universal" and abs(axes[0] @ C @ axes[1]) > 1e-9:
                raise ValueError(f"joint {a}: universal axes a, b need a ⟂ C b")
            dof = {"hinge": 1, "universal": 2}.get(kind, 3)
            spring = kind != "free"
            j = Joint(raw.get("name", f"j{a + 1}"), index[raw["bodies"][0]], index[raw["bodies"][1]],
                      tuple(np.asarray(p, float) for p in raw["points"]), kind, axes, C,
                      np.radians(_per_axis(raw.get("rest"), len(axes))) if axes else np.zeros(0),
                      _per_axis(raw.get("stiffness") if spring else None, dof) * ks,
                      _per_axis(raw.get("damping") if spring else None, dof) * cs)
            if axes:
                j = replace(j, angles=slice(na, na + len(axes)))
                na += len(axes)
            else:
                j = replace(j, ball=nb)
                nb += 1
            joints.append(j)
        self.joints = joints
        self.na, self.nb = na, nb
        self.dof = 3 + sum(j.dof for j in joints)
        # the tree walk from the root: (joint, parent body, child body) in an order that reaches every body
        order, done, frontier = [], {0}, [0]
        while frontier:
            i = frontier.pop()
            for j in joints:
                if i in (j.first, j.second):
                    k = j.second if i == j.first else j.first
                    if k not in done:
                        order.append((j, i, k))
                        done.add(k)
                        frontier.append(k)
        if len(done) != self.n:
            raise ValueError("the joints do not connect every body")
        self.walk = order
        self.length = max([np.linalg.norm(p) for j in joints for p in j.points]
                          + [np.sqrt(np.trace(I) / m) for I, m in zip(self.inertias, self.masses, strict=True)])
        self.scale = float(np.trace(self.inertias, axis1=1, axis2=2).sum() + self.masses.sum() * self.length**2)
        # coordinate layout: root rotation (3), then each joint's freedoms in joint order
        offsets = np.cumsum([3] + [j.dof for j in joints])
        self.coords = [slice(int(o - j.dof), int(o)) for o, j in zip(offsets[1:], joints, strict=True)]
        self.coords_of = {j.name: s for j, s in zip(joints, self.coords, strict=True)}

    # ----------------------------------------------------------------------------------- kinematics
    def kinematics(self, conf: Configuration) -> tuple[np.ndarray, np.ndarray]:
        """(R (..., n, 3, 3), r (..., n, 3)): every body's attitude and its CM relative to the system CM,
        orbit axes.  Complex-step safe."""
        lead = conf.root.shape[:-2]
        dtype = np.result_type(conf.root, conf.angles, conf.balls, float)
        R = np.zeros((*lead, self.n, 3, 3), dtype)
        r = np.zeros((*lead, self.n, 3), dtype)
        R[..., 0, :, :] = conf.root
        for j, i, k in self.walk:
            Q = j.relative(conf.angles, conf.balls)
            if i == j.first:
                R[..., k, :, :] = R[..., i, :, :] @ Q
                ci, ck = j.points
            else:
                R[..., k, :, :] = R[..., i, :, :] @ np.swapaxes(Q, -1, -2)
                ck, ci = j.points
            r[..., k, :] = r[..., i, :] + R[..., i, :, :] @ ci - R[..., k, :, :] @ ck
        cm = np.einsum("i,...ix->...x", self.masses, r) / self.masses.sum()
        return R, r - cm[..., None, :]

    def second_moment(self, conf: Configuration) -> np.ndarray:
        """J = ∫ ρ ρᵀ dm of the whole system about its CM, orbit axes (..., 3, 3)."""
        R, r = self.kinematics(conf)
        return (np.einsum("...ixa,iab,...iyb->...xy", R, self.second_moments, R)
                + np.einsum("i,...ix,...iy->...xy", self.masses, r, r))

    def gravity(self, conf: Configuration) -> np.ndarray:
        """U/ω0² = ½ (J22 − 3 J33) (module docstring), shape (...)."""
        J = self.second_moment(conf)
        return 0.5 * (J[..., 1, 1] - 3.0 * J[..., 2, 2])

    def springs(self, conf: Configuration) -> np.ndarray:
        """Spring energy / ω0² (...)."""
        out = np.zeros(conf.root.shape[:-2])
        for j in self.joints:
            if j.kind in ("hinge", "universal"):
                d = wrap(conf.angles[..., j.angles] - j.rest)
                out = out + 0.5 * (j.k * d * d).sum(axis=-1)
            elif j.kind == "ball" and j.k.any():
                phi = rotvec(j.C.T @ conf.balls[..., j.ball, :, :])
                out = out + 0.5 * (j.k * phi * phi).sum(axis=-1)
        return out

    def potential(self, conf: Configuration) -> np.ndarray:
        """V/ω0² = U/ω0² + springs/ω0²."""
        return self.gravity(conf) + self.springs(conf)

    # ---------------------------------------------------------------------------------- coordinates
    def moved(self, conf: Configuration, x: np.ndarray) -> Configuration:
        """The configuration at local coordinates x (..., dof) about ``conf``: root exp(ψ̃)·R_root (orbit
        axes), angles + θ, free rotations Q·exp(φ̃) (φ in the second body's axes).  Complex-step safe."""
        root = expm_so3(x[..., :3]) @ conf.root
        angles = conf.angles + np.zeros(x.shape[:-1] + (self.na,), x.dtype)
        balls = conf.balls + np.zeros(x.shape[:-1] + (self.nb, 3, 3), x.dtype)
        for j, s in zip(self.joints, self.coords, strict=True):
            if j.kind in ("hinge", "universal"):
                angles[..., j.angles] = angles[..., j.angles] + x[..., s]
            else:
                balls[..., j.ball, :, :] = balls[..., j.ball, :, :] @ expm_so3(x[..., s])
        return Configuration(root, angles, balls)

    def random(self, m: int, rng: np.random.Generator) -> Configuration:
        """m random configurations (uniform attitudes and angles)."""
        root = Rotation.random(m, random_state=rng).as_matrix()
        balls = Rotation.random(max(m * self.nb, 1), random_state=rng).as_matrix()[:m * self.nb]
        return Configuration(root, rng.uniform(-np.pi, np.pi, (m, self.na)), balls.reshape(m, self.nb, 3, 3))

    def at(self, root: np.ndarray, angles=(), balls=None) -> Configuration:
        """One configuration from a root attitude, joint angles (radians) and free rotations."""
        balls = np.zeros((0, 3, 3)) if balls is None else np.asarray(balls, float).reshape(self.nb, 3, 3)
        return Configuration(np.asarray(root, float), np.asarray(angles, float).reshape(self.na), balls)

    def from_attitudes(self, R: np.ndarray) -> tuple[Configuration, np.ndarray]:
        """The configuration with body attitudes R (..., n, 3, 3), and how far (max abs of the attitude
        matrices) the attitudes it reproduces are from R: zero when R respects every joint's
        constraint.  Hinge: θ from Q Cᵀ = Rot(h, θ); universal: θ1 turns C b into Q b about a, then
        θ2 from Cᵀ Rot(a, θ1)ᵀ Q = Rot(b, θ2); ball and free joints: Q itself."""
        lead = R.shape[:-3]
        angles = np.zeros((*lead, self.na))
        balls = np.zeros((*lead, self.nb, 3, 3))
        for j in self.joints:
            Q = np.swapaxes(R[..., j.first, :, :], -1, -2) @ R[..., j.second, :, :]
            if j.kind == "hinge":
                angles[..., j.angles.start] = _angle_about(j.axes[0], Q @ j.C.T)
            elif j.kind == "universal":
                a, b = j.axes
                Cb, Qb = j.C @ b, Q @ b
                t1 = np.arctan2(np.cross(Cb, Qb) @ a, Qb @ Cb)
                angles[..., j.angles.start] = t1
                angles[..., j.angles.start + 1] = _angle_about(b, j.C.T @ np.swapaxes(rot(a, t1), -1, -2) @ Q)
            else:
                balls[..., j.ball, :, :] = Q
        conf = Configuration(R[..., 0, :, :], angles, balls)
        return conf, np.abs(self.kinematics(conf)[0] - R).max(axis=(-3, -2, -1))

    def numeric_gradient(self, conf: Configuration, h: float = 1e-5) -> np.ndarray:
        """∇V in the local coordinates at ``conf`` (..., dof) by central differences of V."""
        E = np.eye(self.dof) * h
        lead = conf.root.shape[:-2]
        c = _expand(conf, len(lead), self.dof)
        return (self.potential(self.moved(c, E)) - self.potential(self.moved(c, -E))) / (2 * h)

    def gradient(self, conf: Configuration) -> np.ndarray:
        """∇V in the local coordinates at ``conf`` (..., dof), analytic.

        Coordinate a turns a set B of bodies by a small angle ε about the orbit-axes line u through p:
        δρ_k = ε u × (ρ_k − p), δG_k = ε (ũ G_k − G_k ũ) (G_k = R_k (½ tr I − I) R_kᵀ); the CM's shift
        changes J only at second order (ρ is measured from it).  Then δJ = ε (ũ Y − Yᵀ ũ) with
        Y = Σ_B m ρ ρᵀ + G − p (Σ_B m ρ)ᵀ, so ∂U/∂a = (u × Y x2)·x2 − 3 (u × Y x3)·x3."""
        R, r = self.kinematics(conf)
        lead = conf.root.shape[:-2]
        G = R @ self.second_moments @ np.swapaxes(R, -1, -2) + np.einsum("i,...ix,...iy->...ixy",
                                                                         self.masses, r, r)
        c = self.masses[:, None] * r
        below = self._beyond()  # joint -> bodies on the far side of the walk
        grad = np.zeros((*lead, self.dof))
        # the root coordinates turn everything about the CM (p = 0)
        Y = G.sum(axis=-3)
        for a in range(3):
            u = np.eye(3)[a]
            grad[..., a] = _dU(np.broadcast_to(u, (*lead, 3)), Y)
        for j, i, _k in self.walk:
            s = self.coords_of[j.name]
            p = r[..., i, :] + R[..., i, :, :] @ (j.points[0] if i == j.first else j.points[1])
            B = below[j.name]
            Y = G[..., B, :, :].sum(axis=-3) - p[..., :, None] * c[..., B, :].sum(axis=-2)[..., None, :]
            sign = 1.0 if i == j.first else -1.0  # the walk turns the first body's side when reversed
            Rf, Rs = R[..., j.first, :, :], R[..., j.second, :, :]
            if j.kind == "hinge":
                axes = [Rf @ j.axes[0]]
            elif j.kind == "universal":
                axes = [Rf @ j.axes[0], Rs @ j.axes[1]]
            else:
                axes = [Rs[..., :, b] for b in range(3)]
            for col, u in zip(range(s.start, s.stop), axes, strict=True):
                grad[..., col] = sign * _dU(u, Y)
        return grad + self.spring_gradient(conf)

    def spring_gradient(self, conf: Configuration) -> np.ndarray:
        """∂(springs)/∂ (local coordinates): k (θ − rest) on angles; for a built ball with φ = rotvec(CᵀQ),
        Jr⁻¹(φ)ᵀ (k φ) (Jr the right Jacobian of SO(3)), zero on the root."""
        out = np.zeros(conf.root.shape[:-2] + (self.dof,))
        for j, s in zip(self.joints, self.coords, strict=True):
            if j.kind in ("hinge", "universal"):
                out[..., s] = j.k * wrap(conf.angles[..., j.angles] - j.rest)
            elif j.kind == "ball" and j.k.any():
                phi = rotvec(j.C.T @ conf.balls[..., j.ball, :, :])
                out[..., s] = np.einsum("...ba,...b->...a", _right_jacobian_inverse(phi), j.k * phi)
        return out

    def _beyond(self) -> dict[str, list[int]]:
        """For every joint, the bodies on the far side of it from the root."""
        children: dict[int, list[int]] = {}
        for _j, i, k in self.walk:
            children.setdefault(i, []).append(k)

        def subtree(k):
            return [k] + [x for c in children.get(k, []) for x in subtree(c)]
        return {j.name: subtree(k) for j, _, k in self.walk}

    def hessian(self, conf: Configuration, h: float = 1e-6) -> np.ndarray:
        """The Hessian of V in the local coordinates at ``conf`` (..., dof, dof): central differences of
        the analytic gradient, symmetrised (at a critical point the chart's own curvature drops out)."""
        d = self.dof
        E = np.eye(d) * h
        lead = conf.root.shape[:-2]
        c = _expand(conf, len(lead), d)
        H = (self.gradient(self.moved(c, E)) - self.gradient(self.moved(c, -E))) / (2 * h)
        return 0.5 * (H + np.swapaxes(H, -1, -2))


def _dU(u: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """(u × Y x2)·x2 − 3 (u × Y x3)·x3 for u (..., 3), Y (..., 3, 3): ∂U along a turn about u."""
    y2, y3 = Y[..., :, 1], Y[..., :, 2]
    return (u[..., 2] * y2[..., 0] - u[..., 0] * y2[..., 2]) - 3 * (u[..., 0] * y3[..., 1] - u[..., 1] * y3[..., 0])


def _right_jacobian(phi: np.ndarray) -> np.ndarray:
    """Jr(φ) = E − (1 − cos θ)/θ² φ̃ + (θ − sin θ)/θ³ φ̃²: exp(φ + δ) ≈ exp(φ) exp((Jr δ)~)."""
    t = np.linalg.norm(phi, axis=-1)
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    a = np.where(small, 0.5 - t * t / 24, (1 - np.cos(ts)) / ts**2)
    b = np.where(small, 1 / 6 - t * t / 120, (ts - np.sin(ts)) / ts**3)
    P = skew(phi)
    return np.eye(3) - a[..., None, None] * P + b[..., None, None] * (P @ P)


def _right_jacobian_inverse(phi: np.ndarray) -> np.ndarray:
    """Jr⁻¹(φ) = E + ½ φ̃ + (1/θ² − (1 + cos θ)/(2 θ sin θ)) φ̃², θ = |φ| (< π): d rotvec(P exp(ε̃))/dε."""
    t = np.linalg.norm(phi, axis=-1)
    small = t < 1e-4
    ts = np.where(small, 1.0, t)
    coef = np.where(small, 1 / 12 + t * t / 720, 1 / ts**2 - (1 + np.cos(ts)) / (2 * ts * np.sin(ts)))
    P = skew(phi)
    return np.eye(3) + 0.5 * P + coef[..., None, None] * (P @ P)


def _expand(conf: Configuration, nlead: int, k: int) -> Configuration:
    """``conf`` with a new axis of length k after its leading axes (to broadcast against k directions)."""
    def ex(x, tail):
        return np.broadcast_to(np.expand_dims(x, nlead), x.shape[:nlead] + (k,) + x.shape[nlead:]) if tail else x
    return Configuration(ex(conf.root, 2), ex(conf.angles, 1), ex(conf.balls, 3))


# ------------------------------------------------------------------------------------------- search
@dataclass(frozen=True)
class Critical:
    """Distinct critical points of V: ``conf`` (k,) batched, relative gradient norms ``residual`` (k,)
    (|∇V| / the system's mass·length² scale) and the Hessian eigenvalues ``hessian`` (k, dof) in the
    local coordinates."""

    conf: Configuration
    residual: np.ndarray
    hessian: np.ndarray

    def __len__(self) -> int:
        return len(self.residual)

    @property
    def index(self) -> np.ndarray:
        """Negative Hessian eigenvalues per point (relative to the largest |eigenvalue|, 1e-7)."""
        tol = 1e-7 * np.abs(self.hessian).max(axis=1, keepdims=True)
        return (self.hessian < -tol).sum(axis=1)


def _key(mech: AsBuilt, conf: Configuration) -> np.ndarray:
    """A point of the configuration space as a vector: root matrix, (cos, sin) of angles, free Q's."""
    parts = [conf.root.reshape(len(conf), 9), np.cos(conf.angles), np.sin(conf.angles),
             conf.balls.reshape(len(conf), 9 * mech.nb)]
    return np.concatenate(parts, axis=1)


def physical_key(mech: AsBuilt, conf: Configuration) -> np.ndarray:
    """Every body's inertia tensor and CM in orbit axes (scaled), and every spring's strain (hinge and
    universal θ − rest, a built ball's φ): equal for configurations that are one and the same
    physically (dynamically equivalent bodies, the same loads) — the classes of an equilibrium list."""
    R, r = mech.kinematics(conf)
    J = R @ mech.inertias @ np.swapaxes(R, -1, -2) / np.linalg.eigvalsh(mech.inertias)[:, -1][:, None, None]
    parts = [J.reshape(len(conf), -1), r.reshape(len(conf), -1) / mech.length]
    for j in mech.joints:
        if j.kind in ("hinge", "universal"):
            parts.append(wrap(conf.angles[:, j.angles] - j.rest) * (j.k > 0))
        elif j.kind == "ball" and j.k.any():
            parts.append(rotvec(j.C.T @ conf.balls[:, j.ball]))
    return np.concatenate(parts, axis=1)


def distinct(keys: np.ndarray, tol: float = 1e-6) -> np.ndarray:
    """Indices of the first of each group of rows of ``keys`` within ``tol`` (max norm) of each other."""
    keep: list[int] = []
    for i, k in enumerate(keys):
        if not keep or np.abs(keys[keep] - k).max(axis=1).min() > tol:
            keep.append(i)
    return np.array(keep, int)


TURNS = np.array([np.eye(3), np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])])
ASSIGNMENTS = ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0))


def _concat(confs: list[Configuration]) -> Configuration:
    return Configuration(*(np.concatenate([getattr(c, a) for c in confs]) for a in ("root", "angles", "balls")))


def critical_points(mech: AsBuilt, starts: Configuration | int = 1000, *, seed: int = 0, iters: int = 60,
                    max_step: float = 0.5, tol: float = 1e-8, chunk: int = 256, reduced: int = 0) -> Critical:
    """Multi-start Newton on ∇V (module docstring) from ``starts`` (a batch, or a count of random ones)
    and, with ``reduced`` > 0, that many random joint-coordinate starts of the reduced search per
    assignment (:func:`_reduced_newton`); every point found is completed by its images under the 180°
    turns of the whole system about x1, x2, x3 (V is invariant under them).  Returns the distinct points
    where |∇V| < ``tol``·scale, with their residuals and Hessian eigenvalues."""
    rng = np.random.default_rng(seed)
    if isinstance(starts, int):
        starts = mech.random(starts, rng)
    starts = Configuration(*(np.array(getattr(starts, a), float) for a in ("root", "angles", "balls")))
    found = [_newton(mech, starts[s:s + chunk], iters, max_step) for s in range(0, len(starts), chunk)]
    if reduced and mech.dof > 3:
        for sigma in ASSIGNMENTS:
            joint_starts = mech.random(reduced, rng)
            for s in range(0, reduced, chunk):
                polished = _reduced_newton(mech, joint_starts[s:s + chunk], sigma, iters, max_step)
                found.append(_newton(mech, polished, 8, max_step))
    conf = _concat(found)
    conf = conf[np.flatnonzero(np.linalg.norm(mech.gradient(conf), axis=1) / mech.scale < tol)]
    conf = _newton(mech, conf, 4, max_step)  # polish
    conf = _concat([Configuration(T @ conf.root, conf.angles, conf.balls) for T in TURNS])
    conf = replace(conf, angles=wrap(conf.angles))
    conf = conf[distinct(_key(mech, conf))]
    res = np.linalg.norm(mech.gradient(conf), axis=1) / mech.scale
    hess = np.linalg.eigvalsh(mech.hessian(conf)) if len(conf) else np.zeros((0, mech.dof))
    return Critical(conf, res, hess)


def search(mech: AsBuilt, *, batch: int = 1000, quiet: int = 2, max_rounds: int = 40, seed: int = 0,
           progress=None) -> tuple[Critical, int, bool]:
    """:func:`critical_points` in rounds — each ``batch`` random starts plus ``batch`` starts with random
    joint coordinates and the root on the system's principal axes (``batch // 6`` per assignment) —
    until ``quiet`` rounds in a row add nothing.  Returns (the points, starts used, settled)."""
    rng = np.random.default_rng(seed)
    found, starts, calm = None, 0, 0
    for round_ in range(max_rounds):
        joints = mech.random(max(batch // 6, 1), rng)
        batch_starts = _concat([mech.random(batch, rng)] + [principal_root(mech, joints, s) for s in ASSIGNMENTS])
        starts += len(batch_starts)
        new = critical_points(mech, batch_starts)
        before = 0 if found is None else len(found)
        found = new if found is None else _merge(mech, found, new)
        calm = calm + 1 if len(found) == before else 0
        if progress:
            progress(f"oracle round {round_ + 1}: {len(found)} critical points ({starts} starts)")
        if calm >= quiet:
            return found, starts, True
    return found, starts, False


def _merge(mech: AsBuilt, a: Critical, b: Critical) -> Critical:
    conf = _concat([a.conf, b.conf])
    keep = distinct(_key(mech, conf))
    return Critical(conf[keep], np.concatenate([a.residual, b.residual])[keep],
                    np.concatenate([a.hessian, b.hessian])[keep])


def principal_root(mech: AsBuilt, conf: Configuration, sigma: tuple[int, int, int]) -> Configuration:
    """``conf`` with the root turned so that the system's principal axes lie along the orbit axes, the
    eigenvalues of its second moment (ascending, s0 ≤ s1 ≤ s2) on x1, x2, x3 in the order ``sigma``."""
    S = mech.second_moment(conf)
    S_root = np.swapaxes(conf.root, -1, -2) @ S @ conf.root
    _, W = np.linalg.eigh(S_root)
    R = np.swapaxes(W[..., :, list(sigma)], -1, -2)  # row a: the eigenvector put on x_a
    R[..., 0, :] *= np.sign(np.linalg.det(R))[..., None]
    return Configuration(R, conf.angles, conf.balls)


def _reduced_newton(mech: AsBuilt, conf: Configuration, sigma: tuple[int, int, int], iters: int,
                    max_step: float, h: float = 1e-6) -> Configuration:
    """Newton on the joint coordinates alone (SPEC §6): with the joint coordinates frozen the system is
    one rigid body, whose equilibria put its principal axes on the orbit axes (assignment ``sigma``);
    there ∂V/∂θ is the derivative of the reduced potential f_σ(θ) (Hellmann–Feynman), so its zeros with
    that root attitude are critical points of V.  Hessian by central differences of ∂V/∂θ."""
    d = mech.dof - 3
    E = np.zeros((d, mech.dof))
    E[:, 3:] = np.eye(d) * h
    conf = principal_root(mech, conf, sigma)
    for _ in range(iters):
        g = mech.gradient(conf)[:, 3:]
        c = _expand(conf, 1, d)
        plus = principal_root(mech, mech.moved(c, E), sigma)
        minus = principal_root(mech, mech.moved(c, -E), sigma)
        H = (mech.gradient(plus)[..., 3:] - mech.gradient(minus)[..., 3:]) / (2 * h)
        H = 0.5 * (H + np.swapaxes(H, -1, -2))
        step = np.nan_to_num(-(np.linalg.pinv(H) @ g[..., None])[..., 0])
        norm = np.linalg.norm(step, axis=1, keepdims=True)
        step = step * np.minimum(1.0, max_step / np.maximum(norm, 1e-300))
        x = np.zeros((len(step), mech.dof))
        x[:, 3:] = step
        conf = principal_root(mech, mech.moved(conf, x), sigma)
    return conf


def _newton(mech: AsBuilt, conf: Configuration, iters: int, max_step: float) -> Configuration:
    """Newton steps (clipped to ``max_step`` in norm) from each configuration; a start stops once its
    step is below 1e-12."""
    active = np.arange(len(conf))
    for _ in range(iters):
        if not len(active):
            break
        c = conf[active]
        g, H = mech.gradient(c), mech.hessian(c)
        try:
            step = -np.linalg.solve(H, g[..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = -np.stack([np.linalg.lstsq(Hk, gk, rcond=None)[0] for Hk, gk in zip(H, g, strict=True)])
        step = np.nan_to_num(step)
        norm = np.linalg.norm(step, axis=1, keepdims=True)
        step = step * np.minimum(1.0, max_step / np.maximum(norm, 1e-300))
        moved = mech.moved(c, step)
        conf.root[active], conf.angles[active], conf.balls[active] = moved.root, moved.angles, moved.balls
        active = active[norm[:, 0] > 1e-12]
    return conf


# ------------------------------------------------------------------------------------------- motion
class Motion:
    """Kane's equations of the mechanism (module docstring) in coordinates q about ``base``: the state
    y = (q, q̇), time in units of 1/ω0."""

    def __init__(self, mech: AsBuilt, base: Configuration, *, damping: bool = True):
        self.mech, self.base, self.d = mech, base, mech.dof
        self.k_c = np.zeros(self.d)
        if damping:
            for j, s in zip(mech.joints, mech.coords, strict=True):
                self.k_c[s] = j.c

    def bodies(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(R, r) of every body at coordinates q (..., d)."""
        return self.mech.kinematics(self.mech.moved(self.base, q))

    def _evaluate(self, q: np.ndarray, directions: np.ndarray):
        """(R, r) at q and the velocities (ṙ, ω) (orbit frame, orbit axes) along each row of
        ``directions`` (m, d) at the base points ``q`` (m, d): one complex-step batch."""
        Rc, rc = self.bodies(q + 1j * CS * directions)
        R = Rc.real
        W = (Rc.imag / CS) @ np.swapaxes(R, -1, -2)
        return R, rc.real, rc.imag / CS, np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1)

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """The relative kinetic energy's matrix M(q): T_rel = ½ q̇ᵀ M q̇."""
        R, _, v, w = self._evaluate(np.broadcast_to(q, (self.d, self.d)), np.eye(self.d))
        return self._mass(R[0], np.moveaxis(v, 0, -1), np.moveaxis(w, 0, -1))

    def _mass(self, R, Jv, Jw) -> np.ndarray:
        J = R @ self.mech.inertias @ np.swapaxes(R, -1, -2)
        M = np.einsum("i,ixa,ixb->ab", self.mech.masses, Jv, Jv) + np.einsum("ixa,ixy,iyb->ab", Jw, J, Jw)
        return 0.5 * (M + M.T)

    def spring_force(self, q: np.ndarray) -> np.ndarray:
        """−∂(springs)/∂q: the local-coordinate gradient, pulled back through Q = Q0 exp(q̃) for the free
        rotations (∂/∂q = Jr(q)ᵀ ∂/∂ε, Jr the right Jacobian of SO(3))."""
        g = self.mech.spring_gradient(self.mech.moved(self.base, q))
        for j, s in zip(self.mech.joints, self.mech.coords, strict=True):
            if j.kind == "ball":
                g[s] = _right_jacobian(q[s]).T @ g[s]
        return -g

    def accelerations(self, q: np.ndarray, qdot: np.ndarray) -> np.ndarray:
        """q̈ from Kane's equations: Σ_i Jv_iᵀ (F_i − m_i a_i) + Jw_iᵀ (τ_i − J_i ẇ_i − w_i × J_i w_i) +
        spring and damper forces = 0, a_i and ẇ_i the inertial accelerations (orbit components)."""
        m, d = self.mech.masses, self.d
        speed = float(np.linalg.norm(qdot))
        h = 1e-5 / speed if speed > 0 else 0.0  # J̇ q̇ by central differences along q̇
        base = np.concatenate([np.broadcast_to(q, (d + 1, d)), [q + h * qdot, q - h * qdot]])
        dirs = np.concatenate([np.eye(d), np.broadcast_to(qdot, (3, d))])
        R, r, v, w = self._evaluate(base, dirs)
        R, r = R[0], r[0]
        Jv, Jw = np.moveaxis(v[:d], 0, -1), np.moveaxis(w[:d], 0, -1)
        M = self._mass(R, Jv, Jw)
        if h:
            av, aw = (v[d + 1] - v[d + 2]) / (2 * h), (w[d + 1] - w[d + 2]) / (2 * h)
        else:
            av, aw = np.zeros_like(r), np.zeros_like(r)
        v, w = v[d], w[d]
        acc = av + 2 * np.cross(OMEGA, v) + np.cross(OMEGA, np.cross(OMEGA, r))  # inertial, orbit axes
        force = m[:, None] * (3 * (r @ X3)[:, None] * X3 - r - acc)
        J = R @ self.mech.inertias @ np.swapaxes(R, -1, -2)
        wi = w + OMEGA  # inertial angular velocity
        torque = (3 * np.cross(X3, J @ X3) - np.einsum("ixy,iy->ix", J, aw + np.cross(OMEGA, w))
                  - np.cross(wi, np.einsum("ixy,iy->ix", J, wi)))
        f = (np.einsum("ixa,ix->a", Jv, force) + np.einsum("ixa,ix->a", Jw, torque)
             + self.spring_force(q) - self.k_c * qdot)
        return np.linalg.solve(M, f)

    def rhs(self, t: float, y: np.ndarray) -> np.ndarray:
        q, qdot = y[:self.d], y[self.d:]
        return np.concatenate([qdot, self.accelerations(q, qdot)])


def jacobi(motion: Motion, y: np.ndarray) -> float:
    """The Jacobi integral T_rel + U + springs (divided by ω0²) at the state y = (q, q̇); conserved
    without dampers."""
    q, qdot = y[:motion.d], y[motion.d:]
    M = motion.mass_matrix(q)
    return float(0.5 * qdot @ M @ qdot + motion.mech.potential(motion.mech.moved(motion.base, q)))


@dataclass(frozen=True)
class Trajectory:
    t: np.ndarray  # sample times (1/ω0)
    deviation: np.ndarray  # distance from the start configuration at each sample (see :func:`simulate`)
    jacobi: np.ndarray  # the Jacobi integral at each sample
    y: np.ndarray  # states (samples, 2 dof)
    escaped: bool  # stopped early: the deviation exceeded the limit


def simulate(mech: AsBuilt, equilibrium: Configuration, *, orbits: float = 3.0, size: float = 1e-5,
             seed: int = 0, limit: float = 1e-2, damping: bool = True, y0: np.ndarray | None = None,
             samples: int = 200) -> Trajectory:
    """Integrate from ``equilibrium`` disturbed by random coordinates and rates of size ``size`` (or
    from the state ``y0``) for ``orbits`` orbits (DOP853, rtol 1e-10, atol 1e-12); stops early when the
    deviation exceeds ``limit``.  Deviation: the largest change of a body's attitude matrix or of its CM
    position (relative to the system's length), orbit axes."""
    motion = Motion(mech, equilibrium, damping=damping)
    if y0 is None:
        rng = np.random.default_rng(seed)
        y0 = rng.normal(size=2 * mech.dof) * size
    R0, r0 = motion.bodies(np.zeros(mech.dof))

    def deviation(y):
        R, r = motion.bodies(y[:mech.dof])
        return max(float(np.abs(R - R0).max()), float(np.abs(r - r0).max()) / mech.length)

    def escape(t, y):
        return deviation(y) - limit

    escape.terminal = True
    sol = solve_ivp(motion.rhs, (0, 2 * np.pi * orbits), y0, method="DOP853", rtol=1e-10, atol=1e-12,
                    events=escape, dense_output=True)
    t = np.linspace(0, sol.t[-1], samples)
    ys = sol.sol(t).T
    return Trajectory(t, np.array([deviation(y) for y in ys]), np.array([jacobi(motion, y) for y in ys]), ys,
                      sol.status == 1)
