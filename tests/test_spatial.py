"""The spatial family (issue 12): every isolated equilibrium, against independent evidence — the
residual of (2.3-1) and the finite-difference gradient of the tree-walk potential, a multi-start
Newton search on SO(3)ⁿ, the exact planar / collinear enumerators (§3.3, §3.6), the total-degree
homotopy, invariance under units.  PHCpack comparisons are in test_spatial_phc.py."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from oracles.newton import newton_critical_points
from oracles.potential import effective_potential
from scipy.spatial.transform import Rotation
from systems import random_rotations, random_system

from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria import FAMILIES
from nbody_eq.equilibria.enumerate import geometric_families, solve_system
from nbody_eq.equilibria.equivalence import cluster, features
from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual
from nbody_eq.equilibria.spatial import (
    attitudes,
    family_of,
    geometric_structure,
    spatial_equilibria,
    spatial_start,
    spatial_system,
    spin_axes,
    unknowns,
)
from nbody_eq.homotopy import solve_quadric_system
from nbody_eq.model import System

CONFIGS = Path(__file__).parent.parent / "configs"
PLANAR_AND_COLLINEAR = ("planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear")


def load(name):
    return System.from_config(load_config(CONFIGS / name))


_SOLVED: dict = {}


def solved(name, families=None):
    """solve_system of a config (no verdicts), computed once per test session."""
    key = (name, families)
    if key not in _SOLVED:
        _SOLVED[key] = solve_system(load(name), stability=False, families=families)
    return _SOLVED[key]


@pytest.fixture(scope="module")
def pair():
    """A random generic pair (general inertia axes, joint points off every principal plane)."""
    system = random_system(np.random.default_rng(1), 2)
    return system, spatial_equilibria(system, seed=0)


def fd_gradients(system, R, h=1e-6):
    """Central differences of the tree-walk potential under R_i -> R_i exp(ψ̃), (m, n, 3)."""
    m, n = R.shape[:2]
    grad = np.zeros((m, n, 3))
    for i in range(n):
        for a in range(3):
            step = np.zeros(3)
            step[a] = h
            Q = Rotation.from_rotvec(step).as_matrix()
            plus, minus = R.copy(), R.copy()
            plus[:, i] = R[:, i] @ Q
            minus[:, i] = R[:, i] @ Q.T
            grad[:, i, a] = (effective_potential(system, plus) - effective_potential(system, minus)) / (2 * h)
    return grad


def classes_of(system, R):
    return len(np.unique(cluster(features(system, R))))


# ----------------------------------------------------------------------------------------- generic pairs
def test_random_pair_hundreds_of_equilibria_complete(pair):
    system, res = pair
    assert res.family == "spatial" and res.complete, res.diagnostics
    cert = res.summary[0]["certificate"]
    assert cert["finite_regular"] + cert["singular"] + cert["diverging"] == cert["bezout"]
    assert cert["failed"] == 0 and cert["symmetry"] == 4
    assert cert["paths_tracked"] * 4 == cert["bezout"]
    assert len(res.rotations) >= 200
    assert classes_of(system, res.rotations) == len(res.rotations)  # triaxial, generic: one tuple per class
    # every attitude is a proper rotation
    R = res.rotations
    assert np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-12)
    assert np.allclose(np.linalg.det(R), 1.0)
    # the four half-turns of the whole system map the set to itself (SPEC §3)
    for D in (np.diag([1.0, -1, -1]), np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])):
        img = features(system, D @ R)
        dist = np.abs(img[:, None] - features(system, R)[None]).max(axis=2).min(axis=1)
        assert dist.max() < 1e-8


def test_every_equilibrium_verifies_and_has_zero_potential_gradient(pair):
    system, res = pair
    R = res.rotations
    assert relative_residual(system, R).max() < 1e-10
    assert inertia_off_diagonality(system, R).max() < 1e-9
    scale = np.max(np.abs(system.A))
    assert np.abs(fd_gradients(system, R)).max() / scale < 1e-7
    # and a random attitude does not
    Rr = random_rotations(np.random.default_rng(0), 2, 20)
    assert np.abs(fd_gradients(system, Rr)).max(axis=(1, 2)).min() / scale > 1e-3


def test_several_stable_and_every_class_has_a_verdict():
    system = random_system(np.random.default_rng(1), 2)
    result = solve_system(system, seed=0)
    assert result.complete
    assert len(result.equilibria) >= 200
    assert all(e.families == ("spatial",) for e in result.equilibria)  # no planar structure at all
    verdicts = Counter(e.verdict.value for e in result.equilibria)
    assert sum(verdicts.values()) == len(result.equilibria)
    assert verdicts["stable"] >= 4


@pytest.mark.slow
def test_multistart_newton_finds_nothing_outside_the_reported_set(pair):
    system, res = pair
    starts = random_rotations(np.random.default_rng(7), 2, 150)
    found, _ = newton_critical_points(system, starts, iters=40)
    assert len(found) > 100  # Newton converges from most starts
    fr, fn = features(system, res.rotations), features(system, found)
    dist = np.abs(fn[:, None] - fr[None]).max(axis=2).min(axis=1)
    assert dist.max() < 1e-6
    assert len(np.unique(cluster(fn))) > 0.3 * len(fr)  # and samples a good part of the set


@pytest.mark.slow
def test_parameter_homotopy_equals_total_degree(pair):
    system, res = pair
    _, fam = family_of(system)
    td = solve_quadric_system(spatial_system(fam.A_blocks()), spatial_start(2), seed=3)
    cert = td.certificate
    assert cert.complete and cert.bezout == 4096 and cert.paths_tracked == 1024
    assert cert.finite_regular == res.summary[0]["certificate"]["finite_regular"] == 960
    assert cert.diverging == 4096 - 960
    a, b = td.real_solutions, unknowns(res.rotations)
    assert len(a) == len(b)
    assert np.abs(a[:, None] - b[None]).max(axis=2).min(axis=1).max() < 1e-9


def test_unknowns_and_attitudes_are_inverse():
    R = random_rotations(np.random.default_rng(3), 3, 5)
    assert np.allclose(attitudes(unknowns(R)), R)


# ----------------------------------------------------------------------------------------- units
def _scaled_config(seed, k, j):
    """The random pair of ``seed`` with masses x 10^k and lengths x 10^j."""
    system = random_system(np.random.default_rng(seed), 2)
    ms, ls = 10.0**k, 10.0**j
    bodies = [{"name": b.name, "mass": b.mass * ms, "inertia": (b.inertia * ms * ls * ls).tolist()}
              for b in system.bodies]
    joints = [{"name": jt.name, "bodies": [system.bodies[jt.bodies[0]].name, system.bodies[jt.bodies[1]].name],
               "points": [(p * ls).tolist() for p in jt.points]} for jt in system.joints]
    return System.from_config(parse_config({"name": "scaled", "bodies": bodies, "joints": joints}))


@pytest.fixture(scope="module")
def unit_pair():
    system = _scaled_config(4, 0, 0)
    return spatial_equilibria(system, seed=0)


@settings(max_examples=1, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(k=st.integers(-8, 8), j=st.integers(-8, 8))
@example(k=8, j=-8)
@example(k=-8, j=8)
@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_answer_does_not_depend_on_units(unit_pair, k, j):
    scaled = spatial_equilibria(_scaled_config(4, k, j), seed=0)
    assert scaled.complete == unit_pair.complete is True
    c0, c1 = unit_pair.summary[0]["certificate"], scaled.summary[0]["certificate"]
    for key in ("finite_regular", "singular", "diverging", "failed"):
        assert c0[key] == c1[key]
    assert len(scaled.rotations) == len(unit_pair.rotations)
    a, b = unknowns(scaled.rotations), unknowns(unit_pair.rotations)
    assert np.abs(a[:, None] - b[None]).max(axis=2).min(axis=1).max() < 1e-8


# ----------------------------------------------------------------------------------------- the paper
@pytest.mark.parametrize("config,total,spatial_only", [("paper-3.3-all-branches.yaml", 144, 0),
                                                       ("paper-3.6-all-branches.yaml", 392, 240)])
def test_paper_union_is_planar_and_collinear_plus_spatial_without_duplicates(config, total, spatial_only):
    system = load(config)
    full = solved(config)
    exact = solved(config, PLANAR_AND_COLLINEAR)
    assert full.complete and exact.complete_searched and not exact.complete  # exact: spatial not searched
    assert len(full.equilibria) == total
    kinds = Counter("spatial-only" if e.families == ("spatial",) else "other" for e in full.equilibria)
    assert kinds["spatial-only"] == spatial_only
    assert kinds["other"] == len(exact.equilibria)  # the exact enumerators' classes, each once
    assert all(e.families == ("spatial",) or "spatial" not in e.families for e in full.equilibria)
    # the planar / collinear classes are the exact ones, no duplicate anywhere
    reps = np.array([e.rotations for e in full.equilibria])
    assert len(np.unique(cluster(features(system, reps)))) == len(reps)
    other = np.array([e.rotations for e in full.equilibria if e.families != ("spatial",)])
    ex = np.array([e.rotations for e in exact.equilibria])
    dist = np.abs(features(system, other)[:, None] - features(system, ex)[None]).max(axis=2)
    assert dist.min(axis=1).max() < 1e-7 and dist.min(axis=0).max() < 1e-7
    # and the spatial-only ones are fully 3-D
    only = np.array([e.rotations for e in full.equilibria if e.families == ("spatial",)]).reshape(-1, 2, 3, 3)
    if len(only):
        assert not geometric_families(system, only)[:, 1:5].any()
        assert all(s is None for s in geometric_structure(system, only))


@pytest.mark.parametrize("name", ["paper-3.3", "paper-3.6"])
def test_paper_branch_configs_have_the_same_equilibria_in_all(name):
    # with `normal` the planar families keep one branch; the spatial family still finds everything, and
    # what lies on the excluded planar branches is left out with a note (the user's choice)
    one = solved(f"{name}.yaml")
    every = solved(f"{name}-all-branches.yaml")
    assert one.complete
    spatial = [e for e in every.equilibria if e.families == ("spatial",)]
    assert sum(e.families == ("spatial",) for e in one.equilibria) == len(spatial)
    assert len(one.equilibria) < len(every.equilibria)
    assert any("`normal`s exclude" in n for n in one.notes)


# ----------------------------------------------------------------------------------------- free spins
def _spinner_pair(tank_points):
    return System.from_config(parse_config({
        "name": "spin", "bodies": [{"name": "bus", "mass": 50.0, "shape": {"box": [2.0, 1.5, 1.0]}},
                                   {"name": "tank", "mass": 20.0, "shape": {"cylinder": {"radius": 0.4,
                                                                                         "length": 3.0}}}],
        "joints": [{"bodies": ["bus", "tank"], "points": [[1.0, 0.3, 0.2], tank_points]}]}))


@pytest.mark.slow
def test_free_spinner_reported_once_per_class_and_no_path_lost():
    system = _spinner_pair([-1.5, 0, 0])
    assert len(spin_axes(system, 1)) == 1 and len(spin_axes(system, 0)) == 0
    res = spatial_equilibria(system, seed=0)
    assert res.complete, res.diagnostics
    cert = res.summary[0]["certificate"]
    # the spin is broken for the solve (isolated, regular ends), every solution projected back
    assert cert["failed"] == 0 and cert["spin_broken"] > 0 and cert["singular_unexplained"] == 0
    assert cert["finite_regular"] == cert["bezout"]
    assert any("turn(s) freely" in note and "projected back" in note for note in res.notes)
    R = res.rotations
    assert relative_residual(system, R).max() < 1e-10
    assert classes_of(system, R) == len(R)
    # the Newton oracle finds no class outside the reported ones
    found, _ = newton_critical_points(system, random_rotations(np.random.default_rng(2), 2, 80))
    dist = np.abs(features(system, found)[:, None] - features(system, R)[None]).max(axis=2).min(axis=1)
    assert len(found) > 30 and dist.max() < 1e-6
    # and the classes: continuous multiplicity (the spin), one class per reported tuple
    from nbody_eq.equilibria.equivalence import multiplicity

    assert multiplicity(system) == "continuous"


def test_sphere_with_its_point_at_the_centre_is_a_free_body():
    system = System.from_config(parse_config({
        "name": "ball", "bodies": [{"name": "bus", "mass": 50.0, "shape": {"box": [2.0, 1.5, 1.0]}},
                                   {"name": "ball", "mass": 20.0, "shape": {"sphere": {"radius": 0.4}}}],
        "joints": [{"bodies": ["bus", "ball"], "points": [[1.0, 0.3, 0.2], [0, 0, 0]]}]}))
    assert len(spin_axes(system, 1)) == 3
    res = spatial_equilibria(system, seed=0)
    assert res.complete, res.diagnostics
    # the bus turns about the joint as a single body would: principal axes of its augmented inertia
    assert len(res.rotations) == 24
    assert relative_residual(system, res.rotations).max() < 1e-10


# ----------------------------------------------------------------------------------------- scope
def test_scope_notes_and_limits():
    big = random_system(np.random.default_rng(0), 4)
    res = spatial_equilibria(big)
    assert len(res.rotations) == 0 and res.complete and not res.summary
    assert res.notes == ["spatial: not searched, n = 4 > 3 (2^(6n) = 16777216 paths); only the planar and "
                         "collinear families were enumerated"]
    one = random_system(np.random.default_rng(0), 1)
    assert "n = 1" in spatial_equilibria(one).notes[0]
    with pytest.raises(ValueError):
        spatial_equilibria(big, method="magic")


def test_registered_family_and_progress_on_the_callback_only(capsys):
    assert "spatial" in FAMILIES
    system = random_system(np.random.default_rng(2), 2)
    messages = []
    res = spatial_equilibria(system, progress=messages.append)
    assert res.complete and messages and all(m.startswith("spatial n = 2") for m in messages)
    out = capsys.readouterr()
    assert out.out == "" and out.err == ""
    assert any(n.startswith("spatial: searched (n = 2 <= 3)") for n in res.notes)


def test_unexplained_singular_endpoints_leave_the_family_incomplete(monkeypatch):
    """A singular endpoint that is neither a spin nor planar must not be called complete."""
    import nbody_eq.equilibria.spatial as spatial
    from nbody_eq.homotopy import solve_quadric_system as real_solve

    system = random_system(np.random.default_rng(1), 2)

    def fake(qs, start, **kw):
        res = real_solve(qs, start, **kw)
        x = res.real_solutions[:1].astype(complex)  # pretend one regular end was singular
        return type(res)(res.real_solutions[1:], res.complex_solutions, res.singular_real, x,
                         res.certificate, res.residuals[1:])

    monkeypatch.setattr(spatial, "solve_quadric_system", fake)
    res = spatial.spatial_equilibria(system, method="parameter")  # no total-degree fallback
    assert not res.complete
    assert any("neither free spins nor planar" in d for d in res.diagnostics)


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_planar_continuum_makes_explained_singular_endpoints():
    """At the two-body condition after (3.3-5) the special class has a one-parameter planar family:
    for the spatial system its points are singular endpoints, left to the planar enumerator."""
    from scipy.optimize import brentq

    from nbody_eq.equilibria.planar import branches, special_matrix

    def boxes(x):
        return System.from_config(parse_config({
            "bodies": [{"name": "box1", "mass": 32.0, "shape": {"box": [8, 4, 1]}},
                       {"name": "plate", "mass": 18.0, "shape": {"box": [0.5, 8, 4]}}],
            "joints": [{"bodies": ["box1", "plate"], "points": [[4, 0, 0], [x, 0, 0]]}]}))

    def det(x):
        s = boxes(x)
        return np.linalg.det(special_matrix(s, [b for b in branches(s, "planar-x1x2")[0]
                                                if b.placements[0].label == "+e3"
                                                and b.placements[1].label == "+e3"][0]))

    x0 = brentq(det, -5.0, -4.4, xtol=1e-14)
    system = boxes(x0)
    res = spatial_equilibria(system, seed=0)
    cert = res.summary[0]["certificate"]
    assert res.complete and cert["singular"] > 0 and cert["singular_unexplained"] == 0
    assert set(cert["singular_explained"]) <= {"planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear"}
    assert any("planar structure" in note for note in res.notes)
    full = solve_system(system, stability=False)
    assert full.complete and any(c.details.get("dimension") == 1 for c in full.continua)


# ----------------------------------------------------------------------------------------- three bodies
@pytest.mark.slow
def test_random_triple_complete_and_verified():
    system = random_system(np.random.default_rng(5), 3)
    res = spatial_equilibria(system, seed=0)
    assert res.complete, res.diagnostics
    cert = res.summary[0]["certificate"]
    assert cert["finite_regular"] + cert["singular"] + cert["diverging"] == cert["bezout"]
    assert cert["failed"] == 0 and cert["paths_tracked"] * 4 == cert["bezout"]
    R = res.rotations
    assert len(R) > 1000 and classes_of(system, R) == len(R)
    assert relative_residual(system, R).max() < 1e-10
    assert np.abs(fd_gradients(system, R[:200])).max() / np.max(np.abs(system.A)) < 1e-7
    found, _ = newton_critical_points(system, random_rotations(np.random.default_rng(1), 3, 60), iters=40)
    dist = np.abs(features(system, found)[:, None] - features(system, R)[None]).max(axis=2).min(axis=1)
    assert len(found) > 20 and dist.max() < 1e-6


@pytest.mark.long
@pytest.mark.parametrize("config, certified", [("chain-3.yaml", True), ("dumbbell.yaml", True),
                                               ("cylinder-chain.yaml", True), ("hinged-panels.yaml", False)])
def test_three_body_configs_union_without_duplicates(config, certified):
    """Half a minute to minutes each.  These special-class chains have planar structure: 512 of the
    38,912 parameter paths go to infinity (x_0 ~ (1 - t)^2, the step size dies in round-off), counted as
    diverging by the Cauchy-loop endgame, so chain-3 and cylinder-chain are certified complete.  The
    dumbbell (two free spinners, solved spin-broken) is certified too: its 532 ends at |x| ~ 1e8 and
    beyond, whose steps die just outside the stall zone, are counted by endgame rule 4 (numerically at
    infinity and receding).  hinged-panels (a heavy bus, two mirror-image panels: 476 singular endpoints,
    and paths that reach |x| ~ 1e8 long before t = 1, where the step size dies) must say it is not."""
    system = load(config)
    full = solve_system(system, spatial=True, stability=False)
    exact = solved(config, PLANAR_AND_COLLINEAR)
    spatial = next(row for row in full.summary if row.family == "spatial")
    if certified:
        assert full.complete and spatial.complete, full.diagnostics
        cert = spatial.certificate
        assert cert["failed"] == 0 and cert["finite_regular"] + cert["diverging"] == cert["bezout"]
    if not full.complete:
        assert any(d.startswith("spatial: not certified complete") for d in full.diagnostics), full.diagnostics
        assert exact.complete_searched
    reps = np.array([e.rotations for e in full.equilibria])
    assert len(np.unique(cluster(features(system, reps)))) == len(reps)
    assert relative_residual(system, reps).max() < 1e-9
    other = [e for e in full.equilibria if e.families != ("spatial",)]
    assert len(other) == len(exact.equilibria)


# ----------------------------------------------------------------------------------------- scales
def _bus_and(small: dict, points) -> System:
    return System.from_config(parse_config({
        "name": "bus+small", "bodies": [{"name": "bus", "mass": 1000.0, "shape": {"box": [3.0, 2.5, 2.0]}},
                                        dict(small, name="small")],
        "joints": [{"bodies": ["bus", "small"], "points": points}]}))


def test_a_body_attached_at_its_centre_is_decoupled_exactly():
    system = _bus_and({"mass": 0.1, "inertia": [2e-4, 4e-4, 5e-4]}, [[1.0, 0.3, 0.2], [0, 0, 0]])
    res = spatial_equilibria(system)
    assert res.complete and len(res.rotations) == 24 * 24  # bus alone (3.1) x sensor alone (3.1)
    assert any("attached at its CM" in n for n in res.notes)
    assert relative_residual(system, res.rotations).max() < 1e-10


@pytest.mark.slow
def test_two_nearby_roots_next_to_a_pitchfork_are_not_confused():
    """1e-4 beside the pitchfork of paper-3.6 (j1's point y = 1.8208679…) two real solutions lie 6e-3
    apart; paths heading for them used to stop early ("settled") near t = 1 and Newton then chose the
    wrong root of the pair, in every re-track and every bent parameter path: the parameter homotopy was
    never clean and each solve there fell back to total degree.  Re-tracking without the early stop
    finds both; the set is total degree's."""
    text = (CONFIGS / "paper-3.6-all-branches.yaml").read_text()
    assert "[[4, 2, 0]" in text
    system = System.from_config(parse_config(yaml.safe_load(text.replace("[[4, 2, 0]", "[[4, 1.82076792, 0]"))))
    res = spatial_equilibria(system, method="parameter")
    assert res.complete, res.diagnostics
    assert not any("path jumping" in n or "not clean" in n for n in res.notes), res.notes
    td = spatial_equilibria(system, method="total-degree")
    assert len(res.rotations) == len(td.rotations) == 408  # tuples, the planar ones among them
    ours, theirs = features(system, res.rotations), features(system, td.rotations)
    assert np.abs(ours[:, None] - theirs[None]).max(axis=2).min(axis=1).max() < 1e-9


@pytest.mark.slow
def test_a_small_appendage_falls_back_to_total_degree_when_needed():
    system = _bus_and({"mass": 0.2, "shape": {"box": [0.1, 0.08, 0.05]}},
                      [[1.5, 0.3, 0.2], [0.05, 0.02, 0.01]])
    res = spatial_equilibria(system)
    assert res.complete, res.diagnostics
    td = spatial_equilibria(system, method="total-degree")
    assert len(res.rotations) == len(td.rotations) > 100
    a, b = unknowns(res.rotations), unknowns(td.rotations)
    assert np.abs(a[:, None] - b[None]).max(axis=2).min(axis=1).max() < 1e-9
    found, _ = newton_critical_points(system, random_rotations(np.random.default_rng(4), 2, 100), iters=40)
    ours = features(system, res.rotations)
    dist = np.abs(features(system, found)[:, None] - ours[None]).max(axis=2)
    # Newton converges slowly in the appendage's coordinates (1e-6 .. 1e-4 here): every point it finds
    # must still be unmistakably one of ours, far closer to it than any two of ours are to each other
    sep = np.abs(ours[:, None] - ours[None]).max(axis=2)
    np.fill_diagonal(sep, np.inf)
    assert dist.min(axis=1).max() < min(1e-3, 0.01 * sep.min())
