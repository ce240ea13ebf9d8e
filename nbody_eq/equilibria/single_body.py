"""Single rigid body (3.1): equilibrium exactly when the principal axes lie along the orbit axes."""

from __future__ import annotations

import itertools

import numpy as np

from nbody_eq.equilibria import FamilyResult
from nbody_eq.equilibria.budget import Budget
from nbody_eq.homotopy.alpha import distinct_count, principal_axes_certificates, proof_of
from nbody_eq.model import System
from nbody_eq.model.inertia import principal_axes


def signed_permutations() -> np.ndarray:
    """The 24 proper rotations that map the coordinate axes onto coordinate axes.

    Returns
    -------
    numpy.ndarray
        (24, 3, 3).
    """
    mats = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            S = np.zeros((3, 3))
            S[list(perm), range(3)] = signs
            if np.linalg.det(S) > 0:
                mats.append(S)
    return np.array(mats)


def principal_attitudes(inertia: np.ndarray) -> np.ndarray:
    """The 24 attitudes that put the principal axes along x1, x2, x3.

    Parameters
    ----------
    inertia : numpy.ndarray
        (3, 3), body axes.

    Returns
    -------
    numpy.ndarray
        R (24, 3, 3), body -> orbit.
    """
    _, axes = principal_axes(inertia)
    return signed_permutations() @ axes.T


def single_body_equilibria(system: System, budget: Budget | None = None) -> FamilyResult:
    """All 24 attitudes of a lone body; the classes (6 for a triaxial body) are formed by the caller.
    Works on the canonical system (:attr:`System.canonical`; the attitudes are the same).

    Parameters
    ----------
    system : System
        The (canonical) system.
    budget : Budget, optional
        The attitude tuples the family may build.

    Returns
    -------
    FamilyResult
        The 24 tuples (none, incomplete, when the budget refuses them).
    """
    system = system.canonical
    if budget is not None and not budget.admit(24):
        return FamilyResult.empty("single-body", 1, complete=False,
                                  diagnostics=[budget.refusal("single-body", 24)])
    rotations = principal_attitudes(system.inertias[0])[:, None]
    certs = principal_axes_certificates(system.inertias[:1], rotations)
    distinct, _ = distinct_count(rotations.reshape(len(rotations), -1), certs.radius_or_inf())
    return FamilyResult("single-body", rotations, ["principal axes along orbit axes"] * len(rotations),
                        summary=[{"family": "single-body", "branch": "-", "tuples": len(rotations),
                                  "method": "exact (3.1)", "complete": True, "certified_distinct": distinct,
                                  "proof": proof_of(True, distinct, len(rotations))}],
                        certificates=certs)
