"""Certified, vectorised homotopy continuation for the planar equilibrium systems (issue 4).

The system, in x = (c_1, s_1, ..., c_n, s_n), is

    f_i(x) = x^T P_i x = 0            (i = 1..n, P_i real symmetric 2n x 2n)
    g_i(x) = c_i^2 + s_i^2 - 1 = 0    (i = 1..n)

2n quadrics, Bezout number 4^n.

Method
------
*Total-degree homotopy in projective space.*  With the homogenising coordinate x_0 and
X = (x_0, x) the target equations are quadratic forms X^T A_k X (the torque forms do not involve
x_0, the circles are c_i^2 + s_i^2 - x_0^2).  The start system is X_k^2 - x_0^2 = 0 (k = 1..2n),
whose 4^n solutions are (1, +-1, ..., +-1), and

    H(X, t) = (1 - t) * gamma * G(X) + t * F(X),   plus a random affine chart  a . X = 1,

with a random complex gamma.  A parameter homotopy from the special class was not chosen: it needs
a generic *complex* member of the special class with all 4^n solutions known, which is tied to the
block structure, while the total-degree start is structure-free (the interface takes general
symmetric P_i) and on this family has no wasted paths (random members have all 4^n solutions finite).

*Symmetry.*  Every equation is even, so sigma: (x_0, x) -> (x_0, -x) maps H(., t) to itself for all
t and the start solution (1, e) to (1, -e).  Hence the path from (1, -e) is the sigma-image of the
path from (1, e).  Only start points with e_1 = +1 are tracked (4^n / 2 paths); every finite
endpoint x stands for the pair {x, -x}.

*Projective tracking.*  Paths are tracked in projective space on an affine chart a . X = 1; the
chart of a path is re-chosen (a = conj(X)/|X|^2) whenever |X| drifts, so paths going to infinity
stay bounded and simply reach x_0 = 0.

*Tracker.*  All active paths advance together: one RK4 predictor on the Davidenko equation and a
Newton corrector, each stage a single ``np.linalg.solve`` on the stacked (N, 2n+1, 2n+1) Jacobians;
finished / failed paths are masked out (the active set is compressed), step sizes are per path
(grow after consecutive successes, halve on a rejected step).  The last accepted points with
1 - t < 0.1 are kept in a per-path ring buffer (used by the endgame).

*Endgame / classification* (what is decided how):
  1. A path that reaches t = 1 and whose Newton iteration at t = 1 converges with a well
     conditioned Jacobian (rcond > ``rcond_tol``) is *regular*; it is *diverging* (solution at
     infinity) if |x_0| / |X| < ``inf_tol``, else *finite regular*.
  2. Otherwise (the step size collapsed in the endgame zone, or the endpoint is ill-conditioned)
     the checkpoint history decides: |x_0|/|X| decreasing to below ``inf_tol`` (or below
     ``inf_tol_rate`` with d log|x_0| / d log(1 - t) > 0 over the last recorded points) means *diverging*;
     else the affine point is refined with Gauss-Newton (least-squares steps, quadratically
     convergent onto a solution component of constant rank) at t = 1; small residual and small
     rcond means *singular* (positive-dimensional component or multiple root).  Singular
     endpoints are never reported as isolated solutions.
  3. A path whose step size collapsed before the endgame zone, or whose endpoint could not be
     classified, is *failed*.
  Regular endpoints reached by two paths (x_p = +-x_q: at least one jumped) and failed paths are
  re-tracked with the *same* gamma and tighter step control (the start -> end bijection is a
  property of one gamma, so re-tracking a subset with a new gamma would not fill the gap), and if
  problems remain the whole run is repeated with a new random gamma and chart (``max_restarts``);
  regular solutions are merged over runs, the certificate is that of the best run.

*Refinement.*  Finite endpoints are refined by Newton on the affine system with residuals
accumulated in extended precision (np.longdouble) and corrections solved in double precision;
real ones (|Im x| <= ``real_tol`` |x|) are then refined in real arithmetic the same way.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from nbody_eq.homotopy.blas import single_threaded_blas
from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.tracker import REACHED, STALLED, QuadricHomotopy, TrackResult, _solve, track_paths

__all__ = [
    "PlanarSolveResult",
    "Certificate",
    "TrackResult",
    "QuadricHomotopy",
    "track_paths",
    "solve_planar_system",
    "planar_residuals",
    "random_planar_system",
    "block_system",
]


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
# systems
# ----------------------------------------------------------------------------------------------


def _symmetrise(P: np.ndarray) -> np.ndarray:
    P = np.asarray(P, dtype=float)
    if P.ndim != 3 or P.shape[1] != P.shape[2] or P.shape[1] != 2 * P.shape[0]:
        raise ValueError(f"P must have shape (n, 2n, 2n), got {P.shape}")
    return 0.5 * (P + P.transpose(0, 2, 1))


def _target_forms(P: np.ndarray) -> np.ndarray:
    """The 2n quadratic forms A_k on X = (x0, x) of the homogenised target system."""
    n = P.shape[0]
    m = 2 * n + 1
    A = np.zeros((2 * n, m, m))
    A[:n, 1:, 1:] = P
    for i in range(n):
        A[n + i, 1 + 2 * i, 1 + 2 * i] = 1.0
        A[n + i, 2 + 2 * i, 2 + 2 * i] = 1.0
        A[n + i, 0, 0] = -1.0
    return A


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


# ----------------------------------------------------------------------------------------------
# homotopy and batched tracker
# ----------------------------------------------------------------------------------------------

# ----------------------------------------------------------------------------------------------
# endpoint processing
# ----------------------------------------------------------------------------------------------


def _affine_eval(Ps: np.ndarray, x: np.ndarray, extended: bool = False):
    """Affine system f (N, 2n) and Jacobian (N, 2n, 2n) at x (N, 2n); Ps (n, 2n, 2n)."""
    n = Ps.shape[0]
    if extended:
        xe = x.astype(np.clongdouble)
        Pe = Ps.astype(np.longdouble)
        Px = np.einsum("iab,kb->kia", Pe, xe)
        f_t = np.einsum("kia,ka->ki", Px, xe)
        c, s = xe[:, 0::2], xe[:, 1::2]
        g = c * c + s * s - 1
        F = np.hstack([f_t, g])
        F = F.astype(complex) if np.iscomplexobj(x) else F.real.astype(float)
        return F, None
    Px = np.einsum("iab,kb->kia", Ps, x)
    f_t = np.einsum("kia,ka->ki", Px, x)
    c, s = x[:, 0::2], x[:, 1::2]
    g = c * c + s * s - 1
    J = np.zeros((x.shape[0], 2 * n, 2 * n), dtype=x.dtype)
    J[:, :n, :] = 2 * Px
    idx = np.arange(n)
    J[:, n + idx, 2 * idx] = 2 * c
    J[:, n + idx, 2 * idx + 1] = 2 * s
    return np.hstack([f_t, g]), J


def _rcond(J: np.ndarray) -> np.ndarray:
    if len(J) == 0:
        return np.zeros(0)
    sv = np.linalg.svd(J, compute_uv=False)
    return sv[:, -1] / np.maximum(sv[:, 0], 1e-300)


def _refine(Ps: np.ndarray, x: np.ndarray, iters: int = 6, lstsq: bool = False):
    """Newton (or Gauss-Newton with ``lstsq``) on the affine system; final residuals in extended
    precision.  Returns refined x, last relative correction, rcond of the Jacobian."""
    x = x.copy()
    last = np.full(len(x), np.inf)
    for k in range(iters):
        F, J = _affine_eval(Ps, x)
        if k >= iters - 2:  # extended-precision residual for the last corrections
            F, _ = _affine_eval(Ps, x, extended=True)
        if lstsq:
            # min-norm Gauss-Newton step via pseudo-inverse (batched SVD)
            U, S, Vh = np.linalg.svd(J)
            cut = S > 1e-10 * S[:, :1]
            Sinv = np.where(cut, 1.0 / np.where(cut, S, 1.0), 0.0)
            UhF = np.einsum("kba,kb->ka", U.conj(), F)
            d = -np.einsum("kba,kb->ka", Vh.conj(), Sinv * UhF)
        else:
            d, ok = _solve(J, -F)
            d = np.where(ok[:, None], d, 0)
            if not ok.all():
                last[~ok] = np.inf
        x = x + d
        last = np.linalg.norm(d, axis=1) / np.maximum(np.linalg.norm(x, axis=1), 1e-300)
    _, J = _affine_eval(Ps, x)
    return x, last, _rcond(J)


def _pair_duplicates(x: np.ndarray, tol: float) -> np.ndarray:
    """Indices p such that x_p coincides with +-x_q for some q != p (both members flagged)."""
    N = len(x)
    if N == 0:
        return np.zeros(0, dtype=np.int64)
    Z = np.vstack([x, -x])
    E = np.hstack([Z.real, Z.imag])
    scale = max(1.0, float(np.max(np.linalg.norm(E, axis=1))))
    pairs = cKDTree(E).query_pairs(tol * scale, output_type="ndarray")
    bad = set()
    for a, b in pairs:
        pa, pb = a % N, b % N
        if pa != pb:
            bad.add(pa)
            bad.add(pb)
    return np.array(sorted(bad), dtype=np.int64)


def _dedupe(x: np.ndarray, tol: float, symmetric: bool = True) -> np.ndarray:
    """Unique representatives (up to sign if ``symmetric``) of rows of x."""
    if len(x) == 0:
        return x
    Z = np.vstack([x, -x]) if symmetric else x
    E = np.hstack([Z.real, Z.imag]) if np.iscomplexobj(Z) else Z
    scale = max(1.0, float(np.max(np.linalg.norm(E, axis=1))))
    pairs = cKDTree(E).query_pairs(tol * scale, output_type="ndarray")
    N = len(x)
    parent = np.arange(N)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in pairs:
        ra, rb = find(a % N), find(b % N)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    keep = np.array([find(i) == i for i in range(N)])
    return x[keep]


def _with_mirrors(x: np.ndarray) -> np.ndarray:
    return np.vstack([x, -x]) if len(x) else x


@dataclass
class _RunOutcome:
    regular: np.ndarray  # complex (k, 2n) finite regular, one per tracked path (after dedupe of jumps)
    singular: np.ndarray
    n_regular: int
    n_singular: int
    n_diverging: int
    n_failed: int
    n_duplicates: int
    retracked: int
    paths: int
    notes: list


def _classify(hom, Ps, tr: TrackResult, chart, *, rcond_tol, inf_tol, inf_tol_rate, refine_tol):
    """Classify tracked endpoints. Returns labels (N,) in {'reg','sing','inf','fail'} and x (N, 2n)."""
    N, m = tr.X.shape
    labels = np.full(N, "fail", dtype=object)
    xs = np.full((N, m - 1), np.nan + 0j)
    X = tr.X
    nX = np.linalg.norm(X, axis=1)
    x0rel = np.abs(X[:, 0]) / np.maximum(nX, 1e-300)

    # 1. reached t = 1: Newton at t = 1 in projective chart, check conditioning
    reached = np.where(tr.status == REACHED)[0]
    cand = []
    if reached.size:
        Y = X[reached].copy()
        ones = np.ones(len(reached))
        for _ in range(3):
            H, J, _ = hom.evaluate(Y, ones, chart[reached])
            d, ok = _solve(J, -H)
            Y = Y + np.where(ok[:, None], d, 0)
        nd = np.linalg.norm(d, axis=1) / np.linalg.norm(Y, axis=1)
        H, J, _ = hom.evaluate(Y, ones, chart[reached])
        rc = _rcond(J)
        good = ok & (nd < 1e-10) & (rc > rcond_tol)
        X[reached[good]] = Y[good]
        x0r = np.abs(Y[:, 0]) / np.linalg.norm(Y, axis=1)
        inf_ = good & (x0r < inf_tol)
        labels[reached[inf_]] = "inf"
        fin = reached[good & ~inf_]
        labels[fin] = "reg"
        xs[fin] = X[fin, 1:] / X[fin, :1]
        cand = list(reached[~good])
    cand = np.array(sorted(cand + list(np.where(tr.status == STALLED)[0])), dtype=np.int64)

    # 2. endgame candidates: convergence-rate test of x0 -> 0 against 1 - t over the last points
    if cand.size:
        hist = tr.history[cand]  # (c, K, m)
        r = 1.0 - tr.history_t[cand]
        hx0 = np.abs(hist[:, :, 0]) / np.linalg.norm(hist, axis=2)
        last_x0 = x0rel[cand]
        for j, p in enumerate(cand):
            fin = np.isfinite(hx0[j]) & (r[j] > 0)
            h, rr = hx0[j][fin], r[j][fin]
            diverge = last_x0[j] < inf_tol
            if not diverge and len(h) >= 4 and last_x0[j] < inf_tol_rate and rr[0] > 10 * rr[-1]:
                # slopes d log|x0| / d log(1 - t) between consecutive points: x0 ~ (1 - t)^w, w > 0
                slopes = np.diff(np.log(np.maximum(h, 1e-300))) / np.diff(np.log(rr))
                diverge = bool(np.all(slopes[-3:] > 0.05))
            if diverge:
                labels[p] = "inf"
        rest = cand[labels[cand] != "inf"]
        if rest.size:
            xa = X[rest, 1:] / X[rest, :1]
            xr, last, rc = _refine(Ps, xa, iters=8, lstsq=True)
            res = planar_residuals(Ps, xr).max(axis=1)
            okr = np.isfinite(res) & (res < refine_tol)
            xs[rest] = xr
            labels[rest[okr & (rc <= rcond_tol)]] = "sing"
            # a well-conditioned point with tiny residual: regular after all (slow convergence only)
            labels[rest[okr & (rc > rcond_tol)]] = "reg"
    return labels, xs


def _run(P, Ps, A, rng, *, half_starts, opts, notes, retrack_rounds=2):
    n = Ps.shape[0]
    m = 2 * n + 1
    gamma = np.exp(2j * np.pi * rng.random())
    a = rng.standard_normal(m) + 1j * rng.standard_normal(m)
    a /= np.linalg.norm(a)
    hom = QuadricHomotopy(A, gamma)
    S = half_starts
    X0 = S / (S @ a)[:, None]
    chart = np.tile(a, (len(S), 1))
    trk = {k: opts[k] for k in ("h0", "h_max", "h_min", "newton_tol", "max_newton") if k in opts}
    tr = track_paths(hom, X0, chart, **trk)
    cls = dict(
        rcond_tol=opts["rcond_tol"],
        inf_tol=opts["inf_tol"],
        inf_tol_rate=opts["inf_tol_rate"],
        refine_tol=opts["refine_tol"],
    )
    labels, xs = _classify(hom, Ps, tr, chart, **cls)
    retracked = 0
    ndup = 0
    for rnd in range(retrack_rounds + 1):
        reg = np.where(labels == "reg")[0]
        xr, _, _ = _refine(Ps, xs[reg]) if reg.size else (xs[reg], None, None)
        xs[reg] = xr
        dup = reg[_pair_duplicates(xr, opts["dedupe_tol"])]
        if rnd == 0:
            ndup = len(dup)
        bad = np.concatenate([dup, np.where(labels == "fail")[0]]).astype(np.int64)
        if bad.size == 0 or rnd == retrack_rounds:
            break
        # re-track with the same gamma and tighter steps (the bijection start -> end is per gamma)
        retracked += bad.size
        shrink = 10.0 ** (rnd + 1)
        trk2 = dict(trk, h0=opts["h0"] / shrink, h_max=opts["h_max"] / shrink, newton_tol=1e-8)
        ch2 = np.tile(a, (bad.size, 1))
        tr2 = track_paths(hom, X0[bad], ch2, **trk2)
        l2, x2 = _classify(hom, Ps, tr2, ch2, **cls)
        labels[bad] = l2
        xs[bad] = x2
    reg = np.where(labels == "reg")[0]
    dup = reg[_pair_duplicates(xs[reg], opts["dedupe_tol"])]
    ndup_final = len(dup)
    if ndup_final:
        notes.append(f"{ndup_final} regular endpoints still coincide after re-tracking (path jumping)")
    sing = np.where(labels == "sing")[0]
    return _RunOutcome(
        regular=xs[reg],
        singular=xs[sing],
        n_regular=2 * len(reg),
        n_singular=2 * len(sing),
        n_diverging=2 * int(np.sum(labels == "inf")),
        n_failed=2 * int(np.sum(labels == "fail")),
        n_duplicates=ndup,
        retracked=retracked,
        paths=len(S),
        notes=notes,
    )


DEFAULTS = dict(
    h0=0.05,
    h_max=0.2,
    h_min=1e-13,
    newton_tol=1e-6,
    max_newton=3,
    rcond_tol=1e-9,
    inf_tol=1e-8,
    inf_tol_rate=1e-3,
    refine_tol=1e-10,
    dedupe_tol=1e-7,
)


def solve_planar_system(
    P: np.ndarray,
    *,
    seed: int = 0,
    tol: float = 1e-10,
    real_tol: float = 1e-8,
    max_restarts: int = 2,
    options: dict | None = None,
    progress: Callable[[str], None] | None = None,
) -> PlanarSolveResult:
    """All isolated solutions of x^T P_i x = 0, c_i^2 + s_i^2 = 1 (i = 1..n) by homotopy continuation.

    ``P`` (n, 2n, 2n) real, symmetrised here.  ``tol``: relative residual every returned solution
    must meet.  ``real_tol``: a refined solution is real when |Im x| <= real_tol |x|.
    See the module docstring for the method and the certificate semantics.
    """
    with single_threaded_blas():
        return _solve_planar(P, seed=seed, tol=tol, real_tol=real_tol, max_restarts=max_restarts,
                             options=options, progress=progress)


def _solve_planar(P, *, seed, tol, real_tol, max_restarts, options, progress) -> PlanarSolveResult:
    Ps = _symmetrise(P)
    n = Ps.shape[0]
    A = _target_forms(Ps)
    opts = dict(DEFAULTS)
    opts["refine_tol"] = tol
    if options:
        opts.update(options)
    rng = np.random.default_rng(seed)
    bezout = 4**n
    hom0 = QuadricHomotopy(A, 1.0)
    starts = hom0.start_solutions(half=True)
    best: _RunOutcome | None = None
    all_regular = []
    restarts = 0
    notes: list[str] = []
    for attempt in range(max_restarts + 1):
        run_notes: list[str] = []
        out = _run(P, Ps, A, rng, half_starts=starts, opts=opts, notes=run_notes)
        all_regular.append(out.regular)
        total = out.n_regular + out.n_singular + out.n_diverging
        ok = out.n_failed == 0 and total == bezout and not run_notes
        if progress:
            progress(f"attempt {attempt}: reg={out.n_regular} sing={out.n_singular} inf={out.n_diverging} "
                     f"fail={out.n_failed}")
        if best is None or ok or (out.n_failed + abs(bezout - total)) < (
            best.n_failed + abs(bezout - best.n_regular - best.n_singular - best.n_diverging)
        ):
            best = out
            notes = run_notes
        if ok:
            break
        restarts += 1
    assert best is not None
    restarts = min(restarts, max_restarts)

    # merge regular solutions over runs, dedupe up to sign, split real / complex
    reg = np.vstack(all_regular) if all_regular else np.zeros((0, 2 * n), complex)
    reg = _dedupe(reg, opts["dedupe_tol"]) if len(reg) else reg
    if len(reg):
        reg, _, _ = _refine(Ps, reg, iters=3)
        res = planar_residuals(Ps, reg).max(axis=1)
        reg = reg[res < tol]
    is_real = np.linalg.norm(reg.imag, axis=1) <= real_tol * np.linalg.norm(reg, axis=1)
    xr = reg[is_real].real.copy()
    if len(xr):
        xr, _, _ = _refine(Ps, xr, iters=3)
        rres = planar_residuals(Ps, xr).max(axis=1)
        xr = xr[rres < tol]
    xc = reg[~is_real]
    # singular endpoints: real points on the components
    sing = best.singular
    sreal = np.zeros((0, 2 * n))
    if len(sing):
        near = np.linalg.norm(sing.imag, axis=1) <= 1e-6 * np.linalg.norm(sing, axis=1)
        cand = np.vstack([sing[near].real, sing.real]) if near.any() else sing.real
        xsr, _, rc = _refine(Ps, cand, iters=10, lstsq=True)
        rres = planar_residuals(Ps, xsr).max(axis=1)
        keep = (rres < tol) & (rc <= opts["rcond_tol"])
        sreal = _dedupe(xsr[keep], opts["dedupe_tol"]) if keep.any() else sreal
        sing = _dedupe(sing, opts["dedupe_tol"])

    cert = Certificate(
        bezout=bezout,
        paths_tracked=best.paths,
        finite_regular=best.n_regular,
        singular=best.n_singular,
        diverging=best.n_diverging,
        failed=best.n_failed,
        retracked=best.retracked,
        duplicates=best.n_duplicates,
        restarts=restarts,
        seed=seed,
        method="total-degree projective homotopy, gamma trick, +-symmetry (half the paths), "
        "RK4 + Newton, endgame = rcond + x0 convergence-rate test, Gauss-Newton on singular ends",
    )
    total = cert.finite_regular + cert.singular + cert.diverging
    reasons = list(notes)
    if cert.failed:
        reasons.append(f"{cert.failed} paths failed after re-tracking")
    if total != bezout:
        reasons.append(f"finite_regular + singular + diverging = {total} != bezout {bezout}")
    if 2 * len(reg) != cert.finite_regular and not reasons:
        reasons.append(f"{2 * len(reg)} distinct verified regular solutions != {cert.finite_regular} paths")
    cert.complete = not reasons
    if cert.singular:
        reasons.append(
            f"{cert.singular} singular endpoints (positive-dimensional components or multiple roots); "
            f"{len(sreal)} real points on them, reported as continua, not as isolated solutions"
        )
    cert.reason = "; ".join(reasons) if reasons else "all paths accounted for"
    xr_full = _with_mirrors(xr) if len(xr) else np.zeros((0, 2 * n))
    return PlanarSolveResult(
        n=n,
        real_solutions=xr_full,
        complex_solutions=_with_mirrors(xc) if len(xc) else np.zeros((0, 2 * n), complex),
        singular_real=_with_mirrors(sreal) if len(sreal) else np.zeros((0, 2 * n)),
        singular_solutions=_with_mirrors(sing) if len(sing) else np.zeros((0, 2 * n), complex),
        certificate=cert,
        residuals=planar_residuals(Ps, xr_full).max(axis=1) if len(xr_full) else np.zeros(0),
    )

