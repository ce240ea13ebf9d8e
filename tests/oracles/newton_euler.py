"""Nonlinear motion of a tree of rigid bodies in a circular orbit (test oracle, not production code).

Newton–Euler equations in inertial axes with their origin at the system's CM (which follows the orbit):
for each body, m a = F_tidal + joint forces, I ẇ + w × I w = τ_tidal + joint torques (body axes), with
the linearised tidal field F = m ω0² (3 (r·ĉ) ĉ − r), τ = 3 ω0² ĉ × I ĉ, ĉ(t) the local vertical turning
at ω0 about the orbit normal.  Ball joints keep their points together: the joint forces are solved
from the acceleration-level constraints each step (Baumgarte-stabilised); hinges add two constraint
torques (the relative rotation stays about the hinge axis) and the hinge's torsional spring and damper.
Nothing of (2.3-1), (4.1-4) or the α, β, γ of the production code.  Time in units of 1/ω0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from .lagrangian import skew, small_rotation, tree_positions

BAUMGARTE = 2.0  # rate (ω0) at which constraint drift is pulled back


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices of quaternions (n, 4), scalar first (normalised here)."""
    q = q / np.sqrt((q * q).sum(axis=-1))[:, None]
    w, x, y, z = q.T
    A = np.empty((len(q), 3, 3))
    A[:, 0, 0], A[:, 0, 1], A[:, 0, 2] = 1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)
    A[:, 1, 0], A[:, 1, 1], A[:, 1, 2] = 2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)
    A[:, 2, 0], A[:, 2, 1], A[:, 2, 2] = 2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)
    return A


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b for (m, 3) arrays (np.cross is slow for small arrays)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def matrix_to_quat(A: np.ndarray) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(A).as_quat()
    return np.array([w, x, y, z])


def orbit_turn(t: float) -> np.ndarray:
    """C(t): orbit axes -> inertial axes, the orbit frame turning at ω0 = 1 about x2."""
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


@dataclass(frozen=True)
class Hinge:
    """Joint ``joint`` is a hinge about ``axis`` (first body's axes) with spring k and damper c (units
    of ω0²·mass·length², ω0·mass·length²), relaxed at the start attitude ``R0``."""

    joint: int
    axis: np.ndarray
    k: float = 0.0
    c: float = 0.0


class Chain:
    """The equations of motion of ``system`` (ball joints unless listed in ``hinges``)."""

    def __init__(self, system, hinges: tuple[Hinge, ...] = (), R0: np.ndarray | None = None):
        self.s = system
        self.n = system.n
        self.joints = [(j.bodies[0], j.bodies[1], np.asarray(j.points[0], float), np.asarray(j.points[1], float))
                       for j in system.joints]
        self.hinges = hinges
        self.rest = {h.joint: R0[self.joints[h.joint][0]].T @ R0[self.joints[h.joint][1]] for h in hinges}

    def unpack(self, y):
        n = self.n
        r, v = y[:3 * n].reshape(n, 3), y[3 * n:6 * n].reshape(n, 3)
        q, w = y[6 * n:10 * n].reshape(n, 4), y[10 * n:13 * n].reshape(n, 3)
        return r, v, q, w

    def _layout(self) -> None:
        """The constant parts of the linear system for (a, ẇ, λ, μ) and the index grids of the rest."""
        s, n = self.s, self.n
        nj, nh = len(self.joints), 2 * len(self.hinges)
        self.size = size = 6 * n + 3 * nj + nh
        K = np.zeros((size, size))
        for i in range(n):
            K[3 * i:3 * i + 3, 3 * i:3 * i + 3] = s.masses[i] * np.eye(3)
            K[3 * n + 3 * i:3 * n + 3 * i + 3, 3 * n + 3 * i:3 * n + 3 * i + 3] = s.inertias[i]
        three = np.arange(3)
        self.first = np.array([j[0] for j in self.joints], int)
        self.second = np.array([j[1] for j in self.joints], int)
        self.ci = np.array([j[2] for j in self.joints]).reshape(nj, 3)
        self.ck = np.array([j[3] for j in self.joints]).reshape(nj, 3)
        self.Ci, self.Ck = skew(self.ci), skew(self.ck)
        lam = 6 * n + 3 * np.arange(nj)[:, None] + three  # (nj, 3) λ columns = constraint rows
        for j in range(nj):  # λ on body i, −λ on body k (Newton); constraint rows a_i − a_k
            i, k = self.first[j], self.second[j]
            K[3 * i:3 * i + 3, lam[j]] -= np.eye(3)
            K[3 * k:3 * k + 3, lam[j]] += np.eye(3)
            K[lam[j], 3 * i:3 * i + 3] = np.eye(3)
            K[lam[j], 3 * k:3 * k + 3] = -np.eye(3)
        self.K0 = K
        self.lam = lam
        self.eul_i = 3 * n + 3 * self.first[:, None] + three
        self.eul_k = 3 * n + 3 * self.second[:, None] + three

    def rhs(self, t, y):
        s, n = self.s, self.n
        if not hasattr(self, "K0"):
            self._layout()
        r, v, q, w = self.unpack(y)
        A = quat_to_matrix(q)
        c3 = np.array([np.sin(t), 0.0, np.cos(t)])  # orbit_turn(t) x3
        I = s.inertias
        K = self.K0.copy()
        b = np.zeros(self.size)
        b[:3 * n] = (s.masses[:, None] * (3 * (r @ c3)[:, None] * c3 - r)).ravel()
        cb = np.einsum("iab,a->ib", A, c3)  # local vertical, body axes
        Iw = np.einsum("iab,ib->ia", I, w)
        b[3 * n:6 * n] = (3 * cross(cb, np.einsum("iab,ib->ia", I, cb)) - cross(w, Iw)).ravel()
        if len(self.joints):
            i, k = self.first, self.second
            Bi = self.Ci @ np.swapaxes(A[i], -1, -2)  # c̃_i A_iᵀ: torque on i (body axes) per unit λ
            Bk = self.Ck @ np.swapaxes(A[k], -1, -2)
            lam, ei, ek = self.lam, self.eul_i, self.eul_k
            K[ei[:, :, None], lam[:, None, :]] -= Bi
            K[ek[:, :, None], lam[:, None, :]] += Bk
            K[lam[:, :, None], ei[:, None, :]] = np.swapaxes(Bi, -1, -2)  # −A_i c̃_i
            K[lam[:, :, None], ek[:, None, :]] = -np.swapaxes(Bk, -1, -2)
            wi, wk = w[i], w[k]
            g = r[i] + np.einsum("jab,jb->ja", A[i], self.ci) - r[k] - np.einsum("jab,jb->ja", A[k], self.ck)
            gdot = (v[i] + np.einsum("jab,jb->ja", A[i], cross(wi, self.ci))
                    - v[k] - np.einsum("jab,jb->ja", A[k], cross(wk, self.ck)))
            acc = (-np.einsum("jab,jb->ja", A[i], cross(wi, cross(wi, self.ci)))
                   + np.einsum("jab,jb->ja", A[k], cross(wk, cross(wk, self.ck))))
            b[lam.ravel()] = (acc - 2 * BAUMGARTE * gdot - BAUMGARTE**2 * g).ravel()
        row = 6 * n + 3 * len(self.joints)
        for h in self.hinges:  # constraint torques μ_l g_l on k, −μ_l g_l on i; g_l ⊥ the hinge axis
            i, k = self.joints[h.joint][:2]
            f_b = h.axis / np.linalg.norm(h.axis)
            basis = np.linalg.svd(f_b[None])[2]  # rows: f_b, then two unit vectors ⊥ f_b (body i axes)
            f = A[i] @ f_b
            wi, wk = A[i] @ w[i], A[k] @ w[k]  # inertial angular velocities
            rel = A[i].T @ A[k] @ self.rest[h.joint].T  # relative turn since rest, body-i axes
            err = 0.5 * np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
            theta = float(f_b @ err)
            spring = -h.k * theta - h.c * float(f @ (wk - wi))
            b[3 * n + 3 * k:3 * n + 3 * k + 3] += A[k].T @ (spring * f)
            b[3 * n + 3 * i:3 * n + 3 * i + 3] -= A[i].T @ (spring * f)
            for gl_b in basis[1:]:
                gl = A[i] @ gl_b
                K[3 * n + 3 * k:3 * n + 3 * k + 3, row] -= A[k].T @ gl
                K[3 * n + 3 * i:3 * n + 3 * i + 3, row] += A[i].T @ gl
                # d/dt[(w_k − w_i)·g] = (A_k ẇ_k − A_i ẇ_i)·g + (w_k − w_i)·(w_i × g) = 0 (inertial)
                K[row, 3 * n + 3 * k:3 * n + 3 * k + 3] = gl @ A[k]
                K[row, 3 * n + 3 * i:3 * n + 3 * i + 3] = -(gl @ A[i])
                e, edot = float(gl_b @ err), float(gl @ (wk - wi))
                b[row] = -(wk - wi) @ np.cross(wi, gl) - 2 * BAUMGARTE * edot - BAUMGARTE**2 * e
                row += 1
        x = np.linalg.solve(K, b)
        qv = q[:, 1:]
        qdot = 0.5 * np.concatenate([-(qv * w).sum(axis=1)[:, None], q[:, :1] * w + cross(qv, w)], axis=1)
        return np.concatenate([v.ravel(), x[:3 * n], qdot.ravel(), x[3 * n:6 * n]])

    def start(self, R0: np.ndarray, phi: np.ndarray, domega: np.ndarray) -> np.ndarray:
        """State at t = 0: attitudes exp(φ̃_i) R_i*, inertial angular velocities ω0 x2 + δω_i, positions and
        velocities from the joints (system CM at rest at the origin)."""
        A = small_rotation(phi) @ R0
        r = tree_positions(self.s, A)
        om = np.array([0, 1.0, 0]) + domega
        v = np.zeros((self.n, 3))
        done, stack = {0}, [0]
        while stack:
            i = stack.pop()
            for a in self.s.joints_of[i]:
                joint = self.s.joints[a]
                k = joint.other(i)
                if k in done:
                    continue
                v[k] = v[i] + np.cross(om[i], A[i] @ joint.point_on(i)) - np.cross(om[k], A[k] @ joint.point_on(k))
                done.add(k)
                stack.append(k)
        v -= (self.s.masses[:, None] * v).sum(axis=0) / self.s.masses.sum()  # the system CM at rest
        w = np.einsum("iba,ib->ia", A, om)
        q = np.array([matrix_to_quat(Ai) for Ai in A])
        return np.concatenate([r.ravel(), v.ravel(), q.ravel(), w.ravel()])

    def deviation(self, t: float, y: np.ndarray, R0: np.ndarray, r0: np.ndarray) -> float:
        """Distance from the equilibrium, blind to free spins: CM positions (relative to the system's
        length scale) and inertia tensors (relative to their largest moment), in orbit axes."""
        r, _, q, _ = self.unpack(y)
        C = orbit_turn(t)
        A = C.T @ quat_to_matrix(q)
        J = A @ self.s.inertias @ np.swapaxes(A, -1, -2)
        J0 = R0 @ self.s.inertias @ np.swapaxes(R0, -1, -2)
        scale = np.linalg.eigvalsh(self.s.inertias)[:, -1]
        dJ = np.abs(J - J0).max(axis=(1, 2)) / scale
        dr = np.linalg.norm(r @ C - r0, axis=1) / self.s.length_scale
        return float(max(dJ.max(), dr.max()))


def simulate(system, R0: np.ndarray, *, orbits: float, size: float = 1e-6, seed: int = 0, limit: float = 1e-2,
             hinges: tuple[Hinge, ...] = (), samples: int = 400) -> tuple[np.ndarray, np.ndarray]:
    """Deviation from the equilibrium R0 (orbit axes) over ``orbits`` orbits after a random disturbance of
    attitudes and angular velocities of size ``size``; stops early once it exceeds ``limit``.  Returns
    (t, deviation) at ``samples`` times (fewer when stopped)."""
    rng = np.random.default_rng(seed)
    chain = Chain(system, hinges, R0)
    n = system.n
    phi = np.zeros((n, 3)) if size == 0 else rng.normal(size=(n, 3)) * size
    if hinges:  # disturb only along allowed motions: rotate the bodies beyond each hinge about its axis
        phi = np.tile(rng.normal(size=3) * size, (n, 1))
        for h in hinges:
            k = system.joints[h.joint].bodies[1]
            phi[k] += R0[system.joints[h.joint].bodies[0]] @ h.axis * rng.normal() * size
    domega = phi * 0.7 + (np.zeros((n, 3)) if hinges or size == 0 else rng.normal(size=(n, 3)) * size)
    y0 = chain.start(R0, phi, domega)
    r0 = tree_positions(system, R0)

    def escape(t, y):
        return chain.deviation(t, y, R0, r0) - limit

    escape.terminal = True
    t_end = 2 * np.pi * orbits
    sol = solve_ivp(chain.rhs, (0, t_end), y0, method="DOP853", rtol=1e-10, atol=1e-12, events=escape,
                    dense_output=True)
    t = np.linspace(0, sol.t[-1], samples)
    return t, np.array([chain.deviation(tk, sol.sol(tk), R0, r0) for tk in t])
