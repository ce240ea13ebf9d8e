"""Interference of shaped bodies (issue 13): the pairwise tests against brute-force point sampling on
random box / cylinder / sphere pairs, joints that touch, folded configurations found by geometry."""

from __future__ import annotations

import itertools
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.equilibria.interference import feasible, interference, overlap_depth
from nbody_eq.model import System
from nbody_eq.model.shapes import PRISM_SIDES, Shape, ShapeKind
from nbody_eq.stability import Verdict

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
KINDS = ("box", "cylinder", "sphere")


def random_shape(rng: np.random.Generator, kind: str) -> Shape:
    if kind == "box":
        return Shape.from_config({"box": rng.uniform(0.3, 2.0, 3).tolist()})
    if kind == "cylinder":
        return Shape.from_config({"cylinder": {"radius": rng.uniform(0.15, 1.0), "length": rng.uniform(0.3, 3.0)}})
    return Shape.from_config({"sphere": {"radius": rng.uniform(0.15, 1.0)}})


def sample_inside(rng: np.random.Generator, shape: Shape, count: int) -> np.ndarray:
    """Uniform points inside the solid (body axes), by rejection from its bounding box."""
    h = np.asarray(shape.half)
    pts = rng.uniform(-h, h, (3 * count, 3))
    return pts[shape.contains(pts)][:count]


def brute_force(rng, A, RA, cA, B, RB, cB, count=6000) -> float:
    """The deepest common point found by sampling each solid: min of its depths in A and in B
    (-inf when no sample lies in both)."""
    best = -np.inf
    for (S, RS, cS), (T, RT, cT) in (((A, RA, cA), (B, RB, cB)), ((B, RB, cB), (A, RA, cA))):
        p = sample_inside(rng, S, count)
        q = (p @ RS.T + cS - cT) @ RT  # in T's axes
        inside = T.contains(q)
        if inside.any():
            best = max(best, float(np.minimum(S.depth(p[inside]), T.depth(q[inside])).max()))
    return best


@pytest.mark.parametrize("kinds", list(itertools.combinations_with_replacement(KINDS, 2)))
def test_against_point_sampling(kinds):
    """Random placements, about half overlapping.  Reported overlap ⇒ sampling finds a common point
    (when the reported depth is not tiny); a common point deeper than what the test may miss (a
    cylinder's prism sag) ⇒ reported."""
    rng = np.random.default_rng(3 * KINDS.index(kinds[0]) + KINDS.index(kinds[1]))
    outcomes = Counter()
    for _ in range(50):
        A, B = random_shape(rng, kinds[0]), random_shape(rng, kinds[1])
        RA, RB = Rotation.random(2, random_state=rng).as_matrix()
        direction = rng.normal(size=3)
        cB = direction / np.linalg.norm(direction) * rng.uniform(0.2, 1.2) * (A.bounding_radius + B.bounding_radius)
        cA = np.zeros(3)
        depth = float(overlap_depth(A, RA[None], cA[None], B, RB[None], cB[None])[0])
        sampled = brute_force(rng, A, RA, cA, B, RB, cB)
        sag = max((s.radius * (1 - np.cos(np.pi / PRISM_SIDES)) for s in (A, B) if s.kind is ShapeKind.CYLINDER),
                  default=0.0)
        small = min(min(A.half), min(B.half))
        if sampled > sag + 1e-9:  # a real overlap deeper than the test may miss
            assert depth > 0, (kinds, depth, sampled)
        if depth > 0.05 * small:  # a reported overlap of some size: the samples find it
            assert sampled > -np.inf, (kinds, depth)
        if depth <= 0:
            assert sampled <= sag + 1e-9
        outcomes["overlap" if depth > 0 else "apart"] += 1
    assert outcomes["overlap"] >= 10 and outcomes["apart"] >= 10, outcomes


def test_exact_cases():
    """Boxes and spheres exactly: face to face at a gap, touching, overlapping by a known depth."""
    E = np.eye(3)[None]
    box = Shape.from_config({"box": [2.0, 2.0, 2.0]})
    ball = Shape.from_config({"sphere": {"radius": 0.5}})
    rod = Shape.from_config({"cylinder": {"radius": 0.5, "length": 4.0}})
    at = lambda x: np.array([[x, 0.0, 0.0]])  # noqa: E731
    assert np.isclose(overlap_depth(box, E, at(0), box, E, at(1.9))[0], 0.1)
    assert np.isclose(overlap_depth(box, E, at(0), box, E, at(2.0))[0], 0.0, atol=1e-15)
    assert overlap_depth(box, E, at(0), box, E, at(2.1))[0] < 0
    assert np.isclose(overlap_depth(box, E, at(0), ball, E, at(1.4))[0], 0.1)
    assert np.isclose(overlap_depth(ball, E, at(0), ball, E, at(0.8))[0], 0.2)
    assert np.isclose(overlap_depth(rod, E, at(0), ball, E, at(2.3))[0], 0.2)  # sphere at the rod's end
    # a box corner into a cylinder's side: the 45° turned box reaches 1 + √2 - 1 ... from its centre
    turn = Rotation.from_euler("x", 45, degrees=True).as_matrix()[None]
    d = overlap_depth(rod, E, np.zeros((1, 3)), box, turn, np.array([[0, 0, 0.5 + np.sqrt(2) - 0.1]]))[0]
    assert 0 < d <= 0.1 + 1e-12 and d > 0.1 - 0.5 * (1 - np.cos(np.pi / PRISM_SIDES)) - 1e-12


def two_bodies(a: dict, b: dict, pa, pb) -> System:
    return System.from_config(parse_config({"name": "two", "bodies": [{"name": "a", "mass": 1.0, **a},
                                                                      {"name": "b", "mass": 1.0, **b}],
                                            "joints": [{"bodies": ["a", "b"], "points": [pa, pb]}]}))


def test_joined_bodies_touch_at_the_joint():
    """A boom on the centre of a bus face: straight out it touches the bus only at the joint (no
    interference); folded back through the bus it interferes; tilted, its end digs into the face."""
    system = two_bodies({"shape": {"box": [1.0, 1.2, 0.8]}}, {"shape": {"cylinder": {"radius": 0.03, "length": 4.0}}},
                        [0.5, 0, 0], [-2.0, 0, 0])
    E = np.eye(3)
    back = Rotation.from_euler("z", 180, degrees=True).as_matrix()
    tilt = Rotation.from_euler("z", 30, degrees=True).as_matrix()
    R = np.array([[E, E], [E, back], [E, tilt]])
    assert interference(system, R) == [(), (("a", "b"),), (("a", "b"),)]
    assert feasible(system, R).tolist() == [True, False, False]


def test_bodies_without_a_shape_are_never_judged():
    """Inertia only: nothing to test, even when the CMs coincide."""
    system = two_bodies({"inertia": [1, 1, 1]}, {"shape": {"box": [1.0, 1.0, 1.0]}}, [0, 0, 0], [0, 0, 0])
    assert interference(system, np.broadcast_to(np.eye(3), (4, 2, 3, 3))) == [()] * 4


def test_hinged_panels_folded_configurations(tmp_path):
    """hinged-panels: a panel whose far end points back into the bus (found by geometry, not by id) always
    interferes with the bus; the stretched configuration does not; --require stable then has feasible
    stable equilibria to count, and the folded stable ones are not among them."""
    system = System.from_config(load_config(CONFIGS / "hinged-panels.yaml"))
    result = solve_system(system)
    R = np.array([e.rotations for e in result.equilibria])
    found = interference(system, R)
    outward = {1: np.array([1.0, 0, 0]), 2: np.array([-1.0, 0, 0])}  # where each panel's joint face looks
    folded = stretched = 0
    for Rk, pairs in zip(R, found, strict=True):
        reach = {p: float((Rk[0].T @ Rk[p] @ outward[p]) @ outward[p]) for p in (1, 2)}
        for p, name in ((1, "panel1"), (2, "panel2")):
            if reach[p] < -0.5:
                folded += 1
                assert ("bus", name) in pairs
        if reach[1] > 1 - 1e-9 and reach[2] > 1 - 1e-9:
            stretched += 1
            assert pairs == ()
    assert folded >= 20 and stretched >= 2
    verdicts = [e.stability.verdict for e in result.equilibria]
    stable_feasible = [k for k, (v, p) in enumerate(zip(verdicts, found, strict=True)) if v is Verdict.STABLE and not p]
    stable_folded = [k for k, v in enumerate(verdicts) if v is Verdict.STABLE and found[k]]
    assert len(stable_feasible) == 2 and len(stable_folded) >= 10


def test_dumbbell_booms_through_the_bus():
    system = System.from_config(load_config(CONFIGS / "dumbbell.yaml"))
    R = np.array([e.rotations for e in solve_system(system, stability=False).equilibria])
    found = interference(system, R)
    for Rk, pairs in zip(R, found, strict=True):
        boom_dir = Rk[0].T @ Rk[1] @ [1.0, 0, 0]  # the boom's axis in bus axes (joint on the bus's +e1 face)
        if boom_dir[0] < -0.5:
            assert ("bus", "boom") in pairs
        if boom_dir[0] > 1 - 1e-9:
            assert ("bus", "boom") not in pairs


@pytest.mark.parametrize("kinds", list(itertools.combinations_with_replacement(KINDS, 2)))
def test_contact_distance_against_point_sampling(kinds):
    """Along a random ray, the distance at which the test says the pair stops overlapping: 8 % closer,
    sampling finds a common point; 8 % farther (boxes and spheres, where the test is exact), none."""
    rng = np.random.default_rng(100 + 3 * KINDS.index(kinds[0]) + KINDS.index(kinds[1]))
    exact = ShapeKind.CYLINDER.value not in kinds
    for _ in range(8):
        A, B = random_shape(rng, kinds[0]), random_shape(rng, kinds[1])
        RA, RB = Rotation.random(2, random_state=rng).as_matrix()
        u = rng.normal(size=3)
        u /= np.linalg.norm(u)
        lo, hi = 0.0, A.bounding_radius + B.bounding_radius
        for _ in range(40):  # the overlap along a ray from A's centre is an interval [0, t*)
            mid = 0.5 * (lo + hi)
            d = overlap_depth(A, RA[None], np.zeros((1, 3)), B, RB[None], mid * u[None])[0]
            lo, hi = (mid, hi) if d > 0 else (lo, mid)
        assert brute_force(rng, A, RA, np.zeros(3), B, RB, 0.92 * lo * u, count=20000) > -np.inf
        if exact:
            assert brute_force(rng, A, RA, np.zeros(3), B, RB, 1.08 * lo * u, count=20000) == -np.inf
