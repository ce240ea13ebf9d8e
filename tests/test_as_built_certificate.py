"""Issue 20, the Krawczyk certificate of the mechanism as built: the jets against the model's float
potential (finite differences), their interval enclosures against sampled points, the generic branch and
prune on textbook systems (known roots, a double root left over, a root-free box excluded), the chart's
turns, and the proofs of the solve: every point of the search and of the independent oracle proven,
continua held, unit rescaling without effect."""

from __future__ import annotations

import numpy as np
import pytest

from nbody_eq.config import parse_config
from nbody_eq.equilibria.as_built import search, sign_images
from nbody_eq.equilibria.as_built_certificate import (
    Formulation,
    _turned,
    attitude_of,
    chart_coordinates,
    prove_points,
    proven_distinct,
)
from nbody_eq.equilibria.enumerate import solve
from nbody_eq.intervals import Ball, stack
from nbody_eq.krawczyk import branch_and_prune
from nbody_eq.model import System
from nbody_eq.model.as_built import Mechanism, State
from nbody_eq.tolerances import KRAWCZYK_POINT_RADII
from tests.test_as_built_equilibria import random_as_built


def _system(seed: int, hinges: int, universal: bool, springs: bool) -> tuple[dict, System]:
    cfg = random_as_built(np.random.default_rng(seed), hinges, universal, springs)
    return cfg, System.from_config(parse_config(cfg))


def _central(f, x: np.ndarray, directions: np.ndarray) -> np.ndarray:
    """Central differences (step 1e-6) of f at the points x along each of ``directions``, stacked last."""
    h = 1e-6
    return np.stack([(f(x + e) - f(x - e)) / (2 * h) for e in directions * h], axis=-1)


def _differences(mech: Mechanism, form: Formulation, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Central differences of the model's own V (N, n) and of the formulation's F (N, n, n)."""
    eye = np.eye(form.n)
    return (_central(lambda y: mech.potential(form.state(y)), x, eye),
            _central(lambda y: form.f_and_jacobian(y)[0], x, eye))


@pytest.mark.parametrize(("seed", "hinges", "universal"), [(0, 1, False), (1, 2, True)])
def test_jets_are_the_model_potential_and_its_derivatives(seed: int, hinges: int, universal: bool) -> None:
    _, system = _system(seed, hinges, universal, True)
    mech = Mechanism(system.canonical)
    form = Formulation.of(mech)
    rng = np.random.default_rng(seed)
    x = rng.uniform(-1.0, 1.0, (6, form.n)) * np.r_[np.full(3, 0.5), np.full(form.n - 3, 2.5)]  # |v| < 1
    V, F, J = form.potential(x)
    assert np.allclose(V, mech.potential(form.state(x)), rtol=0, atol=1e-13)  # the model's own V
    dV, dF = _differences(mech, form, x)
    assert np.max(np.abs(F - dV)) < 1e-7 * max(1.0, np.abs(F).max())
    assert np.max(np.abs(J - dF)) < 1e-7 * max(1.0, np.abs(J).max())
    assert np.max(np.abs(J - np.swapaxes(J, 1, 2))) < 1e-12 * np.abs(J).max()


def test_interval_jets_enclose_every_point_of_their_boxes() -> None:
    _, system = _system(2, 2, True, True)
    form = Formulation.of(Mechanism(system.canonical))
    rng = np.random.default_rng(7)
    lo = rng.uniform(-1.0, 1.0, (40, form.n)) * np.r_[np.full(3, 0.45), np.ones(form.n - 3)]
    hi = lo + rng.uniform(0.0, 0.2, lo.shape)
    F, J = form.enclose(Ball.from_bounds(lo, hi))
    for _ in range(5):
        pts = lo + rng.uniform(0.0, 1.0, lo.shape) * (hi - lo)
        f, j = form.f_and_jacobian(pts)
        assert F.contains(f).all() and J.contains(j).all()
    # point boxes: tight
    Fp, _ = form.enclose(Ball(lo))
    assert np.max(Fp.rad) < 1e-11


def _circle_line(X: Ball) -> tuple[Ball, Ball]:
    """F = (x² + y² − 4, x − y): roots ±(√2, √2)."""
    x, y = X[:, 0], X[:, 1]
    one = Ball(np.ones(len(X)))
    return (stack([x.sqr() + y.sqr() - 4.0, x - y], axis=1),
            stack([stack([x * 2.0, y * 2.0], axis=1), stack([one, -one], axis=1)], axis=1))


def test_branch_and_prune_proves_the_two_roots_of_a_circle_and_a_line() -> None:
    out = branch_and_prune(_circle_line, np.array([-3.0, -3.0]), np.array([3.0, 3.0]))
    assert out.complete and len(out.certified) == 2
    r = np.sqrt(2.0)
    roots = np.array([[r, r], [-r, -r]])
    lo, hi = out.certified.zero_low, out.certified.zero_high
    for root in roots:  # each root in exactly one certified enclosure
        assert np.sum(np.all((lo <= root) & (root <= hi), axis=1)) == 1


def test_a_double_root_stays_unresolved_and_a_root_free_box_is_excluded() -> None:
    def double(X: Ball) -> tuple[Ball, Ball]:  # (x − 1)², y: a double root at (1, 0)
        x, y = X[:, 0], X[:, 1]
        zero, one = Ball(np.zeros(len(X))), Ball(np.ones(len(X)))
        return (stack([(x - 1.0).sqr(), y], axis=1),
                stack([stack([(x - 1.0) * 2.0, zero], axis=1), stack([zero, one], axis=1)], axis=1))

    out = branch_and_prune(double, np.array([-3.0, -3.0]), np.array([3.0, 3.0]))
    assert not out.complete and len(out.certified) == 0 and not out.budget_spent
    assert np.any(np.all((out.left_low <= [1.0, 0.0]) & ([1.0, 0.0] <= out.left_high), axis=1))
    assert np.all(np.abs(out.left_low[:, 0] - 1.0) < 1e-6)  # left over only around the double root

    def no_root(X: Ball) -> tuple[Ball, Ball]:  # x² + y² + 1 > 0
        F, J = _circle_line(X)
        return stack([F[:, 0] + 5.0, F[:, 1]], axis=1), J

    out = branch_and_prune(no_root, np.array([-3.0, -3.0]), np.array([3.0, 3.0]))
    assert out.complete and len(out.certified) == 0 and out.excluded >= 1


def test_the_turns_map_the_chart_onto_itself_and_cover_so3() -> None:
    rng = np.random.default_rng(3)
    from scipy.spatial.transform import Rotation

    R = Rotation.random(200, random_state=rng).as_matrix()
    v, c = chart_coordinates(R)
    # the fundamental domain: q_0 the largest component, so |v_k| ≤ 1/√2 and vᵀv ≤ 3/4
    assert np.all(np.abs(v) <= np.sqrt(0.5) + 1e-12) and np.all(np.sum(v * v, axis=1) <= 0.75 + 1e-12)
    turns = [np.eye(3)] + [np.diag(d) for d in ((1, -1, -1), (-1, 1, -1), (-1, -1, 1))]
    for k in range(4):
        sel = c == k
        assert np.allclose(attitude_of(v[sel]), turns[k] @ R[sel], atol=1e-12)
    # near the face where q_0 = |q_1| the x1 turn keeps a point in the domain: its image is enclosed
    w = rng.uniform(-0.3, 0.3, (50, 3))
    w[:, 0] = np.sign(w[:, 0]) * rng.uniform(0.6, 0.7, 50)
    lo, hi = np.c_[w - 1e-9, np.zeros((50, 1))], np.c_[w + 1e-9, np.zeros((50, 1))]
    form = Formulation.of(Mechanism(_system(0, 1, False, False)[1].canonical))
    image, reach = _turned(form, lo, hi, 1)
    assert reach.all() and np.max(image.rad) < 1e-8
    assert np.allclose(attitude_of(image.mid[:, :3]), turns[1] @ attitude_of(w), atol=1e-8)
    assert np.all(image[:, :3].contains(chart_coordinates(turns[1] @ attitude_of(w))[0])
                  | (np.abs(w[:, :1]) < np.sqrt(0.5)))  # the same point where the turn lands in the domain


@pytest.mark.parametrize(("seed", "hinges", "universal", "springs"), [
    (0, 1, False, False), (2, 2, False, True),
    pytest.param(1, 1, False, True, marks=pytest.mark.slow),
    pytest.param(3, 1, True, False, marks=pytest.mark.slow),
    pytest.param(5, 2, True, True, marks=pytest.mark.slow),
    pytest.param(4, 3, False, True, marks=pytest.mark.slow),
])
def test_every_point_of_the_search_and_of_the_oracle_is_proven(seed: int, hinges: int, universal: bool,
                                                                 springs: bool) -> None:
    oracle = pytest.importorskip("tests.oracles.as_built")
    cfg, system = _system(seed, hinges, universal, springs)
    found = search(system.canonical, seed=seed)
    form = Formulation.of(found.mechanism, found.spins)
    proofs = prove_points(form, *form.chart(found.states))
    assert proofs.proven.all() and set(proofs.radius) <= set(KRAWCZYK_POINT_RADII)
    assert np.all((proofs.zero_low <= proofs.points) & (proofs.points <= proofs.zero_high))
    assert np.max(proofs.zero_high - proofs.zero_low) < 1e-8
    assert proven_distinct(form, proofs) == len(found.states)
    # the independent oracle's critical points: each proven too (in the file's units: same chart)
    theirs = oracle.AsBuilt(cfg)
    crit = oracle.critical_points(theirs, 60, seed=seed)
    R, _ = theirs.kinematics(crit.conf)
    mech = Mechanism(system)
    theirs_x = Formulation.of(mech).coordinates(mech.state_from_attitudes(R))
    assert prove_points(Formulation.of(Mechanism(system.canonical)), theirs_x).proven.all()


@pytest.mark.slow
def test_the_solve_carries_a_krawczyk_certificate_per_equilibrium() -> None:
    _, system = _system(1, 1, False, True)
    result = solve(system, stability=False)
    assert result.equilibria and result.complete
    for e in result.equilibria:
        assert e.certificate["method"] == "krawczyk" and e.certificate["real"] == "proven"
        assert e.certificate["radius"] in KRAWCZYK_POINT_RADII
    scope = result.scope[0]
    assert scope.proof == "proven" and scope.certified_distinct == sum(e.multiplicity for e in result.equilibria)
    assert scope.reason is None


@pytest.mark.slow
def test_a_free_spin_is_a_continuum_and_the_rest_is_proven_complete() -> None:
    cfg = {"bodies": [{"name": "bus", "mass": 10, "inertia": [3, 4, 5]},
                      {"name": "boom", "mass": 1, "shape": {"cylinder": {"radius": 0.05, "length": 2.0}}}],
           "joints": [{"name": "roll", "bodies": ["bus", "boom"], "points": [[1, 0, 0], [-1, 0, 0]],
                       "type": "hinge", "axis": [1, 0, 0], "built": np.eye(3).tolist()}]}
    result = solve(System.from_config(parse_config(cfg)), stability=False)
    assert result.continua and result.continua[0].kind == "free spin"
    assert result.complete and result.scope[0].proof == "proven" and result.proven
    # the rigid pair has the 24 attitudes of one rigid body, each proven (a circle of boom angles each)
    assert result.scope[0].certified_distinct == 24 == result.summary[0].solutions
    assert all(e.certificate["method"] == "krawczyk" for e in result.equilibria)


@pytest.mark.slow
def test_beyond_three_coordinates_the_reduced_proof_decides_and_a_spent_budget_says_so() -> None:
    """Over 3 chart coordinates the whole-domain branch and prune is not run: the reduced one over the
    joint variables proves the search's set complete — and with a budget too small for it, says that the
    budget ran out, and keeps every point of the search with its own proof."""
    from nbody_eq.equilibria.as_built import (
        CERTIFY_MAX_COORDINATES,
        OVER_JOINTS,
        prove,
        prove_all,
        prove_reduced,
    )

    _, system = _system(0, 1, False, False)
    found = search(system.canonical)
    assert found.mechanism.dim > CERTIFY_MAX_COORDINATES
    proof = prove_all(found)
    assert proof.complete and proof.over == OVER_JOINTS and "proven complete" in proof.account
    assert proof.distinct == len(proof.states) == len(found.states)
    records, distinct, _ = prove(found)
    short = prove_reduced(found, records, distinct, "points proven", budget=3)
    assert short is not None and not short.complete and "--proof-budget 3" in short.account
    assert len(short.states) == len(found.states) and short.distinct == distinct


def test_a_small_box_budget_leaves_boxes_and_names_them() -> None:
    from nbody_eq.equilibria.as_built_certificate import certify

    _, system = _system(0, 1, False, False)
    cert = certify(system.canonical, max_boxes=300)
    assert not cert.complete and cert.outcome.budget_spent and "budget" in cert.reason()
    # whatever it certified on the way is a true critical point of the model
    if len(cert.states):
        assert np.max(Mechanism(system.canonical).residual(cert.states)) < 1e-9


def _with_ball(stiffness: list[float] | None, built: np.ndarray | None = None, seed: int = 0) -> dict:
    """A random sprung hinge system with a box on a ball joint at its hinged body (``built`` C, or no
    ``built`` at all: today's free joint)."""
    cfg, _ = _system(seed, 1, False, True)
    cfg["bodies"].append({"name": "tip", "mass": 0.5, "shape": {"box": [0.3, 0.4, 0.5]}})
    joint = {"name": "free", "bodies": ["b1", "tip"], "points": [[0.2, 0, 0], [0, 0.1, 0]]}
    if built is not None:
        joint["built"] = np.asarray(built).tolist()
    if stiffness is not None:
        joint["stiffness"] = stiffness
    cfg["joints"].append(joint)
    return cfg


QUARTER = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # Rot(e3, 90°)


@pytest.mark.parametrize("stiffness", [None, [1.5, 1.5, 1.5], [1.0, 2.0, 0.5]])
def test_ball_jets_are_the_model_potential_in_every_chart_and_enclose_their_boxes(stiffness) -> None:
    from nbody_eq.equilibria.as_built_certificate import BALL_CHART_STRIDE

    cfg = _with_ball(stiffness, QUARTER)
    mech = Mechanism(System.from_config(parse_config(cfg)).canonical)
    form = Formulation.of(mech)
    lo, hi = form.boxes()
    assert len(lo) == (4 if stiffness is None else 7)  # four charts; sprung: three of them cut at |φ| = π
    rng = np.random.default_rng(5)
    pick = rng.integers(0, len(lo), 60)
    x = lo[pick] + rng.uniform(0.02, 0.98, (60, form.n)) * (hi[pick] - lo[pick])
    x[:, :3] *= 0.6
    V, F, J = form.potential(x)
    states = form.state(x)
    assert np.allclose(V, mech.potential(states), rtol=0, atol=1e-12)  # the model's V, springs and all
    dV, dF = _differences(mech, form, x)
    assert np.max(np.abs(F - dV)) < 1e-7 * max(1.0, np.abs(F).max())
    assert np.max(np.abs(J - dF)) < 1e-7 * max(1.0, np.abs(J).max())
    # boxes of every chart: the enclosures hold the values at points inside
    w = rng.uniform(0.0, 0.04, x.shape)
    FB, JB = form.enclose(Ball.from_bounds(x - w, x + w))
    for _ in range(4):
        p = x - w + 2 * w * rng.uniform(size=x.shape)
        f, j = form.f_and_jacobian(p)
        assert FB.contains(f).all() and JB.contains(j).all()
    # the chart of a state: the same relative attitude back, |g_i| ≤ 1 in the chart of the largest component
    y = form.coordinates(states)
    g = y[:, 4:] - np.outer(np.round(y[:, 4] / BALL_CHART_STRIDE) * BALL_CHART_STRIDE, [1, 0, 0])
    assert np.all(np.abs(g) <= 1.0 + 1e-12)
    assert np.allclose(form.state(y).relative, states.relative, atol=1e-12)
    if stiffness is not None:  # a box across the cut locus (chart 1, g_1 = 0) is not enclosed
        X = np.r_[np.zeros(4), BALL_CHART_STRIDE, 0.2, 0.3]
        FX, _ = form.enclose(Ball(X, np.r_[np.full(4, 1e-3), 0.1, 1e-3, 1e-3][None]))
        assert not np.all(np.isfinite(FX.rad))


@pytest.mark.parametrize(("stiffness", "built"), [
    pytest.param([1.0, 1.0, 1.0], np.eye(3), marks=pytest.mark.slow),
    pytest.param(None, None, marks=pytest.mark.slow)])
def test_every_ball_jointed_point_of_the_search_and_of_the_oracle_is_proven(stiffness, built) -> None:
    oracle = pytest.importorskip("tests.oracles.as_built")
    cfg = _with_ball(stiffness, built)
    system = System.from_config(parse_config(cfg))
    found = search(system.canonical)
    form = Formulation.of(found.mechanism, found.spins, found.ball_spins)
    assert form.n == 7 and not found.ball_spins and found.singular == 0
    proofs = prove_points(form, *form.chart(found.states))
    assert proofs.proven.all() and proven_distinct(form, proofs) == len(found.states) > 0
    assert np.max(Mechanism(system.canonical).residual(proofs.states(form))) < 1e-9
    theirs = oracle.AsBuilt(cfg)
    crit = oracle.critical_points(theirs, 20, seed=1)
    assert len(crit)
    R, _ = theirs.kinematics(crit.conf)
    mech = Mechanism(system)
    mine = Formulation.of(Mechanism(system.canonical))
    assert prove_points(mine, *mine.chart(mech.state_from_attitudes(R))).proven.all()


@pytest.mark.slow
def test_one_critical_point_in_two_ball_charts_is_identified_as_one() -> None:
    from nbody_eq.equilibria.as_built import _aligned_roots, newton
    from nbody_eq.equilibria.as_built_certificate import _copies, copy_images

    base = Mechanism(System.from_config(parse_config(_with_ball(None, np.eye(3)))).canonical)
    start = _aligned_roots(base, State(np.eye(3)[None], np.zeros((1, 1)), np.eye(3)[None, None]))
    found, residual = newton(base, start)
    found = found.take(residual < 1e-9)
    Q = found.relative[0, 0]
    # building the (unsprung) ball at C = Q · Rot(e1, 90°)ᵀ changes nothing but its chart: Cᵀ Q is the quarter
    # turn about e1, on the face between charts 0 and 1 (quaternion components q_0 = q_1)
    turn = np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    cfg = _with_ball(None, Q @ turn.T)
    mech = Mechanism(System.from_config(parse_config(cfg)).canonical)
    form = Formulation.of(mech)
    state = found.take(np.arange(2))
    x, turns = form.chart(state)
    twin = x[:1].copy()
    twin[0, 4:] = [4.0 - 1.0, 0.0, 0.0] if abs(x[0, 4]) < 2 else [1.0, 0.0, 0.0]  # the same in the other chart
    assert np.allclose(mech.attitudes(form.state(twin)), mech.attitudes(form.state(x[:1])), atol=1e-12)
    pts = np.vstack([x, twin])
    proofs = prove_points(form, pts, np.r_[turns, turns[:1]])
    assert proofs.proven.all()
    low, high = proofs.points - proofs.radius[:, None], proofs.points + proofs.radius[:, None]
    same, undecided = _copies(form, proofs.zero_low, proofs.zero_high, low, high)
    assert list(same) == [0, 1, 0] and undecided == 0
    # the joint variables alone (what a reduced proof over them identifies): the twin's image lands in
    # zero 0's box, none in zero 1's
    images = copy_images(form, proofs.zero_low[:, 3:], proofs.zero_high[:, 3:], root=False)
    hits = {(int(j), i) for src, a, b in images for j, lo_j, hi_j in zip(src, a, b, strict=True)
            for i in range(3) if i != j and np.all((lo_j > low[i, 3:]) & (hi_j < high[i, 3:]))}
    assert (2, 0) in hits and not any(i == 1 or j == 1 for j, i in hits)


@pytest.mark.slow
def test_branch_and_prune_runs_over_every_ball_chart_and_names_what_is_left() -> None:
    from nbody_eq.equilibria.as_built_certificate import BALL_CHART_STRIDE, certify

    system = System.from_config(parse_config(_with_ball([1.0, 1.0, 1.0], np.eye(3)))).canonical
    cert = certify(system, max_boxes=200)
    assert not cert.complete and cert.outcome.budget_spent and "budget" in cert.reason()
    # the product boxes of all seven ball pieces are accounted for: left over (unprocessed) or split
    left = cert.outcome.left_low[:, 4], cert.outcome.left_high[:, 4]
    assert left[0].min() < -1.0 and left[1].max() > 3 * BALL_CHART_STRIDE + 1.0
    assert "free.g1" in cert.reason()
    if len(cert.states):
        assert np.max(Mechanism(system).residual(cert.states)) < 1e-9


SPHERE = {"bodies": [{"name": "bus", "mass": 10, "inertia": [3, 4, 5]},
                     {"name": "panel", "mass": 1, "shape": {"box": [0.05, 1.0, 2.0]}},
                     {"name": "ball", "mass": 0.5, "shape": {"sphere": {"radius": 0.2}}}],
          "joints": [{"name": "drive", "bodies": ["bus", "panel"], "points": [[0, 1, 0], [0, -1, 0]],
                      "type": "hinge", "axis": [0, 1, 0], "built": np.eye(3).tolist()},
                     {"name": "tip", "bodies": ["bus", "ball"], "points": [[1, 0, 0], [-0.5, 0.1, 0]]}]}


@pytest.mark.slow
@pytest.mark.parametrize("leaf_first", [False, True])
def test_a_sphere_on_a_free_joint_spins_about_its_joint_line_a_continuum_held_and_proven(leaf_first) -> None:
    import copy

    cfg = copy.deepcopy(SPHERE)
    if leaf_first:
        joint = cfg["joints"][1]
        joint["bodies"], joint["points"] = joint["bodies"][::-1], joint["points"][::-1]
    system = System.from_config(parse_config(cfg))
    found = search(system.canonical)
    # recognised: settles (it used to run its 60 rounds, every point of the circles "new"), no singular point
    assert found.settled and found.singular == 0 and len(found.ball_spins) == 1
    spin = found.ball_spins[0]
    line = np.array([0.5, -0.1, 0.0]) / np.linalg.norm([0.5, -0.1, 0.0])  # joint point → CM, ball axes
    assert spin.leaf_first == leaf_first and np.allclose(np.abs(spin.axis @ line), 1.0)
    mech = found.mechanism
    # a turn of the sphere about that line is a symmetry of V: the continuum is real
    slot = mech.slots[spin.slot]
    dq = np.zeros((len(found.states), mech.dim))
    dq[:, slot.column:slot.column + 3] = 0.7 * spin.tangent(found.states.relative[:, slot.index], None)
    turned = mech.retract(found.states, dq)
    assert np.allclose(mech.potential(turned), mech.potential(found.states), atol=1e-12)
    assert np.max(mech.residual(turned)) < 1e-8
    form = Formulation.of(mech, found.spins, found.ball_spins)
    assert form.n == 3 + 1 + 2  # the root, the drive, the sphere's swing
    proofs = prove_points(form, *form.chart(found.states))
    assert proofs.proven.all() and proven_distinct(form, proofs) == len(found.states)
    # the stability report removes the spin (Routh) as the verdict does: one coordinate fewer
    from nbody_eq.stability.as_built_report import analyse_as_built

    report = analyse_as_built(system, Mechanism(system).attitudes(found.states.take(np.arange(1)))[0])
    assert report["coordinates"]["removed_spins"] == ["ball"] and report["coordinates"]["free"] == 3 + 1 + 3 - 1


@pytest.mark.slow  # ~3 s: the search and proofs of the continuum are in the fast test above
def test_the_sphere_continuum_in_the_solve() -> None:
    result = solve(System.from_config(parse_config(SPHERE)), stability=True)
    assert [c.kind for c in result.continua] == ["free spin"] and "ball" in result.continua[0].description
    assert {e.multiplicity for e in result.equilibria} == {"continuous"}
    assert {e.stability.removed_spins for e in result.equilibria} == {("ball",)}
    assert all(e.certificate["method"] == "krawczyk" for e in result.equilibria)


@pytest.mark.slow
def test_a_sphere_held_at_its_centre_is_a_3d_continuum_and_the_rest_is_proven_complete() -> None:
    cfg = {"bodies": [{"name": "bus", "mass": 10, "inertia": [3, 4, 5]},
                      {"name": "ball", "mass": 0.5, "shape": {"sphere": {"radius": 0.2}}}],
           "joints": [{"name": "tip", "bodies": ["bus", "ball"], "points": [[1, 0, 0], [0, 0, 0]],
                       "built": np.eye(3).tolist()}]}
    result = solve(System.from_config(parse_config(cfg)), stability=False)
    assert len(result.continua) == 1 and "every axis" in result.continua[0].description
    assert result.complete and result.scope[0].proof == "proven" and result.scope[0].certified_distinct == 24


def test_a_ball_joint_held_in_part_is_reported_as_not_proven_with_its_reason() -> None:
    from nbody_eq.equilibria.as_built import AsBuiltSearch, prove

    mech = Mechanism(System.from_config(parse_config(_with_ball([1.0, 1.0, 1.0], np.eye(3)))).canonical)
    states = State(np.broadcast_to(np.eye(3), (2, 3, 3)).copy(), np.zeros((2, 1)),
                   np.broadcast_to(np.eye(3), (2, 1, 3, 3)).copy())
    records, distinct, why = prove(AsBuiltSearch(mech, states, 0, (4,), 0, True))
    assert distinct == 0 and [r["method"] for r in records] == ["none", "none"] and "free" in why


@pytest.mark.slow
def test_unit_rescaling_gives_the_same_proofs() -> None:
    cfg, system = _system(2, 2, False, True)
    scaled = {**cfg, "bodies": [{**b, "mass": b["mass"] * 1e6,
                                 "shape": {"box": [s * 1e-3 for s in b["shape"]["box"]]}} for b in cfg["bodies"]],
              "joints": [{**j, "points": (np.array(j["points"]) * 1e-3).tolist(),
                          "stiffness": (np.array(j["stiffness"]) * 1e6 * 1e-6).tolist()} for j in cfg["joints"]]}
    a = solve(system, stability=False)
    b = solve(System.from_config(parse_config(scaled)), stability=False)
    assert len(a.equilibria) == len(b.equilibria)
    assert [e.certificate for e in a.equilibria] == [e.certificate for e in b.equilibria]
    assert a.scope[0].certified_distinct == b.scope[0].certified_distinct
    for x, y in zip(a.equilibria, b.equilibria, strict=True):
        assert np.allclose(x.rotations, y.rotations, atol=1e-8)


def test_sign_images_are_distinct_proven_points() -> None:
    _, system = _system(0, 1, False, False)
    found = search(system.canonical)
    form = Formulation.of(found.mechanism, found.spins)
    one = found.states.take(np.arange(1))
    proofs = prove_points(form, *form.chart(sign_images(one)))
    # the four turns of one equilibrium share its chart point, yet are four critical points
    assert proofs.proven.all() and proven_distinct(form, proofs) == 4


def _gravity_torques(mech: Mechanism, form: Formulation, x: np.ndarray) -> np.ndarray:
    """∂U/∂θ (N, m) by central differences of the model's own V, less the springs' k (θ − rest)."""
    k, rest = form.springs
    dV = _central(lambda y: mech.potential(form.state(y)), x, np.eye(form.n)[3:])
    return dV - k * (x[:, 3:] - rest)


@pytest.mark.parametrize(("seed", "hinges", "universal"), [
    (0, 1, False), pytest.param(4, 3, False, marks=pytest.mark.slow),
    pytest.param(1, 2, True, marks=pytest.mark.slow)])
def test_the_springs_reach_holds_every_gravity_torque_and_every_critical_point(seed, hinges, universal):
    """|∂U/∂θ_s| ≤ k_s r_s at sampled states (any attitude, angles within the reach: the bound's last
    round is over that domain), and every critical point of the search lies within r_s of rest_s — while
    r_s is a useful bound (below π)."""
    cfg, system = _system(seed, hinges, universal, True)
    for joint in cfg["joints"]:  # soft springs make the bound below π: gravity and spring compete
        if "stiffness" in joint:
            stiff = joint["stiffness"]
            joint["stiffness"] = [200.0 * v for v in stiff] if isinstance(stiff, list) else 200.0 * stiff
    system = System.from_config(parse_config(cfg))
    mech = Mechanism(system.canonical)
    form = Formulation.of(mech)
    k, rest = form.springs
    reach = form.spring_reach
    sprung = k > 0
    assert np.all(reach[sprung] < np.pi) and np.all(reach[~sprung] == np.pi)
    rng = np.random.default_rng(seed)
    x = np.concatenate([rng.uniform(-0.6, 0.6, (4000, 3)),
                        rest + rng.uniform(-1.0, 1.0, (4000, form.n - 3)) * np.minimum(reach, 3.0)], axis=1)
    torque = np.abs(_gravity_torques(mech, form, x))
    assert np.all(torque[:, sprung] <= (k * reach)[sprung])
    found = search(system)
    angles = form.chart(found.states)[0][:, 3:]
    assert len(angles)
    assert np.all(np.abs(angles - rest)[:, sprung] < reach[sprung])
    low, high = form.joint_boxes()
    assert np.all((angles >= low.min(axis=0)) & (angles <= high.max(axis=0)))
