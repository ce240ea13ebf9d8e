"""The oracles' own Newton polish for quadric systems, independent of the solver's refinement code.

A cross-check must not share code with what it checks: PHCpack's roots are polished here with plain
Newton on F_k(x) = X̂ᵀ Q_k X̂, X̂ = (1, x), written from the forms alone (dF_k/dx = (Q_k + Q_kᵀ) X̂,
without its first entry), one dense solve per root."""

from __future__ import annotations

import numpy as np


def quadric_forms_planar(P: np.ndarray) -> np.ndarray:
    """The planar system of ``P`` (n, 2n, 2n) as forms on X̂ = (1, c_1, s_1, …, c_n, s_n): the n
    equations xᵀ P_i x = 0 and the n circles c_i² + s_i² − 1 = 0."""
    P = np.asarray(P, dtype=float)
    n = P.shape[0]
    forms = np.zeros((2 * n, 2 * n + 1, 2 * n + 1))
    forms[:n, 1:, 1:] = P
    for i in range(n):
        forms[n + i, 1 + 2 * i, 1 + 2 * i] = forms[n + i, 2 + 2 * i, 2 + 2 * i] = 1.0
        forms[n + i, 0, 0] = -1.0
    return forms


def newton_polish(forms: np.ndarray, x: np.ndarray, iters: int = 4) -> np.ndarray:
    """Newton on the quadric system ``forms`` (neq, m, m) from each row of ``x`` (N, m − 1); rows whose
    Jacobian is singular are returned unchanged."""
    Q = np.asarray(forms)
    S = Q + np.swapaxes(Q, 1, 2)
    x = np.array(x, dtype=np.result_type(x, Q, float), copy=True)
    for _ in range(iters):
        X = np.concatenate([np.ones((len(x), 1), x.dtype), x], axis=1)
        F = np.einsum("ra,kab,rb->rk", X, Q, X)
        J = np.einsum("kab,rb->rka", S, X)[:, :, 1:]
        try:
            x = x - np.linalg.solve(J, F[..., None])[..., 0]
        except np.linalg.LinAlgError:  # some root's Jacobian is singular: one at a time
            for r in range(len(x)):
                try:
                    x[r] = x[r] - np.linalg.solve(J[r], F[r])
                except np.linalg.LinAlgError:
                    continue
    return x
