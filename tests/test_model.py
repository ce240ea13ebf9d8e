"""Derived quantities of SPEC §2 against independent constructions and the paper's numbers."""

from pathlib import Path

import numpy as np
import pytest
from oracles.potential import positions_by_tree_walk
from systems import random_rotations, random_system

from nbody_eq.config import load_config
from nbody_eq.model import System

CONFIGS = Path(__file__).parent.parent / "configs"


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("chain", [True, False])
def test_path_matrix_inverts_incidence(seed, chain):
    system = random_system(np.random.default_rng(seed), 2 + seed, chain=chain)
    T, S = system.path_matrix, system.incidence
    assert np.array_equal(T @ S, np.eye(system.n - 1))


@pytest.mark.parametrize("seed", range(6))
def test_mass_weighted_B_vanish(seed):
    system = random_system(np.random.default_rng(seed), 2 + seed)
    assert np.allclose(np.einsum("k,ikx->ix", system.masses, system.B), 0, atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_satz6_cm_positions_match_tree_walk(seed):
    rng = np.random.default_rng(seed)
    system = random_system(rng, 2 + seed)
    R = random_rotations(rng, system.n, 5)
    assert np.allclose(system.cm_positions(R), positions_by_tree_walk(system, R), atol=1e-12)


@pytest.mark.parametrize("seed", range(6))
def test_augmented_inertia_is_parallel_axis_sum(seed):
    """K(i): body i plus, at each joint point, the mass beyond it, about the barycentre."""
    system = random_system(np.random.default_rng(seed), 2 + seed)

    def steiner(mass, r):
        return mass * (r @ r * np.eye(3) - np.outer(r, r))

    for i in range(system.n):
        b = system.barycentres[i]
        K = system.inertias[i] + steiner(system.masses[i], -b)
        for a in system.joints_of[i]:
            beyond = sum(system.masses[k] for k in range(system.n) if k != i and system.via_joint[i, k] == a)
            K = K + steiner(beyond, system.joints[a].point_on(i) - b)
        assert np.allclose(system.augmented_inertia[i], K, atol=1e-12)
        # the augmented body has the total mass, centred at its barycentre
        moment = system.masses[i] * np.zeros(3) + sum(
            system.mass_beyond(i, a) * system.joints[a].point_on(i) for a in system.joints_of[i])
        assert np.allclose(moment / system.total_mass, b)


def test_A_is_symmetric_with_K_on_the_diagonal():
    system = random_system(np.random.default_rng(7), 5)
    assert np.allclose(system.A, system.A.T)
    for i in range(system.n):
        assert np.allclose(system.A[3 * i:3 * i + 3, 3 * i:3 * i + 3], system.augmented_inertia[i])


def test_paper_section_3_3_numbers():
    """SPEC §2 (verified): K11(1)=45.333, K22(1)=357.653, K11(2)=15.000, K22(2)=159.180, A12,11=-138.240."""
    system = System.from_config(load_config(CONFIGS / "paper-3.3.yaml"))
    K = system.augmented_inertia
    assert K[0, 0, 0] == pytest.approx(45.333, abs=5e-4)
    assert K[0, 1, 1] == pytest.approx(357.653, abs=5e-4)
    assert K[1, 0, 0] == pytest.approx(15.000, abs=5e-4)
    assert K[1, 1, 1] == pytest.approx(159.180, abs=5e-4)
    assert system.A[0, 3] == pytest.approx(-138.240, abs=5e-4)
