"""Issue 20, the equilibria of the mechanism as built: the acceptance property (a ball-joint
equilibrium built into the joints stays one, with the verdict of the joints set there), completeness
against the independent multi-start search of tests/oracles/as_built.py, a continuum, and the honest
completeness report of the solve."""

from __future__ import annotations

import numpy as np
import pytest

from nbody_eq.config import parse_config
from nbody_eq.equilibria.as_built import MODEL, search
from nbody_eq.equilibria.enumerate import solve
from nbody_eq.model import System
from nbody_eq.model.as_built import Mechanism
from nbody_eq.stability import assess_as_configured
from nbody_eq.stability.as_built import verdicts
from tests.systems import random_system


def built_at(system: System, E: np.ndarray, rng: np.random.Generator, *, built: bool, kind: str) -> System:
    """``system`` with every joint a sprung hinge (or universal joint) whose C is the relative attitude
    at E (``built``), or the same joints not built (set at each equilibrium, today's meaning)."""
    cfg = system.config
    joints = []
    for j in cfg.joints:
        i, k = j.bodies
        C = E[i].T @ E[k]
        d = {"name": j.name, "bodies": [cfg.bodies[i].name, cfg.bodies[k].name],
             "points": [p.tolist() for p in j.points], "type": kind}
        if kind == "hinge":
            d.update(axis=rng.normal(size=3).tolist(), stiffness=float(rng.uniform(0.1, 2.0)))
        else:
            a = rng.normal(size=3)
            a /= np.linalg.norm(a)
            b = C.T @ np.cross(a, rng.normal(size=3))  # a ⟂ C b
            d.update(axes=[a.tolist(), (b / np.linalg.norm(b)).tolist()],
                     stiffness=rng.uniform(0.1, 2.0, 2).tolist())
        if built:
            d["built"] = C.tolist()
        joints.append(d)
    bodies = [{"name": b.name, "mass": b.mass, "inertia": b.inertia.tolist()} for b in cfg.bodies]
    return System.from_config(parse_config({"bodies": bodies, "joints": joints}))


@pytest.mark.parametrize(("seed", "kind"), [(1, "hinge"), (2, "universal"), (3, "hinge")])
def test_a_ball_joint_equilibrium_built_in_stays_one(seed: int, kind: str) -> None:
    rng = np.random.default_rng(seed)
    balls = random_system(rng, 2, planar=True)
    found = solve(balls, spatial=False, stability=False).equilibria
    assert len(found) >= 8
    picks = rng.choice(len(found), 6, replace=False)
    for p in picks:
        E = found[p].rotations
        seed_rng = np.random.default_rng(seed * 100 + int(p))
        as_built = built_at(balls, E, seed_rng, built=True, kind=kind)
        set_there = built_at(balls, E, np.random.default_rng(seed * 100 + int(p)), built=False, kind=kind)
        mech = Mechanism(as_built)
        state = mech.state_from_attitudes(E[None])
        assert np.allclose(state.angles, 0.0, atol=1e-9)  # E sits at zero joint angles
        assert mech.residual(state)[0] < 1e-12  # and is an equilibrium of the mechanism as built
        mine = verdicts(as_built, mech, state)[0]
        theirs = assess_as_configured(set_there, E[None])[0]
        assert mine.verdict is theirs.verdict
        assert mine.negative_modes == theirs.negative_modes
        assert mine.min_gamma_eigenvalue == pytest.approx(theirs.min_gamma_eigenvalue, rel=1e-6, abs=1e-9)
    if seed == 3:  # the full solve lists E (the last one) among its equilibria
        listed = solve(as_built).equilibria
        assert any(np.max(np.abs(e.rotations - E)) < 1e-7 for e in listed)


@pytest.mark.slow
def test_the_solve_reports_its_model_and_its_proof_of_completeness() -> None:
    cfg = {"bodies": [{"name": "bus", "mass": 10, "inertia": [3, 4, 5]},
                      {"name": "panel", "mass": 1, "inertia": [0.2, 1.0, 1.1]}],
           "joints": [{"name": "sada", "bodies": ["bus", "panel"], "points": [[1, 0, 0.2], [-1, 0, 0]],
                       "type": "hinge", "axis": [1, 0, 0], "built": np.eye(3).tolist(), "stiffness": 0.5,
                       "rest": 30}]}
    result = solve(System.from_config(parse_config(cfg)))
    assert result.complete and result.proven
    assert [s.family for s in result.scope] == [MODEL]
    assert result.scope[0].proof == "proven" and result.scope[0].reason is None
    assert "joint variables" in result.summary[0].method
    assert result.equilibria and all(e.branch == MODEL for e in result.equilibria)
    ids = [e.id for e in result.equilibria]
    assert ids == sorted(set(ids))
    for e in result.equilibria:  # loads: along the hinge the spring, as the residual says
        (sada,) = e.joints
        assert sada["joint"] == "sada" and len(sada["angles_deg"]) == 1
        strain = np.radians(sada["angles_deg"][0] - 30.0)
        strain = (strain + np.pi) % (2 * np.pi) - np.pi
        assert sada["spring_torque"][0] == pytest.approx(-0.5 * strain, abs=1e-9)
    # preloaded: some equilibrium has its spring loaded and the hinge carrying a torque across its axis
    assert any(abs(e.joints[0]["spring_torque"][0]) > 1e-3 for e in result.equilibria)
    assert any(e.joints[0]["constraint_torque_norm"] > 1e-3 for e in result.equilibria)


@pytest.mark.slow  # about 4–5 s: the continuum is also covered by test_as_built_certificate (slow)
def test_an_axisymmetric_body_on_its_hinge_axis_is_a_continuum() -> None:
    cfg = {"bodies": [{"name": "bus", "mass": 10, "inertia": [3, 4, 5]},
                      {"name": "boom", "mass": 1, "shape": {"cylinder": {"radius": 0.05, "length": 2.0}}}],
           "joints": [{"name": "roll", "bodies": ["bus", "boom"], "points": [[1, 0, 0], [-1, 0, 0]],
                       "type": "hinge", "axis": [1, 0, 0], "built": np.eye(3).tolist()}]}
    system = System.from_config(parse_config(cfg))
    found = search(system.canonical)
    assert found.spins == (3,) and found.singular == 0
    result = solve(system)
    assert result.continua and result.continua[0].kind == "free spin"
    assert all(e.multiplicity == "continuous" for e in result.equilibria)
    assert {e.stability.removed_spins for e in result.equilibria} == {("boom",)}
    # a rigid bus-boom pair along x1: 24 attitudes of the bus, a circle of boom angles each; the boom
    # is axisymmetric, so the bus's 4 sign images merge in pairs only where its points allow: 24 → classes
    assert len(result.equilibria) >= 6


def _oracle():
    return pytest.importorskip("tests.oracles.as_built")


def random_as_built(rng: np.random.Generator, hinges: int, universal: bool, springs: bool) -> dict:
    from scipy.spatial.transform import Rotation

    n = 1 + hinges + int(universal)
    bodies = [{"name": f"b{i}", "mass": float(rng.uniform(0.5, 3)),
               "shape": {"box": rng.uniform(0.5, 2.0, 3).tolist()}} for i in range(n)]
    joints = []
    for a in range(1, n):
        C = Rotation.random(random_state=rng).as_matrix()
        d = {"name": f"j{a}", "bodies": [f"b{int(rng.integers(0, a))}", f"b{a}"],
             "points": rng.uniform(-1, 1, (2, 3)).tolist(), "built": C.tolist()}
        if a == n - 1 and universal:
            x = rng.normal(size=3)
            x /= np.linalg.norm(x)
            b = C.T @ np.cross(x, rng.normal(size=3))
            d.update(type="universal", axes=[x.tolist(), (b / np.linalg.norm(b)).tolist()])
        else:
            d.update(type="hinge", axis=rng.normal(size=3).tolist())
        if springs:
            count = 2 if d["type"] == "universal" else 1
            d.update(stiffness=rng.uniform(0.5, 3.0, count).tolist(), rest=rng.uniform(-90, 90, count).tolist())
        joints.append(d)
    return {"name": "random-as-built", "bodies": bodies, "joints": joints}


@pytest.mark.parametrize(("seed", "hinges", "universal", "springs"), [
    (0, 1, False, False), (1, 1, False, True), (2, 2, False, True),
    pytest.param(3, 1, True, False, marks=pytest.mark.slow),
    pytest.param(4, 3, False, True, marks=pytest.mark.slow),
    pytest.param(5, 2, True, True, marks=pytest.mark.slow),
])
def test_nothing_outside_the_reported_set(seed: int, hinges: int, universal: bool, springs: bool) -> None:
    oracle = _oracle()
    rng = np.random.default_rng(seed)
    cfg = random_as_built(rng, hinges, universal, springs)
    system = System.from_config(parse_config(cfg))
    # the slow three are beyond the reduced proof (>150 000 boxes): a small budget lets the search report
    result = solve(system, stability=False, proof_budget=None if seed < 3 else 2_000)
    assert result.complete == (seed < 3)  # the first three are proven complete
    theirs = oracle.AsBuilt(cfg)
    crit = oracle.critical_points(theirs, 300, seed=seed)
    assert len(crit) > 0
    mech = Mechanism(system)
    states = mech.state_from_attitudes(np.array([e.rotations for e in result.equilibria]))
    conf = theirs.at(states.root[0], states.angles[0])
    ours = np.vstack([oracle.physical_key(theirs, type(conf)(states.root[e:e + 1], states.angles[e:e + 1],
                                                              np.zeros((1, 0, 3, 3))))
                      for e in range(len(states))])
    keys = oracle.physical_key(theirs, crit.conf)
    missing = [r for r in range(len(keys)) if np.min(np.max(np.abs(ours - keys[r]), axis=1)) > 1e-6]
    assert not missing, f"{len(missing)} of the oracle's {len(keys)} critical points are not reported"
