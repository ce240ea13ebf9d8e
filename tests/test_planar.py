"""Planar families: the branch machinery, the special class's 2^n linear systems, continua."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq
from systems import random_system

from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.equilibria.equivalence import classes
from nbody_eq.equilibria.planar import (
    attitudes,
    branches,
    planar_equilibria,
    polynomial_system,
    special_class_sines,
    special_matrix,
)
from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual, torques
from nbody_eq.model import System

CONFIGS = Path(__file__).parent.parent / "configs"
PUBLISHED_3_3 = [(90, 90), (90, -90), (-90, 90), (-90, -90), (0, 0), (0, 180), (180, 0), (180, 180),
                 (90, -73.5), (90, -106.5), (-90, 73.5), (-90, 106.5), (-26.3, 90), (-153.7, 90),
                 (26.3, -90), (153.7, -90)]


def family_counts(result):
    return Counter(f for e in result.equilibria for f in e.families)


def load(name):
    return System.from_config(load_config(CONFIGS / name))


def test_paper_3_3_branch_gives_exactly_the_16_published_solutions():
    result = solve_system(load("paper-3.3.yaml"), stability=False)
    x1x2 = [e for e in result.equilibria if "planar-x1x2" in e.families]
    assert len(x1x2) == 16

    def wrap(a):
        a = (a + 180.0) % 360.0 - 180.0
        return 180.0 if abs(a + 180.0) < 0.05 else a

    got = sorted(tuple(wrap(float(np.degrees(np.arctan2(e.rotations[i][1, 0], e.rotations[i][0, 0]))))
                       for i in range(2)) for e in x1x2)
    want = sorted(tuple(wrap(a) for a in pair) for pair in PUBLISHED_3_3)
    assert np.allclose(got, want, atol=0.1)
    for e in x1x2:  # the paper's branch: both e3 along +x3
        assert np.allclose(e.rotations[:, :, 2], [[0, 0, 1], [0, 0, 1]])


def test_paper_3_3_all_branches_counts():
    result = solve_system(load("paper-3.3-all-branches.yaml"), stability=False)
    counts = family_counts(result)
    assert counts["planar-x1x2"] == 64
    assert counts["planar-x1x3"] == 64
    assert counts["collinear"] == 48


def test_every_reported_equilibrium_verifies_and_no_two_are_equivalent():
    result = solve_system(load("paper-3.3-all-branches.yaml"), stability=False)
    R = np.array([e.rotations for e in result.equilibria])
    assert np.all(relative_residual(result.system, R) < 1e-9)
    assert np.all(inertia_off_diagonality(result.system, R) < 1e-9)
    labels, reps = classes(result.system, R)
    assert len(reps) == len(R)


@pytest.mark.parametrize("family", ["planar-x1x2", "planar-x1x3", "planar-x2x3"])
@pytest.mark.parametrize("seed", range(4))
def test_polynomial_system_is_the_torque_along_the_normal(family, seed):
    """x^T P_i x equals n_i . residual of (2.3-1) at random angles; the in-plane torques vanish."""
    rng = np.random.default_rng(seed)
    system = random_system(rng, 2 + seed % 3, special=seed % 2 == 0, planar=seed % 2 == 1)
    branch_list, _ = branches(system, family)
    assert branch_list
    br = branch_list[int(rng.integers(len(branch_list)))]
    P = polynomial_system(system, br)
    phi = rng.uniform(0, 2 * np.pi, (5, system.n))
    c, s = np.cos(phi), np.sin(phi)
    x = np.stack([c, s], axis=-1).reshape(5, -1)
    R = attitudes(br, c, s)
    tq = torques(system, R)
    normals = np.array([pl.normal for pl in br.placements])
    along = np.einsum("mix,ix->mi", tq, normals)
    assert np.allclose(np.einsum("ma,iab,mb->mi", x, P, x), along, atol=1e-9 * np.abs(tq).max())
    in_plane = tq - along[..., None] * normals
    assert np.abs(in_plane).max() <= 1e-9 * np.abs(tq).max()


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("family", ["planar-x1x2", "planar-x1x3"])
def test_special_class_solutions_solve_the_polynomial_system(seed, family):
    rng = np.random.default_rng(100 + seed)
    system = random_system(rng, 2 + seed % 4, special=True, chain=seed % 2 == 0)
    result = planar_equilibria(system, family)
    assert result.complete
    R = result.rotations
    assert len(R) > 0
    assert np.all(relative_residual(system, R) < 1e-9)
    assert np.all(inertia_off_diagonality(system, R) < 1e-9)


def test_special_class_count_matches_newton_from_a_dense_grid():
    """Independent check that nothing is missed: Newton on the polynomial system from a grid of starts."""
    rng = np.random.default_rng(7)
    system = random_system(rng, 2, special=True)
    br = branches(system, "planar-x1x2")[0][0]
    c, s, _ = special_class_sines(special_matrix(system, br))
    np.arctan2(s, c)
    P = polynomial_system(system, br)

    def f(phi):
        x = np.array([np.cos(phi[0]), np.sin(phi[0]), np.cos(phi[1]), np.sin(phi[1])])
        return np.array([x @ P[0] @ x, x @ P[1] @ x])

    from scipy.optimize import fsolve

    found = []
    for a in np.linspace(-np.pi, np.pi, 37):
        for b in np.linspace(-np.pi, np.pi, 37):
            sol, info, ier, _ = fsolve(f, [a, b], full_output=True, xtol=1e-13)
            if ier == 1 and np.abs(f(sol)).max() < 1e-9:
                found.append(np.angle(np.exp(1j * sol)))
    found = np.array(found)
    exact_cs = np.stack([c, s], axis=-1)  # (m, n, 2)
    found_cs = np.stack([np.cos(found), np.sin(found)], axis=-1)
    dist = np.abs(found_cs[:, None] - exact_cs[None]).max(axis=(2, 3))  # (found, exact)
    assert np.all(dist.min(axis=1) < 1e-6), "Newton found a solution the exact method missed"
    assert np.all(dist.min(axis=0) < 1e-6), "an exact solution no Newton start reaches"


def two_box_system(x: float) -> System:
    return System.from_config(parse_config({
        "bodies": [{"name": "box1", "mass": 32.0, "shape": {"box": [8, 4, 1]}, "normal": [0, 0, 1]},
                   {"name": "plate", "mass": 18.0, "shape": {"box": [0.5, 8, 4]}, "normal": [0, 0, 1]}],
        "joints": [{"bodies": ["box1", "plate"], "points": [[4, 0, 0], [x, 0, 0]]}]}))


@pytest.mark.slow
def test_two_body_continuum_condition_after_3_3_5():
    """(K11-K22)(1) (K11-K22)(2) = A12,11^2 makes the sine system singular: a one-parameter family."""
    def det(x):
        s = two_box_system(x)
        return np.linalg.det(special_matrix(s, branches(s, "planar-x1x2")[0][0]))

    grid = np.linspace(-6.0, 6.0, 241)
    values = np.array([det(x) for x in grid])
    k = int(np.nonzero(np.sign(values[:-1]) != np.sign(values[1:]))[0][0])
    x0 = brentq(det, grid[k], grid[k + 1], xtol=1e-14)
    system = two_box_system(x0)
    K, A = system.augmented_inertia, system.A
    assert (K[0, 0, 0] - K[0, 1, 1]) * (K[1, 0, 0] - K[1, 1, 1]) == pytest.approx(A[0, 3] ** 2, rel=1e-9)
    result = planar_equilibria(system, "planar-x1x2")
    families = [c for c in result.continua
                if c["kind"] == "special-class linear family" and c["dimension"] == 1 and not c["fixed"]]
    assert families, result.continua
    # where the family meets a subset with cos = 0 the Jacobian is singular: such points are continuum
    # points (one rule with the homotopy), never isolated equilibria
    ends = [c for c in result.continua if c["kind"] == "singular endpoint"]
    for c in ends:
        R = attitudes(branches(system, "planar-x1x2")[0][0], np.array([c["point"]["c"]]),
                      np.array([c["point"]["s"]]))
        assert relative_residual(system, R)[0] < 1e-9
        assert not np.any(np.all(np.isclose(result.rotations, R[0], atol=1e-9), axis=(1, 2, 3)))
    cont = families[0]
    lo, hi = cont["range"][f"sin_phi[{cont['free'][0]}]"]
    assert -1 <= lo < hi <= 1
    assert cont["max_residual"] < 1e-9
    R = np.array(cont["samples"])
    assert np.all(relative_residual(system, R) < 1e-9)
    # and it really is a family: the samples differ
    assert np.abs(R[0] - R[-1]).max() > 1e-3
    # a slightly different joint point has no continuum
    assert not [c for c in planar_equilibria(two_box_system(x0 + 0.1), "planar-x1x2").continua
                if not c.get("fixed")]


def test_impossible_family_says_why():
    system = System.from_config(parse_config({
        "bodies": [{"name": "arm1", "mass": 1, "inertia": [1, 2, 2.5]},
                   {"name": "arm2", "mass": 1, "inertia": [1, 2, 2.5]},
                   {"name": "arm3", "mass": 1, "inertia": [1, 2, 2.5]}],
        "joints": [{"bodies": ["arm1", "arm2"], "points": [[1, 0, 0], [1, 1, 0]]},
                   {"bodies": ["arm2", "arm3"], "points": [[0, 0, 1], [-1, 0, 0]]}]}))
    result = planar_equilibria(system, "planar-x1x2")
    assert len(result.rotations) == 0 and result.complete
    assert any("arm2" in d and "impossible" in d for d in result.notes)


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_cylinder_box_chain_has_no_duplicates():
    system = System.from_config(parse_config({
        "bodies": [{"name": "rod", "mass": 5, "shape": {"cylinder": {"radius": 0.2, "length": 4}}},
                   {"name": "bus", "mass": 20, "shape": {"box": [2, 1.5, 1]}}],
        "joints": [{"bodies": ["rod", "bus"], "points": [[2, 0, 0], [-1, 0, 0]]}]}))
    result = solve_system(system, stability=False)
    R = np.array([e.rotations for e in result.equilibria])
    assert np.all(relative_residual(system, R) < 1e-9)
    _, reps = classes(system, R)
    assert len(reps) == len(R)
    assert all(e.multiplicity == "continuous" for e in result.equilibria)
    # nothing missing: a nearly axisymmetric rod is triaxial; its equilibria, seen with the true rod's
    # inertia, must collapse onto exactly the rod's classes
    from nbody_eq.equilibria.equivalence import cluster, features

    near = System.from_config(parse_config({
        "bodies": [{"name": "rod", "mass": 5, "inertia": [0.1, 6.7166666, 6.7166666 * (1 + 1e-7)]},
                   {"name": "bus", "mass": 20, "shape": {"box": [2, 1.5, 1]}}],
        "joints": [{"bodies": ["rod", "bus"], "points": [[2, 0, 0], [-1, 0, 0]]}]}))
    exact = System.from_config(parse_config({
        "bodies": [{"name": "rod", "mass": 5, "inertia": [0.1, 6.7166666, 6.7166666]},
                   {"name": "bus", "mass": 20, "shape": {"box": [2, 1.5, 1]}}],
        "joints": [{"bodies": ["rod", "bus"], "points": [[2, 0, 0], [-1, 0, 0]]}]}))
    near_R = np.array([e.rotations for e in solve_system(near, stability=False).equilibria])
    exact_result = solve_system(exact, stability=False)
    exact_R = np.array([e.rotations for e in exact_result.equilibria])
    limits = cluster(features(exact, near_R), tol=1e-5)
    assert limits.max() + 1 == len(exact_R)
    both = cluster(features(exact, np.concatenate([exact_R, near_R])), tol=1e-5)
    assert set(both[:len(exact_R)]) == set(both)


@pytest.mark.parametrize("family", ["planar-x1x2", "planar-x2x3"])
def test_turning_a_special_bodys_normal_over_gives_only_equivalent_tuples(family):
    """The enumerator keeps one sign of the normal of a body whose points lie on a principal line;
    solving the dropped sign explicitly finds nothing new."""
    import dataclasses

    from nbody_eq.equilibria.equivalence import cluster, features
    from nbody_eq.equilibria.planar import Branch
    from nbody_eq.homotopy import solve_planar_system

    system = load("paper-3.3-all-branches.yaml")
    reported = planar_equilibria(system, family).rotations
    flipped_all = []
    for br in branches(system, family)[0]:
        for k in range(system.n):
            placements = list(br.placements)
            placements[k] = dataclasses.replace(placements[k], normal=-placements[k].normal)
            flipped = Branch(family, tuple(placements))
            sols = solve_planar_system(polynomial_system(system, flipped)).real_solutions
            flipped_all.append(attitudes(flipped, sols[:, 0::2], sols[:, 1::2]))
    flipped_all = np.concatenate(flipped_all)
    assert np.all(relative_residual(system, flipped_all) < 1e-9)
    labels = cluster(features(system, np.concatenate([reported, flipped_all])))
    assert set(labels[len(reported):]) <= set(labels[:len(reported)])
