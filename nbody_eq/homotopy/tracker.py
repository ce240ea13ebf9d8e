"""The homotopy H(X, t) = (1 − t) γ G(X) + t F(X) of quadric systems in projective coordinates, and
the batched predictor–corrector that tracks all its paths at once — nothing else: what an endpoint is
(regular, singular, at infinity) is decided by :mod:`nbody_eq.homotopy.endgame`, the runs and restarts
by :mod:`nbody_eq.homotopy.solver` (see there for the method).  Step control and thresholds come from
one :class:`~nbody_eq.homotopy.options.SolveOptions`."""

from __future__ import annotations

import itertools
import threading
import time
from dataclasses import dataclass
from enum import IntEnum

import numpy as np

from nbody_eq.homotopy import kernel
from nbody_eq.homotopy.options import TINY, SolveOptions


class PathStatus(IntEnum):
    """How the tracker left a path."""

    REACHED = 0  # t = 1 reached
    STALLED = 1  # step size collapsed inside the endgame zone (an endgame candidate)
    FAILED = 2  # step size collapsed before the endgame zone, or out of steps
    AT_INFINITY = 3  # x_0 -> 0 as a steady power of (1 - t), with |x_0| / |X| already small


REACHED, STALLED, FAILED, AT_INFINITY = (PathStatus.REACHED, PathStatus.STALLED, PathStatus.FAILED,
                                          PathStatus.AT_INFINITY)


@dataclass(frozen=True, eq=False)
class TrackResult:
    """Where every path ended: arrays over the N tracked paths."""

    X: np.ndarray  # (N, m) endpoint (or last point) in projective coordinates
    t: np.ndarray  # (N,) last t reached
    status: np.ndarray  # (N,) PathStatus values
    steps: np.ndarray  # (N,) accepted steps
    history: np.ndarray  # (N, K, m) last K accepted X with 1 - t < endgame_start (oldest first, nan)
    history_t: np.ndarray  # (N, K) the corresponding t


class QuadricHomotopy:
    """H(X, t) = Σ_j φ_j(t) Xᵀ C_j,k X (k = 1..m-1), with a per-path affine chart row a · X − 1.

    ``QuadricHomotopy(A, gamma)`` is the total-degree homotopy (1 − t) γ G(X) + t F(X) for the
    target forms ``A`` (m − 1, m, m) and the start system ``start_forms`` (default G_k = X_k² − X_0²);
    :meth:`polynomial` builds a parameter homotopy whose forms are polynomial in t (φ_j = t^j).
    Batched over paths: one product X @ W gives every C_j,k X at once."""

    def __init__(self, A: np.ndarray, gamma: complex = 1.0, start_forms: np.ndarray | None = None):
        A = np.asarray(A)
        neq, m, _ = A.shape
        if start_forms is None:
            start_forms = np.zeros((neq, m, m))
            k = np.arange(neq)
            start_forms[k, k + 1, k + 1] = 1.0
            start_forms[:, 0, 0] = -1.0
        self.gamma = complex(gamma)
        self._setup(np.stack([np.asarray(start_forms, dtype=complex), A.astype(complex)]), kind="linear")

    @classmethod
    def polynomial(cls, forms_by_power: np.ndarray) -> QuadricHomotopy:
        """H(X, t) = Σ_j t^j Xᵀ C_j X for ``forms_by_power`` (J, m − 1, m, m)."""
        self = cls.__new__(cls)
        self.gamma = 1.0 + 0j
        self._setup(np.asarray(forms_by_power, dtype=complex), kind="polynomial")
        return self

    def _setup(self, forms: np.ndarray, kind: str) -> None:
        self.kind = kind
        self.nterms, self.neq, self.m, _ = forms.shape
        assert self.neq == self.m - 1
        self.forms = 0.5 * (forms + forms.transpose(0, 1, 3, 2))
        # per term j, one product X @ W_j gives C_j,k X for the equations k where C_j is not zero
        # (W_j[a, (k, b)] = C_j,k[b, a], symmetric forms); real forms (every total-degree homotopy of
        # real data) take a real product on the stacked real and imaginary parts of X: a quarter of
        # the flops of the complex one
        self._terms = []
        for C in self.forms:
            rows = np.nonzero(np.any(C != 0, axis=(1, 2)))[0]
            W = np.ascontiguousarray(C[rows].transpose(2, 0, 1).reshape(self.m, -1))
            real = bool(np.all(W.imag == 0))
            full = len(rows) == self.neq
            self._terms.append((W.real.copy() if real else W, real, slice(None) if full else rows, len(rows)))
        # the dense W[a, (j, k, b)] = C_j,k[b, a], for callers that want every C_j,k X at once
        self.W = np.ascontiguousarray(self.forms.transpose(3, 0, 1, 2).reshape(self.m, -1))
        self._sparse = None

    def sparse(self) -> kernel.SparseHomotopy:
        """The forms as the compiled kernel's coefficient arrays (built once)."""
        if self._sparse is None:
            self._sparse = kernel.sparse_homotopy(self.forms, self.kind, self.gamma)
        return self._sparse

    def coefficients(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """φ_j(t) and φ_j'(t), each (N, J); t real, or complex (the endgame's loops around t = 1)."""
        t = np.asarray(t)
        t = t.astype(complex) if np.iscomplexobj(t) else t.astype(float)
        if self.kind == "linear":
            phi = np.stack([(1.0 - t) * self.gamma, t.astype(complex)], axis=1)
            dphi = np.broadcast_to(np.array([-self.gamma, 1.0 + 0j]), phi.shape)
            return phi, dphi
        j = np.arange(self.nterms)
        phi = t[:, None] ** j[None, :]
        dphi = np.zeros_like(phi)
        dphi[:, 1:] = j[None, 1:] * t[:, None] ** (j[None, 1:] - 1)
        return phi.astype(complex), dphi.astype(complex)

    def start_solutions(self, half: bool = True) -> np.ndarray:
        """Solutions of the default start system X_k² = X_0²; ``half``: those with X_1 = +1."""
        k = self.m - 1
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=k - 1 if half else k)))
        if half:
            signs = np.hstack([np.ones((len(signs), 1)), signs])
        return np.hstack([np.ones((len(signs), 1)), signs]).astype(complex)

    def evaluate(self, X: np.ndarray, t: np.ndarray, chart: np.ndarray):
        """Return H (N, m), H_X (N, m, m), H_t (N, m)."""
        N, m = X.shape
        phi, dphi = self.coefficients(t)
        H = np.zeros((N, m), dtype=complex)
        Ht = np.zeros((N, m), dtype=complex)
        Jac = np.zeros((N, m, m), dtype=complex)
        top = Jac[:, :-1]
        stacked = None
        for j, (W, real, rows, k) in enumerate(self._terms):
            if k == 0:
                continue
            if real:
                if stacked is None:
                    stacked = np.concatenate([X.real, X.imag])
                P = stacked @ W
                CX = (P[:N] + 1j * P[N:]).reshape(N, k, m)
            else:
                CX = (X @ W).reshape(N, k, m)
            Fj = np.matmul(CX, X[:, :, None])[:, :, 0]  # X^T C_j,k X
            H[:, :-1][:, rows] += phi[:, j:j + 1] * Fj
            Ht[:, :-1][:, rows] += dphi[:, j:j + 1] * Fj
            if isinstance(rows, slice):
                top += (2.0 * phi[:, j])[:, None, None] * CX
            else:
                top[:, rows] += (2.0 * phi[:, j])[:, None, None] * CX
        H[:, -1] = (chart * X).sum(axis=1) - 1.0
        Jac[:, -1, :] = chart
        return H, Jac, Ht


def _solve_stack(J: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.linalg.solve over a stack; an exactly singular member (LAPACK's zero pivot) is isolated by
    bisection (O(log N) extra solves per bad member instead of N single solves) and gets nan."""
    try:
        return np.linalg.solve(J, b)
    except np.linalg.LinAlgError:
        if len(J) == 1:
            return np.full_like(b, np.nan)
        mid = len(J) // 2
        return np.concatenate([_solve_stack(J[:mid], b[:mid]), _solve_stack(J[mid:], b[mid:])])


def solve_batched(J: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched solve of J x = b.

    Parameters
    ----------
    J : (N, m, m) array
        The matrices.
    b : (N, m) or (N, m, r) array
        The right-hand sides.

    Returns
    -------
    x : array shaped like ``b``
        The solutions; 0 where J is singular.
    ok : (N,) bool array
        False where J is (numerically exactly) singular.
    """
    vec = b.ndim == 2
    bb = b[..., None] if vec else b
    x = _solve_stack(J, bb) if len(J) else np.zeros_like(bb)
    ok = np.all(np.isfinite(x), axis=(1, 2))
    x = np.where(ok[:, None, None], x, 0)
    return (x[..., 0] if vec else x), ok


def kernel_homotopy(hom, paths: int, m: int, opts: SolveOptions) -> QuadricHomotopy | None:
    """The QuadricHomotopy the compiled kernel would track ``paths`` paths of size ``m`` of ``hom`` on
    (``hom`` itself, or the one its loops about t = 1 run on: ``loop_of``), or None when
    :func:`track_paths` tracks them with numpy (:func:`kernel.choose` on paths × m² of work)."""
    base = hom if isinstance(hom, QuadricHomotopy) else getattr(hom, "loop_of", None)
    if isinstance(base, QuadricHomotopy) and kernel.choose(opts.kernel, paths * m * m,
                                                           opts.kernel_min_work) == "numba":
        return base
    return None


def track_paths(
    hom: QuadricHomotopy | object,
    X0: np.ndarray,
    chart: np.ndarray,
    options: SolveOptions | None = None,
) -> TrackResult:
    """Track all paths of ``hom`` from t = 0 to 1.

    Every stage is batched over the active paths: RK4 predictor (the first stage reuses the tangent
    solved together with the last corrector step), ``max_newton`` Newton corrections (contraction
    required, last update below ``newton_tol`` relative).  The last ``history`` accepted points with
    1 − t < ``endgame_start`` are kept for the endgame (with ``history_ratio`` > 1 only points whose
    1 − t is below the last kept one's by that factor: a geometric sequence that the round-off steps of
    a path dying near a singular end do not overwrite).  Paths whose step collapses below ``h_min`` get
    status STALLED if 1 − t < ``stall_zone`` (endgame candidates), else FAILED.  A path closer than
    ``endgame_stop`` to t = 1 whose step is refused, that is clearly finite (|x_0| / |X| >=
    ``finite_x0``) and has settled (its last accepted step moved it by less than ``settled_tol``
    relative) is STALLED at once: an ill-conditioned or singular end, which the endgame's Gauss–Newton
    at t = 1 takes over (tracking on into a cluster of paths near a singular set only invites jumping).
    Paths still moving go on: the solutions of a badly scaled target may move by O(1) within 1e-7 of
    t = 1.  With ``stop_at_infinity``, a path in the endgame zone whose |x_0| / |X| is below
    ``inf_tol_rate`` and falls as a steady power of (1 − t) (``power_*``) stops early with status
    AT_INFINITY: paths to solutions at infinity are usually singular there, and tracking them down to
    h_min is most of the work.

    Parameters
    ----------
    hom : QuadricHomotopy or object
        Anything with ``evaluate(X, t, chart) -> (H, H_X, H_t)`` (or ``evaluate_rows(X, t, chart, idx)``
        for per-path data, as the endgame's loops have).
    X0 : (N, m) complex array
        Start points, projective, on their charts.
    chart : (N, m) complex array
        The per-path affine chart rows a (a · X = 1); modified in place when a chart is re-chosen.
    options : SolveOptions, optional
        Step control and thresholds (default: ``SolveOptions()``).

    Returns
    -------
    TrackResult
        Endpoint (or last point), last t, PathStatus, steps and endgame history of every path.
    """
    opts = options or SolveOptions()
    base = kernel_homotopy(hom, len(X0), X0.shape[1], opts)
    if base is not None:
        return _track_compiled(base, X0, chart, opts, None if base is hom else hom.r)
    h0, h_max, h_min, newton_tol = opts.h0, opts.h_max, opts.h_min, opts.newton_tol
    max_newton, max_steps, history = opts.max_newton, opts.max_steps, opts.history
    endgame_start, history_ratio = opts.endgame_start, opts.history_ratio
    infinity_tol = opts.inf_tol_rate if opts.stop_at_infinity else None
    X = np.array(X0, dtype=complex)
    chart = np.asarray(chart)
    N, m = X.shape
    t = np.zeros(N)
    h = np.full(N, h0)
    succ = np.zeros(N, dtype=np.int64)
    steps = np.zeros(N, dtype=np.int64)
    status = np.full(N, -1)
    hist_X = np.full((N, history, m), np.nan + 0j)
    hist_t = np.full((N, history), np.nan)
    nhist = np.zeros(N, dtype=np.int64)
    last_r = np.full(N, np.inf)  # 1 - t of the last kept history point
    # power-law test state: last log|x0|/|X|, last log(1 - t), last slope, run length, run start
    p_lx = np.full(N, np.nan)
    p_ls = np.full(N, np.nan)
    p_slope = np.full(N, np.nan)
    p_run = np.zeros(N, dtype=np.int64)
    p_s0 = np.zeros(N)
    moved = np.full(N, np.inf)  # relative size of the last accepted step
    # a homotopy with per-path data (the endgame's loops) evaluates rows ``idx`` of the paths
    rows_eval = getattr(hom, "evaluate_rows", None)

    def evaluate(X, t, chart, idx):
        return rows_eval(X, t, chart, idx) if rows_eval is not None else hom.evaluate(X, t, chart)

    _, J, Ht = evaluate(X, t, chart, np.arange(N))
    tang, okt = solve_batched(J, -Ht)
    status[~okt] = FAILED
    active = np.where(okt)[0]
    it = 0
    while active.size and it < max_steps:
        it += 1
        Xa, ta, ca = X[active], t[active], chart[active]
        ha = np.minimum(h[active], 1.0 - ta)
        hc = ha[:, None]
        t1 = np.where(ha >= 1.0 - ta, 1.0, ta + ha)

        # RK4 predictor on dX/dt = -H_X^{-1} H_t
        k1 = tang[active]
        _, J, Ht = evaluate(Xa + 0.5 * hc * k1, ta + 0.5 * ha, ca, active)
        k2, ok = solve_batched(J, -Ht)
        _, J, Ht = evaluate(Xa + 0.5 * hc * k2, ta + 0.5 * ha, ca, active)
        k3, ok3 = solve_batched(J, -Ht)
        _, J, Ht = evaluate(Xa + hc * k3, t1, ca, active)
        k4, ok4 = solve_batched(J, -Ht)
        ok &= ok3 & ok4
        Y = Xa + hc / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        # Newton corrector at t1; the last iteration also solves for the tangent
        prev = np.full(len(active), np.inf)
        conv = np.zeros(len(active), dtype=bool)
        for k in range(max_newton):
            H, J, Ht = evaluate(Y, t1, ca, active)
            if k == max_newton - 1:
                sol, okn = solve_batched(J, -np.stack([H, Ht], axis=2))
                d, tnew = sol[..., 0], sol[..., 1]
            else:
                d, okn = solve_batched(J, -H)
            ok &= okn
            Y = Y + d
            nd = np.linalg.norm(d, axis=1) / np.maximum(np.linalg.norm(Y, axis=1), TINY)
            # contraction required until converged (after that the updates are round-off)
            ok &= conv | (nd <= opts.contraction * prev) | (nd < newton_tol)
            conv |= nd < newton_tol
            prev = nd
        acc = ok & conv & np.all(np.isfinite(Y), axis=1)
        # accept
        ia = active[acc]
        moved[ia] = np.linalg.norm(Y[acc] - Xa[acc], axis=1) / np.linalg.norm(Y[acc], axis=1)
        X[ia] = Y[acc]
        t[ia] = t1[acc]
        tang[ia] = tnew[acc]
        steps[ia] += 1
        succ[ia] += 1
        grow = ia[succ[ia] >= 3]
        h[grow] = np.minimum(2.0 * h[grow], h_max)
        succ[grow] = 0
        # endgame history (ring buffer)
        eg = ia[1.0 - t[ia] < endgame_start]
        if eg.size:
            keep = eg[(1.0 - t[eg]) * history_ratio <= last_r[eg]]
            slot = nhist[keep] % history
            hist_X[keep, slot] = X[keep]
            hist_t[keep, slot] = t[keep]
            nhist[keep] += 1
            last_r[keep] = 1.0 - t[keep]
            if infinity_tol is not None:
                eg = eg[t[eg] < 1.0]
                x0rel = np.abs(X[eg, 0]) / np.linalg.norm(X[eg], axis=1)
                lx, ls = np.log(np.maximum(x0rel, TINY)), np.log(1.0 - t[eg])
                with np.errstate(invalid="ignore", divide="ignore"):
                    slope = (lx - p_lx[eg]) / (ls - p_ls[eg])
                steady = ((slope >= opts.power_min)
                          & (np.abs(slope - p_slope[eg]) <= opts.power_spread * slope))
                p_run[eg] = np.where(steady, p_run[eg] + 1, 0)
                p_s0[eg] = np.where(steady & (p_run[eg] == 1), np.exp(p_ls[eg]), p_s0[eg])
                p_lx[eg], p_ls[eg], p_slope[eg] = lx, ls, slope
                gone = eg[(p_run[eg] >= opts.power_points - 2) & (x0rel < infinity_tol)
                          & (p_s0[eg] >= opts.power_span * (1.0 - t[eg]))]
                status[gone] = AT_INFINITY
        # re-choose chart when |X| drifts (tangent rescales with X; chart row stays consistent)
        nrm = np.linalg.norm(X[ia], axis=1)
        drift = ia[(nrm > opts.chart_drift) | (nrm < 1.0 / opts.chart_drift)]
        if drift.size:
            sc = 1.0 / np.linalg.norm(X[drift], axis=1)
            X[drift] *= sc[:, None]
            chart[drift] = X[drift].conj()
            _, J, Ht = evaluate(X[drift], t[drift], chart[drift], drift)
            tang[drift], _ = solve_batched(J, -Ht)
        # reject
        ir = active[~acc]
        h[ir] *= 0.5
        succ[ir] = 0
        # finished
        done = ia[t[ia] >= 1.0]
        status[done] = REACHED
        dead = ir[h[ir] < h_min]
        status[dead] = np.where(1.0 - t[dead] < opts.stall_zone, STALLED, FAILED)
        near = ir[(1.0 - t[ir] < opts.endgame_stop) & (moved[ir] < opts.settled_tol)]
        settled = near[np.abs(X[near, 0]) >= opts.finite_x0 * np.linalg.norm(X[near], axis=1)]
        status[settled] = STALLED
        active = active[status[active] < 0]
    status[active] = FAILED  # ran out of steps
    return _result(X, t, status, steps, hist_X, hist_t, nhist)


def _result(X, t, status, steps, hist_X, hist_t, nhist) -> TrackResult:
    """The TrackResult, with the endgame ring buffers ordered chronologically."""
    order = (nhist[:, None] + np.arange(hist_X.shape[1])[None, :]) % hist_X.shape[1]
    hist_X = np.take_along_axis(hist_X, order[:, :, None], axis=1)
    hist_t = np.take_along_axis(hist_t, order, axis=1)
    return TrackResult(X=X, t=t, status=status, steps=steps, history=hist_X, history_t=hist_t)


WORK = {"paths": 0, "evaluations": 0, "factorisations": 0, "flops": 0.0, "seconds": 0.0}
"""What the compiled kernel did in this process, seconds in CPU time of the threads that tracked (the
benchmarks' GFLOP/s; see :func:`kernel.flops`)."""
_WORK_LOCK = threading.Lock()  # tracker threads add to WORK


def _track_compiled(hom: QuadricHomotopy, X0: np.ndarray, chart: np.ndarray, opts: SolveOptions,
                    radius: np.ndarray | None = None) -> TrackResult:
    """track_paths by the compiled kernel (same algorithm, per path; see :mod:`nbody_eq.homotopy.kernel`);
    with ``radius``, once around the loops t = 1 − r e^{2πiσ} of those radii instead (σ from 0 to 1)."""
    fn, _ = kernel.load()
    X = np.array(X0, dtype=np.complex128, order="C")
    ch = np.ascontiguousarray(chart, dtype=np.complex128)
    N = len(X)
    t = np.zeros(N)
    t0 = time.thread_time()
    status, steps, hist_X, hist_t, nhist, work = kernel.run(fn, hom.sparse(), X, ch, t, np.full(N, opts.h0),
                                                            opts, radius)
    chart[...] = ch
    seconds = time.thread_time() - t0  # this thread's CPU time: tracker threads run chunks at once
    flops = kernel.flops(hom.sparse(), X.shape[1], *(int(v) for v in work.sum(axis=0)))
    with _WORK_LOCK:
        WORK["paths"] += N
        WORK["evaluations"] += int(work[:, 0].sum())
        WORK["factorisations"] += int(work[:, 1].sum())
        WORK["flops"] += flops
        WORK["seconds"] += seconds
    return _result(X, t, status, steps, hist_X, hist_t, nhist)
