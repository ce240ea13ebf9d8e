"""Dynamical equivalence (SPEC §3): two attitude tuples are the same equilibrium when every body has
the same inertia tensor and the same joint-point positions in orbit axes.

Tuple R' is equivalent to R exactly when R_i' = R_i Q_i with Q_i in the body's symmetry group
G_i = {Q in SO(3): Q I Q^T = I, Q c = c for each of its joint points c}.  The multiplicity of a class is
the product of the |G_i|, or "continuous" when some G_i is a continuous group (an axisymmetric body
with all its points on the axis, a sphere with its points on one line).
"""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces

MATCH_TOL = 1e-7  # relative, for features of equivalent tuples


def symmetry_order(inertia: np.ndarray, points: np.ndarray, length: float) -> int | None:
    """|G| for a body with this inertia and these points (rows, body axes, from the CM); None when G
    is continuous."""
    tol = 1e-9 * max(length, 1e-300)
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
    """Number of attitude tuples per class of dynamical equivalence (the same for every class)."""
    total = 1
    for i, body in enumerate(system.bodies):
        order = symmetry_order(body.inertia, system.points_of[i], system.length_scale)
        if order is None:
            return "continuous"
        total *= order
    return total


def body_features(system: System, i: int, R: np.ndarray) -> np.ndarray:
    """What fixes body i's part of a class, for attitudes R (m, 3, 3): its inertia tensor and its joint
    points in orbit axes, each made dimensionless by the body's own size (so that a small body among
    large ones is still told apart).  Shape (m, f_i)."""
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
    """Per tuple, the quantities that define its class: every body's features.  Shape (m, f)."""
    rotations = np.asarray(rotations).reshape(-1, system.n, 3, 3)
    return np.hstack([body_features(system, i, rotations[:, i]) for i in range(system.n)])


def cluster(feats: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    """Labels 0..k-1 grouping rows whose max-norm distance is below ``tol`` (transitively).

    Sorts a random projection (weights summing to 1 in absolute value, so close rows are close in it)
    and compares only neighbours in that order: O(m log m), vectorised."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    m = feats.shape[0]
    if m == 0:
        return np.zeros(0, dtype=int)
    w = np.random.default_rng(12345).uniform(0.5, 1.0, feats.shape[1])
    w /= w.sum()
    proj = feats @ w
    order = np.argsort(proj, kind="stable")
    sp = proj[order]
    rows, cols = [], []
    for gap in range(1, m):
        near = sp[gap:] - sp[:-gap] <= tol
        if not near.any():
            break
        a, b = order[:-gap][near], order[gap:][near]
        same = np.max(np.abs(feats[a] - feats[b]), axis=1) <= tol
        rows.append(a[same])
        cols.append(b[same])
    if not rows:
        return _first_seen_labels(np.arange(m))
    r, c = np.concatenate(rows), np.concatenate(cols)
    graph = coo_matrix((np.ones(len(r)), (r, c)), shape=(m, m))
    _, labels = connected_components(graph, directed=False)
    return _first_seen_labels(labels)


def _first_seen_labels(labels: np.ndarray) -> np.ndarray:
    """Renumber labels in order of first appearance (deterministic output order)."""
    _, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(len(first), dtype=int)
    rank[np.argsort(first, kind="stable")] = np.arange(len(first))
    return rank[inverse]


def classes(system: System, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Group attitude tuples into classes of dynamical equivalence.

    Returns (labels per tuple, index of the first tuple of each class)."""
    labels = cluster(features(system, rotations))
    _, representatives = np.unique(labels, return_index=True)
    return labels, representatives
