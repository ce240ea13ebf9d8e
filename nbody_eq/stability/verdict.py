"""Stability verdicts (Wittenburg §4.2–4.3): Kelvin–Tait–Chetaev on γ, the gyroscopic pencil
det(λ²α + λβ + γ) = 0 in Hamiltonian form, and the inertia criterion I22 > I11 > I33 (4.3)."""

from __future__ import annotations

import os
from dataclasses import dataclass
from enum import StrEnum

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.linearise import _alpha_beta, _gamma, _x_sums

GAMMA_RTOL = 1e-8  # |eigenvalue of γ| below this times max |eigenvalue|: γ counts as singular
AXIS_RTOL = 1e-9  # |Re λ| below this times max |λ|: on the imaginary axis
UNSTABLE_RTOL = 1e-6  # |Re λ| above this times max |λ|: off the axis for sure
CRITERION_RTOL = 1e-9  # strictness of I22 > I11 > I33, relative to the largest moment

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



# ------------------------------------------------------------------ typed verdicts (API contract)
class Verdict(StrEnum):
    """The four verdicts (Wittenburg §4.2)."""

    STABLE = "stable"  # γ positive definite: stable with any damping (Kelvin–Tait–Chetaev)
    GYROSCOPIC = "gyroscopic"  # every root on the imaginary axis, γ indefinite: destroyed by damping
    UNSTABLE = "unstable"  # a root with positive real part
    UNDETERMINED = "undetermined"  # the linearisation does not decide

    def __str__(self) -> str:
        return self.value


@dataclass(frozen=True)
class StabilityVerdict:
    """The verdict of one equilibrium and the numbers behind it."""

    verdict: Verdict
    reason: str | None
    negative_modes: int
    min_gamma_eigenvalue: float
    inertia_criterion: bool
    principal_moments: tuple[float, float, float]
    removed_spins: tuple[str, ...] = ()
    ball_joint: StabilityVerdict | None = None

    def as_dict(self) -> dict:
        """JSON-ready form (the ``stability`` object of the solve schema)."""
        return {"verdict": self.verdict.value, "reason": self.reason, "negative_modes": self.negative_modes,
                "min_gamma_eigenvalue": self.min_gamma_eigenvalue,
                "inertia_criterion": self.inertia_criterion,
                "principal_moments": list(self.principal_moments),
                "removed_spins": list(self.removed_spins),
                "ball_joint": None if self.ball_joint is None else self.ball_joint.as_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> StabilityVerdict:
        """Inverse of :meth:`as_dict` (reading a saved solve document)."""
        ball = d.get("ball_joint")
        return cls(Verdict(d["verdict"]), d.get("reason"), int(d.get("negative_modes", 0)),
                   float(d.get("min_gamma_eigenvalue") or 0.0), bool(d.get("inertia_criterion")),
                   tuple(float(x) for x in d.get("principal_moments") or (0.0, 0.0, 0.0)),
                   tuple(d.get("removed_spins") or ()), None if ball is None else cls.from_dict(ball))


def assess_as_configured(system: System, rotations: np.ndarray, *, workers: int | None = None
                         ) -> list[StabilityVerdict]:
    """Typed verdicts of a batch of equilibria (N, n, 3, 3)."""
    return [StabilityVerdict(Verdict(d["verdict"]), d["reason"], d["negative_modes"],
                             d["min_gamma_eigenvalue"], d["inertia_criterion"], tuple(d["principal_moments"]))
            for d in assess(system, rotations, workers=workers)]
