"""The equilibrium verifier, used by every enumerator: residual of (2.3-1) and system-inertia checks.

All functions are vectorised over leading axes: ``rotations`` has shape (..., n, 3, 3) with
``rotations[..., i, :, :] = R_i`` (body-i axes -> orbit axes, R_i = Θ(i)ᵀ).
"""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System, so3
from nbody_eq.tolerances import RESIDUAL_TOL


def orbit_axes_in_body(rotations: np.ndarray, axis: int) -> np.ndarray:
    """Θ_k(i): the components of orbit axis x_k in each body's axes.

    Parameters
    ----------
    rotations : numpy.ndarray
        Attitudes (..., n, 3, 3).
    axis : int
        k = 0, 1, 2 for x1, x2, x3.

    Returns
    -------
    numpy.ndarray
        (..., n, 3).
    """
    return rotations[..., axis, :]


def torques(system: System, rotations: np.ndarray) -> np.ndarray:
    """Residual of (2.3-1) per body, in body axes:

        Θ̃2(i) Σ_j A_ij Θ2(j) − 3 Θ̃3(i) Σ_j A_ij Θ3(j)

    It equals the gradient of U/ω0² with respect to small rotations of each body about its own axes
    (R_i -> R_i exp(ψ̃_i)), and vanishes exactly at the equilibria.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitudes (..., n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (..., n, 3).
    """
    return _torques_and_scale(system, rotations)[0]


def _torques_and_scale(system: System, rotations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The residual of (2.3-1) per body and the size of the terms it is made of, |Σ A Θ2| + 3 |Σ A Θ3|
    (both (..., n, ...)); one BLAS product with A per orbit axis."""
    u2, u3 = orbit_axes_in_body(rotations, 1), orbit_axes_in_body(rotations, 2)
    lead = u2.shape[:-2]
    w2 = (u2.reshape(*lead, 3 * system.n) @ system.A).reshape(u2.shape)  # A is symmetric
    w3 = (u3.reshape(*lead, 3 * system.n) @ system.A).reshape(u3.shape)
    scale = np.linalg.norm(w2, axis=-1) + 3.0 * np.linalg.norm(w3, axis=-1)
    return so3.cross(u2, w2) - 3.0 * so3.cross(u3, w3), scale


def relative_residual(system: System, rotations: np.ndarray) -> np.ndarray:
    """max_i |residual_i| divided by the size of the terms it is made of: dimensionless, so one tolerance
    means the same for big and small systems.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitudes (..., n, 3, 3).

    Returns
    -------
    numpy.ndarray
        Shape (...).
    """
    res, scale = _torques_and_scale(system, rotations)
    return np.max(np.linalg.norm(res, axis=-1), axis=-1) / np.max(scale, axis=-1)


def inertia_off_diagonality(system: System, rotations: np.ndarray) -> np.ndarray:
    """Largest off-diagonal entry of the system inertia tensor (orbit axes) over its largest diagonal
    entry; zero at every equilibrium (4.3-5).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitudes (..., n, 3, 3).

    Returns
    -------
    numpy.ndarray
        Shape (...).
    """
    J = system.system_inertia(rotations)
    off = np.abs(J - np.einsum("...xx->...x", J)[..., None] * np.eye(3))
    return off.max(axis=(-2, -1)) / np.abs(np.einsum("...xx->...x", J)).max(axis=-1)


def is_equilibrium(system: System, rotations: np.ndarray, tol: float = RESIDUAL_TOL) -> np.ndarray:
    """Both checks at once: residual and diagonal system inertia below ``tol``.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitudes (..., n, 3, 3).
    tol : float
        Relative tolerance (default RESIDUAL_TOL, the verifier's).

    Returns
    -------
    numpy.ndarray
        Boolean, shape (...).
    """
    return (relative_residual(system, rotations) < tol) & (inertia_off_diagonality(system, rotations) < tol)
