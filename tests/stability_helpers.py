"""Shared helpers for the stability tests (a helper module, no tests: it is not collected): random
systems, Newton on the verifier, independent finite-difference forms of α, β, γ, planar equilibria by
Newton."""

from __future__ import annotations

import numpy as np
from oracles.potential import effective_potential, positions_by_tree_walk
from scipy.linalg import expm, expm_frechet
from scipy.optimize import least_squares

from nbody_eq.config import parse_config
from nbody_eq.equilibria.residual import is_equilibrium, torques
from nbody_eq.model import System


def hat(v):
    return np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def random_system(rng, n: int) -> System:
    """A random chain/tree of n bodies with general (non-diagonal) inertia and generic joint points."""
    bodies = []
    for i in range(n):
        moments = rng.uniform(1.0, 3.0, size=3)
        moments = np.sort(moments)
        moments[2] = min(moments[2], moments[0] + moments[1] - 0.05)
        Q = random_rotation(rng)
        inertia = Q @ np.diag(moments) @ Q.T
        bodies.append({"name": f"b{i}", "mass": float(rng.uniform(0.5, 2.0)), "inertia": inertia.tolist()})
    joints = []
    for k in range(1, n):
        parent = int(rng.integers(0, k))
        joints.append({"name": f"j{k}", "bodies": [f"b{parent}", f"b{k}"],
                       "points": [rng.uniform(-1.5, 1.5, 3).tolist(), rng.uniform(-1.5, 1.5, 3).tolist()]})
    return System.from_config(parse_config({"name": "random", "bodies": bodies, "joints": joints}))


def perturbed(R0, phi):
    """R_i = exp(φ̃_i) R0_i, φ of shape (3n,)."""
    phi = np.asarray(phi).reshape(-1, 3)
    return np.array([expm(hat(p)) @ R for p, R in zip(phi, R0, strict=True)])


def newton_equilibrium(system, R0, tol=1e-13):
    """Least squares + Newton on the verifier's residual from the start R0 (rotations about body axes)."""
    n = system.n

    def attitude(psi):
        return np.array([R @ expm(hat(p)) for R, p in zip(R0, psi.reshape(n, 3), strict=True)])

    def res(psi):
        return torques(system, attitude(psi)).ravel()

    sol = least_squares(res, np.zeros(3 * n), xtol=1e-15, ftol=1e-15, gtol=1e-15)
    R = attitude(sol.x)
    for _ in range(5):  # polish
        R0 = R
        f = torques(system, R).ravel()
        h = 1e-7
        Jac = np.column_stack([(torques(system, np.array([Rk @ expm(hat(e)) for Rk, e in
                                                           zip(R, (h * np.eye(3 * n)[c]).reshape(n, 3),
                                                               strict=True)])).ravel() - f) / h
                               for c in range(3 * n)])
        step = np.linalg.lstsq(Jac, -f, rcond=None)[0]
        R = np.array([Rk @ expm(hat(p)) for Rk, p in zip(R0, step.reshape(n, 3), strict=True)])
    return R if is_equilibrium(system, R, tol=1e-10) else None


def is_three_dimensional(system, R, tol=1e-3):
    """Not in any of the families: the CMs and joint points neither span only a line nor lie in a plane
    normal to an orbit axis (two bodies always have their three points in *some* plane)."""
    pos = positions_by_tree_walk(system, R)
    pts = [pos[i] + R[i] @ c for i in range(system.n) for c in system.points_of[i]]
    pts = np.array(pts) - np.mean(pts, axis=0)
    _, s, vt = np.linalg.svd(pts)
    if s[-1] > tol * s[0]:
        return True
    return s[1] > tol * s[0] and np.abs(vt[-1]).max() < 1 - tol


def fd_gamma(system, R, h=1e-4):
    n3 = 3 * system.n
    f = lambda phi: float(effective_potential(system, perturbed(R, phi)))  # noqa: E731
    H = np.zeros((n3, n3))
    E = np.eye(n3) * h
    for a in range(n3):
        for b in range(a, n3):
            H[a, b] = H[b, a] = (f(E[a] + E[b]) - f(E[a] - E[b]) - f(-E[a] + E[b])
                                 + f(-E[a] - E[b])) / (4 * h * h)
    return H


def _velocities(system, R0, phi, phidot):
    """Orbit-axes angular velocities and CM velocities (relative to the rotating frame) of each body."""
    phi = np.asarray(phi).reshape(-1, 3)
    phidot = np.asarray(phidot).reshape(-1, 3)
    Rdot, omega = [], []
    for p, pd, R in zip(phi, phidot, R0, strict=True):
        ex, dex = expm_frechet(hat(p), hat(pd))
        Rdot.append(dex @ R)
        W = dex @ ex.T
        omega.append(np.array([W[2, 1], W[0, 2], W[1, 0]]))
    Rdot = np.array(Rdot)
    return np.array(omega), positions_by_tree_walk(system, Rdot), Rdot


def fd_alpha(system, R):
    """Mass matrix from the kinetic energy of the relative motion (exactly quadratic in φ̇)."""
    n3 = 3 * system.n
    cols = []
    J = np.einsum("kab,kbc,kdc->kad", R, system.inertias, R)
    for a in range(n3):
        om, v, _ = _velocities(system, R, np.zeros(n3), np.eye(n3)[a])
        cols.append((om, v))
    alpha = np.zeros((n3, n3))
    for a in range(n3):
        for b in range(n3):
            oa, va = cols[a]
            ob, vb = cols[b]
            alpha[a, b] = np.einsum("ka,kab,kb->", oa, J, ob) + np.einsum("k,ka,ka->", system.masses, va, vb)
    return alpha


def gyro_form(system, R0, phi):
    """g(φ): the coefficients of φ̇ in x2 · H_rel (angular momentum of the relative motion about the CM)."""
    n3 = 3 * system.n
    Rphi = perturbed(R0, phi)
    J = np.einsum("kab,kbc,kdc->kad", Rphi, system.inertias, Rphi)
    r = positions_by_tree_walk(system, Rphi)
    g = np.zeros(n3)
    for b in range(n3):
        om, v, _ = _velocities(system, R0, phi, np.eye(n3)[b])
        H = np.einsum("kab,kb->a", J, om) + np.einsum("k,ka->a", system.masses, np.cross(r, v))
        g[b] = H[1]
    return g


def fd_beta(system, R, h=1e-5):
    n3 = 3 * system.n
    E = np.eye(n3) * h
    Jac = np.column_stack([(gyro_form(system, R, E[c]) - gyro_form(system, R, -E[c])) / (2 * h)
                           for c in range(n3)])
    return Jac - Jac.T


def random_equilibria(rng, n, count, three_d=True, tries=60):
    out = []
    for _ in range(tries):
        system = random_system(rng, n)
        R0 = np.array([random_rotation(rng) for _ in range(n)])
        R = newton_equilibrium(system, R0)
        if R is None or (three_d and not is_three_dimensional(system, R)):
            continue
        out.append((system, R))
        if len(out) == count:
            break
    return out


# ------------------------------------------------------------------------------------------- planar
PLANE_BASE = {  # body axes -> orbit axes with e3 along the plane normal (e1 at angle 0)
    "x1x2": np.eye(3),
    "x1x3": np.array([[1.0, 0, 0], [0, 0, 1], [0, -1, 0]]),  # e1 -> x1, e2 -> -x3, e3 -> x2
    "x2x3": np.array([[0, 0, 1.0], [1, 0, 0], [0, 1, 0]]),  # e1 -> x2, e2 -> x3, e3 -> x1
}


def planar_rotations(plane, angles):
    """R_i = R_base Rot_e3(φ_i): the bodies' e3 along the plane normal, φ_i from e1 about e3; ``angles``
    (..., n) gives rotations (..., n, 3, 3)."""
    a = np.asarray(angles, dtype=float)
    c, s = np.cos(a), np.sin(a)
    rot = np.zeros(a.shape + (3, 3))
    rot[..., 0, 0], rot[..., 0, 1], rot[..., 1, 0], rot[..., 1, 1], rot[..., 2, 2] = c, -s, s, c, 1.0
    return PLANE_BASE[plane] @ rot


def planar_equilibria(system, plane, grid=24):
    """All planar equilibria in ``plane`` (both bodies' e3 along the normal) by Newton from a grid of
    starts (every start at once: a forward-difference Jacobian, steps clipped to 0.3 rad)."""
    n = system.n

    def f(ang):  # (N, n) -> (N, n): the torque about the plane normal on each body
        return torques(system, planar_rotations(plane, ang))[..., 2]

    starts = np.linspace(0, 2 * np.pi, grid, endpoint=False)
    x = np.array(np.meshgrid(*([starts] * n))).reshape(n, -1).T.copy()
    active = np.ones(len(x), bool)
    h = 1e-7
    for _ in range(60):
        xa = x[active]
        if not len(xa):
            break
        r = f(xa)
        jac = np.stack([(f(xa + h * np.eye(n)[c]) - r) / h for c in range(n)], axis=-1)
        ok = np.abs(np.linalg.det(jac)) > 0
        step = np.zeros_like(xa)
        step[ok] = np.clip(np.linalg.solve(jac[ok], -r[ok][..., None])[..., 0], -0.3, 0.3)
        xa = xa + step
        x[active] = xa
        idx = np.flatnonzero(active)
        active[idx[~ok | (np.abs(step).max(axis=1) < 1e-13)]] = False
    keep = is_equilibrium(system, planar_rotations(plane, x), tol=1e-11)
    found = []
    for y in np.mod(x[keep], 2 * np.pi):
        if not any(np.abs(np.angle(np.exp(1j * (y - z)))).max() < 1e-6 for z in found):
            found.append(y)
    return [planar_rotations(plane, y) for y in found]
