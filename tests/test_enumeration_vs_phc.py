"""Real-solution counts of the enumerators against PHCpack on the identical branch systems, and the
exact special-class method against the homotopy solver."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from oracles.phc import solve_planar_phc
from systems import random_system

from nbody_eq.config import load_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.equilibria.planar import (
    attitudes,
    branches,
    planar_equilibria,
    polynomial_system,
    special_class_sines,
    special_matrix,
)
from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual
from nbody_eq.homotopy import solve_planar_system
from nbody_eq.model import System

CONFIGS = Path(__file__).parent.parent / "configs"
PLANAR_AND_COLLINEAR = ("planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear")  # the spatial family
# (on by default for n <= 3) adds the fully 3-D classes: see tests/test_spatial.py for the union



def counts(result):
    return Counter(f for e in result.equilibria for f in e.families)


def sample_branches(system, family, rng, k):
    branch_list, reasons = branches(system, family)
    assert branch_list, reasons
    pick = rng.choice(len(branch_list), size=min(k, len(branch_list)), replace=False)
    return [branch_list[i] for i in pick]


def phc_real_count(P: np.ndarray, ours: np.ndarray, runs: int = 3, tol: float = 1e-6) -> int:
    """Real solutions phc finds for the planar system P, over up to ``runs`` runs (phc draws a new random
    seed each run, and on these exactly-special systems one run now and then loses a few real paths):
    every phc solution must be one of ``ours`` (n cosines then n sines per row), and the union stops
    growing once it has all of them."""
    n = P.shape[1] // 2
    ours_cs = ours.reshape(len(ours), 2, n).transpose(0, 2, 1).reshape(len(ours), -1)  # (c_1, s_1, ...)
    seen = np.zeros(len(ours), bool)
    for _ in range(runs):
        real = solve_planar_phc(P).real
        if len(real) and len(ours_cs):
            dist = np.abs(real[:, None] - ours_cs[None]).max(axis=2)
            assert dist.min(axis=1).max() < tol, "phc found a real solution we do not have"
            seen |= dist.min(axis=0) < tol
        elif len(real):
            raise AssertionError("phc found real solutions, we have none")
        if seen.all():
            break
    return int(seen.sum()) if len(ours) else 0


# ------------------------------------------------------------------ special class (issue 3) vs PHCpack
SLOW = pytest.mark.slow  # phc takes 15-30 s at n = 5; stored answers in test_phc_reference.py
SPECIAL = [pytest.param(n, chain, seed, marks=() if n == 2 else SLOW)
           for n in (2, 3, 4) for chain in (True, False) for seed in (1, 2)] + [pytest.param(5, True, 1, marks=SLOW)]


@pytest.mark.parametrize("n,chain,seed", SPECIAL)
def test_special_class_counts_equal_phc(need_phc, n, chain, seed):
    rng = np.random.default_rng(10 * n + seed)
    system = random_system(rng, n, special=True, chain=chain)
    for family in ("planar-x1x2", "planar-x1x3"):
        # every branch up to n = 3; one sampled branch per plane beyond (phc takes 1.5 s at n = 4)
        for br in sample_branches(system, family, rng, 4 ** n if n <= 3 else 1):
            c, s, continua = special_class_sines(special_matrix(system, br))
            assert not continua
            assert len(c) == phc_real_count(polynomial_system(system, br), np.hstack([c, s])), \
                (family, br.label(system))
            R = attitudes(br, c, s)
            assert np.all(relative_residual(system, R) < 1e-9)


# ------------------------------------------------------------------ general planar (issue 4) vs PHCpack
GENERAL = [pytest.param(n, chain, 1, marks=() if n <= 3 else SLOW) for n in (2, 3, 4) for chain in (True, False)] + [
    pytest.param(5, False, 1, marks=SLOW)]


@pytest.mark.parametrize("n,chain,seed", GENERAL)
@pytest.mark.parametrize("family", ["planar-x1x2", "planar-x1x3", "planar-x2x3"])
def test_general_planar_counts_equal_phc(need_phc, n, chain, seed, family):
    rng = np.random.default_rng(100 * n + seed)
    system = random_system(rng, n, planar=True, chain=chain)
    for br in sample_branches(system, family, rng, 1):
        P = polynomial_system(system, br)
        ours = solve_planar_system(P, seed=seed)
        assert ours.certificate.complete, ours.certificate.reason
        phc = solve_planar_phc(P)
        assert len(ours.real_solutions) == len(phc.real)
        sols = ours.real_solutions.reshape(-1, 2 * n)
        R = attitudes(br, sols[:, 0::2], sols[:, 1::2])
        assert np.all(relative_residual(system, R) < 1e-10)
        assert np.all(inertia_off_diagonality(system, R) < 1e-10)


@pytest.mark.long  # phc takes 80-180 s; its answer is also stored (test_phc_reference.py, general-6)
def test_general_planar_six_bodies_equals_phc(need_phc):
    rng = np.random.default_rng(66)
    system = random_system(rng, 6, planar=True)
    br = sample_branches(system, "planar-x2x3", rng, 1)[0]
    P = polynomial_system(system, br)
    ours = solve_planar_system(P, seed=0)
    assert ours.certificate.complete, ours.certificate.reason
    assert len(ours.real_solutions) == len(solve_planar_phc(P).real)


# ------------------------------------------------------------------ exact special class vs homotopy
@pytest.mark.parametrize("seed", range(4))
def test_special_class_exact_equals_homotopy(seed):
    rng = np.random.default_rng(200 + seed)
    system = random_system(rng, 2 + seed % 3, special=True, chain=seed % 2 == 0)
    for family in ("planar-x1x2", "planar-x1x3"):
        br = sample_branches(system, family, rng, 1)[0]
        c, s, _ = special_class_sines(special_matrix(system, br))
        exact = np.stack([c, s], axis=-1).reshape(len(c), -1)
        ours = solve_planar_system(polynomial_system(system, br), seed=seed)
        assert ours.certificate.complete
        found = ours.real_solutions.reshape(-1, exact.shape[1])
        assert len(found) == len(exact)
        dist = np.abs(found[:, None] - exact[None]).max(axis=2)
        assert dist.min(axis=1).max() < 1e-8 and dist.min(axis=0).max() < 1e-8


# ------------------------------------------------------------------ the paper's counts (SPEC §3)
def test_paper_3_6_branch_has_12_real_of_16_in_each_plane():
    system = System.from_config(load_config(CONFIGS / "paper-3.6.yaml"))
    result = solve_system(system, stability=False, families=PLANAR_AND_COLLINEAR)
    assert result.complete_searched and not result.complete  # the spatial family is not listed: not searched
    # Wittenburg §3.6 reports 12 real of the 16 complex solutions in each plane (SPEC §3, verified)
    assert counts(result) == {"planar-x1x2": 12, "planar-x1x3": 12, "planar-x2x3": 12}
    for s in result.summary:
        if s.method == "homotopy continuation":
            cert = s.certificate
            assert cert["bezout"] == 16 and cert["finite_regular"] == 16


def test_paper_3_6_all_branches_counts():
    system = System.from_config(load_config(CONFIGS / "paper-3.6-all-branches.yaml"))
    result = solve_system(system, stability=False, families=PLANAR_AND_COLLINEAR)
    assert result.complete_searched and not result.complete  # the spatial family is not listed: not searched
    c = counts(result)
    # SPEC §3, "verified, §3.6 example", every branch: 48, 48, 56 classes, 152 distinct in all
    assert (c["planar-x1x2"], c["planar-x1x3"], c["planar-x2x3"]) == (48, 48, 56)
    assert len(result.equilibria) == 152


def test_paper_3_3_all_branches_x2x3_and_total():
    system = System.from_config(load_config(CONFIGS / "paper-3.3-all-branches.yaml"))
    result = solve_system(system, stability=False)
    assert result.complete
    c = counts(result)
    # SPEC §3, "verified, §3.3 example": x2x3 64 classes; all families together 144 distinct
    assert c["planar-x2x3"] == 64
    assert len(result.equilibria) == 144


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_seed_makes_runs_reproducible():
    system = System.from_config(load_config(CONFIGS / "paper-3.6-all-branches.yaml"))
    a = solve_system(system, seed=3, stability=False, families=("planar-x2x3",))
    b = solve_system(system, seed=3, stability=False, families=("planar-x2x3",))
    assert [e.branch for e in a.equilibria] == [e.branch for e in b.equilibria]
    assert np.array_equal(np.array([e.rotations for e in a.equilibria]),
                          np.array([e.rotations for e in b.equilibria]))
    c = solve_system(system, seed=4, stability=False, families=("planar-x2x3",))
    assert len(c.equilibria) == len(a.equilibria)


@pytest.mark.slow
def test_trees_go_through_the_general_solver():
    rng = np.random.default_rng(5)
    system = random_system(rng, 4, planar=True, chain=False)
    result = planar_equilibria(system, "planar-x2x3", seed=1)
    assert result.complete
    assert len(result.rotations) > 0
    assert np.all(relative_residual(system, result.rotations) < 1e-10)
