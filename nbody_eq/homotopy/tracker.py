"""The homotopy H(X, t) = (1 − t) γ G(X) + t F(X) of quadric systems in projective coordinates, and
the batched predictor–corrector that tracks all its paths at once (see :mod:`nbody_eq.homotopy.solver`
for the method)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass
from enum import IntEnum

import numpy as np


class PathStatus(IntEnum):
    """How the tracker left a path."""

    REACHED = 0  # t = 1 reached
    STALLED = 1  # step size collapsed inside the endgame zone (an endgame candidate)
    FAILED = 2  # step size collapsed before the endgame zone, or out of steps
    AT_INFINITY = 3  # x_0 -> 0 as a steady power of (1 - t), with |x_0| / |X| already small


# the power-law test of a path going to infinity: x_0 ~ C (1 - t)^w with w >= POWER_MIN, the slope
# d log|x_0| / d log(1 - t) steady to POWER_SPREAD (relative) over POWER_POINTS consecutive accepted
# points spanning a factor POWER_SPAN in (1 - t), and |x_0| / |X| below the caller's infinity_tol
POWER_MIN = 0.05
POWER_SPREAD = 0.02
POWER_POINTS = 4
POWER_SPAN = 8.0
FINITE_X0 = 0.1  # |x_0| / |X| above this: a path that is not (yet) heading to infinity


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


def _solve(J: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched solve of J x = b, b (N, m) or (N, m, r); returns (x, ok), ok False where J is singular."""
    vec = b.ndim == 2
    bb = b[..., None] if vec else b
    x = _solve_stack(J, bb) if len(J) else np.zeros_like(bb)
    ok = np.all(np.isfinite(x), axis=(1, 2))
    x = np.where(ok[:, None, None], x, 0)
    return (x[..., 0] if vec else x), ok


def track_paths(
    hom: QuadricHomotopy | object,
    X0: np.ndarray,
    chart: np.ndarray,
    *,
    h0: float = 0.05,
    h_max: float = 0.2,
    h_min: float = 1e-13,
    newton_tol: float = 1e-6,
    max_newton: int = 3,
    max_steps: int = 5000,
    endgame_start: float = 0.1,
    history: int = 8,
    stall_zone: float = 1e-6,
    infinity_tol: float | None = None,
    endgame_stop: float = 1e-6,
    settled_tol: float = 1e-2,
    history_ratio: float = 1.0,
) -> TrackResult:
    """Track all paths of ``hom`` (an object with ``evaluate(X, t, chart) -> (H, H_X, H_t)``) from
    t = 0 to 1.

    Every stage is batched over the active paths: RK4 predictor (the first stage reuses the tangent
    solved together with the last corrector step), ``max_newton`` Newton corrections (contraction
    required, last update below ``newton_tol`` relative).  ``chart`` (N, m) is the per-path affine
    chart (modified in place when a path's chart is re-chosen).  The last ``history`` accepted
    points with 1 - t < ``endgame_start`` are kept for the endgame (with ``history_ratio`` > 1 only
    points whose 1 - t is below the last kept one's by that factor: a geometric sequence that the
    round-off steps of a path dying near a singular end do not overwrite).  Paths whose step collapses
    below ``h_min`` get status STALLED if 1 - t < ``stall_zone`` (endgame candidates), else FAILED;
    A path closer than ``endgame_stop`` to t = 1 whose step is refused, that is clearly finite
    (|x_0| / |X| >= FINITE_X0) and has settled (its last accepted step moved it by less than
    ``settled_tol`` relative) is STALLED at once: an ill-conditioned or singular end, which the
    endgame's Gauss–Newton at t = 1 takes over (tracking on into a cluster of paths near a singular
    set only invites jumping).  Paths still moving go on: the solutions of a badly scaled target may
    move by O(1) within 1e-7 of t = 1.
    With ``infinity_tol``, a path in the endgame zone whose |x_0| / |X| is below it and falls as a
    steady power of (1 - t) (see POWER_*) stops early with status AT_INFINITY: paths to solutions at
    infinity are usually singular there, and tracking them down to h_min is most of the work.
    """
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
    tang, okt = _solve(J, -Ht)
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
        k2, ok = _solve(J, -Ht)
        _, J, Ht = evaluate(Xa + 0.5 * hc * k2, ta + 0.5 * ha, ca, active)
        k3, ok3 = _solve(J, -Ht)
        _, J, Ht = evaluate(Xa + hc * k3, t1, ca, active)
        k4, ok4 = _solve(J, -Ht)
        ok &= ok3 & ok4
        Y = Xa + hc / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        # Newton corrector at t1; the last iteration also solves for the tangent
        prev = np.full(len(active), np.inf)
        conv = np.zeros(len(active), dtype=bool)
        for k in range(max_newton):
            H, J, Ht = evaluate(Y, t1, ca, active)
            if k == max_newton - 1:
                sol, okn = _solve(J, -np.stack([H, Ht], axis=2))
                d, tnew = sol[..., 0], sol[..., 1]
            else:
                d, okn = _solve(J, -H)
            ok &= okn
            Y = Y + d
            nd = np.linalg.norm(d, axis=1) / np.maximum(np.linalg.norm(Y, axis=1), 1e-300)
            # contraction required until converged (after that the updates are round-off)
            ok &= conv | (nd <= 0.5 * prev) | (nd < newton_tol)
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
                lx, ls = np.log(np.maximum(x0rel, 1e-300)), np.log(1.0 - t[eg])
                with np.errstate(invalid="ignore", divide="ignore"):
                    slope = (lx - p_lx[eg]) / (ls - p_ls[eg])
                steady = (slope >= POWER_MIN) & (np.abs(slope - p_slope[eg]) <= POWER_SPREAD * slope)
                p_run[eg] = np.where(steady, p_run[eg] + 1, 0)
                p_s0[eg] = np.where(steady & (p_run[eg] == 1), np.exp(p_ls[eg]), p_s0[eg])
                p_lx[eg], p_ls[eg], p_slope[eg] = lx, ls, slope
                gone = eg[(p_run[eg] >= POWER_POINTS - 2) & (x0rel < infinity_tol)
                          & (p_s0[eg] >= POWER_SPAN * (1.0 - t[eg]))]
                status[gone] = AT_INFINITY
        # re-choose chart when |X| drifts (tangent rescales with X; chart row stays consistent)
        nrm = np.linalg.norm(X[ia], axis=1)
        drift = ia[(nrm > 10.0) | (nrm < 0.1)]
        if drift.size:
            sc = 1.0 / np.linalg.norm(X[drift], axis=1)
            X[drift] *= sc[:, None]
            chart[drift] = X[drift].conj()
            _, J, Ht = evaluate(X[drift], t[drift], chart[drift], drift)
            tang[drift], _ = _solve(J, -Ht)
        # reject
        ir = active[~acc]
        h[ir] *= 0.5
        succ[ir] = 0
        # finished
        done = ia[t[ia] >= 1.0]
        status[done] = REACHED
        dead = ir[h[ir] < h_min]
        status[dead] = np.where(1.0 - t[dead] < stall_zone, STALLED, FAILED)
        near = ir[(1.0 - t[ir] < endgame_stop) & (moved[ir] < settled_tol)]
        settled = near[np.abs(X[near, 0]) >= FINITE_X0 * np.linalg.norm(X[near], axis=1)]
        status[settled] = STALLED
        active = active[status[active] < 0]
    status[active] = FAILED  # ran out of steps
    # order the ring buffers chronologically
    order = (nhist[:, None] + np.arange(history)[None, :]) % history
    hist_X = np.take_along_axis(hist_X, order[:, :, None], axis=1)
    hist_t = np.take_along_axis(hist_t, order, axis=1)
    return TrackResult(X=X, t=t, status=status, steps=steps, history=hist_X, history_t=hist_t)


# ------------------------------------------------------------------------------------------ endgame
# Cauchy loops around t = 1: a path's Puiseux series x(t) = Σ a_k (1 - t)^(k/c) is analytic in
# s = (1 - t)^(1/c); tracked once around the circle |1 - t| = r it returns to its start after exactly
# c turns (the cycle number).  In a fixed generic affine chart the homogenising coordinate x_0(s) is
# analytic in |s| <= r^(1/c) and, by the argument principle, its winding number k about 0 over the c
# turns counts its zeros there: k >= 1 with the only singular point at s = 0 means x_0 -> 0 as
# (1 - t)^(k/c) (a solution at infinity, valuation k/c), k = 0 a finite endpoint (x_0(0) != 0).
LOOP_STEPS = 64  # steps per turn when none is refused (2π/64 in arg(1 - t))
LOOP_MAX_STEPS = 400  # accepted + refused steps per turn before a loop counts as failed
LOOP_MAX_CYCLE = 8  # turns tried before a path's cycle number counts as unknown
LOOP_CLOSE = 1e-6  # relative distance (fixed chart) at which a loop is back at its start
LOOP_ARG_STEP = 1.5  # largest |Δ arg x_0| between recorded points for a winding count (radians)


class _Circle:
    """The homotopy along t(σ) = 1 − r e^{2πiσ}, σ in [0, 1]: one turn about t = 1 at radius r."""

    def __init__(self, hom, r: np.ndarray):
        self.hom, self.r = hom, np.asarray(r, dtype=float)

    def evaluate_rows(self, X, sigma, chart, idx):
        e = np.exp(2j * np.pi * np.asarray(sigma))
        r = self.r[idx]
        H, J, Ht = self.hom.evaluate(X, 1.0 - r * e, chart)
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


def cauchy_loops(hom, X: np.ndarray, r: np.ndarray, *, newton_tol: float = 1e-8,
                 max_cycle: int = LOOP_MAX_CYCLE) -> LoopResult:
    """Track the points X (N, m) on their paths at t = 1 − r (N,) around t = 1 until each closes
    (at most ``max_cycle`` turns); count the winding of x_0 in the fixed chart conj(X)/|X|²."""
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
    for turn in range(1, max_cycle + 1):
        if not active.size:
            break
        circle = _Circle(hom, np.asarray(r, dtype=float)[active])
        chart = a0[active].copy()
        tr = track_paths(circle, Xc[active], chart, h0=1.0 / LOOP_STEPS, h_max=1.0 / LOOP_STEPS,
                         h_min=1e-9, newton_tol=newton_tol, max_newton=3, max_steps=LOOP_MAX_STEPS,
                         endgame_start=2.0, history=LOOP_MAX_STEPS + 1, stall_zone=0.0,
                         endgame_stop=0.0)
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
            if not np.all(np.isfinite(d)) or np.max(np.abs(d)) > LOOP_ARG_STEP:
                ok[p] = False
                continue
            arg[p] += d.sum()
            w = np.diff(th)
            sums[p] += (0.5 * w[:, None] * (Pa[1:] + Pa[:-1])).sum(axis=0)
            abs0[p] += (0.5 * w * (np.abs(Pa[1:, 0]) + np.abs(Pa[:-1, 0]))).sum()
            Xc[p] = Pa[-1]
        back = np.linalg.norm(Xc[active] - X[active], axis=1)  # X is in the chart a0 (a0 · X = 1)
        closed = ok[active] & (back <= LOOP_CLOSE * np.linalg.norm(Xc[active], axis=1))
        cycle[active[closed]] = turn
        active = active[ok[active] & ~closed]
    cycle[~ok] = 0
    winding = np.rint(arg / (2 * np.pi)).astype(np.int64)
    whole = np.abs(arg / (2 * np.pi) - winding) < 0.1
    cycle[~whole] = 0
    turns = np.maximum(cycle, 1)[:, None]
    X_mean = sums / (2 * np.pi * turns)
    x0_mean = np.abs(X_mean[:, 0]) / np.maximum(abs0 / (2 * np.pi * turns[:, 0]), 1e-300)
    return LoopResult(cycle, winding, x0_mean, X_mean)
