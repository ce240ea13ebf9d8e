"""The planar equilibrium systems as homotopy targets: x^T P_i x = 0, c_i^2 + s_i^2 = 1 (i = 1..n) on
the unknowns x = (c_1, s_1, ..., c_n, s_n), as forms of :class:`~nbody_eq.homotopy.system.QuadricSystem`
with their sign symmetry x -> −x, solved by :func:`~nbody_eq.homotopy.solver.solve_quadric_system`; and
the random members of the family the tests and benchmarks use.  (The planar family itself, its branches
and the exact special class, is :mod:`nbody_eq.equilibria.planar`.)"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cache
from importlib import resources

import numpy as np

from nbody_eq.homotopy import kernel
from nbody_eq.homotopy.alpha import AlphaResult
from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.endgame import refine
from nbody_eq.homotopy.options import STRUCTURE_TOL, TINY, SolveOptions
from nbody_eq.homotopy.solver import ParameterStart, Progress, solve_quadric_system
from nbody_eq.homotopy.system import QuadricSystem, SignSymmetry

# (the parameter-homotopy pieces below, start_data and parameter_start, are used through this module)
__all__ = [
    "PlanarSolveResult", "block_system", "planar_residuals", "planar_system", "random_planar_system",
    "solve_planar_system",
]

PARAMETER_MIN_BODIES = 5
"""``method="auto"``: branches of this many bodies or more whose every body is coupled with every
other (as physical branches are: the stored member's sparsity) are solved by the parameter homotopy
from the stored generic member (when its data ship): 15-25 % fewer corrector steps than total degree
at the same cost per step.  A sparser target (a chain) keeps total degree: its evaluations are
cheaper than the dense member's by more than the steps saved (benchmarks/vs_phc.py); smaller branches
take a fraction of a second either way."""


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
    P = np.asarray(P)
    P = P.astype(complex if np.iscomplexobj(P) else float)
    if P.ndim != 3 or P.shape[1] != P.shape[2] or P.shape[1] != 2 * P.shape[0]:
        raise ValueError(f"P must have shape (n, 2n, 2n), got {P.shape}")
    return 0.5 * (P + P.transpose(0, 2, 1))


def planar_system(P: np.ndarray) -> QuadricSystem:
    """The planar system as forms on X = (x_0, c_1, s_1, ..., c_n, s_n), with its symmetry x -> −x (every
    equation even); P real, or complex (the generic members of the parameter homotopy).

    Parameters
    ----------
    P : numpy.ndarray
        The family's matrices (n, 2n, 2n) (:func:`block_system`).

    Returns
    -------
    QuadricSystem
        The n equations and the n circles c_i² + s_i² = 1.
    """
    Ps = _symmetrise(P)
    n = Ps.shape[0]
    m = 2 * n + 1
    A = np.zeros((2 * n, m, m), dtype=Ps.dtype)
    A[:n, 1:, 1:] = Ps
    for i in range(n):
        A[n + i, 1 + 2 * i, 1 + 2 * i] = A[n + i, 2 + 2 * i, 2 + 2 * i] = 1.0
        A[n + i, 0, 0] = -1.0
    flip = SignSymmetry(-np.ones((1, 2 * n)), np.ones((1, 2 * n)))
    return QuadricSystem.from_forms(A, flip)


def block_system(M: np.ndarray) -> np.ndarray:
    """P from blocks: f_i = sum_j u_i^T M[i, j] u_j (symmetrised).

    Parameters
    ----------
    M : numpy.ndarray
        Blocks (n, n, 2, 2).

    Returns
    -------
    numpy.ndarray
        P (n, 2n, 2n).
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    P = np.zeros((n, 2 * n, 2 * n))
    for i in range(n):
        for j in range(n):
            P[i, 2 * i : 2 * i + 2, 2 * j : 2 * j + 2] += M[i, j]
    return _symmetrise(P)


def random_planar_system(n: int, rng: np.random.Generator | int = 0, pattern: str = "full") -> np.ndarray:
    """A random member of the planar family.

    Parameters
    ----------
    n : int
        Number of bodies.
    rng : numpy.random.Generator or int
        The generator, or its seed.
    pattern : str
        ``"full"`` (every block M_ij random), ``"chain"`` (M_ij nonzero for |i - j| <= 1), or ``"tree"``
        (M_ij nonzero for i = j and neighbours in a random tree).

    Returns
    -------
    numpy.ndarray
        P (n, 2n, 2n).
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
    """Relative residuals of solutions: |f(x)| / (Σ|P_i| · max|x|²), the size the equation's terms could
    have at this magnitude.  (Dividing by the sum of the terms' own sizes instead fails where every term
    vanishes at once, as at c_i = 0 in the special class.)

    Parameters
    ----------
    P : numpy.ndarray
        The family's matrices (n, 2n, 2n).
    x : numpy.ndarray
        Solutions (k, 2n).

    Returns
    -------
    numpy.ndarray
        (k, 2n).
    """
    P = _symmetrise(P)
    x = np.atleast_2d(x)
    f = np.einsum("ka,iab,kb->ki", x, P, x)
    scale = np.abs(P).sum(axis=(1, 2))[None, :] * np.max(np.abs(x), axis=1)[:, None] ** 2
    c, s = x[:, 0::2], x[:, 1::2]
    g = c * c + s * s - 1.0
    gs = np.abs(c) ** 2 + np.abs(s) ** 2 + 1.0
    return np.hstack([np.abs(f) / np.maximum(scale, TINY), np.abs(g) / gs])


# ----------------------------------------------------------------------------------------- start data
@dataclass(frozen=True, eq=False)
class PlanarStartData:
    """All 4^n solutions of a generic complex member of the planar family of n bodies (package data)."""

    P: np.ndarray  # (n, 2n, 2n) complex: the member, block form (every body coupled with every other)
    solutions: np.ndarray  # (4^n / 2, 2n) complex: one per ± pair
    count: int  # 4^n: Bézout's bound, attained (so the set is complete)
    provenance: str


def start_data_path(n: int):
    return resources.files("nbody_eq.homotopy") / "data" / f"planar_n{n}.npz"


@cache
def start_data(n: int) -> PlanarStartData | None:
    """The shipped solutions of the generic member for n bodies, refined by Newton on its own system
    (they are stored in single precision), or None if there are none for this n."""
    path = start_data_path(n)
    if not path.is_file():
        return None
    with path.open("rb") as fh, np.load(fh) as z:
        P = z["P_re"] + 1j * z["P_im"]
        x = z["solutions"].astype(complex)
        count, provenance = int(z["count"]), str(z["provenance"])
    system = planar_system(P)
    x, _, _ = refine(system, x, iters=4, conditioning=False)
    if len(x) * 2 != count or not np.all(system.residuals(x).max(axis=1) < STRUCTURE_TOL):
        raise RuntimeError(f"the shipped planar start solutions for n = {n} do not refine")
    return PlanarStartData(P, x, count, provenance)


def _covers(target: QuadricSystem, data: PlanarStartData) -> bool:
    """Whether the target has a nonzero wherever the stored member has one (the same sparsity: the
    parameter homotopy then costs no more per step than total degree)."""
    return bool(np.all((planar_system(data.P).forms != 0) <= (target.forms != 0)))


def parameter_start(data: PlanarStartData, target: QuadricSystem) -> ParameterStart:
    """The parameter homotopy from the stored member G to ``target`` F (both as scaled forms):
    H(t) = (1 − t) G + t F, or on restarts bent through a random complex member D of the family,
    H(t) = (1 − t) G + t F + t (1 − t) D (the circle equations are the same in every member)."""
    start = planar_system(data.P).forms
    n = data.P.shape[0]

    def path(rng: np.random.Generator | None) -> np.ndarray:
        if rng is None:
            return np.stack([start, target.forms - start]).astype(complex)
        D = planar_system(random_planar_system(n, rng) + 1j * random_planar_system(n, rng)).forms
        D[n:] = 0.0  # the constraints c_i² + s_i² = 1 stay put
        return np.stack([start, target.forms - start + D, -D]).astype(complex)

    X = np.hstack([np.ones((len(data.solutions), 1)), data.solutions])
    return ParameterStart(X, data.count, path, representatives=True, provenance=data.provenance)


def solve_planar_system(
    P: np.ndarray,
    *,
    seed: int = 0,
    tol: float = SolveOptions.refine_tol,
    real_tol: float = SolveOptions.real_tol,
    max_restarts: int = SolveOptions.max_restarts,
    options: dict | None = None,
    progress: Progress = None,
    method: str = "auto",
) -> PlanarSolveResult:
    """All isolated solutions of x^T P_i x = 0, c_i^2 + s_i^2 = 1 (i = 1..n) by homotopy continuation.

    Total-degree start X_k² = X_0², or a parameter homotopy from the stored generic member of the
    family (:func:`start_data`; as many paths, fewer steps), falling back to total degree when its
    certificate is not clean; the ± symmetry halves the paths; the method and the certificate:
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
    method : str
        ``"total-degree"``, ``"parameter"`` (the stored member; FileNotFoundError without its data) or
        ``"auto"``: parameter for branches of ``PARAMETER_MIN_BODIES`` or more when the data ship.

    Returns
    -------
    PlanarSolveResult
        Real, complex and singular solutions (every ± pair in full) and the certificate.
    """
    n = np.asarray(P).shape[0]
    opts = SolveOptions(refine_tol=tol, real_tol=real_tol, max_restarts=max_restarts)
    if options:
        opts = opts.replace(**options)
    if method not in ("auto", "parameter", "total-degree"):
        raise ValueError(f"method: expected auto, parameter or total-degree, got {method!r}")
    kernel.prepare(4**n // 2, 2 * n + 1, opts, progress)  # 4^n paths either way, halved by x -> −x
    system = planar_system(P)
    wanted = method == "parameter" or (method == "auto" and n >= PARAMETER_MIN_BODIES)
    data = start_data(n) if wanted else None
    if data is not None and method == "auto" and not _covers(system, data):
        data = None
    if method == "parameter" and data is None:
        raise FileNotFoundError(f"no planar start data for n = {n} ({start_data_path(n)})")
    res = None
    if data is not None:
        res = solve_quadric_system(system, parameter_start(data, system), seed=seed, options=opts,
                                   progress=progress, method="parameter homotopy from a generic member")
        if not res.certificate.complete and method == "auto":
            if progress:
                progress(f"the parameter homotopy was not clean ({res.certificate.reason}); total degree")
            res = None
    if res is None:
        res = solve_quadric_system(system, seed=seed, options=opts, progress=progress)
    return PlanarSolveResult(n, res.real_solutions, res.complex_solutions, res.singular_real,
                             res.singular_solutions, res.certificate, res.residuals, res.alpha)

