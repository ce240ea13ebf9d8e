"""Collinear equilibria (3.7): all CMs and joint points on one line through the system CM.

Every body needs its points on a line d_i through its CM; then B_ij = b_ij d_i (b signed).  With the
line along L in orbit axes and body i laid along σ_i L (σ_i = ±1: folded chains),

    Σ_j A_ij Θ_k(j) = K̄(i) Θ_k(i),   K̄(i) = K(i) + M Σ_{j≠i} b_ij b_ji σ_i σ_j d_i d_iᵀ,

so (2.3-1) decouples into n single "fictitious bodies" (3.7-3): every K̄(i) must have its principal axes
along x1, x2, x3, while R_i d_i = σ_i L for one common L.  When d_i is a principal axis, L is an orbit
axis; otherwise the bodies' candidate directions must match.
"""

from __future__ import annotations

import numpy as np

from nbody_eq.equilibria import FamilyResult
from nbody_eq.equilibria.equivalence import body_features, cluster
from nbody_eq.equilibria.planar import axis_label, point_span, sign_patterns
from nbody_eq.equilibria.single_body import signed_permutations
from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces, is_principal_axis

MATCH_TOL = 1e-9
MAX_TUPLES = 5_000_000  # per line direction and fold pattern


def body_lines(system: System) -> tuple[list[np.ndarray | None], list[str]]:
    """Each body's line direction d_i (None when all its points are at its CM), or the reasons none."""
    lines, reasons = [], []
    for i, body in enumerate(system.bodies):
        rank, basis = point_span(system.points_of[i][1:], system.length_scale)
        if rank > 1:
            reasons.append(f"collinear impossible: body {body.name}'s joint points and CM are not on one "
                           "line")
        lines.append(basis[0] if rank == 1 else None)
    return lines, reasons


def fictitious_inertia(system: System, lines: list[np.ndarray | None], sigma: np.ndarray) -> np.ndarray:
    """K̄(i) for the fold pattern σ, shape (n, 3, 3)."""
    K = system.augmented_inertia.copy()
    for i, d in enumerate(lines):
        if d is None:
            continue
        b = system.B[i] @ d  # b_ik, signed along d_i
        coupling = sum(b[j] * (system.B[j, i] @ lines[j]) * sigma[i] * sigma[j]
                       for j in range(system.n) if j != i and lines[j] is not None)
        K[i] += system.total_mass * coupling * np.outer(d, d)
    return K


def _body_classes(system: System, i: int, R: np.ndarray) -> np.ndarray:
    """Indices of R (m, 3, 3) that are pairwise inequivalent for body i alone."""
    if len(R) == 0:
        return np.zeros(0, dtype=int)
    _, first = np.unique(cluster(body_features(system, i, R)), return_index=True)
    return np.sort(first)


def collinear_equilibria(system: System) -> FamilyResult:
    """Every collinear equilibrium, over every fold pattern."""
    family = "collinear"
    lines, reasons = body_lines(system)
    if reasons:
        return FamilyResult.empty(family, system.n, notes=reasons, summary=[{
            "family": family, "branch": "-", "tuples": 0, "method": "impossible: " + "; ".join(
                r.split(": ", 1)[1] for r in reasons), "complete": True}])
    S24 = signed_permutations()
    folded = [i for i, d in enumerate(lines) if d is not None]
    rotations, labels, continua, diagnostics, summary, notes = [], [], [], [], [], []
    complete = True
    names = [b.name for b in system.bodies]
    patterns = sign_patterns(max(len(folded) - 1, 0))
    cache: dict[tuple, np.ndarray] = {}  # (body, candidate attitudes) -> its inequivalent ones
    for pattern in patterns:
        sigma = np.ones(system.n)
        sigma[folded[1:]] = pattern
        Kbar = fictitious_inertia(system, lines, sigma)
        label = "fold " + " ".join(f"{names[i]}:{'+' if sigma[i] > 0 else '-'}"
                                   for i in folded) if folded else "fold -"
        per_body_R, per_body_L, degenerate = [], [], []
        for i in range(system.n):
            spaces = eigenspaces(Kbar[i])
            axes = np.hstack(spaces)
            if np.linalg.det(axes) < 0:
                axes[:, -1] *= -1
            R = S24 @ axes.T  # the 24 attitudes with K̄(i)'s principal axes along the orbit axes
            per_body_R.append(R)
            d = lines[i]
            per_body_L.append(None if d is None else sigma[i] * (R @ d))
            if d is not None and len(spaces) < 3:
                on_axis = any(s.shape[1] == 1 and abs(abs(s[:, 0] @ d) - 1) < 1e-9 for s in spaces)
                if not on_axis:
                    degenerate.append(i)
        if degenerate:
            complete = False
            who = ", ".join(names[i] for i in degenerate)
            continua.append({"family": family, "branch": label, "kind": "repeated fictitious moments",
                             "bodies": [names[i] for i in degenerate],
                             "description": f"collinear {label}: fictitious bodies of {who} have repeated "
                                            "principal moments with the line off their symmetry axis: the "
                                            "line may turn continuously; not enumerated as isolated points"})
            diagnostics.append(f"collinear {label}: continuum from repeated fictitious moments of {who} "
                               "is reported but not enumerated")
            continue
        # common line directions L: candidates of the first folded body, matched by every other one
        candidates = per_body_L[folded[0]] if folded else np.eye(3)[:1]
        directions = candidates[np.unique(cluster(candidates, 1e-9), return_index=True)[1]]
        count = 0
        restricted = any(b.normal is not None for b in system.bodies)
        for L in directions:
            # with `normal`s: the plane containing the line whose +normal they all point along
            planes = [p for p in range(3) if abs(L[p]) <= MATCH_TOL] if restricted else [None]
            for p in planes:
                chosen = []
                for i in range(system.n):
                    if per_body_L[i] is None:
                        idx = np.arange(24)
                    else:
                        idx = np.nonzero(np.max(np.abs(per_body_L[i] - L), axis=1) <= MATCH_TOL)[0]
                    R = per_body_R[i][idx]
                    normal = system.bodies[i].normal
                    if normal is not None:
                        R = R[np.abs(R @ normal - np.eye(3)[p]).max(axis=1) <= 1e-9]
                    key = (i, R.round(9).tobytes())
                    if key not in cache:
                        cache[key] = R[_body_classes(system, i, R)]
                    chosen.append(cache[key])
                if any(len(c) == 0 for c in chosen):
                    continue
                size = int(np.prod([len(c) for c in chosen], dtype=float))
                if size > MAX_TUPLES:
                    complete = False
                    diagnostics.append(f"collinear {label}: not enumerated: {size} attitude tuples exceed "
                                       f"the limit of {MAX_TUPLES}")
                    continue
                grid = np.stack(np.meshgrid(*[np.arange(len(c)) for c in chosen], indexing="ij"),
                                -1).reshape(-1, system.n)
                tuples = np.stack([chosen[i][grid[:, i]] for i in range(system.n)], axis=1)
                rotations.append(tuples)
                labels += [f"{label} line:{_direction(L)}"] * len(tuples)
                count += len(tuples)
        summary.append({"family": family, "branch": label, "tuples": count,
                        "method": "exact: fictitious bodies (3.7-3)", "complete": not degenerate})
    if not any(len(r) for r in rotations) and not continua:
        non_principal = [names[i] for i, d in enumerate(lines) if d is not None and not is_principal_axis(
            system.inertias[i], d)]
        if non_principal:
            notes.append("collinear: none: the line directions that put the fictitious bodies of "
                               f"{', '.join(non_principal)} (line not a principal axis) on their principal "
                               "axes match no common direction for all bodies")
    R_all = np.concatenate(rotations) if rotations else np.zeros((0, system.n, 3, 3))
    return FamilyResult(family, R_all, labels, continua, diagnostics, complete, summary, notes)


def _direction(L: np.ndarray) -> str:
    return axis_label(L).replace("e", "x")

