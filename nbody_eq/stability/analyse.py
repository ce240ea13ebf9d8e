"""Everything ``nbody-eq stability`` reports for one equilibrium: verdict, γ eigenvalues, pencil
frequencies and growth rates, inertia criterion, joint forces, mechanisms, smallest stabilising spring,
mode shapes — all in the coordinates the verdict is judged in (the joints as built, free spins of
symmetric bodies removed)."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.forces import joint_forces
from nbody_eq.stability.mechanisms import (
    JudgedCoordinates,
    analyse_mechanisms,
    judged_coordinates,
    mechanisms_of,
    min_stiffness,
)
from nbody_eq.stability.reduction import Mechanism, all_free_balls, ball_joints, gimbal_locks
from nbody_eq.stability.tolerances import SHAPE_ZERO, UNSTABLE_RTOL, ZERO_ROOT_RTOL
from nbody_eq.stability.verdict import (
    assess,
    hamiltonian_matrix,
    reduced_roots,
)
from nbody_eq.tolerances import TINY


def mode_shapes(judged: JudgedCoordinates, system: System) -> list[dict]:
    """One mode per conjugate pair (Im λ >= 0) of the reduced problem: λ and φ per body (orbit axes),
    complex [re, im], scaled so the largest component is 1.  The removed spins follow the mode with their
    momenta at the equilibrium values: ψ = −α_UU⁻¹ (λ α_UQ + β_UQ) q / λ (Routh), or ψ = η / λ from the
    first-order system where the spin momenta are not conserved."""
    p = judged.pencil
    r = p.alpha.shape[-1]
    loose = p.cyclic and not bool(p.commuting)
    if loose:
        lams, vecs = np.linalg.eig(p.first_order)
    else:
        lams, vecs = np.linalg.eig(hamiltonian_matrix(p.alpha, p.beta, p.gamma))
        L = np.linalg.cholesky(p.alpha)
    scale = max(float(np.abs(lams).max(initial=0.0)), np.finfo(float).tiny)
    if p.cyclic:
        T = p.basis
        a, b = T.T @ judged.alpha @ T, T.T @ judged.beta @ T
    out = []
    for k in np.argsort(np.abs(lams.imag) + TINY * np.abs(lams.real)):
        lam = lams[k]
        if lam.imag < -SHAPE_ZERO * max(1.0, abs(lam)) or (abs(lam.imag) <= SHAPE_ZERO and lam.real < 0):
            continue
        if abs(lam) <= ZERO_ROOT_RTOL * scale:
            continue
        if loose:
            q = T @ np.concatenate([vecs[:r, k], vecs[2 * r:, k] / lam])
        else:
            q = np.linalg.solve(L.T, vecs[:r, k])
            if p.cyclic:
                psi = -np.linalg.solve(a[r:, r:], (lam * a[r:, :r] + b[r:, :r]) @ q) / lam
                q = T @ np.concatenate([q, psi])
        phi = judged.to_phi @ q
        phi = phi / phi[np.argmax(np.abs(phi))]
        shape = {system.bodies[i].name: [[float(z.real), float(z.imag)] for z in phi[3 * i:3 * i + 3]]
                 for i in range(system.n)}
        out.append({"lambda": [float(lam.real), float(lam.imag)], "frequency": float(abs(lam.imag)),
                    "shape": shape})
    return out


def pencil_dict(judged: JudgedCoordinates, w0: float | None) -> dict:
    """Roots of the reduced pencil, its natural frequencies (roots on the axis, Im λ > 0, numerically zero
    roots left out) and growth rates (Re λ > 0 off the axis), in ω0 and, with an orbit, in Hz and s."""
    lams = reduced_roots(judged.pencil)
    lams = lams[np.lexsort((lams.imag, -lams.real))]
    scale = max(float(np.abs(lams).max(initial=0.0)), np.finfo(float).tiny)
    on_axis = np.abs(lams.real) <= UNSTABLE_RTOL * scale
    freqs = np.sort(lams.imag[on_axis & (lams.imag > ZERO_ROOT_RTOL * scale)])
    growth = sorted({round(float(x), 12) for x in lams.real[lams.real > UNSTABLE_RTOL * scale]}, reverse=True)
    out = {"eigenvalues": [[float(x.real), float(x.imag)] for x in lams],
           "frequencies": freqs.tolist(), "growth_rates": growth,
           "zero_roots": int((np.abs(lams) <= ZERO_ROOT_RTOL * scale).sum())}
    if w0:
        out["frequencies_hz"] = (freqs * w0 / (2 * math.pi)).tolist()
        out["periods_s"] = (2 * math.pi / (freqs * w0)).tolist() if len(freqs) else []
        out["orbit_period_s"] = 2 * math.pi / w0
    return out


def inertia_dict(verdict) -> dict:
    """The ``inertia`` part of a report: the system's moments about x1, x2, x3 and the criterion (4.3)."""
    return {"moments": list(verdict.principal_moments), "criterion": verdict.inertia_criterion,
            "statement": "I22 > I11 > I33 (moments about x1, x2, x3)"}


def joint_forces_dict(system: System, rotations: np.ndarray) -> dict:
    """The ``joint_forces`` part of a report: (2.2-1) per body and per joint (on the group beyond it),
    orbit axes, in units of ω0²·mass·length and, with an orbit, in newtons (``force_n``)."""
    forces = joint_forces(system, rotations)
    w0 = system.mean_motion
    si = w0**2 if w0 else None
    return {"units": "omega0²·mass·length",
            **({"force_n_units": "N (for mass in kg and length in m)"} if w0 else {}),
            "bodies": [{"body": system.bodies[i].name, "force": forces["bodies"][i].tolist(),
                        **({"force_n": (forces["bodies"][i] * si).tolist()} if w0 else {})}
                       for i in range(system.n)],
            "joints": [{**j, **({"force_n": (np.asarray(j["force"]) * si).tolist()} if w0 else {})}
                       for j in forces["joints"]]}


def analyse(system: System, rotations: np.ndarray, *, modes: bool = False,
            mechanisms: list[Mechanism] | None = None, min_stiffness_joint: int | None = None,
            per_axis: bool = False) -> dict:
    """Everything ``nbody-eq stability`` reports for one equilibrium (JSON-ready).  ``mechanisms``:
    None = the joints as configured; the verdict, γ eigenvalues, pencil and modes are those of this
    build (free spins removed), with the all-ball-joint verdict beside it when its class differs.

    Where a universal joint is in gimbal lock the build has no linearisation: the verdict is
    'undetermined' (reason given), and the γ eigenvalues, pencil and modes are those with frictionless
    ball joints (``coordinates.joints`` says so); no mechanism analysis or smallest spring there."""
    R = np.asarray(rotations, float)
    mechs = mechanisms_of(system) if mechanisms is None else list(mechanisms)
    locked = gimbal_locks(system, R[None], mechs)[0]
    verdict = assess(system, R[None], mechanisms=mechs, workers=1)[0]
    if not all_free_balls(mechs):
        ball = assess(system, R[None], mechanisms=ball_joints(system), workers=1)[0]
        if ball.verdict is not verdict.verdict:
            verdict = replace(verdict, ball_joint=ball)
    judged = judged_coordinates(system, R, ball_joints(system) if locked else mechs)
    ev = np.linalg.eigvalsh(judged.pencil.potential) if judged.pencil.potential.shape[-1] else np.zeros(0)
    w0 = system.mean_motion
    out = {"stability": verdict.as_dict(), "coordinates": {
               "free": int(judged.alpha.shape[0]), "removed_spins": list(judged.removed_spins),
               "joints": (f"frictionless ball joints (gimbal lock at {', '.join(locked)})" if locked
                          else "as configured" if mechanisms is None else "as given")},
           "gamma_eigenvalues": ev.tolist(), "pencil": pencil_dict(judged, w0),
           "inertia": inertia_dict(verdict), "joint_forces": joint_forces_dict(system, R)}
    if not locked and (not all_free_balls(mechs) or any(np.any(m.values("damping")) for m in mechs)):
        out["mechanisms"] = {
            "joints": [{"joint": system.joints[a].name, "type": m.type,
                        "axes": [list(map(float, x)) for x in m.axes],
                        "stiffness": m.values("stiffness").tolist(), "damping": m.values("damping").tolist()}
                       for a, m in enumerate(mechs)],
            **analyse_mechanisms(system, R, mechs)}
    if min_stiffness_joint is not None and not locked:
        out["min_stiffness"] = min_stiffness(system, R, min_stiffness_joint, per_axis=per_axis,
                                             mechanisms=mechs)
    if modes:
        out["modes"] = mode_shapes(judged, system)
    return out

