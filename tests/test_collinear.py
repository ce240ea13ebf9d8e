"""Collinear equilibria (3.7): fictitious bodies, folded chains, lines that are not principal axes."""

import numpy as np
import pytest
from systems import random_system

from nbody_eq.config import parse_config
from nbody_eq.equilibria.collinear import collinear_equilibria
from nbody_eq.equilibria.enumerate import geometric_families
from nbody_eq.equilibria.equivalence import classes
from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual
from nbody_eq.model import System


@pytest.mark.parametrize("n", [2, 3, 4])
@pytest.mark.parametrize("chain", [True, False])
def test_special_chain_has_3_times_4_to_the_n_classes(n, chain):
    system = random_system(np.random.default_rng(n), n, special=True, chain=chain)
    result = collinear_equilibria(system)
    R = result.rotations
    assert result.complete
    assert np.all(relative_residual(system, R) < 1e-9)
    assert np.all(inertia_off_diagonality(system, R) < 1e-9)
    assert geometric_families(system, R)[:, 4].all()  # every one is collinear, checked geometrically
    _, reps = classes(system, R)
    assert len(reps) == len(R) == 3 * 4**n


def diagonal_pair(second_line_principal: bool) -> System:
    u = np.array([1.0, 1.0, 0.0]) / np.sqrt(2)
    p2 = [-1.5, 0.0, 0.0] if second_line_principal else (-1.5 * u).tolist()
    return System.from_config(parse_config({
        "bodies": [{"name": "a", "mass": 2.0, "inertia": [1.0, 2.0, 2.5]},
                   {"name": "b", "mass": 2.0, "inertia": [1.0, 2.0, 2.5]}],
        "joints": [{"bodies": ["a", "b"], "points": [(1.5 * u).tolist(), p2]}]}))


def test_identical_bodies_on_a_non_principal_line_find_their_matching_equilibria():
    system = diagonal_pair(second_line_principal=False)
    result = collinear_equilibria(system)
    R = result.rotations
    assert len(R) > 0
    assert np.all(relative_residual(system, R) < 1e-9)
    assert np.all(inertia_off_diagonality(system, R) < 1e-9)
    assert geometric_families(system, R)[:, 4].all()
    # the line is not along an orbit axis: it is a genuine match across bodies
    cms = system.cm_positions(R)
    pts = np.concatenate([cms, (cms[:, 0] + R[:, 0] @ system.joints[0].points[0])[:, None]], axis=1)
    far = pts[np.arange(len(R)), np.argmax(np.linalg.norm(pts, axis=2), axis=1)]
    direction = far / np.linalg.norm(far, axis=1)[:, None]
    assert np.all(np.abs(direction).max(axis=1) < 1 - 1e-6)


def test_non_principal_line_and_ordinary_body_have_none_and_say_why():
    system = diagonal_pair(second_line_principal=True)
    result = collinear_equilibria(system)
    assert len(result.rotations) == 0
    assert result.complete
    assert any("a" in d and "principal" in d for d in result.notes)


def test_bodies_off_a_line_make_collinear_impossible():
    system = random_system(np.random.default_rng(3), 3)
    result = collinear_equilibria(system)
    assert len(result.rotations) == 0
    assert any("impossible" in d for d in result.notes)
