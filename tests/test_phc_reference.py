"""The homotopy solver against PHCpack's stored answers for systems too large to run phc on live
(n = 5, 6: phc takes 15 s to minutes each).  Regenerate the data with
``python scripts/phc_planar_reference.py``; the live comparisons (n <= 4, and these same sizes under
``-m slow``) are in test_phc_crosscheck.py and test_enumeration_vs_phc.py."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from nbody_eq.homotopy import planar_residuals, solve_planar_system

DATA = json.loads((Path(__file__).parent / "data" / "phc_planar_reference.json").read_text())


def test_reference_records_the_phc_version():
    assert DATA["phc_version"].startswith("PHCv") and DATA["cases"]


@pytest.mark.parametrize("key", sorted(DATA["cases"]))
def test_real_solutions_equal_phc(key):
    case = DATA["cases"][key]
    P = np.array(case["P"])
    n = P.shape[0]
    ours = solve_planar_system(P, seed=0)
    assert ours.certificate.complete, ours.certificate.reason
    assert ours.certificate.bezout == 4**n
    theirs = np.array(case["real"]).reshape(-1, 2 * n)
    mine = ours.real_solutions.reshape(-1, 2 * n)
    assert len(mine) == len(theirs)
    if len(mine):
        dist = np.linalg.norm(mine[:, None] - theirs[None], axis=2)
        assert dist.min(axis=1).max() < 1e-6 and dist.min(axis=0).max() < 1e-6
        assert planar_residuals(P, mine).max() < 1e-10
    # phc's finite solutions, singular or not, are all accounted for by our certificate
    assert ours.certificate.finite_regular + ours.certificate.singular >= case["finite"] - case["singular"]
