"""Rotations: the group SO(3) and its Lie algebra so(3), batched over leading axes.

One module for every layer (the equivalence of attitude tuples, the linearisation, the parameter
sweep): the hat map :func:`skew` and its inverse :func:`vee`, the exponential :func:`exp` (Rodrigues'
formula) and :func:`rodrigues` (axis and angle), the logarithm :func:`log`, the rotation angle
:func:`angle_between`, :func:`nearest_rotation`, and the check :func:`is_rotation` (orthonormal,
determinant +1).

Conventions: a rotation vector φ (..., 3) acts as the rotation by |φ| about φ/|φ| (right-handed);
``skew(v) @ w == np.cross(v, w)``; a small rotation of R is ``exp(φ) @ R`` (orbit axes) or
``R @ exp(ψ)`` (body axes).  :func:`skew` and :func:`exp` keep the dtype of their argument (float,
np.longdouble, complex), for refinements in extended precision.
"""

from __future__ import annotations

import numpy as np

from nbody_eq.tolerances import ROTATION_TOL, SO3_SERIES_CUTOFF

__all__ = ["angle_between", "cross", "exp", "is_rotation", "log", "nearest_rotation", "rodrigues", "skew",
           "vee"]


def skew(v: np.ndarray) -> np.ndarray:
    """The skew-symmetric matrix ṽ of a vector: ṽ w = v × w.

    Parameters
    ----------
    v : (..., 3) array_like
        Vectors (any dtype; kept).

    Returns
    -------
    (..., 3, 3) ndarray
        ṽ, exactly skew (entries ±v_a and 0).

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> so3.skew(np.array([1.0, 2.0, 3.0]))
    array([[ 0., -3.,  2.],
           [ 3.,  0., -1.],
           [-2.,  1.,  0.]])
    >>> bool(np.allclose(so3.skew([1.0, 2.0, 3.0]) @ [4.0, 5.0, 6.0], np.cross([1, 2, 3], [4, 5, 6])))
    True
    """
    v = np.asarray(v)
    T = np.zeros((*v.shape[:-1], 3, 3), dtype=v.dtype)
    T[..., 0, 1], T[..., 0, 2], T[..., 1, 2] = -v[..., 2], v[..., 1], -v[..., 0]
    T[..., 1, 0], T[..., 2, 0], T[..., 2, 1] = v[..., 2], -v[..., 1], v[..., 0]
    return T


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b over the last axis of (..., 3) arrays (broadcast; the dtype is kept): ``np.cross`` without
    its per-call overhead (moving axes), which dominates for the small batches of a continuation.

    Parameters
    ----------
    a, b : (..., 3) ndarray
        Vectors.

    Returns
    -------
    (..., 3) ndarray
        Their cross products.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> so3.cross(np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    array([0., 0., 1.])
    """
    a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2]
    b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2]
    return np.stack([a2 * b3 - a3 * b2, a3 * b1 - a1 * b3, a1 * b2 - a2 * b1], axis=-1)


def vee(K: np.ndarray) -> np.ndarray:
    """The vector of a skew-symmetric matrix, the inverse of :func:`skew` (of its skew part).

    Parameters
    ----------
    K : (..., 3, 3) array_like
        Matrices; only their skew part (K − Kᵀ)/2 is used.

    Returns
    -------
    (..., 3) ndarray
        v with skew(v) = (K − Kᵀ)/2.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> so3.vee(so3.skew(np.array([1.0, 2.0, 3.0])))
    array([1., 2., 3.])
    """
    K = np.asarray(K)
    return 0.5 * np.stack([K[..., 2, 1] - K[..., 1, 2], K[..., 0, 2] - K[..., 2, 0],
                           K[..., 1, 0] - K[..., 0, 1]], axis=-1)


def exp(phi: np.ndarray) -> np.ndarray:
    """The rotation exp(φ̃) of rotation vectors, by Rodrigues' formula.

    exp(φ̃) = I + (sin θ / θ) φ̃ + (2 sin²(θ/2) / θ²) φ̃², θ = |φ|; below θ = SO3_SERIES_CUTOFF the
    coefficients are their Taylor series (accurate to round-off there).

    Parameters
    ----------
    phi : (..., 3) array_like
        Rotation vectors (float or np.longdouble; the dtype is kept).

    Returns
    -------
    (..., 3, 3) ndarray
        The rotations.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> R = so3.exp(np.array([0.0, 0.0, np.pi / 2]))  # a quarter turn about z
    >>> bool(np.allclose(R @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]))
    True
    >>> bool(so3.is_rotation(so3.exp(np.random.default_rng(0).normal(size=(4, 3)))).all())
    True
    """
    psi = np.asarray(phi)
    theta = np.sqrt(np.einsum("...x,...x->...", psi, psi))
    small = theta < SO3_SERIES_CUTOFF
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, 2.0 * np.sin(0.5 * safe) ** 2 / safe**2)
    K = skew(psi)
    return np.eye(3, dtype=psi.dtype) + a[..., None, None] * K + b[..., None, None] * (K @ K)


def rodrigues(axis: np.ndarray, angle: np.ndarray | float) -> np.ndarray:
    """The rotation by ``angle`` (radians, right-handed) about ``axis``.

    Parameters
    ----------
    axis : (..., 3) array_like
        Axes, nonzero (normalised here).
    angle : float or (...) array_like
        Angles, broadcast against the axes' leading shape.

    Returns
    -------
    (..., 3, 3) ndarray
        exp(angle · axis/|axis|).

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> bool(np.allclose(so3.rodrigues([0.0, 0.0, 2.0], np.pi), np.diag([-1.0, -1.0, 1.0])))
    True
    """
    axis = np.asarray(axis, dtype=float)
    unit = axis / np.linalg.norm(axis, axis=-1, keepdims=True)
    return exp(np.asarray(angle, dtype=float)[..., None] * unit)


def log(R: np.ndarray) -> np.ndarray:
    """The rotation vector of rotations, the inverse of :func:`exp` (angle in [0, π]).

    Parameters
    ----------
    R : (..., 3, 3) array_like
        Rotations.

    Returns
    -------
    (..., 3) ndarray
        φ with exp(φ) = R and |φ| <= π.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> phi = np.array([0.3, -0.2, 0.1])
    >>> bool(np.allclose(so3.log(so3.exp(phi)), phi))
    True
    """
    from scipy.spatial.transform import Rotation

    R = np.asarray(R, dtype=float)
    shape = R.shape[:-2]
    return Rotation.from_matrix(R.reshape(-1, 3, 3)).as_rotvec().reshape(*shape, 3)


def angle_between(R1: np.ndarray, R2: np.ndarray) -> np.ndarray:
    """The angle of the rotation R2 R1ᵀ that takes R1 to R2, in [0, π].

    Parameters
    ----------
    R1, R2 : (..., 3, 3) array_like
        Rotations (broadcast).

    Returns
    -------
    (...) ndarray
        arccos((tr(R2 R1ᵀ) − 1) / 2), radians.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> round(float(so3.angle_between(np.eye(3), so3.exp(np.array([0.0, 0.5, 0.0])))), 12)
    0.5
    """
    c = (np.einsum("...ab,...ab->...", R2, R1) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def nearest_rotation(R: np.ndarray) -> np.ndarray:
    """The orthogonal matrix nearest to R in the Frobenius norm (its polar factor U Vᵀ), for a matrix near a
    rotation (keeps round-off from accumulating over many products).

    Parameters
    ----------
    R : (..., 3, 3) array_like
        Matrices near rotations.

    Returns
    -------
    (..., 3, 3) ndarray
        U Vᵀ of the singular value decomposition R = U Σ Vᵀ.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> bool(so3.is_rotation(so3.nearest_rotation(so3.exp(np.array([1.0, 2.0, 3.0])) + 1e-6)))
    True
    """
    u, _, vt = np.linalg.svd(R)
    return u @ vt


def is_rotation(R: np.ndarray, tol: float = ROTATION_TOL) -> np.ndarray:
    """Whether matrices are rotations: orthonormal (|RᵀR − I| <= tol, entrywise) with determinant +1
    (|det R − 1| <= tol).

    Parameters
    ----------
    R : (..., 3, 3) array_like
        Matrices.
    tol : float
        Absolute tolerance on the entries of RᵀR − I and on det R − 1 (default ROTATION_TOL).

    Returns
    -------
    (...) bool ndarray
        True where R is a rotation.

    Examples
    --------
    >>> import numpy as np
    >>> from nbody_eq.model import so3
    >>> so3.is_rotation(np.stack([np.eye(3), np.diag([1.0, 1.0, -1.0]), 2.0 * np.eye(3)])).tolist()
    [True, False, False]
    """
    R = np.asarray(R, dtype=float)
    gram = np.swapaxes(R, -1, -2) @ R
    orthonormal = np.all(np.abs(gram - np.eye(3)) <= tol, axis=(-2, -1))
    return orthonormal & (np.abs(np.linalg.det(R) - 1.0) <= tol)
