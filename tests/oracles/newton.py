"""Multi-start Newton search for the critical points of the effective potential on SO(3)ⁿ — a test
oracle independent of (2.3-1), of A and of the homotopy: it only evaluates U/ω0² of
:mod:`oracles.potential` (tree walk, no barycentres), by finite differences.

From every start R (random attitudes) it runs Newton on f(ψ) = U(R_1 exp(ψ̃_1), ..., R_n exp(ψ̃_n))
in the chart at the current point (gradient and Hessian by central differences, the step clipped
per body), re-centring after each step.  Newton converges to maxima, minima and saddles alike, so it
samples every kind of equilibrium."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from nbody_eq.model import System
from oracles.potential import effective_potential

__all__ = ["newton_critical_points"]


def _exp(psi: np.ndarray) -> np.ndarray:
    """exp(ψ̃) for ψ (..., 3)."""
    shape = psi.shape[:-1]
    return Rotation.from_rotvec(psi.reshape(-1, 3)).as_matrix().reshape(*shape, 3, 3)


def _moved(R: np.ndarray, psi: np.ndarray) -> np.ndarray:
    """R_i exp(ψ̃_i) for R (m, n, 3, 3), ψ (m, 3n)."""
    m, n = R.shape[:2]
    return R @ _exp(psi.reshape(m, n, 3))


def newton_critical_points(system: System, starts: np.ndarray, *, iters: int = 60, h_grad: float = 1e-5,
                           h_hess: float = 1e-4, max_step: float = 0.5,
                           tol: float = 1e-8) -> tuple[np.ndarray, np.ndarray]:
    """Run Newton from every start (m, n, 3, 3); returns (rotations (k, n, 3, 3), relative gradient
    norms (k,)) of the runs that converged: |∇U| below ``tol`` times the scale of U's terms."""
    R = np.array(starts, dtype=float)
    m, n = R.shape[:2]
    d = 3 * n
    E = np.eye(d)
    scale = float(np.max(np.abs(system.A)))  # mass x length^2: the size of U's terms

    def f(psi):  # psi (m, k, d) -> (m, k)
        k = psi.shape[1]
        Rk = np.repeat(R[:, None], k, axis=1).reshape(m * k, n, 3, 3)
        return effective_potential(system, _moved(Rk, psi.reshape(m * k, d))).reshape(m, k)

    def gradient(h):
        plus = f(np.broadcast_to(h * E, (m, d, d)).copy())
        minus = f(np.broadcast_to(-h * E, (m, d, d)).copy())
        return (plus - minus) / (2 * h)

    for _ in range(iters):
        g = gradient(h_grad)
        a, b = np.triu_indices(d)
        dirs = np.stack([E[a] + E[b], E[a] - E[b], -E[a] + E[b], -E[a] - E[b]])  # (4, p, d)
        vals = f(h_hess * dirs.reshape(-1, d)[None].repeat(m, 0)).reshape(m, 4, -1)
        hab = (vals[:, 0] - vals[:, 1] - vals[:, 2] + vals[:, 3]) / (4 * h_hess**2)
        H = np.zeros((m, d, d))
        H[:, a, b] = hab
        H[:, b, a] = hab
        try:
            step = -np.linalg.solve(H, g[..., None])[..., 0]
        except np.linalg.LinAlgError:
            step = -np.stack([np.linalg.lstsq(Hk, gk, rcond=None)[0] for Hk, gk in zip(H, g, strict=True)])
        per_body = np.linalg.norm(step.reshape(m, n, 3), axis=2)
        clip = np.minimum(1.0, max_step / np.maximum(per_body, 1e-300))
        step = (step.reshape(m, n, 3) * clip[..., None]).reshape(m, d)
        R = _moved(R, np.nan_to_num(step))
    g = gradient(h_grad)
    rel = np.linalg.norm(g, axis=1) / scale
    ok = rel < tol
    return R[ok], rel[ok]
