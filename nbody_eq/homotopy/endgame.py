"""The endgame: what a tracked path's end is, decided at and around t = 1.

*Classification* (:func:`classify`; what is decided how):
  1. A path that reaches t = 1 and whose Newton iteration at t = 1 converges with a well
     conditioned Jacobian (rcond > ``rcond_tol``) is *regular*; it is *diverging* (solution at
     infinity) if |x_0| / |X| < ``inf_tol``, else *finite regular*.
  2. Otherwise (the step size collapsed in the endgame zone, or the endpoint is ill-conditioned)
     the checkpoint history decides: |x_0|/|X| below ``inf_tol_rate`` (numerically at infinity:
     the callers' unknowns are O(1)), or falling as a steady power of (1 − t) over the last
     recorded points, means *diverging*; a candidate *receding* (the test of 4. below, with
     |x_0| / |X| < ``finite_x0``) without a steady power yet goes to the loops of 3. first, and only
     if they leave it undecided on to what follows (hinged-panels' paths to infinity with cycle
     number 3 stall at 1 − t ~ 1e-9 with |x_0| / |X| ~ 2e-3 and slopes still growing to 1/3, where
     Gauss–Newton at t = 1 finds small residuals near the isotropic cone at infinity); else the affine
     point is refined with Gauss–Newton (least-squares steps onto a solution component of constant
     rank, :func:`refine`) at t = 1; small residual and small rcond means *singular*
     (positive-dimensional component or multiple root).  Singular endpoints are never reported as
     isolated solutions.
  3. A path still unclassified — typically its step size collapsed in round-off near a singular end
     (at infinity the Jacobian degenerates as x_0 -> 0) before the tests of 2. could decide — gets
     the *Cauchy-loop endgame* (:func:`cauchy_loops`): from its recorded endgame points (a
     geometric sequence in 1 − t) it is tracked around t = 1 in complex t until it closes; the cycle
     number c and the winding number k of x_0 in a fixed chart (the argument principle: x_0 has k
     zeros in the disc of the Puiseux parameter (1 − t)^(1/c)) are computed at successive radii and
     decide once two agree: k >= 1 *diverging* (x_0 ~ (1 − t)^(k/c)), k = 0 finite — the Cauchy
     integral of the loop, refined by Gauss–Newton at t = 1, is *singular* or *regular* as in 2.
  4. A path the loops leave undecided whose step collapsed within ``loop_zone`` of t = 1 numerically
     at infinity (|x_0| / |X| < ``inf_tol_rate``: no real solution lives there, the callers' unknowns
     are O(1)) and *receding* — |x_0| / |X| falling at every one of its last ``power_points`` recorded
     points, with slopes d log|x_0| / d log(1 − t) above ``power_min``, over a factor ``power_span`` in
     1 − t — is *diverging*: the rule of 2. for a stalled end, which it only misses by dying just outside
     ``stall_zone``, with the fall required besides (a nearly degenerate target, such as a heavy bus
     with light appendages, has complex solutions of |x| ~ 1e10 whose paths die there; their slopes
     wander between 2 and 2.5, too unsteady for the power-law test).
  5. A path whose endpoint could not be classified by any of these (for instance its step size
     collapsed before the endgame zone) is *failed*.

Every threshold is a field of :class:`~nbody_eq.homotopy.options.SolveOptions`.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from nbody_eq.homotopy import kernel
from nbody_eq.homotopy.options import RCOND_BOUND_MARGIN, TINY, SolveOptions
from nbody_eq.homotopy.system import QuadricSystem
from nbody_eq.homotopy.tracker import (
    AT_INFINITY,
    REACHED,
    STALLED,
    QuadricHomotopy,
    TrackResult,
    solve_batched,
    track_paths,
)


class Endpoint(IntEnum):
    """How a tracked path ended (after the endgame)."""

    REGULAR = 0  # finite, nonsingular: an isolated solution
    SINGULAR = 1  # finite, singular Jacobian: a multiple root or a point of a positive-dimensional set
    DIVERGING = 2  # x_0 -> 0: a solution at infinity
    FAILED = 3  # not classified



def rcond(J: np.ndarray) -> np.ndarray:
    """Reciprocal condition number of each Jacobian after scaling its rows to unit norm, so that the
    regular / singular decision does not depend on how the equations are scaled."""
    if len(J) == 0:
        return np.zeros(0)
    rows = np.linalg.norm(J, axis=2, keepdims=True)
    sv = np.linalg.svd(J / np.where(rows > 0, rows, 1.0), compute_uv=False)
    return sv[:, -1] / np.maximum(sv[:, 0], TINY)


def refine(system: QuadricSystem, x: np.ndarray, iters: int = 6, lstsq: bool = False,
           options: SolveOptions | None = None,
           conditioning: bool = True) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton (or Gauss–Newton with ``lstsq``) on the affine system, the last two residuals in
    extended precision.

    Parameters
    ----------
    system : QuadricSystem
        The system, in affine coordinates x (X = (1, x)).
    x : (k, nvar) array
        Points to refine (real or complex; the arithmetic follows their dtype).
    iters : int
        Newton steps.
    lstsq : bool
        Min-norm Gauss–Newton steps (pseudo-inverse, singular values below ``options.pinv_cut`` times
        the largest dropped): converges onto a solution component of constant rank.
    options : SolveOptions, optional
        Supplies ``pinv_cut`` and the kernel choice (default ``SolveOptions()``).  Newton steps go to
        the compiled kernel when :meth:`QuadricSystem.compiled` says so (the extended residuals then in
        compensated double-double arithmetic instead of np.longdouble).
    conditioning : bool
        Whether to compute the Jacobian's rcond at the result (a batched SVD); False: nan.

    Returns
    -------
    x : (k, nvar) array
        The refined points.
    last : (k,) array
        The last correction relative to |x|.
    rcond : (k,) array
        The Jacobian's reciprocal condition number at x (:func:`rcond`; nan without ``conditioning``).
    """
    opts = options or SolveOptions()
    if len(x) == 0:
        return x.copy(), np.full(0, np.inf), np.zeros(0)
    if not lstsq and system.compiled(len(x), opts):
        x, last = kernel.refine(system.sparse, x, iters)
    else:
        x, last = _refine_numpy(system, x, iters, lstsq, opts.pinv_cut)
    if not conditioning:
        return x, last, np.full(len(x), np.nan)
    _, J = system.affine(x)
    return x, last, rcond(J)


def _refine_numpy(system: QuadricSystem, x: np.ndarray, iters: int, lstsq: bool,
                  cut_tol: float) -> tuple[np.ndarray, np.ndarray]:
    """:func:`refine`'s steps in numpy (residuals of the last two in np.longdouble)."""
    x = x.copy()
    last = np.full(len(x), np.inf)
    for k in range(iters):
        F, J = system.affine(x)
        if k >= iters - 2:
            F, _ = system.affine(x, extended=True)
        if lstsq:  # min-norm Gauss–Newton step via the pseudo-inverse (batched SVD)
            U, S, Vh = np.linalg.svd(J)
            cut = S > cut_tol * S[:, :1]
            Sinv = np.where(cut, 1.0 / np.where(cut, S, 1.0), 0.0)
            UhF = np.einsum("kba,kb->ka", U.conj(), F)
            d = -np.einsum("kba,kb->ka", Vh.conj(), Sinv * UhF)
        else:
            d, ok = solve_batched(J, -F)
            d = np.where(ok[:, None], d, 0)
        x = x + d
        last = np.linalg.norm(d, axis=1) / np.maximum(np.linalg.norm(x, axis=1), TINY)
    return x, last



def classify(hom, system: QuadricSystem, tr: TrackResult, chart: np.ndarray,
             opts: SolveOptions) -> tuple[np.ndarray, np.ndarray]:
    """How every tracked path ended (see the module docstring for what is decided how).

    Parameters
    ----------
    hom : QuadricHomotopy
        The homotopy the paths were tracked on (Newton and Cauchy loops at t = 1 run on it).
    system : QuadricSystem
        The target (Gauss–Newton on singular ends runs on its affine form).
    tr : TrackResult
        The tracker's result.
    chart : (N, m) array
        The paths' affine charts as the tracker left them.
    opts : SolveOptions
        The thresholds.

    Returns
    -------
    labels : (N,) int8 array
        Endpoint values.
    xs : (N, nvar) complex array
        Affine endpoints (nan where none: diverging and failed paths).
    """
    N, m = tr.X.shape
    labels = np.full(N, Endpoint.FAILED, dtype=np.int8)
    xs = np.full((N, m - 1), np.nan + 0j)
    X = tr.X.copy()
    x0rel = np.abs(X[:, 0]) / np.maximum(np.linalg.norm(X, axis=1), TINY)

    # 1. reached t = 1: Newton at t = 1 in the projective chart, then the conditioning decides
    reached = np.nonzero(tr.status == REACHED)[0]
    cand = np.zeros(0, dtype=np.int64)
    if reached.size:
        Y, nd, ok, well = _newton_at_one(hom, X[reached], chart[reached], opts)
        good = ok & (nd < opts.endpoint_newton_tol) & well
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
    loop_first = []  # candidates receding towards infinity without a steady power yet
    if cand.size:
        for p, h, rr in _x0_histories(tr, cand):
            # numerically at infinity: |x| > 1 / inf_tol_rate (the callers' unknowns are O(1): unit
            # vectors, points on circles; nothing real lives there)
            diverge = x0rel[p] < opts.inf_tol_rate
            if not diverge and len(h) >= 4 and x0rel[p] < opts.finite_x0:
                # slopes d log|x0| / d log(1 - t) between consecutive points: x0 ~ (1 - t)^w, w > 0, steady
                # over the recorded points (a finite end has x0 -> const, slopes -> 0, not steady); a
                # slow power (small w) may leave |x0| far from 0 at the last point
                _, slopes = _last_slopes(h, rr, 4, opts)
                if slopes is not None:
                    diverge = bool(np.all(slopes > opts.power_min)
                                   and np.ptp(slopes) <= 2 * opts.power_spread * np.mean(slopes))
            if diverge:
                labels[p] = Endpoint.DIVERGING
            elif x0rel[p] < opts.finite_x0 and _receding(h, rr, opts):
                loop_first.append(p)  # falling, but not yet as a steady power: the loops decide
        rest = np.setdiff1d(cand[labels[cand] != Endpoint.DIVERGING], loop_first)
        if rest.size:
            _settle(system, rest, X[rest, 1:] / X[rest, :1], labels, xs, opts)

    # 3. still unclassified (the step size collapsed near a singular end, or the tests above could not
    # decide): Cauchy loops around t = 1 from the recorded points of the path's endgame
    todo = np.nonzero((labels == Endpoint.FAILED) & (1.0 - tr.t < opts.loop_zone))[0]
    if todo.size and opts.loop_radii:
        lab, xl = _loop_endgame(hom, system, tr, todo, opts)
        labels[todo], xs[todo] = lab, xl
    # ... a receding candidate the loops leave undecided is settled at t = 1 as any other candidate
    loop_first = np.array(loop_first, dtype=np.int64)
    unsettled = loop_first[labels[loop_first] == Endpoint.FAILED]
    if unsettled.size:
        _settle(system, unsettled, X[unsettled, 1:] / X[unsettled, :1], labels, xs, opts)

    # 4. still undecided within loop_zone of t = 1, numerically at infinity and receding (x0 falling at
    # each of the last power_points distinct recorded points): diverging
    left = np.nonzero((labels == Endpoint.FAILED) & (1.0 - tr.t < opts.loop_zone)
                      & (x0rel < opts.inf_tol_rate))[0]
    for p, h, rr in _x0_histories(tr, left):
        if _receding(h, rr, opts):
            labels[p] = Endpoint.DIVERGING
    return labels, xs


def _x0_histories(tr: TrackResult, idx: np.ndarray):
    """For each path p of ``idx``: p, |x_0| / |X| at its recorded endgame points and their 1 − t (the
    finite points with t < 1, oldest first)."""
    if not len(idx):
        return
    hist = tr.history[idx]
    r = 1.0 - tr.history_t[idx]
    hx0 = np.abs(hist[:, :, 0]) / np.linalg.norm(hist, axis=2)
    for j, p in enumerate(idx):
        fin = np.isfinite(hx0[j]) & (r[j] > 0)
        yield p, hx0[j][fin], r[j][fin]


def _receding(h: np.ndarray, r: np.ndarray, opts: SolveOptions) -> bool:
    """Whether |x_0| / |X| (``h``, at 1 − t = ``r``, oldest first) falls at each of the last
    ``power_points`` distinct recorded points, with slopes d log|x_0| / d log(1 − t) above ``power_min``,
    over a factor ``power_span`` in 1 − t (:func:`_last_slopes`)."""
    last, slopes = _last_slopes(h, r, opts.power_points, opts)
    return bool(slopes is not None and np.all(last > 0) and np.all(slopes > opts.power_min))


def _last_slopes(h: np.ndarray, r: np.ndarray, k: int,
                 opts: SolveOptions) -> tuple[np.ndarray, np.ndarray | None]:
    """A path's |x_0| / |X| ``h`` at its recorded points (finite, oldest first) with 1 − t = ``r``: the
    last ``k`` distinct points' h (consecutive points whose log(1 − t) differ by less than
    ``distinct_log_step`` are one) and the slopes d log h / d log(1 − t) between them, or None when there
    are fewer than k or they span less than a factor ``power_span`` in 1 − t."""
    if len(h) < k:
        return h, None
    keep = np.concatenate([[True], np.diff(np.log(r)) < -opts.distinct_log_step])
    h, r = h[keep], r[keep]
    if len(h) < k or r[-k] < opts.power_span * r[-1]:
        return h, None
    return h[-k:], np.diff(np.log(np.maximum(h[-k:], TINY))) / np.diff(np.log(r[-k:]))


def well_conditioned(inverse_frobenius: np.ndarray, m: int, tol: float,
                     jacobians: Callable[[np.ndarray], np.ndarray]) -> np.ndarray:
    """Whether :func:`rcond` > ``tol`` for m × m matrices given ‖R⁻¹‖_F of their row-scaled forms R (−1:
    singular; :func:`~nbody_eq.homotopy.kernel.rcond_bounds`): decided by the bounds where they clear
    ``tol`` by RCOND_BOUND_MARGIN, else by the SVD of ``jacobians(rows)`` (the matrices of those rows)."""
    lo, hi = kernel.rcond_bounds(inverse_frobenius, m)
    well = lo > RCOND_BOUND_MARGIN * tol
    unsure = np.nonzero(~well & (hi * RCOND_BOUND_MARGIN > tol))[0]
    if unsure.size:
        well[unsure] = rcond(jacobians(unsure)) > tol
    return well


def _newton_at_one(hom, X: np.ndarray, chart: np.ndarray,
                   opts: SolveOptions) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Three Newton steps at t = 1 from the ends X of paths that reached it, on their charts: the points,
    the last update relative to |X|, whether the last step's system was regular, and whether the Jacobian
    at the point is well conditioned (:func:`rcond` > ``rcond_tol``).  Compiled when the kernel is chosen;
    there the conditioning is decided by the bounds e <= rcond <= m e of
    :func:`~nbody_eq.homotopy.kernel.rcond_bounds` wherever they lie clear of ``rcond_tol`` (by the
    factor RCOND_BOUND_MARGIN, far above their round-off) and by the SVD of :func:`rcond` elsewhere, so
    the decision is the SVD's."""
    N, m = X.shape
    ones = np.ones(N)
    compiled = kernel.choose(opts.kernel, N * m * m, opts.kernel_min_work) == "numba"
    if isinstance(hom, QuadricHomotopy) and compiled:
        Y, nd, ok, inv = kernel.newton_at(hom.sparse(), X, ones, chart, 3)

        def jacobians(rows: np.ndarray) -> np.ndarray:
            return hom.evaluate(Y[rows], ones[rows], chart[rows])[1]

        return Y, nd, ok, well_conditioned(inv, m, opts.rcond_tol, jacobians)
    Y = X.copy()
    ok = np.ones(N, dtype=bool)
    for _ in range(3):
        H, J, _ = hom.evaluate(Y, ones, chart)
        d, ok = solve_batched(J, -H)
        Y = Y + np.where(ok[:, None], d, 0)
    nd = np.linalg.norm(d, axis=1) / np.linalg.norm(Y, axis=1)
    _, J, _ = hom.evaluate(Y, ones, chart)
    return Y, nd, ok, rcond(J) > opts.rcond_tol


def _loop_endgame(hom, system: QuadricSystem, tr: TrackResult, idx: np.ndarray, opts: SolveOptions):
    """Cauchy-loop endgame (:func:`cauchy_loops`) for the paths ``idx``.

    Only paths that came within ``loop_zone`` of t = 1 are looped.  Loops are run at the recorded
    endgame points of each path, smallest 1 − t first (at least
    ``loop_min_ratio`` times the last 1 − t reached: the last points of a path dying in round-off are not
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
    usable = np.isfinite(rs) & (rs >= opts.loop_min_ratio * r_last[:, None]) & (rs > 0)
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
        L = cauchy_loops(hom, tr.history[idx[go], col[go]], rj[go], opts)
        cur = np.zeros((n_idx, 3))
        cur[go] = np.stack([L.cycle, L.winding, L.x0_mean], axis=1)
        if prev is not None and prev_X is not None:
            same = (cur[go, 0] > 0) & (cur[go, 0] == prev[go, 0]) & (cur[go, 1] == prev[go, 1])
            inf = go[same & (cur[go, 1] >= 1) & (cur[go, 2] <= opts.loop_x0_mean)]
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
    xr, _, rc = refine(system, x, iters=8, lstsq=True, options=opts)
    res = system.residuals(xr).max(axis=1)
    okr = np.isfinite(res) & (res < opts.refine_tol)
    xs[idx] = xr
    labels[idx[okr & (rc <= opts.rcond_tol)]] = Endpoint.SINGULAR
    labels[idx[okr & (rc > opts.rcond_tol)]] = Endpoint.REGULAR



# ------------------------------------------------------------------------------------- Cauchy loops
# Cauchy loops around t = 1: a path's Puiseux series x(t) = Σ a_k (1 - t)^(k/c) is analytic in
# s = (1 - t)^(1/c); tracked once around the circle |1 - t| = r it returns to its start after exactly
# c turns (the cycle number).  In a fixed generic affine chart the homogenising coordinate x_0(s) is
# analytic in |s| <= r^(1/c) and, by the argument principle, its winding number k about 0 over the c
# turns counts its zeros there: k >= 1 with the only singular point at s = 0 means x_0 -> 0 as
# (1 - t)^(k/c) (a solution at infinity, valuation k/c), k = 0 a finite endpoint (x_0(0) != 0).
# (the loops' step control and thresholds: SolveOptions.loop_*)


class _Circle:
    """The homotopy along t(σ) = 1 − r e^{2πiσ}, σ in [0, 1]: one turn about t = 1 at radius r (one per
    path).  ``loop_of`` and ``r`` tell the tracker what it is, so that the compiled kernel can track it."""

    def __init__(self, hom, r: np.ndarray):
        self.loop_of, self.r = hom, np.asarray(r, dtype=float)

    def evaluate_rows(self, X, sigma, chart, idx):
        e = np.exp(2j * np.pi * np.asarray(sigma))
        r = self.r[idx]
        H, J, Ht = self.loop_of.evaluate(X, 1.0 - r * e, chart)
        return H, J, Ht * (-2j * np.pi * r * e)[:, None]


@dataclass(frozen=True, eq=False)
class LoopResult:
    """Cauchy loops of N paths: cycle number c (0: unknown), winding k of x_0 over the c turns,
    |mean of x_0| / mean |x_0| over the loop (the Cauchy integral of x_0 at t = 1, relative), and
    the Cauchy integral of X (fixed chart) — the endpoint estimate of a finite path."""

    cycle: np.ndarray
    winding: np.ndarray
    x0_mean: np.ndarray
    X_mean: np.ndarray


def cauchy_loops(hom, X: np.ndarray, r: np.ndarray, options: SolveOptions | None = None) -> LoopResult:
    """Track points on their paths around t = 1 until each loop closes, and count the winding of x_0.

    Parameters
    ----------
    hom : QuadricHomotopy
        The homotopy (evaluated at complex t).
    X : (N, m) complex array
        Points on the paths, projective, at t = 1 − r.
    r : (N,) array
        The radii 1 − t of the loops.
    options : SolveOptions, optional
        The corrector's ``newton_tol`` and ``max_newton``, and the ``loop_*`` step control and
        thresholds: at most ``loop_max_cycle`` turns (default ``SolveOptions()``).

    Returns
    -------
    LoopResult
        Cycle number, winding of x_0 in the fixed chart conj(X)/|X|², and the Cauchy integrals.
    """
    opts = options or SolveOptions()
    step = 1.0 / opts.loop_steps
    # every point of a turn recorded (for the winding count), no stalls, no power-law test
    turn_opts = opts.replace(h0=step, h_max=step, h_min=opts.loop_h_min, max_steps=opts.loop_max_steps,
                             endgame_start=float("inf"), history=opts.loop_max_steps + 1,
                             history_ratio=1.0, stall_zone=0.0, endgame_stop=0.0, stop_at_infinity=False)
    X = np.asarray(X, dtype=complex)
    N, m = X.shape
    X = X / np.linalg.norm(X, axis=1)[:, None]
    a0 = X.conj()  # a0 · X = 1 at the start: a chart in which the endpoint is finite
    cycle = np.zeros(N, dtype=np.int64)
    arg = np.zeros(N)
    ok = np.ones(N, dtype=bool)
    sums = np.zeros((N, m), dtype=complex)  # ∫ X dθ over the turns so far (fixed chart)
    abs0 = np.zeros(N)  # ∫ |x_0| dθ
    Xc = X.copy()
    active = np.arange(N)
    for turn in range(1, opts.loop_max_cycle + 1):
        if not active.size:
            break
        circle = _Circle(hom, np.asarray(r, dtype=float)[active])
        chart = a0[active].copy()
        tr = track_paths(circle, Xc[active], chart, turn_opts)
        done = tr.status == REACHED
        for j, p in enumerate(active):
            if not done[j]:
                ok[p] = False
                continue
            fin = np.isfinite(tr.history_t[j])
            P = np.vstack([Xc[p][None], tr.history[j][fin]])
            th = np.concatenate([[0.0], tr.history_t[j][fin]]) * 2 * np.pi
            Pa = P / (P @ a0[p])[:, None]  # the fixed chart
            d = np.angle(Pa[1:, 0] / Pa[:-1, 0])
            if not np.all(np.isfinite(d)) or np.max(np.abs(d)) > opts.loop_arg_step:
                ok[p] = False
                continue
            arg[p] += d.sum()
            w = np.diff(th)
            sums[p] += (0.5 * w[:, None] * (Pa[1:] + Pa[:-1])).sum(axis=0)
            abs0[p] += (0.5 * w * (np.abs(Pa[1:, 0]) + np.abs(Pa[:-1, 0]))).sum()
            Xc[p] = Pa[-1]
        back = np.linalg.norm(Xc[active] - X[active], axis=1)  # X is in the chart a0 (a0 · X = 1)
        closed = ok[active] & (back <= opts.loop_close * np.linalg.norm(Xc[active], axis=1))
        cycle[active[closed]] = turn
        active = active[ok[active] & ~closed]
    cycle[~ok] = 0
    winding = np.rint(arg / (2 * np.pi)).astype(np.int64)
    whole = np.abs(arg / (2 * np.pi) - winding) < opts.loop_whole
    cycle[~whole] = 0
    turns = np.maximum(cycle, 1)[:, None]
    X_mean = sums / (2 * np.pi * turns)
    x0_mean = np.abs(X_mean[:, 0]) / np.maximum(abs0 / (2 * np.pi * turns[:, 0]), TINY)
    return LoopResult(cycle, winding, x0_mean, X_mean)
