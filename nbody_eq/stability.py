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

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from nbody_eq.model import System

GAMMA_RTOL = 1e-8  # |eigenvalue of γ| below this times max |eigenvalue|: γ counts as singular
AXIS_RTOL = 1e-9  # |Re λ| below this times max |λ|: on the imaginary axis
UNSTABLE_RTOL = 1e-6  # |Re λ| above this times max |λ|: off the axis for sure
CRITERION_RTOL = 1e-9  # strictness of I22 > I11 > I33, relative to the largest moment

D = np.diag([0.0, 1.0, -3.0])  # U/ω0² = ½ Σ ρᵀ D ρ dm (SPEC §3)
EPS = np.zeros((3, 3, 3))
EPS[0, 1, 2] = EPS[1, 2, 0] = EPS[2, 0, 1] = 1.0
EPS[0, 2, 1] = EPS[2, 1, 0] = EPS[1, 0, 2] = -1.0
GEN = np.einsum("qar->aqr", EPS)  # GEN[a] = ẽ_a, the generator of rotations about axis a
E2T = GEN[1]  # ẽ2
# L_M(X)_xy = ε_xrp M_pq ε_qsy X_rs  is  Σ m a~ M b~  for  X = Σ m a bᵀ
L_D = np.einsum("xrp,pq,qsy->xyrs", EPS, D, EPS)
L_E2 = np.einsum("xrp,pq,qsy->xyrs", EPS, E2T, EPS)


def skew(v: np.ndarray) -> np.ndarray:
    """ṽ for v of shape (..., 3): ṽ w = v × w."""
    return np.einsum("xay,...a->...xy", EPS, v)


def _blocks_to_matrix(blocks: np.ndarray) -> np.ndarray:
    """(..., n, n, 3, 3) -> (..., 3n, 3n)."""
    *lead, n, _, _, _ = blocks.shape
    return np.swapaxes(blocks, -3, -2).reshape(*lead, 3 * n, 3 * n)


def _x_sums(system: System, R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """X_kl = Σ_i m_i b_ki b_liᵀ (..., n, n, 3, 3), J_k = R_k I_k R_kᵀ and K*_k, orbit axes."""
    n = system.n
    Astar = np.einsum("...kab,klbc,...ldc->...klad", R, system.A_blocks, R)
    J = np.einsum("...kab,kbc,...kdc->...kad", R, system.inertias, R)
    idx = np.arange(n)
    Kstar = Astar[..., idx, idx, :, :]
    diff = Kstar - J
    Xd = 0.5 * np.trace(diff, axis1=-2, axis2=-1)[..., None, None] * np.eye(3) - diff
    X = -Astar
    X[..., idx, idx, :, :] = Xd
    return X, J, Kstar


def linearise(system: System, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """α, β, γ (each (..., 3n, 3n)) of (4.1-4) at the equilibrium ``rotations`` (..., n, 3, 3).

    Coordinates: φ(i) = small rotation of body i about the orbit axes x1, x2, x3; rows/columns ordered
    body by body.  Batched over leading axes."""
    R = np.asarray(rotations, float)
    n = system.n
    X, J, Kstar = _x_sums(system, R)
    eye = np.eye(3)
    idx = np.arange(n)
    XT = np.swapaxes(X, -1, -2)
    # α: the mass matrix
    alpha = np.trace(X, axis1=-2, axis2=-1)[..., None, None] * eye - XT
    alpha[..., idx, idx, :, :] += J
    # γ: Hessian of U/ω0²
    gamma = -np.einsum("xyrs,...klrs->...klxy", L_D, X)
    Y = X.sum(axis=-3)  # Y_k = Σ_i m_i b_ki ρ_iᵀ
    YD = Y @ D
    diag = 0.5 * (YD + np.swapaxes(YD, -1, -2)) - np.trace(YD, axis1=-2, axis2=-1)[..., None, None] * eye
    S = 0.5 * np.trace(J, axis1=-2, axis2=-1)[..., None, None] * eye - J  # second moments of each body
    P = S @ D + D @ S
    M = np.einsum("pq,aqr,...rs,bsp->...ab", D, GEN, S, GEN)
    body = 0.5 * ((P - np.trace(P, axis1=-2, axis2=-1)[..., None, None] * eye) - (M + np.swapaxes(M, -1, -2)))
    gamma[..., idx, idx, :, :] += diag + body
    # β: gyroscopic matrix
    beta = -2.0 * np.einsum("xyrs,...klrs->...klxy", L_E2, X)
    v = np.trace(J, axis1=-2, axis2=-1)[..., None] * eye[1] - 2.0 * J[..., :, 1]
    beta[..., idx, idx, :, :] += skew(v)
    return _blocks_to_matrix(alpha), _blocks_to_matrix(beta), _blocks_to_matrix(gamma)


# ============================================================================================ verdicts
def _map_chunks(func, arrays: tuple[np.ndarray, ...], chunk: int = 2048, workers: int = 2) -> np.ndarray:
    """Apply ``func`` to chunks of the leading axis of ``arrays`` (in threads: LAPACK releases the GIL)."""
    count = len(arrays[0])
    if count <= chunk:
        return func(*arrays)
    starts = range(0, count, chunk)
    with ThreadPoolExecutor(workers) as pool:
        parts = list(pool.map(lambda s: func(*(a[s:s + chunk] for a in arrays)), starts))
    return np.concatenate(parts)


def hamiltonian_matrix(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """The first-order form of α x'' + β x' + γ x = 0 (time in units of 1/ω0), after the congruence
    with the Cholesky factor of α: [[0, E], [−K̂, −Ĝ]], K̂ = L⁻¹γL⁻ᵀ, Ĝ = L⁻¹βL⁻ᵀ.  With β skew and γ
    symmetric its spectrum is symmetric about both axes (Hamiltonian structure).  Shape (..., 6n, 6n)."""
    L = np.linalg.cholesky(alpha)
    Linv = np.linalg.inv(L)
    Kh = Linv @ gamma @ np.swapaxes(Linv, -1, -2)
    Gh = Linv @ beta @ np.swapaxes(Linv, -1, -2)
    m = alpha.shape[-1]
    H = np.zeros((*alpha.shape[:-2], 2 * m, 2 * m))
    H[..., :m, m:] = np.eye(m)
    H[..., m:, :m] = -Kh
    H[..., m:, m:] = -Gh
    return H


def pencil_eigenvalues(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """Roots λ of det(λ²α + λβ + γ) = 0 (in units of ω0), shape (..., 6n), batched."""
    return _map_chunks(lambda a, b, g: np.linalg.eigvals(hamiltonian_matrix(a, b, g)),
                       (alpha, beta, gamma), chunk=512)


def axis_test(lams: np.ndarray, *, axis_rtol: float = AXIS_RTOL,
              unstable_rtol: float = UNSTABLE_RTOL) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decide, per row of roots λ of a Hamiltonian (gyroscopic) pencil, whether all lie on the imaginary
    axis.  Returns (status, max_re, scale): status 0 = all on the axis (|Re λ| <= axis_rtol·max|λ|),
    1 = off the axis (a root with Re λ > unstable_rtol·max|λ| *and* its mirror image −λ̄ present, as the
    structure demands), 2 = too close to the axis to decide (or the computed spectrum lacks the mirror
    symmetry it must have)."""
    scale = np.maximum(np.abs(lams).max(axis=-1), np.finfo(float).tiny)
    re = lams.real
    max_re = np.abs(re).max(axis=-1)
    hi = unstable_rtol * scale
    n_right = (re > hi[..., None]).sum(axis=-1)
    n_left = (re < -hi[..., None]).sum(axis=-1)
    status = np.full(lams.shape[:-1], 2, dtype=int)
    status[max_re <= axis_rtol * scale] = 0
    status[(n_right > 0) & (n_right == n_left)] = 1
    return status, max_re, scale


def inertia_criterion(system: System, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(passes, moments): moments (..., 3) are the system's central moments about x1, x2, x3 (its
    principal moments at an equilibrium, where the system inertia is diagonal in orbit axes, 4.3-5);
    passes is I22 > I11 > I33 (4.3), strict by CRITERION_RTOL of the largest moment."""
    J = system.system_inertia(np.asarray(rotations, float))
    moments = np.einsum("...xx->...x", J)
    tol = CRITERION_RTOL * np.abs(moments).max(axis=-1)
    ok = (moments[..., 1] - moments[..., 0] > tol) & (moments[..., 0] - moments[..., 2] > tol)
    return ok, moments


def classify(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, *, gamma_rtol: float = GAMMA_RTOL,
             axis_rtol: float = AXIS_RTOL, unstable_rtol: float = UNSTABLE_RTOL) -> list[dict]:
    """Verdicts for a batch of linearisations (..., m, m) -> flat list of dicts (see :func:`assess`).

    Cheap criteria first: γ positive definite -> stable (Kelvin–Tait–Chetaev); an odd number of
    negative eigenvalues -> unstable (det γ < 0, so the even polynomial det(λ²α+λβ+γ) has a real
    positive root); γ singular -> undetermined.  Only an even, non-zero number of negative eigenvalues
    needs the quadratic eigenvalue problem."""
    m = gamma.shape[-1]
    a, b, g = (x.reshape(-1, m, m) for x in (alpha, beta, gamma))
    ev = _map_chunks(np.linalg.eigvalsh, (g,), chunk=4096)
    scale = np.maximum(np.abs(ev).max(axis=-1), np.finfo(float).tiny)
    tol = gamma_rtol * scale
    singular = (np.abs(ev) <= tol[:, None]).any(axis=-1)
    neg = (ev < -tol[:, None]).sum(axis=-1)
    need = np.flatnonzero(~singular & (neg > 0) & (neg % 2 == 0))
    status = np.zeros(len(g), dtype=int)
    growth = np.full(len(g), np.nan)
    ratio = np.full(len(g), np.nan)
    if len(need):
        lams = pencil_eigenvalues(a[need], b[need], g[need])
        st, max_re, lam_scale = axis_test(lams, axis_rtol=axis_rtol, unstable_rtol=unstable_rtol)
        status[need] = st
        growth[need] = lams.real.max(axis=-1)
        ratio[need] = max_re / lam_scale
    out = []
    for k in range(len(g)):
        smallest = float(np.abs(ev[k]).min())
        entry = {"verdict": "", "reason": None, "negative_modes": int(neg[k]),
                 "min_gamma_eigenvalue": float(ev[k, 0])}
        if singular[k]:
            entry["verdict"] = "undetermined"
            entry["reason"] = (f"gamma is singular within relative tolerance {gamma_rtol:g} (smallest "
                               f"|eigenvalue| {smallest:.3g} of {scale[k]:.3g}): a continuum of equilibria "
                               "or a degenerate case; the linearisation does not decide")
        elif neg[k] == 0:
            entry["verdict"] = "stable"
        elif neg[k] % 2 == 1:
            entry["verdict"] = "unstable"
            entry["reason"] = (f"odd number ({int(neg[k])}) of negative gamma eigenvalues: a real "
                               "positive root of det(λ²α + λβ + γ)")
        elif status[k] == 0:
            entry["verdict"] = "gyroscopic"
            entry["reason"] = (f"{int(neg[k])} negative gamma eigenvalues, yet every root of "
                               "det(λ²α + λβ + γ) is purely imaginary: stable without damping only")
        elif status[k] == 1:
            entry["verdict"] = "unstable"
            entry["reason"] = (f"{int(neg[k])} negative gamma eigenvalues; a root of det(λ²α + λβ + γ) "
                               f"with growth rate {growth[k]:.6g} ω0")
        else:
            entry["verdict"] = "undetermined"
            entry["reason"] = (f"{int(neg[k])} negative gamma eigenvalues; a root of det(λ²α + λβ + γ) is "
                               f"too close to the imaginary axis to decide (|Re λ|/max|λ| = {ratio[k]:.2g}, "
                               f"between {axis_rtol:g} and {unstable_rtol:g})")
        out.append(entry)
    return out


def assess(system: System, rotations_batch: np.ndarray, **tolerances) -> list[dict]:
    """The ``stability`` object of each equilibrium in a batch (N, n, 3, 3)::

        {"verdict": "stable" | "gyroscopic" | "unstable" | "undetermined",
         "reason": str | None,            # why, for everything but plain "stable"
         "inertia_criterion": bool,       # I22 > I11 > I33 for the system's central moments (4.3)
         "principal_moments": [I11, I22, I33],   # system moments about x1, x2, x3
         "negative_modes": int,           # negative eigenvalues of γ
         "min_gamma_eigenvalue": float}   # in mass·length² (γ = Hessian of U/ω0²)

    Linearised in chunks so that 10⁵ equilibria of 10 bodies fit in memory."""
    R = np.asarray(rotations_batch, float)
    if R.ndim == 3:
        R = R[None]
    if len(R) == 0:
        return []
    ok, moments = inertia_criterion(system, R)

    def lin(chunk):
        return np.stack(linearise(system, chunk), axis=1)

    out: list[dict] = []
    step = 8192
    for s in range(0, len(R), step):
        abg = _map_chunks(lin, (R[s:s + step],), chunk=1024)
        out.extend(classify(abg[:, 0], abg[:, 1], abg[:, 2], **tolerances))
    for k, entry in enumerate(out):
        entry["inertia_criterion"] = bool(ok[k])
        entry["principal_moments"] = [float(x) for x in moments[k]]
    return out
