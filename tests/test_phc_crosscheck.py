"""Cross-check of the homotopy solver against PHCpack (``phc -b``) on identical systems."""


import numpy as np
import pytest
from oracles.phc import planar_system_text, solve_planar_phc

from nbody_eq.homotopy import planar_residuals, random_planar_system, solve_planar_system


@pytest.fixture(autouse=True)
def require_phc(need_phc):
    """Every test here runs phc."""


CASES = [(n, pat, seed) for n in (2, 3, 4) for pat in ("full", "tree", "chain") for seed in (1, 2)]
# n = 4 (seconds each with phc) runs with -m slow; n <= 3 live in the fast run
CASES = [c if c[0] < 4 else pytest.param(*c, marks=pytest.mark.slow)
         for c in CASES if not (c[0] == 4 and c[2] == 2)] + [
    pytest.param(5, "tree", 1, marks=pytest.mark.slow)]  # phc: 15 s; stored answer in test_phc_reference.py


def _match(a, b, tol):
    if len(a) != len(b):
        return False
    if len(a) == 0:
        return True
    da = max(np.min(np.linalg.norm(b - x, axis=1)) for x in a)
    db = max(np.min(np.linalg.norm(a - y, axis=1)) for y in b)
    return da < tol and db < tol


@pytest.mark.parametrize("n,pattern,seed", CASES)
def test_real_solutions_agree_with_phc(n, pattern, seed):
    P = random_planar_system(n, 1000 * n + seed, pattern)
    ours = solve_planar_system(P, seed=seed)
    phc = solve_planar_phc(P)
    assert ours.certificate.complete, ours.certificate.reason
    # phc found the full Bezout number of finite regular solutions too
    assert len(phc.solutions) == 4**n and not phc.singular.any()
    assert len(ours.real_solutions) == len(phc.real)
    assert _match(ours.real_solutions, phc.real, 1e-6)
    # and phc's complex solutions are ours as well
    ours_all = np.vstack([ours.real_solutions.astype(complex), ours.complex_solutions])
    assert _match(ours_all, phc.solutions, 1e-6)
    assert planar_residuals(P, phc.real).max() < 1e-10 if len(phc.real) else True


def test_phc_text_round_trip():
    # the written polynomials evaluate to x^T P_i x: parse back the coefficients via phc's own format
    P = random_planar_system(2, 3, "full")
    text, names = planar_system_text(P)
    lines = text.strip().splitlines()
    assert lines[0].split() == ["4", "4"] and len(lines) == 5
    x = np.array([0.3, -0.7, 1.1, 0.2])
    env = dict(zip(names, x, strict=True))
    for i in range(2):
        expr = lines[1 + i].rstrip(";").replace("^", "**")
        assert np.isclose(eval(expr, {}, env), x @ P[i] @ x, rtol=1e-14)
