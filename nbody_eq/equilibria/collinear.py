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
from nbody_eq.equilibria.budget import MAX_FOLD_PATTERNS, Budget
from nbody_eq.equilibria.equivalence import body_features, cluster
from nbody_eq.equilibria.planar import axis_label, point_span
from nbody_eq.equilibria.single_body import signed_permutations
from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces, eigenvector_tol, is_principal_axis
from nbody_eq.tolerances import DIRECTION_TOL, MERGE_FLOOR

MATCH_TOL = DIRECTION_TOL  # line directions of two bodies are the same (plus eigenvector round-off)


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
    coupling, outer = _line_coupling(system, lines)
    return system.augmented_inertia + outer * (sigma * (coupling @ sigma))[:, None, None]


def _line_coupling(system: System, lines: list[np.ndarray | None]) -> tuple[np.ndarray, np.ndarray]:
    """(C, D): K̄(i) = K(i) + σ_i (C σ)_i D_i with C_ij = M b_ij b_ji (i != j, both on lines) and
    D_i = d_i d_iᵀ."""
    n = system.n
    b = np.zeros((n, n))
    D = np.zeros((n, 3, 3))
    for i, d in enumerate(lines):
        if d is not None:
            b[i] = system.B[i] @ d  # b_ik, signed along d_i
            D[i] = np.outer(d, d)
    C = system.total_mass * b * b.T
    np.fill_diagonal(C, 0.0)
    return C, D


def _body_classes(system: System, i: int, R: np.ndarray) -> np.ndarray:
    """Indices of R (m, 3, 3) that are pairwise inequivalent for body i alone (the candidates are exact
    images of each other under signed permutations: equivalent ones agree to round-off)."""
    if len(R) == 0:
        return np.zeros(0, dtype=int)
    _, first = np.unique(cluster(body_features(system, i, R), 1e3 * MERGE_FLOOR), return_index=True)
    return np.sort(first)


def _pattern(index: int, k: int) -> np.ndarray:
    """Fold pattern number ``index`` of k signs (+1 first), without building all 2^k."""
    bits = (index >> np.arange(k - 1, -1, -1)) & 1 if k else np.zeros(0, dtype=int)
    return 1.0 - 2.0 * bits


def collinear_equilibria(system: System, budget: Budget | None = None) -> FamilyResult:
    """Every collinear equilibrium, over every fold pattern.

    Works on the canonical system (nondimensionalised, near-special geometry made exact).  The fold
    patterns (2^(k-1) for k bodies with a line) are counted first (limit MAX_FOLD_PATTERNS); then a
    first pass counts the tuples of every pattern from the bodies' candidate counts, and nothing is
    built unless they fit the budget."""
    system = system.canonical
    budget = budget if budget is not None else Budget.for_system(system.n)
    family = "collinear"
    lines, reasons = body_lines(system)
    if reasons:
        return FamilyResult.empty(family, system.n, notes=reasons, summary=[{
            "family": family, "branch": "-", "tuples": 0, "method": "impossible: " + "; ".join(
                r.split(": ", 1)[1] for r in reasons), "complete": True}])
    folded = [i for i, d in enumerate(lines) if d is not None]
    n_patterns = 2 ** max(len(folded) - 1, 0)
    if n_patterns > MAX_FOLD_PATTERNS:
        return FamilyResult.empty(family, system.n, complete=False, diagnostics=[
            f"collinear: not enumerated: {len(folded)} bodies on lines give {n_patterns} fold patterns, "
            f"more than the limit of {MAX_FOLD_PATTERNS}; give the bodies a `normal` or use --family "
            "to leave collinear out"], summary=[{"family": family, "branch": "-", "tuples": 0,
                                                 "method": "not enumerated (size limit)", "complete": False}])
    S24 = signed_permutations()
    names = [b.name for b in system.bodies]
    continua, diagnostics, notes = [], [], list(system.idealisation_notes)
    complete = True
    coupling, outer = _line_coupling(system, lines)
    restricted = any(b.normal is not None for b in system.bodies)
    cache: dict[tuple, np.ndarray] = {}  # (body, candidate attitudes) -> its inequivalent ones
    plan = []  # (label, line label, [cache keys per body], size) - counted before anything is built
    per_pattern_count: list[tuple[str, int, bool]] = []
    total = 0
    for index in range(n_patterns):
        sigma = np.ones(system.n)
        sigma[folded[1:]] = _pattern(index, len(folded) - 1)
        Kbar = system.augmented_inertia + outer * (sigma * (coupling @ sigma))[:, None, None]
        label = "fold " + " ".join(f"{names[i]}:{'+' if sigma[i] > 0 else '-'}"
                                   for i in folded) if folded else "fold -"
        per_body_R, per_body_L, degenerate, tols = [], [], [], []
        for i in range(system.n):
            spaces = eigenspaces(Kbar[i])
            tols.append(eigenvector_tol(Kbar[i]))
            axes = np.hstack(spaces)
            if np.linalg.det(axes) < 0:
                axes[:, -1] *= -1
            R = S24 @ axes.T  # the 24 attitudes with K̄(i)'s principal axes along the orbit axes
            per_body_R.append(R)
            d = lines[i]
            per_body_L.append(None if d is None else sigma[i] * (R @ d))
            if d is not None and len(spaces) < 3:
                on_axis = any(s.shape[1] == 1 and np.linalg.norm(np.cross(s[:, 0], d)) <= tols[i]
                              for s in spaces)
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
            per_pattern_count.append((label, 0, False))
            continue
        # common line directions L: candidates of the first folded body, matched by every other one
        candidates = per_body_L[folded[0]] if folded else np.eye(3)[:1]
        first_tol = tols[folded[0]] if folded else DIRECTION_TOL
        directions = candidates[np.unique(cluster(candidates, first_tol), return_index=True)[1]]
        count = 0
        for L in directions:
            # with `normal`s: the plane containing the line whose +normal they all point along
            planes = [p for p in range(3) if abs(L[p]) <= first_tol] if restricted else [None]
            for p in planes:
                keys = []
                for i in range(system.n):
                    if per_body_L[i] is None:
                        idx = np.arange(24)
                    else:
                        idx = np.nonzero(np.max(np.abs(per_body_L[i] - L), axis=1)
                                         <= first_tol + tols[i])[0]
                    R = per_body_R[i][idx]
                    normal = system.bodies[i].normal
                    if normal is not None:
                        R = R[np.abs(R @ normal - np.eye(3)[p]).max(axis=1) <= tols[i]]
                    key = (i, R.round(9).tobytes())
                    if key not in cache:
                        cache[key] = R[_body_classes(system, i, R)]
                    keys.append(key)
                size = 1
                for key in keys:
                    size *= len(cache[key])
                if size == 0:
                    continue
                plan.append((label, f"{label} line:{_direction(L)}", keys, size))
                count += size
                total += size
        per_pattern_count.append((label, count, True))
        if total > budget.remaining:  # already too many: stop counting
            break
    if not budget.admit(total):
        more = " at least" if len(per_pattern_count) < n_patterns else ""
        return FamilyResult.empty(family, system.n, complete=False, continua=continua, notes=notes,
                                  diagnostics=[*diagnostics,
                                               budget.refusal("collinear", f"{more} {total}".strip())],
                                  summary=[{"family": family, "branch": "-", "tuples": 0,
                                            "method": "not enumerated (size limit)", "complete": False}])
    rotations, labels = [], []
    for _, line_label, keys, _size in plan:
        chosen = [cache[key] for key in keys]
        grid = np.stack(np.meshgrid(*[np.arange(len(c)) for c in chosen], indexing="ij"),
                        -1).reshape(-1, system.n)
        tuples = np.stack([chosen[i][grid[:, i]] for i in range(system.n)], axis=1)
        rotations.append(tuples)
        labels += [line_label] * len(tuples)
    summary = [{"family": family, "branch": label, "tuples": count,
                "method": "exact: fictitious bodies (3.7-3)", "complete": ok}
               for label, count, ok in per_pattern_count]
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
