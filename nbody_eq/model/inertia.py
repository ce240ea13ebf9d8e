"""Principal axes of inertia matrices: the one place that decides what "principal" and "repeated
moment" mean (relative tolerances)."""

from __future__ import annotations

import numpy as np

DEGENERACY_TOL = 1e-9  # relative, between principal moments


def principal_axes(inertia: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (ascending) and axes (columns, right-handed) of a 3x3 inertia matrix."""
    moments, axes = np.linalg.eigh(inertia)
    if np.linalg.det(axes) < 0:
        axes[:, 2] *= -1
    return moments, axes


def eigenspaces(inertia: np.ndarray) -> list[np.ndarray]:
    """Orthonormal bases (3 x d) of the eigenspaces of an inertia matrix, repeated moments grouped."""
    moments, axes = principal_axes(inertia)
    scale = max(abs(moments[-1]), 1e-300)
    groups: list[list[int]] = [[0]]
    for k in (1, 2):
        if moments[k] - moments[groups[-1][-1]] <= DEGENERACY_TOL * scale:
            groups[-1].append(k)
        else:
            groups.append([k])
    return [axes[:, g] for g in groups]


def is_principal_axis(inertia: np.ndarray, v: np.ndarray, tol: float = 1e-9) -> bool:
    """Whether the unit vector v is a principal axis: I v parallel to v, within ``tol`` relative."""
    image = inertia @ v
    return bool(np.linalg.norm(image - (v @ image) * v) <= tol * np.max(np.abs(inertia)))

