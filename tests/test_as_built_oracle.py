"""The as-built oracle (tests/oracles/as_built.py) tested on its own terms and against today's library:

- with free joints its U is the library's effective potential; its analytic gradient is V's; its Kane
  forces at rest are −∇V (two independent derivations of the same physics);
- the property of issue 20: joints built at an equilibrium of today's solver keep it an equilibrium at
  zero joint angles, a random ``built`` or a preload does not;
- its Newton search finds a single body's 24 attitudes, and on a bus with one hinged panel exactly the
  critical points a one-dimensional scan of the rigid-body reduction (docs: SPEC §6) finds;
- its simulator conserves the Jacobi integral (and dampers dissipate it), keeps a Lagrange-stable body
  near and lets a pitch-unstable one go.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml
from oracles.as_built import AsBuilt, Motion, critical_points, distinct, physical_key, simulate, wrap
from oracles.potential import effective_potential
from scipy.optimize import brentq
from scipy.spatial.transform import Rotation

ROOT = Path(__file__).resolve().parent.parent


def random_inertia(rng: np.random.Generator) -> list[list[float]]:
    """A box's central inertia turned by random axes (general, physical)."""
    a, b, c = rng.uniform(0.5, 3.0, 3)
    Q = Rotation.random(random_state=rng).as_matrix()
    return (Q @ np.diag([b * b + c * c, a * a + c * c, a * a + b * b]) @ Q.T / 12).tolist()


def random_config(rng: np.random.Generator, kinds: list[str]) -> dict:
    """A random tree with one joint per entry of ``kinds`` ('free', 'hinge', 'universal', 'ball'); the
    built joints get random C, axes, springs, dampers and rests.  Some joints list the child first."""
    n = len(kinds) + 1
    bodies = [{"name": f"b{i}", "mass": float(rng.uniform(0.5, 5.0)), "inertia": random_inertia(rng)}
              for i in range(n)]
    joints = []
    for a, kind in enumerate(kinds):
        k, i = a + 1, int(rng.integers(0, a + 1))
        pair = [f"b{i}", f"b{k}"] if a % 2 == 0 else [f"b{k}", f"b{i}"]
        joint = {"name": f"j{a}", "bodies": pair, "points": rng.uniform(-2, 2, (2, 3)).tolist()}
        if kind != "free":
            C = Rotation.random(random_state=rng).as_matrix()
            joint.update(type=kind, built=C.tolist(), stiffness=float(rng.uniform(0.1, 1)))
            if kind == "hinge":
                joint.update(axis=rng.normal(size=3).tolist(), rest=float(rng.uniform(-90, 90)))
            elif kind == "universal":
                first = rng.normal(size=3)
                second = C.T @ np.cross(first, rng.normal(size=3))  # a ⟂ C b
                joint.update(axes=[first.tolist(), second.tolist()], rest=rng.uniform(-90, 90, 2).tolist(),
                             stiffness=rng.uniform(0.1, 1, 2).tolist())
            else:
                joint.update(stiffness=rng.uniform(0.1, 1, 3).tolist())
        joints.append(joint)
    return {"name": "random", "bodies": bodies, "joints": joints}


def relative_gradient(mech: AsBuilt, conf) -> np.ndarray:
    return np.linalg.norm(mech.gradient(conf), axis=-1) / mech.scale


# ------------------------------------------------------------------------------ the model itself
def test_gravity_with_free_joints_is_the_library_effective_potential():
    from nbody_eq.config import parse_config
    from nbody_eq.model import System

    rng = np.random.default_rng(20)
    for kinds in (["free"], ["free", "free"], ["free", "free", "free"]):
        cfg = random_config(rng, kinds)
        cfg["bodies"][0] = {"name": "b0", "mass": 2.5, "shape": {"box": [2.0, 1.0, 0.5]}}
        system = System.from_config(parse_config(cfg))
        R = Rotation.random(6 * system.n, random_state=rng).as_matrix().reshape(6, system.n, 3, 3)
        mech = AsBuilt(cfg)
        conf, gap = mech.from_attitudes(R)
        assert gap.max() < 1e-14
        ours = mech.gravity(conf)
        theirs = effective_potential(system, R)
        assert np.abs(ours - theirs).max() < 1e-12 * np.abs(theirs).max()
        assert np.ptp(theirs) > 1e-3 * np.abs(theirs).max()  # the attitudes matter: not a trivial match


def test_analytic_gradient_is_the_gradient_of_v():
    rng = np.random.default_rng(21)
    mech = AsBuilt(random_config(rng, ["hinge", "universal", "ball", "free", "hinge"]))
    conf = mech.random(8, rng)
    analytic, numeric = mech.gradient(conf), mech.numeric_gradient(conf)
    assert np.abs(analytic - numeric).max() < 1e-8 * np.abs(numeric).max()
    assert mech.dof == 3 + 1 + 2 + 3 + 3 + 1


def test_attitudes_give_back_the_joint_coordinates_and_flag_a_broken_constraint():
    rng = np.random.default_rng(27)
    mech = AsBuilt(random_config(rng, ["hinge", "universal", "ball", "free"]))
    conf = mech.random(6, rng)
    R, _ = mech.kinematics(conf)
    back, gap = mech.from_attitudes(R)
    assert gap.max() < 1e-12
    assert np.abs(wrap(back.angles - conf.angles)).max() < 1e-9
    bent = R.copy()
    bent[:, 1] = Rotation.from_rotvec([0.0, 0.01, 0.0]).as_matrix() @ R[:, 1]  # off its hinge, in general
    assert mech.from_attitudes(bent)[1].min() > 1e-4


def test_kane_forces_at_rest_are_minus_the_gradient_of_v():
    """At q̇ = 0, M q̈ (tidal forces, centripetal accelerations and Euler's terms, projected on the
    partial velocities) equals −∂V/∂q (V from the second moment of the system): two derivations."""
    rng = np.random.default_rng(22)
    mech = AsBuilt(random_config(rng, ["hinge", "universal", "ball"]))
    base = mech.random(1, rng)[0]
    motion = Motion(mech, base)
    q = rng.normal(size=mech.dof) * 0.3
    force = motion.mass_matrix(q) @ motion.accelerations(q, np.zeros(mech.dof))
    E = np.eye(mech.dof) * 1e-6
    grad = np.array([(mech.potential(mech.moved(base, q + e)) - mech.potential(mech.moved(base, q - e))) / 2e-6
                     for e in E])
    assert np.abs(force + grad).max() < 1e-7 * np.abs(grad).max()


# --------------------------------------------------------------------------------- the property
@pytest.fixture(scope="module")
def paper_33():
    import nbody_eq

    path = ROOT / "configs" / "paper-3.3.yaml"
    result = nbody_eq.solve(nbody_eq.load_system(str(path)))
    return yaml.safe_load(path.read_text()), [e.rotations for e in result.equilibria]


def built_at(cfg: dict, R: np.ndarray, rng: np.random.Generator, kind: str, **extra) -> dict:
    """``cfg`` with its one joint built at the attitudes R as a ``kind`` joint with a random axis."""
    out = {**cfg, "joints": [dict(cfg["joints"][0])]}
    joint = out["joints"][0]
    C = R[0].T @ R[1]
    axis = rng.normal(size=3)
    joint.update(type=kind, built=C.tolist(), stiffness=0.7, rest=0.0 if kind == "hinge" else [0.0, 0.0])
    if kind == "hinge":
        joint["axis"] = axis.tolist()
    else:
        joint["axes"] = [axis.tolist(), (C.T @ np.cross(axis, rng.normal(size=3))).tolist()]
    joint.update(extra)
    return out


def test_joints_built_at_an_equilibrium_keep_it_at_zero_angles(paper_33):
    cfg, equilibria = paper_33
    assert len(equilibria) >= 16
    rng = np.random.default_rng(23)
    free = AsBuilt(cfg)  # as the file is: a free joint
    for R in equilibria:
        assert relative_gradient(free, free.from_attitudes(R)[0]) < 1e-9  # E is critical for our V too
        for kind in ("hinge", "universal"):
            mech = AsBuilt(built_at(cfg, R, rng, kind))
            conf = mech.at(R[0], np.zeros(mech.na))
            assert relative_gradient(mech, conf) < 1e-9, kind
            kin, _ = mech.kinematics(conf)
            assert np.abs(kin - R).max() < 1e-12  # θ = 0 with E's root attitude is E
    # and not for a random `built`, nor with the spring preloaded
    R = equilibria[len(equilibria) // 2]
    for _ in range(5):
        cfg_random = built_at(cfg, R, rng, "hinge", built=Rotation.random(random_state=rng).as_matrix().tolist())
        mech = AsBuilt(cfg_random)
        assert relative_gradient(mech, mech.at(R[0], [0.0])) > 1e-4
    mech = AsBuilt(built_at(cfg, R, rng, "hinge", rest=30.0))
    g = mech.gradient(mech.at(R[0], [0.0]))
    assert np.abs(g[:3]).max() < 1e-9 * mech.scale  # gravity still balanced ...
    assert g[3] == pytest.approx(-0.7 * np.radians(30.0), rel=1e-9)  # ... but the spring pulls: ∂V/∂θ = −k·rest


# --------------------------------------------------------------------------------------- search
def test_single_body_has_24_critical_attitudes_4_of_them_minima():
    mech = AsBuilt({"bodies": [{"name": "b", "mass": 1.0, "inertia": [2.0, 3.0, 1.0]}]})
    crit = critical_points(mech, 100, seed=1)
    assert len(crit) == 24
    assert len(distinct(physical_key(mech, crit.conf))) == 6
    assert np.all(np.abs(np.abs(crit.conf.root) - np.round(np.abs(crit.conf.root))) < 1e-9)  # axes on axes
    minima = crit.conf.root[crit.index == 0]
    assert len(minima) == 4  # the Lagrange attitude, e1 | e2 | e3 along x1 | x2 | x3, in its 4 sign choices
    assert np.allclose(np.abs(minima), np.eye(3), atol=1e-9)


def scan_one_hinge(mech: AsBuilt, grid: int = 2000) -> list[float]:
    """The critical joint angles of the rigid-body reduction (SPEC §6): with θ frozen the system is one
    body of second moment S(θ) (eigenvalues s sorted), whose equilibria put its principal axes along the
    orbit axes; V there is f_σ(θ) = ½ (s_σ(x2) − 3 s_σ(x3)) + spring for each of the 6 assignments σ.
    Returns every root of f_σ' over all σ (each stands for 4 root attitudes)."""
    eye = np.eye(3)
    (joint,) = mech.joints
    k, rest = float(joint.k[0]), float(joint.rest[0])

    def f(theta, sigma):  # on rest − π < θ < rest + π, where the spring is ½ k (θ − rest)²
        conf = type(mech.at(eye, [0.0]))(np.broadcast_to(eye, (*np.shape(theta), 3, 3)),
                                          np.asarray(theta)[..., None], np.zeros((*np.shape(theta), 0, 3, 3)))
        s = np.linalg.eigvalsh(mech.second_moment(conf))
        return 0.5 * (s[..., sigma[1]] - 3 * s[..., sigma[2]]) + 0.5 * k * (theta - rest) ** 2

    def df(theta, sigma, h=1e-6):
        return (f(theta + h, sigma) - f(theta - h, sigma)) / (2 * h)

    t = np.linspace(rest - np.pi, rest + np.pi, grid)  # the spring's kink at the ends
    roots = []
    for sigma in ((0, 1, 2), (0, 2, 1), (1, 0, 2), (1, 2, 0), (2, 0, 1), (2, 1, 0)):
        d = df(t, sigma)
        for a in np.flatnonzero(np.sign(d[:-1]) != np.sign(d[1:])):
            root = brentq(lambda x, s=sigma: float(df(np.array(x), s)), t[a], t[a + 1], xtol=1e-13)
            assert abs(float(df(np.array(root), sigma))) < 1e-6 * mech.scale  # a root, not a kink
            roots.append(float(wrap(root)))
    return roots


@pytest.mark.slow
def test_newton_finds_what_a_scan_of_the_rigid_body_reduction_finds_on_one_hinge():
    rng = np.random.default_rng(24)
    mech = AsBuilt(random_config(rng, ["hinge"]))
    scanned = np.sort(scan_one_hinge(mech))
    crit = critical_points(mech, 800, seed=2)
    assert len(crit) == 4 * len(scanned)
    found = np.sort(crit.conf.angles[:, 0])
    assert np.abs(found - np.repeat(scanned, 4)).max() < 1e-7
    # at each, the system's inertia is diagonal in orbit axes (4.3-5), an independent check of the root part
    S = mech.second_moment(crit.conf)
    off = np.abs(S - np.einsum("...ii->...i", S)[..., None] * np.eye(3)).max(axis=(1, 2))
    assert off.max() < 1e-8 * mech.scale


# ----------------------------------------------------------------------------------------- motion
@pytest.mark.slow
def test_jacobi_integral_is_conserved_and_dampers_dissipate_it():
    cfg = {"bodies": [{"name": "bus", "mass": 4.0, "shape": {"box": [1.0, 1.2, 0.8]}},
                      {"name": "panel", "mass": 1.0, "shape": {"box": [2.0, 1.0, 0.1]}}],
           "joints": [{"bodies": ["bus", "panel"], "points": [[0, 0.6, 0], [-1.1, 0, 0]], "type": "hinge",
                       "axis": [0, 1, 0], "built": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "rest": 20,
                       "stiffness": 0.5, "damping": 0.2}]}
    mech = AsBuilt(cfg)
    rng = np.random.default_rng(25)
    start = mech.random(1, rng)[0]
    y0 = np.r_[np.zeros(mech.dof), rng.normal(size=mech.dof) * 0.3]
    free = simulate(mech, start, orbits=0.2, y0=y0, limit=np.inf, damping=False, samples=8)
    assert np.ptp(free.jacobi) < 1e-8 * mech.scale
    assert np.abs(free.y[-1] - free.y[0]).max() > 0.1  # it did move
    damped = simulate(mech, start, orbits=0.2, y0=y0, limit=np.inf, damping=True, samples=8)
    assert np.all(np.diff(damped.jacobi) < 1e-9 * mech.scale)
    assert damped.jacobi[0] - damped.jacobi[-1] > 1e-3 * mech.scale


@pytest.mark.parametrize(("inertia", "stable"), [([2.0, 3.0, 1.0], True), ([1.0, 3.0, 2.0], False)])
def test_single_body_lagrange_attitude_stays_pitch_unstable_one_goes(inertia, stable):
    """I22 > I11 > I33 at R = E: the Lagrange attitude (γ positive definite); I33 > I11 makes the
    pitch stiffness 3 (I11 − I33) negative: growth e^t from 1e-5 passes 1e-2 within 1.5 orbits."""
    mech = AsBuilt({"bodies": [{"name": "b", "mass": 1.0, "inertia": inertia}]})
    run = simulate(mech, mech.at(np.eye(3)), orbits=1.5, size=1e-5, seed=3, limit=1e-2, samples=30)
    if stable:
        assert not run.escaped and run.deviation.max() < 1e-4
    else:
        assert run.escaped and run.t[-1] < 3 * np.pi
    assert np.ptp(run.jacobi) < 1e-10 * mech.scale


# ------------------------------------------------------------------------------- the example config
BUS = ROOT / "configs" / "bus-two-arrays.yaml"


def test_bus_two_arrays_is_well_formed():
    """The example parses for today's library once the new keys are set aside, and its new keys mean
    what issue 20 says: proper rotations, a ⟂ C b on the universal joint, one rest angle per axis."""
    from nbody_eq.config import parse_config

    cfg = yaml.safe_load(BUS.read_text())
    assert all("shape" in b for b in cfg["bodies"])  # interference can be judged
    stripped = {**cfg, "joints": [{k: v for k, v in j.items() if k not in ("built", "rest")}
                                  for j in cfg["joints"]]}
    parsed = parse_config(stripped)
    assert len(parsed.bodies) == 4 and parsed.mean_motion == pytest.approx(1.078e-3, rel=1e-3)
    for joint in cfg["joints"]:
        C = np.asarray(joint["built"], float)
        assert np.abs(C.T @ C - np.eye(3)).max() < 1e-12 and np.linalg.det(C) == pytest.approx(1.0)
        free = 1 if joint["type"] == "hinge" else 2
        assert len(np.atleast_1d(joint["rest"])) == free and len(np.atleast_1d(joint["stiffness"])) == free
        if joint["type"] == "universal":
            a, b = (np.asarray(x, float) for x in joint["axes"])
            assert abs(a @ C @ b) < 1e-12
    mech = AsBuilt(cfg)
    assert mech.dof == 7 and [j.kind for j in mech.joints] == ["hinge", "hinge", "universal"]
    # at zero angles the wings stick out along ±y (CMs at ±4 m) and the boom up along +z
    _, r = mech.kinematics(mech.at(np.eye(3), np.zeros(4)))
    assert np.allclose(r[1] - r[0], [0, 1.0 + 3.0, 0]) and np.allclose(r[2] - r[0], [0, -4.0, 0])
    assert np.allclose(r[3] - r[0], [0, 0, 1.1 + 2.05])


def test_oracle_finds_critical_points_of_bus_two_arrays():
    mech = AsBuilt(yaml.safe_load(BUS.read_text()))
    crit = critical_points(mech, 24, seed=4)
    assert len(crit) >= 8 and len(crit) % 4 == 0  # each with its three 180° images
    assert crit.residual.max() < 1e-10
    S = mech.second_moment(crit.conf)
    assert np.abs(S - np.einsum("...ii->...i", S)[..., None] * np.eye(3)).max() < 1e-8 * mech.scale
    # the drives' springs are loaded: no equilibrium has a wing at its rest angle (gravity competes)
    rest = np.concatenate([j.rest for j in mech.joints])
    assert np.abs(wrap(crit.conf.angles - rest))[:, :2].min() > 1e-3


@pytest.mark.slow
def test_bus_two_arrays_full_and_reduced_searches_agree():
    """Two routes to the critical points — Newton in all 7 coordinates, and Newton on the 4 joint
    angles with the bus on the system's principal axes (6 assignments) — find the same set."""
    mech = AsBuilt(yaml.safe_load(BUS.read_text()))
    full = critical_points(mech, 2000, seed=5)
    reduced = critical_points(mech, mech.random(0, np.random.default_rng(0)), seed=6, reduced=300)
    assert len(full) == len(reduced) >= 40
    a, b = full.conf, reduced.conf
    ka = np.concatenate([a.root.reshape(-1, 9), np.cos(a.angles), np.sin(a.angles)], axis=1)
    kb = np.concatenate([b.root.reshape(-1, 9), np.cos(b.angles), np.sin(b.angles)], axis=1)
    assert np.abs(ka[:, None] - kb[None]).max(axis=2).min(axis=1).max() < 1e-7


# ------------------------------------------------------------------------- verdicts by simulation
@pytest.mark.slow
def test_stiff_hinged_panel_minimum_stays_odd_index_point_goes():
    """A bus with a panel on a stiff, damped hinge: the minimum of V stays near over 3 orbits; a
    critical point of odd index (det of the stiffness < 0: unstable whatever the gyroscopic terms)
    leaves."""
    cfg = {"bodies": [{"name": "bus", "mass": 5.0, "shape": {"box": [1.0, 1.4, 0.7]}},
                      {"name": "panel", "mass": 1.0, "shape": {"box": [2.0, 1.0, 0.05]}}],
           "joints": [{"bodies": ["bus", "panel"], "points": [[0, 0.7, 0], [-1.2, 0, 0]], "type": "hinge",
                       "axis": [0, 1, 0], "built": [[0, -1, 0], [1, 0, 0], [0, 0, 1]], "rest": 10,
                       "stiffness": 20.0, "damping": 2.0}]}
    mech = AsBuilt(cfg)
    crit = critical_points(mech, 200, seed=7)
    minimum = crit.conf[int(np.flatnonzero(crit.index == 0)[0])]
    saddle = crit.conf[int(np.flatnonzero(crit.index % 2 == 1)[0])]
    near = simulate(mech, minimum, orbits=3, size=1e-6, seed=8, limit=1e-2)
    assert not near.escaped and near.deviation.max() < 1e-4
    away = simulate(mech, saddle, orbits=3, size=1e-6, seed=8, limit=1e-2)
    assert away.escaped


@pytest.mark.slow
def test_two_joints_built_at_a_three_body_equilibrium_keep_it():
    import nbody_eq

    path = ROOT / "configs" / "chain-3.yaml"
    cfg = yaml.safe_load(path.read_text())
    equilibria = [e.rotations for e in nbody_eq.solve(nbody_eq.load_system(str(path))).equilibria]
    rng = np.random.default_rng(26)
    for idx in rng.choice(len(equilibria), 40, replace=False):
        R = equilibria[idx]
        joints = []
        for a, kind in enumerate(("hinge", "universal")):
            one = built_at({"joints": [cfg["joints"][a]]}, R[a:a + 2], rng, kind)["joints"][0]
            joints.append(one)
        mech = AsBuilt({**cfg, "joints": joints})
        conf = mech.at(R[0], np.zeros(mech.na))
        assert relative_gradient(mech, conf) < 1e-9
        assert np.abs(mech.kinematics(conf)[0] - R).max() < 1e-12
