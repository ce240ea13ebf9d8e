"""Enumerate every equilibrium of a system: run the family enumerators, verify, merge classes of
dynamical equivalence, label families geometrically, attach stability verdicts."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from nbody_eq.equivalence import classes, multiplicity
from nbody_eq.families import FAMILIES, FamilyResult
from nbody_eq.model import System
from nbody_eq.verify import inertia_off_diagonality, relative_residual

RESIDUAL_TOL = 1e-9
GEOMETRY_TOL = 1e-7  # relative to the system's length scale


@dataclass
class Equilibrium:
    """One class of dynamically equivalent equilibrium attitude tuples."""

    id: str
    rotations: np.ndarray  # (n, 3, 3), R_i = Θ(i)ᵀ, body axes -> orbit axes
    families: list[str]
    multiplicity: int | str
    residual: float
    off_diagonality: float
    branch: str
    stability: dict | None = None


@dataclass
class SolveResult:
    """Everything ``nbody-eq solve`` reports for one system."""

    system: System
    equilibria: list[Equilibrium]
    continua: list[dict] = field(default_factory=list)
    complete: bool = True
    diagnostics: list[str] = field(default_factory=list)
    summary: list[dict] = field(default_factory=list)


def geometric_families(system: System, rotations: np.ndarray, tol: float = GEOMETRY_TOL) -> list[list[str]]:
    """For each tuple (m, n, 3, 3), the families whose geometric condition it meets: all CMs and joint
    points in an orbit-frame plane, or on one line through the system CM."""
    rotations = np.asarray(rotations).reshape(-1, system.n, 3, 3)
    if system.n == 1:
        return [["single-body"] for _ in range(len(rotations))]
    cms = system.cm_positions(rotations)  # (m, n, 3)
    pts = [cms]
    for i in range(system.n):
        local = system.points_of[i][1:]
        if len(local):
            pts.append(cms[:, i, None, :] + np.einsum("mxa,pa->mpx", rotations[:, i], local))
    P = np.concatenate(pts, axis=1) / system.length_scale  # (m, p, 3), from the system CM
    flat = np.abs(P).max(axis=1)  # (m, 3): extent along each orbit axis
    planar = {"planar-x1x2": flat[:, 2] <= tol, "planar-x1x3": flat[:, 1] <= tol,
              "planar-x2x3": flat[:, 0] <= tol}
    sv = np.linalg.svd(P, compute_uv=False)  # rank <= 1: one line through the CM
    line = sv[:, 1] <= tol * np.maximum(sv[:, 0], 1.0)
    out = []
    for k in range(len(rotations)):
        fams = [f for f in FAMILIES[1:4] if planar[f][k]]
        if line[k]:
            fams.append("collinear")
        out.append(fams)
    return out


def enumerate_families(system: System, *, seed: int = 0) -> list[FamilyResult]:
    """Run every family enumerator that applies to this system."""
    if system.n == 1:
        from nbody_eq.families.single_body import single_body_equilibria

        return [single_body_equilibria(system)]
    results = []
    try:
        from nbody_eq.families.planar import planar_equilibria
    except ImportError:  # pragma: no cover - during development of the planar families
        planar_equilibria = None
    try:
        from nbody_eq.families.collinear import collinear_equilibria
    except ImportError:  # pragma: no cover
        collinear_equilibria = None
    for family in FAMILIES[1:4]:
        if planar_equilibria is None:
            results.append(FamilyResult.empty(family, system.n, complete=False,
                                              diagnostics=[f"{family}: not enumerated by this version"]))
        else:
            results.append(planar_equilibria(system, family, seed=seed))
    if collinear_equilibria is None:
        results.append(FamilyResult.empty("collinear", system.n, complete=False,
                                          diagnostics=["collinear: not enumerated by this version"]))
    else:
        results.append(collinear_equilibria(system))
    return results


def solve_system(system: System, *, seed: int = 0, stability: bool = True) -> SolveResult:
    """Every equilibrium the enumerators can certify, one per class of dynamical equivalence."""
    found = enumerate_families(system, seed=seed)
    diagnostics = [d for r in found for d in r.diagnostics]
    continua = [c for r in found for c in r.continua]
    summary = [s for r in found for s in r.summary]
    complete = all(r.complete for r in found)
    rotations = np.concatenate([r.rotations for r in found]) if found else np.zeros((0, system.n, 3, 3))
    branches = [b for r in found for b in r.branches]
    result = SolveResult(system, [], continua, complete, diagnostics, summary)
    if len(rotations) == 0:
        return result
    residual = relative_residual(system, rotations)
    off = inertia_off_diagonality(system, rotations)
    bad = (residual >= RESIDUAL_TOL) | (off >= RESIDUAL_TOL) | ~np.isfinite(residual)
    if bad.any():
        result.complete = False
        result.diagnostics.append(
            f"{int(bad.sum())} candidate tuple(s) failed the verifier (worst relative residual "
            f"{float(np.nanmax(residual)):.2e}); they are not reported")
        keep = ~bad
        rotations, residual, off = rotations[keep], residual[keep], off[keep]
        branches = [b for b, k in zip(branches, keep, strict=True) if k]
    _, reps = classes(system, rotations)
    fams = geometric_families(system, rotations[reps])
    mult = multiplicity(system)
    for k, (idx, families) in enumerate(zip(reps, fams, strict=True)):
        result.equilibria.append(Equilibrium(
            id=f"E{k + 1:04d}", rotations=rotations[idx], families=families, multiplicity=mult,
            residual=float(residual[idx]), off_diagonality=float(off[idx]), branch=branches[idx]))
    if stability:
        attach_stability(result)
    return result


def attach_stability(result: SolveResult) -> None:
    """Fill each equilibrium's ``stability`` from the stability module, when it is available."""
    try:
        from nbody_eq.stability import assess
    except ImportError:
        result.diagnostics.append("stability: verdicts not available in this version")
        return
    if not result.equilibria:
        return
    verdicts = assess(result.system, np.array([e.rotations for e in result.equilibria]))
    for eq, verdict in zip(result.equilibria, verdicts, strict=True):
        eq.stability = verdict
