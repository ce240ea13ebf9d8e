"""Certified, vectorised homotopy continuation for square systems of quadrics (planar branches, spatial).

One mechanism for every caller: the target is a :class:`~nbody_eq.homotopy.system.QuadricSystem`
(forms Xᵀ Q_k X in projective coordinates X = (x_0, x), each form scaled to max |entry| = 1, with a
declared group of sign symmetries), the start is either a start system of the same degrees with all
its solutions known (total-degree / product start, γ-trick) or a parameter homotopy from a generic
instance whose finite solutions are known (:class:`ParameterStart`).  The planar systems of
:func:`solve_planar_system` and the spatial systems of :mod:`nbody_eq.equilibria.spatial` are both
just forms given to :func:`solve_quadric_system`.

Method
------
*Projective homotopy.*  H(X, t) = (1 − t) γ G(X) + t F(X) (random complex γ), or Σ_j t^j C_j(X) along
a path in parameter space, plus a random affine chart a · X = 1 re-chosen whenever |X| drifts, so
paths going to infinity stay bounded and reach x_0 = 0.

*Symmetry.*  If a sign change x -> s x maps every target equation to ±itself (characters c_k) and
the start system transforms with the same characters, H(s X, t) = diag(c) H(X, t) for every t: the
path from s·X_start is the s-image of the path from X_start.  One start solution per orbit is
tracked (the group acts freely on the start solutions); every endpoint stands for its orbit.

*Tracker* (:func:`~nbody_eq.homotopy.tracker.track_paths`): all active paths advance together (RK4
predictor, Newton corrector, per-path step sizes), in chunks (cache, memory, progress reports).

*Endgame / classification* (what is decided how):
  1. A path that reaches t = 1 and whose Newton iteration at t = 1 converges with a well
     conditioned Jacobian (rcond > ``rcond_tol``) is *regular*; it is *diverging* (solution at
     infinity) if |x_0| / |X| < ``inf_tol``, else *finite regular*.
  2. Otherwise (the step size collapsed in the endgame zone, or the endpoint is ill-conditioned)
     the checkpoint history decides: |x_0|/|X| below ``inf_tol_rate`` (numerically at infinity:
     the callers' unknowns are O(1)), or falling as a steady power of (1 − t) over the last
     recorded points, means *diverging*; else the affine point is refined with
     Gauss–Newton (least-squares steps onto a
     solution component of constant rank) at t = 1; small residual and small rcond means *singular*
     (positive-dimensional component or multiple root).  Singular endpoints are never reported as
     isolated solutions.
  3. A path still unclassified — typically its step size collapsed in round-off near a singular end
     (at infinity the Jacobian degenerates as x_0 -> 0) before the tests of 2. could decide — gets
     the *Cauchy-loop endgame* (:func:`_loop_endgame`): from its recorded endgame points (a
     geometric sequence in 1 − t) it is tracked around t = 1 in complex t until it closes; the cycle
     number c and the winding number k of x_0 in a fixed chart (the argument principle: x_0 has k
     zeros in the disc of the Puiseux parameter (1 − t)^(1/c)) are computed at successive radii and
     decide once two agree: k >= 1 *diverging* (x_0 ~ (1 − t)^(k/c)), k = 0 finite — the Cauchy
     integral of the loop, refined by Gauss–Newton at t = 1, is *singular* or *regular* as in 2.
  4. A path whose endpoint could not be classified by any of these (for instance its step size
     collapsed before the endgame zone) is *failed*.
  Regular endpoints reached by two paths (x_p = g x_q for a group element g: a path jumped) and
  failed paths are re-tracked with the *same* homotopy and tighter step control (the start -> end
  bijection is a property of one homotopy), and if problems remain the whole run is repeated with a
  new γ (or a new bent parameter path) and chart; regular solutions are merged over runs, the
  certificate is that of the best run.

*Refinement.*  Finite endpoints are refined by Newton on the affine system with residuals
accumulated in extended precision (np.longdouble); real ones (|Im x| <= ``real_tol`` |x|) are then
refined in real arithmetic the same way.  All tolerances are relative (the forms are scaled, the
unknowns of the callers are O(1)), so the answer does not depend on the units of the data.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum

import numpy as np

from nbody_eq.homotopy.blas import single_threaded_blas
from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.system import QuadricSystem, SignSymmetry, StartSystem, total_degree_start
from nbody_eq.homotopy.tracker import (
    AT_INFINITY,
    FINITE_X0,
    POWER_MIN,
    POWER_SPAN,
    POWER_SPREAD,
    REACHED,
    STALLED,
    QuadricHomotopy,
    TrackResult,
    _solve,
    cauchy_loops,
    track_paths,
)

__all__ = [
    "Certificate",
    "Endpoint",
    "ParameterStart",
    "PlanarSolveResult",
    "QuadricHomotopy",
    "QuadricSolveResult",
    "SolveOptions",
    "TrackResult",
    "block_system",
    "planar_residuals",
    "planar_system",
    "random_planar_system",
    "solve_planar_system",
    "solve_quadric_system",
    "track_paths",
]

Progress = Callable[[str], None] | None
HISTORY_RATIO = 2.0  # the endgame history keeps points whose 1 - t fall by this factor (geometric)
LOOP_MIN_RATIO = 2.0  # Cauchy loops only at recorded points with 1 - t >= this times the last one
LOOP_ZONE = 1e-3  # only paths that got this close to t = 1 are looped (their trouble is the endgame)
LOOP_X0_MEAN = 1e-2  # Cauchy integral of x_0 at t = 1 below this relative to |x_0| on the loop: x_0(1) = 0
PROGRESS_EVERY = 10.0  # seconds between progress reports of a long tracking run


class Endpoint(IntEnum):
    """How a tracked path ended (after the endgame)."""

    REGULAR = 0  # finite, nonsingular: an isolated solution
    SINGULAR = 1  # finite, singular Jacobian: a multiple root or a point of a positive-dimensional set
    DIVERGING = 2  # x_0 -> 0: a solution at infinity
    FAILED = 3  # not classified


@dataclass(frozen=True)
class SolveOptions:
    """Step control and tolerances, every one relative (forms scaled to max |entry| = 1, unknowns O(1))."""

    h0: float = 0.05  # first step in t
    h_max: float = 0.2  # largest step in t
    h_min: float = 1e-13  # a step below this ends a path (stalled in the endgame zone, else failed)
    newton_tol: float = 1e-6  # corrector: relative size of the last Newton update
    max_newton: int = 3  # corrector iterations per step
    rcond_tol: float = 1e-9  # reciprocal condition number below which an endpoint is singular
    inf_tol: float = 1e-8  # |x_0| / |X| below which an endpoint is at infinity
    # |x_0| / |X| below inf_tol_rate: numerically at infinity (|x| > 1e3; the callers' unknowns are O(1):
    # unit vectors, points on circles, so no real solution lives there).  The tracker stops a path
    # there once x_0 falls as a steady power of (1 - t); such ends count as *diverging* — which may
    # include complex finite solutions of huge norm in nearly degenerate systems.
    inf_tol_rate: float = 1e-3
    refine_tol: float = 1e-10  # relative residual every reported solution meets
    dedupe_tol: float = 1e-7  # relative distance below which two endpoints are the same point
    real_tol: float = 1e-8  # |Im x| <= real_tol |x|: a real solution
    max_restarts: int = 2  # whole new runs (new γ / parameter path) when paths stay unaccounted
    retrack_rounds: int = 2  # rounds of re-tracking failed and jumped paths with tighter steps
    loop_radii: int = 4  # Cauchy-loop endgame for unclassified paths: at most this many radii (0: off)
    chunk: int = 512  # paths tracked together: small enough for the work arrays to stay in cache

    def replace(self, **changes) -> SolveOptions:
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True, eq=False)
class ParameterStart:
    """A parameter homotopy: a generic (complex) instance of the target's family whose ``count``
    finite solutions are known (``solutions`` (N, m), projective with x_0 = 1, one per orbit of the
    symmetry if ``representatives``), and ``path(rng)``: the homotopy from that instance (t = 0) to
    the target (t = 1) — a :class:`QuadricHomotopy`, or the forms (J, neq, m, m) of
    H(X, t) = Σ_j t^j Xᵀ C_j X — straight for ``rng=None``, bent by a random complex detour
    otherwise (restarts).  ``provenance``: how the start solutions were certified complete."""

    solutions: np.ndarray
    count: int
    path: Callable[[np.random.Generator | None], np.ndarray]
    representatives: bool = True
    provenance: str = ""


@dataclass(frozen=True, eq=False)
class QuadricSolveResult:
    """All isolated solutions of a quadric system, each orbit of the symmetry given in full."""

    real_solutions: np.ndarray  # (k, nvar) float
    complex_solutions: np.ndarray  # (m, nvar) complex: finite regular non-real solutions
    singular_real: np.ndarray  # (p, nvar) float: real points on singular components
    singular_solutions: np.ndarray  # (q, nvar) complex: every singular finite endpoint
    certificate: Certificate
    residuals: np.ndarray  # (k,) max relative residual per real solution

    @property
    def finite_solutions(self) -> np.ndarray:
        return np.vstack([self.real_solutions.astype(complex), self.complex_solutions])


@dataclass
class PlanarSolveResult:
    n: int
    real_solutions: np.ndarray  # (k, 2n) float, both members of every +- pair
    complex_solutions: np.ndarray  # (m, 2n) complex: finite regular non-real solutions (both signs)
    singular_real: np.ndarray  # (p, 2n) float: real points on singular components (continua)
    singular_solutions: np.ndarray  # (q, 2n) complex: all singular finite endpoints (both signs)
    certificate: Certificate
    residuals: np.ndarray = field(default_factory=lambda: np.zeros(0))  # max rel. residual per real sol

    @property
    def finite_solutions(self) -> np.ndarray:
        return np.vstack([self.real_solutions.astype(complex), self.complex_solutions])


# ----------------------------------------------------------------------------------------------
# the planar systems: x^T P_i x = 0, c_i^2 + s_i^2 = 1
# ----------------------------------------------------------------------------------------------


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
    return np.hstack([np.abs(f) / np.maximum(scale, 1e-300), np.abs(g) / gs])


def solve_planar_system(
    P: np.ndarray,
    *,
    seed: int = 0,
    tol: float = 1e-10,
    real_tol: float = 1e-8,
    max_restarts: int = 2,
    options: dict | None = None,
    progress: Progress = None,
) -> PlanarSolveResult:
    """All isolated solutions of x^T P_i x = 0, c_i^2 + s_i^2 = 1 (i = 1..n) by homotopy continuation.

    ``P`` (n, 2n, 2n) real, symmetrised here.  ``tol``: relative residual every returned solution
    must meet.  ``real_tol``: a refined solution is real when |Im x| <= real_tol |x|.
    Total-degree start X_k² = X_0², the ± symmetry halves the paths; see the module docstring."""
    n = np.asarray(P).shape[0]
    opts = SolveOptions(refine_tol=tol, real_tol=real_tol, max_restarts=max_restarts)
    if options:
        opts = opts.replace(**options)
    res = solve_quadric_system(planar_system(P), seed=seed, options=opts, progress=progress)
    return PlanarSolveResult(n, res.real_solutions, res.complex_solutions, res.singular_real,
                             res.singular_solutions, res.certificate, res.residuals)


# ----------------------------------------------------------------------------------------------
# endpoint processing
# ----------------------------------------------------------------------------------------------


def _rcond(J: np.ndarray) -> np.ndarray:
    """Reciprocal condition number of each Jacobian after scaling its rows to unit norm, so that the
    regular / singular decision does not depend on how the equations are scaled."""
    if len(J) == 0:
        return np.zeros(0)
    rows = np.linalg.norm(J, axis=2, keepdims=True)
    sv = np.linalg.svd(J / np.where(rows > 0, rows, 1.0), compute_uv=False)
    return sv[:, -1] / np.maximum(sv[:, 0], 1e-300)


def _refine(system: QuadricSystem, x: np.ndarray, iters: int = 6, lstsq: bool = False):
    """Newton (or Gauss–Newton with ``lstsq``) on the affine system; the last two residuals in
    extended precision.  Returns refined x, last relative correction, rcond of the Jacobian."""
    x = x.copy()
    last = np.full(len(x), np.inf)
    if len(x) == 0:
        return x, last, np.zeros(0)
    for k in range(iters):
        F, J = system.affine(x)
        if k >= iters - 2:
            F, _ = system.affine(x, extended=True)
        if lstsq:  # min-norm Gauss–Newton step via the pseudo-inverse (batched SVD)
            U, S, Vh = np.linalg.svd(J)
            cut = S > 1e-10 * S[:, :1]
            Sinv = np.where(cut, 1.0 / np.where(cut, S, 1.0), 0.0)
            UhF = np.einsum("kba,kb->ka", U.conj(), F)
            d = -np.einsum("kba,kb->ka", Vh.conj(), Sinv * UhF)
        else:
            d, ok = _solve(J, -F)
            d = np.where(ok[:, None], d, 0)
        x = x + d
        last = np.linalg.norm(d, axis=1) / np.maximum(np.linalg.norm(x, axis=1), 1e-300)
    _, J = system.affine(x)
    return x, last, _rcond(J)


def _close_pairs(E: np.ndarray, radius: float) -> np.ndarray:
    """All pairs (a, b), a < b, of rows of E (N, D) real with |E_a − E_b| <= radius: sorted along a
    random unit direction w, only neighbours with w·(E_b − E_a) <= radius can be close (|w·d| <= |d|),
    so a sweep over growing gaps finds every pair.  O(N log N) for separated points (a kd-tree's
    pair query degrades towards O(N²) in the 2·nvar dimensions here)."""
    N = len(E)
    if N < 2:
        return np.zeros((0, 2), dtype=np.int64)
    w = np.random.default_rng(20260512).standard_normal(E.shape[1])
    w /= np.linalg.norm(w)
    proj = E @ w
    order = np.argsort(proj, kind="stable")
    sp = proj[order]
    out = []
    for gap in range(1, N):
        near = np.nonzero(sp[gap:] - sp[:-gap] <= radius)[0]
        if not len(near):
            break
        a, b = order[near], order[near + gap]
        close = np.linalg.norm(E[a] - E[b], axis=1) <= radius
        out.append(np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)[close])
    return np.concatenate(out) if out else np.zeros((0, 2), dtype=np.int64)


def _orbit_pairs(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """Pairs (p, q), p != q, with x_p = g x_q for some group element g (within tol, relative)."""
    N = len(x)
    if N == 0:
        return np.zeros((0, 2), dtype=np.int64)
    Z = symmetry.orbit(x)
    E = np.hstack([Z.real, Z.imag]) if np.iscomplexobj(Z) else Z
    scale = max(1.0, float(np.max(np.linalg.norm(E, axis=1))))
    pairs = _close_pairs(E, tol * scale) % N
    return pairs[pairs[:, 0] != pairs[:, 1]]


def _jumped(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """Indices of endpoints that coincide with (an image of) another one: some path jumped."""
    pairs = _orbit_pairs(x, symmetry, tol)
    return np.unique(pairs.ravel()) if len(pairs) else np.zeros(0, dtype=np.int64)


def _dedupe(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """One representative per orbit among the rows of x."""
    N = len(x)
    if N == 0:
        return x
    parent = np.arange(N)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in _orbit_pairs(x, symmetry, tol):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    keep = np.array([find(i) == i for i in range(N)])
    return x[keep]


def _orbits(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """Every image of every row of x (one point per orbit), each distinct point once: a point fixed
    by a group element g (every coordinate g flips is ~0) is not repeated for g."""
    if len(x) == 0:
        return x
    signs, _ = symmetry.elements()
    scale = np.maximum(np.linalg.norm(x, axis=1), 1e-300)
    images, seen = [], []
    for s in signs:  # identity first
        img = s * x
        # skip images equal to one already listed: s x = s' x for an earlier s' <=> s s' fixes x
        dup = np.zeros(len(x), dtype=bool)
        for s_prev in seen:
            moved = (s * s_prev) < 0
            dup |= np.linalg.norm(x[:, moved], axis=1) <= tol * scale
        images.append(img[~dup] if seen else img)
        seen.append(s)
    return np.vstack(images)


def _classify(hom, system: QuadricSystem, tr: TrackResult, chart: np.ndarray, opts: SolveOptions):
    """Endpoint labels (N,) and affine endpoints x (N, nvar) of tracked paths."""
    N, m = tr.X.shape
    labels = np.full(N, Endpoint.FAILED, dtype=np.int8)
    xs = np.full((N, m - 1), np.nan + 0j)
    X = tr.X.copy()
    x0rel = np.abs(X[:, 0]) / np.maximum(np.linalg.norm(X, axis=1), 1e-300)

    # 1. reached t = 1: Newton at t = 1 in the projective chart, then the conditioning decides
    reached = np.nonzero(tr.status == REACHED)[0]
    cand = np.zeros(0, dtype=np.int64)
    if reached.size:
        Y = X[reached].copy()
        ones = np.ones(len(reached))
        ok = np.ones(len(reached), dtype=bool)
        for _ in range(3):
            H, J, _ = hom.evaluate(Y, ones, chart[reached])
            d, ok = _solve(J, -H)
            Y = Y + np.where(ok[:, None], d, 0)
        nd = np.linalg.norm(d, axis=1) / np.linalg.norm(Y, axis=1)
        _, J, _ = hom.evaluate(Y, ones, chart[reached])
        good = ok & (nd < 1e-10) & (_rcond(J) > opts.rcond_tol)
        X[reached[good]] = Y[good]
        x0r = np.abs(Y[:, 0]) / np.linalg.norm(Y, axis=1)
        labels[reached[good & (x0r < opts.inf_tol)]] = Endpoint.DIVERGING
        fin = reached[good & (x0r >= opts.inf_tol)]
        labels[fin] = Endpoint.REGULAR
        xs[fin] = X[fin, 1:] / X[fin, :1]
        cand = reached[~good]
    cand = np.sort(np.concatenate([cand, np.nonzero(tr.status == STALLED)[0]]))
    labels[tr.status == AT_INFINITY] = Endpoint.DIVERGING  # the tracker's power-law test

    # 2. endgame candidates: convergence-rate test of x0 -> 0 against 1 - t over the last points
    if cand.size:
        hist = tr.history[cand]
        r = 1.0 - tr.history_t[cand]
        hx0 = np.abs(hist[:, :, 0]) / np.linalg.norm(hist, axis=2)
        for j, p in enumerate(cand):
            fin = np.isfinite(hx0[j]) & (r[j] > 0)
            h, rr = hx0[j][fin], r[j][fin]
            # numerically at infinity: |x| > 1 / inf_tol_rate (the callers' unknowns are O(1): unit
            # vectors, points on circles; nothing real lives there)
            diverge = x0rel[p] < opts.inf_tol_rate
            if not diverge and len(h) >= 4 and x0rel[p] < FINITE_X0:
                # slopes d log|x0| / d log(1 - t) between consecutive points: x0 ~ (1 - t)^w, w > 0, steady
                # over the recorded points (a finite end has x0 -> const, slopes -> 0, not steady); a
                # slow power (small w) may leave |x0| far from 0 at the last point
                keep = np.concatenate([[True], np.diff(np.log(rr)) < -1e-3])  # distinct points only
                h, rr = h[keep], rr[keep]
                if len(h) >= 4 and rr[-4] >= POWER_SPAN * rr[-1]:
                    slopes = (np.diff(np.log(np.maximum(h, 1e-300))) / np.diff(np.log(rr)))[-3:]
                    diverge = bool(np.all(slopes > POWER_MIN)
                                   and np.ptp(slopes) <= 2 * POWER_SPREAD * np.mean(slopes))
            if diverge:
                labels[p] = Endpoint.DIVERGING
        rest = cand[labels[cand] != Endpoint.DIVERGING]
        if rest.size:
            _settle(system, rest, X[rest, 1:] / X[rest, :1], labels, xs, opts)

    # 3. still unclassified (the step size collapsed near a singular end, or the tests above could not
    # decide): Cauchy loops around t = 1 from the recorded points of the path's endgame
    todo = np.nonzero((labels == Endpoint.FAILED) & (1.0 - tr.t < LOOP_ZONE))[0]
    if todo.size and opts.loop_radii:
        lab, xl = _loop_endgame(hom, system, tr, todo, opts)
        labels[todo], xs[todo] = lab, xl
    return labels, xs


def _loop_endgame(hom, system: QuadricSystem, tr: TrackResult, idx: np.ndarray, opts: SolveOptions):
    """Cauchy-loop endgame (:func:`~nbody_eq.homotopy.tracker.cauchy_loops`) for the paths ``idx``.

    Only paths that came within LOOP_ZONE of t = 1 are looped.  Loops are run at the recorded
    endgame points of each path, smallest 1 − t first (at least
    LOOP_MIN_RATIO times the last 1 − t reached: the last points of a path dying in round-off are not
    trusted), up to ``opts.loop_radii`` radii; a path is decided when two consecutive radii give the
    same cycle number c and winding k of x_0 (the loops are inside the endgame's operating zone: no
    other branch point between them):
      * k >= 1 and the Cauchy integral of x_0 ~ 0 relative to |x_0| on the loop: *diverging*, x_0 ~
        (1 − t)^(k/c) -> 0 (the argument principle counts the zeros of x_0(s), s = (1 − t)^(1/c));
      * k = 0: finite; the Cauchy integral of X is refined by Gauss–Newton at t = 1, and the
        residual and conditioning decide *singular* / *regular* as for a stalled end.
    Anything else stays *failed*."""
    n_idx = len(idx)
    labels = np.full(n_idx, Endpoint.FAILED, dtype=np.int8)
    xs = np.full((n_idx, tr.X.shape[1] - 1), np.nan + 0j)
    r_last = 1.0 - tr.t[idx]
    rs = 1.0 - tr.history_t[idx]
    usable = np.isfinite(rs) & (rs >= LOOP_MIN_RATIO * r_last[:, None]) & (rs > 0)
    rs = np.where(usable, rs, np.inf)
    order = np.argsort(rs, axis=1)  # smallest usable radius first
    prev = prev_X = None
    undecided = np.ones(n_idx, dtype=bool)
    finite_X = np.full((n_idx, tr.X.shape[1]), np.nan + 0j)
    for j in range(min(opts.loop_radii, rs.shape[1])):
        col = order[:, j]
        rj = rs[np.arange(n_idx), col]
        go = np.nonzero(undecided & np.isfinite(rj))[0]
        if not go.size:
            break
        L = cauchy_loops(hom, tr.history[idx[go], col[go]], rj[go], newton_tol=opts.newton_tol)
        cur = np.zeros((n_idx, 3))
        cur[go] = np.stack([L.cycle, L.winding, L.x0_mean], axis=1)
        if prev is not None and prev_X is not None:
            same = (cur[go, 0] > 0) & (cur[go, 0] == prev[go, 0]) & (cur[go, 1] == prev[go, 1])
            inf = go[same & (cur[go, 1] >= 1) & (cur[go, 2] <= LOOP_X0_MEAN)]
            labels[inf] = Endpoint.DIVERGING
            fin = same & (cur[go, 1] == 0)
            finite_X[go[fin]] = prev_X[go[fin]]
            undecided[go[same]] = False
        prev = cur
        prev_X = np.full((n_idx, tr.X.shape[1]), np.nan + 0j)
        prev_X[go] = L.X_mean
    fin = np.nonzero(np.all(np.isfinite(finite_X), axis=1) & (np.abs(finite_X[:, 0]) > 0))[0]
    if fin.size:
        _settle(system, fin, finite_X[fin, 1:] / finite_X[fin, :1], labels, xs, opts)
    return labels, xs


def _settle(system: QuadricSystem, idx: np.ndarray, x: np.ndarray, labels: np.ndarray, xs: np.ndarray,
            opts: SolveOptions) -> None:
    """Gauss–Newton on the affine points ``x`` of the paths ``idx`` at t = 1; each one that converges is
    singular or regular by its Jacobian's rcond (well conditioned with a tiny residual: regular after
    all, the convergence was only slow).  Writes ``xs[idx]`` and ``labels``."""
    xr, _, rc = _refine(system, x, iters=8, lstsq=True)
    res = system.residuals(xr).max(axis=1)
    okr = np.isfinite(res) & (res < opts.refine_tol)
    xs[idx] = xr
    labels[idx[okr & (rc <= opts.rcond_tol)]] = Endpoint.SINGULAR
    labels[idx[okr & (rc > opts.rcond_tol)]] = Endpoint.REGULAR


@dataclass(frozen=True, eq=False)
class _RunOutcome:
    regular: np.ndarray  # complex (k, nvar) finite regular, one per tracked path
    singular: np.ndarray
    counts: dict  # Endpoint -> number of start solutions (tracked paths x orbit size)
    duplicates: int
    retracked: int
    paths: int
    notes: tuple[str, ...]

    @property
    def unaccounted(self) -> int:
        return self.counts[Endpoint.FAILED]


def _track_chunked(hom, X0, chart, trk: dict, opts: SolveOptions, progress: Progress, label: str):
    """track_paths over chunks of ``opts.chunk`` paths; one TrackResult for all."""
    parts = []
    N = len(X0)
    t0 = last = time.perf_counter()
    for lo in range(0, N, opts.chunk):
        hi = min(N, lo + opts.chunk)
        ch = chart[lo:hi]
        parts.append(track_paths(hom, X0[lo:hi], ch, **trk))
        chart[lo:hi] = ch
        now = time.perf_counter()
        if progress and N > opts.chunk and (now - last >= PROGRESS_EVERY or hi == N):
            left = "" if hi == N else f", about {(now - t0) * (N - hi) / hi:.0f} s left"
            progress(f"{label}: {hi}/{N} paths tracked ({now - t0:.1f} s{left})")
            last = now
    if len(parts) == 1:
        return parts[0]
    return TrackResult(*(np.concatenate([getattr(p, f.name) for p in parts])
                         for f in dataclasses.fields(TrackResult)))


def _homotopy(system: QuadricSystem, start, rng: np.random.Generator, attempt: int):
    if isinstance(start, ParameterStart):
        path = start.path(None if attempt == 0 else rng)
        return path if isinstance(path, QuadricHomotopy) else QuadricHomotopy.polynomial(path)
    gamma = np.exp(2j * np.pi * rng.random())
    return QuadricHomotopy(system.forms, gamma, start_forms=start.forms)


def _run(system: QuadricSystem, start, starts: np.ndarray, order: int, rng, attempt: int,
         opts: SolveOptions, progress: Progress) -> _RunOutcome:
    m = system.nvar + 1
    hom = _homotopy(system, start, rng, attempt)
    a = rng.standard_normal(m) + 1j * rng.standard_normal(m)
    a /= np.linalg.norm(a)
    X0 = starts / (starts @ a)[:, None]
    chart = np.tile(a, (len(starts), 1))
    trk = dict(h0=opts.h0, h_max=opts.h_max, h_min=opts.h_min, newton_tol=opts.newton_tol,
               max_newton=opts.max_newton, infinity_tol=opts.inf_tol_rate, history_ratio=HISTORY_RATIO)
    tr = _track_chunked(hom, X0, chart, trk, opts, progress, f"attempt {attempt}")
    if progress:
        progress(f"attempt {attempt}: classifying the {len(starts)} path ends (regular, singular, at "
                 "infinity), refining the regular ones and checking for path jumping")
    labels, xs = _classify(hom, system, tr, chart, opts)
    retracked, ndup = 0, 0
    sym = system.symmetry
    for rnd in range(opts.retrack_rounds + 1):
        reg = np.nonzero(labels == Endpoint.REGULAR)[0]
        xs[reg], _, _ = _refine(system, xs[reg])
        dup = reg[_jumped(xs[reg], sym, opts.dedupe_tol)]
        if rnd == 0:
            ndup = len(dup)
        bad = np.concatenate([dup, np.nonzero(labels == Endpoint.FAILED)[0]]).astype(np.int64)
        if bad.size == 0 or rnd == opts.retrack_rounds:
            break
        # re-track with the same homotopy and tighter steps (the bijection start -> end is per homotopy)
        retracked += bad.size
        shrink = 10.0 ** (rnd + 1)
        trk2 = dict(trk, h0=opts.h0 / shrink, h_max=opts.h_max / shrink, newton_tol=1e-8)
        ch2 = np.tile(a, (bad.size, 1))
        tr2 = _track_chunked(hom, X0[bad], ch2, trk2, opts, progress, f"attempt {attempt} re-track")
        labels[bad], xs[bad] = _classify(hom, system, tr2, ch2, opts)
    reg = np.nonzero(labels == Endpoint.REGULAR)[0]
    notes = []
    jumped = len(_jumped(xs[reg], sym, opts.dedupe_tol))
    if jumped:
        notes.append(f"{jumped} regular endpoints still coincide after re-tracking (path jumping)")
    counts = {e: order * int(np.sum(labels == e)) for e in Endpoint}
    return _RunOutcome(xs[reg], xs[labels == Endpoint.SINGULAR], counts, ndup, retracked, len(starts),
                       tuple(notes))


def solve_quadric_system(
    system: QuadricSystem,
    start: StartSystem | ParameterStart | None = None,
    *,
    seed: int = 0,
    options: SolveOptions | None = None,
    progress: Progress = None,
    method: str = "",
) -> QuadricSolveResult:
    """All isolated solutions of ``system`` by homotopy continuation from ``start`` (default: the
    total-degree start X_k² = X_0²).  The system's symmetry is used when the start carries it (one
    path per orbit).  ``progress`` receives one-line reports (never printed here).  See the module
    docstring for the method and the certificate semantics."""
    opts = options or SolveOptions()
    with single_threaded_blas():
        return _solve_system(system, start, seed, opts, progress, method)


def _solve_system(system: QuadricSystem, start, seed: int, opts: SolveOptions, progress: Progress,
           method: str) -> QuadricSolveResult:
    nvar = system.nvar
    sym = system.symmetry
    start = start if start is not None else total_degree_start(nvar)
    if isinstance(start, ParameterStart):
        path = start.path(None)
        for C in (path.forms if isinstance(path, QuadricHomotopy) else path):
            if not sym.acts_on(C, tol=1e-9):
                raise ValueError("the parameter homotopy does not carry the target's sign symmetry")
        starts, count = start.solutions, start.count
        order = sym.order if start.representatives else 1
        kind = "parameter homotopy from a generic instance"
    else:
        start = start.representatives_for(sym)
        starts, count = start.solutions, start.count
        order = sym.order if start.representatives else 1
        kind = "total-degree" if np.all(start.forms[:, 0, 0] != 0) else "product-start"
        kind += " projective homotopy, gamma trick"
    rng = np.random.default_rng(seed)
    best: _RunOutcome | None = None
    all_regular = []
    restarts = 0

    def badness(o: _RunOutcome) -> int:
        total = sum(o.counts[e] for e in (Endpoint.REGULAR, Endpoint.SINGULAR, Endpoint.DIVERGING))
        return o.unaccounted + abs(count - total) + (len(o.notes) > 0)

    for attempt in range(opts.max_restarts + 1):
        out = _run(system, start, starts, order, rng, attempt, opts, progress)
        all_regular.append(out.regular)
        if progress:
            c = out.counts
            progress(f"attempt {attempt}: regular={c[Endpoint.REGULAR]} singular={c[Endpoint.SINGULAR]} "
                     f"diverging={c[Endpoint.DIVERGING]} failed={c[Endpoint.FAILED]} (of {count})")
        if best is None or badness(out) < badness(best):
            best = out
        if badness(out) == 0:
            break
        restarts += 1
    assert best is not None
    restarts = min(restarts, opts.max_restarts)

    # merge regular solutions over runs, one per orbit, split real / complex
    reg = np.vstack(all_regular) if all_regular else np.zeros((0, nvar), complex)
    reg = _dedupe(reg, sym, opts.dedupe_tol)
    if len(reg):
        reg, _, _ = _refine(system, reg, iters=3)
        reg = reg[system.residuals(reg).max(axis=1) < opts.refine_tol]
    is_real = np.linalg.norm(reg.imag, axis=1) <= opts.real_tol * np.linalg.norm(reg, axis=1)
    xr = reg[is_real].real.copy()
    if len(xr):
        xr, _, _ = _refine(system, xr, iters=3)
        xr = xr[system.residuals(xr).max(axis=1) < opts.refine_tol]
    xc = reg[~is_real]
    # singular endpoints: real points on the components
    sing = best.singular
    sreal = np.zeros((0, nvar))
    if len(sing):
        near = np.linalg.norm(sing.imag, axis=1) <= 1e-6 * np.linalg.norm(sing, axis=1)
        cand = np.vstack([sing[near].real, sing.real]) if near.any() else sing.real
        xsr, _, rc = _refine(system, cand, iters=10, lstsq=True)
        keep = (system.residuals(xsr).max(axis=1) < opts.refine_tol) & (rc <= opts.rcond_tol)
        sreal = _dedupe(xsr[keep], sym, opts.dedupe_tol) if keep.any() else sreal
        sing = _dedupe(sing, sym, opts.dedupe_tol)

    c = best.counts
    symmetry_note = f", sign symmetry of order {order} (1/{order} of the paths)" if order > 1 else ""
    cert = Certificate(
        bezout=count,
        paths_tracked=best.paths,
        finite_regular=c[Endpoint.REGULAR],
        singular=c[Endpoint.SINGULAR],
        diverging=c[Endpoint.DIVERGING],
        failed=c[Endpoint.FAILED],
        retracked=best.retracked,
        duplicates=best.duplicates,
        restarts=restarts,
        seed=seed,
        symmetry=order,
        method=(method or kind) + symmetry_note
        + ", RK4 + Newton, endgame = rcond + x0 convergence-rate test + Cauchy loops (cycle number, "
        "winding of x0), Gauss-Newton on singular ends"
        + (f"; start: {start.provenance}" if isinstance(start, ParameterStart) and start.provenance else ""),
    )
    total = cert.finite_regular + cert.singular + cert.diverging
    reasons = list(best.notes)
    if cert.failed:
        reasons.append(f"{cert.failed} paths failed after re-tracking")
    if total != count:
        reasons.append(f"finite_regular + singular + diverging = {total} != {count} start solutions")
    if order * len(reg) != cert.finite_regular and not reasons:
        reasons.append(f"{order * len(reg)} distinct verified regular solutions != "
                       f"{cert.finite_regular} paths")
    cert.complete = not reasons
    if cert.singular:
        reasons.append(
            f"{cert.singular} singular endpoints (positive-dimensional components or multiple roots); "
            f"{len(sreal)} real points on them (up to symmetry), not reported as isolated solutions")
    cert.reason = "; ".join(reasons) if reasons else "all paths accounted for"
    tol = opts.dedupe_tol
    xr_full = _orbits(xr, sym, tol) if len(xr) else np.zeros((0, nvar))
    return QuadricSolveResult(
        real_solutions=xr_full,
        complex_solutions=_orbits(xc, sym, tol) if len(xc) else np.zeros((0, nvar), complex),
        singular_real=_orbits(sreal, sym, tol) if len(sreal) else np.zeros((0, nvar)),
        singular_solutions=_orbits(sing, sym, tol) if len(sing) else np.zeros((0, nvar), complex),
        certificate=cert,
        residuals=system.residuals(xr_full).max(axis=1) if len(xr_full) else np.zeros(0),
    )
