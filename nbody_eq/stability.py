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
import os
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
L_D = np.einsum("xrp,pq,qsy->xyrs", EPS, D, EPS).reshape(9, 9).T.copy()  # X9 @ L_D = L_D(X)9
L_E2 = np.einsum("xrp,pq,qsy->xyrs", EPS, E2T, EPS).reshape(9, 9).T.copy()
# M_ab = tr(D ẽ_a S ẽ_b) is linear in S
M_OF_S = np.einsum("pq,aqr,bsp->abrs", D, GEN, GEN).reshape(9, 9).T.copy()


def _lin9(X: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Apply a linear map on 3x3 matrices given as a 9x9 matrix (right-multiplication form)."""
    return (X.reshape(*X.shape[:-2], 9) @ L).reshape(X.shape)


def skew(v: np.ndarray) -> np.ndarray:
    """ṽ for v of shape (..., 3): ṽ w = v × w."""
    return np.einsum("xay,...a->...xy", EPS, v)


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
    """α, β, γ (each (..., 3n, 3n)) of (4.1-4) at the equilibrium ``rotations`` (..., n, 3, 3).

    Coordinates: φ(i) = small rotation of body i about the orbit axes x1, x2, x3; rows/columns ordered
    body by body.  Batched over leading axes."""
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


# ============================================================================================ verdicts
def _map_chunks(func, arrays: tuple[np.ndarray, ...], chunk: int = 64) -> np.ndarray:
    """Apply ``func`` to chunks of the leading axis of ``arrays`` and concatenate: small chunks keep the
    (chunk, 3n, 3n) work arrays in cache, which is several times faster than one big batch."""
    count = len(arrays[0])
    if count <= chunk:
        return func(*arrays)
    return np.concatenate([func(*(a[s:s + chunk] for a in arrays)) for s in range(0, count, chunk)])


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
    return _map_chunks(lambda a, b, g: np.linalg.eigvals(hamiltonian_matrix(a, b, g)), (alpha, beta, gamma))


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
    R = np.asarray(rotations, float)
    rho = system.cm_positions(R)
    own = np.einsum("...ixa,ia,...ixa->...x", R, np.einsum("iaa->ia", system.inertias), R)
    if np.any(system.inertias - np.einsum("iaa->ia", system.inertias)[..., None] * np.eye(3)):
        own = np.einsum("...xx->...x", (R @ system.inertias @ np.swapaxes(R, -1, -2)).sum(axis=-3))
    sq = np.einsum("i,...ix,...ix->...i", system.masses, rho, rho)
    moments = own + sq.sum(axis=-1)[..., None] - np.einsum("i,...ix->...x", system.masses, rho * rho)
    tol = CRITERION_RTOL * np.abs(moments).max(axis=-1)
    ok = (moments[..., 1] - moments[..., 0] > tol) & (moments[..., 0] - moments[..., 2] > tol)
    return ok, moments


VERDICTS = ("stable", "gyroscopic", "unstable", "undetermined")
_STABLE, _GYRO, _UNSTABLE, _UNDET = range(4)
# why: 0 plain, 1 singular γ, 2 odd count, 3 real root found by a sign change, 4 complex root off the axis,
# 5 too close to the axis, 6 all roots on the axis


def _classify_chunk(g: np.ndarray, alpha_beta, gamma_rtol: float, axis_rtol: float,
                    unstable_rtol: float) -> np.ndarray:
    """Verdict codes and numbers for a chunk of linearisations (k, m, m): array (k, 8) of
    [verdict, why, negative count, min eigenvalue, smallest |eigenvalue|, max |eigenvalue|, x, y]
    with x, y the evidence of ``why`` (growth rate / bracket, axis ratio).  ``alpha_beta(index)`` gives
    α and β of the selected rows: only the undecided ones need them."""
    k = len(g)
    ev = np.linalg.eigvalsh(g)
    scale = np.maximum(np.abs(ev).max(axis=-1), np.finfo(float).tiny)
    tol = gamma_rtol * scale
    singular = (np.abs(ev) <= tol[:, None]).any(axis=-1)
    neg = (ev < -tol[:, None]).sum(axis=-1)
    out = np.zeros((k, 8))
    out[:, 2], out[:, 3], out[:, 4], out[:, 5] = neg, ev[:, 0], np.abs(ev).min(axis=-1), scale
    out[:, 6:] = np.nan
    verdict, why = out[:, 0], out[:, 1]
    verdict[:] = _STABLE
    odd = ~singular & (neg % 2 == 1)
    verdict[odd], why[odd] = _UNSTABLE, 2
    verdict[singular], why[singular] = _UNDET, 1
    need = np.flatnonzero(~singular & (neg > 0) & (neg % 2 == 0))
    if len(need) == 0:
        return out
    # Congruence with the Cholesky factor of α: λ²E + λĜ + K̂, K̂ with the inertia of γ.
    a, b = alpha_beta(need)
    gn = g[need]
    m = g.shape[-1]
    # Cheap certificate first: det(λ²α + λβ + γ) is > 0 at λ = 0 (even count) and for λ -> ∞, so a
    # negative value at some real λ > 0 proves a real positive root in (0, λ).  Try λ near the square
    # roots of the most negative eigenvalues of γ over the mean of α (roughly where an uncoupled
    # negative mode would have its root); the certificate is exact, the guess only decides how often
    # the eigenvalue problem below is needed.
    kev = ev[need] / (np.trace(a, axis1=-2, axis2=-1) / m)[:, None]
    bracket = np.full(len(need), np.nan)
    for f in (0.3, 0.6, 1.0):  # each trial settles about half of what is left
        for j in range(min(4, m)):
            lam = f * np.sqrt(np.maximum(-kev[:, j], 0.0))
            open_ = np.isnan(bracket) & (lam > 0)
            if not open_.any():
                continue
            lo = lam[open_][:, None, None]
            sign, _ = np.linalg.slogdet(lo * lo * a[open_] + lo * b[open_] + gn[open_])
            hit = np.flatnonzero(open_)[sign < 0]
            bracket[hit] = lam[hit]
    found = ~np.isnan(bracket)
    verdict[need[found]], why[need[found]], out[need[found], 6] = _UNSTABLE, 3, bracket[found]
    rest = np.flatnonzero(~found)
    if len(rest) == 0:
        return out
    lams = np.linalg.eigvals(hamiltonian_matrix(a[rest], b[rest], gn[rest]))
    st, max_re, lam_scale = axis_test(lams, axis_rtol=axis_rtol, unstable_rtol=unstable_rtol)
    idx = need[rest]
    verdict[idx] = np.choose(st, [_GYRO, _UNSTABLE, _UNDET])
    why[idx] = np.choose(st, [6, 4, 5])
    out[idx, 6] = lams.real.max(axis=-1)
    out[idx, 7] = max_re / lam_scale
    return out


def _describe(row: np.ndarray, gamma_rtol: float, axis_rtol: float, unstable_rtol: float) -> dict:
    verdict, why, neg = VERDICTS[int(row[0])], int(row[1]), int(row[2])
    reason = None
    if why == 1:
        reason = (f"gamma is singular within relative tolerance {gamma_rtol:g} (smallest |eigenvalue| "
                  f"{row[4]:.3g} of {row[5]:.3g}): a continuum of equilibria or a degenerate case; the "
                  "linearisation does not decide")
    elif why == 2:
        reason = (f"odd number ({neg}) of negative gamma eigenvalues: a real positive root of "
                  "det(λ²α + λβ + γ)")
    elif why == 3:
        reason = (f"{neg} negative gamma eigenvalues; det(λ²α + λβ + γ) changes sign on the real axis: "
                  f"a real root with growth rate between 0 and {row[6]:.6g} ω0")
    elif why == 4:
        reason = (f"{neg} negative gamma eigenvalues; a root of det(λ²α + λβ + γ) with growth rate "
                  f"{row[6]:.6g} ω0")
    elif why == 5:
        reason = (f"{neg} negative gamma eigenvalues; a root of det(λ²α + λβ + γ) is too close to the "
                  f"imaginary axis to decide (|Re λ|/max|λ| = {row[7]:.2g}, between {axis_rtol:g} and "
                  f"{unstable_rtol:g})")
    elif why == 6:
        reason = (f"{neg} negative gamma eigenvalues, yet every root of det(λ²α + λβ + γ) is purely "
                  "imaginary: stable without damping only, destroyed by any damping")
    return {"verdict": verdict, "reason": reason, "negative_modes": neg,
            "min_gamma_eigenvalue": float(row[3])}


def classify(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, *, gamma_rtol: float = GAMMA_RTOL,
             axis_rtol: float = AXIS_RTOL, unstable_rtol: float = UNSTABLE_RTOL) -> list[dict]:
    """Verdicts for a batch of linearisations (..., m, m) -> flat list of dicts (see :func:`assess`).

    Cheap criteria first: γ positive definite -> stable (Kelvin–Tait–Chetaev); an odd number of
    negative eigenvalues -> unstable (det γ < 0, so the even polynomial det(λ²α+λβ+γ) has a real
    positive root); γ singular -> undetermined.  Only an even, non-zero number of negative eigenvalues
    needs more: a sign change of det(λ²α+λβ+γ) on the real axis, and failing that the quadratic
    eigenvalue problem (Hamiltonian form) with the axis test of :func:`axis_test`."""
    m = gamma.shape[-1]
    a, b, g = (x.reshape(-1, m, m) for x in (alpha, beta, gamma))
    tols = (gamma_rtol, axis_rtol, unstable_rtol)
    rows = _map_chunks(lambda a, b, g: _classify_chunk(g, lambda i: (a[i], b[i]), *tols), (a, b, g))
    return [_describe(row, *tols) for row in rows]


PARALLEL_MIN = 20_000  # batches at least this large are split over worker processes


def _assess_rows(system: System, R: np.ndarray, tols: tuple[float, float, float]) -> np.ndarray:
    def chunk(Rc: np.ndarray) -> np.ndarray:
        X, J, _ = _x_sums(system, Rc)
        rows = _classify_chunk(_gamma(X, J), lambda i: _alpha_beta(X[i], J[i]), *tols)
        ok, moments = inertia_criterion(system, Rc)
        return np.column_stack([rows, ok, moments])

    return _map_chunks(chunk, (R,))


def assess(system: System, rotations_batch: np.ndarray, *, workers: int | None = None,
           gamma_rtol: float = GAMMA_RTOL, axis_rtol: float = AXIS_RTOL,
           unstable_rtol: float = UNSTABLE_RTOL) -> list[dict]:
    """The ``stability`` object of each equilibrium in a batch (N, n, 3, 3)::

        {"verdict": "stable" | "gyroscopic" | "unstable" | "undetermined",
         "reason": str | None,            # why, for everything but plain "stable"
         "inertia_criterion": bool,       # I22 > I11 > I33 for the system's central moments (4.3)
         "principal_moments": [I11, I22, I33],   # system moments about x1, x2, x3
         "negative_modes": int,           # negative eigenvalues of γ
         "min_gamma_eigenvalue": float}   # in mass·length² (γ = Hessian of U/ω0²)

    Works in chunks of 64; batches of at least PARALLEL_MIN are split over ``workers`` processes
    (default: the number of CPUs; 1 = serial)."""
    R = np.asarray(rotations_batch, float)
    if R.ndim == 3:
        R = R[None]
    if len(R) == 0:
        return []
    tols = (gamma_rtol, axis_rtol, unstable_rtol)
    workers = (os.cpu_count() or 1) if workers is None else workers
    rows = None
    if workers > 1 and len(R) >= PARALLEL_MIN:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        try:
            ctx = multiprocessing.get_context("fork")
            parts = np.array_split(R, workers)
            with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
                rows = np.concatenate(list(pool.map(_assess_rows, [system] * workers, parts,
                                                    [tols] * workers)))
        except (ValueError, OSError):  # no fork on this platform, or no processes allowed
            rows = None
    if rows is None:
        rows = _assess_rows(system, R, tols)
    out = []
    for row in rows:
        entry = _describe(row, *tols)
        entry["inertia_criterion"] = bool(row[8])
        entry["principal_moments"] = [float(x) for x in row[9:12]]
        out.append(entry)
    return out


# ============================================================================================ joints
FREE_AXES = {"ball": 3, "hinge": 1, "universal": 2}


@dataclass(frozen=True)
class Mechanism:
    """How a joint is built: ``type`` ball | hinge | universal; ``axes`` as in the config (hinge: its
    axis in the first body's axes; universal: first axis in the first body, second in the second;
    ball: none — its three free axes are the first body's e1, e2, e3); ``stiffness`` and ``damping``
    per free axis, in N·m/rad and N·m·s/rad when the orbit is given, else in units of ω0²·mass·length²
    and ω0·mass·length²."""

    type: str = "ball"
    axes: tuple[np.ndarray, ...] = ()
    stiffness: tuple[float, ...] = ()
    damping: tuple[float, ...] = ()

    @classmethod
    def of(cls, joint) -> Mechanism:
        return cls(joint.type, tuple(joint.axes), tuple(joint.stiffness), tuple(joint.damping))

    @property
    def free(self) -> int:
        return FREE_AXES[self.type]

    def values(self, which: str) -> np.ndarray:
        raw = getattr(self, which)
        return np.zeros(self.free) if len(raw) == 0 else np.broadcast_to(np.asarray(raw, float), (self.free,))


def mechanisms_of(system: System, overrides: dict[int, Mechanism] | None = None) -> list[Mechanism]:
    """The mechanism of every joint: the config's, replaced by ``overrides`` (joint index -> Mechanism)."""
    overrides = overrides or {}
    return [overrides.get(a, Mechanism.of(j)) for a, j in enumerate(system.joints)]


def joint_axes(system: System, rotations: np.ndarray, a: int, mech: Mechanism) -> np.ndarray:
    """The free axes of joint a at the equilibrium, orbit axes, as columns (3, d)."""
    R = np.asarray(rotations, float)
    first, second = system.joints[a].bodies
    if mech.type == "ball":
        return R[first].copy()
    if mech.type == "hinge":
        f = R[first] @ np.asarray(mech.axes[0], float)
        return (f / np.linalg.norm(f))[:, None]
    if mech.type == "universal":
        f1 = R[first] @ np.asarray(mech.axes[0], float)
        f2 = R[second] @ np.asarray(mech.axes[1], float)
        F = np.column_stack([f1 / np.linalg.norm(f1), f2 / np.linalg.norm(f2)])
        if np.linalg.norm(np.cross(F[:, 0], F[:, 1])) < 1e-9:
            raise ValueError(f"joint '{system.joints[a].name}': the two axes of a universal joint must not "
                             "be parallel")
        return F
    raise ValueError(f"joint '{system.joints[a].name}': unknown joint type '{mech.type}'")


def free_coordinates(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]
                     ) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """N (3n x m) with φ = N q: q = the reference body's rotation (3) and, per joint in index order, the
    rotation of the farther body relative to the nearer one about each free axis.  Also the owner of
    every column: (-1, axis) for the reference body, (joint, axis) otherwise."""
    n = system.n
    cols: list[tuple[int, int]] = [(-1, 0), (-1, 1), (-1, 2)]
    axes = []
    for a, mech in enumerate(mechanisms):
        F = joint_axes(system, rotations, a, mech)
        axes.append((len(cols), F))
        cols.extend((a, s) for s in range(F.shape[1]))
    N = np.zeros((3 * n, len(cols)))
    N[0:3, 0:3] = np.eye(3)
    done, stack = {0}, [0]
    while stack:  # from the reference body outwards
        i = stack.pop()
        for a in system.joints_of[i]:
            k = system.joints[a].other(i)
            if k in done:
                continue
            start, F = axes[a]
            N[3 * k:3 * k + 3] = N[3 * i:3 * i + 3]
            N[3 * k:3 * k + 3, start:start + F.shape[1]] += F
            done.add(k)
            stack.append(k)
    return N, cols


def stiffness_scale(system: System) -> tuple[float, float]:
    """Factors turning spring and damper constants into the dimensionless time of the linearisation:
    (1/ω0², 1/ω0) with an orbit, (1, 1) without (constants then read in units of ω0²·mass·length² and
    ω0·mass·length²)."""
    w = system.mean_motion
    return (1.0 / w**2, 1.0 / w) if w else (1.0, 1.0)


def reduced_system(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> dict:
    """α, β, γ, Δ in the free coordinates: Nᵀ α N, Nᵀ β N (still skew), Nᵀ γ N + diag(k/ω0²) (still
    symmetric), diag(c/ω0).  Springs are relaxed at the equilibrium, so it stays one."""
    R = np.asarray(rotations, float)
    alpha, beta, gamma = linearise(system, R)
    N, cols = free_coordinates(system, R, mechanisms)
    ks, cs = stiffness_scale(system)
    k = np.zeros(len(cols))
    c = np.zeros(len(cols))
    for col, (a, s) in enumerate(cols):
        if a >= 0:
            k[col] = mechanisms[a].values("stiffness")[s] * ks
            c[col] = mechanisms[a].values("damping")[s] * cs
    return {"N": N, "columns": cols, "alpha": N.T @ alpha @ N, "beta": N.T @ beta @ N,
            "gamma": N.T @ gamma @ N + np.diag(k), "gamma_joints_free": N.T @ gamma @ N,
            "damping": np.diag(c), "spring": k}


def analyse_mechanisms(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> dict:
    """Stability with the given joint mechanisms (springs relaxed at the equilibrium):

    - ``verdict_complete_damping``: stable iff the reduced stiffness is positive definite
      (Kelvin–Tait–Chetaev), else unstable (undetermined when singular);
    - ``verdict_undamped``: the four-way verdict of the reduced, undamped pencil;
    - ``damped_eigenvalues``: roots with only the given dampers; ``asymptotically_stable`` when every
      real part is negative (possible with joint dampers alone when the damping is pervasive, i.e. no
      mode leaves the damped joints at rest)."""
    red = reduced_system(system, rotations, mechanisms)
    a, b, g, d = red["alpha"], red["beta"], red["gamma"], red["damping"]
    ev = np.linalg.eigvalsh(g)
    scale = max(float(np.abs(ev).max()), np.finfo(float).tiny)
    if np.abs(ev).min() <= GAMMA_RTOL * scale:
        complete = "undetermined"
    else:
        complete = "stable" if ev[0] > 0 else "unstable"
    undamped = classify(a, b, g)[0]
    lams = np.linalg.eigvals(hamiltonian_matrix(a, b + d, g))
    lams = lams[np.lexsort((lams.imag, -lams.real))]
    lam_scale = max(float(np.abs(lams).max()), np.finfo(float).tiny)
    max_re = float(lams.real.max())
    return {"free_coordinates": len(red["columns"]), "reduced_gamma_eigenvalues": ev.tolist(),
            "verdict_complete_damping": complete, "verdict_undamped": undamped["verdict"],
            "reason_undamped": undamped["reason"],
            "damped_eigenvalues": [[float(x.real), float(x.imag)] for x in lams],
            "max_real_part": max_re,
            "asymptotically_stable": bool(max_re < -AXIS_RTOL * lam_scale)}


def min_stiffness(system: System, rotations: np.ndarray, joint: int, *, per_axis: bool = False,
                  mechanisms: list[Mechanism] | None = None, rtol: float = 1e-10) -> dict:
    """The smallest spring stiffness at ``joint`` that makes the equilibrium stable with damping (the
    reduced stiffness positive definite), the same on all its free axes — or, with ``per_axis``, on
    each free axis alone, the others keeping their given springs.  The smallest eigenvalue of
    Γ(k) = Γ0 + k P (P the projector on the joint's columns) is concave and non-decreasing in k and
    tends, as k -> ∞, to the smallest eigenvalue of Γ0 with the joint locked; if that is not positive no
    spring helps.  Otherwise: bracket by doubling, then bisection.

    Stiffness is reported dimensionless (units of ω0²·mass·length²) and, with an orbit, in N·m/rad."""
    mechanisms = mechanisms or mechanisms_of(system)
    mech = mechanisms[joint]
    red = reduced_system(system, rotations, mechanisms)
    cols = red["columns"]
    G0 = red["gamma"]
    own = [c for c, (a, _) in enumerate(cols) if a == joint]
    targets = [[c] for c in own] if per_axis else [own]
    ks, _ = stiffness_scale(system)
    scale = max(float(np.abs(np.linalg.eigvalsh(G0)).max()), np.finfo(float).tiny)
    tol = GAMMA_RTOL * scale
    results = []
    for target in targets:
        base = G0.copy()
        base[target, target] -= red["spring"][target]  # replace, not add to, the given springs there
        P = np.zeros(len(cols))
        P[target] = 1.0

        def smallest(k: float, base=base, P=P) -> float:
            return float(np.linalg.eigvalsh(base + k * np.diag(P))[0])

        keep = [c for c in range(len(cols)) if c not in target]
        locked = float(np.linalg.eigvalsh(base[np.ix_(keep, keep)])[0])
        entry: dict = {"axes": [int(cols[c][1]) for c in target], "locked_min_eigenvalue": locked}
        if smallest(0.0) > tol:
            entry.update(exists=True, stiffness=0.0,
                         reason="already stable with damping without a spring on these axes")
        elif locked <= tol:
            entry.update(exists=False, stiffness=None,
                         reason=("no stiffness suffices: even with the joint locked about these axes the "
                                 f"reduced stiffness has smallest eigenvalue {locked:.6g}"
                                 + (" (the system violates the inertia criterion, 4.3)"
                                    if not bool(inertia_criterion(system, rotations)[0]) else "")))
        else:
            lo, hi = 0.0, scale
            while smallest(hi) <= tol:
                lo, hi = hi, 2.0 * hi
            while hi - lo > rtol * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if smallest(mid) <= tol else (lo, mid)
            entry.update(exists=True, stiffness=hi, reason=None)
        if entry["stiffness"] is not None and system.mean_motion:
            entry["stiffness_si"] = entry["stiffness"] / ks
        results.append(entry)
    out = {"joint": system.joints[joint].name, "type": mech.type, "per_axis": per_axis,
           "units": "N·m/rad (stiffness_si); omega0²·mass·length² (stiffness)" if system.mean_motion
           else "omega0²·mass·length² (no orbit given)"}
    if per_axis:
        out["axes"] = results
    else:
        out.update(results[0])
    return out


# ============================================================================================ forces
def joint_forces(system: System, rotations: np.ndarray) -> dict:
    """Joint reaction forces at an equilibrium (2.2-1), orbit axes, in units of ω0²·mass·length:

    - ``bodies``: N(i) = m_i diag(0, 1, −3) R(i), the resultant joint force on body i;
    - ``joints``: per joint, the force it exerts on the group of bodies beyond it (away from the
      reference body 0): M_G diag(0, 1, −3) R_G with the group's mass and CM."""
    R = np.asarray(rotations, float)
    rho = system.cm_positions(R)
    m = system.masses
    bodies = m[:, None] * (rho @ D)
    joints = []
    for a, joint in enumerate(system.joints):
        i, k = joint.bodies
        near = k if i != 0 and system.via_joint[i, 0] == a else i  # the body nearer to the reference
        far = joint.other(near)
        group = np.flatnonzero(system.via_joint[near] == a)
        mass = float(m[group].sum())
        cm = (m[group, None] * rho[group]).sum(axis=0) / mass
        joints.append({"joint": joint.name, "on": system.bodies[far].name, "from": system.bodies[near].name,
                       "group": [system.bodies[g].name for g in group], "group_mass": mass,
                       "force": (mass * (D @ cm)).tolist()})
    return {"bodies": bodies, "joints": joints}


# ============================================================================================ details
def _mode_shapes(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, system: System) -> list[dict]:
    """One mode per conjugate pair (Im λ >= 0): λ and φ per body, complex [re, im], scaled so the
    largest component is 1."""
    H = hamiltonian_matrix(alpha, beta, gamma)
    lams, vecs = np.linalg.eig(H)
    m = alpha.shape[-1]
    L = np.linalg.cholesky(alpha)
    out = []
    for k in np.argsort(np.abs(lams.imag) + 1e-300 * np.abs(lams.real)):
        lam = lams[k]
        if lam.imag < -1e-12 * max(1.0, abs(lam)) or (abs(lam.imag) <= 1e-12 and lam.real < 0):
            continue
        phi = np.linalg.solve(L.T, vecs[:m, k])
        phi = phi / phi[np.argmax(np.abs(phi))]
        shape = {system.bodies[i].name: [[float(z.real), float(z.imag)] for z in phi[3 * i:3 * i + 3]]
                 for i in range(system.n)}
        out.append({"lambda": [float(lam.real), float(lam.imag)], "frequency": float(abs(lam.imag)),
                    "shape": shape})
    return out


def analyse(system: System, rotations: np.ndarray, *, modes: bool = False,
            mechanisms: list[Mechanism] | None = None, min_stiffness_joint: int | None = None,
            per_axis: bool = False) -> dict:
    """Everything ``nbody-eq stability`` reports for one equilibrium (JSON-ready)."""
    R = np.asarray(rotations, float)
    alpha, beta, gamma = linearise(system, R)
    verdict = assess(system, R[None], workers=1)[0]
    ev = np.linalg.eigvalsh(gamma)
    lams = pencil_eigenvalues(alpha, beta, gamma)
    lams = lams[np.lexsort((lams.imag, -lams.real))]
    w0 = system.mean_motion
    on_axis = np.abs(lams.real) <= UNSTABLE_RTOL * max(float(np.abs(lams).max()), 1e-300)
    freqs = np.sort(lams.imag[on_axis & (lams.imag > 0)])
    growth = sorted({round(float(x), 12) for x in lams.real[lams.real > 0] if not np.isclose(x, 0.0)},
                    reverse=True)
    pencil = {"eigenvalues": [[float(x.real), float(x.imag)] for x in lams],
              "frequencies": freqs.tolist(), "growth_rates": [g for g in growth if g > 0]}
    if w0:
        pencil["frequencies_hz"] = (freqs * w0 / (2 * math.pi)).tolist()
        pencil["periods_s"] = (2 * math.pi / (freqs * w0)).tolist() if len(freqs) else []
        pencil["orbit_period_s"] = 2 * math.pi / w0
    ok, moments = inertia_criterion(system, R)
    forces = joint_forces(system, R)
    scale_n = w0**2 if w0 else None
    out = {"stability": verdict, "gamma_eigenvalues": ev.tolist(), "pencil": pencil,
           "inertia": {"moments": [float(x) for x in moments], "criterion": bool(ok),
                       "statement": "I22 > I11 > I33 (moments about x1, x2, x3)"},
           "joint_forces": {
               "units": "omega0²·mass·length"
                        + (" (force_n: newtons, for mass in kg and length in m)" if w0 else ""),
               "bodies": [{"body": system.bodies[i].name, "force": forces["bodies"][i].tolist(),
                           **({"force_n": (forces["bodies"][i] * scale_n).tolist()} if w0 else {})}
                          for i in range(system.n)],
               "joints": [{**j, **({"force_n": (np.asarray(j["force"]) * scale_n).tolist()} if w0 else {})}
                          for j in forces["joints"]]}}
    mechs = mechanisms if mechanisms is not None else mechanisms_of(system)
    if any(m.type != "ball" or np.any(m.values("stiffness")) or np.any(m.values("damping")) for m in mechs):
        out["mechanisms"] = {
            "joints": [{"joint": system.joints[a].name, "type": m.type,
                        "axes": [list(map(float, x)) for x in m.axes],
                        "stiffness": m.values("stiffness").tolist(), "damping": m.values("damping").tolist()}
                       for a, m in enumerate(mechs)],
            **analyse_mechanisms(system, R, mechs)}
    if min_stiffness_joint is not None:
        out["min_stiffness"] = min_stiffness(system, R, min_stiffness_joint, per_axis=per_axis,
                                             mechanisms=mechs)
    if modes:
        out["modes"] = _mode_shapes(alpha, beta, gamma, system)
    return out
