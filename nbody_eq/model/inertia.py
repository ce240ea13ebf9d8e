"""Principal axes of inertia matrices: the one place that decides what "principal" and "repeated
moment" mean (relative tolerances, :mod:`nbody_eq.tolerances`)."""

from __future__ import annotations

import numpy as np

from nbody_eq.tolerances import DEGENERACY_TOL, DIRECTION_TOL, EIGENVECTOR_NOISE, PRINCIPAL_AXIS_TOL, TINY


def principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments and axes of a 3x3 inertia matrix.

    Parameters
    ----------
    inertia : numpy.ndarray
        Symmetric (3, 3).

    Returns
    -------
    tuple of numpy.ndarray
        Moments (3,) ascending, and axes (3, 3) as right-handed columns.
    """
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return moments, axes


def eigenspaces(inertia: np.ndarray, rtol: float = DEGENERACY_TOL) -> list[np.ndarray]:
    """The eigenspaces of an inertia matrix, repeated moments grouped: the one grouping of the package.

    Parameters
    ----------
    inertia : numpy.ndarray
        A symmetric 3x3 matrix.
    rtol : float
        Moments within this times the largest moment are one repeated moment: DEGENERACY_TOL (the
        structural decisions, the default) or SPIN_SYMMETRY_RTOL (a free spin, decided as the classes
        are merged); both in :mod:`nbody_eq.tolerances`.

    Returns
    -------
    list of numpy.ndarray
        Orthonormal bases (3 x d) of the eigenspaces, by ascending moment.
    """
    moments, axes = principal_axes(inertia)
    scale = max(abs(moments[-1]), TINY)
    groups: list[list[int]] = [[0]]
    for k in (1, 2):
        if moments[k] - moments[groups[-1][-1]] <= rtol * scale:
            groups[-1].append(k)
        else:
            groups.append([k])
    return [axes[:, g] for g in groups]


def principal_axis_deviation(inertia: np.ndarray, v: np.ndarray) -> float:
    """|I v − (vᵀ I v) v| / max|I_ab| for a unit vector v: 0 exactly when v is a principal axis.

    Parameters
    ----------
    inertia : numpy.ndarray
        Symmetric (3, 3).
    v : numpy.ndarray
        A unit vector (3,).

    Returns
    -------
    float
        The relative deviation.
    """
    image = inertia @ v
    return float(np.linalg.norm(image - (v @ image) * v) / max(float(np.max(np.abs(inertia))), TINY))


def is_principal_axis(inertia: np.ndarray, v: np.ndarray, tol: float = PRINCIPAL_AXIS_TOL) -> bool:
    """Whether the unit vector v is a principal axis: I v parallel to v, within ``tol`` relative.

    Parameters
    ----------
    inertia : numpy.ndarray
        Symmetric (3, 3).
    v : numpy.ndarray
        A unit vector (3,).
    tol : float
        Bound on :func:`principal_axis_deviation` (default PRINCIPAL_AXIS_TOL).

    Returns
    -------
    bool
        Whether it is.
    """
    return principal_axis_deviation(inertia, v) <= tol


def eigenvector_tol(inertia: np.ndarray) -> float:
    """How closely the computed principal axes of ``inertia`` determine directions: DIRECTION_TOL plus
    EIGENVECTOR_NOISE over the smallest relative gap between its distinct moments.

    Parameters
    ----------
    inertia : numpy.ndarray
        Symmetric (3, 3).

    Returns
    -------
    float
        A tolerance on unit directions.
    """
    moments = np.linalg.eigvalsh(inertia)
    top = max(float(np.abs(moments).max()), TINY)
    gaps = np.diff(moments) / top
    gaps = gaps[gaps > DEGENERACY_TOL]
    return DIRECTION_TOL + (EIGENVECTOR_NOISE / float(gaps.min()) if len(gaps) else 0.0)
