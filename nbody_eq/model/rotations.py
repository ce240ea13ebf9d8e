"""Rotations: Rot(axis, angle), the cross-product matrix, exp and log (the rotation vector)."""

from __future__ import annotations

import numpy as np

from nbody_eq.tolerances import ROTATION_SERIES_CUTOFF


def skew(v: np.ndarray) -> np.ndarray:
    """The cross-product matrix.

    Parameters
    ----------
    v : numpy.ndarray
        (3,).

    Returns
    -------
    numpy.ndarray
        ṽ (3, 3) with ṽ w = v × w.
    """
    x, y, z = np.asarray(v, float)
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def axis_rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rot(h, θ) = exp(θ h̃) for a unit axis h (Rodrigues): turns vectors by θ about h, right-handed.

    Parameters
    ----------
    axis : numpy.ndarray
        A unit vector h (3,).
    angle : float
        θ in radians.

    Returns
    -------
    numpy.ndarray
        The rotation (3, 3).
    """
    h = np.asarray(axis, float)
    K = skew(h)
    return np.eye(3) + np.sin(angle) * K + (1.0 - np.cos(angle)) * (K @ K)


def exp_rotation(phi: np.ndarray) -> np.ndarray:
    """exp(φ̃): the rotation by |φ| about φ/|φ|.

    Parameters
    ----------
    phi : numpy.ndarray
        The rotation vector (3,).

    Returns
    -------
    numpy.ndarray
        The rotation (3, 3) (E + φ̃ below ROTATION_SERIES_CUTOFF).
    """
    phi = np.asarray(phi, float)
    angle = float(np.linalg.norm(phi))
    if angle < ROTATION_SERIES_CUTOFF:
        return np.eye(3) + skew(phi)
    return axis_rotation(phi / angle, angle)


def log_rotation(Q: np.ndarray) -> np.ndarray:
    """The rotation vector of a rotation.

    Parameters
    ----------
    Q : numpy.ndarray
        A rotation (3, 3).

    Returns
    -------
    numpy.ndarray
        φ (3,), |φ| ≤ π, with exp(φ̃) = Q.
    """
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(np.asarray(Q, float)).as_rotvec()
