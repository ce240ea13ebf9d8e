"""α-certificates: a proof, per reported point, that a true isolated solution of the quadric system is
within a stated radius of it, that two reported points are different solutions, and that a solution is
real (Smale's α-theory, evaluated in interval arithmetic).

For a square system F (forms Xᵀ Q_k X, X = (1, x); :class:`~nbody_eq.homotopy.system.QuadricSystem`)
and a floating-point point x, in the ∞-norm on Cⁿ throughout:

    β = ‖DF(x)⁻¹ F(x)‖,   γ = ‖DF(x)⁻¹ D²F/2‖ ≤ ‖DF(x)⁻¹‖ · max_k Σ_ab |Q_k,ab|   (a, b ≥ 1),
    α = β γ.

D²F is constant for quadrics (D²F_k/2 is the bilinear form of the affine block of Q_k, whose norm as a
bilinear map in the ∞-norm is at most the sum of the |entries|), so γ needs no series bound.  F(x),
DF(x), the enclosure of DF(x)⁻¹F(x) and the bound of ‖DF(x)⁻¹‖ are evaluated in midpoint–radius
interval arithmetic (:mod:`nbody_eq.intervals`: x as a Ball of radius 0), so β, γ, α are rigorous upper
bounds.  Then:

* **certified** when α < α₀ = (13 − 3√17)/4 ≈ 0.1577 (Smale's α-theorem: x is an approximate zero,
  Newton's method from it converges quadratically to a zero ζ; Blum, Cucker, Shub, Smale, *Complexity
  and Real Computation*, ch. 8, Thm. 2; the threshold of Hauenstein & Sottile's alphaCertified);
* **radius** r = (1 + α − √(1 − 6α + α²)) / (4γ) = 2β / (1 + α + √(1 − 6α + α²)) (≈ β for small α;
  never above 2β): for α < 3 − 2√2 the zero ζ lies in the closed ball B(x, r) and is the only zero in
  the open ball of radius (1 + α + √(1 − 6α + α²)) / (4γ) ⊃ B(x, r) — Wang Xinghua & Han Danfu, "On
  dominating sequence method in the point estimate and Smale's theorem", Sci. Sinica A 33 (1990);
  the majorant argument holds for any upper bounds of β and γ.  So B(x, r) holds exactly one solution;
  r is computed from the bounds in interval arithmetic and rounded up;
* **real** (the standard test for real systems): for real forms and a real x, conj(ζ) is a zero too
  and lies in the same conjugation-invariant ball, so ζ = conj(ζ) is real;
* **distinct** (:func:`distinct_count`): boxes B(x_i, r_i) that are pairwise disjoint hold different
  solutions.

Complex points are certified on the *realification* of the system (:func:`realified_forms`: Re F and
Im F as real quadrics in (Re x, Im x)), so all the interval arithmetic is real; their balls are boxes in
(Re x, Im x), the real points' balls the boxes (x ± r, 0 ± r) in the same coordinates, which is how
real and complex solutions are compared for distinctness.

What the proof is about: the polynomial system whose coefficients are the floating-point forms the
solver was given (computed from the configuration in floating point) — the same system the homotopy
tracked, in its own nondimensional coordinates.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nbody_eq.graphs import connected_components
from nbody_eq.intervals import Ball, solve_and_inverse_norm
from nbody_eq.intervals import sqrt as ball_sqrt

__all__ = ["ALPHA_0", "AlphaResult", "PointCertificates", "certify_points", "distinct_count", "eigen_forms",
           "principal_axes_certificates", "principal_axes_fields", "proof_of", "tuple_certificates",
           "realified_forms"]

ALPHA_0 = float(((13.0 - 3.0 * ball_sqrt(Ball(17.0))) / 4.0).lo)
"""(13 − 3√17)/4 ≈ 0.157671, rounded down: α below it certifies an approximate zero (the α-theorem)."""

METHODS = ("alpha-theory", "krawczyk", "closed-form", "none")
CHUNK = 1024  # points per batch of the α-test (not a threshold: memory and cache)


@dataclass(frozen=True, eq=False)
class AlphaResult:
    """α-test of N points: upper bounds (inf where nothing is proven: DF(x) not proven invertible),
    ``certified`` (α < ALPHA_0), ``radius`` of the box around each point holding exactly one solution
    (inf where not certified), ``real`` (the solution is proven real), and ``centres`` (N, 2 nvar): the
    points in (Re x, Im x), the coordinates :func:`distinct_count` compares them in."""

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    radius: np.ndarray
    certified: np.ndarray
    real: np.ndarray
    centres: np.ndarray

    @classmethod
    def empty(cls, nvar: int) -> AlphaResult:
        z = np.zeros(0)
        return cls(z, z, z, z, np.zeros(0, bool), np.zeros(0, bool), np.zeros((0, 2 * nvar)))

    def __len__(self) -> int:
        return len(self.alpha)

    def join(self, other: AlphaResult) -> AlphaResult:
        """Both sets of points, in order."""
        return AlphaResult(*(np.concatenate([getattr(self, f), getattr(other, f)])
                             for f in ("alpha", "beta", "gamma", "radius", "certified", "real", "centres")))


def realified_forms(forms: np.ndarray) -> np.ndarray:
    """Forms of the real system G(a, b) = (Re F(a + ib), Im F(a + ib)) on Y = (1, a, b), from the forms
    of F (neq, m, m), real or complex symmetric: with Q = P + iS and X = (1, a) + i (0, b),
    Re XᵀQX = [a;b]ᵀ[[P, −S], [−S, −P]][a;b] and Im XᵀQX = [a;b]ᵀ[[S, P], [P, −S]][a;b]."""
    Q = np.asarray(forms)
    P, S = Q.real.astype(float), (Q.imag.astype(float) if np.iscomplexobj(Q) else np.zeros(Q.shape))
    neq, m, _ = Q.shape
    full_re = np.block([[P, -S], [-S, -P]])
    full_im = np.block([[S, P], [P, -S]])
    keep = np.r_[np.arange(m), m + 1 + np.arange(m - 1)]  # drop the imaginary part of x_0 = 1
    G = np.concatenate([full_re, full_im])[:, keep][:, :, keep]
    return G


def _certify_real(forms: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, ...]:
    """α-test of real points x (N, nvar) of the real system ``forms``: (alpha, beta, gamma, radius),
    CHUNK points at a time (the work arrays stay small)."""
    parts = [_certify_chunk(forms, x[k:k + CHUNK]) for k in range(0, len(x), CHUNK)]
    return tuple(np.concatenate([p[f] for p in parts]) for f in range(4))


def _certify_chunk(forms: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, ...]:
    N, nvar = x.shape
    neq, m = forms.shape[0], nvar + 1
    X = Ball(np.hstack([np.ones((N, 1)), x]))
    QX = (X @ Ball(forms.reshape(neq * m, m).T)).reshape(N, neq, m)  # (Q_k X)_a: one matrix product
    F = (QX * X.reshape(N, 1, m)).sum(axis=2)  # Xᵀ Q_k X
    DF = QX[:, :, 1:] * 2.0  # ∂F_k/∂x = 2 (Q_k X)_affine
    with np.errstate(over="ignore", invalid="ignore"):
        step, inverse_norm = solve_and_inverse_norm(DF, F)
        beta = step.norm_inf()
        # ‖D²F/2‖ as a bilinear map, ∞-norm: max_k Σ_ab |Q_k,ab| over the affine block (rounded up)
        second = float(np.max(Ball(np.abs(forms[:, 1:, 1:]).reshape(len(forms), -1)).sum(axis=1).hi))
        beta = np.where(np.isfinite(beta), beta, np.inf)
        gamma = Ball(inverse_norm) * second
        alpha = Ball(beta) * gamma
        root = ball_sqrt(1.0 - alpha * 6.0 + alpha.sqr())
        radius = (Ball(beta) * 2.0 / (alpha + 1.0 + root)).hi
    alpha_hi = np.where(np.isfinite(beta) & np.isfinite(gamma.hi), alpha.hi, np.inf)
    return alpha_hi, beta, gamma.hi, radius


def certify_points(forms: np.ndarray, x: np.ndarray) -> AlphaResult:
    """The α-test (module docstring) of the points x (N, nvar), real or complex, of the system with
    ``forms`` (neq, nvar + 1, nvar + 1) — a QuadricSystem's scaled forms.  Real points of a real system
    are certified on the system itself (and proven real when certified), complex points on its
    realification (:func:`realified_forms`)."""
    forms = np.asarray(forms)
    nvar = forms.shape[0]
    x = np.asarray(x).reshape(-1, nvar)
    if len(x) == 0:
        return AlphaResult.empty(nvar)
    real_input = not np.iscomplexobj(x) and not np.iscomplexobj(forms)
    if real_input:
        a, b, r, g = _certify_real(forms.astype(float), x.astype(float))
        centres = np.hstack([x, np.zeros_like(x)])
    else:
        centres = np.hstack([x.real, x.imag]).astype(float)
        a, b, r, g = _certify_real(realified_forms(forms), centres)
    certified = a < ALPHA_0
    radius = np.where(certified, g, np.inf)
    real = certified & real_input
    return AlphaResult(a, b, r, radius, certified, real, centres)


def overlapping_pairs(centres: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Pairs (K, 2) of indices i < j whose boxes B(centre, radius) (∞-norm) may intersect, in
    O(N log N + K): the boxes are projected on a fixed direction (in interval arithmetic: each
    projection interval contains the whole box's), sorted, and only neighbours whose intervals overlap
    are compared coordinate by coordinate (a sweep over the sorted intervals)."""
    N, d = centres.shape
    if N < 2:
        return np.zeros((0, 2), dtype=np.int64)
    direction = 1.0 + np.arange(d) / (2.0 * d) * np.where(np.arange(d) % 2, -1.0, 1.0)  # generic, fixed
    boxes = Ball(centres, np.broadcast_to(radius[:, None], centres.shape))
    proj = boxes @ direction
    order = np.argsort(proj.lo, kind="stable")
    lo, hi = proj.lo[order], proj.hi[order]
    stop = np.searchsorted(lo, hi, side="right")  # boxes k + 1 .. stop_k - 1 start before box k ends
    counts = np.maximum(stop - np.arange(N) - 1, 0)
    first = np.repeat(np.arange(N), counts)
    offset = np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    second = first + 1 + offset
    i, j = order[first], order[second]
    if len(i) == 0:
        return np.zeros((0, 2), dtype=np.int64)
    _, meet = boxes[i].intersect(boxes[j])
    both = np.all(meet, axis=1)
    pairs = np.stack([np.minimum(i, j), np.maximum(i, j)], axis=1)[both]
    return pairs.astype(np.int64)


def distinct_count(centres: np.ndarray, radius: np.ndarray) -> tuple[int, np.ndarray]:
    """How many different solutions the certified boxes B(centres_i, radius_i) prove (finite radii
    only): the connected components of their overlap graph (boxes of different components are disjoint,
    so each component holds at least one solution of its own), and per box whether it meets no other
    (pairwise certified distinct).  ``radius`` inf: not certified, not counted."""
    ok = np.isfinite(radius)
    idx = np.nonzero(ok)[0]
    alone = np.zeros(len(radius), dtype=bool)
    if not len(idx):
        return 0, alone
    pairs = overlapping_pairs(centres[idx], radius[idx])
    count = int(connected_components(len(idx), pairs[:, 0], pairs[:, 1]).max(initial=-1)) + 1
    touched = np.zeros(len(idx), dtype=bool)
    touched[pairs.ravel()] = True
    alone[idx] = ~touched
    return int(count), alone


def eigen_forms(K: np.ndarray) -> np.ndarray:
    """Forms (4, 5, 5) of the eigen-system of a symmetric 3×3 K on (v, λ): K̂v − λv = 0 (three
    equations) and (vᵀv − 1)/2 = 0, with K̂ = K / max |K| (λ in that unit)."""
    Kh = np.asarray(K, dtype=float) / max(float(np.max(np.abs(K))), np.finfo(float).tiny)
    Q = np.zeros((4, 5, 5))
    for a in range(3):
        Q[a, 0, 1:4] = Q[a, 1:4, 0] = 0.5 * Kh[a]
        Q[a, 1 + a, 4] = Q[a, 4, 1 + a] = -0.5
        Q[3, 1 + a, 1 + a] = 0.5
    Q[3, 0, 0] = -0.5
    return Q


def principal_axes_fields(K: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """Per tuple and body, the α-test of the body's three orbit axes as eigenpairs of K_i
    (:func:`principal_axes_certificates`): (5, m, n) — alpha, beta, gamma, radius (the largest over the
    three axes) and certified (1.0 when all three are)."""
    R = np.asarray(rotations, dtype=float)
    m, n = R.shape[:2]
    out = np.zeros((5, m, n))
    for i in range(n):
        forms = eigen_forms(K[i])
        v = R[:, i].reshape(-1, 3)  # (3m, 3): the rows
        lam = np.einsum("ka,ab,kb->k", v, 2.0 * forms[:3, 0, 1:4], v)
        res = certify_points(forms, np.hstack([v, lam[:, None]]))
        for f, name in enumerate(("alpha", "beta", "gamma", "radius")):
            out[f, :, i] = getattr(res, name).reshape(m, 3).max(axis=1)
        out[4, :, i] = res.certified.reshape(m, 3).all(axis=1)
    return out


def tuple_certificates(fields: np.ndarray) -> PointCertificates:
    """The closed-form certificates of tuples from their bodies' :func:`principal_axes_fields` (5, m, n):
    certified when every body is, the largest α, β, γ and radius over the bodies."""
    good = fields[4].all(axis=1) if fields.shape[2] else np.zeros(fields.shape[1], dtype=bool)
    top = fields[:4].max(axis=2, initial=-np.inf)
    finite = [np.where(np.isfinite(t), t, np.nan) for t in top[:3]]
    return PointCertificates(np.where(good, "closed-form", "none").astype(object), *finite,
                             np.where(good, top[3], np.nan), good.copy())


def principal_axes_certificates(K: np.ndarray, rotations: np.ndarray) -> PointCertificates:
    """The closed-form certificate of attitude tuples R (m, n, 3, 3) that put the principal axes of
    the symmetric K_i (n, 3, 3) along the orbit axes (single-body and fictitious bodies): every row of
    every R_i (an orbit axis in body axes) with λ = vᵀK̂v is α-tested as a zero of the eigen-system of
    K_i (:func:`eigen_forms`), an isolated zero when the eigenvalue is simple.  The tuple is certified
    when all its 3n axes are; its α, β, γ and radius are the largest over them, in the coordinates
    (v, λ) — the radius bounds the distance of every entry of R from the exact eigenvectors."""
    R = np.asarray(rotations, dtype=float)
    if len(R) == 0:
        return PointCertificates.none(0)
    return tuple_certificates(principal_axes_fields(K, R))


def proof_of(complete: bool, certified_distinct: int, solutions: int) -> str:
    """What a solve (a homotopy's or an exact one) proves: "proven" when it is complete and its
    ``solutions`` (the finite regular endpoints, the tuples of an exact branch) are that many certified,
    pairwise distinct solutions; "accounted" when complete (by path accounting) only; "none" when not
    complete.

    >>> [proof_of(*args) for args in ((True, 16, 16), (True, 15, 16), (False, 16, 16))]
    ['proven', 'accounted', 'none']
    """
    if not complete:
        return "none"
    return "proven" if certified_distinct == solutions else "accounted"


@dataclass(frozen=True, eq=False)
class PointCertificates:
    """The ``certificate`` fields (docs/schema.md) of m attitude tuples, as arrays: ``method`` one of
    METHODS, ``alpha``, ``beta``, ``gamma``, ``radius`` (nan: null), ``real`` (True: proven)."""

    method: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    radius: np.ndarray
    real: np.ndarray

    @classmethod
    def none(cls, m: int) -> PointCertificates:
        """m tuples without a certificate (method "none", real "numerical")."""
        nan = np.full(m, np.nan)
        return cls(np.full(m, "none", dtype=object), nan, nan.copy(), nan.copy(), nan.copy(),
                   np.zeros(m, dtype=bool))

    @classmethod
    def of_alpha(cls, res: AlphaResult | None, method: str = "alpha-theory", count: int = 0
                 ) -> PointCertificates:
        """From an α-test: certified points get ``method``, the others "none" (their α, β, γ kept
        where finite, the radius null); ``count`` points without a certificate when ``res`` is None (a
        solve that computed none)."""
        if res is None:
            return cls.none(count)
        fin = lambda v: np.where(np.isfinite(v), v, np.nan)  # noqa: E731
        return cls(np.where(res.certified, method, "none").astype(object), fin(res.alpha), fin(res.beta),
                   fin(res.gamma), np.where(res.certified, res.radius, np.nan), res.real.copy())

    @classmethod
    def concat(cls, parts: list[PointCertificates]) -> PointCertificates:
        if not parts:
            return cls.none(0)
        return cls(*(np.concatenate([getattr(p, f) for p in parts])
                     for f in ("method", "alpha", "beta", "gamma", "radius", "real")))

    def __len__(self) -> int:
        return len(self.method)

    def take(self, idx) -> PointCertificates:
        return PointCertificates(self.method[idx], self.alpha[idx], self.beta[idx], self.gamma[idx],
                                 self.radius[idx], self.real[idx])

    @property
    def certified(self) -> np.ndarray:
        return self.method != "none"

    def radius_or_inf(self) -> np.ndarray:
        """The radii, inf where not certified (what :func:`distinct_count` takes)."""
        return np.where(self.certified & np.isfinite(self.radius), self.radius, np.inf)

    def record(self, k: int) -> dict:
        """The JSON object of tuple k (non-finite numbers as None)."""
        num = lambda v: float(v) if np.isfinite(v) else None  # noqa: E731
        return {"method": str(self.method[k]), "alpha": num(self.alpha[k]), "beta": num(self.beta[k]),
                "gamma": num(self.gamma[k]), "radius": num(self.radius[k]),
                "real": "proven" if self.real[k] else "numerical"}
