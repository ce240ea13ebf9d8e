"""Random systems for tests: trees of random bodies with random joint points."""

from __future__ import annotations

import numpy as np

from nbody_eq.config import parse_config
from nbody_eq.model import System


def random_inertia(rng: np.random.Generator) -> list[list[float]]:
    """A physical, general (non-diagonal) inertia matrix from a random box and random axes."""
    from scipy.spatial.transform import Rotation

    a, b, c = rng.uniform(0.5, 3.0, 3)
    moments = np.array([b * b + c * c, a * a + c * c, a * a + b * b]) / 12.0
    Q = Rotation.random(random_state=rng).as_matrix()
    return (Q @ np.diag(moments) @ Q.T).tolist()


def random_tree_edges(rng: np.random.Generator, n: int, chain: bool = False) -> list[tuple[int, int]]:
    return [(i - 1 if chain else int(rng.integers(0, i)), i) for i in range(1, n)]


def random_system(rng: np.random.Generator, n: int, *, chain: bool = False, special: bool = False,
                  diagonal: bool = False, planar: bool = False) -> System:
    """A random tree.  ``special``: diagonal inertia and every body's joint points on its e1 axis
    (the special class of (3.3-2)); ``planar``: diagonal inertia and joint points in the e1e2 plane
    (general planar branches with normal ±e3); ``diagonal``: principal axes along the body axes."""
    diagonal = diagonal or planar
    bodies = []
    for i in range(n):
        if special or diagonal:  # a box a x b x c along the body axes
            a, b, c = rng.uniform(0.5, 3.0, 3)
            inertia = [(b * b + c * c) / 12, (a * a + c * c) / 12, (a * a + b * b) / 12]
        else:
            inertia = random_inertia(rng)
        bodies.append({"name": f"b{i}", "mass": float(rng.uniform(0.5, 5.0)), "inertia": inertia})
    joints = []
    for a, (i, k) in enumerate(random_tree_edges(rng, n, chain)):
        if special:
            pts = [[float(rng.uniform(-2, 2)), 0.0, 0.0], [float(rng.uniform(-2, 2)), 0.0, 0.0]]
        elif planar:
            pts = np.hstack([rng.uniform(-2, 2, (2, 2)), np.zeros((2, 1))]).tolist()
        else:
            pts = rng.uniform(-2, 2, (2, 3)).tolist()
        joints.append({"name": f"j{a}", "bodies": [f"b{i}", f"b{k}"], "points": pts})
    return System.from_config(parse_config({"name": "random", "bodies": bodies, "joints": joints}))


def random_rotations(rng: np.random.Generator, n: int, m: int | None = None) -> np.ndarray:
    from scipy.spatial.transform import Rotation

    count = n if m is None else n * m
    R = Rotation.random(count, random_state=rng).as_matrix()
    return R if m is None else R.reshape(m, n, 3, 3)
