"""The planar equilibrium systems as homotopy targets: x^T P_i x = 0, c_i^2 + s_i^2 = 1 (i = 1..n) on
the unknowns x = (c_1, s_1, ..., c_n, s_n), as forms of :class:`~nbody_eq.homotopy.system.QuadricSystem`
with their sign symmetry x -> −x, solved by :func:`~nbody_eq.homotopy.solver.solve_quadric_system`; and
the random members of the family the tests and benchmarks use.  (The planar family itself, its branches
and the exact special class, is :mod:`nbody_eq.equilibria.planar`.)"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nbody_eq.homotopy.alpha import AlphaResult
from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.options import TINY, SolveOptions
from nbody_eq.homotopy.solver import Progress, solve_quadric_system
from nbody_eq.homotopy.system import QuadricSystem, SignSymmetry

__all__ = [
    "PlanarSolveResult", "block_system", "planar_residuals", "planar_system", "random_planar_system",
    "solve_planar_system",
]


@dataclass
class PlanarSolveResult:
    """All isolated solutions of one planar system (:func:`solve_planar_system`)."""

    n: int
    real_solutions: np.ndarray  # (k, 2n) float, both members of every +- pair
    complex_solutions: np.ndarray  # (m, 2n) complex: finite regular non-real solutions (both signs)
    singular_real: np.ndarray  # (p, 2n) float: real points on singular components (continua)
    singular_solutions: np.ndarray  # (q, 2n) complex: all singular finite endpoints (both signs)
    certificate: Certificate
    residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))  # max rel. residual per real sol
    alpha: AlphaResult | None = None  # α-certificates of the real solutions, row by row

    @property
    def finite_solutions(self) -> np.ndarray:
        return np.vstack([self.real_solutions.astype(complex), self.complex_solutions])



def _symmetrise(P: np.ndarray) -> np.ndarray:
    P = np.asarray(P, dtype=float)
    if P.ndim != 3 or P.shape[1] != P.shape[2] or P.shape[1] != 2 * P.shape[0]:
        raise ValueError(f"P must have shape (n, 2n, 2n), got {P.shape}")
    return 0.5 * (P + P.transpose(0, 2, 1))


def planar_system(P: np.ndarray) -> QuadricSystem:
    """The planar system as forms on X = (x_0, c_1, s_1, ..., c_n, s_n), with its symmetry x -> −x
    (every equation even)."""
    Ps = _symmetrise(P)
    n = Ps.shape[0]
    m = 2 * n + 1
    A = np.zeros((2 * n, m, m))
    A[:n, 1:, 1:] = Ps
    for i in range(n):
        A[n + i, 1 + 2 * i, 1 + 2 * i] = A[n + i, 2 + 2 * i, 2 + 2 * i] = 1.0
        A[n + i, 0, 0] = -1.0
    flip = SignSymmetry(-np.ones((1, 2 * n)), np.ones((1, 2 * n)))
    return QuadricSystem.from_forms(A, flip)


def block_system(M: np.ndarray) -> np.ndarray:
    """P (n, 2n, 2n) from blocks M (n, n, 2, 2): f_i = sum_j u_i^T M[i, j] u_j (symmetrised)."""
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    P = np.zeros((n, 2 * n, 2 * n))
    for i in range(n):
        for j in range(n):
            P[i, 2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += M[i, j]
    return _symmetrise(P)


def random_planar_system(n: int, rng: np.random.Generator | int = 0, pattern: str = "full") -> np.ndarray:
    """Random member of the planar family.

    pattern: ``"full"`` (every block M_ij random), ``"chain"`` (M_ij nonzero for |i - j| <= 1), or
    ``"tree"`` (M_ij nonzero for i = j and neighbours in a random tree).
    """
    rng = np.random.default_rng(rng)
    if pattern == "full":
        mask = np.ones((n, n), dtype=bool)
    else:
        mask = np.eye(n, dtype=bool)
        for k in range(1, n):
            parent = k - 1 if pattern == "chain" else int(rng.integers(0, k))
            if pattern not in ("chain", "tree"):
                raise ValueError(f"unknown pattern {pattern!r}")
            mask[k, parent] = mask[parent, k] = True
    M = rng.standard_normal((n, n, 2, 2)) * mask[:, :, None, None]
    return block_system(M)


def planar_residuals(P: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Relative residuals (k, 2n) of solutions x (k, 2n): |f(x)| / (Σ|P_i| · max|x|²), the size the
    equation's terms could have at this magnitude.  (Dividing by the sum of the terms' own sizes instead
    fails where every term vanishes at once, as at c_i = 0 in the special class.)"""
    P = _symmetrise(P)
    x = np.atleast_2d(x)
    f = np.einsum("ka,iab,kb->ki", x, P, x)
    scale = np.abs(P).sum(axis=(1, 2))[None, :] * np.max(np.abs(x), axis=1)[:, None] ** 2
    c, s = x[:, 0::2], x[:, 1::2]
    g = c * c + s * s - 1.0
    gs = np.abs(c) ** 2 + np.abs(s) ** 2 + 1.0
    return np.hstack([np.abs(f) / np.maximum(scale, TINY), np.abs(g) / gs])


def solve_planar_system(
    P: np.ndarray,
    *,
    seed: int = 0,
    tol: float = SolveOptions.refine_tol,
    real_tol: float = SolveOptions.real_tol,
    max_restarts: int = SolveOptions.max_restarts,
    options: dict | None = None,
    progress: Progress = None,
) -> PlanarSolveResult:
    """All isolated solutions of x^T P_i x = 0, c_i^2 + s_i^2 = 1 (i = 1..n) by homotopy continuation.

    Total-degree start X_k² = X_0², the ± symmetry halves the paths; the method and the certificate:
    :mod:`nbody_eq.homotopy.solver`.

    Parameters
    ----------
    P : (n, 2n, 2n) array
        The planar system, real (symmetrised here).
    seed : int
        Seed of the random γ and charts (the solution set does not depend on it).
    tol : float
        Relative residual every returned solution must meet (``SolveOptions.refine_tol``).
    real_tol : float
        A refined solution is real when |Im x| <= real_tol |x|.
    max_restarts : int
        Whole new runs when paths stay unaccounted.
    options : dict, optional
        Further :class:`~nbody_eq.homotopy.options.SolveOptions` fields to change.
    progress : callable, optional
        Receives one-line progress reports.

    Returns
    -------
    PlanarSolveResult
        Real, complex and singular solutions (every ± pair in full) and the certificate.
    """
    n = np.asarray(P).shape[0]
    opts = SolveOptions(refine_tol=tol, real_tol=real_tol, max_restarts=max_restarts)
    if options:
        opts = opts.replace(**options)
    res = solve_quadric_system(planar_system(P), seed=seed, options=opts, progress=progress)
    return PlanarSolveResult(n, res.real_solutions, res.complex_solutions, res.singular_real,
                             res.singular_solutions, res.certificate, res.residuals, res.alpha)

