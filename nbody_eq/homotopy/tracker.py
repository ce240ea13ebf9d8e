"""The homotopy H(X, t) = (1 − t) γ G(X) + t F(X) of quadric systems in projective coordinates, and
the batched predictor–corrector that tracks all its paths at once (see :mod:`nbody_eq.homotopy.solver`
for the method)."""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np


@dataclass
class TrackResult:
    X: np.ndarray  # (N, m) endpoint (or last point) in projective coordinates
    t: np.ndarray  # (N,) last t reached
    status: np.ndarray  # (N,) 0 = reached t=1, 1 = stalled in endgame zone, 2 = failed
    steps: np.ndarray  # (N,) accepted steps
    history: np.ndarray  # (N, K, m) last K accepted X with 1 - t < endgame_start (oldest first, nan)
    history_t: np.ndarray  # (N, K) the corresponding t


REACHED, STALLED, FAILED = 0, 1, 2


class QuadricHomotopy:
    """H(X, t) = (1 - t) gamma G(X) + t F(X) for quadric systems F_k = X^T A_k X, G_k = X_k^2 - X_0^2,
    with a per-path affine chart row a . X - 1 appended.  Batched over paths; ``A`` is (m - 1, m, m)."""

    def __init__(self, A: np.ndarray, gamma: complex):
        A = np.asarray(A, dtype=float)
        self.neq, self.m, _ = A.shape
        assert self.neq == self.m - 1
        # one product X @ W gives A_k X for all k (a single small BLAS call per evaluation); the
        # start system X_k^2 - X_0^2 is diagonal and is added through flat indices
        self.W = np.ascontiguousarray(A.transpose(1, 0, 2).reshape(self.m, self.neq * self.m)).astype(complex)
        k = np.arange(self.neq)
        self._diag_flat = k * self.m + k + 1  # positions (k, k+1) in the (neq, m) block
        self._col0_flat = k * self.m  # positions (k, 0)
        self.gamma = complex(gamma)

    def start_solutions(self, half: bool = True) -> np.ndarray:
        k = self.m - 1
        signs = np.array(list(itertools.product((1.0, -1.0), repeat=k - 1 if half else k)))
        if half:
            signs = np.hstack([np.ones((len(signs), 1)), signs])
        return np.hstack([np.ones((len(signs), 1)), signs]).astype(complex)

    def evaluate(self, X: np.ndarray, t: np.ndarray, chart: np.ndarray):
        """Return H (N, m), H_X (N, m, m), H_t (N, m)."""
        N, m = X.shape
        neq = self.neq
        AX = (X @ self.W).reshape(N, neq, m)
        F = (AX @ X[:, :, None])[:, :, 0]
        X2 = X * X
        G = X2[:, 1:] - X2[:, :1]
        s = ((1.0 - t) * self.gamma)[:, None]
        tt = t[:, None].astype(complex)
        H = np.empty((N, m), dtype=complex)
        H[:, :-1] = s * G + tt * F
        H[:, -1] = (chart * X).sum(axis=1) - 1.0
        J = np.empty((N, m, m), dtype=complex)
        np.multiply((2.0 * tt)[:, :, None], AX, out=J[:, :-1])
        Jf = J.reshape(N, m * m)
        Jf[:, self._diag_flat] += 2.0 * s * X[:, 1:]
        Jf[:, self._col0_flat] -= 2.0 * s * X[:, :1]
        J[:, -1, :] = chart
        Ht = np.zeros((N, m), dtype=complex)
        Ht[:, :-1] = F - self.gamma * G
        return H, J, Ht


def _solve(J: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Batched solve of J x = b, b (N, m) or (N, m, r); returns (x, ok), ok False where J is singular."""
    vec = b.ndim == 2
    bb = b[..., None] if vec else b
    try:
        x = np.linalg.solve(J, bb)
    except np.linalg.LinAlgError:
        x = np.zeros_like(bb)
        for p in range(len(b)):  # rare fallback: isolate the singular members
            try:
                x[p] = np.linalg.solve(J[p], bb[p])
            except np.linalg.LinAlgError:
                x[p] = np.nan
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
) -> TrackResult:
    """Track all paths of ``hom`` (an object with ``evaluate(X, t, chart) -> (H, H_X, H_t)``) from
    t = 0 to 1.

    Every stage is batched over the active paths: RK4 predictor (the first stage reuses the tangent
    solved together with the last corrector step), ``max_newton`` Newton corrections (contraction
    required, last update below ``newton_tol`` relative).  ``chart`` (N, m) is the per-path affine
    chart (modified in place when a path's chart is re-chosen).  The last ``history`` accepted
    points with 1 - t < ``endgame_start`` are kept for the endgame.  Paths whose step collapses
    below ``h_min`` get status STALLED if 1 - t < ``stall_zone`` (endgame candidates), else FAILED.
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
    evaluate = hom.evaluate
    _, J, Ht = evaluate(X, t, chart)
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
        _, J, Ht = evaluate(Xa + 0.5 * hc * k1, ta + 0.5 * ha, ca)
        k2, ok = _solve(J, -Ht)
        _, J, Ht = evaluate(Xa + 0.5 * hc * k2, ta + 0.5 * ha, ca)
        k3, ok3 = _solve(J, -Ht)
        _, J, Ht = evaluate(Xa + hc * k3, t1, ca)
        k4, ok4 = _solve(J, -Ht)
        ok &= ok3 & ok4
        Y = Xa + hc / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        # Newton corrector at t1; the last iteration also solves for the tangent
        prev = np.full(len(active), np.inf)
        conv = np.zeros(len(active), dtype=bool)
        for k in range(max_newton):
            H, J, Ht = evaluate(Y, t1, ca)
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
            slot = nhist[eg] % history
            hist_X[eg, slot] = X[eg]
            hist_t[eg, slot] = t[eg]
            nhist[eg] += 1
        # re-choose chart when |X| drifts (tangent rescales with X; chart row stays consistent)
        nrm = np.linalg.norm(X[ia], axis=1)
        drift = ia[(nrm > 10.0) | (nrm < 0.1)]
        if drift.size:
            sc = 1.0 / np.linalg.norm(X[drift], axis=1)
            X[drift] *= sc[:, None]
            chart[drift] = X[drift].conj()
            _, J, Ht = evaluate(X[drift], t[drift], chart[drift])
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
        active = active[status[active] < 0]
    status[active] = FAILED  # ran out of steps
    # order the ring buffers chronologically
    order = (nhist[:, None] + np.arange(history)[None, :]) % history
    hist_X = np.take_along_axis(hist_X, order[:, :, None], axis=1)
    hist_t = np.take_along_axis(hist_t, order, axis=1)
    return TrackResult(X=X, t=t, status=status, steps=steps, history=hist_X, history_t=hist_t)
