"""Stability verdicts (Wittenburg §4.2–4.3, §4.5; docs/physics.md §4).

The system is judged as configured — its joints' free coordinates with their springs (§4.5) — and
with the free spins of symmetric bodies removed (Routh's reduction, :mod:`.reduction`):

- **stable**: the stiffness modulo the spins, γ_QQ, is positive definite — stable with any positive
  definite damping (Kelvin–Tait–Chetaev, 4.2); the removed spins drift freely, nothing restores them;
- **gyroscopic**: γ_QQ is not positive definite, yet every root of the reduced pencil
  det(λ²α_r + λG_r + Γ_r) = 0 (4.2-1) is purely imaginary: stable without damping only;
- **unstable**: a root with positive real part (a real one proven by the parity of Γ_r's negative
  eigenvalues or a sign change of the determinant, else found by the eigenvalues) — whatever else is
  singular;
- **undetermined**: the reduced problem is critical (γ_QQ singular — a continuum, a bifurcation — and
  no root off the axis), a root too close to the axis to decide, or nothing is left once the spins
  are removed.

"Singular" is judged twice: first γ's eigenvalues against its largest (cheap), then, for the rows that
fail, the mode stiffnesses μ = eig(α_r⁻¹ γ_QQ) — squared frequencies in units of ω0², unit-free —
against their largest: a thin boom's roll stiffness is tiny next to the bus's, but not next to its own
roll inertia.

**Cost** (issue 14).  A batch is judged once per class of equilibria whose linearisations agree up to
signs (:func:`_sign_classes`: a listing holds the 180° turns of the whole system and bodies turned
about the line of their points — four equilibria per class for a special chain).  With frictionless
ball joints and no free spins the general path (:func:`_assess_chunk`: the full α, β, γ per
equilibrium) gives way to :func:`_assess_plain`, which splits γ and the pencil over their exact blocks
between axis classes (:mod:`.blocks`; planar and collinear equilibria) and leaves every row it cannot
decide as clearly as the general path would to the general path.  Both reach the same verdicts, the
numbers in them to round-off (tests/test_stability_fastpath.py).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from enum import IntEnum, StrEnum

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability import blocks
from nbody_eq.stability.linearise import _alpha_beta, _gamma, _x_sums
from nbody_eq.stability.reduction import (
    FreeSpin,
    Mechanism,
    ReducedPencil,
    all_free_balls,
    ball_joints,
    complement_basis,
    cyclic_groups,
    free_columns,
    free_coordinates,
    free_spins,
    gimbal_lock_reason,
    gimbal_locks,
    mechanisms_of,
    potential_modulo,
    rigid_rotation_is_cyclic,
    routh_reduce,
    spin_columns,
    spin_directions,
    springs_and_dampers,
)
from nbody_eq.stability.tolerances import (  # noqa: F401 - the names this module's users import from it
    AXIS_MARGIN,
    AXIS_RTOL,
    CRITERION_RTOL,
    CYCLIC_WEIGHT,
    GAMMA_RTOL,
    MODE_RTOL,
    SCREEN_MARGIN,
    UNSTABLE_RTOL,
)

PARALLEL_MIN = 20_000  # batches at least this large are split over worker processes (when asked for)
# Worker processes by default: none.  Measured (benchmarks/stability.py, 2 shared cores, issue 14):
# two processes against one, CPU / wall, at 160184 real equilibria of a 9-body special chain 1.07 /
# 1.06, at 10⁵ fabricated attitudes of a 10-body chain 1.02 / 1.02 — forking and merging cost more than
# the second, busy core gives back.  ``workers`` > 1 still splits batches of PARALLEL_MIN or more.
# Again after the fast path (forced to run, 2 processes against 1, CPU / wall): 58840 equilibria of
# an 8-body chain 1.26 / 1.26, paper-3.6-all-branches 7.6 / 7.0, 10⁵ fabricated 10-body attitudes 0.98 / 0.98.
DEFAULT_WORKERS = 1
CHUNK = 64  # rows per batched linear-algebra call: keeps the (chunk, m, m) work arrays in cache
PASS = 2048  # rows per pass of the fast path (_assess_plain): α, β, γ of a pass's undecided rows take
# a few tens of MB at n = 10, and the per-call overheads of its loops are spread over many rows
SIGN_CLASSES_MIN = 64  # smaller batches are not grouped into sign classes: a fixed cost of ~1.7 ms (13 µs a
# row at 256 rows, 2-3 µs at 10⁵) that only pays when there is something to share


class Verdict(StrEnum):
    """The four verdicts (module docstring); a ``str`` subclass, ``Verdict.STABLE == "stable"``."""

    STABLE = "stable"
    GYROSCOPIC = "gyroscopic"
    UNSTABLE = "unstable"
    UNDETERMINED = "undetermined"


VERDICTS = tuple(v.value for v in Verdict)


class _Why(IntEnum):
    """Why a verdict was reached (the evidence behind ``reason``)."""

    PLAIN = 0  # γ_QQ positive definite, no spin removed
    SPINS_REMOVED = 1  # γ_QQ positive definite after removing free spins
    SINGULAR = 2  # γ_QQ singular and no root off the axis
    SINGULAR_GROWTH = 3  # γ_QQ singular, but a root off the axis
    ODD = 4  # odd number of negative eigenvalues of Γ_r (γ_QQ when no spin is removed): a real positive root
    REAL_ROOT = 5  # det(λ²α + λβ + γ) changes sign on the positive real axis
    COMPLEX_ROOT = 6  # a root off the axis, found by the eigenvalues
    TOO_CLOSE = 7  # a root too close to the axis to decide
    ON_AXIS = 8  # every root on the axis (even number > 0 of negative modes)
    SPIN_STABILISED = 9  # Γ_r positive definite while γ_QQ is not: the spin momenta stabilise
    NOTHING_LEFT = 10  # every coordinate is a free spin


_VERDICT_OF = {_Why.PLAIN: Verdict.STABLE, _Why.SPINS_REMOVED: Verdict.STABLE,
               _Why.SINGULAR: Verdict.UNDETERMINED, _Why.SINGULAR_GROWTH: Verdict.UNSTABLE,
               _Why.ODD: Verdict.UNSTABLE, _Why.REAL_ROOT: Verdict.UNSTABLE,
               _Why.COMPLEX_ROOT: Verdict.UNSTABLE, _Why.TOO_CLOSE: Verdict.UNDETERMINED,
               _Why.ON_AXIS: Verdict.GYROSCOPIC, _Why.SPIN_STABILISED: Verdict.GYROSCOPIC,
               _Why.NOTHING_LEFT: Verdict.UNDETERMINED}


@dataclass(frozen=True)
class StabilityVerdict:
    """The verdict on one equilibrium (module docstring), with its evidence.

    ``negative_modes`` and ``min_gamma_eigenvalue`` (mass·length²) are those of γ_QQ, the stiffness in
    the verdict's coordinates with the free spins removed; ``principal_moments`` the system's central
    moments about x1, x2, x3; ``inertia_criterion`` I22 > I11 > I33 (4.3; an equality is accepted for a
    rigid rotation of the whole system that is itself a free spin); ``removed_spins`` the bodies whose
    free spin was removed; ``ball_joint`` the verdict with frictionless ball joints everywhere, given
    only when its class differs from this one's."""

    verdict: Verdict
    reason: str | None
    negative_modes: int
    min_gamma_eigenvalue: float
    inertia_criterion: bool
    principal_moments: tuple[float, float, float]
    removed_spins: tuple[str, ...] = ()
    ball_joint: StabilityVerdict | None = None

    def as_dict(self) -> dict:
        """JSON-ready form (keys as the fields; ``verdict`` its string, tuples as lists).

        Returns
        -------
        dict
            The verdict's fields (:meth:`from_dict` reads it back).
        """
        return {"verdict": self.verdict.value, "reason": self.reason,
                "negative_modes": self.negative_modes, "min_gamma_eigenvalue": self.min_gamma_eigenvalue,
                "inertia_criterion": self.inertia_criterion,
                "principal_moments": list(self.principal_moments), "removed_spins": list(self.removed_spins),
                "ball_joint": None if self.ball_joint is None else self.ball_joint.as_dict()}

    @classmethod
    def from_dict(cls, d: dict) -> StabilityVerdict:
        """Inverse of :meth:`as_dict` (reading a saved solve document).

        Parameters
        ----------
        d : dict
            What :meth:`as_dict` wrote.

        Returns
        -------
        StabilityVerdict
            The verdict.
        """
        ball = d.get("ball_joint")
        return cls(Verdict(d["verdict"]), d.get("reason"), int(d.get("negative_modes", 0)),
                   float(d.get("min_gamma_eigenvalue") or 0.0), bool(d.get("inertia_criterion")),
                   tuple(float(x) for x in d.get("principal_moments") or (0.0, 0.0, 0.0)),
                   tuple(d.get("removed_spins") or ()), None if ball is None else cls.from_dict(ball))


@dataclass(frozen=True)
class Classification:
    """The pencil's verdict without the system's inertia data (:func:`classify`)."""

    verdict: Verdict
    reason: str | None
    negative_modes: int
    min_gamma_eigenvalue: float


# ------------------------------------------------------------------------------------------- pencil
def _map_chunks(func, arrays: tuple[np.ndarray, ...], chunk: int = CHUNK) -> np.ndarray:
    """Apply ``func`` to chunks of the leading axis of ``arrays`` and concatenate."""
    count = len(arrays[0])
    if count <= chunk:
        return func(*arrays)
    return np.concatenate([func(*(a[s:s + chunk] for a in arrays)) for s in range(0, count, chunk)])


def hamiltonian_matrix(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray) -> np.ndarray:
    """The first-order form of α x'' + β x' + γ x = 0 (time in units of 1/ω0), after the congruence
    with the Cholesky factor of α: [[0, E], [−K̂, −Ĝ]], K̂ = L⁻¹γL⁻ᵀ, Ĝ = L⁻¹βL⁻ᵀ.  With β skew and γ
    symmetric its spectrum is symmetric about both axes (Hamiltonian structure).

    Parameters
    ----------
    alpha, beta, gamma : numpy.ndarray
        The linearisation (..., m, m) (:func:`~nbody_eq.stability.linearise`).

    Returns
    -------
    numpy.ndarray
        (..., 2m, 2m).
    """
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
    """Roots λ of det(λ²α + λβ + γ) = 0 (4.2-1; in units of ω0), batched.

    Parameters
    ----------
    alpha, beta, gamma : numpy.ndarray
        The linearisation (..., m, m).

    Returns
    -------
    numpy.ndarray
        Complex, (..., 2m).
    """
    return _map_chunks(lambda a, b, g: np.linalg.eigvals(hamiltonian_matrix(a, b, g)), (alpha, beta, gamma))


def axis_test(lams: np.ndarray, *, axis_rtol: float = AXIS_RTOL,
              unstable_rtol: float = UNSTABLE_RTOL) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Decide, per row of roots λ of a Hamiltonian (gyroscopic) pencil, whether all lie on the imaginary
    axis.

    Parameters
    ----------
    lams : numpy.ndarray
        Roots (..., 2m).
    axis_rtol : float
        |Re λ| at most this times max|λ|: on the axis (default AXIS_RTOL).
    unstable_rtol : float
        Re λ above this times max|λ|: off the axis (default UNSTABLE_RTOL).

    Returns
    -------
    tuple of numpy.ndarray
        (status, max_re, scale): status 0 = all on the axis, 1 = off the axis (a root with
        Re λ > unstable_rtol·max|λ| *and* its mirror image −λ̄ present, as the structure demands), 2 = too
        close to the axis to decide (or the computed spectrum lacks the mirror symmetry it must have);
        max_re the largest real part; scale max|λ|.
    """
    scale = np.maximum(np.abs(lams).max(axis=-1, initial=0.0), np.finfo(float).tiny)
    re = lams.real
    max_re = np.abs(re).max(axis=-1, initial=0.0)
    hi = unstable_rtol * scale
    n_right = (re > hi[..., None]).sum(axis=-1)
    n_left = (re < -hi[..., None]).sum(axis=-1)
    status = np.full(lams.shape[:-1], 2, dtype=int)
    status[max_re <= axis_rtol * scale] = 0
    status[(n_right > 0) & (n_right == n_left)] = 1
    return status, max_re, scale


def mode_stiffness(gamma: np.ndarray, alpha: np.ndarray) -> np.ndarray:
    """μ = eigenvalues of α⁻¹γ, from the congruence with the Cholesky factor of α (same signs as γ's
    eigenvalues).

    Parameters
    ----------
    gamma, alpha : numpy.ndarray
        Stiffness and mass matrices (..., m, m).

    Returns
    -------
    numpy.ndarray
        (..., m) ascending: squared frequencies, negative for divergence, in units of ω0².
    """
    Linv = np.linalg.inv(np.linalg.cholesky(alpha))
    return np.linalg.eigvalsh(Linv @ gamma @ np.swapaxes(Linv, -1, -2))


# ------------------------------------------------------------------------------------------- decisions
@dataclass
class _Codes:
    """Per-row verdict evidence of a batch (internal; arrays indexed by row)."""

    why: np.ndarray  # _Why codes
    negative: np.ndarray  # negative eigenvalues of γ_QQ
    min_ev: np.ndarray  # smallest eigenvalue of γ_QQ
    small_ev: np.ndarray  # smallest |eigenvalue| of γ_QQ
    scale: np.ndarray  # largest |eigenvalue| of γ_QQ
    rate: np.ndarray  # growth rate (or bracket), ω0
    ratio: np.ndarray  # max |Re λ| / max |λ| when too close to decide

    @classmethod
    def empty(cls, k: int) -> _Codes:
        nan = np.full(k, np.nan)
        return cls(np.zeros(k, int), np.zeros(k, int), nan.copy(), nan.copy(), nan.copy(), nan.copy(),
                   nan.copy())

    def put(self, rows: np.ndarray, other: _Codes) -> None:
        for name in self.__dataclass_fields__:
            getattr(self, name)[rows] = getattr(other, name)


def _screen(g: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(ev, scale, near, negative): eigenvalues of a batch of symmetric matrices, the largest |ev|,
    whether one is within GAMMA_RTOL of zero, and how many are below it."""
    ev = np.linalg.eigvalsh(g)
    scale = np.maximum(np.abs(ev).max(axis=-1), np.finfo(float).tiny)
    tol = GAMMA_RTOL * scale[:, None]
    return ev, scale, (np.abs(ev) <= tol).any(axis=-1), (ev < -tol).sum(axis=-1)


def _refine(g: np.ndarray, alpha: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(singular, negative) from the mode stiffnesses μ (rows that failed the screen)."""
    mu = mode_stiffness(g, alpha)
    tol = MODE_RTOL * np.maximum(np.abs(mu).max(axis=-1), np.finfo(float).tiny)[:, None]
    return (np.abs(mu) <= tol).any(axis=-1), (mu < -tol).sum(axis=-1)


def _real_root_bracket(a: np.ndarray, b: np.ndarray, g: np.ndarray, ev: np.ndarray) -> np.ndarray:
    """A λ > 0 with det(λ²α + λβ + γ) < 0, or NaN: with an even number of negative eigenvalues of a
    nonsingular γ the determinant is > 0 at λ = 0 and for λ -> ∞, so a negative value proves a real
    positive root in (0, λ).  Trial points near the square roots of the most negative eigenvalues of γ
    over the mean of α (where an uncoupled negative mode has its root); the certificate is exact, the
    guess only decides how often the eigenvalue problem is needed."""
    m = g.shape[-1]
    kev = ev / (np.trace(a, axis1=-2, axis2=-1) / m)[:, None]
    bracket = np.full(len(g), np.nan)
    for f in (0.3, 0.6, 1.0):  # each trial settles about half of what is left
        for j in range(min(4, m)):
            lam = f * np.sqrt(np.maximum(-kev[:, j], 0.0))
            open_ = np.isnan(bracket) & (lam > 0)
            if not open_.any():
                continue
            lo = lam[open_][:, None, None]
            sign, _ = np.linalg.slogdet(lo * lo * a[open_] + lo * b[open_] + g[open_])
            hit = np.flatnonzero(open_)[sign < 0]
            bracket[hit] = lam[hit]
    return bracket


def _roots(red: ReducedPencil, rows: np.ndarray) -> np.ndarray:
    """Roots of the reduced problem for the selected rows: the Routh pencil (4.2-1) in Hamiltonian form,
    or, where the spin momenta are not conserved, the first-order system without the spin angles."""
    loose = ~red.commuting[rows]
    if not loose.any():
        return np.linalg.eigvals(hamiltonian_matrix(red.alpha[rows], red.beta[rows], red.gamma[rows]))
    m = red.alpha.shape[-1]
    lams = np.zeros((len(rows), 2 * m + red.cyclic), complex)
    tight = rows[~loose]
    if len(tight):  # the Routh roots and, in place of the spin rates' roots, c zeros
        lams[~loose, :2 * m] = np.linalg.eigvals(hamiltonian_matrix(red.alpha[tight], red.beta[tight],
                                                                    red.gamma[tight]))
    lams[loose] = np.linalg.eigvals(red.first_order[rows[loose]])
    return lams


def reduced_roots(red: ReducedPencil) -> np.ndarray:
    """The roots of one (unbatched) reduced problem, free spins removed.

    Parameters
    ----------
    red : ReducedPencil
        The reduced pencil.

    Returns
    -------
    numpy.ndarray
        Complex roots, in units of ω0.
    """
    if red.alpha.shape[-1] == 0 and red.first_order is None:
        return np.zeros(0, complex)
    batch = ReducedPencil(red.alpha[None], red.beta[None], red.gamma[None], red.potential[None],
                          None if red.basis is None else red.basis[None], red.cyclic,
                          np.atleast_1d(red.commuting),
                          None if red.first_order is None else red.first_order[None])
    lams = _roots(batch, np.array([0]))[0]
    return lams


def _decide(gp: np.ndarray, reduced: Callable[[np.ndarray], ReducedPencil], cyclic: int) -> _Codes:
    """Verdict evidence for a batch of stiffnesses γ_QQ (k, m, m); ``reduced(rows)`` gives the reduced
    pencil of the selected rows (only the rows γ_QQ does not decide need it)."""
    k, m = gp.shape[0], gp.shape[-1]
    out = _Codes.empty(k)
    if m == 0:
        out.why[:] = _Why.NOTHING_LEFT
        out.negative[:], out.min_ev[:], out.small_ev[:], out.scale[:] = 0, np.nan, np.nan, np.nan
        return out
    ev, scale, near, neg = _screen(gp)
    out.min_ev, out.small_ev, out.scale = ev[:, 0], np.abs(ev).min(axis=-1), scale
    out.why[:] = _Why.SPINS_REMOVED if cyclic else _Why.PLAIN
    # without spins removed Γ_r = γ: an odd count of negative eigenvalues proves a real root (det γ < 0)
    parity = ~near & (neg % 2 == 1) if cyclic == 0 else np.zeros(k, bool)
    out.why[parity] = _Why.ODD
    idx = np.flatnonzero((near | (neg > 0)) & ~parity)
    out.negative = neg
    if len(idx) == 0:
        return out
    red = reduced(idx)
    singular = near[idx].copy()
    if singular.any():  # second look at the rows the screen flagged: the mode stiffnesses
        rows = np.flatnonzero(singular)
        singular[rows], neg_mu = _refine(gp[idx[rows]], red.alpha[rows])
        out.negative[idx[rows]] = neg_mu
    negI = out.negative[idx]
    why = np.full(len(idx), _Why.SPINS_REMOVED if cyclic else _Why.PLAIN)
    pencil = np.zeros(len(idx), bool)  # rows for the eigenvalue problem
    why[singular] = _Why.SINGULAR
    pencil[singular] = True
    open_ = ~singular & (negI > 0)
    loose = ~red.commuting  # spin momenta not conserved: only the eigenvalues of the first-order system
    if cyclic:  # the undamped motion is decided by the Routh stiffness Γ_r, not γ_QQ
        ev_r, _, near_r, neg_r = _screen(red.gamma)
        if near_r.any():
            rows = np.flatnonzero(near_r)
            sing_r, neg_r[rows] = _refine(red.gamma[rows], red.alpha[rows])
            near_r[rows] = sing_r
    else:
        ev_r, near_r, neg_r = ev[idx], np.zeros(len(idx), bool), negI
    pencil[open_ & loose] = True
    why[open_ & loose] = _Why.ON_AXIS
    open_ &= ~loose
    pencil[open_ & near_r] = True  # Γ_r singular: critical unless a root leaves the axis
    why[open_ & near_r] = _Why.SINGULAR
    rest = open_ & ~near_r
    why[rest & (neg_r % 2 == 1)] = _Why.ODD
    why[rest & (neg_r == 0)] = _Why.SPIN_STABILISED
    even = np.flatnonzero(rest & (neg_r > 0) & (neg_r % 2 == 0))
    if len(even):
        bracket = _real_root_bracket(red.alpha[even], red.beta[even], red.gamma[even], ev_r[even])
        found = ~np.isnan(bracket)
        why[even[found]] = _Why.REAL_ROOT
        out.rate[idx[even[found]]] = bracket[found]
        pencil[even[~found]] = True
        why[even[~found]] = _Why.ON_AXIS
    rows = np.flatnonzero(pencil)
    if len(rows):
        lams = _roots(red, rows)
        status, max_re, lam_scale = axis_test(lams)
        crit = why[rows] == _Why.SINGULAR
        new = np.where(status == 1, np.where(crit, _Why.SINGULAR_GROWTH, _Why.COMPLEX_ROOT),
                       np.where(crit, _Why.SINGULAR, np.where(status == 0, _Why.ON_AXIS, _Why.TOO_CLOSE)))
        why[rows] = new
        out.rate[idx[rows]] = lams.real.max(axis=-1)
        out.ratio[idx[rows]] = max_re / lam_scale
    out.why[idx] = why
    return out


_RATE_REASONS = {_Why.SINGULAR_GROWTH, _Why.REAL_ROOT, _Why.COMPLEX_ROOT}  # the text around a growth rate


def _rate_reason(why: int, neg: int, spins: tuple[str, ...]) -> tuple[str, str]:
    """(head, tail) of a reason that quotes a growth rate (formatted .6g between them)."""
    removed = f" (free spins of {', '.join(spins)} removed)" if spins else ""
    pencil = "det(λ²α + λβ + γ)"
    if why == _Why.SINGULAR_GROWTH:
        return f"gamma{removed} is singular, but a root of {pencil} has growth rate ", " ω0"
    if why == _Why.REAL_ROOT:
        return (f"{neg} negative gamma eigenvalues{removed}; {pencil} changes sign on the real axis: a "
                "real root with growth rate between 0 and "), " ω0"
    return f"{neg} negative gamma eigenvalues{removed}; a root of {pencil} with growth rate ", " ω0"


def _reason(why: int, neg: int, min_ev: float, small: float, scale: float, rate: float, ratio: float,
            spins: tuple[str, ...]) -> str | None:
    removed = f" (free spins of {', '.join(spins)} removed)" if spins else ""
    pencil = "det(λ²α + λβ + γ)"
    if why == _Why.PLAIN:
        return None
    if why == _Why.SPINS_REMOVED:
        return (f"gamma positive definite once the free spins of {', '.join(spins)} about their symmetry "
                "lines are removed (cyclic coordinates: they drift, nothing restores them)")
    if why == _Why.NOTHING_LEFT:
        return "every rotation is a free spin (cyclic coordinate): nothing restores or disturbs the attitude"
    if why == _Why.SINGULAR:
        return (f"gamma{removed} is singular (smallest |eigenvalue| {small:.3g} of {scale:.3g}): a "
                "continuum of equilibria or a degenerate case, and no root has a positive real part; "
                "the linearisation does not decide")
    if why in _RATE_REASONS:
        head, tail = _rate_reason(why, neg, spins)
        return f"{head}{rate:.6g}{tail}"
    counted = f"{neg} negative gamma eigenvalue{'' if neg == 1 else 's'}"
    if why == _Why.ODD and spins:  # the parity is Γ_r's, not that of the γ_QQ whose count is reported
        return (f"{counted}{removed}, and with the spin momenta conserved the "
                "reduced (Routh) stiffness — gamma amended by the spins' gyroscopic coupling — has an odd "
                f"number of negative eigenvalues: a real positive root of {pencil}")
    if why == _Why.ODD:
        return (f"{counted}, an odd number (det gamma < 0): a real positive root of "
                f"{pencil}")
    if why == _Why.TOO_CLOSE:
        return (f"{neg} negative gamma eigenvalues{removed}; a root of {pencil} is too close to the "
                f"imaginary axis to decide (|Re λ|/max|λ| = {ratio:.2g}, between {AXIS_RTOL:g} and "
                f"{UNSTABLE_RTOL:g})")
    if why == _Why.ON_AXIS:
        return (f"{neg} negative gamma eigenvalues{removed}, yet every root of {pencil} is purely "
                "imaginary: stable without damping only, destroyed by any damping")
    if why == _Why.SPIN_STABILISED:
        return (f"{neg} negative gamma eigenvalues{removed}, but with the spin momenta conserved the "
                "reduced stiffness is positive definite: stable without damping only (and while the "
                "spins are undamped)")
    raise ValueError(f"unknown reason code {why}")


def _classification(c: _Codes, r: int, spins: tuple[str, ...]) -> Classification:
    why = int(c.why[r])
    return Classification(_VERDICT_OF[_Why(why)],
                          _reason(why, int(c.negative[r]), c.min_ev[r], c.small_ev[r], c.scale[r], c.rate[r],
                                  c.ratio[r], spins),
                          int(c.negative[r]), float(c.min_ev[r]))


def classify(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, *,
             cyclic: np.ndarray | None = None) -> list[Classification]:
    """Verdicts for a batch of linearisations.

    Parameters
    ----------
    alpha, beta, gamma : numpy.ndarray
        The linearisations (..., m, m).
    cyclic : numpy.ndarray, optional
        (..., m, c): orthonormal directions of cyclic coordinates (γ·cyclic = 0) to remove first (Routh).

    Returns
    -------
    list of Classification
        One per linearisation, flattened over the leading axes.
    """
    m = gamma.shape[-1]
    a, b, g = (x.reshape(-1, m, m) for x in (alpha, beta, gamma))
    c = 0 if cyclic is None else cyclic.shape[-1]
    T = complement_basis(cyclic.reshape(-1, m, c)) if c else None
    gp = potential_modulo(g, T, c)
    codes = _decide(gp, lambda i: routh_reduce(a[i], b[i], g[i], None if T is None else T[i], c), c)
    return [_classification(codes, r, ()) for r in range(len(g))]


# ------------------------------------------------------------------------------------------- inertia
def inertia_criterion(system: System, rotations: np.ndarray, exempt: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The instability criterion of (4.3): the system's central moments must satisfy I22 > I11 > I33.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (..., n, 3, 3).
    exempt : numpy.ndarray, optional
        (..., 3): rigid rotations of the whole system about x1, x2, x3 that are free spins — the moment
        difference that stiffens them (I22 − I33, I11 − I33, I22 − I11) may then be zero.

    Returns
    -------
    tuple of numpy.ndarray
        (passes, moments): moments (..., 3) are the system's central moments about x1, x2, x3 (its
        principal moments at an equilibrium, where the system inertia is diagonal in orbit axes, 4.3-5);
        passes is I22 > I11 > I33, strict by CRITERION_RTOL of the largest moment.
    """
    R = np.asarray(rotations, float)
    return _criterion(system, R, system.cm_positions(R), exempt)


def _criterion(system: System, R: np.ndarray, rho: np.ndarray, exempt: np.ndarray | None
               ) -> tuple[np.ndarray, np.ndarray]:
    """:func:`inertia_criterion` from the bodies' CMs ``rho`` (..., n, 3)."""
    own = np.einsum("...ixa,ia,...ixa->...x", R, np.einsum("iaa->ia", system.inertias), R)
    if np.any(system.inertias - np.einsum("iaa->ia", system.inertias)[..., None] * np.eye(3)):
        own = np.einsum("...xx->...x", (R @ system.inertias @ np.swapaxes(R, -1, -2)).sum(axis=-3))
    sq = np.einsum("i,...ix,...ix->...i", system.masses, rho, rho)
    moments = own + sq.sum(axis=-1)[..., None] - np.einsum("i,...ix->...x", system.masses, rho * rho)
    tol = (CRITERION_RTOL * np.abs(moments).max(axis=-1))[..., None]
    I11, I22, I33 = moments[..., 0], moments[..., 1], moments[..., 2]
    diff = np.stack([I22 - I33, I11 - I33, I22 - I11], axis=-1)  # stiffness of the rigid x1, x2, x3 turns
    ok = diff > tol
    if exempt is not None:
        ok |= exempt & (np.abs(diff) <= tol)
    return ok.all(axis=-1), moments


# ------------------------------------------------------------------------------------------- assess
@dataclass(frozen=True)
class _Plan:
    """What a batch of verdicts needs from the system besides the attitudes."""

    mechanisms: tuple[Mechanism, ...] | None  # None: frictionless ball joints, φ itself
    spins: tuple[FreeSpin, ...]
    springs: np.ndarray | None  # per free coordinate, dimensionless

    @property
    def plain(self) -> bool:
        """Frictionless ball joints and no free spins: the fast path (:func:`_assess_plain`)."""
        return self.mechanisms is None and not self.spins

    @classmethod
    def of(cls, system: System, mechanisms: list[Mechanism]) -> _Plan:
        spins = free_spins(system)
        if all_free_balls(mechanisms):
            return cls(None, spins, None)
        cols = free_columns(mechanisms)
        return cls(tuple(mechanisms), spins, springs_and_dampers(system, mechanisms, cols)[0])


@dataclass
class _Batch:
    """Verdict evidence of a batch of equilibria (internal).  ``rows``: per equilibrium, its row of the
    evidence (None: one row each) — equilibria whose linearisations agree up to signs share one."""

    codes: _Codes
    removed: np.ndarray  # (k, s) bool: spin column removed
    criterion: np.ndarray  # (k,) bool
    moments: np.ndarray  # (k, 3)
    rows: np.ndarray | None = None

    def __len__(self) -> int:
        return len(self.codes.why) if self.rows is None else len(self.rows)

    @classmethod
    def concat(cls, parts: list[_Batch]) -> _Batch:
        if len(parts) == 1:
            return parts[0]
        codes = _Codes(*(np.concatenate([getattr(p.codes, f) for p in parts])
                         for f in _Codes.__dataclass_fields__))
        rows = None
        if any(p.rows is not None for p in parts):
            offsets = np.cumsum([0] + [len(p.codes.why) for p in parts[:-1]])
            rows = np.concatenate([(np.arange(len(p)) if p.rows is None else p.rows) + o
                                   for p, o in zip(parts, offsets, strict=True)])
        return cls(codes, np.concatenate([p.removed for p in parts]),
                   np.concatenate([p.criterion for p in parts]), np.concatenate([p.moments for p in parts]),
                   rows)


def _assess_chunk(system: System, plan: _Plan, R: np.ndarray) -> _Batch:
    X, J, _ = _x_sums(system, R)
    gamma = _gamma(X, J)
    U = spin_directions(system, plan.spins, R)
    N = None
    if plan.mechanisms is not None:
        N, _ = free_coordinates(system, R, list(plan.mechanisms))
        gamma = np.swapaxes(N, -1, -2) @ gamma @ N + np.diag(plan.springs)
    k = len(R)
    codes = _Codes.empty(k)
    removed = np.zeros((k, U.shape[-1]), bool)
    exempt = np.zeros((k, 3), bool)
    sprung = None if plan.springs is None else plan.springs > 0
    for group in cyclic_groups(U, N, sprung):
        rows, W = group.rows, group.basis
        c = W.shape[-1]
        T = complement_basis(W) if c else None
        Nr = None if N is None else N[rows]

        def reduced(i, rows=rows, T=T, c=c, Nr=Nr):
            a, b = _alpha_beta(X[rows[i]], J[rows[i]])
            if Nr is not None:
                NT = np.swapaxes(Nr[i], -1, -2)
                a, b = NT @ a @ Nr[i], NT @ b @ Nr[i]
            return routh_reduce(a, b, gamma[rows[i]], None if T is None else T[i], c)

        codes.put(rows, _decide(potential_modulo(gamma[rows], T, c), reduced, c))
        removed[rows] = group.weights > CYCLIC_WEIGHT
        if c:
            exempt[rows] = rigid_rotation_is_cyclic(W, system.n, in_phi=N is None)
    criterion, moments = inertia_criterion(system, R, exempt)
    return _Batch(codes, removed, criterion, moments)


def _assess_general(system: System, plan: _Plan, R: np.ndarray) -> _Batch:
    """Verdict evidence of a batch, any joints and spins (the reference for :func:`_assess_plain`)."""
    return _Batch.concat([_assess_chunk(system, plan, R[s:s + CHUNK]) for s in range(0, len(R), CHUNK)])


def _assess_rows(system: System, plan: _Plan, R: np.ndarray) -> _Batch:
    """Verdict evidence of a batch, one row each: the fast path (:func:`_assess_plain`) for
    frictionless ball joints without free spins (whatever the batch size: a row's verdict does not
    depend on the batch it comes in), else the general one."""
    if plan.plain:
        return _Batch.concat([_assess_plain(system, R[s:s + PASS]) for s in range(0, len(R), PASS)])
    return _assess_general(system, plan, R)


def _sign_classes(system: System, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(representatives, rows): the equilibria of a batch grouped by what their linearisation is made
    of, up to one sign per orbit axis, exactly — the first row of each class, and per row its class.

    What it is made of: per body k, R_k d for the distinct vectors d among its B_ki (so b_ki) and
    J_k = R_k I_k R_kᵀ — a body turned about a line that holds its points, its inertia unchanged, gives
    the same; and the listing holds the 180° turns of the whole system (SPEC §3), which flip these by
    one P = diag(±1, ±1, ±1): b'_ki = P b_ki, J'_k = P J_k P.  Then α' = S α S, γ' = S γ S and
    β' = ±S β S (S = P on every body's φ; the sign of P_11 P_33, the orbit rate being a pseudovector
    along x2), so det(λ²α' + λβ' + γ') = det(λ²α ± λβ + γ): the same on the real axis (transpose), the
    same roots, the same eigenvalues of γ — the same verdict."""
    k = len(R)
    dirs = [np.unique(system.B[body], axis=0).T for body in range(system.n)]  # (3, d_k) per body
    upper = np.triu_indices(3)
    hashes = np.empty((k, 2), np.uint64)
    for s in range(0, k, PASS):
        Rs = R[s:s + PASS]
        vecs = np.concatenate([Rs[:, body] @ dirs[body] for body in range(system.n)], axis=-1)  # (p, 3, Σd)
        first = (vecs != 0).argmax(axis=-1)  # the first non-zero entry per axis fixes P (+1 if none)
        sign = np.where(np.take_along_axis(vecs, first[..., None], axis=-1)[..., 0] < 0, -1.0, 1.0)
        J = blocks.inertias(system, Rs) * (sign[:, None, :, None] * sign[:, None, None, :])
        key = np.concatenate([(vecs * sign[..., None]).reshape(len(Rs), -1),
                              J[:, :, upper[0], upper[1]].reshape(len(Rs), -1)], axis=-1) + 0.0  # no −0
        hashes[s:s + PASS] = _hash128(key)
    _, reps, rows = np.unique(hashes.view(np.dtype((np.void, 16)))[:, 0], return_index=True,
                              return_inverse=True)
    return reps, rows.reshape(-1)


def _hash128(key: np.ndarray) -> np.ndarray:
    """(k, 2) uint64: two independent 64-bit hashes of each row's bits (multiply–xorshift per word, as
    splitmix64 mixes): equal rows hash equal; distinct ones collide with probability ~2⁻¹²⁸."""
    words = np.ascontiguousarray(key).view(np.uint64)
    out = np.empty((len(words), 2), np.uint64)
    for i, (h0, mult) in enumerate(HASH_CONSTANTS):
        h = np.full(len(words), h0, np.uint64)
        for c in range(words.shape[1]):
            h ^= words[:, c]
            h *= mult
            h ^= h >> np.uint64(31)
        out[:, i] = h
    return out


HASH_CONSTANTS = ((np.uint64(0x9E3779B97F4A7C15), np.uint64(0xBF58476D1CE4E5B9)),
                  (np.uint64(0xD6E8FEB86659FD93), np.uint64(0x94D049BB133111EB)))  # splitmix64's


# ------------------------------------------------------------------------------------------- fast path
def _eigvalsh(g: np.ndarray) -> np.ndarray:
    """Eigenvalues of a batch of symmetric matrices, CHUNK rows per call."""
    return _map_chunks(np.linalg.eigvalsh, (g,))


def _sorted_union(parts: list[np.ndarray]) -> np.ndarray:
    """Eigenvalues of a block-diagonal matrix from its blocks' (ascending)."""
    return parts[0] if len(parts) == 1 else np.sort(np.concatenate(parts, axis=-1), axis=-1)


def _trials(parts: list[tuple[np.ndarray, np.ndarray, np.ndarray]], kev: np.ndarray,
            bracket: np.ndarray) -> None:
    """:func:`_real_root_bracket`'s trial points, in its order, with the determinant as the product
    over the pencil parts ``parts`` (α, β, γ each); fills ``bracket`` (NaN: no sign change found)."""
    m = kev.shape[-1]
    for f in (0.3, 0.6, 1.0):
        for j in range(min(4, m)):
            lam = f * np.sqrt(np.maximum(-kev[:, j], 0.0))
            sub = np.flatnonzero(np.isnan(bracket) & (lam > 0))
            if not len(sub):
                continue
            lo = lam[sub][:, None, None]
            sign = np.ones(len(sub))
            for a, b, g in parts:
                M = np.multiply(a[sub], lo * lo)  # λ²α + λβ + γ, summed in the general path's order
                M += np.multiply(b[sub], lo)
                M += g[sub]
                sign *= np.linalg.slogdet(M)[0]
            hit = sub[sign < 0]
            bracket[hit] = lam[hit]


def _plain_roots(parts, colours, bound: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(rate, ratio, clear) from the roots of the pencil parts (α, β, γ each; ``colours`` per part or
    None): clear where every root's |Re λ| is off the UNSTABLE_RTOL band by AXIS_MARGIN either way and a
    root lies off the axis (with its mirror image) — the general path's COMPLEX_ROOT for sure; ``bound``
    bounds |λ| of the parts left out (positive definite γ: roots on the axis)."""
    roots = []
    for (a, b, g), colour in zip(parts, colours, strict=True):
        if colour is not None:
            roots.append(_map_chunks(lambda x, y, z, c=colour: blocks.mu_roots(x, y, z, c), (a, b, g)))
        else:
            roots.append(pencil_eigenvalues(a, b, g))
    lams = np.concatenate(roots, axis=-1)
    s_lo = np.maximum(np.abs(lams).max(axis=-1), np.finfo(float).tiny)
    s_hi = np.maximum(s_lo, bound)
    re = lams.real
    hi = (AXIS_MARGIN * UNSTABLE_RTOL * s_hi)[:, None]
    lo = (UNSTABLE_RTOL / AXIS_MARGIN * s_lo)[:, None]
    between = ((np.abs(re) > lo) & (np.abs(re) <= hi)).any(axis=-1)
    n_right, n_left = (re > hi).sum(axis=-1), (re < -hi).sum(axis=-1)
    clear = ~between & (n_right > 0) & (n_right == n_left)
    return re.max(axis=-1), np.abs(re).max(axis=-1) / s_lo, clear


def _plain_pencil(inp: blocks.Inputs, st: blocks.Structure, ev: np.ndarray, pd: np.ndarray,
                  gammas: list[np.ndarray], inertia_min: float
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Rows of one structure with an even number > 0 of negative eigenvalues of a non-singular γ:
    (why, rate, ratio, unsure) — REAL_ROOT where :func:`_real_root_bracket`'s trials find a sign change
    (the same trial points in the same order, the determinant as a product over the pencil's parts),
    else COMPLEX_ROOT from the parts' roots where they decide it clearly; ``unsure`` rows are left to
    the general path.  ``pd`` (k, γ parts): γ's part positive definite; ``gammas``: γ's parts."""
    k, m = len(ev), ev.shape[-1]
    # tr α = Σ_k (2 tr X_kk + tr J_k), tr X_kk = Σ_i m_i |b_ki|²
    alpha_trace = 2.0 * (inp.b * inp.b).sum(axis=(1, 2, 3)) + np.trace(inp.J, axis1=-2, axis2=-1).sum(axis=-1)
    kev = ev / (alpha_trace / m)[:, None]
    bracket = np.full(k, np.nan)
    why = np.full(k, _Why.REAL_ROOT)
    rate, ratio, unsure = bracket.copy(), np.full(k, np.nan), np.zeros(k, bool)
    part_pd = np.stack([pd[:, list(p.gamma)].all(axis=-1) for p in st.pencil], axis=-1)  # (k, parts)
    for value in np.unique(part_pd @ (1 << np.arange(len(st.pencil)))):
        rows = np.flatnonzero(part_pd @ (1 << np.arange(len(st.pencil))) == value)
        sub = inp.take(rows)
        live = [p for i, p in enumerate(st.pencil) if not (value >> i) & 1]
        mats = [blocks.pencil_part(sub, p.classes, gammas[p.gamma[0]][rows] if len(p.gamma) == 1 else None)
                for p in live]
        local = np.full(len(rows), np.nan)
        _trials(mats, kev[rows], local)
        bracket[rows] = local
        todo = np.flatnonzero(np.isnan(local))
        if not len(todo):
            continue
        bound = np.zeros(len(todo))
        roots = [tuple(x[todo] for x in mat) for mat in mats]
        for i, p in enumerate(st.pencil):
            if not (value >> i) & 1:
                continue
            if inertia_min > 0:  # roots on the axis: |ω| <= |b̂|/a + √(c/a), a >= λmin(α) >= min body moment
                beta = blocks.alpha_beta_part(sub.take(todo), p.classes)[1]
                beta_norm = np.linalg.norm(beta, axis=(-2, -1))
                bound = np.maximum(bound, beta_norm / inertia_min + np.sqrt(ev[rows[todo], -1] / inertia_min))
            else:  # no bound on α from the bodies' moments: its roots too
                roots.append(blocks.pencil_part(sub.take(todo), p.classes))
                live.append(p)
        r, q, clear = _plain_roots(roots, [p.colours for p in live], bound)
        out = rows[todo]
        why[out], rate[out], ratio[out], unsure[out[~clear]] = _Why.COMPLEX_ROOT, r, q, True
    found = ~np.isnan(bracket)
    rate[found] = bracket[found]
    return why, rate, ratio, unsure


def _assess_plain(system: System, R: np.ndarray) -> _Batch:
    """Verdict evidence for frictionless ball joints without free spins, from the linearisation split
    over its exact blocks (:mod:`.blocks`): the verdicts of :func:`_assess_chunk` (to round-off in the
    reported numbers) at a fraction of the cost for planar and collinear equilibria.  Rows it cannot
    decide clearly — an eigenvalue of γ or a root near a threshold, a singular γ, every root on the
    axis — go the general way."""
    k, m = len(R), 3 * system.n
    inp = blocks.inputs(system, R)
    key = blocks.zero_key(inp)
    ev = np.empty((k, m))
    groups = []
    for value in np.unique(key):
        rows = np.flatnonzero(key == value)
        st = blocks.structure(int(value))
        sub = inp if len(rows) == k else inp.take(rows)
        gammas = [blocks.gamma_part(sub, p) for p in st.gamma]
        parts = [_eigvalsh(g) for g in gammas]
        ev[rows] = _sorted_union(parts)
        groups.append((rows, st, sub, np.stack([e[:, 0] > 0 for e in parts], axis=-1), gammas))
    absev = np.abs(ev)
    scale = np.maximum(absev.max(axis=-1), np.finfo(float).tiny)
    tol = GAMMA_RTOL * scale[:, None]
    neg = (ev < -tol).sum(axis=-1)
    codes = _Codes.empty(k)
    codes.min_ev, codes.small_ev, codes.scale, codes.negative = ev[:, 0], absev.min(axis=-1), scale, neg
    codes.why[:] = _Why.PLAIN
    codes.why[neg % 2 == 1] = _Why.ODD
    general = (absev <= SCREEN_MARGIN * tol).any(axis=-1)
    even = ~general & (neg > 0) & (neg % 2 == 0)
    inertia_min = float(np.linalg.eigvalsh(system.inertias).min())
    for rows, st, sub, pd, gammas in groups:
        local = np.flatnonzero(even[rows])
        if not len(local):
            continue
        out = rows[local]
        why, codes.rate[out], codes.ratio[out], unsure = _plain_pencil(
            sub.take(local), st, ev[out], pd[local], [g[local] for g in gammas], inertia_min)
        codes.why[out] = why
        general[out[unsure]] = True
    criterion, moments = _plain_criterion(system, R)
    rows = np.flatnonzero(general)
    if len(rows):
        codes.put(rows, _assess_general(system, _Plan(None, (), None), R[rows]).codes)
    return _Batch(codes, np.zeros((k, 0), bool), criterion, moments)


def _plain_criterion(system: System, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:func:`inertia_criterion` with the CMs R(i) = Σ_k R_k B_ki summed equilibrium by equilibrium,
    so that the moments do not depend on the batch a row comes in (cm_positions' one product over the
    batch may round differently with its neighbours)."""
    rho = np.swapaxes(R @ np.swapaxes(system.B, -1, -2), -1, -2).sum(axis=-3)  # (k, n, 3)
    return _criterion(system, R, rho, None)


def _verdicts(system: System, batch: _Batch, plan: _Plan) -> list[StabilityVerdict]:
    """The verdict objects of a batch (plain Python values first: numpy scalars are slow to box)."""
    if batch.rows is not None:  # one object per class of equal verdicts (immutable: shared)
        shared = _verdicts(system, replace(batch, rows=None), plan)
        return [shared[r] for r in batch.rows.tolist()]
    names = [system.bodies[b].name for b in spin_columns(plan.spins)]
    c = batch.codes
    why, neg, min_ev = c.why.tolist(), c.negative.tolist(), c.min_ev.tolist()
    small, scale, rate, ratio = c.small_ev.tolist(), c.scale.tolist(), c.rate.tolist(), c.ratio.tolist()
    crit, moments = batch.criterion.tolist(), [tuple(m) for m in batch.moments.tolist()]
    removed = ([tuple(dict.fromkeys(n for n, on in zip(names, row, strict=True) if on))
                for row in batch.removed.tolist()] if names else [()] * len(why))
    fixed: dict[tuple, str | None] = {}  # reasons without numbers, shared
    around: dict[tuple, tuple[str, str]] = {}  # the text around a growth rate, shared
    out = []
    for r, w in enumerate(why):
        spins = removed[r]
        if w in _FIXED_REASONS:
            key = (w, neg[r], spins)
            if key not in fixed:
                fixed[key] = _reason(w, neg[r], 0.0, 0.0, 0.0, 0.0, 0.0, spins)
            reason = fixed[key]
        elif w in _RATE_REASONS:
            key = (w, neg[r], spins)
            if key not in around:
                around[key] = _rate_reason(w, neg[r], spins)
            head, tail = around[key]
            reason = f"{head}{rate[r]:.6g}{tail}"
        else:
            reason = _reason(w, neg[r], min_ev[r], small[r], scale[r], rate[r], ratio[r], spins)
        out.append(StabilityVerdict(_VERDICT_OF[w], reason, neg[r], min_ev[r], crit[r], moments[r], spins))
    return out


_FIXED_REASONS = {_Why.PLAIN, _Why.SPINS_REMOVED, _Why.NOTHING_LEFT, _Why.ODD, _Why.ON_AXIS,
                  _Why.SPIN_STABILISED}


def assess(system: System, rotations: np.ndarray, *, mechanisms: list[Mechanism] | None = None,
           workers: int | None = None) -> list[StabilityVerdict]:
    """The verdict of each equilibrium in a batch.

    Free spins of symmetric bodies are removed first (module docstring).  Equilibria whose
    linearisations agree up to signs are judged once (:func:`_sign_classes`; they share one verdict
    object); frictionless ball joints without free spins take the fast path (:func:`_assess_plain`).
    Equilibria where a universal joint is in gimbal lock are 'undetermined', with the reason
    (:func:`~nbody_eq.stability.reduction.gimbal_locks`).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3), or one (n, 3, 3).
    mechanisms : list of Mechanism, optional
        None = the joints as configured (types, springs; §4.5, relaxed at each equilibrium); one
        :class:`Mechanism` per joint to judge another build.
    workers : int, optional
        More than 1 splits batches of at least PARALLEL_MIN over that many processes (default
        DEFAULT_WORKERS: serial).

    Returns
    -------
    list of StabilityVerdict
        One per equilibrium.
    """
    R = np.asarray(rotations, float)
    if R.ndim == 3:
        R = R[None]
    if len(R) == 0:
        return []
    mechanisms = mechanisms_of(system) if mechanisms is None else list(mechanisms)
    locks = gimbal_locks(system, R, mechanisms)
    if any(locks):
        return _assess_with_locks(system, R, mechanisms, locks, workers)
    plan = _Plan.of(system, mechanisms)
    reps, rows = _sign_classes(system, R) if plan.plain and len(R) >= SIGN_CLASSES_MIN else (None, None)
    todo = R if reps is None else R[reps]
    workers = DEFAULT_WORKERS if workers is None else workers
    batch = _in_processes(system, plan, todo, workers) if workers > 1 and len(todo) >= PARALLEL_MIN else None
    if batch is None:
        batch = _assess_rows(system, plan, todo)
    return _verdicts(system, batch if rows is None else replace(batch, rows=rows), plan)


def _assess_with_locks(system: System, R: np.ndarray, mechanisms: list[Mechanism],
                       locks: list[tuple[str, ...]], workers: int | None) -> list[StabilityVerdict]:
    """:func:`assess` of a batch in which some equilibria have a universal joint in gimbal lock: those
    are 'undetermined' (the reason names the joints), with the evidence (γ modes, inertia criterion) of
    frictionless ball joints; the others are judged as usual."""
    free = [k for k, names in enumerate(locks) if not names]
    stuck = [k for k, names in enumerate(locks) if names]
    out = dict(zip(free, assess(system, R[free], mechanisms=mechanisms, workers=workers), strict=True)) \
        if free else {}
    balls = assess(system, R[stuck], mechanisms=ball_joints(system), workers=workers)
    for k, ball in zip(stuck, balls, strict=True):
        out[k] = replace(ball, verdict=Verdict.UNDETERMINED, reason=gimbal_lock_reason(locks[k]))
    return [out[k] for k in range(len(R))]


def _in_processes(system: System, plan: _Plan, R: np.ndarray, workers: int) -> _Batch | None:
    """:func:`_assess_rows` split over ``workers`` forked processes (None where that is not possible)."""
    from nbody_eq.workers import close_pool, process_pool

    try:
        pool = process_pool(workers)
    except (ValueError, OSError):  # no processes on this platform, or none allowed
        return None
    try:
        parts = np.array_split(R, workers)
        batch = _Batch.concat(list(pool.map(_assess_rows, [system] * workers, [plan] * workers, parts)))
    except OSError:  # the workers could not be started
        close_pool(pool, terminate=True)
        return None
    except BaseException:  # an interrupt: the workers end now
        close_pool(pool, terminate=True)
        raise
    close_pool(pool)
    return batch


def assess_as_configured(system: System, rotations: np.ndarray, *,
                         workers: int | None = None) -> list[StabilityVerdict]:
    """The verdict of the system as configured (:func:`assess` with ``mechanisms=None``), with
    ``ball_joint`` set to the all-ball-joint verdict wherever its class differs (only possible when some
    joint is not a spring-free ball joint).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3).
    workers : int, optional
        As for :func:`assess`.

    Returns
    -------
    list of StabilityVerdict
        One per equilibrium.
    """
    configured = assess(system, rotations, workers=workers)
    if all_free_balls(mechanisms_of(system)):
        return configured
    balls = assess(system, rotations, mechanisms=ball_joints(system), workers=workers)
    return [v if v.verdict is b.verdict else replace(v, ball_joint=b)
            for v, b in zip(configured, balls, strict=True)]


__all__ = ["AXIS_RTOL", "CRITERION_RTOL", "GAMMA_RTOL", "MODE_RTOL", "UNSTABLE_RTOL", "VERDICTS",
           "Classification", "StabilityVerdict", "Verdict", "assess", "assess_as_configured", "axis_test",
           "classify", "hamiltonian_matrix", "inertia_criterion", "mode_stiffness", "pencil_eigenvalues",
           "reduced_roots"]
