"""Issue 20, the model of the mechanism as built: kinematics as the issue defines them, V's gradient
against finite differences, U against the independent tree-walk potential (tests/oracles/potential)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nbody_eq.config import parse_config
from nbody_eq.model import System
from nbody_eq.model.as_built import Mechanism, State
from nbody_eq.model.so3 import rodrigues as axis_rotation
from tests.oracles.potential import effective_potential, positions_by_tree_walk


def mixed_system(seed: int) -> System:
    """Five bodies: a sprung built hinge, a built universal joint (a ⟂ C b), a built ball with
    springs, a joint not built; random inertias, points and rest angles."""
    rng = np.random.default_rng(seed)
    rot = Rotation.random(4, random_state=rng).as_matrix()
    bodies = [{"name": f"b{i}", "mass": float(rng.uniform(1, 3)),
               "inertia": [float(1 + 0.3 * i), 2.0, float(2.4 + 0.1 * i)]} for i in range(5)]
    b = np.array([0.0, 1.0, 0.0])
    a = rot[1] @ np.array([0.0, 0.0, 1.0])

    def pts():
        return rng.uniform(-1, 1, (2, 3)).tolist()

    joints = [
        {"bodies": ["b0", "b1"], "points": pts(), "type": "hinge", "axis": [1, 0.2, 0], "built": rot[0].tolist(),
         "stiffness": 0.7, "rest": 20},
        {"bodies": ["b2", "b1"], "points": pts(), "type": "universal", "axes": [a.tolist(), b.tolist()],
         "built": rot[1].tolist(), "stiffness": [0.3, 0.5], "rest": [10, -30]},
        {"bodies": ["b0", "b3"], "points": pts(), "built": rot[2].tolist(), "stiffness": [0.2, 0.4, 0.9]},
        {"bodies": ["b4", "b3"], "points": pts(), "type": "hinge", "axis": [0, 0, 1]},
    ]
    return System.from_config(parse_config({"bodies": bodies, "joints": joints}))


def random_states(mech: Mechanism, rng: np.random.Generator, m: int) -> State:
    return State(Rotation.random(m, random_state=rng).as_matrix(), rng.uniform(-3, 3, (m, mech.n_angles)),
                 Rotation.random(m * mech.n_balls, random_state=rng).as_matrix().reshape(m, mech.n_balls, 3, 3))


@pytest.mark.parametrize("seed", [0, 1])
def test_kinematics_as_the_issue_defines_them(seed: int) -> None:
    system = mixed_system(seed)
    mech = Mechanism(system)
    state = random_states(mech, np.random.default_rng(seed), 3)
    R = mech.attitudes(state)
    hinge, universal = system.joints[0], system.joints[1]
    t = state.angles
    for e in range(3):
        rel = R[e, 0].T @ R[e, 1]
        assert np.allclose(rel, axis_rotation(hinge.axes[0], t[e, 0]) @ hinge.built, atol=1e-12)
        rel = R[e, 2].T @ R[e, 1]
        expected = axis_rotation(universal.axes[0], t[e, 1]) @ universal.built @ axis_rotation(universal.axes[1],
                                                                                                t[e, 2])
        assert np.allclose(rel, expected, atol=1e-12)
    back = mech.state_from_attitudes(R)
    assert np.allclose(mech.attitudes(back), R, atol=1e-12)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gravity_is_the_tree_walk_potential(seed: int) -> None:
    system = mixed_system(seed)
    mech = Mechanism(system)
    state = random_states(mech, np.random.default_rng(10 + seed), 6)
    difference = mech.gravity(state) - effective_potential(system, mech.attitudes(state))
    scale = np.abs(effective_potential(system, mech.attitudes(state))).max()
    assert np.ptp(difference) < 1e-10 * scale  # equal up to a constant


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_gradient_against_finite_differences(seed: int) -> None:
    system = mixed_system(seed)
    mech = Mechanism(system)
    state = random_states(mech, np.random.default_rng(20 + seed), 4)
    g = mech.gradient(state)
    h = 1e-6
    fd = np.zeros_like(g)
    for c in range(mech.dim):
        dq = np.zeros((len(state), mech.dim))
        dq[:, c] = h
        fd[:, c] = (mech.potential(mech.retract(state, dq)) - mech.potential(mech.retract(state, -dq))) / (2 * h)
    assert np.max(np.abs(fd - g)) < 1e-7 * np.max(np.abs(g))
    # the spring's part is restoring: at its rest with the gravity of a point mass nothing but U remains
    assert np.any(np.abs(mech.spring_torques(state)) > 0)


def test_axes_map_is_the_velocity_of_the_bodies() -> None:
    """φ = N q: a small tangent step turns every body by N dq (orbit axes), to first order."""
    system = mixed_system(3)
    mech = Mechanism(system)
    rng = np.random.default_rng(3)
    state = random_states(mech, rng, 2)
    dq = 1e-7 * rng.normal(size=(2, mech.dim))
    R0, R1 = mech.attitudes(state), mech.attitudes(mech.retract(state, dq))
    W = np.einsum("nixy,nizy->nixz", R1, R0) - np.eye(3)  # ≈ φ̃ per body
    phi = np.stack([W[..., 2, 1], W[..., 0, 2], W[..., 1, 0]], axis=-1).reshape(2, -1)
    assert np.allclose(phi, np.einsum("nac,nc->na", mech.axes_map(state), dq), atol=1e-12)
    # and the joint points coincide: the CMs are those of the tree walk
    assert np.allclose(system.cm_positions(R0), positions_by_tree_walk(system, R0), atol=1e-12)
