"""Enumerate every equilibrium of a system: run the family enumerators, verify, merge classes of
dynamical equivalence, label families geometrically, attach stability verdicts."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from nbody_eq.equilibria import FAMILIES, FamilyResult
from nbody_eq.equilibria.equivalence import cluster, features, multiplicity
from nbody_eq.equilibria.residual import inertia_off_diagonality, relative_residual
from nbody_eq.model import System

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
    notes: list[str] = field(default_factory=list)


def geometric_families(system: System, rotations: np.ndarray, tol: float = GEOMETRY_TOL) -> np.ndarray:
    """For each tuple (m, n, 3, 3), which families' geometric condition it meets (m, 5) boolean in the
    order of FAMILIES: all CMs and joint points in an orbit-frame plane, or on one line through the
    system CM.

    A body's ``normal`` restricts the families: planar-x1x2 (x1x3, x2x3) also needs that body axis along
    +x3 (+x2, +x1); collinear needs one plane containing the line whose normal it is, for every such body."""
    rotations = np.asarray(rotations).reshape(-1, system.n, 3, 3)
    member = np.zeros((len(rotations), len(FAMILIES)), dtype=bool)
    if system.n == 1:
        member[:, 0] = True
        return member
    cms = system.cm_positions(rotations)  # (m, n, 3)
    pts = [cms]
    for i in range(system.n):
        local = system.points_of[i][1:]
        if len(local):
            pts.append(cms[:, i, None, :] + np.einsum("mxa,pa->mpx", rotations[:, i], local))
    P = np.concatenate(pts, axis=1) / system.length_scale  # (m, p, 3), from the system CM
    extent = np.abs(P).max(axis=1)  # (m, 3): extent along each orbit axis
    # one line through the CM: the points' second-moment matrix has rank 1 (a cheap screen: the sum of
    # its principal 2x2 minors vanishes), then every point is parallel to the farthest one
    M = np.einsum("mpx,mpy->mxy", P, P, optimize=True)
    trace = np.einsum("mxx->m", M)
    minors = 0.5 * (trace**2 - np.einsum("mxy,myx->m", M, M))
    candidate = np.nonzero(minors <= 1e-8 * trace**2 + 1e-300)[0]
    line = np.zeros(len(P), dtype=bool)
    direction = np.zeros((len(P), 3))
    Pc = P[candidate]
    far = Pc[np.arange(len(Pc)), np.argmax(np.einsum("mpx,mpx->mp", Pc, Pc), axis=1)]
    direction[candidate] = far / np.maximum(np.linalg.norm(far, axis=1), 1e-300)[:, None]
    line[candidate] = np.abs(np.cross(Pc, direction[candidate][:, None, :])).max(axis=(1, 2)) <= tol
    # normal_ok[:, p]: every body with a `normal` has it along +x_p
    normal_ok = np.ones((len(rotations), 3), dtype=bool)
    for i, body in enumerate(system.bodies):
        if body.normal is not None:
            image = rotations[:, i] @ body.normal  # (m, 3), orbit axes
            normal_ok &= np.abs(image[:, None, :] - np.eye(3)[None]).max(axis=-1) <= 1e-7
    in_plane = (extent <= tol) & normal_ok  # in_plane[:, p]: in the plane with normal x_p
    line_ok = line & np.any((np.abs(direction) <= tol) & normal_ok, axis=1)
    member[:, 1:4] = in_plane[:, [2, 1, 0]]  # planar-x1x2, -x1x3, -x2x3
    member[:, 4] = line_ok
    member[:, 5] = True  # spatial: every equilibrium (solve_system keeps it only when searched)
    return member


def enumerate_families(system: System, *, seed: int = 0, families: tuple[str, ...] | None = None,
                       progress: Callable[[str], None] | None = None) -> list[FamilyResult]:
    """Run every family enumerator that applies to this system (or only those in ``families``)."""
    if system.n == 1:
        from nbody_eq.equilibria.single_body import single_body_equilibria

        return [single_body_equilibria(system)]
    from nbody_eq.equilibria.collinear import collinear_equilibria
    from nbody_eq.equilibria.planar import planar_equilibria

    wanted = set(FAMILIES if not families else families)
    results = [planar_equilibria(system, family, seed=seed) for family in FAMILIES[1:4] if family in wanted]
    if "collinear" in wanted:
        results.append(collinear_equilibria(system))
    if "spatial" in wanted:
        from nbody_eq.equilibria.spatial import spatial_equilibria

        results.append(spatial_equilibria(system, seed=seed, progress=progress))
    return results


def solve_system(system: System, *, seed: int = 0, stability: bool = True,
                 families: tuple[str, ...] | None = None,
                 progress: Callable[[str], None] | None = None) -> SolveResult:
    """Every equilibrium the enumerators can certify, one per class of dynamical equivalence.

    ``families`` restricts the enumeration (and ``complete`` then speaks of those families only)."""
    found = enumerate_families(system, seed=seed, families=families, progress=progress)
    diagnostics = [d for r in found for d in r.diagnostics]
    continua = [c for r in found for c in r.continua]
    summary = [s for r in found for s in r.summary]
    complete = all(r.complete for r in found)
    rotations = np.concatenate([r.rotations for r in found]) if found else np.zeros((0, system.n, 3, 3))
    branches = [b for r in found for b in r.branches]
    for r in found:  # the concatenated copy is the one kept (halves the peak for 10⁵–10⁶ tuples)
        r.rotations = None
    notes = [m for r in found for m in r.notes]
    result = SolveResult(system, [], continua, complete, diagnostics, summary, notes)
    if len(rotations) == 0:
        return result
    residual, off, feats, member = _per_tuple_checks(system, rotations)
    member[:, FAMILIES.index("spatial")] = any(r.family == "spatial" and r.summary for r in found)
    bad = (residual >= RESIDUAL_TOL) | (off >= RESIDUAL_TOL) | ~np.isfinite(residual)
    if bad.any():
        result.complete = False
        result.diagnostics.append(
            f"{int(bad.sum())} candidate tuple(s) failed the verifier (worst relative residual "
            f"{float(np.nanmax(residual)):.2e}); they are not reported")
        keep = ~bad
        rotations, residual, off = rotations[keep], residual[keep], off[keep]
        feats, member = feats[keep], member[keep]
        branches = [b for b, k in zip(branches, keep, strict=True) if k]
    if len(rotations) == 0:
        return result
    labels = cluster(feats)
    # a class meets a family's condition when one of its tuples does (a `normal` singles out members);
    # its representative is the first tuple that meets one
    union = np.stack([np.bincount(labels, weights=member[:, k], minlength=labels.max() + 1) > 0
                      for k in range(len(FAMILIES))], axis=1)
    order = np.lexsort((np.arange(len(labels)), ~member.any(axis=1), labels))
    reps = order[np.searchsorted(labels[order], np.arange(len(union)))]
    keep = union.any(axis=1)
    dropped = int((~keep).sum())
    if dropped:
        result.diagnostics.append(f"{dropped} verified equilibrium class(es) meet no family's geometric "
                                  "condition (with the bodies' `normal`s) and are not listed")
    reps, union = reps[keep], union[keep]
    fams = [[f for f, m in zip(FAMILIES, row, strict=True) if m] for row in union]
    mult = multiplicity(system)
    for k, (idx, families) in enumerate(zip(reps, fams, strict=True)):
        result.equilibria.append(Equilibrium(
            id=f"E{k + 1:04d}", rotations=rotations[idx], families=families, multiplicity=mult,
            residual=float(residual[idx]), off_diagonality=float(off[idx]), branch=branches[idx]))
    if stability:
        attach_stability(result)
    return result


def _per_tuple_checks(system: System, rotations: np.ndarray, chunk: int = 8192):
    """Verifier, class features and family membership of every tuple, a chunk at a time (the work
    arrays then stay small; several times faster than whole-array passes for 10⁵–10⁶ tuples)."""
    m = len(rotations)
    residual, off = np.empty(m), np.empty(m)
    member = np.empty((m, len(FAMILIES)), dtype=bool)
    feats = None
    for k in range(0, m, chunk):
        R = rotations[k:k + chunk]
        f = features(system, R)
        if feats is None:
            feats = np.empty((m, f.shape[1]))
        residual[k:k + chunk] = relative_residual(system, R)
        off[k:k + chunk] = inertia_off_diagonality(system, R)
        feats[k:k + chunk] = f
        member[k:k + chunk] = geometric_families(system, R)
    return residual, off, feats, member


def attach_stability(result: SolveResult) -> None:
    """Fill each equilibrium's ``stability`` (SPEC §4), batched over all of them."""
    from nbody_eq.stability import assess

    if not result.equilibria:
        return
    verdicts = assess(result.system, np.array([e.rotations for e in result.equilibria]))
    for eq, verdict in zip(result.equilibria, verdicts, strict=True):
        eq.stability = verdict
