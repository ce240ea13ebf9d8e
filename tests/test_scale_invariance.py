"""Issue 11, item 1: the answer — counts, families, branches, verdicts, ids, attitudes — does not depend
on the units the system is written in.  The same system with every mass times 10^k and every length
times 10^j (k, j from -8 to 8) gives the same classes, for every family."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from systems import random_system

from nbody_eq.config import load_config
from nbody_eq.equilibria.enumerate import solve_system
from nbody_eq.model import System
from nbody_eq.model.scaling import rescaled

ROOT = Path(__file__).parent.parent
CONFIGS = ROOT / "configs"
DATA = Path(__file__).parent / "data"

# corners and a few inner points of the (k, j) square; the whole grid is the slow test below
# the four corners of the 10^±8 box in every run; interior points with the slow tests
SCALES = [(-8, -8), (-8, 8), (8, -8), (8, 8)] + [pytest.param(k, j, marks=pytest.mark.slow)
                                                 for k, j in [(7, 0), (0, -6), (-5, 3), (3, 5)]]
FULL_GRID = [(k, j) for k in range(-8, 9, 2) for j in range(-8, 9, 2)]


def load(path: Path) -> System:
    return System.from_config(load_config(path))


def answer(result, *, verdicts: bool) -> dict:
    """What must not change with the units."""
    eqs = result.equilibria
    return {
        "complete": result.complete,
        "ids": [e.id for e in eqs],
        "families": [tuple(e.families) for e in eqs],
        "branches": [e.branch for e in eqs],
        "multiplicity": [e.multiplicity for e in eqs],
        "counts": Counter(f for e in eqs for f in e.families),
        "continua": len(result.continua),
        "diagnostics": len(result.diagnostics),
        "verdicts": [e.verdict for e in eqs] if verdicts else None,
    }


def assert_same(base, other, *, verdicts: bool = False) -> None:
    a, b = answer(base, verdicts=verdicts), answer(other, verdicts=verdicts)
    assert a == b
    Ra = np.array([e.rotations for e in base.equilibria])
    Rb = np.array([e.rotations for e in other.equilibria])
    assert np.allclose(Ra, Rb, atol=1e-8)


@pytest.fixture(scope="module")
def paper_3_3():
    system = load(CONFIGS / "paper-3.3-all-branches.yaml")
    return system, solve_system(system, stability=True)


@pytest.fixture(scope="module")
def paper_3_6():
    system = load(CONFIGS / "paper-3.6-all-branches.yaml")
    return system, solve_system(system, stability=True)


def test_unscaled_counts_are_the_published_ones(paper_3_3, paper_3_6):
    # 144 and 152 planar / collinear classes: SPEC §3 ("verified", §3.3 and §3.6 examples); §3.6 has 240
    # fully spatial ones besides (no published count: the homotopy's, certified by its path accounting;
    # the spatial solver agrees with PHCpack on generic pairs, tests/test_spatial_phc.py)
    assert len(paper_3_3[1].equilibria) == 144 and paper_3_3[1].complete
    found = paper_3_6[1]
    assert found.complete and len(found.equilibria) == 392
    assert sum(e.families != ("spatial",) for e in found.equilibria) == 152


@pytest.mark.parametrize("k,j", SCALES)
def test_paper_3_3_all_branches_is_unit_free(paper_3_3, k, j):
    system, base = paper_3_3
    other = solve_system(rescaled(system, 10.0**k, 10.0**j), stability=(k, j) == (8, 8))
    assert_same(base, other, verdicts=(k, j) == (8, 8))


@pytest.mark.parametrize("k,j", SCALES)
def test_paper_3_6_all_branches_is_unit_free(paper_3_6, k, j):
    system, base = paper_3_6
    other = solve_system(rescaled(system, 10.0**k, 10.0**j), stability=(k, j) == (-8, 8))
    assert_same(base, other, verdicts=(k, j) == (-8, 8))


def test_mass_times_1e7_keeps_every_x2x3_solution():
    """The reproducer of the issue: masses x 1e7 gave 112 classes, complete, every x2x3 branch with
    0 solutions and 16 'singular' endpoints."""
    system = load(CONFIGS / "paper-3.3-all-branches.yaml")
    result = solve_system(rescaled(system, 1e7), stability=False)
    assert len(result.equilibria) == 144 and result.complete  # SPEC §3, "verified, §3.3 example"
    x2x3 = [s for s in result.summary if s.family == "planar-x2x3"]
    assert len(x2x3) == 4
    for s in x2x3:
        assert s.solutions == 16
        assert s.certificate["finite_regular"] == 16 and s.certificate["singular"] == 0
    assert not result.continua


@pytest.mark.parametrize("seed,kind", [pytest.param(1, "planar", marks=pytest.mark.slow), (2, "special"),
                                       pytest.param(3, "planar", marks=pytest.mark.slow), (4, "general")])
def test_random_systems_are_unit_free(seed, kind):
    rng = np.random.default_rng(seed)
    n = 2 if kind == "planar" else 3
    system = random_system(rng, n, planar=kind == "planar", special=kind == "special", chain=seed % 2 == 0)
    base = solve_system(system, stability=False)
    assert base.complete_searched and base.complete == (n <= 2)  # three bodies: spatial not searched
    for k, j in [(8, -8), (-8, 8)]:
        assert_same(base, solve_system(rescaled(system, 10.0**k, 10.0**j), stability=False))


@pytest.mark.slow  # seconds: with -m slow (keeps the README test command under two minutes)
def test_si_station_pair_equals_its_rescaled_copy():
    """A 300 t pair in kg and m: the same classes as in units of 100 t and km (it gave 176 classes and
    16 bogus singular continua against 192 before)."""
    si = load(DATA / "station-pair-si.yaml")
    base = solve_system(si, stability=True)
    assert base.complete and not base.continua
    assert sum(e.families != ("spatial",) for e in base.equilibria) == 192
    for mass, length in [(1e-5, 1.0), (1e-5, 1e-3), (1.0, 1e-3)]:
        assert_same(base, solve_system(rescaled(si, mass, length), stability=True), verdicts=True)


def test_dimensionless_system_is_the_same_whatever_the_units():
    system = load(DATA / "station-pair-si.yaml")
    a = system.dimensionless
    b = rescaled(system, 1e-5, 1e3).dimensionless
    assert a.total_mass == pytest.approx(1.0) and a.length_scale == pytest.approx(1.0)
    assert np.allclose(a.A, b.A, rtol=1e-13, atol=1e-15)
    assert system.units.mass == pytest.approx(3e5)
    assert np.allclose(a.A * system.units.inertia, system.A, rtol=1e-13)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["paper-3.3-all-branches.yaml", "paper-3.6-all-branches.yaml"])
def test_full_grid_of_units(name):
    system = load(CONFIGS / name)
    base = solve_system(system, stability=False)
    for k, j in FULL_GRID:
        assert_same(base, solve_system(rescaled(system, 10.0**k, 10.0**j), stability=False))


@pytest.mark.slow
@pytest.mark.parametrize("seed", range(12))
def test_random_systems_full_grid(seed):
    rng = np.random.default_rng(1000 + seed)
    system = random_system(rng, 2 + seed % 3, planar=seed % 3 == 0, special=seed % 3 == 1,
                           chain=seed % 2 == 0)
    base = solve_system(system, stability=False)
    for k, j in FULL_GRID[::3]:
        assert_same(base, solve_system(rescaled(system, 10.0**k, 10.0**j), stability=False))
