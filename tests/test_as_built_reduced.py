"""Issue 20, the reduced proof of completeness of the mechanism as built: M(θ) as a trigonometric
polynomial against the products of the attitudes; the eigen-enclosures against numpy's eigenpairs and
finite differences; F_σ against the full potential's gradient at the eigenframe (a different derivation);
the bootstrap isolation on random interval matrices; ε-inflation of a zero on a face; and the proof
against the independent oracle's multi-start Newton search."""

from __future__ import annotations

import numpy as np
import pytest

from nbody_eq.equilibria.as_built import search
from nbody_eq.equilibria.as_built_certificate import Formulation, chart_coordinates
from nbody_eq.equilibria.as_built_fourier import TrigonometricM
from nbody_eq.equilibria.as_built_jets import BALLS, FLOATS, Jet
from nbody_eq.equilibria.as_built_reduced import (
    PERMUTATIONS,
    Reduced,
    _isolate,
    certify_reduced,
    eigen_enclosure,
)
from nbody_eq.intervals import Ball
from nbody_eq.krawczyk import branch_and_prune, identify_copies, inflate_leftovers
from nbody_eq.model.as_built import Mechanism
from tests.test_as_built_certificate import _system


def _form(seed: int, hinges: int, universal: bool, springs: bool) -> tuple[dict, Formulation]:
    cfg, system = _system(seed, hinges, universal, springs)
    return cfg, Formulation.of(Mechanism(system.canonical))


@pytest.mark.parametrize(("seed", "hinges", "universal"), [
    (0, 1, False), pytest.param(1, 2, True, marks=pytest.mark.slow),
    pytest.param(3, 3, False, marks=pytest.mark.slow)])
def test_the_trigonometric_expansion_is_M_and_encloses_it_tightly(seed, hinges, universal) -> None:
    _, form = _form(seed, hinges, universal, True)
    rng = np.random.default_rng(seed)
    m = form.n - 3
    theta = rng.uniform(-3.0, 3.0, (20, m))
    naive = form._M(Jet.variables(theta, FLOATS))  # the products P_i A P_jᵀ, by the generic jets
    trig = TrigonometricM.of(form).jet(theta, FLOATS)
    for a, b in ((trig.v, naive.v), (trig.g, naive.g), (trig.H, naive.H)):
        assert np.max(np.abs(a - b)) < 1e-13 * max(1.0, np.abs(b).max())
    c = rng.uniform(-3.0, 3.0, (3, m))
    X = Ball.from_bounds(c - 0.05, c + 0.05)
    box = TrigonometricM.of(form).jet(X, BALLS)
    wide = form._M(Jet.variables(X, BALLS))
    for k in range(3):  # every point of each box is enclosed
        pts = c[k] + rng.uniform(-0.05, 0.05, (50, m))
        at = TrigonometricM.of(form).jet(pts, FLOATS)
        assert np.all(box.v[k].contains(at.v)) and np.all(box.g[k].contains(at.g))
        assert np.all(box.H[k].contains(at.H))
    assert np.median(box.v.rad) < np.median(wide.v.rad)  # and tighter than the products' enclosure


@pytest.mark.parametrize(("seed", "hinges", "universal"), [
    (0, 1, False), pytest.param(1, 2, True, marks=pytest.mark.slow)])
def test_F_sigma_is_the_full_gradient_at_the_eigenframe_and_its_jacobian_the_derivative(seed, hinges,
                                                                                        universal) -> None:
    """At the attitude whose rows are M's eigenvectors in the order σ the full potential's attitude
    gradient vanishes and its joint gradient is F_σ (the envelope theorem); ∇F_σ matches differences."""
    _, form = _form(seed, hinges, universal, True)
    red = Reduced(form)
    rng = np.random.default_rng(seed + 10)
    theta = rng.uniform(-3.0, 3.0, (6, red.m))
    for sigma in PERMUTATIONS:
        F, J = red.gradient(theta, sigma)
        v, _ = chart_coordinates(red.frames(theta, sigma))
        _, g, _ = form.potential(np.concatenate([v, theta], axis=1))
        scale = np.abs(g).max()
        assert np.max(np.abs(g[:, :3])) < 1e-10 * scale
        assert np.max(np.abs(g[:, 3:] - F)) < 1e-10 * scale
        h = 1e-6
        diff = np.stack([(red.gradient(theta + h * e, sigma)[0] - red.gradient(theta - h * e, sigma)[0]) / (2 * h)
                         for e in np.eye(red.m)], axis=-1)
        assert np.max(np.abs(diff - J)) < 1e-6 * np.abs(J).max()


def test_eigen_enclosures_hold_every_point_of_their_boxes() -> None:
    _, form = _form(2, 2, False, True)
    red = Reduced(form)
    rng = np.random.default_rng(3)
    c = rng.uniform(-3.0, 3.0, (30, red.m))
    X = Ball.from_bounds(c - 0.02, c + 0.02)
    sigma = PERMUTATIONS[4]
    F, J = red.enclose(X, sigma)
    M, _ = red.terms(X, BALLS)
    Mc, _ = red.terms(Ball(X.mid), BALLS)
    eig = eigen_enclosure(M.v, M.g, M.H, np.linalg.eigh(Mc.v.mid)[1], Mc.v)
    assert eig.ok.mean() > 0.5
    for k in np.flatnonzero(eig.ok):
        pts = c[k] + rng.uniform(-0.02, 0.02, (40, red.m))
        Fp, Jp = red.gradient(pts, sigma)
        lam = np.linalg.eigvalsh(red.terms(pts, FLOATS)[0].v)
        assert np.all(eig.values[k].contains(lam))
        assert np.all(F[k].contains(Fp)) and np.all(J[k].contains(Jp))


def test_the_bootstrap_isolates_eigenvalues_only_where_they_are_isolated() -> None:
    """Random symmetric interval matrices near diagonal (off-diagonal up to the gaps, where Gershgorin's
    discs overlap): where ``_isolate`` says proven, every sampled member's sorted eigenvalues lie within
    ρ of its diagonal entries; a matrix with a double eigenvalue is never proven."""
    from nbody_eq.equilibria.as_built_reduced import _eigenvector_bounds  # noqa: F401 (used by _isolate)

    rng = np.random.default_rng(5)
    B = 400
    d = np.sort(rng.uniform(0.0, 1.0, (B, 3)), axis=1)
    mid = np.zeros((B, 3, 3))
    mid[:, np.arange(3), np.arange(3)] = d
    gaps = np.diff(d, axis=1).min(axis=1)
    off = rng.uniform(0.0, 1.0, (B, 1, 1)) * gaps[:, None, None] * np.ones((B, 3, 3)) * (1 - np.eye(3))
    N = Ball(mid, off + 1e-3 * gaps[:, None, None] * np.eye(3))
    diag = Ball(d, 1e-3 * gaps[:, None] * np.ones((B, 3)))
    start = np.zeros((B, 3))
    rho, _, ok = _isolate(diag, N.mag * (1 - np.eye(3)), start)
    gershgorin = (N.mag * (1 - np.eye(3))).sum(axis=-1)
    assert ok.any() and np.any(ok & (gershgorin.max(axis=1) > gaps / 2))  # beyond Gershgorin's reach
    for b in np.flatnonzero(ok):
        for _ in range(20):
            E = rng.uniform(-1.0, 1.0, (3, 3)) * N.rad[b]
            A = mid[b] + (E + E.T) / 2
            lam = np.linalg.eigvalsh(A)
            assert np.all(np.abs(lam - np.diag(A)) <= rho[b] + 1e-15)
    double = Ball(np.diag([0.0, 1.0, 1.0])[None], 1e-3 * np.ones((1, 3, 3)))
    diag2 = Ball(np.array([[0.0, 1.0, 1.0]]), 1e-3 * np.ones((1, 3)))
    assert not _isolate(diag2, double.mag * (1 - np.eye(3)), np.zeros((1, 3)))[2][0]


def test_a_zero_on_the_faces_of_its_boxes_is_certified_by_inflation_and_counted_once() -> None:
    """F(x) = (x1, x2) with boxes cut exactly through the zero: no box certifies it (it sits on their
    faces); ε-inflation does, in each of the four boxes about it, and identify_copies makes them one."""
    def enclose(X: Ball):
        B, n = X.shape
        return X * 1.0, Ball(np.broadcast_to(np.eye(n), (B, n, n)).copy())

    low = np.array([[-1.0, -1.0], [0.0, -1.0], [-1.0, 0.0], [0.0, 0.0]])
    out = branch_and_prune(enclose, low, low + 1.0, min_width=1e-7)
    assert len(out.certified) == 0 and len(out.left_low) > 0
    out = inflate_leftovers(enclose, out, np.full(2, 2.0))
    assert out.complete and len(out.certified) >= 2
    c = out.certified
    same, undecided = identify_copies([(np.arange(len(c)), c.zero_low, c.zero_high)], c.zero_low, c.zero_high,
                                      c.low, c.high)
    assert undecided == 0 and len(set(same)) == 1


def bus_with_arrays(count: int) -> dict:
    """A 1 t bus with ``count`` 40 kg wings on sprung drive hinges about the faces' normals (the
    satellites of benchmarks/as_built.py)."""
    faces = (((0, 1, 0), 1.0), ((0, -1, 0), 1.0), ((1, 0, 0), 0.9))
    joints = []
    for k in range(count):
        normal, offset = faces[k]
        e1, e3 = np.array(normal, float), np.array([0.0, 0.0, 1.0])
        C = np.column_stack([e1, np.cross(e3, e1), e3])
        joints.append({"name": f"sada{k + 1}", "bodies": ["bus", f"array{k + 1}"],
                       "points": [(e1 * offset).tolist(), [-2.5, 0.0, 0.0]], "type": "hinge",
                       "axis": list(normal), "built": C.tolist(), "rest": (30.0, 25.0, -20.0)[k],
                       "stiffness": 2.0e-5})
    bodies = [{"name": "bus", "mass": 1000.0, "shape": {"box": [1.8, 2.0, 2.2]}}]
    bodies += [{"name": f"array{k + 1}", "mass": 40.0, "shape": {"box": [5.0, 2.0, 0.04]}} for k in range(count)]
    return {"name": "bus", "bodies": bodies, "joints": joints, "orbit": {"radius": 7.0e6}}


@pytest.mark.parametrize("case", ["random-1", pytest.param("bus-2", marks=pytest.mark.slow),
                                  pytest.param("bus-3", marks=pytest.mark.slow),
                                  pytest.param("bus-arrays-as-built", marks=pytest.mark.slow)])
def test_the_reduced_proof_holds_every_critical_point_the_oracle_finds(case: str) -> None:
    """Complete, every point proven in the full coordinates, and the independent oracle's multi-start
    Newton (its own model of V, full and reduced starts) finds exactly the same set."""
    from nbody_eq.config import parse_config
    from nbody_eq.model import System

    oracle = pytest.importorskip("tests.oracles.as_built")
    if case == "random-1":
        cfg, system = _system(0, 1, False, False)
        seed = 0
    elif case == "bus-arrays-as-built":  # the example file: its drives' springs bound their angles
        import pathlib

        import yaml

        path = pathlib.Path(__file__).parent.parent / "configs" / f"{case}.yaml"
        cfg, seed = yaml.safe_load(path.read_text()), 0
        system = System.from_config(parse_config(cfg))
    else:
        cfg, seed = bus_with_arrays(int(case[-1])), 1
        system = System.from_config(parse_config(cfg))
    form = Formulation.of(Mechanism(system.canonical))
    cert = certify_reduced(form)
    assert cert.complete, cert.reason()
    assert len(cert.states) == 4 * cert.zeros and cert.points.proven.all()
    theirs = oracle.AsBuilt(cfg)
    crit = oracle.critical_points(theirs, 400, seed=seed, reduced=64)
    R, _ = theirs.kinematics(crit.conf)
    mine = Mechanism(system.canonical).attitudes(cert.states).reshape(len(cert.states), -1)
    keys = R.reshape(len(R), -1)
    gap = np.max(np.abs(keys[:, None] - mine[None]), axis=2)
    assert np.all(gap.min(axis=1) < 1e-6)  # every oracle point is one of the proof's
    assert len(crit.conf) <= len(cert.states)
    found = search(system.canonical, seed=seed)  # and the library's search agrees
    assert len(found.states) == len(cert.states)


@pytest.mark.slow
def test_near_an_eigenvalue_crossing_the_budget_runs_out_and_the_proof_says_where() -> None:
    """A strongly coupled mechanism whose frozen moments nearly cross (gap ~1e-3 of their spread): the
    reduced proof cannot isolate the frames there, spends its budget and names it — never complete."""
    _, form = _form(1, 2, True, True)
    cert = certify_reduced(form, max_boxes=40)
    assert not cert.complete and cert.budget_spent and "budget" in cert.reason()
