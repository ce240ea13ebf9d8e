"""α-certificates (issue 25): a proof per equilibrium that a true isolated solution lies within the stated
radius, that different equilibria are different solutions, and that they are real; closed-form
certificates of the exact families; the per-family proof, the output fields and the gate."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from systems import random_system

from nbody_eq.cli import main
from nbody_eq.config import parse_config
from nbody_eq.equilibria.enumerate import solve
from nbody_eq.equilibria.planar_system import planar_system, random_planar_system, solve_planar_system
from nbody_eq.equilibria.spatial import family_of, spatial_equilibria, spatial_system, unknowns
from nbody_eq.homotopy.alpha import (
    ALPHA_0,
    certify_points,
    distinct_count,
    eigen_forms,
    principal_axes_certificates,
    realified_forms,
)
from nbody_eq.model import System
from nbody_eq.render import documents

CONFIGS = Path(__file__).parent.parent / "configs"
FAST_CONFIGS = ["single-box.yaml", "single-lagrange.yaml", "paper-3.3.yaml"]
SLOW_CONFIGS = ["paper-3.6.yaml", "paper-3.3-all-branches.yaml", "paper-3.6-all-branches.yaml",
                "generic-pair.yaml", "single-debra-delp.yaml"]


@pytest.fixture(scope="module")
def planar_pair():
    """A random planar system of two bodies, its forms and its solutions (8 real, 8 complex)."""
    P = random_planar_system(2, 3)
    res = solve_planar_system(P)
    return planar_system(P), res


def _float_beta_gamma(forms: np.ndarray, x: np.ndarray) -> tuple[float, float]:
    """β and the γ bound in plain floating point, written out from the forms (an independent path)."""
    X = np.concatenate([[1.0], x])
    F = np.array([X @ Q @ X for Q in forms])
    J = np.array([2.0 * (Q @ X)[1:] for Q in forms])
    beta = np.abs(np.linalg.solve(J, F)).max()
    second = max(np.abs(Q[1:, 1:]).sum() for Q in forms)
    return float(beta), float(np.abs(np.linalg.inv(J)).sum(axis=1).max() * second)


def test_the_threshold_is_smales_constant_rounded_down():
    assert ALPHA_0 <= (13 - 3 * np.sqrt(17)) / 4 < ALPHA_0 + 1e-14
    assert 0.1576 < ALPHA_0 < 0.1577


def test_a_known_perturbed_root_fails_the_test_and_a_slightly_perturbed_one_holds_the_root(planar_pair):
    qs, res = planar_pair
    x = res.real_solutions
    rng = np.random.default_rng(5)
    far = certify_points(qs.forms, x + 0.2 * rng.uniform(-1, 1, x.shape))
    assert not far.certified.any() and (far.alpha >= ALPHA_0).all() and np.isinf(far.radius).all()
    near_points = x + 1e-6 * rng.uniform(-1, 1, x.shape)
    near = certify_points(qs.forms, near_points)
    assert near.certified.all()
    distance = np.abs(near_points - x).max(axis=1)  # the true roots (x to ~1e-15)
    assert (distance <= near.radius).all() and (near.radius <= 2 * near.beta * (1 + 1e-12)).all()
    assert (near.radius < 1e-4).all()  # and the ball is small: it locates the root


def test_near_coincident_roots_are_not_certified_distinct(planar_pair):
    qs, res = planar_pair
    x0 = res.real_solutions[:1]
    twins = certify_points(qs.forms, np.vstack([x0, x0 + 1e-13]))
    assert twins.certified.all()
    count, alone = distinct_count(twins.centres, twins.radius)
    assert count == 1 and not alone.any()
    apart = certify_points(qs.forms, res.real_solutions[:2])
    count, alone = distinct_count(apart.centres, apart.radius)
    assert count == 2 and alone.all()


def test_distinct_count_agrees_with_all_pairs_on_random_boxes():
    rng = np.random.default_rng(11)
    centres = rng.uniform(0, 1, (300, 3))
    radius = rng.uniform(0, 0.04, 300)
    radius[::17] = np.inf  # not certified: never counted
    count, alone = distinct_count(centres, radius)
    ok = np.isfinite(radius)
    gap = np.abs(centres[:, None] - centres[None]).max(axis=2)
    meet = (gap <= radius[:, None] + radius[None]) & ok[:, None] & ok[None]
    np.fill_diagonal(meet, False)
    assert np.array_equal(alone, ok & ~meet.any(axis=1))
    from scipy.sparse.csgraph import connected_components
    assert count == connected_components(meet[np.ix_(ok, ok)])[0]


def test_every_finite_solution_of_a_planar_branch_is_certified_and_distinct(planar_pair):
    qs, res = planar_pair
    real = certify_points(qs.forms, res.real_solutions)
    cplx = certify_points(qs.forms, res.complex_solutions)
    assert real.certified.all() and real.real.all()
    assert cplx.certified.all() and not cplx.real.any()  # complex points: not real
    both = real.join(cplx)
    count, _ = distinct_count(both.centres, both.radius)
    assert count == res.certificate.finite_regular == 16 == res.certificate.certified_distinct
    assert res.certificate.proof == "proven"


def test_beta_and_gamma_against_floating_point_and_mpmath(planar_pair):
    mpmath = pytest.importorskip("mpmath")
    qs, res = planar_pair
    x = res.real_solutions[0] + 1e-5 * np.array([1.0, -0.5, 0.25, 0.75])  # β well above round-off
    cert = certify_points(qs.forms, x[None])
    beta_f, gamma_f = _float_beta_gamma(qs.forms, x)
    assert beta_f <= cert.beta[0] <= beta_f * (1 + 1e-9)
    assert gamma_f <= cert.gamma[0] * (1 + 1e-12) and cert.gamma[0] <= gamma_f * (1 + 1e-9)
    mpmath.mp.dps = 40
    X = mpmath.matrix([1.0, *map(float, x)])
    Qs = [mpmath.matrix(Q.tolist()) for Q in qs.forms]
    F = mpmath.matrix([(X.T * Q * X)[0] for Q in Qs])
    J = mpmath.matrix([[2 * (Q * X)[1 + b] for b in range(len(x))] for Q in Qs])
    beta_mp = max(abs(v) for v in mpmath.lu_solve(J, F))
    inv = J ** -1
    norm_inv = max(sum(abs(inv[i, j]) for j in range(len(x))) for i in range(len(x)))
    second = max(mpmath.fsum(abs(mpmath.mpf(float(v))) for v in Q[1:, 1:].ravel()) for Q in qs.forms)
    assert beta_mp <= cert.beta[0] <= beta_mp * (1 + 1e-9)
    assert norm_inv * second <= cert.gamma[0] <= norm_inv * second * (1 + 1e-9)
    assert cert.alpha[0] >= beta_mp * norm_inv * second


def test_realification_is_the_same_system():
    rng = np.random.default_rng(2)
    Q = rng.standard_normal((3, 4, 4)) + 1j * rng.standard_normal((3, 4, 4))
    Q = Q + Q.transpose(0, 2, 1)
    z = rng.standard_normal(3) + 1j * rng.standard_normal(3)
    Z = np.concatenate([[1.0], z])
    G = realified_forms(Q)
    Y = np.concatenate([[1.0], z.real, z.imag])
    F = np.array([Z @ q @ Z for q in Q])
    np.testing.assert_allclose([Y @ g @ Y for g in G], np.concatenate([F.real, F.imag]), rtol=1e-12)


def test_a_principal_axis_is_certified_unless_its_moment_is_repeated():
    K = np.diag([1.0, 2.0, 3.5])
    R = np.eye(3)[None, None]
    good = principal_axes_certificates(K[None], R)
    assert good.certified.all() and good.real.all() and good.radius[0] < 1e-14
    X = np.concatenate([[1.0], R[0, 0, 0], [1.0 / 3.5]])  # (e1, λ = K11 / max K) solves the eigen-system
    assert max(abs(X @ q @ X) for q in eigen_forms(K)) < 1e-16
    symmetric = principal_axes_certificates(np.diag([1.0, 1.0, 3.0])[None], R)
    assert not symmetric.certified.any()  # e1, e2 of a repeated moment are not isolated
    tilted = principal_axes_certificates(K[None], np.array([[[[1, 0.3, 0], [-0.3, 1, 0], [0, 0, 1.0]]]]))
    assert not tilted.certified.any()  # not a principal attitude at all


@pytest.mark.parametrize("name", FAST_CONFIGS)
def test_every_equilibrium_of_the_fast_example_configs_is_certified(name):
    result = solve(System.from_config(_config(name)), stability=False)
    assert result.equilibria and all(e.certified for e in result.equilibria)
    assert all(e.certificate["real"] == "proven" for e in result.equilibria)
    assert result.proven and all(s.proof == "proven" for s in result.scope)
    for s in result.summary:  # every branch: as many distinct certified solutions as it lists (or more)
        assert s.proof == "proven" and s.certified_distinct >= s.solutions


@pytest.mark.slow
@pytest.mark.parametrize("name", SLOW_CONFIGS)
def test_every_equilibrium_of_the_other_two_body_configs_is_certified(name):
    test_every_equilibrium_of_the_fast_example_configs_is_certified(name)


def _config(name: str):
    from nbody_eq.config import load_config

    return load_config(str(CONFIGS / name))


@pytest.mark.parametrize("seed", [0] + [pytest.param(s, marks=pytest.mark.slow) for s in (1, 2, 3)])
def test_every_equilibrium_of_a_random_pair_is_certified_and_the_count_is_proven(seed):
    system = random_system(np.random.default_rng([seed, 25]), 2)
    res = spatial_equilibria(system)
    certs = res.tuple_certificates()
    assert len(certs) and certs.certified.all() and certs.real.all()
    row = res.summary[0]
    assert row["proof"] == "proven" and row["certified_distinct"] == row["certificate"]["bezout"] == 960


@pytest.mark.slow
def test_the_spatial_triple_proves_its_generic_root_count():
    system = random_system(np.random.default_rng([1, 3]), 3)
    res = spatial_equilibria(system)
    row = res.summary[0]
    assert res.tuple_certificates().certified.all()
    assert row["proof"] == "proven" and row["certified_distinct"] == row["certificate"]["bezout"] == 38912


def _scaled_pair(mass: float, length: float) -> System:
    rng = np.random.default_rng(7)
    bodies = [{"name": f"b{i}", "mass": mass * float(rng.uniform(0.5, 5.0)),
               "inertia": (mass * length**2 * np.diag(rng.uniform(0.2, 2.0, 3))).tolist()} for i in range(2)]
    pts = (length * rng.uniform(-2, 2, (2, 3))).tolist()
    return System.from_config(parse_config({"name": "scaled", "bodies": bodies, "joints": [
        {"name": "j", "bodies": ["b0", "b1"], "points": pts}]}))


def test_alpha_is_invariant_under_rescaling_mass_and_length():
    base, scaled = _scaled_pair(1.0, 1.0), _scaled_pair(37.0, 0.013)
    res = spatial_equilibria(base)
    x = unknowns(res.rotations)
    x = x + 1e-6 * np.random.default_rng(1).uniform(-1, 1, x.shape)  # α far above round-off
    alphas = []
    for system in (base, scaled):
        order, fam = family_of(system)
        assert list(order) == [0, 1]
        alphas.append(certify_points(spatial_system(fam.A_blocks()).forms, x))
    np.testing.assert_allclose(alphas[0].alpha, alphas[1].alpha, rtol=1e-6)
    np.testing.assert_allclose(alphas[0].radius, alphas[1].radius, rtol=1e-6)
    assert alphas[0].certified.all()


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.mark.slow
def test_outputs_carry_the_certificate_and_the_gate_reads_the_proof(tmp_path):
    out = tmp_path / "box.json"
    ok = run("solve", CONFIGS / "single-box.yaml", "--format", "json", "-o", out, "--require", "certified", "-q")
    assert ok.exit_code == 0, ok.output
    doc = documents.loads(out.read_text())
    assert doc["schema"] == "nbody-eq/solve/5" and doc["proven"]
    cert = doc["equilibria"][0]["certificate"]
    assert cert["method"] == "closed-form" and cert["real"] == "proven" and 0 < cert["radius"] < 1e-12
    assert doc["scope"][0]["proof"] == "proven" and doc["summary"][0]["certified_distinct"] == 24
    csv = run("solve", CONFIGS / "single-box.yaml", "--format", "csv", "-q").stdout.splitlines()
    header = csv[0].split(",")
    assert header[7:13] == ["certificate_method", "certificate_alpha", "certificate_beta", "certificate_gamma",
                            "certificate_radius", "certificate_real"]
    assert csv[1].split(",")[7] == "closed-form"
    table = run("solve", CONFIGS / "single-box.yaml", "-q", "--wide").stdout
    assert "certified" in table and "proven (24)" in table
    # three bodies: the spatial family is not searched by default, so not every family is proven
    three = run("solve", CONFIGS / "hinged-panels.yaml", "--require", "certified", "-q")
    assert three.exit_code == 3 and "not proven: spatial (none)" in three.stderr


def test_from_reads_solve3_and_checks_the_saved_certificates(tmp_path):
    saved = tmp_path / "box.json"
    assert run("solve", CONFIGS / "single-box.yaml", "--format", "json", "-o", saved, "-q").exit_code == 0
    doc = documents.loads(saved.read_text())
    old = dict(doc, schema="nbody-eq/solve/3", equilibria=[
        {k: v for k, v in e.items() if k != "certificate"} for e in doc["equilibria"]])
    for e in ("summary", "scope"):
        old[e] = [{k: v for k, v in s.items() if k not in ("proof", "certified_distinct")} for s in doc[e]]
    (tmp_path / "old.json").write_text(json.dumps(old))
    back = run("stability", CONFIGS / "single-box.yaml", "--from", tmp_path / "old.json", "-q")
    assert back.exit_code == 0, back.output
    doc["equilibria"][0]["certificate"].update(method="alpha-theory", alpha=0.5)  # an α claim, α too big
    (tmp_path / "bad.json").write_text(json.dumps(doc))
    bad = run("stability", CONFIGS / "single-box.yaml", "--from", tmp_path / "bad.json", "-q")
    assert bad.exit_code == 2 and "equilibria[0]" in bad.stderr and "not below" in bad.stderr
    assert bad.stderr.count("\n") == 1
