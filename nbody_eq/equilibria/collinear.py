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
from nbody_eq.equilibria.equivalence import body_features
from nbody_eq.equilibria.planar import axis_label, point_span
from nbody_eq.equilibria.single_body import signed_permutations
from nbody_eq.homotopy.alpha import (
    PointCertificates,
    distinct_count,
    principal_axes_fields,
    proof_of,
    tuple_certificates,
)
from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces, is_principal_axis
from nbody_eq.tolerances import DEGENERACY_TOL, DIRECTION_TOL, EIGENVECTOR_NOISE, MERGE_FLOOR, TINY

MATCH_TOL = DIRECTION_TOL  # line directions of two bodies are the same (plus eigenvector round-off)


def body_lines(system: System) -> tuple[list[np.ndarray | None], list[str]]:
    """Each body's line: the direction its CM and joint points lie on.

    Parameters
    ----------
    system : System
        The (canonical) system.

    Returns
    -------
    tuple
        Per body d_i (None when all its points are at its CM), and the reasons the family is impossible.
    """
    lines, reasons = [], []
    for i, body in enumerate(system.bodies):
        rank, basis = point_span(system.points_of[i][1:], system.length_scale)
        if rank > 1:
            reasons.append(f"collinear impossible: body {body.name}'s joint points and CM are not on one "
                           "line")
        lines.append(basis[0] if rank == 1 else None)
    return lines, reasons


def fictitious_inertia(system: System, lines: list[np.ndarray | None], sigma: np.ndarray) -> np.ndarray:
    """K̄(i) = K(i) + M Σ_j b_ij b_ji e1e1ᵀ of the fictitious bodies (3.7) for one fold pattern.

    Parameters
    ----------
    system : System
        The (canonical) system.
    lines : list of numpy.ndarray or None
        The bodies' lines (:func:`body_lines`).
    sigma : numpy.ndarray
        The fold pattern: ±1 per body (its line along +v or −v).

    Returns
    -------
    numpy.ndarray
        (n, 3, 3).
    """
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


def _unique_rows(X: np.ndarray, tol: float) -> np.ndarray:
    """Indices of the rows of X (m <= 24 or so) not within ``tol`` (max norm) of an earlier kept row."""
    if len(X) == 0:
        return np.zeros(0, dtype=int)
    near = np.abs(X[:, None, :] - X[None, :, :]).max(axis=2) <= tol
    keep: list[int] = []
    for k in range(len(X)):
        if not any(near[k, j] for j in keep):
            keep.append(k)
    return np.array(keep, dtype=int)


def _pattern(index: int, k: int) -> np.ndarray:
    """Fold pattern number ``index`` of k signs (+1 first), without building all 2^k."""
    bits = (index >> np.arange(k - 1, -1, -1)) & 1 if k else np.zeros(0, dtype=int)
    return 1.0 - 2.0 * bits


class _PatternState:
    """Per fold pattern: the fictitious bodies' 24 candidate attitudes each, their line images, the
    tolerances, the candidates' classes of equivalence per body, the common line directions.  The last
    pattern is kept (the building pass revisits patterns in order)."""

    def __init__(self, system: System, lines: list[np.ndarray | None], folded: list[int]):
        self.system, self.folded = system, folded
        self.coupling, self.outer = _line_coupling(system, lines)
        self.D = np.array([np.zeros(3) if d is None else d for d in lines])
        self.has_line = np.array([d is not None for d in lines])
        self.normals = np.array([np.zeros(3) if b.normal is None else b.normal for b in system.bodies])
        self.has_normal = np.array([b.normal is not None for b in system.bodies])
        self.S24 = signed_permutations()
        self.names = [b.name for b in system.bodies]
        self._classes: dict[bytes, np.ndarray] = {}
        self._index: int | None = None

    def at(self, index: int) -> _PatternState:
        if index == self._index:
            return self
        system, folded = self.system, self.folded
        sigma = np.ones(system.n)
        sigma[folded[1:]] = _pattern(index, len(folded) - 1)
        Kbar = system.augmented_inertia + self.outer * (sigma * (self.coupling @ sigma))[:, None, None]
        self.label = "fold " + " ".join(f"{self.names[i]}:{'+' if sigma[i] > 0 else '-'}"
                                        for i in folded) if folded else "fold -"
        moments, V = np.linalg.eigh(Kbar)  # batched over bodies
        V[np.linalg.det(V) < 0, :, 2] *= -1
        top = np.maximum(np.abs(moments).max(axis=1), TINY)
        gaps = np.diff(moments, axis=1) / top[:, None]
        smallest_gap = np.where(gaps > DEGENERACY_TOL, gaps, np.inf).min(axis=1)
        self.tols = DIRECTION_TOL + EIGENVECTOR_NOISE / smallest_gap
        # the 24 attitudes per body with K̄(i)'s principal axes along the orbit axes: R = S Vᵀ
        self.R_all = np.einsum("sab,ncb->nsac", self.S24, V)  # (n, 24, 3, 3)
        self.Kbar = Kbar
        self.L_all = sigma[:, None, None] * np.einsum("nsab,nb->nsa", self.R_all, self.D)
        self.images = np.einsum("nsab,nb->nsa", self.R_all, self.normals)
        self.degenerate = []
        for i in np.nonzero(self.has_line & (gaps.min(axis=1) <= DEGENERACY_TOL))[0]:
            if not any(sp.shape[1] == 1 and np.linalg.norm(np.cross(sp[:, 0], self.D[i])) <= self.tols[i]
                       for sp in eigenspaces(Kbar[i])):
                self.degenerate.append(int(i))
        onehot = np.zeros((system.n, 24, 24), dtype=bool)
        for i in range(system.n):
            key = i.to_bytes(2, "little") + V[i].tobytes()
            if key not in self._classes:
                self._classes[key] = _class_labels(system, i, self.R_all[i])
            onehot[i, np.arange(24), self._classes[key]] = True
        self.onehot = onehot
        if folded:  # common line directions: candidates of the first folded body
            self.first_tol = float(self.tols[folded[0]])
            candidates = self.L_all[folded[0]]
            self.directions = candidates[_unique_rows(candidates, self.first_tol)]
        else:
            self.first_tol, self.directions = DIRECTION_TOL, np.eye(3)[:1]
        self._index = index
        return self


def _class_labels(system: System, i: int, R: np.ndarray) -> np.ndarray:
    """For candidate attitudes R (m, 3, 3) of body i: the index of the first candidate equivalent to each
    (for body i alone; equivalent candidates agree to round-off)."""
    F = body_features(system, i, R)
    near = np.abs(F[:, None, :] - F[None, :, :]).max(axis=2) <= 1e3 * MERGE_FLOOR
    return np.argmax(near, axis=1)


def collinear_equilibria(system: System, budget: Budget | None = None) -> FamilyResult:
    """Every collinear equilibrium, over every fold pattern.

    Works on the canonical system (nondimensionalised, near-special geometry made exact).  The fold
    patterns (2^(k-1) for k bodies with a line) are counted first (limit MAX_FOLD_PATTERNS); then a first
    pass counts the tuples of every pattern from the bodies' candidate counts, and nothing is built
    unless they fit the budget.

    Parameters
    ----------
    system : System
        The (canonical) system.
    budget : Budget, optional
        The attitude tuples the family may build.

    Returns
    -------
    FamilyResult
        The family's tuples, summaries, continua, diagnostics and notes.
    """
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
    names = [b.name for b in system.bodies]
    continua, diagnostics, notes = [], [], list(system.idealisation_notes)
    complete = True
    restricted = any(b.normal is not None for b in system.bodies)
    state = _PatternState(system, lines, folded)
    built: list[np.ndarray] = []  # tuples, built pattern by pattern while the count fits the budget
    # per built block: its pattern (index into per_pattern_count), K̄ and candidates, and the candidate of
    # every body in every tuple (certified once the family fits the budget)
    pending: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]] = []
    labels: list[str] = []
    per_pattern_count: list[tuple[str, int, bool]] = []
    total = 0
    for index in range(n_patterns):
        st = state.at(index)
        if st.degenerate:
            complete = False
            who = ", ".join(names[i] for i in st.degenerate)
            continua.append({"family": family, "branch": st.label, "kind": "repeated fictitious moments",
                             "bodies": [names[i] for i in st.degenerate],
                             "description": f"collinear {st.label}: fictitious bodies of {who} have "
                                            "repeated principal moments with the line off their symmetry "
                                            "axis: the line may turn continuously; not enumerated as "
                                            "isolated points"})
            diagnostics.append(f"collinear {st.label}: continuum from repeated fictitious moments of {who} "
                               "is reported but not enumerated")
            per_pattern_count.append((st.label, 0, False))
            continue
        # every (line direction, plane) combination at once: admissible candidates (k, P, n, 24)
        dirs = st.directions
        match = np.where(state.has_line[None, :, None],
                         np.abs(st.L_all[None] - dirs[:, None, None, :]).max(axis=3)
                         <= (st.first_tol + st.tols)[None, :, None], True)  # (k, n, 24)
        if restricted:  # with `normal`s: the plane containing the line whose +normal they all point along
            valid = np.abs(dirs) <= st.first_tol  # (k, 3): plane p contains the line
            normal_ok = np.where(state.has_normal[None, :, None],
                                 np.abs(st.images[None] - np.eye(3)[:, None, None, :]).max(axis=3)
                                 <= st.tols[None, :, None], True)  # (3, n, 24)
            ok = match[:, None] & normal_ok[None] & valid[:, :, None, None]
        else:
            ok = match[:, None]
        chosen = ok[..., None] & st.onehot[None, None]  # (k, P, n, 24 candidates, 24 classes)
        present = chosen.any(axis=3)  # (k, P, n, 24 classes)
        counts = present.sum(axis=3)  # (k, P, n)
        sizes = np.prod(counts.astype(object), axis=2)  # exact integers
        count = int(sizes.sum())
        total += count
        per_pattern_count.append((st.label, count, True))
        if total > budget.remaining:  # already too many: stop counting, build nothing more
            break
        if count == 0:
            continue
        first = np.argmax(chosen, axis=3)  # (k, P, n, 24): first admissible candidate of each class
        single = np.all(counts == 1, axis=2) & (sizes > 0)  # one class per body: a direct gather
        ks, ps = np.nonzero(single)
        if len(ks):
            cls = np.argmax(present[ks, ps], axis=2)  # (c, n)
            picks = np.take_along_axis(first[ks, ps], cls[..., None], axis=2)[..., 0]  # (c, n)
            built.append(st.R_all[np.arange(system.n)[None, :], picks])
            pending.append((len(per_pattern_count) - 1, st.Kbar, st.R_all, picks))
            labels += [f"{st.label} line:{_direction(st.directions[k])}" for k in ks]
        for k, p in zip(*np.nonzero(~single & (sizes > 0)), strict=True):
            picks = [first[k, p, i][present[k, p, i]] for i in range(system.n)]
            size = int(sizes[k, p])
            grid = np.unravel_index(np.arange(size), [len(q) for q in picks])
            chosen = np.stack([picks[i][grid[i]] for i in range(system.n)], axis=1)  # (size, n)
            built.append(st.R_all[np.arange(system.n)[None, :], chosen])
            pending.append((len(per_pattern_count) - 1, st.Kbar, st.R_all, chosen))
            labels += [f"{st.label} line:{_direction(st.directions[k])}"] * size
    if not budget.admit(total):
        more = " at least" if len(per_pattern_count) < n_patterns else ""
        return FamilyResult.empty(family, system.n, complete=False, continua=continua, notes=notes,
                                  diagnostics=[*diagnostics,
                                               budget.refusal("collinear", f"{more} {total}".strip())],
                                  summary=[{"family": family, "branch": "-", "tuples": 0,
                                            "method": "not enumerated (size limit)", "complete": False}])
    R_all = np.concatenate(built) if built else np.zeros((0, system.n, 3, 3))
    rotations = [R_all]
    cert_all, pattern_of = _certificates(pending, system.n)
    summary = []
    for k, (label, count, ok) in enumerate(per_pattern_count):
        mine = pattern_of == k
        distinct, _ = distinct_count(R_all[mine].reshape(int(mine.sum()), 9 * system.n),
                                     cert_all.take(mine).radius_or_inf())
        summary.append({"family": family, "branch": label, "tuples": count,
                        "method": "exact: fictitious bodies (3.7-3)", "complete": ok,
                        "certified_distinct": distinct, "proof": proof_of(ok, distinct, count)})
    if not any(len(r) for r in rotations) and not continua:
        non_principal = [names[i] for i, d in enumerate(lines) if d is not None and not is_principal_axis(
            system.inertias[i], d)]
        if non_principal:
            notes.append("collinear: none: the line directions that put the fictitious bodies of "
                         f"{', '.join(non_principal)} (line not a principal axis) on their principal "
                         "axes match no common direction for all bodies")
    return FamilyResult(family, R_all, labels, continua, diagnostics, complete, summary, notes,
                        certificates=cert_all)


def _certificates(pending: list, n: int) -> tuple[PointCertificates, np.ndarray]:
    """The closed-form certificates of the built tuples (the fictitious bodies' axes as eigenpairs of
    K̄(i), each pattern's 24 candidates per body tested once) and the pattern of each tuple."""
    fields: dict[int, np.ndarray] = {}
    certs, owner = [], []
    for index, Kbar, R_all, chosen in pending:
        if index not in fields:  # (5, 24, n)
            fields[index] = principal_axes_fields(Kbar, R_all.transpose(1, 0, 2, 3))
        certs.append(tuple_certificates(fields[index][:, chosen, np.arange(n)[None, :]]))
        owner.append(np.full(len(chosen), index))
    return PointCertificates.concat(certs), (np.concatenate(owner) if owner else np.zeros(0, dtype=int))


def _direction(L: np.ndarray) -> str:
    return axis_label(L).replace("e", "x")
