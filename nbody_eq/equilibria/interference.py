"""Bodies that pass through each other: every pair of bodies with a ``shape`` tested for
interpenetration at each equilibrium.

Two solids *interfere* when their interiors overlap deeper than INTERFERENCE_RTOL of their size:
touching — as bodies joined at points of their surfaces do at the joint — is not interference, any
overlap beyond that is, near a joint or not.  (A panel hinged at the centre of its end face cannot turn
about the hinge without its end digging into the bus; a design that folds needs its joint point outside
the solids.)  The tests, per pair:

- **box–box**: exact separating-axis test (15 axes: the face normals of both and the cross products of
  their edges); the depth is the smallest overlap of the projections on those axes;
- **cylinder–box, cylinder–cylinder**: the same test with each cylinder replaced by its inscribed
  regular prism (:data:`~nbody_eq.model.shapes.PRISM_SIDES` sides).  Conservative: an overlap found is
  real; an overlap shallower than 1 − cos(π/sides) of the radius (0.5 %) may go unreported;
- **sphere–anything**: exact, from the distance of the centre to the other solid.

Bodies without a shape are never judged.  Positions from Satz 6 (CMs relative to the system CM).
"""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.shapes import Shape, ShapeKind
from nbody_eq.tolerances import INTERFERENCE_RTOL, PARALLEL_EDGES

CHUNK = 1024  # equilibria per batched pair test


def shaped_pairs(system: System) -> list[tuple[int, int]]:
    """Every pair of bodies that both have a shape.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    list of tuple of (int, int)
        (i, k) with i < k.
    """
    shaped = [i for i, b in enumerate(system.bodies) if b.shape is not None]
    return [(i, k) for a, i in enumerate(shaped) for k in shaped[a + 1:]]


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), np.finfo(float).tiny)


def _polytope_depth(A: Shape, RA: np.ndarray, cA: np.ndarray, B: Shape, RB: np.ndarray, cB: np.ndarray
                    ) -> np.ndarray:
    """Separating-axis test of two convex polytopes, batched: (N,) the smallest overlap of their
    projections over the candidate axes (> 0: they overlap; <= 0: an axis separates them)."""
    vA, nA, eA = A.polytope
    vB, nB, eB = B.polytope
    RAt, RBt = np.swapaxes(RA, -1, -2), np.swapaxes(RB, -1, -2)
    PA = cA[:, None, :] + vA @ RAt  # (N, V, 3) orbit axes
    PB = cB[:, None, :] + vB @ RBt
    NA, NB = nA @ RAt, nB @ RBt  # face normals, orbit axes
    EA, EB = eA @ RAt, eB @ RBt  # edge directions
    cross = np.cross(EA[:, :, None, :], EB[:, None, :, :]).reshape(len(cA), -1, 3)
    keep = np.linalg.norm(cross, axis=-1) > PARALLEL_EDGES
    cross = np.where(keep[..., None], _unit(cross), NA[:, :1, :])  # parallel edges: a harmless repeat
    axes = np.concatenate([NA, NB, cross], axis=1)  # (N, axes, 3)
    pa = axes @ np.swapaxes(PA, -1, -2)  # (N, axes, V): projections of the vertices
    pb = axes @ np.swapaxes(PB, -1, -2)
    overlap = np.minimum(pa.max(axis=-1) - pb.min(axis=-1), pb.max(axis=-1) - pa.min(axis=-1))
    return overlap.min(axis=-1)


def _sphere_depth(sphere: Shape, c: np.ndarray, other: Shape, R: np.ndarray,
                  c_other: np.ndarray) -> np.ndarray:
    """(N,) radius of the sphere minus the signed distance of its centre from the other solid (exact)."""
    r = sphere.half[0]
    if other.kind is ShapeKind.SPHERE:
        return r + other.half[0] - np.linalg.norm(c - c_other, axis=-1)
    p = np.einsum("nxa,nx->na", R, c - c_other)  # the centre in the other body's axes
    h = np.asarray(other.half)
    if other.kind is ShapeKind.BOX:
        d = np.abs(p) - h
    else:  # cylinder: axial and radial excess
        d = np.stack([np.abs(p[:, 0]) - h[0], np.hypot(p[:, 1], p[:, 2]) - h[1]], axis=-1)
    signed = np.minimum(d.max(axis=-1), 0.0) + np.linalg.norm(np.maximum(d, 0.0), axis=-1)
    return r - signed


def overlap_depth(A: Shape, RA: np.ndarray, cA: np.ndarray, B: Shape, RB: np.ndarray, cB: np.ndarray
                  ) -> np.ndarray:
    """How deep solids A and B overlap, batched over placements (module docstring: exact for boxes and
    spheres, a lower bound for cylinders).

    Parameters
    ----------
    A, B : Shape
        The solids.
    RA, RB : numpy.ndarray
        Their attitudes (N, 3, 3), body axes -> common axes.
    cA, cB : numpy.ndarray
        Their centres (N, 3).

    Returns
    -------
    numpy.ndarray
        (N,): > 0 overlap, <= 0 apart or touching.
    """
    if A.kind is ShapeKind.SPHERE:
        return _sphere_depth(A, cA, B, RB, cB)
    if B.kind is ShapeKind.SPHERE:
        return _sphere_depth(B, cB, A, RA, cA)
    return _polytope_depth(A, RA, cA, B, RB, cB)


def pair_depths(system: System, rotations: np.ndarray) -> tuple[list[tuple[int, int]], np.ndarray]:
    """How deep the shaped pairs overlap at each equilibrium, in the configuration's length unit.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3).

    Returns
    -------
    tuple
        The shaped pairs and the depths (N, pairs): > 0 overlap, <= 0 apart or touching.
    """
    R = np.asarray(rotations, float).reshape(-1, system.n, 3, 3)
    pairs = shaped_pairs(system)
    depths = np.zeros((len(R), len(pairs)))
    if not pairs or not len(R):
        return pairs, depths
    centres = system.cm_positions(R)
    for col, (i, k) in enumerate(pairs):
        A, B = system.bodies[i].shape, system.bodies[k].shape
        # bounding spheres apart: certainly apart (most pairs of a chain); the exact test for the rest
        gap = np.linalg.norm(centres[:, i] - centres[:, k], axis=-1) - (A.bounding_radius + B.bounding_radius)
        depths[:, col] = -gap
        near = np.flatnonzero(gap < 0.0)
        for start in range(0, len(near), CHUNK):  # chunks keep the (rows, axes, vertices) arrays in cache
            rows = near[start:start + CHUNK]
            depths[rows, col] = overlap_depth(A, R[rows, i], centres[rows, i],
                                              B, R[rows, k], centres[rows, k])
    return pairs, depths


def interfering(system: System, rotations: np.ndarray) -> tuple[list[tuple[int, int]], np.ndarray]:
    """Which shaped pairs interfere at each equilibrium: deeper than INTERFERENCE_RTOL times the sum of
    their bounding radii.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3).

    Returns
    -------
    tuple
        The shaped pairs and the mask (N, pairs).
    """
    pairs, depths = pair_depths(system, rotations)
    size = np.array([system.bodies[i].shape.bounding_radius + system.bodies[k].shape.bounding_radius
                     for i, k in pairs])
    return pairs, depths > INTERFERENCE_RTOL * size


def interference(system: System, rotations: np.ndarray) -> list[tuple[tuple[str, str], ...]]:
    """The pairs of bodies whose solids interpenetrate, per equilibrium.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3).

    Returns
    -------
    list of tuple
        Per equilibrium, the pairs (names, in body order); () when none do or no two bodies have a shape.
    """
    pairs, mask = interfering(system, rotations)
    names = [(system.bodies[i].name, system.bodies[k].name) for i, k in pairs]
    return [tuple(n for n, hit in zip(names, row, strict=True) if hit) for row in mask]


def feasible(system: System, rotations: np.ndarray) -> np.ndarray:
    """Whether no two shaped bodies interpenetrate at each equilibrium.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (N,) boolean.
    """
    return ~interfering(system, rotations)[1].any(axis=1)
