"""The proof of completeness for the mechanism as built (issue 20), reduced to the joint variables.

With the joints frozen at θ the system is one rigid body, and (docs/physics.md, "The reduced proof")

    V(R_0, θ) = −½ tr(R_0 M(θ) R_0ᵀ D) + S(θ),     D = diag(0, 1, −3),

M(θ) the frozen system's matrix and S the springs' energy (:meth:`Formulation.joint_terms`).  For fixed θ
the critical attitudes are those with R_0 M R_0ᵀ diagonal (D's entries are distinct): where M's
eigenvalues λ_1 < λ_2 < λ_3 are distinct, the rows of R_0 are its unit eigenvectors, eigenvector σ(a) on
orbit axis a for one of the six permutations σ, with the four sign choices of a proper frame (the 180°
turns of the whole system).  There ∂V/∂R_0 = 0, so ∂V/∂θ is the derivative of

    f_σ(θ) = Σ_k κ_σ,k λ_k(θ) + S(θ),     κ_σ,σ(a) = −½ D_a,

and the critical points of V are exactly the (σ, θ*) with ∇f_σ(θ*) = 0, four states each — wherever the
eigenvalues are distinct.  The branch and prune (:mod:`nbody_eq.krawczyk`) runs over θ alone, once per
σ: m joint variables instead of 3 + m.

Enclosures over a box Θ.  With V̂ the floating eigenvectors of M at Θ's midpoint and Q = V̂(V̂ᵀV̂)^(-1/2)
(exactly orthogonal), N = QᵀMQ is enclosed by V̂ᵀMV̂ widened by (2t + t²)‖V̂ᵀMV̂‖, t = (1 − e)^(-1/2) − 1,
e ≥ ‖V̂ᵀV̂ − I‖.  Gershgorin's discs of N (pairwise disjoint, or the box is not enclosed) hold one
eigenvalue each; the eigenvector w_k of N (w_kk > 0) has |w_l| ≤ Σ_{j≠l} |N_lj| |w_j| / dist(λ_k, N_ll),
iterated from |w_j| ≤ 1.  Then, with P_i = Wᵀ (Qᵀ ∂_i M Q) W (Hellmann–Feynman and its second order),

    ∂_i λ_k = (P_i)_kk,    ∂_ij λ_k = (Wᵀ Qᵀ ∂_ij M Q W)_kk + 2 Σ_{l≠k} (P_i)_kl (P_j)_lk / (λ_k − λ_l).

A box whose eigenvalue gaps cannot be proven is not enclosed (F and its Jacobian the whole line): it is
split, and what is left at the minimum width is reported — an eigenvalue crossing, where the frames are
not isolated.
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from nbody_eq.equilibria.as_built_certificate import (
    GRAVITY_WEIGHTS,
    Formulation,
    PointProofs,
    chart_coordinates,
    copy_images,
    prove_points,
)
from nbody_eq.equilibria.as_built_fourier import NotTrigonometric, TrigonometricM
from nbody_eq.equilibria.as_built_jets import BALLS, FLOATS, Jet
from nbody_eq.intervals import Ball, sqrt
from nbody_eq.krawczyk import (
    MAX_BOXES,
    Outcome,
    identify_copies,
    inflate_leftovers,
    refine,
    shared_branch_and_prune,
)
from nbody_eq.model.as_built import State
from nbody_eq.tolerances import REDUCED_MIN_WIDTH, ROUNDING_SLACK

PERMUTATIONS = tuple(itertools.permutations(range(3)))  # σ: orbit axis a carries eigenvector σ(a)
EIGENVECTOR_SWEEPS = 3  # refinements of the eigenvector bounds |w_l| ≤ Σ |N_lj| |w_j| / dist
UP, DOWN = 1.0 + ROUNDING_SLACK, 1.0 - ROUNDING_SLACK  # a float bound rounded outward
REDUCED_MAX_LEFT = 256  # boxes left over at the minimum width after which the proof stops: a few per zero on
# a face of the splitting (ε-inflation certifies those), hundreds along an eigenvalue crossing, which no
# width decides — the budget is not spent on it
ISOLATION_TRIES = 4  # guesses of the eigenvalue radii ρ the bootstrap of _isolate tries


def weights(sigma: tuple[int, ...]) -> np.ndarray:
    """κ_σ (3,): f_σ = Σ_k κ_σ,k λ_k + S, the eigenvalue λ_k on orbit axis a = σ⁻¹(k) weighted by −½ D_a."""
    c = -0.5 * np.diag(GRAVITY_WEIGHTS)
    kappa = np.zeros(3)
    for a, k in enumerate(sigma):
        kappa[k] = c[a]
    return kappa


# ----------------------------------------------------------------------------------------- eigenpairs
@dataclass(frozen=True)
class EigenEnclosure:
    """Enclosures, valid for every θ of each box, of M's eigenvalues λ_k (B, 3), their gradients
    (B, 3, m) and Hessians (B, 3, m, m); ``ok`` (B,) where the gaps are proven (elsewhere nothing is)."""

    values: Ball
    gradient: Ball
    hessian: Ball
    ok: np.ndarray


def _orthogonal_widening(Vh: np.ndarray) -> np.ndarray:
    """t (B,) with ‖SXS − X‖ ≤ (2t + t²)‖X‖ for S = (V̂ᵀV̂)^(-1/2): t = (1 − e)^(-1/2) − 1, e ≥ ‖V̂ᵀV̂ − I‖_F."""
    V = Ball(Vh)
    E = V.T @ V - np.eye(3)
    e = sqrt(Ball(E.mag).sqr().sum(axis=-1).sum(axis=-1)).hi
    e = np.minimum(e, 0.5)  # e ~ 1e-16 in practice; the bound below needs e < 1
    return (Ball(1.0) / sqrt(Ball(1.0) - Ball(e)) - 1.0).hi


def _rotate(X: Ball, Vh: np.ndarray, t: np.ndarray) -> Ball:
    """An enclosure of Qᵀ X Q for X (B, …, 3, 3), Q the orthogonal matrix nearest V̂ (module docstring)."""
    extra = X.ndim - 3
    V = Ball(Vh.reshape(Vh.shape[:1] + (1,) * extra + (3, 3)))
    N = V.T @ X @ V
    norm = sqrt(Ball(N.mag).sqr().sum(axis=-1).sum(axis=-1)).hi  # ‖N‖_F ≥ ‖N‖_2
    tt = t.reshape(t.shape + (1,) * extra)
    widen = Ball(0.0, ((2.0 + tt) * tt * norm)[..., None, None] * UP)
    return N + widen


def _eigenvector_bounds(off: np.ndarray, diag: Ball, lo: np.ndarray, hi: np.ndarray, u: np.ndarray
                        ) -> np.ndarray:
    """Tighter bounds u[b, k, l] ≥ |w_l| of the unit eigenvectors (w_k > 0) of every symmetric matrix with
    off-diagonal |N_lj| ≤ ``off`` and diagonal in ``diag``, eigenvalue k in [lo_k, hi_k]: from
    (λ_k − N_ll) w_l = Σ_{j≠l} N_lj w_j, |w_l| ≤ Σ_{j≠l} |N_lj| u_kj / dist(λ_k, N_ll)."""
    above = lo[:, :, None] - diag.hi[:, None, :]  # [b, k, l]: λ_k above N_ll by this
    below = diag.lo[:, None, :] - hi[:, :, None]
    dist = np.nextafter(np.maximum(np.maximum(above, below), 0.0), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        for _ in range(EIGENVECTOR_SWEEPS):
            num = np.einsum("blj,bkj->bkl", off, u) * UP  # Σ_{j≠l} |N_lj| u_kj
            new = np.where(dist > 0.0, num / dist * UP, np.inf)
            new[:, np.arange(3), np.arange(3)] = 1.0
            u = np.minimum(u, new)
    return u


def _isolate(diag: Ball, off: np.ndarray, start: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(ρ, u, ok): |λ_k − N_kk| ≤ ρ_k for every matrix of the box, the eigenvector bounds u, and where
    that is proven (the eigenvalues then lie in the disjoint intervals N_kk ± ρ_k: the gaps are proven).

    A bootstrap: *if* every λ_k lay within ρ_k of N_kk with those intervals disjoint, the eigenvectors
    would obey the bounds u (:func:`_eigenvector_bounds`) and λ_k = N_kk + Σ_{l≠k} N_kl w_l / w_k would lie
    within ρ′_k of N_kk.  When ρ′ < ρ, |λ_k − N_kk| (continuous) cannot reach ρ_k along any segment from
    the box's centre, where it is at most ``start`` < ρ (the centre's Gershgorin radii): so it never does.
    Second order in N's off-diagonal, where Gershgorin's disjoint discs need it below half the gaps."""
    B = diag.shape[0]
    sep = np.maximum(np.maximum(diag.lo[:, :, None] - diag.hi[:, None, :],
                                diag.lo[:, None, :] - diag.hi[:, :, None]), 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        guess = np.where(np.eye(3, dtype=bool), 0.0, off * off / sep).sum(axis=-1)
    rho = np.maximum(np.where(np.isfinite(guess), 2.0 * guess, np.inf), 2.0 * start)
    done = np.zeros(B, bool)
    out_rho, out_u = np.full((B, 3), np.inf), np.ones((B, 3, 3))
    for _ in range(ISOLATION_TRIES):
        lo, hi = np.nextafter(diag.lo - rho, -np.inf), np.nextafter(diag.hi + rho, np.inf)
        disjoint = (hi[:, 0] < lo[:, 1]) & (hi[:, 1] < lo[:, 2])
        u = _eigenvector_bounds(off, diag, lo, hi, np.ones((B, 3, 3)))
        small = u * (1.0 - np.eye(3))
        rest = (small * small).sum(axis=-1) * UP  # Σ_{l≠k} |w_l|² ≤ rest_k
        good = np.all(np.isfinite(rest) & (rest < 1.0), axis=1)
        with np.errstate(invalid="ignore"):
            wkk_min = np.sqrt(np.where(good[:, None], 1.0 - rest, 1.0)) * DOWN
            new = np.where(good[:, None], (off * small).sum(axis=-1) / wkk_min * UP, np.inf)
        proven = disjoint & good & np.all(new < rho, axis=1) & np.all(start < rho, axis=1) & ~done
        out_rho[proven], out_u[proven] = new[proven], u[proven]
        done |= proven
        if done.all():
            break
        rho = np.where(np.isfinite(new), np.maximum(1.5 * new, 1.25 * rho), 4.0 * rho)
    return out_rho, out_u, done


def eigen_enclosure(M: Ball, dM: Ball, d2M: Ball, Vh: np.ndarray, centre: Ball | None = None, *,
                    hessian: bool = True) -> EigenEnclosure:
    """λ_k, ∇λ_k, ∇²λ_k over each box (module docstring): M (B, 3, 3), dM (B, m, 3, 3), d2M (B, m, m, 3, 3)
    enclosures over the boxes, V̂ (B, 3, 3) floating eigenvectors (columns) of M at their midpoints,
    ``centre`` an enclosure of M at the midpoints (default: the boxes are points, M itself)."""
    t = _orthogonal_widening(Vh)
    N = _rotate(M, Vh, t)
    diag = Ball(np.diagonal(N.mid, axis1=-2, axis2=-1), np.diagonal(N.rad, axis1=-2, axis2=-1))
    off = N.mag * (1.0 - np.eye(3))
    Nc = N if centre is None else _rotate(centre, Vh, t)
    start = (Nc.mag * (1.0 - np.eye(3))).sum(axis=-1) * UP  # the centre's Gershgorin radii
    rho, u, ok = _isolate(diag, off, start)
    lo, hi = np.nextafter(diag.lo - rho, -np.inf), np.nextafter(diag.hi + rho, np.inf)
    lo, hi = np.where(ok[:, None], lo, 0.0), np.where(ok[:, None], hi, 0.0)
    u = _eigenvector_bounds(off, diag, lo, hi, u)  # under the proven isolation, with the final ρ
    values = Ball.from_bounds(lo, hi)
    B = M.shape[0]
    small = u.copy()
    small[:, np.arange(3), np.arange(3)] = 0.0
    rest = (small * small).sum(axis=-1) * UP  # Σ_{l≠k} |w_l|² ≤ rest_k
    ok &= np.all(rest < 1.0, axis=1)
    rest = np.where(np.isfinite(rest) & (rest < 1.0), rest, 0.0)
    wkk = Ball.from_bounds(np.nextafter(np.sqrt(1.0 - rest) * DOWN, 0.0), np.ones_like(rest))
    # W[b, :, k] = w_k
    W = Ball(np.zeros((B, 3, 3)), np.where(np.isfinite(small), small, 0.0).transpose(0, 2, 1))
    eye = np.eye(3, dtype=bool)
    W = Ball(np.where(eye, wkk.mid[:, None, :], W.mid), np.where(eye, wkk.rad[:, None, :], W.rad))
    Wb = W[:, None]
    P = Wb.T @ _rotate(dM, Vh, t) @ Wb  # (B, m, 3, 3): w_kᵀ ∂_i N w_l
    idx = np.arange(3)
    grad = Ball(P.mid[:, :, idx, idx], P.rad[:, :, idx, idx]).transpose((0, 2, 1))  # (B, 3, m)
    if not hessian:  # ∇²λ not asked for: zeros, not computed
        m = dM.shape[1]
        return EigenEnclosure(values, grad, Ball(np.zeros((B, 3, m, m))), ok)
    Pp = W[:, None, None].T @ _rotate(d2M, Vh, t) @ W[:, None, None]  # (B, m, m, 3, 3)
    second = Ball(Pp.mid[..., idx, idx], Pp.rad[..., idx, idx])  # (B, m, m, 3)
    gaps = values[:, :, None] - values[:, None, :]  # λ_k − λ_l (B, 3, 3)
    inv = Ball(np.where(eye, 1.0, gaps.mid), np.where(eye, 0.0, gaps.rad)).reciprocal()
    inv = Ball(np.where(eye, 0.0, inv.mid), np.where(eye, 0.0, inv.rad))
    # 2 Σ_l (P_i)_kl (P_j)_lk / (λ_k − λ_l): (B, m, m, 3)
    Pi = P[:, :, None]  # (B, m, 1, 3, 3) i
    Pj = P[:, None, :]  # (B, 1, m, 3, 3) j
    coupling = (Pi * Pj.T * inv[:, None, None]).sum(axis=-1) * 2.0  # [b, i, j, k]
    hess = (second + coupling).transpose((0, 3, 1, 2))  # (B, 3, m, m)
    return EigenEnclosure(values, grad, hess, ok)


# ----------------------------------------------------------------------------------------- the proof
@dataclass(frozen=True)
class Reduced:
    """F_σ = ∇f_σ over the joint variables for one mechanism's :class:`Formulation` (module docstring)."""

    form: Formulation

    @property
    def m(self) -> int:
        return self.form.n - 3

    @cached_property
    def trigonometric(self) -> TrigonometricM | None:
        """M(θ) as a trigonometric polynomial (tight enclosures), when every joint variable is an angle."""
        try:
            return TrigonometricM.of(self.form)
        except NotTrigonometric:
            return None

    def terms(self, X, nums, order: int = 2) -> tuple[Jet, tuple]:
        """(M, (S′, S″)): the jet of M (to ``order``: the trigonometric expansion skips ∂²M for 1) and the
        springs' gradient and Hessian at the points or boxes X."""
        trig = self.trigonometric
        if trig is None:
            M, S = self.form.joint_terms(X, nums)
            return M, (S.g, S.H)
        k, rest = self.form.springs
        return trig.jet(X, nums, order=order), ((X - rest) * k, np.diag(k))

    def centre_matrix(self, X: Ball) -> Ball:
        """An enclosure of M alone (no derivatives) at the points X (B, m)."""
        trig = self.trigonometric
        if trig is None:
            return self.form.joint_terms(X, BALLS)[0].v
        return trig.jet(X, BALLS, order=0).v

    def _eigen(self, X: Ball, hessian: bool = True) -> tuple[EigenEnclosure, Ball, Ball | np.ndarray]:
        """The eigen-enclosure of M over the boxes X (B, m) (without ∇²λ unless ``hessian``), and the
        springs' gradient and Hessian."""
        M, (Sg, SH) = self.terms(X, BALLS, order=2 if hessian else 1)
        point = not np.any(X.rad)
        Mc = M.v if point else self.centre_matrix(Ball(X.mid))
        _, Vh = np.linalg.eigh(Mc.mid)
        return eigen_enclosure(M.v, M.g, M.H, Vh, None if point else Mc, hessian=hessian), Sg, SH

    @staticmethod
    def _unknown(F: Ball, J: Ball, bad: np.ndarray) -> tuple[Ball, Ball]:
        """F and J made the whole line on the boxes ``bad`` (the gaps not proven there)."""
        if not bad.any():
            return F, J
        bf = bad.reshape(bad.shape + (1,) * (F.ndim - 1))
        bj = bad.reshape(bad.shape + (1,) * (J.ndim - 1))
        return (Ball(np.where(bf, 0.0, F.mid), np.where(bf, np.inf, F.rad)),
                Ball(np.where(bj, 0.0, J.mid), np.where(bj, np.inf, J.rad)))

    def enclose(self, X: Ball, sigma: tuple[int, ...]) -> tuple[Ball, Ball]:
        """(F_σ(X), ∇F_σ(X)) over the boxes X (B, m); whole lines where the gaps are not proven."""
        eig, Sg, SH = self._eigen(X)
        kappa = weights(sigma)
        F = (eig.gradient * kappa[None, :, None]).sum(axis=1) + Sg
        J = (eig.hessian * kappa[None, :, None, None]).sum(axis=1) + SH
        return self._unknown(F, J, ~eig.ok)

    def enclose_all(self, X: Ball, jacobian: bool = True) -> tuple[Ball, Ball]:
        """(F_σ(X), ∇F_σ(X)) (B, 6, m), (B, 6, m, m) for the six σ of PERMUTATIONS at once: the
        eigen-enclosure is computed once.  Without ``jacobian`` (the branch and prune's F at the boxes'
        centres) ∇F is not computed: its entries are then meaningless zeros."""
        eig, Sg, SH = self._eigen(X, hessian=jacobian)
        kappa = np.stack([weights(sigma) for sigma in PERMUTATIONS])  # (6, 3)
        F = (eig.gradient[:, None] * kappa[None, :, :, None]).sum(axis=2) + Sg[:, None]
        J = (eig.hessian[:, None] * kappa[None, :, :, None, None]).sum(axis=2) + (
            SH if isinstance(SH, np.ndarray) else SH[:, None])
        return self._unknown(F, J, ~eig.ok)

    def sensitivity(self, low: np.ndarray, high: np.ndarray) -> np.ndarray:
        """max ‖∂M/∂θ_i‖ (m,) over the domain's boxes: where the eigenvalue gaps are not proven, the side
        of largest width × this is cut (the gaps need M to vary less than they are wide)."""
        M, _ = self.terms(Ball.from_bounds(low, high), BALLS)
        return np.max(M.g.mag.max(axis=(-1, -2)), axis=0)

    def gradient(self, theta: np.ndarray, sigma: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        """(F_σ, ∇F_σ) at float points θ (B, m), by the same formulas in floating point."""
        F, J = self.enclose(Ball(np.asarray(theta, float)), sigma)
        return F.mid, J.mid

    def frames(self, theta: np.ndarray, sigma: tuple[int, ...]) -> np.ndarray:
        """R_0 (B, 3, 3) at θ: row a the unit eigenvector σ(a) of M(θ), signed to make a proper rotation."""
        Mf, _ = self.terms(np.atleast_2d(np.asarray(theta, float)), FLOATS)
        _, Vh = np.linalg.eigh(Mf.v)
        R = np.swapaxes(Vh[:, :, list(sigma)], 1, 2)
        R[:, 2] *= np.sign(np.linalg.det(R))[:, None]
        return R


@dataclass(frozen=True)
class ReducedCertificate:
    """What the reduced branch and prune proved (fields as :class:`AsBuiltCertificate`'s): ``states``
    every certified critical point (representatives in the fundamental chart, then their three turned
    images), with their full-coordinate point proofs ``points``; per σ the outcome of the branch and prune;
    ``undecided`` pairs of zeros neither identified nor separated."""

    formulation: Formulation
    states: State
    points: PointProofs
    outcomes: tuple[Outcome, ...]
    zeros: int  # distinct zeros (σ, θ*) found, before the turns
    copies: int
    undecided: int
    processed: int  # boxes evaluated (each for every assignment still open in it)
    seconds: float
    stuck: bool = False  # stopped at REDUCED_MAX_LEFT boxes of the minimum width, not by the budget

    @property
    def budget_spent(self) -> bool:
        """The box budget ran out (a larger one may finish the proof)."""
        return not self.stuck and any(o.budget_spent for o in self.outcomes)

    @property
    def complete(self) -> bool:
        """Every critical point is among ``states``, each certified, all pairwise distinct."""
        return (all(o.complete for o in self.outcomes) and self.undecided == 0
                and bool(np.all(self.points.proven)))

    def reason(self) -> str | None:
        """Why the certificate is not complete, in words (None when it is)."""
        parts = []
        left = [(s, o) for s, o in zip(PERMUTATIONS, self.outcomes, strict=True) if len(o.left_low)]
        if left:
            count = sum(len(o.left_low) for _, o in left)
            lo = np.min([o.left_low.min(axis=0) for _, o in left], axis=0)
            hi = np.max([o.left_high.max(axis=0) for _, o in left], axis=0)
            names = self.formulation.names[3:]
            where = ", ".join(f"{nm} in [{a:.4g}, {b:.4g}]" for nm, a, b in zip(names, lo, hi, strict=True))
            why = ("the box budget ran out" if self.budget_spent else
                   ("stopped at " if self.stuck else "") +
                   "boxes at the minimum width: an eigenvalue crossing of the frozen system, a singular "
                   "critical point or a continuum")
            parts.append(f"{count} box(es) of joint angles neither excluded nor certified ({why}; {where})")
        if self.undecided:
            parts.append(f"{self.undecided} pair(s) of certified zeros not proven distinct or equal")
        unproven = int(np.sum(~self.points.proven))
        if unproven:
            parts.append(f"{unproven} zero(s) not proven again in the full coordinates")
        return "; ".join(parts) or None


def certify_reduced(form: Formulation, *, max_boxes: int = MAX_BOXES) -> ReducedCertificate:
    """Every critical point of V for ``form``'s mechanism (hinges and universal joints), by branch and
    prune over the joint variables for the six permutations σ together (module docstring), ``max_boxes``
    box evaluations at most."""
    from nbody_eq.equilibria.as_built import sign_images

    start = time.perf_counter()
    red = Reduced(form)
    low, high = form.joint_boxes()
    thetas, sigmas, copies, undecided, stuck = [], [], 0, 0, False
    if red.m == 0:
        solved = [_zero_dimensional(red, sigma) for sigma in PERMUTATIONS]
        outcomes = [out for out, _ in solved]
        thetas = [theta for _, theta in solved]
        processed = sum(o.processed for o in outcomes)
    else:  # the six assignments share their eigen-enclosures: one branch and prune for all of them
        shared = shared_branch_and_prune(
            red.enclose_all, len(PERMUTATIONS), low, high, max_boxes=max_boxes, max_left=REDUCED_MAX_LEFT,
            enclose_point=lambda X: red.enclose_all(X, jacobian=False),
            weights=red.sensitivity(low, high), min_width=REDUCED_MIN_WIDTH)
        outcomes, processed, stuck = shared.outcomes, shared.processed, shared.stopped == "left"
        for v, sigma in enumerate(PERMUTATIONS):
            def enclose(X, sigma=sigma):
                return red.enclose(X, sigma)

            out = inflate_leftovers(enclose, outcomes[v], high.max(axis=0) - low.min(axis=0))
            processed += out.processed - outcomes[v].processed
            outcomes[v] = out
            cert = out.certified
            zlo, zhi = refine(enclose, cert.zero_low, cert.zero_high)
            images = [(np.arange(len(zlo)), zlo, zhi)] + copy_images(form, zlo, zhi, root=False)
            same, undecided_here = identify_copies(images, zlo, zhi, cert.low, cert.high)
            keep = np.flatnonzero(same == np.arange(len(same)))
            copies += len(same) - len(keep)
            undecided += undecided_here
            thetas.append(_polish(red, sigma, 0.5 * (zlo + zhi)[keep], cert.low[keep], cert.high[keep]))
    for sigma, theta in zip(PERMUTATIONS, thetas, strict=True):
        sigmas += [sigma] * len(theta)
    theta = np.concatenate(thetas) if thetas else np.zeros((0, red.m))
    if len(theta):
        R = np.concatenate([red.frames(t[None], s) for t, s in zip(theta, sigmas, strict=True)])
    else:
        R = np.zeros((0, 3, 3))
    v = chart_coordinates(R)[0] if len(R) else np.zeros((0, 3))
    x = np.concatenate([v, theta], axis=1)
    states = sign_images(form.state(x))  # the four signed frames of each (σ, θ*)
    xs, turns = form.chart(states)
    proofs = prove_points(form, xs, turns)
    return ReducedCertificate(form, states, proofs, tuple(outcomes), len(theta), copies, undecided,
                              processed, time.perf_counter() - start, stuck)


def _zero_dimensional(red: Reduced, sigma) -> tuple[Outcome, np.ndarray]:
    """No joint variable: the six frames are the critical points when the gaps are proven."""
    from nbody_eq.krawczyk import Certified

    M = red.form.deviatoric()[0][:3, :3][None]
    _, Vh = np.linalg.eigh(M)
    ok = eigen_enclosure(Ball(M), Ball(np.zeros((1, 0, 3, 3))), Ball(np.zeros((1, 0, 0, 3, 3))), Vh).ok
    empty = np.zeros((0, 0))
    if ok[0]:
        one = np.zeros((1, 0))
        return Outcome(Certified(one, one, one, one), empty, empty, 1, 0, False), one
    return Outcome(Certified(empty, empty, empty, empty), np.zeros((1, 0)), np.zeros((1, 0)), 1, 0,
                   False), np.zeros((0, 0))


def _polish(red: Reduced, sigma, theta: np.ndarray, low: np.ndarray, high: np.ndarray,
            iters: int = 3) -> np.ndarray:
    """Newton steps on F_σ from θ; a point that leaves its certified box falls back to θ."""
    y = np.array(theta, float)
    if not len(y):
        return y
    for _ in range(iters):
        F, J = red.gradient(y, sigma)
        try:
            y = y - np.linalg.solve(J, F[..., None])[..., 0]
        except np.linalg.LinAlgError:
            break
    inside = np.all((y >= low) & (y <= high), axis=1) & np.all(np.isfinite(y), axis=1)
    return np.where(inside[:, None], y, theta)

