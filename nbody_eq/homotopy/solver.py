"""Certified, vectorised homotopy continuation for square systems of quadrics (planar branches, spatial):
the orchestration — start, runs, re-tracking, restarts, merging, the certificate.

One mechanism for every caller: the target is a :class:`~nbody_eq.homotopy.system.QuadricSystem`
(forms Xᵀ Q_k X in projective coordinates X = (x_0, x), each form scaled to max |entry| = 1, with a
declared group of sign symmetries), the start is either a start system of the same degrees with all
its solutions known (total-degree / product start, γ-trick) or a parameter homotopy from a generic
instance whose finite solutions are known (:class:`ParameterStart`).  The planar systems of
:func:`nbody_eq.equilibria.planar_system.solve_planar_system` and the spatial systems of
:mod:`nbody_eq.equilibria.spatial` are both just forms given to :func:`solve_quadric_system`.

Method
------
*Projective homotopy.*  H(X, t) = (1 − t) γ G(X) + t F(X) (random complex γ), or Σ_j t^j C_j(X) along
a path in parameter space, plus a random affine chart a · X = 1 re-chosen whenever |X| drifts, so
paths going to infinity stay bounded and reach x_0 = 0.

*Symmetry.*  If a sign change x -> s x maps every target equation to ±itself (characters c_k) and
the start system transforms with the same characters, H(s X, t) = diag(c) H(X, t) for every t: the
path from s·X_start is the s-image of the path from X_start.  One start solution per orbit is
tracked (the group acts freely on the start solutions); every endpoint stands for its orbit
(:mod:`nbody_eq.homotopy.orbits`).

*Tracker* (:func:`~nbody_eq.homotopy.tracker.track_paths`): all active paths advance together (RK4
predictor, Newton corrector, per-path step sizes), in chunks (cache, memory, progress reports).

*Endgame* (:func:`~nbody_eq.homotopy.endgame.classify`): every path's end is *regular* (finite or at
infinity), *singular*, *diverging* or *failed* — by the conditioning at t = 1, the convergence rate of
x_0, Gauss–Newton on singular ends and Cauchy loops; see :mod:`nbody_eq.homotopy.endgame`.

*Re-tracking and restarts.*  Regular endpoints reached by two paths (x_p = g x_q for a group element
g: a path jumped) and failed paths are re-tracked with the *same* homotopy and tighter step control
(the start -> end bijection is a property of one homotopy), tracked all the way to t = 1 (no early
hand-over of a settled path to Newton at t = 1, which beside two nearby roots may pick the other
one), and if problems remain the whole run is
repeated with a new γ (or a new bent parameter path) and chart; regular solutions are merged over runs,
the certificate (:class:`~nbody_eq.homotopy.certificate.Certificate`) is that of the best run.

*Refinement.*  Finite endpoints are refined by Newton on the affine system with residuals
accumulated in extended precision (np.longdouble; in the compiled kernel compensated double-double
sums, at least as accurate); real ones (|Im x| <= ``real_tol`` |x|) are then
refined in real arithmetic the same way.  All tolerances are relative (the forms are scaled, the
unknowns of the callers are O(1)), so the answer does not depend on the units of the data; every one
is a field of the one options object :class:`~nbody_eq.homotopy.options.SolveOptions`, passed down to
the tracker and the endgame.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from nbody_eq.homotopy import kernel, threads
from nbody_eq.homotopy.alpha import AlphaResult, certify_points, distinct_count, proof_of
from nbody_eq.homotopy.blas import single_threaded_blas
from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.endgame import Endpoint, classify, refine
from nbody_eq.homotopy.options import SolveOptions
from nbody_eq.homotopy.orbits import dedupe, jumped, orbit_members, orbits
from nbody_eq.homotopy.system import QuadricSystem, StartSystem, total_degree_start
from nbody_eq.homotopy.tracker import QuadricHomotopy, TrackResult, kernel_homotopy, track_paths

__all__ = ["ParameterStart", "Progress", "QuadricSolveResult", "solve_quadric_system"]

Progress = Callable[[str], None] | None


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
    alpha: AlphaResult | None = None  # α-certificates of the real solutions, row by row (homotopy/alpha.py)
    certify_seconds: float = 0.0  # time spent on the α-certificates (real and complex solutions)

    @property
    def finite_solutions(self) -> np.ndarray:
        return np.vstack([self.real_solutions.astype(complex), self.complex_solutions])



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


def _threads_for(hom, N: int, m: int, opts: SolveOptions) -> int:
    """How many threads track the chunks of this solve: 1 unless
    :func:`~nbody_eq.homotopy.threads.tracker_threads` allows more, there are several chunks and the
    compiled kernel tracks them (then loaded here, in this thread)."""
    n = min(threads.current(), -(-N // opts.chunk))
    base = kernel_homotopy(hom, min(N, opts.chunk), m, opts) if n > 1 else None
    if base is None:
        return 1
    kernel.load()
    base.sparse()  # built once, before the threads share it
    return n


def _track_chunked(hom, X0, chart, opts: SolveOptions, progress: Progress, label: str) -> TrackResult:
    """track_paths over chunks of ``opts.chunk`` paths (on
    :func:`~nbody_eq.homotopy.threads.tracker_threads` threads when the compiled kernel tracks them); one
    TrackResult for all, in the order of the paths."""
    N = len(X0)

    def work(lo: int, hi: int) -> TrackResult:  # re-chosen charts are written into chart's own rows
        return track_paths(hom, X0[lo:hi], chart[lo:hi], opts)

    parts = []
    t0 = last = time.perf_counter()
    for _, hi, part in threads.chunks(work, N, opts.chunk, _threads_for(hom, N, X0.shape[1], opts)):
        parts.append(part)
        now = time.perf_counter()
        if progress and N > opts.chunk and (now - last >= opts.progress_every or hi == N):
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
    tr = _track_chunked(hom, X0, chart, opts, progress, f"attempt {attempt}")
    if progress:
        progress(f"attempt {attempt}: classifying the {len(starts)} path ends (regular, singular, at "
                 "infinity), refining the regular ones and checking for path jumping")
    labels, xs = classify(hom, system, tr, chart, opts)
    retracked, ndup = 0, 0
    sym = system.symmetry
    for rnd in range(opts.retrack_rounds + 1):
        reg = np.nonzero(labels == Endpoint.REGULAR)[0]
        xs[reg], _, _ = refine(system, xs[reg], options=opts, conditioning=False)
        dup = reg[jumped(xs[reg], sym, opts.dedupe_tol)]
        if rnd == 0:
            ndup = len(dup)
        bad = np.concatenate([dup, np.nonzero(labels == Endpoint.FAILED)[0]]).astype(np.int64)
        if bad.size == 0 or rnd == opts.retrack_rounds:
            break
        # re-track with the same homotopy and tighter steps (the bijection start -> end is per homotopy)
        retracked += bad.size
        shrink = opts.retrack_shrink ** (rnd + 1)
        # ... and no early stop near t = 1: a path that settled there on the way to one of two nearby
        # roots may have been handed to the endgame's Newton in the other one's basin
        tighter = opts.replace(h0=opts.h0 / shrink, h_max=opts.h_max / shrink,
                               newton_tol=opts.retrack_newton_tol, endgame_stop=0.0)
        ch2 = np.tile(a, (bad.size, 1))
        tr2 = _track_chunked(hom, X0[bad], ch2, tighter, progress, f"attempt {attempt} re-track")
        labels[bad], xs[bad] = classify(hom, system, tr2, ch2, opts)
    reg = np.nonzero(labels == Endpoint.REGULAR)[0]
    notes = []
    n_jumped = len(jumped(xs[reg], sym, opts.dedupe_tol))
    if n_jumped:
        notes.append(f"{n_jumped} regular endpoints still coincide after re-tracking (path jumping)")
    counts = {e: order * int(np.sum(labels == e)) for e in Endpoint}
    return _RunOutcome(xs[reg], xs[labels == Endpoint.SINGULAR], counts, ndup, retracked, len(starts),
                       tuple(notes))


def _orbit_certificates(system: QuadricSystem, x: np.ndarray, tol: float) -> AlphaResult:
    """The α-certificates of every point of :func:`orbits` (x: one per orbit), in its order.  When the
    sign symmetry maps the forms to ± themselves *exactly* (a sign change is exact in floating point),
    F(s x) = c F(x) and DF(s x) = diag(c) DF(x) diag(s) hold exactly, so β, γ and α of s x are those of
    x and its certified ball is the s-image of x's: one α-test per orbit.  Otherwise every image is
    tested."""
    sym = system.symmetry
    if len(x) == 0:
        return AlphaResult.empty(system.nvar)
    if not sym.acts_on(system.forms, tol=0.0):
        return certify_points(system.forms, orbits(x, sym, tol))
    rows, signs = orbit_members(x, sym, tol)
    rep = certify_points(system.forms, x)
    flip = np.hstack([signs, signs])  # on (Re x, Im x)
    return AlphaResult(rep.alpha[rows], rep.beta[rows], rep.gamma[rows], rep.radius[rows],
                       rep.certified[rows], rep.real[rows], flip * rep.centres[rows])


def solve_quadric_system(
    system: QuadricSystem,
    start: StartSystem | ParameterStart | None = None,
    *,
    seed: int = 0,
    options: SolveOptions | None = None,
    progress: Progress = None,
    method: str = "",
) -> QuadricSolveResult:
    """All isolated solutions of ``system`` by homotopy continuation.

    The system's symmetry is used when the start carries it (one path per orbit).  See the module
    docstring for the method and :class:`~nbody_eq.homotopy.certificate.Certificate` for what
    *complete* certifies.

    Parameters
    ----------
    system : QuadricSystem
        The target.
    start : StartSystem or ParameterStart, optional
        Where the paths start (default: the total-degree start X_k² = X_0²).
    seed : int
        Seed of γ, the charts and the bent parameter paths (the solution set does not depend on it).
    options : SolveOptions, optional
        Step control and thresholds, passed down to the tracker and the endgame.
    progress : callable, optional
        Receives one-line reports (never printed here).
    method : str
        The certificate's description of the start (default: derived from ``start``).

    Returns
    -------
    QuadricSolveResult
        Real, complex and singular solutions (every orbit in full), residuals and the certificate.
    """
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
            if not sym.acts_on(C, tol=opts.symmetry_tol):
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
    reg = dedupe(reg, sym, opts.dedupe_tol)
    if len(reg):
        reg, _, _ = refine(system, reg, iters=3, options=opts, conditioning=False)
        reg = reg[system.residuals(reg).max(axis=1) < opts.refine_tol]
    is_real = np.linalg.norm(reg.imag, axis=1) <= opts.real_tol * np.linalg.norm(reg, axis=1)
    xr = reg[is_real].real.copy()
    if len(xr):
        xr, _, _ = refine(system, xr, iters=3, options=opts, conditioning=False)
        xr = xr[system.residuals(xr).max(axis=1) < opts.refine_tol]
    xc = reg[~is_real]
    # singular endpoints: real points on the components
    sing = best.singular
    sreal = np.zeros((0, nvar))
    if len(sing):
        near = np.linalg.norm(sing.imag, axis=1) <= opts.near_real_tol * np.linalg.norm(sing, axis=1)
        cand = np.vstack([sing[near].real, sing.real]) if near.any() else sing.real
        xsr, _, rc = refine(system, cand, iters=10, lstsq=True, options=opts)
        keep = (system.residuals(xsr).max(axis=1) < opts.refine_tol) & (rc <= opts.rcond_tol)
        sreal = dedupe(xsr[keep], sym, opts.dedupe_tol) if keep.any() else sreal
        sing = dedupe(sing, sym, opts.dedupe_tol)

    c = best.counts
    symmetry_note = f", sign symmetry of order {order} (1/{order} of the paths)" if order > 1 else ""
    cert = Certificate.of_paths(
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
        verified_regular=order * len(reg),
        singular_real_points=len(sreal),
        notes=best.notes,
    )
    tol = opts.dedupe_tol
    xr_full = orbits(xr, sym, tol) if len(xr) else np.zeros((0, nvar))
    xc_full = orbits(xc, sym, tol) if len(xc) else np.zeros((0, nvar), complex)
    # the α-certificates of every finite regular solution, and how many distinct solutions they prove
    t0 = time.perf_counter()
    alpha_real = _orbit_certificates(system, xr, tol)
    both = alpha_real.join(_orbit_certificates(system, xc, tol))
    distinct, _ = distinct_count(both.centres, both.radius)
    cert = dataclasses.replace(cert, certified_distinct=distinct,
                               proof=proof_of(cert.complete, distinct, cert.finite_regular))
    return QuadricSolveResult(
        real_solutions=xr_full,
        complex_solutions=xc_full,
        singular_real=orbits(sreal, sym, tol) if len(sreal) else np.zeros((0, nvar)),
        singular_solutions=orbits(sing, sym, tol) if len(sing) else np.zeros((0, nvar), complex),
        certificate=cert,
        residuals=system.residuals(xr_full).max(axis=1) if len(xr_full) else np.zeros(0),
        alpha=alpha_real,
        certify_seconds=time.perf_counter() - t0,
    )
