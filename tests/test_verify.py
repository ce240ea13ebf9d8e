"""The verifier: residual of (2.3-1) against the finite-difference gradient of the effective potential."""

import numpy as np
import pytest
from oracles.potential import effective_potential
from scipy.spatial.transform import Rotation
from systems import random_rotations, random_system

from nbody_eq.equilibria.residual import (
    inertia_off_diagonality,
    relative_residual,
    torques,
)
from nbody_eq.equilibria.single_body import principal_attitudes


def fd_gradient(system, R, h=1e-6):
    grad = np.zeros((system.n, 3))
    for i in range(system.n):
        for x in range(3):
            step = np.zeros(3)
            step[x] = h
            plus, minus = R.copy(), R.copy()
            plus[i] = R[i] @ Rotation.from_rotvec(step).as_matrix()
            minus[i] = R[i] @ Rotation.from_rotvec(-step).as_matrix()
            grad[i, x] = (effective_potential(system, plus) - effective_potential(system, minus)) / (2 * h)
    return grad


@pytest.mark.parametrize("seed", range(8))
def test_residual_is_gradient_of_effective_potential(seed):
    rng = np.random.default_rng(seed)
    system = random_system(rng, 1 + seed % 5, chain=seed % 2 == 0)
    R = random_rotations(rng, system.n)
    g = torques(system, R)
    fd = fd_gradient(system, R)
    assert np.max(np.abs(g - fd)) <= 1e-6 * max(1.0, np.max(np.abs(g)))
    assert np.max(np.abs(g)) > 1e-3  # a random attitude is no equilibrium: the test can fail


def test_single_body_principal_attitudes_are_equilibria():
    rng = np.random.default_rng(3)
    system = random_system(rng, 1)
    R = principal_attitudes(system.inertias[0])[:, None]
    assert len(R) == 24
    assert np.all(relative_residual(system, R) < 1e-12)
    assert np.all(inertia_off_diagonality(system, R) < 1e-12)
    wrong = random_rotations(rng, 1, 4)
    assert np.all(relative_residual(system, wrong) > 1e-4)


def test_relative_residual_is_scale_free():
    rng = np.random.default_rng(5)
    system = random_system(rng, 3)
    R = random_rotations(rng, 3, 2)
    r1 = relative_residual(system, R)
    from nbody_eq.model import Body, Joint, System

    s = 7.0
    scaled = System("scaled", [Body(b.name, b.mass * s, b.inertia * s ** 3, None) for b in system.bodies],
                    [Joint(j.name, j.bodies, (j.points[0] * s, j.points[1] * s)) for j in system.joints])
    assert np.allclose(relative_residual(scaled, R), r1)
