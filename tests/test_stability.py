"""Stability (issue 5): linearisation against independent numerics, verdicts, joint mechanisms,
min-stiffness, joint forces.  Targets from SPEC §4."""

from __future__ import annotations

import itertools
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from stability_helpers import (
    PLANE_BASE,
    fd_alpha,
    fd_beta,
    fd_gamma,
    planar_equilibria,
    random_equilibria,
    random_rotation,
    random_system,
)

from nbody_eq import stability as S
from nbody_eq.config import load_config, parse_config
from nbody_eq.equilibria.residual import is_equilibrium
from nbody_eq.model import System
from nbody_eq.stability import verdict as V

ROOT = Path(__file__).resolve().parents[1]


def single_body_attitudes() -> np.ndarray:
    """The 24 signed permutation matrices with det +1."""
    out = []
    for p in itertools.permutations(range(3)):
        for signs in itertools.product((1, -1), repeat=3):
            M = np.zeros((3, 3))
            M[range(3), p] = signs
            if np.linalg.det(M) > 0:
                out.append(M)
    return np.array(out)


def body(moments, normal=None) -> System:
    spec = {"name": "b", "mass": 1.0, "inertia": list(moments)}
    return System.from_config(parse_config({"name": "one", "bodies": [spec]}))


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


# ------------------------------------------------------------------------------------ linearisation
@pytest.fixture(scope="module")
def random_3d_equilibria():
    rng = np.random.default_rng(20240605)
    eqs = random_equilibria(rng, 2, 1) + random_equilibria(rng, 3, 1)
    assert len(eqs) == 2
    return eqs


def test_linearisation_matches_independent_numerics(random_3d_equilibria):
    for system, R in random_3d_equilibria:
        alpha, beta, gamma = S.linearise(system, R)
        assert rel(gamma, fd_gamma(system, R)) < 1e-6
        assert rel(alpha, fd_alpha(system, R)) < 1e-6
        assert rel(beta, fd_beta(system, R)) < 1e-6
        assert np.allclose(alpha, alpha.T) and np.allclose(gamma, gamma.T) and np.allclose(beta, -beta.T)
        assert np.linalg.eigvalsh(alpha)[0] > 0


def test_linearisation_batched(random_3d_equilibria):
    system, R = random_3d_equilibria[-1]
    batch = np.stack([R, R[:, ::-1, ::-1] * np.array([1, 1, 1])[:, None]])  # second is just any attitude
    a, b, g = S.linearise(system, batch)
    a0, b0, g0 = S.linearise(system, R)
    assert a.shape == (2, 3 * system.n, 3 * system.n)
    assert np.allclose(a[0], a0) and np.allclose(b[0], b0) and np.allclose(g[0], g0)


def test_rigid_subspace_is_the_composite_body(random_3d_equilibria):
    """Common rotations of all bodies see the system as one rigid body: α -> system inertia,
    γ -> diag(4(I22−I33), 3(I11−I33), I22−I11) of the system's moments (the basis of 4.3)."""
    for system, R in random_3d_equilibria:
        alpha, _, gamma = S.linearise(system, R)
        N0 = np.tile(np.eye(3), (system.n, 1))
        J = system.system_inertia(R)
        I11, I22, I33 = np.diag(J)
        assert rel(N0.T @ alpha @ N0, J) < 1e-10
        assert rel(N0.T @ gamma @ N0, np.diag([4 * (I22 - I33), 3 * (I11 - I33), I22 - I11])) < 1e-8


@given(st.lists(st.floats(1.0, 3.0), min_size=3, max_size=3), st.integers(0, 23))
@settings(max_examples=40, deadline=None)
def test_single_body_gamma(moments, k):
    m = sorted(moments)
    m[2] = min(m[2], m[0] + m[1] - 0.01)
    R = single_body_attitudes()[k]
    system = body(np.random.default_rng(k).permutation(m))
    _, _, gamma = S.linearise(system, R[None])
    I = np.diag(R @ system.inertias[0] @ R.T)  # moments along x1, x2, x3
    assert np.allclose(gamma, np.diag([4 * (I[1] - I[2]), 3 * (I[0] - I[2]), I[1] - I[0]]), atol=1e-12)


# ------------------------------------------------------------------------------------ verdicts
@given(st.lists(st.floats(1.0, 3.0), min_size=3, max_size=3, unique=True))
@settings(max_examples=30, deadline=None)
def test_every_triaxial_body_has_one_stable_class(moments):
    m = sorted(moments)
    if m[2] > m[0] + m[1] or min(np.diff(m)) < 1e-3:
        return
    system = body(m)
    P = single_body_attitudes()
    res = S.assess(system, P[:, None])
    stable = [R for R, r in zip(P, res, strict=True) if r.verdict == "stable"]
    assert len(stable) == 4  # one class of six
    for R in stable:
        I = np.diag(R @ system.inertias[0] @ R.T)
        assert I[1] == max(I) and I[2] == min(I)
    assert all(r.inertia_criterion == (r.verdict == "stable") for r in res)


def test_debra_delp_body():
    system = System.from_config(load_config(ROOT / "configs" / "single-debra-delp.yaml"))
    P = single_body_attitudes()
    res = S.assess(system, P[:, None])
    classes = Counter(r.verdict for r in res)
    # SPEC §4: 1 Lagrange class + 1 DeBra–Delp class + 4 others, 4 attitudes each
    assert classes == {"stable": 4, "gyroscopic": 4, "unstable": 16}
    for R, r in zip(P, res, strict=True):
        I = np.diag(R @ system.inertias[0] @ R.T)
        if r.verdict == "gyroscopic":
            assert np.allclose(I, [1.0, 0.8, 0.9]) and r.negative_modes == 2
            assert not r.inertia_criterion


def test_no_gyroscopic_class_for_3_4_2():
    res = S.assess(body([3, 4, 2]), single_body_attitudes()[:, None])
    # SPEC §4: of the 6 classes of 4 attitudes one has Lagrange's order I22 > I11 > I33 (stable); the
    # DeBra–Delp order I11 > I33 > I22 = 4 > 3 > 2 fails its inequality (0.42 < 1.63): no gyroscopic class
    assert Counter(r.verdict for r in res) == {"stable": 4, "unstable": 20}


@pytest.mark.slow
def test_debra_delp_region_boundary():
    """Moments along x1, x2, x3 with I11 > I33 > I22: gyroscopic iff 1 + 3kR + kR kY > 4 sqrt(kR kY)."""
    rng = np.random.default_rng(7)
    seen = Counter()
    for _ in range(300):
        I11, I33, I22 = np.sort(rng.uniform(1, 2, 3))[::-1]
        if I11 > I22 + I33:
            continue
        kR, kY = (I22 - I33) / I11, (I22 - I11) / I33
        margin = 1 + 3 * kR + kR * kY - 4 * np.sqrt(kR * kY)
        if abs(margin) < 1e-3:
            continue
        r = S.assess(body([I11, I22, I33]), np.eye(3)[None, None])[0]
        expected = "gyroscopic" if margin > 0 else "unstable"
        assert r.verdict == expected, (I11, I22, I33, r)
        seen[expected] += 1
    assert seen["gyroscopic"] > 5 and seen["unstable"] > 5


@pytest.fixture(scope="module")
def paper():
    system = System.from_config(load_config(ROOT / "configs" / "paper-3.6.yaml"))
    return system, {plane: planar_equilibria(system, plane) for plane in PLANE_BASE}


def test_paper_36_verdicts(paper):
    system, planes = paper
    assert [len(planes[p]) for p in PLANE_BASE] == [12, 12, 12]
    passing = []
    for plane, eqs in planes.items():
        assert is_equilibrium(system, np.array(eqs), tol=1e-10).all()
        for r in S.assess(system, np.array(eqs)):
            if r.inertia_criterion:
                passing.append((plane, r))
            else:
                assert r.verdict == "unstable"  # 4.3
    assert len(passing) == 4 and {p for p, _ in passing} == {"x1x3"}
    stable = [r for _, r in passing if r.verdict == "stable"]
    other = [r for _, r in passing if r.verdict != "stable"]
    assert len(stable) == 2 and all(round(r.min_gamma_eigenvalue, 2) == 18.73 for r in stable)
    assert all(round(r.min_gamma_eigenvalue, 2) == -229.92 for r in other)


def test_classify_matches_full_eigenvalue_problem():
    """The cheap criteria and the real-root certificate agree with the full pencil spectrum."""
    rng = np.random.default_rng(3)
    system = random_system(rng, 4)
    R = np.array([[random_rotation(rng) for _ in range(4)] for _ in range(300)])
    res = S.assess(system, R)
    a, b, g = S.linearise(system, R)
    lams = S.pencil_eigenvalues(a, b, g)
    for r, lam in zip(res, lams, strict=True):
        growth = lam.real.max() / np.abs(lam).max()
        if r.verdict == "unstable":
            assert growth > 1e-7
        elif r.verdict in ("stable", "gyroscopic"):
            assert growth < 1e-8


def test_axisymmetric_body_spin_is_removed():
    """An axisymmetric body (I11 = I33, symmetry axis e2 along x2): γ has a zero eigenvalue, the spin
    about x2.  Removed, the rest is diag(4(I22−I33), I22−I11) > 0: stable, and the spin is named."""
    r = S.assess(body([2.0, 3.0, 2.0]), np.eye(3)[None, None])[0]
    assert r.verdict == "stable" and r.removed_spins == ("b",) and r.negative_modes == 0
    assert np.isclose(r.min_gamma_eigenvalue, 1.0) and r.inertia_criterion
    # the same body with its symmetry axis along x3 (I11 = I22 of the body along x1, x2): yaw is the
    # spin; roll 4(I22−I33) and pitch 3(I11−I33) < 0 remain — unstable
    flipped = S.assess(body([2.0, 2.0, 3.0]), np.eye(3)[None, None])[0]
    assert flipped.verdict == "unstable" and flipped.negative_modes == 2 and not flipped.inertia_criterion


def test_critical_reduced_problem_is_undetermined():
    """A zero mode that is no free spin, every root on the axis: undetermined; with a growing mode
    beside it: unstable whatever the zero does."""
    alpha, beta = np.eye(2), np.zeros((2, 2))
    zero_and_oscillator = S.classify(alpha, beta, np.diag([0.0, 1.0]))[0]
    assert zero_and_oscillator.verdict == "undetermined" and "singular" in zero_and_oscillator.reason
    zero_and_divergence = S.classify(alpha, beta, np.diag([0.0, -1.0]))[0]
    assert zero_and_divergence.verdict == "unstable" and "growth rate 1 " in zero_and_divergence.reason


def test_axis_test_too_close():
    lams = np.array([[1e-8 + 1j, -1e-8 + 1j, 1e-8 - 1j, -1e-8 - 1j]])
    status, _, _ = S.axis_test(lams)
    assert status[0] == 2
    status, _, _ = S.axis_test(np.array([[1j, -1j, 1e-3 + 2j, -1e-3 + 2j, 1e-3 - 2j, -1e-3 - 2j]]))
    assert status[0] == 1


def test_assess_in_worker_processes_agrees():
    rng = np.random.default_rng(11)
    system = random_system(rng, 3)
    R = np.array([[random_rotation(rng) for _ in range(3)] for _ in range(200)])
    old = V.PARALLEL_MIN
    try:
        V.PARALLEL_MIN = 10
        par = S.assess(system, R, workers=2)
    finally:
        V.PARALLEL_MIN = old
    assert par == S.assess(system, R, workers=1)


# ------------------------------------------------------------------------------------ mechanisms
def test_ball_joints_without_springs_reduce_to_the_full_system(random_3d_equilibria):
    for system, R in random_3d_equilibria:
        mech = S.mechanisms_of(system)
        m = S.analyse_mechanisms(system, R, mech)
        assert m["free_coordinates"] == 3 * system.n
        assert m["verdict_undamped"] == S.assess(system, R[None])[0].verdict
        ev = np.linalg.eigvalsh(S.linearise(system, R)[2])
        assert (np.sign(m["reduced_gamma_eigenvalues"]) == np.sign(ev)).all()  # congruent: same inertia


def test_hinge_reduction_keeps_structure(random_3d_equilibria):
    system, R = random_3d_equilibria[-1]
    rng = np.random.default_rng(5)
    mech = [S.Mechanism("hinge", (rng.normal(size=3),), (1.5,), (0.2,)),
            S.Mechanism("universal", (rng.normal(size=3), rng.normal(size=3)), (0.3, 2.0), (0.1, 0.0))]
    red = S.reduced_system(system, R, mech[:system.n - 1])
    assert red.N.shape == (3 * system.n, 3 + 1 + 2)
    assert np.allclose(red.beta, -red.beta.T) and np.allclose(red.gamma, red.gamma.T)
    # φ = N q satisfies the hinge constraint: the relative rotation lies along the hinge axis
    i, k = system.joints[0].bodies
    f = R[i] @ (mech[0].axes[0] / np.linalg.norm(mech[0].axes[0]))
    rel_rot = red.N[3 * k:3 * k + 3] - red.N[3 * i:3 * i + 3]
    assert np.allclose(np.cross(rel_rot.T, f), 0)


def test_inertia_criterion_violation_unstable_whatever_the_joints(paper):
    """4.3: no mechanism, spring or damper stabilises an equilibrium that violates the criterion."""
    system, planes = paper
    rng = np.random.default_rng(9)
    eqs = [R for p in planes.values() for R in p]
    bad = [R for R, r in zip(eqs, S.assess(system, np.array(eqs)), strict=True) if not r.inertia_criterion]
    assert len(bad) == 32
    for R in bad:
        for _ in range(3):
            kind = rng.choice(["ball", "hinge", "universal"])
            axes = {"ball": (), "hinge": (rng.normal(size=3),),
                    "universal": (rng.normal(size=3), rng.normal(size=3))}[kind]
            free = S.FREE_AXES[kind]
            springs, dampers = tuple(10 ** rng.uniform(-2, 6, free)), tuple(rng.uniform(0, 5, free))
            mech = S.Mechanism(kind, axes, springs, dampers)
            assert S.analyse_mechanisms(system, R, [mech])["verdict_complete_damping"] == "unstable"
        assert not S.min_stiffness(system, R, 0)["exists"]


def test_min_stiffness_paper(paper):
    system, planes = paper
    eqs = planes["x1x3"]
    res = S.assess(system, np.array(eqs))
    other = [R for R, r in zip(eqs, res, strict=True) if r.inertia_criterion and r.verdict != "stable"]
    stable = [R for R, r in zip(eqs, res, strict=True) if r.verdict == "stable"]
    for R in other:
        out = S.min_stiffness(system, R, 0)
        assert out["exists"] and 0 < out["stiffness"] < 1e6
        k = out["stiffness"]
        for factor, verdict in ((1.001, "stable"), (0.999, "unstable")):
            mech = [S.Mechanism("ball", (), (k * factor,) * 3, (1.0,) * 3)]
            assert S.analyse_mechanisms(system, R, mech)["verdict_complete_damping"] == verdict
        # a hinge about the plane normal (body 1's e3) needs a spring too and finds one
        hinge = [S.Mechanism("hinge", (np.array([0.0, 0, 1]),), (0.0,), (0.0,))]
        assert S.min_stiffness(system, R, 0, mechanisms=hinge)["exists"]
        per = S.min_stiffness(system, R, 0, per_axis=True)
        assert per["per_axis"] and len(per["axes"]) == 3
    for R in stable:
        assert S.min_stiffness(system, R, 0)["stiffness"] == 0.0


def test_min_stiffness_units_with_orbit(paper):
    system, planes = paper
    eqs = planes["x1x3"]
    res = S.assess(system, np.array(eqs))
    R = next(R for R, r in zip(eqs, res, strict=True) if r.inertia_criterion and r.verdict != "stable")
    k = S.min_stiffness(system, R, 0)["stiffness"]
    w0 = 2 * np.pi / 5400
    orbit = System(system.name, list(system.bodies), list(system.joints), mean_motion=w0)
    out = S.min_stiffness(orbit, R, 0)
    assert np.isclose(out["stiffness"], k) and np.isclose(out["stiffness_si"], k * w0**2)


def test_damped_eigenvalues(paper):
    """Joint dampers alone make the stable equilibrium asymptotically stable here (the damping is
    pervasive: every mode moves the joint); without dampers every root stays on the axis."""
    system, planes = paper
    eqs = planes["x1x3"]
    R = next(R for R, r in zip(eqs, S.assess(system, np.array(eqs)), strict=True) if r.verdict == "stable")
    damped = S.analyse_mechanisms(system, R, [S.Mechanism("ball", (), (0.0,) * 3, (50.0,) * 3)])
    assert damped["verdict_complete_damping"] == "stable"
    assert damped["asymptotically_stable"] and damped["max_real_part"] < 0
    free = S.analyse_mechanisms(system, R, [S.Mechanism("hinge", (np.array([0.0, 0, 1]),), (0.0,), (0.0,))])
    assert not free["asymptotically_stable"] and abs(free["max_real_part"]) < 1e-9
    assert free["verdict_undamped"] == "stable"


# ------------------------------------------------------------------------------------ forces
def test_joint_forces(random_3d_equilibria):
    for system, R in random_3d_equilibria:
        f = S.joint_forces(system, R)
        assert np.allclose(f["bodies"].sum(axis=0), 0, atol=1e-9)
        rho = system.cm_positions(R)
        for entry in f["joints"]:
            group = [i for i in range(system.n) if system.bodies[i].name in entry["group"]]
            assert 0 not in group
            expected = sum(system.masses[i] * np.diag([0, 1, -3]) @ rho[i] for i in group)
            assert np.allclose(entry["force"], expected)
            # the force of the joint on the group equals the sum of the joint forces on its bodies
            assert np.allclose(entry["force"], f["bodies"][group].sum(axis=0))


def test_joint_forces_from_newton(random_3d_equilibria):
    """(2.2-1) against first principles: joint force = m a − tidal force, a = centripetal in the
    rotating frame."""
    for system, R in random_3d_equilibria:
        rho = system.cm_positions(R)
        a = -rho * np.array([1, 0, 1])  # ω0 x2 × (ω0 x2 × ρ), ω0 = 1
        tidal = -(rho - 3 * rho * np.array([0, 0, 1]))
        expected = system.masses[:, None] * (a - tidal)
        assert np.allclose(S.joint_forces(system, R)["bodies"], expected)


def test_analyse_json_ready(paper):
    import json

    system, planes = paper
    R = planes["x1x3"][0]
    doc = S.analyse(system, R, modes=True, min_stiffness_joint=0, per_axis=True)
    json.dumps(doc)
    assert len(doc["gamma_eigenvalues"]) == 6 and len(doc["pencil"]["eigenvalues"]) == 12


def test_min_stiffness_is_exact():
    """paper-3.3-all-branches, box1 with e3 along x1 and box2 with e2 along x2, both along x3 (the boxes
    stretched along the vertical, box2 on its side): the smallest stabilising ball-joint spring is
    exactly 120/7 (Schur complement, not a bisection); just above it stable, just below unstable."""
    system = System.from_config(load_config(ROOT / "configs" / "paper-3.3-all-branches.yaml"))
    R = np.array([[[0.0, 1, 0], [0, 0, 1], [1, 0, 0]], [[0.0, 0, -1], [0, 1, 0], [1, 0, 0]]])
    assert is_equilibrium(system, R, tol=1e-12)
    out = S.min_stiffness(system, R, 0)
    assert out["exists"] and abs(out["stiffness"] - 120 / 7) <= 1e-12 * 120 / 7
    for factor, verdict in ((1 + 1e-6, "stable"), (1 - 1e-6, "unstable")):
        mech = [S.Mechanism("ball", (), (out["stiffness"] * factor,) * 3)]
        assert S.assess(system, R[None], mechanisms=mech)[0].verdict == verdict
