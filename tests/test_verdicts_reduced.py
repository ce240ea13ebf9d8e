"""Issue 13: verdicts for symmetric bodies (free spins removed), for the joints as configured, against
an independent Lagrangian linearisation in reduced coordinates (tests/oracles/lagrangian.py)."""

from __future__ import annotations

import itertools
import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import yaml
from compare import assert_same_document
from oracles import lagrangian as oracle

from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.model import System
from nbody_eq.stability import (
    Mechanism,
    StabilityVerdict,
    Verdict,
    analyse,
    assess,
    assess_as_configured,
    ball_joints,
    free_spins,
    judged_coordinates,
    linearise,
)

CONFIGS = Path(__file__).resolve().parents[1] / "configs"

MIXED = {"name": "mixed", "bodies": [
    {"name": "bus", "mass": 50.0, "shape": {"box": [1.0, 0.8, 0.6]}},
    {"name": "wheel", "mass": 5.0, "shape": {"sphere": {"radius": 0.2}}},  # on a ball joint at its centre
    {"name": "arm", "mass": 3.0, "shape": {"cylinder": {"radius": 0.05, "length": 2.0}}},  # joint off its axis
    {"name": "tip", "mass": 2.0, "shape": {"sphere": {"radius": 0.1}}}],
    "joints": [
    {"name": "hub", "bodies": ["bus", "wheel"], "points": [[0.3, 0, 0], [0, 0, 0]]},
    {"name": "shoulder", "bodies": ["bus", "arm"], "points": [[-0.5, 0, 0], [1.0, 0.05, 0]]},
    {"name": "wrist", "bodies": ["arm", "tip"], "points": [[-1.0, 0, 0], [0.1, 0, 0]]}]}


def load(name: str) -> System:
    return System.from_config(load_config(CONFIGS / f"{name}.yaml"))


def rotations(result) -> np.ndarray:
    return np.array([e.rotations for e in result.equilibria])


@pytest.fixture(scope="module")
def solved():
    """Each test system with its equilibria (solved once)."""
    out = {}
    for name in ("dumbbell", "cylinder-chain", "hinged-panels"):
        system = load(name)
        out[name] = (system, solve_system(system))
    system = System.from_config(parse_config(MIXED))
    out["mixed"] = (system, solve_system(system))
    return out


def known_spins(system: System) -> dict[int, np.ndarray]:
    """The free spins as the test systems are built (not detected): cylinders along e1 with their joints
    on e1, spheres with one joint on the surface (the line to it), spheres jointed at the centre (all)."""
    spins = {}
    for i, body in enumerate(system.bodies):
        pts = system.points_of[i][1:]
        if body.name in ("boom", "tank"):
            spins[i] = np.array([1.0, 0, 0])
        elif body.name == "wheel":
            spins[i] = np.eye(3)
        elif body.name == "tip":
            spins[i] = pts[0]
    return spins


def pencil_growth(system: System, R: np.ndarray) -> float:
    """Largest Re λ of det(λ²α + λβ + γ) (ball joints, nothing removed), relative to max |λ|, by scipy."""
    a, b, g = linearise(system, R)
    m = len(a)
    lam = scipy.linalg.eig(np.block([[np.zeros((m, m)), np.eye(m)], [-g, -b]]),
                           np.block([[np.eye(m), np.zeros((m, m))], [np.zeros((m, m)), a]]), right=False)
    return float(lam.real.max() / np.abs(lam).max())


# ------------------------------------------------------------------------------------------- acceptance
def boom_vertical(system: System, R: np.ndarray) -> bool:
    boom = [b.name for b in system.bodies].index("boom")
    return abs(abs((R[boom] @ [1.0, 0, 0])[2]) - 1) < 1e-9


@pytest.mark.slow
def test_dumbbell_acceptance(solved):
    """No `undetermined`; every equilibrium with a root of positive real part `unstable`, the others
    stable, and those have the boom along the local vertical (issue 13, acceptance)."""
    system, result = solved["dumbbell"]
    verdicts = [e.stability for e in result.equilibria]
    # 112: the certified enumeration of dumbbell.yaml (no published count); each verdict is checked
    # below against the pencil's roots computed independently (pencil_growth), and the 2 stable ones
    # against the physics: the boom along the local vertical with the inertia criterion met
    assert len(verdicts) == 112
    assert Counter(v.verdict for v in verdicts) == {Verdict.UNSTABLE: 110, Verdict.STABLE: 2}
    for e in result.equilibria:
        growing = pencil_growth(system, e.rotations) > 1e-6
        assert (e.stability.verdict is Verdict.UNSTABLE) == growing
        assert e.stability.removed_spins == ("boom", "tip")
        if e.stability.verdict is Verdict.STABLE:
            assert boom_vertical(system, e.rotations) and e.stability.inertia_criterion
    vertical = [e for e in result.equilibria if boom_vertical(system, e.rotations)]
    assert len(vertical) > 2  # the others have the bus turned the wrong way or the chain folded


def test_cylinder_chain_acceptance(solved):
    system, result = solved["cylinder-chain"]
    verdicts = Counter(e.stability.verdict for e in result.equilibria)
    # the certified enumeration of cylinder-chain.yaml (no published count); the verdicts are checked
    # against the pencil's roots just below and against the oracle in test_ball_joint_verdicts_match_the_oracle
    assert verdicts == {Verdict.UNSTABLE: 540, Verdict.STABLE: 4}
    for e in result.equilibria[::9]:
        assert (e.stability.verdict is Verdict.UNSTABLE) == (pencil_growth(system, e.rotations) > 1e-6)


# ------------------------------------------------------------------------------------------- oracle
@pytest.mark.parametrize("name, stride", [("dumbbell", 2), ("cylinder-chain", 9), ("mixed", 12)])
def test_ball_joint_verdicts_match_the_oracle(solved, name, stride):
    """Verdict, number of negative modes and smallest eigenvalue of the stiffness modulo the spins, from
    finite differences of the potential and of the kinetic energy in coordinates that single out the
    spins (cylinders, spheres on their surface and at their centre, boxes)."""
    system, result = solved[name]
    R = rotations(result)
    verdicts = assess(system, R, mechanisms=ball_joints(system))
    chosen = sorted({*range(0, len(R), stride), *(k for k, v in enumerate(verdicts) if v.verdict != "unstable")})
    spins = known_spins(system)
    seen = Counter()
    for k in chosen:
        o = oracle.verdict(system, oracle.spin_coordinates(R[k], spins))
        v = verdicts[k]
        assert (o.verdict, o.negative_modes) == (v.verdict.value, v.negative_modes), k
        assert abs(o.min_stiffness_eigenvalue - v.min_gamma_eigenvalue) <= 1e-6 * abs(v.min_gamma_eigenvalue)
        seen[o.verdict] += 1
    assert seen["stable"] >= 2 and seen["unstable"] >= 10


def hinged_coordinates(system: System, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """φ = P q for hinged-panels, built by hand: the bus's rotation moves everything; hinge1 adds the
    panel1 rotation about the bus's e3; the universal joint adds panel2 rotations about the bus's e3 and
    its own e2.  Springs k/ω0² on the joint columns."""
    w0 = system.mean_motion
    P = np.zeros((9, 6))
    P[:, :3] = np.tile(np.eye(3), (3, 1))
    P[3:6, 3] = R[0] @ [0, 0, 1.0]
    P[6:9, 4] = R[0] @ [0, 0, 1.0]
    P[6:9, 5] = R[2] @ [0, 1.0, 0]
    return P, np.array([0, 0, 0, 0.05, 0.05, 0.02]) / w0**2


@pytest.mark.slow
def test_configured_mechanisms_match_the_oracle(solved):
    """hinged-panels: the configured verdict (hinge, universal joint, springs) and the ball-joint one
    against the oracle in hand-built joint coordinates; where they differ `ball_joint` says so."""
    system, result = solved["hinged-panels"]
    R = rotations(result)
    configured = assess_as_configured(system, R)
    differ = 0
    for k in range(0, len(R), 3):
        P, k_springs = hinged_coordinates(system, R[k])
        o = oracle.verdict(system, oracle.Coordinates(R[k], P, np.zeros(6, bool)), springs=k_springs)
        ball = oracle.verdict(system, oracle.Coordinates(R[k], np.eye(9), np.zeros(9, bool)))
        v = configured[k]
        assert (o.verdict, o.negative_modes) == (v.verdict.value, v.negative_modes), k
        if ball.verdict != o.verdict:
            differ += 1
            assert v.ball_joint is not None and v.ball_joint.verdict.value == ball.verdict
        else:
            assert v.ball_joint is None
    assert differ >= 3
    assert [e.stability for e in result.equilibria] == configured  # solve judges the configured system


@pytest.mark.slow
def test_solve_agrees_with_stability_command(solved):
    """`solve` (what --require stable counts) and `stability` judge the same satellite, for every
    equilibrium of hinged-panels."""
    system, result = solved["hinged-panels"]
    for e in result.equilibria:
        doc = analyse(system, e.rotations)
        assert_same_document(doc["stability"], e.stability.as_dict())  # two code paths: floats to 1e-12
        assert doc["mechanisms"]["verdict_undamped"] == e.stability.verdict.value


# ------------------------------------------------------------------------------------------- symmetric bodies
def dumbbell_with_boom(shape: dict) -> System:
    cfg = yaml.safe_load((CONFIGS / "dumbbell.yaml").read_text())
    cfg["bodies"][1]["shape"] = shape
    return System.from_config(parse_config(cfg))


@pytest.mark.parametrize("box", [[10.0, 0.04, 0.03], [10.0, 0.031, 0.03], [10.0, 0.0300001, 0.03]])
def test_box_boom_and_cylinder_boom_agree(solved, box):
    """Same geometry, same verdict class: a box boom's equilibria come in roll variants (one per
    principal axis of its cross-section along the orbit plane's normal, where the moments differ enough
    to tell them apart); the cylinder's equilibrium at that geometry is stable iff one variant is, and no
    variant is undetermined, however small the roll stiffness."""
    cyl_system, cyl = solved["dumbbell"]
    system = dumbbell_with_boom({"box": box})
    R = rotations(solve_system(system, stability=False))
    verdicts = assess(system, R)
    assert Verdict.UNDETERMINED not in {v.verdict for v in verdicts}
    cyl_R = rotations(cyl)

    def key(s: System, Rs: np.ndarray) -> np.ndarray:  # CMs and the bus attitude: the geometry
        return np.hstack([s.cm_positions(Rs).reshape(len(Rs), -1), Rs[:, 0].reshape(len(Rs), -1)])

    same = np.abs(key(cyl_system, cyl_R)[:, None] - key(system, R)[None]).max(axis=-1) <= 1e-6
    assert (same.sum(axis=0) == 1).all()  # every box equilibrium has the geometry of one cylinder's
    for row, e in zip(same, cyl.equilibria, strict=True):
        box_verdicts = {verdicts[k].verdict for k in np.flatnonzero(row)}
        assert (e.stability.verdict is Verdict.STABLE) == (Verdict.STABLE in box_verdicts)
        assert e.stability.verdict in box_verdicts


def single(spec: dict, *joints_bodies) -> System:
    return System.from_config(parse_config({"name": "s", "bodies": [spec, *joints_bodies[:1]],
                                            "joints": list(joints_bodies[1:])}))


def test_single_symmetric_bodies(solved):
    """A lone long cylinder is stable only with its axis along the local vertical; a flat disk only with
    its axis along the orbit normal; a lone sphere has nothing left to judge."""
    rod = single({"name": "rod", "mass": 1.0, "shape": {"cylinder": {"radius": 0.1, "length": 2.0}}})
    disk = single({"name": "disk", "mass": 1.0, "shape": {"cylinder": {"radius": 1.0, "length": 0.1}}})
    for system, stable_axis in ((rod, 2), (disk, 1)):
        result = solve_system(system)
        for e in result.equilibria:
            axis = int(np.argmax(np.abs(e.rotations[0] @ [1.0, 0, 0])))
            assert e.stability.removed_spins == (system.bodies[0].name,)
            assert (e.stability.verdict is Verdict.STABLE) == (axis == stable_axis), (axis, e.stability)
            assert e.stability.inertia_criterion == (axis == stable_axis)
    ball = single({"name": "ball", "mass": 1.0, "shape": {"sphere": {"radius": 1.0}}})
    v = assess(ball, np.eye(3)[None])[0]
    assert v.verdict is Verdict.UNDETERMINED and "free spin" in v.reason and v.removed_spins == ("ball",)


def test_sphere_at_the_centre_leaves_the_box_verdict(solved):
    """A sphere on a ball joint at its centre, at the box's CM, turns freely and adds no second moment:
    the pair has the verdicts of the box alone."""
    box = {"name": "box", "mass": 2.0, "shape": {"box": [3.0, 2.0, 1.0]}}
    pair = single(box, {"name": "ball", "mass": 1.0, "shape": {"sphere": {"radius": 0.3}}},
                  {"bodies": ["box", "ball"], "points": [[0, 0, 0], [0, 0, 0]]})
    alone = single(box)
    P = np.array([M for M in (np.diag(sg)[list(perm)] for perm in itertools.permutations(range(3))
                              for sg in itertools.product((1, -1), repeat=3)) if np.linalg.det(M) > 0])
    with_ball = assess(pair, np.stack([P, np.broadcast_to(np.eye(3), P.shape)], axis=1))
    without = assess(alone, P[:, None])
    assert [v.verdict for v in with_ball] == [v.verdict for v in without]
    # the box alone (3 x 2 x 1, moments 5 : 10 : 13): SPEC §4, one Lagrange class of 4 of the 24 attitudes
    assert Counter(v.verdict for v in with_ball) == {Verdict.STABLE: 4, Verdict.UNSTABLE: 20}
    assert all(v.removed_spins == ("ball",) for v in with_ball)


def test_free_spin_detection_and_joints():
    """Which spins are free: cylinder with its joints on its axis yes, off its axis no; a hinge along the
    axis keeps the spin, across it blocks it, a spring on the aligned hinge blocks it too."""
    boom = {"name": "boom", "mass": 1.0, "shape": {"cylinder": {"radius": 0.05, "length": 4.0}}}
    bus = {"name": "bus", "mass": 10.0, "shape": {"box": [1.0, 1.2, 0.8]}}
    on = single(bus, boom, {"bodies": ["bus", "boom"], "points": [[0.5, 0, 0], [-2.0, 0, 0]]})
    off = single(bus, boom, {"bodies": ["bus", "boom"], "points": [[0.5, 0, 0], [-2.0, 0.05, 0]]})
    assert [s.body for s in free_spins(on)] == [1] and free_spins(off) == ()
    R = rotations(solve_system(on, stability=False, families=("collinear",)))
    assert len(R) > 2
    cases = {"ball": (Mechanism(), ("boom",)),
             "along": (Mechanism("hinge", (np.array([1.0, 0, 0]),)), ("boom",)),
             "across": (Mechanism("hinge", (np.array([0, 0, 1.0]),)), ()),
             "sprung": (Mechanism("hinge", (np.array([1.0, 0, 0]),), (0.5,)), ())}
    for mech, removed in cases.values():
        assert all(v.removed_spins == removed for v in assess(on, R, mechanisms=[mech]))


def test_verdicts_do_not_depend_on_units(solved):
    """Lengths in mm and masses in tonnes: the same verdicts (springs scaled with mass·length²)."""
    for name in ("dumbbell", "hinged-panels"):
        system, result = solved[name]
        cfg = yaml.safe_load((CONFIGS / f"{name}.yaml").read_text())
        L, M = 1e3, 1e-3
        for b in cfg["bodies"]:
            b["mass"] *= M
            kind, size = next(iter(b["shape"].items()))
            b["shape"] = {kind: [x * L for x in size] if kind == "box" else {k: x * L for k, x in size.items()}}
        for j in cfg["joints"]:
            j["points"] = [[x * L for x in p] for p in j["points"]]
            if "stiffness" in j:
                s = j["stiffness"]
                j["stiffness"] = [x * M * L * L for x in s] if isinstance(s, list) else s * M * L * L
        scaled = System.from_config(parse_config(cfg))
        verdicts = assess_as_configured(scaled, rotations(result))
        assert [(v.verdict, v.negative_modes, v.removed_spins) for v in verdicts] == \
            [(e.stability.verdict, e.stability.negative_modes, e.stability.removed_spins) for e in result.equilibria]
        assert np.allclose([v.min_gamma_eigenvalue for v in verdicts],
                           [e.stability.min_gamma_eigenvalue * M * L * L for e in result.equilibria], rtol=1e-7)


def test_verdict_as_dict_is_json(solved):
    system, result = solved["hinged-panels"]
    v = next(e.stability for e in result.equilibria if e.stability.ball_joint is not None)
    d = json.loads(json.dumps(v.as_dict()))
    assert d["verdict"] == v.verdict.value and d["ball_joint"]["verdict"] == v.ball_joint.verdict.value
    assert set(d) == {"verdict", "reason", "negative_modes", "min_gamma_eigenvalue", "inertia_criterion",
                      "principal_moments", "removed_spins", "ball_joint"}
    assert isinstance(v, StabilityVerdict) and d["principal_moments"] == list(v.principal_moments)


def test_sphere_on_a_universal_joint_at_its_centre():
    """Two free turning axes of one isotropic body, coupled through a universal joint: their momenta are
    not conserved (Wᵀβ W ≠ 0), Routh does not apply; the first-order system without the spin angles
    does.  Against the oracle in hand-built joint coordinates, a DeBra–Delp body carrying the sphere."""
    cfg = {"name": "u", "bodies": [{"name": "body", "mass": 1.0, "inertia": [1.0, 0.8, 0.9]},
                                   {"name": "ball", "mass": 1.0, "shape": {"sphere": {"radius": 0.5}}}],
           "joints": [{"bodies": ["body", "ball"], "points": [[0.0, 0, 0], [0, 0, 0]], "type": "universal",
                       "axes": [[0, 1, 1], [1, 0, 0]]}]}
    system = System.from_config(parse_config(cfg))
    P = np.array([M for M in (np.diag(sg)[list(perm)] for perm in itertools.permutations(range(3))
                              for sg in itertools.product((1, -1), repeat=3)) if np.linalg.det(M) > 0])
    R = np.stack([P, P], axis=1)
    verdicts = assess(system, R)
    f = np.array([0, 1, 1.0]) / np.sqrt(2)
    loose = 0
    for Rk, v in zip(R, verdicts, strict=True):
        N = np.zeros((6, 5))
        N[:, :3] = np.tile(np.eye(3), (2, 1))
        N[3:, 3], N[3:, 4] = Rk[0] @ f, Rk[1] @ [1.0, 0, 0]
        o = oracle.verdict(system, oracle.Coordinates(Rk, N, np.array([0, 0, 0, 1, 1], bool)))
        assert (o.verdict, o.negative_modes) == (v.verdict.value, v.negative_modes)
        assert v.removed_spins == ("ball",)
        loose += not bool(judged_coordinates(system, Rk).pencil.commuting)
    assert loose >= 8
    # every verdict is the oracle's (row by row above); the count is theirs
    assert Counter(v.verdict for v in verdicts) == {Verdict.STABLE: 4, Verdict.UNSTABLE: 20}
    k = next(k for k in range(len(R)) if not bool(judged_coordinates(system, R[k]).pencil.commuting))
    doc = analyse(system, R[k], modes=True)  # the report works in that case too
    r = doc["coordinates"]["free"] - 2
    assert len(doc["pencil"]["eigenvalues"]) == 2 * r + 2
    assert_same_document(doc["stability"], assess_as_configured(system, R[k:k + 1])[0].as_dict())
    assert doc["modes"] and all(max(abs(complex(*z)) for b in m["shape"].values() for z in b) > 0.99
                                for m in doc["modes"])
