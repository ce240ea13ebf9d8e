"""Points up to a sign symmetry: which endpoints coincide (a path jumped), one representative per orbit,
and every image of a representative.  All distances relative (``tol`` times the points' size)."""

from __future__ import annotations

import numpy as np

from nbody_eq.homotopy.options import TINY
from nbody_eq.homotopy.system import SignSymmetry


def _close_pairs(E: np.ndarray, radius: float) -> np.ndarray:
    """All pairs (a, b), a < b, of rows of E (N, D) real with |E_a − E_b| <= radius: sorted along a
    random unit direction w, only neighbours with w·(E_b − E_a) <= radius can be close (|w·d| <= |d|),
    so a sweep over growing gaps finds every pair.  O(N log N) for separated points (a kd-tree's
    pair query degrades towards O(N²) in the 2·nvar dimensions here)."""
    N = len(E)
    if N < 2:
        return np.zeros((0, 2), dtype=np.int64)
    w = np.random.default_rng(20260512).standard_normal(E.shape[1])
    w /= np.linalg.norm(w)
    proj = E @ w
    order = np.argsort(proj, kind="stable")
    sp = proj[order]
    out = []
    for gap in range(1, N):
        near = np.nonzero(sp[gap:] - sp[:-gap] <= radius)[0]
        if not len(near):
            break
        a, b = order[near], order[near + gap]
        close = np.linalg.norm(E[a] - E[b], axis=1) <= radius
        out.append(np.stack([np.minimum(a, b), np.maximum(a, b)], axis=1)[close])
    return np.concatenate(out) if out else np.zeros((0, 2), dtype=np.int64)


def orbit_pairs(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """Pairs of rows of which one is an image of the other: x_p = g x_q for some group element g.

    Parameters
    ----------
    x : numpy.ndarray
        Points (k, nvar).
    symmetry : SignSymmetry
        The system's sign symmetry.
    tol : float
        Relative distance of one point.

    Returns
    -------
    numpy.ndarray
        Pairs (p, q), p != q, shape (k', 2).
    """
    N = len(x)
    if N == 0:
        return np.zeros((0, 2), dtype=np.int64)
    Z = symmetry.orbit(x)
    E = np.hstack([Z.real, Z.imag]) if np.iscomplexobj(Z) else Z
    scale = max(1.0, float(np.max(np.linalg.norm(E, axis=1))))
    pairs = _close_pairs(E, tol * scale) % N
    return pairs[pairs[:, 0] != pairs[:, 1]]


def jumped(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """Endpoints that coincide with (an image of) another one: some path jumped.

    Parameters
    ----------
    x : numpy.ndarray
        Points (k, nvar).
    symmetry : SignSymmetry
        The system's sign symmetry.
    tol : float
        Relative distance of one point.

    Returns
    -------
    numpy.ndarray
        Their indices.
    """
    pairs = orbit_pairs(x, symmetry, tol)
    return np.unique(pairs.ravel()) if len(pairs) else np.zeros(0, dtype=np.int64)


def dedupe(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """One representative per orbit among the rows of x.

    Parameters
    ----------
    x : numpy.ndarray
        Points (k, nvar).
    symmetry : SignSymmetry
        The system's sign symmetry.
    tol : float
        Relative distance of one point.

    Returns
    -------
    numpy.ndarray
        The representatives (the first row of each orbit), in row order.
    """
    N = len(x)
    if N == 0:
        return x
    parent = np.arange(N)

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for a, b in orbit_pairs(x, symmetry, tol):
        ra, rb = find(a), find(b)
        if ra != rb:
            parent[max(ra, rb)] = min(ra, rb)
    keep = np.array([find(i) == i for i in range(N)])
    return x[keep]


def orbits(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> np.ndarray:
    """Every image of every row of x (one point per orbit), each distinct point once: a point fixed by a
    group element g (every coordinate g flips is ~0) is not repeated for g.

    Parameters
    ----------
    x : numpy.ndarray
        Points (k, nvar).
    symmetry : SignSymmetry
        The system's sign symmetry.
    tol : float
        Relative distance of one point.

    Returns
    -------
    numpy.ndarray
        The points.
    """
    if len(x) == 0:
        return x
    rows, signs = orbit_members(x, symmetry, tol)
    return signs * x[rows]


def orbit_members(x: np.ndarray, symmetry: SignSymmetry, tol: float) -> tuple[np.ndarray, np.ndarray]:
    """The rows of :func:`orbits` as (the row of x each comes from (K,), its signs (K, nvar)): image k
    is ``signs[k] * x[rows[k]]``."""
    elements, _ = symmetry.elements()
    scale = np.maximum(np.linalg.norm(x, axis=1), TINY)
    rows, signs, seen = [], [], []
    for s in elements:  # identity first
        # skip images equal to one already listed: s x = s' x for an earlier s' <=> s s' fixes x
        dup = np.zeros(len(x), dtype=bool)
        for s_prev in seen:
            moved = (s * s_prev) < 0
            dup |= np.linalg.norm(x[:, moved], axis=1) <= tol * scale
        keep = np.nonzero(~dup)[0]
        rows.append(keep)
        signs.append(np.broadcast_to(s, (len(keep), len(s))))
        seen.append(s)
    return np.concatenate(rows), np.vstack(signs)

