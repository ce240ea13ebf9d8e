"""Planar equilibria (3.3–3.6): all CMs and joint points in one orbit-frame plane.

Branch machinery: each body needs a principal axis n_i perpendicular to the plane through its CM and
joint points; n_i is laid along the plane's normal x_p and the body turns about x_p by its angle φ_i.
With (c_i, s_i) = (cos φ_i, sin φ_i), the in-plane reference axis d_i of body i goes to
c_i x_a + s_i x_b (x_a, x_b the in-plane orbit axes) and the remaining components of (2.3-1) are

    f_i = n_i · [ Σ_k w_k Θ̃_k(i) Σ_j A_ij Θ_k(j) ] = Σ_j u_iᵀ M_ij u_j = 0,   u_i = (c_i, s_i),

with w_2 = 1, w_3 = −3 over the orbit axes x_k other than x_p (derived from (2.3-1), not copied from
(3.3-1)/(3.5-1)).  Together with c_i² + s_i² = 1 these are 2n quadrics (Bézout number 4ⁿ).

Special class (3.3-2..4): when every body's points lie on a principal axis d_i and the plane is x1x2 or
x1x3, f_i factors as c_i [(K_dd − K_tt)(i) s_i + Σ_j A_ij,dd s_j] = 0 (s_i the component of d_i along
x2 resp. x3): 2ⁿ linear systems, solved exactly here.  All other branches go to the homotopy solver.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from nbody_eq.equilibria import FamilyResult
from nbody_eq.equilibria.residual import relative_residual
from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces, is_principal_axis

AXIS_NAMES = ("x1", "x2", "x3")
# family -> (normal axis p, in-plane axis a, in-plane axis b); (a, b) is (x1, x_weighted) for the
# special class: the weighted axis is x2 for x1x2 and x3 for x1x3.
PLANES = {"planar-x1x2": (2, 0, 1), "planar-x1x3": (1, 0, 2), "planar-x2x3": (0, 1, 2)}
WEIGHTS = np.array([0.0, 1.0, -3.0])  # w_k of the orbit axes in U/ω0² = ½ Σ_k w_k (−x_kᵀ 𝒥 x_k)
SPAN_TOL = 1e-9
SINE_TOL = 1e-12
MAX_BRANCHES = 4096  # per family
MAX_SPECIAL_BODIES = 11  # up to 4^n solutions per branch
MAX_HOMOTOPY_BODIES = 8  # 4^n / 2 paths per branch


@dataclass(frozen=True)
class BodyPlacement:
    """One admissible way to lay a body in the plane: its axis along +x_p and its in-plane reference."""

    normal: np.ndarray  # n, body axes, unit
    reference: np.ndarray  # d, body axes, unit, perpendicular to n
    label: str  # e.g. "+e3"
    special: bool  # d is a principal axis carrying all the body's points (or the body has none)
    spinner: bool = False  # points all at the CM and equal in-plane moments: its angle is a symmetry


@dataclass(frozen=True)
class Branch:
    family: str
    placements: tuple[BodyPlacement, ...]

    @property
    def special(self) -> bool:
        return self.family != "planar-x2x3" and all(p.special for p in self.placements)

    def triads(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per body, body axes: the in-plane reference d, t = n × d, and the normal n; each (n, 3)."""
        d = np.array([pl.reference for pl in self.placements])
        nn = np.array([pl.normal for pl in self.placements])
        return d, np.cross(nn, d), nn

    def label(self, system: System) -> str:
        return " ".join(f"{b.name}:{p.label}" for b, p in zip(system.bodies, self.placements, strict=True))


# ----------------------------------------------------------------------------------------- branches
def axis_label(v: np.ndarray) -> str:
    """'+e3' for a body axis, else the components."""
    k = int(np.argmax(np.abs(v)))
    if abs(abs(v[k]) - 1.0) < 1e-9:
        return f"{'-' if v[k] < 0 else '+'}e{k + 1}"
    return "(" + ",".join(f"{x:+.4f}" for x in v) + ")"


def point_span(points: np.ndarray, length: float) -> tuple[int, np.ndarray]:
    """Rank of the body's joint points (from its CM) and the right singular vectors."""
    if len(points) == 0:
        return 0, np.eye(3)
    _, sv, vt = np.linalg.svd(np.asarray(points).reshape(-1, 3))
    sv = np.concatenate([sv, np.zeros(3 - len(sv))])
    full = np.vstack([vt, np.zeros((3 - len(vt), 3))]) if len(vt) < 3 else vt
    rank = int(np.sum(sv > SPAN_TOL * length))
    if len(vt) < 3:  # complete the basis
        q, _ = np.linalg.qr(np.vstack([vt, np.eye(3)]).T)
        full = q.T[:3]
    return rank, full


def principal_directions_perpendicular_to(inertia: np.ndarray, d: np.ndarray) -> list[np.ndarray]:
    """Principal directions of ``inertia`` perpendicular to ``d`` — one representative per direction,
    chosen inside degenerate eigenspaces."""
    out = []
    for space in eigenspaces(inertia):  # v = Q y with dᵀ Q y = 0
        row = (d @ space)[None, :]
        _, sv, vt = np.linalg.svd(row)
        rank = int(sv[0] > 1e-9)
        for y in vt[rank:]:
            v = space @ y
            out.append(v / np.linalg.norm(v))
    return out


def body_placements(system: System, i: int, family: str) -> tuple[list[BodyPlacement], str | None]:
    """Admissible placements of body i for this plane, or a reason why there are none."""
    body = system.bodies[i]
    inertia = body.inertia
    points = system.points_of[i][1:]
    rank, basis = point_span(points, system.length_scale)
    p = PLANES[family][0]
    candidates: list[tuple[np.ndarray, np.ndarray, bool]] = []  # (normal, reference, special)
    if rank == 3:
        return [], f"body {body.name}'s joint points and CM do not lie in one plane"
    if rank == 2:
        n = basis[2]
        if not is_principal_axis(inertia, n):
            return [], (f"body {body.name}'s joint points and CM are not in a plane perpendicular to a "
                        "principal axis")
        d = principal_directions_perpendicular_to(inertia, n)[0]
        candidates = [(n, d, False), (-n, d, False)]
    elif rank == 1:
        d = basis[0]
        special = is_principal_axis(inertia, d)
        for n in principal_directions_perpendicular_to(inertia, d):
            candidates += [(n, d, special), (-n, d, special)]
        if not candidates:
            return [], f"body {body.name}'s joint line has no principal axis perpendicular to it"
    else:  # all points at the CM: any principal axis may be the normal; inside a degenerate
        # eigenspace every choice is equivalent (turning within it fixes the points), so one per space
        for space in eigenspaces(inertia):
            n = space[:, 0]
            d = principal_directions_perpendicular_to(inertia, n)[0]
            candidates += [(n, d, True), (-n, d, True)]
    if body.normal is not None:  # the user's choice: this axis along +x_p (a principal axis, checked)
        n = body.normal
        if rank == 2:
            admissible = abs(abs(n @ basis[2]) - 1.0) < 1e-9
        else:
            admissible = rank == 0 or abs(n @ basis[0]) < 1e-9
        if not admissible:
            return [], (f"body {body.name}'s normal {axis_label(n)} is not perpendicular to the plane of "
                        f"its joint points, so it cannot lie along {AXIS_NAMES[p]}")
        d = basis[0] if rank == 1 else principal_directions_perpendicular_to(inertia, n)[0]
        candidates = [(n, d, rank == 0 or (rank == 1 and is_principal_axis(inertia, d)))]
    # For a placement whose points lie on its principal line d (special), turning the normal over
    # (n -> -n) is the half-turn about d: it fixes the body's points and inertia, so the tuples are
    # dynamically equivalent (SPEC §3) - keep one sign.  Otherwise both signs are distinct branches.
    kept, seen = [], []
    for n, d, special in candidates:
        if special and any(np.allclose(n, -m) for m in seen):
            continue
        seen.append(n)
        kept.append((n, d, special))
    def spinner(n: np.ndarray, d: np.ndarray) -> bool:
        t = np.cross(n, d)
        return rank == 0 and abs(d @ inertia @ d - t @ inertia @ t) <= 1e-9 * np.max(np.abs(inertia))

    return [BodyPlacement(n, d, axis_label(n), s, spinner(n, d)) for n, d, s in kept], None


def branches(system: System, family: str) -> tuple[list[Branch], list[str]]:
    """Every combination of the bodies' placements, or the reasons this family is impossible."""
    per_body, reasons = [], []
    for i in range(system.n):
        placements, reason = body_placements(system, i, family)
        if reason:
            reasons.append(f"{family} impossible: {reason}")
        per_body.append(placements)
    if reasons:
        return [], reasons
    return [Branch(family, combo) for combo in itertools.product(*per_body)], []


# ----------------------------------------------------------------------------------------- attitudes
def attitudes(branch: Branch, c: np.ndarray, s: np.ndarray) -> np.ndarray:
    """R_i for (c_i, s_i) of shape (m, n): d_i -> c x_a + s x_b, n_i -> x_p.  Shape (m, n, 3, 3).

    R = [Rd Rt Rn][d t n]ᵀ with Rd = c x_a + s x_b, Rt = x_p × Rd, Rn = x_p is linear in (c, s):
    R = c C_i + s S_i + N_i with constant matrices per body."""
    p, a, b = PLANES[branch.family]
    E = np.eye(3)
    d, t, nn = branch.triads()
    C = E[a][None, :, None] * d[:, None, :] + np.cross(E[p], E[a])[None, :, None] * t[:, None, :]
    S = E[b][None, :, None] * d[:, None, :] + np.cross(E[p], E[b])[None, :, None] * t[:, None, :]
    N = E[p][None, :, None] * nn[:, None, :]
    R = c[..., None, None] * C
    R += s[..., None, None] * S
    R += N
    return R


def polynomial_system(system: System, branch: Branch) -> np.ndarray:
    """P_i (n, 2n, 2n), symmetric: f_i(x) = xᵀ P_i x with x = (c_1, s_1, …, c_n, s_n)."""
    p, a, b = PLANES[branch.family]
    n = system.n
    E = np.eye(3)
    d, t, nn = branch.triads()
    # Θ_k(j) = R_jᵀ x_k = d (u·x_k) + t ((x_p × u)·x_k) + n δ_pk, linear in (c_j, s_j) for k != p
    G = np.zeros((n, 3, 3, 2))  # (body, orbit axis k, body component, c|s)
    for col, axis in enumerate((a, b)):
        along = E[axis]
        across = np.cross(E[p], along)
        G[:, :, :, col] = (np.einsum("k,jx->jkx", along, d) + np.einsum("k,jx->jkx", across, t))
    G[:, p] = 0.0
    AG = np.einsum("ijxy,jkyb->ijkxb", system.A_blocks, G)  # A_ij G_jk
    cross = np.cross(G[:, None, :, :, :, None], AG[:, :, :, :, None, :], axis=3)  # (i,j,k,3,α,β)
    M = np.einsum("k,ix,ijkxab->ijab", WEIGHTS, nn, cross)
    P = np.zeros((n, 2 * n, 2 * n))
    for i in range(n):
        for j in range(n):
            P[i, 2 * i:2 * i + 2, 2 * j:2 * j + 2] += M[i, j]
    return 0.5 * (P + P.transpose(0, 2, 1))


# ----------------------------------------------------------------------------------------- special
def special_matrix(system: System, branch: Branch) -> np.ndarray:
    """H of the factored equations (3.3-3): H_ii = (K_dd − K_tt)(i), H_ij = A_ij,dd = M b_ij b_ji."""
    d, t, _ = branch.triads()
    H = np.einsum("ix,ijxy,jy->ij", d, system.A_blocks, d)
    K = system.augmented_inertia
    H[np.diag_indices(system.n)] = (np.einsum("ix,ixy,iy->i", d, K, d) - np.einsum("ix,ixy,iy->i", t, K, t))
    return H


def sign_patterns(k: int) -> np.ndarray:
    """Every pattern of k signs, shape (2^k, k)."""
    return np.array(list(itertools.product((1.0, -1.0), repeat=k)), dtype=float).reshape(2**k, k)


def special_class_sines(H: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """All real solutions of c_i [H s]_i = 0, c_i² + s_i² = 1 (3.3-2..4) by the 2ⁿ linear systems.

    Returns (c, s) arrays of shape (m, n) — each isolated solution with every sign of its cosines —
    and the rank-deficient subsets (continua) as dicts."""
    n = H.shape[0]
    scale = np.max(np.abs(H))
    cs_out, ss_out, continua = [], [], []
    for zmask in itertools.product((False, True), repeat=n):
        Z = np.array(zmask)
        F = ~Z
        nz, nf = int(Z.sum()), int(F.sum())
        sigma = sign_patterns(nz)
        s = np.zeros((len(sigma), n))
        s[:, Z] = sigma
        if nf:
            HFF = H[np.ix_(F, F)]
            rhs = -(H[np.ix_(F, Z)] @ sigma.T)  # (nf, 2^nz)
            sv = np.linalg.svd(HFF, compute_uv=False)
            if sv[-1] <= 1e-10 * max(scale, sv[0]):
                continua.append({"free_mask": F.copy(), "fixed_mask": Z.copy(), "H": H, "sigma": sigma})
                continue
            s[:, F] = np.linalg.solve(HFF, rhs).T
        real = np.all(np.abs(s[:, F]) <= 1.0 + SINE_TOL, axis=1)
        s = np.clip(s[real], -1.0, 1.0)
        # interior sines (|s| < 1) give two cosines each; |s| = 1 belongs to a larger Z
        interior = np.abs(s[:, F]) < 1.0 - SINE_TOL
        keep = np.all(interior, axis=1)
        s = s[keep]
        if len(s) == 0:
            continue
        cos_signs = sign_patterns(nf)
        S = np.repeat(s, len(cos_signs), axis=0)
        C = np.zeros_like(S)
        C[:, F] = np.tile(cos_signs, (len(s), 1)) * np.sqrt(1.0 - S[:, F] ** 2)
        cs_out.append(C)
        ss_out.append(S)
    if not cs_out:
        return np.zeros((0, n)), np.zeros((0, n)), continua
    return np.vstack(cs_out), np.vstack(ss_out), continua


def describe_special_continuum(system: System, branch: Branch, raw: dict) -> list[dict]:
    """Turn a rank-deficient linear system into continua: free sines, their range, dependent ones."""
    H, F, Z, sigma = raw["H"], raw["free_mask"], raw["fixed_mask"], raw["sigma"]
    names = [b.name for b in system.bodies]
    free_idx = np.nonzero(F)[0]
    HFF = H[np.ix_(F, F)]
    out = []
    u, sv, vt = np.linalg.svd(HFF)
    rank = int(np.sum(sv > 1e-10 * max(np.max(np.abs(H)), sv[0])))
    null = vt[rank:].T  # (nf, k)
    for sig in sigma:
        rhs = -(H[np.ix_(F, Z)] @ sig)
        s0, *_ = np.linalg.lstsq(HFF, rhs, rcond=None)
        if np.linalg.norm(HFF @ s0 - rhs) > 1e-9 * max(1.0, np.linalg.norm(rhs)) * max(1.0, sv[0]):
            continue  # inconsistent: no solution in this subset
        entry = {
            "family": branch.family, "branch": branch.label(system), "kind": "special-class linear family",
            "dimension": int(null.shape[1]),
            "fixed": {names[k]: ("+90" if sv_ > 0 else "-90") + " deg (cos = 0)"
                      for k, sv_ in zip(np.nonzero(Z)[0], sig, strict=True)},
            "sines": {"particular": {names[k]: float(v) for k, v in zip(free_idx, s0, strict=True)},
                      "directions": [{names[k]: float(v) for k, v in zip(free_idx, col, strict=True)}
                                     for col in null.T]},
        }
        if null.shape[1] == 1:
            col = null[:, 0]
            lead = int(np.argmax(np.abs(col)))
            # s_F = s0 + τ col; parametrise by the sine of the body with the largest component
            lo, hi = -np.inf, np.inf
            for v0, dv in zip(s0, col, strict=True):
                if abs(dv) > 1e-14:
                    a, b = sorted(((-1 - v0) / dv, (1 - v0) / dv))
                    lo, hi = max(lo, a), min(hi, b)
                elif abs(v0) > 1:
                    lo, hi = 1.0, -1.0
            if lo > hi:
                continue
            free_name = names[free_idx[lead]]
            span = sorted((s0[lead] + lo * col[lead], s0[lead] + hi * col[lead]))
            entry["free"] = [free_name]
            entry["range"] = {f"sin_phi[{free_name}]": span,
                              "phi_deg": [float(np.degrees(np.arcsin(span[0]))),
                                          float(np.degrees(np.arcsin(span[1])))]}
            entry["dependent"] = {names[k]: {"sin_phi": f"{s0[m] - s0[lead] * col[m] / col[lead]:+.9g} "
                                                        f"{col[m] / col[lead]:+.9g} * sin_phi[{free_name}]"}
                                  for m, k in enumerate(free_idx) if m != lead}
            entry["description"] = (
                f"{branch.family} {branch.label(system)}: one-parameter family, sin φ[{free_name}] in "
                f"[{span[0]:.6g}, {span[1]:.6g}], every cosine of either sign")
            taus = np.array([lo, 0.5 * (lo + hi), hi])
            S = np.tile(np.zeros(system.n), (3, 1))
            S[:, Z] = sig
            S[:, F] = np.clip(s0[None, :] + taus[:, None] * col[None, :], -1.0, 1.0)
            C = np.sqrt(1.0 - S**2)
            C[:, Z] = 0.0
            R = attitudes(branch, C, S)
            entry["samples"] = [r.tolist() for r in R]
            entry["max_residual"] = float(np.max(relative_residual(system, R)))
        else:
            entry["free"] = [names[k] for k in free_idx[: null.shape[1]]]
            entry["description"] = (f"{branch.family} {branch.label(system)}: {null.shape[1]}-parameter "
                                    "family of sines (affine set: particular + span of directions)")
        out.append(entry)
    return out


# ----------------------------------------------------------------------------------------- driver
def planar_equilibria(system: System, family: str, *, seed: int = 0) -> FamilyResult:
    """Every equilibrium of one planar family, over every branch."""
    branch_list, reasons = branches(system, family)
    if reasons:
        return FamilyResult.empty(family, system.n, notes=reasons,
                                  summary=[{"family": family, "branch": "-", "tuples": 0,
                                            "method": "impossible: " + "; ".join(r.split(": ", 1)[1]
                                                                               for r in reasons),
                                            "complete": True}])
    if len(branch_list) > MAX_BRANCHES:
        return FamilyResult.empty(family, system.n, complete=False, diagnostics=[
            f"{family}: not enumerated: {len(branch_list)} branches exceed the limit of {MAX_BRANCHES}; "
            "give some bodies a `normal` to restrict them"])
    special = [b for b in branch_list if b.special]
    general = [b for b in branch_list if not b.special]
    if special and system.n > MAX_SPECIAL_BODIES:
        return FamilyResult.empty(family, system.n, complete=False, diagnostics=[
            f"{family}: not enumerated: {system.n} bodies exceed the limit of {MAX_SPECIAL_BODIES} for the "
            "special class (up to 4^n solutions per branch)"])
    rotations, labels, continua, diagnostics, summary = [], [], [], [], []
    complete = True
    for br in special:
        # a spinner's angle changes nothing (a symmetry): fix it at 0 and solve for the others
        live = ~np.array([pl.spinner for pl in br.placements])
        H = special_matrix(system, br)
        c_live, s_live, raw_continua = special_class_sines(H[np.ix_(live, live)])
        c, s = _with_spinners_fixed(live, c_live, s_live)
        for raw in raw_continua:
            for key in ("free_mask", "fixed_mask"):
                full = np.zeros(system.n, dtype=bool)
                full[live] = raw[key]
                raw[key] = full
            raw["H"] = H
        R = attitudes(br, c, s)
        rotations.append(R)
        labels += [br.label(system)] * len(R)
        for raw in raw_continua:
            continua += describe_special_continuum(system, br, raw)
        summary.append({"family": family, "branch": br.label(system), "tuples": len(R),
                        "method": "exact: 2^n linear systems (3.3-3)", "complete": True,
                        "continua": sum(1 for _ in raw_continua)})
    if general:
        R_gen, lab_gen, cont_gen, diag_gen, summ_gen, ok = _general_branches(system, general, seed)
        rotations += R_gen
        labels += lab_gen
        continua += cont_gen
        diagnostics += diag_gen
        summary += summ_gen
        complete &= ok
    R_all = np.concatenate(rotations) if rotations else np.zeros((0, system.n, 3, 3))
    return FamilyResult(family, R_all, labels, continua, diagnostics, complete, summary)


def _with_spinners_fixed(live: np.ndarray, c: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Full (c, s) arrays from those of the live bodies, the spinners at angle 0."""
    C = np.ones((len(c), len(live)))
    S = np.zeros((len(c), len(live)))
    C[:, live], S[:, live] = c, s
    return C, S


def _general_branches(system: System, general: list[Branch], seed: int):
    """Branches outside the special class: the homotopy solver (issue 4)."""
    try:
        from nbody_eq.homotopy import solve_planar_system
    except ImportError:
        family = general[0].family
        diag = [f"{family}: {len(general)} branch(es) outside the special class not enumerated "
                "(general planar solver not available in this version)"]
        summ = [{"family": family, "branch": br.label(system), "tuples": 0, "method": "not enumerated",
                 "complete": False} for br in general]
        return [], [], [], diag, summ, False
    rotations, labels, continua, diagnostics, summary = [], [], [], [], []
    complete = True
    for br in general:
        live = ~np.array([pl.spinner for pl in br.placements])
        variables = np.repeat(live, 2)
        if not live.any():  # every body a spinner: the one configuration, nothing to solve
            R = attitudes(br, np.ones((1, system.n)), np.zeros((1, system.n)))
            rotations.append(R)
            labels.append(br.label(system))
            summary.append({"family": br.family, "branch": br.label(system), "tuples": 1,
                            "method": "exact (every body symmetric about the normal)", "complete": True})
            continue
        if live.sum() > MAX_HOMOTOPY_BODIES:
            complete = False
            diagnostics.append(f"{br.family} {br.label(system)}: not enumerated: {int(live.sum())} bodies "
                               f"exceed the limit of {MAX_HOMOTOPY_BODIES} for the general solver "
                               f"(4^n/2 = {4 ** int(live.sum()) // 2} paths)")
            summary.append({"family": br.family, "branch": br.label(system), "tuples": 0,
                            "method": "not enumerated (size limit)", "complete": False})
            continue
        P = polynomial_system(system, br)[np.ix_(live, variables, variables)]
        res = solve_planar_system(P, seed=seed)
        cert = res.certificate
        sols = np.asarray(res.real_solutions).reshape(-1, 2 * int(live.sum()))
        sols = np.stack(_with_spinners_fixed(live, sols[:, 0::2], sols[:, 1::2]), axis=-1).reshape(
            len(sols), 2 * system.n)
        R = attitudes(br, sols[:, 0::2], sols[:, 1::2])
        rotations.append(R)
        labels += [br.label(system)] * len(R)
        cert_dict = cert if isinstance(cert, dict) else dict(vars(cert))
        ok = bool(cert_dict.get("complete"))
        complete &= ok
        if not ok:
            diagnostics.append(f"{br.family} {br.label(system)}: not certified complete: "
                               f"{cert_dict.get('reason', 'see certificate')}")
        singular = np.asarray(res.singular_real).reshape(-1, 2 * int(live.sum()))
        singular = np.stack(_with_spinners_fixed(live, singular[:, 0::2], singular[:, 1::2]),
                            axis=-1).reshape(len(singular), 2 * system.n)
        for x in singular:
            continua.append({"family": br.family, "branch": br.label(system), "kind": "singular endpoint",
                             "point": {"c": x[0::2].tolist(), "s": x[1::2].tolist()},
                             "description": f"{br.family} {br.label(system)}: singular real solution "
                                            "(positive-dimensional solution set through this point)"})
        summary.append({"family": br.family, "branch": br.label(system), "tuples": len(R),
                        "method": "homotopy continuation", "complete": ok,
                        "certificate": {k: v for k, v in cert_dict.items() if k != "reason"}})
    return rotations, labels, continua, diagnostics, summary, complete
