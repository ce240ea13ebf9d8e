"""Dynamical equivalence (docs/physics.md §3): two attitude tuples are the same equilibrium when every
body has the same inertia tensor and the same joint-point positions in orbit axes.

Tuple R' is equivalent to R exactly when R_i' = R_i Q_i with Q_i in the body's symmetry group
G_i = {Q in SO(3): Q I Q^T = I, Q c = c for each of its joint points c}.  The multiplicity of a class is
the product of the |G_i|, or "continuous" when some G_i is a continuous group (an axisymmetric body
with all its points on the axis, a sphere with its points on one line).


Merging: two tuples are put in one class only when their (dimensionless) features
agree to round-off (MERGE_FLOOR) or to within what the verifier's accuracy allows: MERGE_FACTOR times
the sum of their attitude accuracies (:func:`attitude_accuracy`).  A pair that close whose accuracy is
too poor to tell (RESOLUTION_TOL) is kept apart with a diagnostic; distinct tuples closer than NEAR_TOL
give a note.  See :mod:`nbody_eq.tolerances`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nbody_eq.graphs import connected_components
from nbody_eq.model import System, so3
from nbody_eq.model.inertia import eigenspaces
from nbody_eq.tolerances import (
    EPS,
    MERGE_FACTOR,
    MERGE_FLOOR,
    NEAR_TOL,
    RESOLUTION_TOL,
    SYMMETRY_POINT_TOL,
    SYMMETRY_RANK_TOL,
    TINY,
)

MATCH_TOL = NEAR_TOL  # default of :func:`cluster` (a plain distance threshold, for tests and tools)


def symmetry_order(inertia: np.ndarray, points: np.ndarray, length: float) -> int | None:
    """|G|, the order of a body's symmetry group: the rotations that keep its inertia and its set of points.

    Parameters
    ----------
    inertia : numpy.ndarray
        (3, 3), body axes.
    points : numpy.ndarray
        Its CM and joint points (rows, body axes, from the CM).
    length : float
        The system's length scale (the unit of SYMMETRY_POINT_TOL).

    Returns
    -------
    int or None
        |G|, or None when G is continuous.
    """
    tol = SYMMETRY_POINT_TOL * max(length, TINY)
    pts = np.asarray(points, float).reshape(-1, 3)
    off_origin = pts[np.linalg.norm(pts, axis=1) > tol]
    spaces = eigenspaces(inertia)

    def on_line(direction: np.ndarray) -> bool:
        return bool(np.all(np.linalg.norm(np.cross(off_origin, direction), axis=1) <= tol))

    if len(spaces) == 1:  # spherical inertia: rotations fixing every point
        if len(off_origin) == 0 or on_line(off_origin[0] / np.linalg.norm(off_origin[0])):
            return None
        return 1
    if len(spaces) == 2:  # axisymmetric: rotations about the axis, half-turns about perpendicular lines
        axis = next(s for s in spaces if s.shape[1] == 1)[:, 0]
        if on_line(axis):
            return None
        if len(off_origin) and abs(off_origin[0] @ axis) <= tol:
            d = off_origin[0] / np.linalg.norm(off_origin[0])
            return 2 if on_line(d) else 1
        return 1
    # triaxial: the identity and the half-turns about the principal axes
    order = 1
    for s in spaces:
        v = s[:, 0]
        half_turn = 2.0 * np.outer(v, v) - np.eye(3)
        if np.all(np.linalg.norm(off_origin @ half_turn.T - off_origin, axis=1) <= tol):
            order += 1
    return order


def multiplicity(system: System) -> int | str:
    """Number of attitude tuples per class of dynamical equivalence (the same for every class).

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    int or str
        The product of the bodies' |G|, or a word when some G is continuous.
    """
    total = 1
    for i, body in enumerate(system.bodies):
        order = symmetry_order(body.inertia, system.points_of[i], system.length_scale)
        if order is None:
            return "continuous"
        total *= order
    return total


def body_features(system: System, i: int, R: np.ndarray) -> np.ndarray:
    """What fixes body i's part of a class: its inertia tensor and its joint points in orbit axes, each
    made dimensionless by the body's own size (so that a small body among large ones is still told
    apart).

    Parameters
    ----------
    system : System
        The system.
    i : int
        The body.
    R : numpy.ndarray
        Its attitudes (m, 3, 3).

    Returns
    -------
    numpy.ndarray
        (m, f_i).
    """
    inertia = system.inertias[i]
    moment = float(np.max(np.linalg.eigvalsh(inertia)))
    iu = np.triu_indices(3)
    tensor = (R @ inertia @ np.swapaxes(R, -1, -2))[..., iu[0], iu[1]] / moment
    pts = system.points_of[i][1:]
    if not len(pts):
        return tensor
    length = max(float(np.max(np.linalg.norm(pts, axis=1))), np.sqrt(moment / system.masses[i]))
    return np.hstack([tensor, np.einsum("mxa,pa->mpx", R, pts).reshape(len(R), -1) / length])


def features(system: System, rotations: np.ndarray) -> np.ndarray:
    """Per tuple, the quantities that define its class: every body's features (:func:`body_features`).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (m, f).
    """
    rotations = np.asarray(rotations).reshape(-1, system.n, 3, 3)
    return np.hstack([body_features(system, i, rotations[:, i]) for i in range(system.n)])


def near_pairs(feats: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """All pairs of rows whose max-norm distance is at most ``tol``.

    Sorts a random projection (weights summing to 1 in absolute value, so close rows are close in it)
    and compares only neighbours in that order: O(m log m), vectorised.

    Parameters
    ----------
    feats : numpy.ndarray
        Rows (m, f).
    tol : float
        The distance bound.

    Returns
    -------
    tuple of numpy.ndarray
        (a, b, distance) of every such pair.
    """
    m = feats.shape[0]
    empty = np.zeros(0, dtype=int)
    if m < 2:
        return empty, empty, np.zeros(0)
    w = np.random.default_rng(12345).uniform(0.5, 1.0, feats.shape[1])
    w /= w.sum()
    proj = feats @ w
    order = np.argsort(proj, kind="stable")
    sp = proj[order]
    rows, cols, dists = [], [], []
    for gap in range(1, m):
        near = sp[gap:] - sp[:-gap] <= tol
        if not near.any():
            break
        a, b = order[:-gap][near], order[gap:][near]
        dist = np.max(np.abs(feats[a] - feats[b]), axis=1)
        same = dist <= tol
        rows.append(a[same])
        cols.append(b[same])
        dists.append(dist[same])
    if not rows:
        return empty, empty, np.zeros(0)
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(dists)


def cluster(feats: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    """Labels grouping rows whose max-norm distance is below ``tol`` (transitively).

    A plain distance threshold; the enumeration uses :func:`equivalence_classes`, which merges only
    within the verifier's accuracy.

    Parameters
    ----------
    feats : numpy.ndarray
        Rows (m, f).
    tol : float
        The distance bound (default MATCH_TOL).

    Returns
    -------
    numpy.ndarray
        Labels 0..k-1 (m,).
    """
    m = feats.shape[0]
    if m == 0:
        return np.zeros(0, dtype=int)
    rows, cols, _ = near_pairs(feats, tol)
    return connected_components(m, rows, cols)


def torque_jacobian(system: System, rotations: np.ndarray) -> np.ndarray:
    """∂τ/∂ψ of the residual of (2.3-1) under small body rotations R_i -> R_i exp(ψ̃_i), body axes.  With
    u_k(i) = R_iᵀ x_k, w_k = Σ_j A_ij u_k(j), du = ũ ψ:

        J_ij = ũ2_i A_ij ũ2_j − 3 ũ3_i A_ij ũ3_j + δ_ij (3 w̃3_i ũ3_i − w̃2_i ũ2_i).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (m, 3n, 3n).
    """
    R = np.asarray(rotations, float).reshape(-1, system.n, 3, 3)
    m, n = len(R), system.n
    u2, u3 = R[:, :, 1, :], R[:, :, 2, :]
    w2 = np.einsum("ijab,mjb->mia", system.A_blocks, u2)
    w3 = np.einsum("ijab,mjb->mia", system.A_blocks, u3)

    T2, T3 = so3.skew(u2), so3.skew(u3)
    blocks = (np.einsum("mixa,ijab,mjby->mijxy", T2, system.A_blocks, T2, optimize=True)
              - 3.0 * np.einsum("mixa,ijab,mjby->mijxy", T3, system.A_blocks, T3, optimize=True))
    idx = np.arange(n)
    blocks[:, idx, idx] += 3.0 * so3.skew(w3) @ T3 - so3.skew(w2) @ T2
    return blocks.transpose(0, 1, 3, 2, 4).reshape(m, 3 * n, 3 * n)


def _torques_ld(A: np.ndarray, R: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Residual of (2.3-1) (m, 3n) and the size of its terms per tuple (m,), in the dtype of R."""
    u2, u3 = R[:, :, 1, :], R[:, :, 2, :]
    w2 = (u2.reshape(len(R), 3 * n) @ A).reshape(u2.shape)
    w3 = (u3.reshape(len(R), 3 * n) @ A).reshape(u3.shape)
    tau = so3.cross(u2, w2) - 3.0 * so3.cross(u3, w3)
    scale = np.sqrt(np.einsum("mix,mix->mi", w2, w2)) + 3.0 * np.sqrt(np.einsum("mix,mix->mi", w3, w3))
    return tau.reshape(len(R), 3 * n), scale.max(axis=1)


def refine_tuples(system: System, rotations: np.ndarray, iters: int = 3) -> tuple[np.ndarray, np.ndarray]:
    """Newton on (2.3-1) with residuals in extended precision (np.longdouble), corrections from the
    double-precision Jacobian, rotations kept on SO(3) (R_i <- R_i exp(ψ̃_i)).  Two tuples of one
    equilibrium, computed by different routes (families, solvers), then agree to round-off, while
    distinct equilibria closer than the double-precision accuracy of the solvers are told apart.
    Directions of exact symmetry (σ <= SYMMETRY_RANK_TOL·σ_max) are left out; on platforms whose
    longdouble is double the accuracy is that of double.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).
    iters : int
        Newton steps.

    Returns
    -------
    tuple of numpy.ndarray
        The refined rotations (double) and each tuple's attitude accuracy (radians): the size of the next
        correction plus the round-off of the residual (4·√n·eps·|terms| / σ_min, eps that of the extended
        type) plus the rounding of the result to double (4·EPS).
    """
    R = np.asarray(rotations, float).reshape(-1, system.n, 3, 3)
    m, n = len(R), system.n
    if m == 0:
        return R.copy(), np.zeros(0)
    A = system.A.astype(np.longdouble)
    X = _orthonormal(R.astype(np.longdouble))
    eps_ld = float(np.finfo(np.longdouble).eps)
    acc = np.zeros(m)
    for k in range(iters + 1):
        tau, scale = _torques_ld(A, X, n)
        U, sv, Vt = np.linalg.svd(torque_jacobian(system, X.astype(float)))
        keep = sv > SYMMETRY_RANK_TOL * sv[:, :1]
        inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0), 0.0)
        r = tau.astype(float)
        step = -np.einsum("mba,mb->ma", Vt, inv * np.einsum("mab,ma->mb", U, r))
        if k == iters:
            smallest = np.where(keep, sv, np.inf).min(axis=1)
            noise = 4.0 * np.sqrt(n) * eps_ld * scale.astype(float) / smallest
            acc = np.abs(step).max(axis=1) + noise + 4.0 * EPS
            break
        X = _orthonormal(X @ so3.exp(step.reshape(m, n, 3).astype(np.longdouble)))
    return X.astype(float), acc


def _orthonormal(X: np.ndarray) -> np.ndarray:
    """The rotations nearest to nearly orthogonal matrices (..., 3, 3), in their dtype: two steps of the
    Newton–Schulz polar iteration X <- X (3E − XᵀX) / 2, each squaring the defect |XᵀX − E| (round-off of
    double, 1e-16, is below extended precision after two).  Newton on (2.3-1) by right factors exp(ψ̃)
    keeps whatever defect its start has, and a zero of the residual among matrices 1e-16 off SO(3) lies
    1e-16 / σ_min away from the equilibrium: 4e-14 beside a fold (σ_min 3e-3), enough to keep two copies
    of one equilibrium apart."""
    E = np.eye(3, dtype=X.dtype)
    for _ in range(2):
        X = 0.5 * X @ (3.0 * E - np.swapaxes(X, -1, -2) @ X)
    return X


def attitude_accuracy(system: System, rotations: np.ndarray, chunk: int = 2048) -> np.ndarray:
    """How far, in radians (max over bodies and axes), each tuple may be from the exact equilibrium the
    verifier's residual points to: the Newton correction ‖J⁺ τ‖ plus the round-off of τ itself
    (~ 4·√n·EPS·|terms|) over the smallest singular value of J.  Directions of exact symmetry (singular
    values below SYMMETRY_RANK_TOL·σ_max, e.g. a body spinning about its axis) are left out.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).
    chunk : int
        Tuples per batched call.

    Returns
    -------
    numpy.ndarray
        (m,).
    """
    from nbody_eq.equilibria.residual import _torques_and_scale

    R = np.asarray(rotations, float).reshape(-1, system.n, 3, 3)
    out = np.empty(len(R))
    for k in range(0, len(R), chunk):
        Rk = R[k:k + chunk]
        tau, scale = _torques_and_scale(system, Rk)
        r = tau.reshape(len(Rk), -1)
        U, sv, Vt = np.linalg.svd(torque_jacobian(system, Rk))
        keep = sv > SYMMETRY_RANK_TOL * sv[:, :1]
        inv = np.where(keep, 1.0 / np.where(keep, sv, 1.0), 0.0)
        step = np.einsum("mba,mb->ma", Vt, inv * np.einsum("mab,ma->mb", U, r))
        smallest = np.where(keep, sv, np.inf).min(axis=1)
        noise = 4.0 * np.sqrt(system.n) * EPS * scale.max(axis=1) / smallest
        out[k:k + chunk] = np.abs(step).max(axis=1) + noise
    return out


@dataclass
class Classes:
    """The classes of dynamical equivalence of a set of tuples, with what the merging noticed."""

    labels: np.ndarray  # class per tuple, 0..k-1 in order of first appearance
    diagnostics: list[str] = field(default_factory=list)  # problems: unresolved near-coincidences
    notes: list[str] = field(default_factory=list)  # information: distinct but close equilibria


def equivalence_classes(system: System, rotations: np.ndarray, feats: np.ndarray | None = None) -> Classes:
    """Classes of dynamical equivalence, merging two tuples only when they are the same equilibrium to
    within the verifier's accuracy (module docstring), on the canonical system the solvers solved
    (:attr:`System.canonical`).

    Pairs closer than NEAR_TOL but not equal to round-off (MERGE_FLOOR) are decided on tuples refined in
    extended precision (:func:`refine_tuples`): merged when their refined features agree within
    MERGE_FACTOR times the summed accuracies (or MERGE_FLOOR), kept apart otherwise (a note when closer
    than NEAR_TOL); a pair within the bound whose accuracy is worse than RESOLUTION_TOL is kept apart
    with a diagnostic.

    Parameters
    ----------
    system : System
        The canonical system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).
    feats : numpy.ndarray, optional
        :func:`features` of the tuples, if already computed on it.

    Returns
    -------
    Classes
        Labels per tuple, notes and diagnostics.
    """
    rotations = np.asarray(rotations).reshape(-1, system.n, 3, 3)
    work = system.canonical  # the system the solvers solved (same attitudes)
    feats = features(work, rotations) if feats is None or work is not system else feats
    system = work
    m = len(feats)
    if m == 0:
        return Classes(np.zeros(0, dtype=int))
    a, b, d = near_pairs(feats, NEAR_TOL)
    merge = d <= MERGE_FLOOR
    diagnostics, notes = [], []
    open_ = ~merge
    if open_.any():
        need = np.unique(np.concatenate([a[open_], b[open_]]))
        where = np.full(m, -1)
        where[need] = np.arange(len(need))
        refined, acc_need = refine_tuples(system, rotations[need])
        f2 = features(system, refined)
        ia, ib = where[a[open_]], where[b[open_]]
        d2 = np.max(np.abs(f2[ia] - f2[ib]), axis=1)
        pair_acc = acc_need[ia] + acc_need[ib]
        within = d2 <= np.maximum(MERGE_FLOOR, MERGE_FACTOR * pair_acc)
        resolved = np.maximum(acc_need[ia], acc_need[ib]) <= RESOLUTION_TOL
        idx = np.nonzero(open_)[0]
        merge[idx[within & resolved]] = True
        unresolved = within & ~resolved
        close = ~within
        if unresolved.any():
            diagnostics.append(
                f"{int(unresolved.sum())} pair(s) of verified tuples are {float(d2[unresolved].min()):.2g} "
                f"apart in their class features, within what the verifier's accuracy "
                f"({float(pair_acc[unresolved].max()):.2g} rad) allows: they may be one equilibrium or "
                "two; both are listed")
        if close.any():
            notes.append(
                f"{int(close.sum())} pair(s) of distinct equilibria are closer than {NEAR_TOL:g} in their "
                f"class features (smallest distance {float(d2[close].min()):.2g}, verifier accuracy "
                f"{float(pair_acc[close].max()):.2g} rad): near-special geometry; listed separately")
    return Classes(connected_components(m, a[merge], b[merge]), diagnostics, notes)


def classes(system: System, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group attitude tuples into classes of dynamical equivalence (:func:`equivalence_classes`).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).

    Returns
    -------
    tuple of numpy.ndarray
        Labels per tuple, and the index of the first tuple of each class.
    """
    labels = equivalence_classes(system, rotations).labels
    _, representatives = np.unique(labels, return_index=True)
    return labels, representatives
