"""Linear stability of the equilibria (Wittenburg §4): linearisation, verdicts, joint mechanisms,
joint reaction forces, smallest stabilising spring.

Linearisation (4.1-4)::

    α φ̈ + ω0 β φ̇ + ω0² γ φ = 0,     φ = (φ(1), ..., φ(n)),  φ(i) small rotation of body i about x1, x2, x3

with body axes re-chosen parallel to the orbit axes at the equilibrium (Θ* = E), i.e. the perturbed
attitude is R_i = exp(φ̃(i)) R_i*.  The matrices are derived here from the Lagrangian of the motion
relative to the rotating orbit frame (system CM fixed):

- α: the mass matrix (kinetic energy of relative motion = ½ φ̇ᵀ α φ̇), symmetric positive definite;
- β: the gyroscopic matrix, skew; from the term ω0 x2 · H_rel linear in φ̇ (H_rel = angular momentum
  of the relative motion about the system CM);
- γ: the Hessian of the effective potential U/ω0² = ½ ∫ [(ρ·x2)² − 3 (ρ·x3)²] dm.

Everything is written with the sums X_kl = Σ_i m_i b_ki b_liᵀ (b_ki = R_k B_ki, orbit axes), which the
model's A matrix gives in closed form: X_kl = −R_k A_kl R_lᵀ (k ≠ l) and, with K* − J = tr(X_kk) E − X_kk,
X_kk = ½ tr(K* − J) E − (K* − J) (J = R I Rᵀ).  The result agrees with (4.1-5..7) read with
K12 etc. = −(matrix entries); the tests check it against finite differences of independent forms.

Time is measured in units of 1/ω0 throughout (τ = ω0 t): eigenvalues λ of det(λ²α + λβ + γ) = 0 are
growth rates / angular frequencies in units of ω0.  Joint springs k and dampers c therefore enter as
k/ω0² and c/ω0 (``stiffness_scale``); without an orbit they are read as already in units of
ω0²·mass·length² and ω0·mass·length².
"""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.so3 import skew

D = np.diag([0.0, 1.0, -3.0])  # U/ω0² = ½ Σ ρᵀ D ρ dm (docs/physics.md §3)
EPS = np.zeros((3, 3, 3))
EPS[0, 1, 2] = EPS[1, 2, 0] = EPS[2, 0, 1] = 1.0
EPS[0, 2, 1] = EPS[2, 1, 0] = EPS[1, 0, 2] = -1.0
GEN = np.einsum("qar->aqr", EPS)  # GEN[a] = ẽ_a, the generator of rotations about axis a
E2T = GEN[1]  # ẽ2
# L_M(X)_xy = ε_xrp M_pq ε_qsy X_rs  is  Σ m a~ M b~  for  X = Σ m a bᵀ
L_D = np.einsum("xrp,pq,qsy->xyrs", EPS, D, EPS).reshape(9, 9).T.copy()  # X9 @ L_D = L_D(X)9
L_E2 = np.einsum("xrp,pq,qsy->xyrs", EPS, E2T, EPS).reshape(9, 9).T.copy()
# M_ab = tr(D ẽ_a S ẽ_b) is linear in S
M_OF_S = np.einsum("pq,aqr,bsp->abrs", D, GEN, GEN).reshape(9, 9).T.copy()


def _lin9(X: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Apply a linear map on 3x3 matrices given as a 9x9 matrix (right-multiplication form)."""
    return (X.reshape(*X.shape[:-2], 9) @ L).reshape(X.shape)


def _blocks_to_matrix(blocks: np.ndarray) -> np.ndarray:
    """(..., n, n, 3, 3) -> (..., 3n, 3n)."""
    *lead, n, _, _, _ = blocks.shape
    return np.swapaxes(blocks, -3, -2).reshape(*lead, 3 * n, 3 * n)


def _x_sums(system: System, R: np.ndarray) -> tuple[np.ndarray, np.ndarray, None]:
    """X_kl = Σ_i m_i b_ki b_liᵀ (..., n, n, 3, 3) with b_ki = R_k B_ki, and J_k = R_k I_k R_kᵀ (orbit axes).

    X as one product: with W[(k, a), i] = √m_i (b_ki)_a, the 3n x 3n matrix of all X_kl is W Wᵀ."""
    n = system.n
    b = np.einsum("...kab,kib->...kai", R, system.B * np.sqrt(system.masses)[None, :, None])
    W = b.reshape(*R.shape[:-3], 3 * n, n)
    X = (W @ np.swapaxes(W, -1, -2)).reshape(*R.shape[:-3], n, 3, n, 3)
    J = np.einsum("...kab,kbc,...kdc->...kad", R, system.inertias, R)
    return np.swapaxes(X, -3, -2), J, None


def linearise(system: System, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """α, β, γ of (4.1-4) at the equilibrium ``rotations``.

    Coordinates: φ(i) = small rotation of body i about the orbit axes x1, x2, x3; rows/columns ordered
    body by body.  Batched over leading axes.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibrium attitudes (..., n, 3, 3).

    Returns
    -------
    tuple of numpy.ndarray
        α (mass matrix), β (gyroscopic, skew), γ (stiffness), each (..., 3n, 3n).
    """
    X, J, _ = _x_sums(system, np.asarray(rotations, float))
    alpha, beta = _alpha_beta(X, J)
    return alpha, beta, _gamma(X, J)


def _gamma(X: np.ndarray, J: np.ndarray) -> np.ndarray:
    """γ = Hessian of U/ω0² from the sums X and the bodies' inertias J (orbit axes)."""
    n = X.shape[-3]
    eye = np.eye(3)
    idx = np.arange(n)
    gamma = -_lin9(X, L_D)
    Y = X.sum(axis=-3)  # Y_k = Σ_i m_i b_ki ρ_iᵀ
    YD = Y @ D
    diag = 0.5 * (YD + np.swapaxes(YD, -1, -2)) - np.trace(YD, axis1=-2, axis2=-1)[..., None, None] * eye
    S = 0.5 * np.trace(J, axis1=-2, axis2=-1)[..., None, None] * eye - J  # second moments of each body
    P = S @ D + D @ S
    M = _lin9(S, M_OF_S)
    body = 0.5 * ((P - np.trace(P, axis1=-2, axis2=-1)[..., None, None] * eye) - (M + np.swapaxes(M, -1, -2)))
    gamma[..., idx, idx, :, :] += diag + body
    return _blocks_to_matrix(gamma)


def _alpha_beta(X: np.ndarray, J: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """α (mass matrix) and β (gyroscopic matrix) from the sums X and the inertias J (orbit axes)."""
    n = X.shape[-3]
    eye = np.eye(3)
    idx = np.arange(n)
    alpha = np.trace(X, axis1=-2, axis2=-1)[..., None, None] * eye - np.swapaxes(X, -1, -2)
    alpha[..., idx, idx, :, :] += J
    beta = -2.0 * _lin9(X, L_E2)
    v = np.trace(J, axis1=-2, axis2=-1)[..., None] * eye[1] - 2.0 * J[..., :, 1]
    beta[..., idx, idx, :, :] += skew(v)
    return _blocks_to_matrix(alpha), _blocks_to_matrix(beta)

