"""Planar equilibria (3.3–3.6): all CMs and joint points in one orbit-frame plane.

Branch machinery: each body needs a principal axis n_i perpendicular to the plane through its CM and
joint points; n_i is laid along the plane's normal x_p and the body turns about x_p by its angle φ_i.
With (c_i, s_i) = (cos φ_i, sin φ_i), the in-plane reference axis d_i of body i goes to
c_i x_a + s_i x_b (x_a, x_b the in-plane orbit axes) and the remaining components of (2.3-1) are

    f_i = n_i · [ Σ_k w_k Θ̃_k(i) Σ_j A_ij Θ_k(j) ] = Σ_j u_iᵀ M_ij u_j = 0,   u_i = (c_i, s_i),

with w_2 = 1, w_3 = −3 over the orbit axes x_k other than x_p (derived from (2.3-1), not copied from
(3.3-1)/(3.5-1)).  Together with c_i² + s_i² = 1 these are 2n quadrics (Bézout number 4ⁿ).

Special class (3.3-2..4): when every body's points lie on a principal axis d_i and the plane is x1x2 or
x1x3, f_i factors as c_i [(K_dd − K_tt)(i) s_i + Σ_j A_ij,dd s_j] = 0 (s_i the component of d_i along
x2 resp. x3): 2ⁿ linear systems, solved exactly here.  All other branches go to the homotopy solver.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from nbody_eq.equilibria import FamilyResult
from nbody_eq.equilibria.budget import (
    MAX_BRANCHES,
    MAX_HOMOTOPY_BODIES,
    MAX_HOMOTOPY_PATHS,
    MAX_SPECIAL_BODIES,
    MAX_SPECIAL_SUBSETS,
    Budget,
)
from nbody_eq.equilibria.residual import relative_residual
from nbody_eq.homotopy.alpha import PointCertificates, distinct_count, proof_of
from nbody_eq.intervals import Ball, solve_enclosure
from nbody_eq.intervals import concatenate as ball_concatenate
from nbody_eq.intervals import sqrt as ball_sqrt
from nbody_eq.model import System
from nbody_eq.model.inertia import (
    eigenspaces,
    eigenvector_tol,
    is_principal_axis,
)
from nbody_eq.tolerances import (
    CONSISTENCY_TOL,
    DIRECTION_TOL,
    LABEL_TOL,
    NULL_COMPONENT_TOL,
    RANK_TOL,
    SINE_TOL,
    SINGULAR_RCOND,
    SPAN_TOL,
    SPINNER_TOL,
    TINY,
)

AXIS_NAMES = ("x1", "x2", "x3")
# family -> (normal axis p, in-plane axis a, in-plane axis b); (a, b) is (x1, x_weighted) for the
# special class: the weighted axis is x2 for x1x2 and x3 for x1x3.
PLANES = {"planar-x1x2": (2, 0, 1), "planar-x1x3": (1, 0, 2), "planar-x2x3": (0, 1, 2)}
WEIGHTS = np.array([0.0, 1.0, -3.0])  # w_k of the orbit axes in U/ω0² = ½ Σ_k w_k (−x_kᵀ 𝒥 x_k)


class LimitExceeded(ValueError):
    """A count, taken before anything is built, exceeds a limit (the message says which)."""


@dataclass(frozen=True)
class BodyPlacement:
    """One admissible way to lay a body in the plane: its axis along +x_p and its in-plane reference."""

    normal: np.ndarray  # n, body axes, unit
    reference: np.ndarray  # d, body axes, unit, perpendicular to n
    label: str  # e.g. "+e3"
    special: bool  # d is a principal axis carrying all the body's points (or the body has none)
    spinner: bool = False  # points all at the CM and equal in-plane moments: its angle is a symmetry


@dataclass(frozen=True)
class Branch:
    family: str
    placements: tuple[BodyPlacement, ...]

    @property
    def special(self) -> bool:
        return self.family != "planar-x2x3" and all(p.special for p in self.placements)

    def triads(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per body, in body axes: the in-plane reference d, t = n × d, and the normal n.

        Returns
        -------
        tuple of numpy.ndarray
            d, t, n, each (n, 3).
        """
        d = np.array([pl.reference for pl in self.placements])
        nn = np.array([pl.normal for pl in self.placements])
        return d, np.cross(nn, d), nn

    def label(self, system: System) -> str:
        """The branch's label: every body's placement.

        Parameters
        ----------
        system : System
            The system.

        Returns
        -------
        str
            ``name:placement`` per body.
        """
        return " ".join(f"{b.name}:{p.label}" for b, p in zip(system.bodies, self.placements, strict=True))


# ----------------------------------------------------------------------------------------- branches
def axis_label(v: np.ndarray) -> str:
    """'+e3' for a body axis, else the components.

    Parameters
    ----------
    v : numpy.ndarray
        A unit vector (3,), body axes.

    Returns
    -------
    str
        The label.
    """
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) < LABEL_TOL:
        return f"{'-' if v[k] < 0 else '+'}e{k + 1}"
    return "(" + ",".join(f"{x:+.4f}" for x in v) + ")"


def point_span(points: np.ndarray, length: float) -> tuple[int, np.ndarray]:
    """Rank of the body's joint points and a basis whose first ``rank`` rows span them.

    Parameters
    ----------
    points : numpy.ndarray
        Joint points (k, 3), from the CM.
    length : float
        The length scale: singular values <= SPAN_TOL · ``length`` count as zero.

    Returns
    -------
    tuple
        (rank, right singular vectors (3, 3)).
    """
    rank, basis, _ = point_span_detail(points, length)
    return rank, basis


def point_span_detail(points: np.ndarray, length: float) -> tuple[int, np.ndarray, float]:
    """As :func:`point_span`, and how far the points are from the line or plane they are taken to lie in.

    Parameters
    ----------
    points : numpy.ndarray
        Joint points (k, 3), from the CM.
    length : float
        The length scale.

    Returns
    -------
    tuple
        (rank, right singular vectors, largest singular value treated as zero relative to ``length``).
    """
    pts = np.asarray(points, float).reshape(-1, 3)
    if len(pts) == 0:
        return 0, np.eye(3), 0.0
    _, sv, vt = np.linalg.svd(pts)
    sv = np.concatenate([sv, np.zeros(3 - len(sv))])
    full = vt
    rank = int(np.sum(sv > SPAN_TOL * length))
    if len(vt) < 3:  # complete the basis
        q, _ = np.linalg.qr(np.vstack([vt, np.eye(3)]).T)
        full = q.T[:3]
    dropped = float(np.max(sv[rank:], initial=0.0)) / length if length > 0 else 0.0
    return rank, full, dropped


def principal_directions_perpendicular_to(inertia: np.ndarray, d: np.ndarray) -> list[np.ndarray]:
    """Principal directions of ``inertia`` perpendicular to ``d`` — one representative per direction,
    chosen inside degenerate eigenspaces.

    Parameters
    ----------
    inertia : numpy.ndarray
        (3, 3).
    d : numpy.ndarray
        A unit vector (3,).

    Returns
    -------
    list of numpy.ndarray
        Unit vectors.
    """
    out = []
    tol = eigenvector_tol(inertia)
    for space in eigenspaces(inertia):  # v = Q y with dᵀ Q y = 0
        row = (d @ space)[None, :]
        _, sv, vt = np.linalg.svd(row)
        rank = int(sv[0] > tol)
        for y in vt[rank:]:
            v = space @ y
            out.append(v / np.linalg.norm(v))
    return out


def body_placements(system: System, i: int, family: str) -> tuple[list[BodyPlacement], str | None]:
    """Admissible placements of body i for this plane.

    Parameters
    ----------
    system : System
        The system.
    i : int
        The body.
    family : str
        planar-x1x2, planar-x1x3 or planar-x2x3.

    Returns
    -------
    tuple
        The placements, and None or the reason there are none.
    """
    body = system.bodies[i]
    inertia = body.inertia
    points = system.points_of[i][1:]
    rank, basis = point_span(points, system.length_scale)
    p = PLANES[family][0]
    candidates: list[tuple[np.ndarray, np.ndarray, bool]] = []  # (normal, reference, special)
    if rank == 3:
        return [], f"body {body.name}'s joint points and CM do not lie in one plane"
    if rank == 2:
        n = basis[2]
        if not is_principal_axis(inertia, n):
            return [], (f"body {body.name}'s joint points and CM are not in a plane perpendicular to a "
                        "principal axis")
        d = principal_directions_perpendicular_to(inertia, n)[0]
        candidates = [(n, d, False), (-n, d, False)]
    elif rank == 1:
        d = basis[0]
        special = is_principal_axis(inertia, d)
        for n in principal_directions_perpendicular_to(inertia, d):
            candidates += [(n, d, special), (-n, d, special)]
        if not candidates:
            return [], f"body {body.name}'s joint line has no principal axis perpendicular to it"
    else:  # all points at the CM: any principal axis may be the normal; inside a degenerate
        # eigenspace every choice is equivalent (turning within it fixes the points), so one per space
        for space in eigenspaces(inertia):
            n = space[:, 0]
            d = principal_directions_perpendicular_to(inertia, n)[0]
            candidates += [(n, d, True), (-n, d, True)]
    if body.normal is not None:  # the user's choice: this axis along +x_p (a principal axis, checked)
        n = body.normal
        if rank == 2:
            admissible = np.linalg.norm(np.cross(n, basis[2])) <= DIRECTION_TOL
        else:
            admissible = rank == 0 or abs(n @ basis[0]) <= DIRECTION_TOL
        if not admissible:
            return [], (f"body {body.name}'s normal {axis_label(n)} is not perpendicular to the plane of "
                        f"its joint points, so it cannot lie along {AXIS_NAMES[p]}")
        d = basis[0] if rank == 1 else principal_directions_perpendicular_to(inertia, n)[0]
        candidates = [(n, d, rank == 0 or (rank == 1 and is_principal_axis(inertia, d)))]
    # For a placement whose points lie on its principal line d (special), turning the normal over
    # (n -> -n) is the half-turn about d: it fixes the body's points and inertia, so the tuples are
    # dynamically equivalent (docs/physics.md §3) - keep one sign.  Otherwise both signs are distinct
    # branches.
    kept, seen = [], []
    for n, d, special in candidates:
        if special and any(np.allclose(n, -m) for m in seen):
            continue
        seen.append(n)
        kept.append((n, d, special))

    def spinner(n: np.ndarray, d: np.ndarray) -> bool:
        t = np.cross(n, d)
        return rank == 0 and abs(d @ inertia @ d - t @ inertia @ t) <= SPINNER_TOL * np.max(np.abs(inertia))

    return [BodyPlacement(n, d, axis_label(n), s, spinner(n, d)) for n, d, s in kept], None


def placements_per_body(system: System, family: str) -> tuple[list[list[BodyPlacement]], list[str]]:
    """Every body's admissible placements.

    Parameters
    ----------
    system : System
        The system.
    family : str
        The planar family.

    Returns
    -------
    tuple
        Per body its placements, and the reasons this family is impossible (empty when it is possible).
    """
    per_body, reasons = [], []
    for i in range(system.n):
        placements, reason = body_placements(system, i, family)
        if reason:
            reasons.append(f"{family} impossible: {reason}")
        per_body.append(placements)
    return per_body, reasons


def branch_count(per_body: list[list[BodyPlacement]]) -> int:
    """Number of branches: the product of the per-body placement counts (exact integer).

    Parameters
    ----------
    per_body : list of list of BodyPlacement
        Every body's placements.

    Returns
    -------
    int
        The count.
    """
    return math.prod(len(p) for p in per_body)


def branches(system: System, family: str, limit: int = MAX_BRANCHES) -> tuple[list[Branch], list[str]]:
    """Every combination of the bodies' placements.

    Parameters
    ----------
    system : System
        The system.
    family : str
        The planar family.
    limit : int
        The most branches built (default MAX_BRANCHES): counted first, more raises LimitExceeded before
        any is built.

    Returns
    -------
    tuple
        The branches, and the reasons this family is impossible.
    """
    per_body, reasons = placements_per_body(system, family)
    if reasons:
        return [], reasons
    count = branch_count(per_body)
    if count > limit:
        raise LimitExceeded(f"{family}: not enumerated: {count} branches exceed the limit of {limit}; "
                            "give some bodies a `normal` to restrict them")
    return [Branch(family, combo) for combo in itertools.product(*per_body)], []


# ----------------------------------------------------------------------------------------- attitudes
def attitudes(branch: Branch, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Attitudes of a branch for (c_i, s_i): d_i -> c x_a + s x_b, n_i -> x_p.

    R = [Rd Rt Rn][d t n]ᵀ with Rd = c x_a + s x_b, Rt = x_p × Rd, Rn = x_p is linear in (c, s):
    R = c C_i + s S_i + N_i with constant matrices per body.

    Parameters
    ----------
    branch : Branch
        The branch.
    c, s : numpy.ndarray
        Cosines and sines (m, n).

    Returns
    -------
    numpy.ndarray
        (m, n, 3, 3).
    """
    p, a, b = PLANES[branch.family]
    E = np.eye(3)
    d, t, nn = branch.triads()
    C = E[a][None, :, None] * d[:, None, :] + np.cross(E[p], E[a])[None, :, None] * t[:, None, :]
    S = E[b][None, :, None] * d[:, None, :] + np.cross(E[p], E[b])[None, :, None] * t[:, None, :]
    N = E[p][None, :, None] * nn[:, None, :]
    R = c[..., None, None] * C
    R += s[..., None, None] * S
    R += N
    return R


def polynomial_system(system: System, branch: Branch) -> np.ndarray:
    """The branch's torque equations f_i(x) = xᵀ P_i x with x = (c_1, s_1, …, c_n, s_n).

    Parameters
    ----------
    system : System
        The (canonical) system.
    branch : Branch
        One combination of the bodies' placements.

    Returns
    -------
    numpy.ndarray
        P (n, 2n, 2n), symmetric.
    """
    p, a, b = PLANES[branch.family]
    n = system.n
    E = np.eye(3)
    d, t, nn = branch.triads()
    # Θ_k(j) = R_jᵀ x_k = d (u·x_k) + t ((x_p × u)·x_k) + n δ_pk, linear in (c_j, s_j) for k != p
    G = np.zeros((n, 3, 3, 2))  # (body, orbit axis k, body component, c|s)
    for col, axis in enumerate((a, b)):
        along = E[axis]
        across = np.cross(E[p], along)
        G[:, :, :, col] = (np.einsum("k,jx->jkx", along, d) + np.einsum("k,jx->jkx", across, t))
    G[:, p] = 0.0
    AG = np.einsum("ijxy,jkyb->ijkxb", system.A_blocks, G)  # A_ij G_jk
    cross = np.cross(G[:, None, :, :, :, None], AG[:, :, :, :, None, :], axis=3)  # (i,j,k,3,α,β)
    M = np.einsum("k,ix,ijkxab->ijab", WEIGHTS, nn, cross)
    P = np.zeros((n, 2 * n, 2 * n))
    for i in range(n):
        for j in range(n):
            P[i, 2 * i:2 * i + 2, 2 * j:2 * j + 2] += M[i, j]
    return 0.5 * (P + P.transpose(0, 2, 1))


def equilibrate(P: np.ndarray) -> np.ndarray:
    """The same polynomial system with each torque equation f_i scaled by a power of two so that its largest
    coefficient is in [0.5, 1) (exact: no rounding).  The circle equations have coefficients 1, so every
    row of the Jacobian is O(1) and the solvers' rcond tests are relative.

    Parameters
    ----------
    P : numpy.ndarray
        (n, 2n, 2n).

    Returns
    -------
    numpy.ndarray
        The scaled P; the solution set is unchanged, an identically zero equation left as it is.
    """
    P = np.array(P, dtype=float)
    peak = np.abs(P).max(axis=(1, 2), initial=0.0)
    ok = np.isfinite(peak) & (peak > 0)
    exponent = np.zeros(len(P))
    exponent[ok] = -np.floor(np.log2(peak[ok])) - 1.0
    return P * np.exp2(exponent)[:, None, None]


def affine_jacobian_rcond(P: np.ndarray, x: np.ndarray) -> np.ndarray:
    """σ_min/σ_max of the Jacobian of (xᵀP_i x, c_i² + s_i² − 1): the quantity the homotopy solver tests
    against its ``rcond_tol`` (SINGULAR_RCOND), computed the same way.

    Parameters
    ----------
    P : numpy.ndarray
        (n, 2n, 2n).
    x : numpy.ndarray
        Points (m, 2n).

    Returns
    -------
    numpy.ndarray
        (m,).
    """
    x = np.atleast_2d(x)
    n = P.shape[0]
    if len(x) == 0:
        return np.zeros(0)
    if n == 0:  # nothing to solve (every body a spinner): the one point is regular
        return np.ones(len(x))
    J = np.zeros((len(x), 2 * n, 2 * n))
    J[:, :n, :] = 2.0 * np.einsum("iab,kb->kia", P, x)
    idx = np.arange(n)
    J[:, n + idx, 2 * idx] = 2.0 * x[:, 0::2]
    J[:, n + idx, 2 * idx + 1] = 2.0 * x[:, 1::2]
    out = np.empty(len(x))
    for k in range(0, len(x), 4096):
        sv = np.linalg.svd(J[k:k + 4096], compute_uv=False)
        out[k:k + 4096] = sv[:, -1] / np.maximum(sv[:, 0], TINY)
    return out


# ----------------------------------------------------------------------------------------- special
def special_matrix(system: System, branch: Branch) -> np.ndarray:
    """H of the factored equations (3.3-3): H_ii = (K_dd − K_tt)(i), H_ij = A_ij,dd = M b_ij b_ji.

    Parameters
    ----------
    system : System
        The (canonical) system.
    branch : Branch
        One combination of the bodies' placements.

    Returns
    -------
    numpy.ndarray
        H (n, n).
    """
    d, t, _ = branch.triads()
    H = np.einsum("ix,ijxy,jy->ij", d, system.A_blocks, d)
    K = system.augmented_inertia
    H[np.diag_indices(system.n)] = (np.einsum("ix,ixy,iy->i", d, K, d) - np.einsum("ix,ixy,iy->i", t, K, t))
    return H


def sign_patterns(k: int) -> np.ndarray:
    """Every pattern of k signs, built by bit arithmetic.

    Parameters
    ----------
    k : int
        Number of signs, k <= 24.

    Returns
    -------
    numpy.ndarray
        (2^k, k), all +1 first.
    """
    if k > 24:
        raise LimitExceeded(f"{2 ** k} sign patterns of {k} signs: more than the limit of 2^24")
    bits = (np.arange(2**k, dtype=np.int64)[:, None] >> np.arange(k - 1, -1, -1)) & 1
    return (1.0 - 2.0 * bits).astype(float).reshape(2**k, k)


@dataclass
class SpecialRoots:
    """The real solutions of c_i [H s]_i = 0, c_i² + s_i² = 1 before they are expanded by the signs of
    their cosines: per subset F of bodies with cos φ_i != 0, the sine rows (k, n).  Each row stands for
    2^|F| tuples."""

    n: int
    free: list[np.ndarray] = field(default_factory=list)  # F masks
    sines: list[np.ndarray] = field(default_factory=list)  # (k, n) rows per F
    continua: list[dict] = field(default_factory=list)  # rank-deficient subsets (raw)
    enclosures: list[Ball] = field(default_factory=list)  # (k, n) per F: Balls holding the exact sines

    def count(self) -> int:
        """Tuples the rows expand to.

        Returns
        -------
        int
            Exact integer.
        """
        return sum(len(s) * 2 ** int(F.sum()) for F, s in zip(self.free, self.sines, strict=True))

    def rows(self) -> tuple[np.ndarray, np.ndarray]:
        """All rows with every cosine positive, and which bodies are free in each.

        Returns
        -------
        tuple of numpy.ndarray
            (c, s) each (k, n), and the F mask of each row (k, n).
        """
        if not self.sines:
            return np.zeros((0, self.n)), np.zeros((0, self.n)), np.zeros((0, self.n), dtype=bool)
        S = np.vstack(self.sines)
        F = np.vstack([np.repeat(f[None], len(s), axis=0)
                       for f, s in zip(self.free, self.sines, strict=True)])
        C = np.where(F, np.sqrt(np.clip(1.0 - S**2, 0.0, None)), 0.0)
        return C, S, F

    def expansion(self, keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """The row (index into :meth:`rows`) and the cosine signs (m, n) of every tuple the kept rows
        expand to, in the order of :meth:`expand`."""
        _, _, F = self.rows()
        idx = np.arange(len(F)) if keep is None else np.nonzero(keep)[0]
        rows_out, signs_out = [], []
        for mask in np.unique(F[idx], axis=0) if len(idx) else []:
            rows = idx[np.all(F[idx] == mask, axis=1)]
            nf = int(mask.sum())
            signs = np.ones((2**nf, self.n))
            signs[:, mask] = sign_patterns(nf)
            rows_out.append(np.repeat(rows, 2**nf))
            signs_out.append(np.tile(signs, (len(rows), 1)))
        if not rows_out:
            return np.zeros(0, dtype=np.int64), np.zeros((0, self.n))
        return np.concatenate(rows_out), np.vstack(signs_out)

    def expand(self, keep: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(c, s) of shape (m, n): every kept row with every sign of its cosines."""
        C0, S0, _ = self.rows()
        if self.n == 0:  # no live body: each row is the one configuration
            k = len(C0) if keep is None else int(np.sum(keep))
            return np.zeros((k, 0)), np.zeros((k, 0))
        rows, signs = self.expansion(keep)
        return C0[rows] * signs, S0[rows]

    def certificates(self, keep: np.ndarray | None = None) -> PointCertificates:
        """The closed-form certificate of every tuple of :meth:`expand` (docs/physics.md): the exact
        solution of its linear system H_FF s_F = −H_FZ σ (H_FF proven nonsingular, so that solution is
        unique) lies in a Ball of the computed sines, its cosines ±√(1 − s²) in the image Ball; the
        radius is the largest distance from the reported (c, s) to those Balls (∞-norm), and the
        solution is proven real where 1 − s² > 0 holds on the whole Ball (c = 0 exactly on Z)."""
        C0, S0, free = self.rows()
        if self.n == 0 or not len(C0):  # no live body (every one a spinner): nothing isolated to prove
            return PointCertificates.none(len(C0) if keep is None else int(np.sum(keep)))
        enc = ball_concatenate(self.enclosures)
        cos_enc = ball_sqrt(1.0 - enc.sqr())
        inside = np.all(~free | ((1.0 - enc.sqr()).lo > 0.0), axis=1)
        dist = np.maximum((enc - S0).mag.max(axis=1),
                          np.where(free, (cos_enc - C0).mag, 0.0).max(axis=1))
        beta = (enc - S0).mag.max(axis=1)
        rows, _ = self.expansion(keep)
        ok = np.isfinite(dist[rows])
        nan = np.full(len(rows), np.nan)
        return PointCertificates(np.where(ok, "closed-form", "none").astype(object), nan, np.where(
            ok, beta[rows], np.nan), nan.copy(), np.where(ok, dist[rows], np.nan), ok & inside[rows])


def special_class_roots(H: np.ndarray) -> SpecialRoots:
    """Solve the 2ⁿ linear systems of (3.3-2..4) — for every subset Z of bodies with cos φ_i = 0
    (sin φ_i = ±1, every sign pattern) the others' sines from H_FF s_F = −H_FZ σ — keeping the real
    solutions (|s| <= 1) with interior free sines (|s| = 1 belongs to a larger Z).  Nothing is expanded
    by cosine signs: :meth:`SpecialRoots.count` gives the number of tuples first.

    Parameters
    ----------
    H : numpy.ndarray
        (n, n) (:func:`special_matrix`).

    Returns
    -------
    SpecialRoots
        The roots and the rank-deficient subsets.
    """
    n = H.shape[0]
    if n > 24:
        raise LimitExceeded(f"special class of {n} bodies: 3^{n} linear solves exceed any limit")
    scale = np.max(np.abs(H)) if H.size else 0.0
    out = SpecialRoots(n)
    Hb = Ball(H)
    for zmask in itertools.product((False, True), repeat=n):
        Z = np.array(zmask, dtype=bool)
        F = ~Z
        nz, nf = int(Z.sum()), int(F.sum())
        sigma = sign_patterns(nz)
        s = np.zeros((len(sigma), n))
        s[:, Z] = sigma
        if nf:
            HFF = H[np.ix_(F, F)]
            rhs = -(H[np.ix_(F, Z)] @ sigma.T)  # (nf, 2^nz)
            sv = np.linalg.svd(HFF, compute_uv=False)
            if sv[-1] <= RANK_TOL * max(scale, sv[0]):
                out.continua.append({"free_mask": F.copy(), "fixed_mask": Z.copy(), "H": H, "sigma": sigma})
                continue
            s[:, F] = np.linalg.solve(HFF, rhs).T
        enc = Ball(s)  # the exact solutions of the linear systems (σ on Z exactly)
        if nf:
            rhs_ball = -(Hb[np.ix_(F, Z)] @ Ball(sigma.T)).T  # (2^nz, nf), rounded outward
            sol = solve_enclosure(Hb[np.ix_(F, F)], rhs_ball)
            mid, rad = enc.mid.copy(), enc.rad.copy()
            mid[:, F], rad[:, F] = sol.mid, sol.rad
            enc = Ball(mid, rad)
        real = np.all(np.abs(s[:, F]) <= 1.0 + SINE_TOL, axis=1)
        s, enc = np.clip(s[real], -1.0, 1.0), enc[real]
        interior = np.all(np.abs(s[:, F]) < 1.0 - SINE_TOL, axis=1)
        s, enc = s[interior], enc[interior]
        if len(s):
            out.free.append(F.copy())
            out.sines.append(s)
            out.enclosures.append(enc)
    return out


def special_class_sines(H: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """All real solutions of c_i [H s]_i = 0, c_i² + s_i² = 1 (3.3-2..4) by the 2ⁿ linear systems.  (No
    singular-Jacobian screening: that needs the polynomial system; :func:`planar_equilibria` applies it.)

    Parameters
    ----------
    H : numpy.ndarray
        (n, n) (:func:`special_matrix`).

    Returns
    -------
    tuple
        (c, s) of shape (m, n) — each isolated solution with every sign of its cosines — and the
        rank-deficient subsets (continua) as dicts.
    """
    roots = special_class_roots(H)
    c, s = roots.expand()
    return c, s, roots.continua


def describe_special_continuum(system: System, branch: Branch, raw: dict) -> list[dict]:
    """Turn a rank-deficient linear system into continua: free sines, their range, dependent ones.

    Parameters
    ----------
    system : System
        The (canonical) system.
    branch : Branch
        One combination of the bodies' placements.
    raw : dict
        A rank-deficient subset of :func:`special_class_sines`.

    Returns
    -------
    list of dict
        Continuum entries.
    """
    H, F, Z, sigma = raw["H"], raw["free_mask"], raw["fixed_mask"], raw["sigma"]
    names = [b.name for b in system.bodies]
    free_idx = np.nonzero(F)[0]
    HFF = H[np.ix_(F, F)]
    out = []
    u, sv, vt = np.linalg.svd(HFF)
    rank = int(np.sum(sv > RANK_TOL * max(np.max(np.abs(H)), sv[0])))
    null = vt[rank:].T  # (nf, k)
    for sig in sigma:
        rhs = -(H[np.ix_(F, Z)] @ sig)
        s0, *_ = np.linalg.lstsq(HFF, rhs, rcond=None)
        scale = sv[0] * np.linalg.norm(s0) + np.linalg.norm(rhs)
        if np.linalg.norm(HFF @ s0 - rhs) > CONSISTENCY_TOL * max(scale, TINY):
            continue  # inconsistent: no solution in this subset
        entry = {
            "family": branch.family, "branch": branch.label(system), "kind": "special-class linear family",
            "dimension": int(null.shape[1]),
            "fixed": {names[k]: ("+90" if sv_ > 0 else "-90") + " deg (cos = 0)"
                      for k, sv_ in zip(np.nonzero(Z)[0], sig, strict=True)},
            "sines": {"particular": {names[k]: float(v) for k, v in zip(free_idx, s0, strict=True)},
                      "directions": [{names[k]: float(v) for k, v in zip(free_idx, col, strict=True)}
                                     for col in null.T]},
        }
        if null.shape[1] == 1:
            col = null[:, 0]
            lead = int(np.argmax(np.abs(col)))
            # s_F = s0 + τ col; parametrise by the sine of the body with the largest component
            lo, hi = -np.inf, np.inf
            for v0, dv in zip(s0, col, strict=True):
                if abs(dv) > NULL_COMPONENT_TOL:
                    a, b = sorted(((-1 - v0) / dv, (1 - v0) / dv))
                    lo, hi = max(lo, a), min(hi, b)
                elif abs(v0) > 1:
                    lo, hi = 1.0, -1.0
            if lo > hi:
                continue
            free_name = names[free_idx[lead]]
            span = sorted((s0[lead] + lo * col[lead], s0[lead] + hi * col[lead]))
            entry["free"] = [free_name]
            entry["range"] = {f"sin_phi[{free_name}]": span,
                              "phi_deg": [float(np.degrees(np.arcsin(span[0]))),
                                          float(np.degrees(np.arcsin(span[1])))]}
            entry["dependent"] = {names[k]: {"sin_phi": f"{s0[m] - s0[lead] * col[m] / col[lead]:+.9g} "
                                                        f"{col[m] / col[lead]:+.9g} * sin_phi[{free_name}]"}
                                  for m, k in enumerate(free_idx) if m != lead}
            entry["description"] = (
                f"{branch.family} {branch.label(system)}: one-parameter family, sin φ[{free_name}] in "
                f"[{span[0]:.6g}, {span[1]:.6g}], every cosine of either sign")
            taus = np.array([lo, 0.5 * (lo + hi), hi])
            S = np.tile(np.zeros(system.n), (3, 1))
            S[:, Z] = sig
            S[:, F] = np.clip(s0[None, :] + taus[:, None] * col[None, :], -1.0, 1.0)
            C = np.sqrt(1.0 - S**2)
            C[:, Z] = 0.0
            R = attitudes(branch, C, S)
            entry["samples"] = [r.tolist() for r in R]
            entry["max_residual"] = float(np.max(relative_residual(system, R)))
        else:
            entry["free"] = [names[k] for k in free_idx[: null.shape[1]]]
            entry["description"] = (f"{branch.family} {branch.label(system)}: {null.shape[1]}-parameter "
                                    "family of sines (affine set: particular + span of directions)")
        out.append(entry)
    return out


def singular_point_entry(system: System, branch: Branch, x: np.ndarray, how: str) -> dict:
    """A continuum entry for a singular real solution of a branch's system.

    Parameters
    ----------
    system : System
        The (canonical) system.
    branch : Branch
        One combination of the bodies' placements.
    x : numpy.ndarray
        The solution (c_1, s_1, ...).
    how : str
        How it was found.

    Returns
    -------
    dict
        The entry.
    """
    return {"family": branch.family, "branch": branch.label(system), "kind": "singular endpoint",
            "point": {"c": x[0::2].tolist(), "s": x[1::2].tolist()},
            "description": f"{branch.family} {branch.label(system)}: singular real solution ({how}; "
                           "positive-dimensional solution set or multiple root through this point)"}


# ----------------------------------------------------------------------------------------- driver
def _empty(family: str, n: int, diagnostic: str) -> FamilyResult:
    return FamilyResult.empty(family, n, complete=False, diagnostics=[diagnostic], summary=[
        {"family": family, "branch": "-", "tuples": 0, "method": "not enumerated (size limit)",
         "complete": False}])


def planar_equilibria(system: System, family: str, *, seed: int = 0, budget: Budget | None = None,
                      progress: Callable[[str], None] | None = None) -> FamilyResult:
    """Every equilibrium of one planar family, over every branch.

    Works on the canonical system (nondimensionalised, near-special geometry made exact; the attitudes
    are the same).  Every count — branches, special-class tuples, homotopy paths — is taken before
    anything is built and checked against the limits (:mod:`nbody_eq.equilibria.budget`); over a limit,
    the family is reported incomplete with a diagnostic.

    Parameters
    ----------
    system : System
        The system.
    family : str
        planar-x1x2, planar-x1x3 or planar-x2x3.
    seed : int
        Seed of the homotopy solver.
    budget : Budget, optional
        The attitude tuples the family may build.
    progress : callable, optional
        Receives short messages about long work.

    Returns
    -------
    FamilyResult
        The family's tuples, branch summaries, continua, diagnostics and notes.
    """
    system = system.canonical
    budget = budget if budget is not None else Budget.for_system(system.n)
    per_body, reasons = placements_per_body(system, family)
    if reasons:
        return FamilyResult.empty(family, system.n, notes=reasons,
                                  summary=[{"family": family, "branch": "-", "tuples": 0,
                                            "method": "impossible: " + "; ".join(r.split(": ", 1)[1]
                                                                               for r in reasons),
                                            "complete": True}])
    count = branch_count(per_body)
    if count > MAX_BRANCHES:
        return _empty(family, system.n, f"{family}: not enumerated: {count} branches exceed the limit of "
                                        f"{MAX_BRANCHES}; give some bodies a `normal` to restrict them")
    branch_list = [Branch(family, combo) for combo in itertools.product(*per_body)]
    special = [b for b in branch_list if b.special]
    general = [b for b in branch_list if not b.special]

    def live_of(br: Branch) -> np.ndarray:
        return ~np.array([pl.spinner for pl in br.placements])

    too_big = [br for br in special if int(live_of(br).sum()) > MAX_SPECIAL_BODIES]
    if too_big:
        return _empty(family, system.n, f"{family}: not enumerated: {int(live_of(too_big[0]).sum())} bodies "
                                        f"exceed the limit of {MAX_SPECIAL_BODIES} for the special class "
                                        "(up to 4^n solutions per branch)")
    subsets = sum(2 ** int(live_of(br).sum()) for br in special)
    if subsets > MAX_SPECIAL_SUBSETS:
        return _empty(family, system.n, f"{family}: not enumerated: {len(special)} special-class branch(es) "
                                        f"need {subsets} linear systems, more than the limit of "
                                        f"{MAX_SPECIAL_SUBSETS}; give some bodies a `normal` to restrict "
                                        "the branches")
    paths = sum(4 ** int(live_of(br).sum()) // 2 for br in general
                if 0 < int(live_of(br).sum()) <= MAX_HOMOTOPY_BODIES)
    if paths > MAX_HOMOTOPY_PATHS:
        return _empty(family, system.n, f"{family}: not enumerated: {len(general)} general branch(es) need "
                                        f"{paths} homotopy paths, more than the limit of {MAX_HOMOTOPY_PATHS}"
                                        "; give some bodies a `normal` to restrict the branches")
    rotations, labels, continua, diagnostics, summary = [], [], [], [], []
    certificates: list[PointCertificates] = []
    notes = list(system.idealisation_notes)
    complete = True
    oversize = [br for br in general if int(live_of(br).sum()) > MAX_HOMOTOPY_BODIES]
    if oversize:  # one diagnostic for all of them, nothing solved
        k = max(int(live_of(br).sum()) for br in oversize)
        complete = False
        diagnostics.append(f"{family}: {len(oversize)} general branch(es) not enumerated: up to {k} bodies "
                           f"exceed the limit of {MAX_HOMOTOPY_BODIES} for the general solver "
                           f"(4^n/2 = {4 ** k // 2} paths per branch)")
        summary.append({"family": family, "branch": f"{len(oversize)} branch(es)", "tuples": 0,
                        "method": "not enumerated (size limit)", "complete": False})
        general = [br for br in general if int(live_of(br).sum()) <= MAX_HOMOTOPY_BODIES]
    skipped = 0  # branches left out once the budget is exhausted (one diagnostic for all of them)
    report = BranchProgress(family, len(special) + len(general), progress)
    for br in special:
        label = br.label(system)
        report.next(label)
        if budget.remaining == 0:
            skipped += 1
            complete = False
            continue
        # a spinner's angle changes nothing (a symmetry): fix it at 0 and solve for the others
        live = live_of(br)
        H = special_matrix(system, br)
        roots = special_class_roots(H[np.ix_(live, live)])
        raw_continua = roots.continua
        for raw in raw_continua:
            for key in ("free_mask", "fixed_mask"):
                full = np.zeros(system.n, dtype=bool)
                full[live] = raw[key]
                raw[key] = full
            raw["H"] = H
        for raw in raw_continua:
            continua += describe_special_continuum(system, br, raw)
        upper = roots.count()  # tuples before the singular-Jacobian screen: refuse early, cheaply
        if upper > budget.remaining:
            complete = False
            diagnostics.append(budget.refusal(f"{family} {label}", upper))
            summary.append({"family": family, "branch": label, "tuples": 0,
                            "method": "not enumerated (size limit)", "complete": False})
            continue
        # one rule with the homotopy: a root whose Jacobian is singular is not an isolated equilibrium
        # (the rcond does not depend on the signs of the cosines: test the rows before expanding)
        c0, s0, _ = roots.rows()
        P = equilibrate(_live_system(system, br, live))
        x0 = np.stack([c0, s0], axis=-1).reshape(len(c0), -1)
        singular = affine_jacobian_rcond(P, x0) <= SINGULAR_RCOND
        if singular.any():
            cs, ss = _expand_rows(roots, singular)
            cs, ss = _with_spinners_fixed(live, cs, ss)
            for x in np.stack([cs, ss], axis=-1).reshape(len(cs), -1):
                continua.append(singular_point_entry(system, br, x, "special class, singular Jacobian"))
        budget.admit(_expand_count(roots, ~singular))
        c, s = _expand_rows(roots, ~singular)
        cert = roots.certificates(~singular)
        distinct, _ = distinct_count(np.hstack([c, s]), cert.radius_or_inf())
        c, s = _with_spinners_fixed(live, c, s)
        R = attitudes(br, c, s)
        rotations.append(R)
        certificates.append(cert)
        labels += [label] * len(R)
        summary.append({"family": family, "branch": label, "tuples": len(R),
                        "method": "exact: 2^n linear systems (3.3-3)", "complete": True,
                        "continua": len(raw_continua) + int(singular.sum()),
                        "certified_distinct": distinct, "proof": proof_of(True, distinct, len(R))})
    if skipped:
        diagnostics.append(f"{family}: {skipped} more special-class branch(es) not enumerated: the limit "
                           f"of {budget.limit} attitude tuples ({budget.reason}) is used up")
    if general:
        R_gen, lab_gen, cont_gen, diag_gen, summ_gen, ok, cert_gen = _general_branches(system, general, seed,
                                                                                        budget, report)
        rotations += R_gen
        certificates += cert_gen
        labels += lab_gen
        continua += cont_gen
        diagnostics += diag_gen
        summary += summ_gen
        complete &= ok
    R_all = np.concatenate(rotations) if rotations else np.zeros((0, system.n, 3, 3))
    return FamilyResult(family, R_all, labels, continua, diagnostics, complete, summary, notes,
                        certificates=PointCertificates.concat(certificates))


def _live_system(system: System, br: Branch, live: np.ndarray) -> np.ndarray:
    """The branch's polynomial system restricted to the live (non-spinner) bodies."""
    variables = np.repeat(live, 2)
    return polynomial_system(system, br)[np.ix_(live, variables, variables)]


def _expand_rows(roots: SpecialRoots, keep: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return roots.expand(keep)


def _expand_count(roots: SpecialRoots, keep: np.ndarray) -> int:
    _, _, F = roots.rows()
    return int(np.sum(np.exp2(F[keep].sum(axis=1)))) if len(F) else 0


def _with_spinners_fixed(live: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full (c, s) arrays from those of the live bodies, the spinners at angle 0."""
    C = np.ones((len(c), len(live)))
    S = np.zeros((len(c), len(live)))
    C[:, live], S[:, live] = c, s
    return C, S


class BranchProgress:
    """Sparse progress of a family's branch loop: a line when a branch starts after ``every`` seconds of
    silence (and the homotopy's own path counts, prefixed with the branch, in between)."""

    def __init__(self, family: str, total: int, sink: Callable[[str], None] | None, every: float = 2.0):
        self.family, self.total, self.sink, self.every = family, total, sink, every
        self.done = 0
        self.last = time.monotonic()
        self.label = ""

    def next(self, label: str) -> None:
        """The next branch begins (a progress line at most every ``every`` seconds).

        Parameters
        ----------
        label : str
            The branch's label.
        """
        self.done += 1
        self.label = label
        now = time.monotonic()
        if self.sink and now - self.last >= self.every:
            self.sink(f"{self.family}: branch {self.done}/{self.total} ({label})")
            self.last = now

    def paths(self, message: str) -> None:
        """A message of the homotopy solver about the current branch.

        Parameters
        ----------
        message : str
            The solver's message.
        """
        if self.sink:
            self.sink(f"{self.family} {self.label}: {message}")
            self.last = time.monotonic()


def _general_branches(system: System, general: list[Branch], seed: int, budget: Budget,
                      report: BranchProgress):
    """Branches outside the special class: the homotopy solver, on the equilibrated system."""
    rotations, labels, continua, diagnostics, summary = [], [], [], [], []
    certificates: list[PointCertificates] = []
    complete = True
    skipped = 0
    for br in general:
        label = br.label(system)
        report.next(label)
        live = ~np.array([pl.spinner for pl in br.placements])
        if not live.any():  # every body a spinner: the one configuration, nothing to solve
            if not budget.admit(1):
                complete = False
                diagnostics.append(budget.refusal(f"{br.family} {label}", 1))
                continue
            R = attitudes(br, np.ones((1, system.n)), np.zeros((1, system.n)))
            rotations.append(R)
            certificates.append(PointCertificates.none(1))  # a continuum of equivalent attitudes
            labels.append(label)
            summary.append({"family": br.family, "branch": label, "tuples": 1,
                            "method": "exact (every body symmetric about the normal)", "complete": True,
                            "certified_distinct": 0, "proof": "accounted"})
            continue
        k = int(live.sum())
        if budget.remaining == 0:  # nothing could be kept: do not solve
            complete = False
            skipped += 1
            summary.append({"family": br.family, "branch": label, "tuples": 0,
                            "method": "not enumerated (size limit)", "complete": False})
            continue
        # imported only when there is work for it
        from nbody_eq.equilibria.planar_system import solve_planar_system

        P = equilibrate(_live_system(system, br, live))
        res = solve_planar_system(P, seed=seed, options={"rcond_tol": SINGULAR_RCOND},
                                  progress=report.paths if report.sink else None)
        cert = res.certificate
        sols = np.asarray(res.real_solutions).reshape(-1, 2 * k)
        if not budget.admit(len(sols)):
            complete = False
            diagnostics.append(budget.refusal(f"{br.family} {label}", len(sols)))
            summary.append({"family": br.family, "branch": label, "tuples": 0,
                            "method": "not kept (size limit)", "complete": False})
            continue
        sols = np.stack(_with_spinners_fixed(live, sols[:, 0::2], sols[:, 1::2]), axis=-1).reshape(
            len(sols), 2 * system.n)
        R = attitudes(br, sols[:, 0::2], sols[:, 1::2])
        rotations.append(R)
        certificates.append(PointCertificates.of_alpha(res.alpha, count=len(R)))
        labels += [label] * len(R)
        cert_dict = cert if isinstance(cert, dict) else dict(vars(cert))
        ok = bool(cert_dict.get("complete"))
        complete &= ok
        if not ok:
            diagnostics.append(f"{br.family} {label}: not certified complete: "
                               f"{cert_dict.get('reason', 'see certificate')}")
        singular = np.asarray(res.singular_real).reshape(-1, 2 * k)
        singular = np.stack(_with_spinners_fixed(live, singular[:, 0::2], singular[:, 1::2]),
                            axis=-1).reshape(len(singular), 2 * system.n)
        for x in singular:
            continua.append(singular_point_entry(system, br, x, "homotopy endpoint"))
        summary.append({"family": br.family, "branch": label, "tuples": len(R),
                        "method": "homotopy continuation", "complete": ok,
                        "certified_distinct": cert.certified_distinct, "proof": cert.proof,
                        "certificate": {k_: v for k_, v in cert_dict.items() if k_ != "reason"}})
    if skipped:
        diagnostics.append(f"{general[0].family}: {skipped} general branch(es) not solved: the limit of "
                           f"{budget.limit} attitude tuples ({budget.reason}) is used up")
    return rotations, labels, continua, diagnostics, summary, complete, certificates
