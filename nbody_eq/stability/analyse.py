"""Everything ``nbody-eq stability`` reports for one equilibrium: verdict, γ eigenvalues, pencil
frequencies and growth rates, inertia criterion, joint forces, mechanisms, smallest stabilising spring,
mode shapes."""

from __future__ import annotations

import math

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.forces import joint_forces
from nbody_eq.stability.linearise import linearise
from nbody_eq.stability.mechanisms import Mechanism, analyse_mechanisms, mechanisms_of, min_stiffness
from nbody_eq.stability.verdict import (
    UNSTABLE_RTOL,
    assess,
    hamiltonian_matrix,
    inertia_criterion,
    pencil_eigenvalues,
)


def _mode_shapes(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, system: System) -> list[dict]:
    """One mode per conjugate pair (Im λ >= 0): λ and φ per body, complex [re, im], scaled so the
    largest component is 1."""
    H = hamiltonian_matrix(alpha, beta, gamma)
    lams, vecs = np.linalg.eig(H)
    m = alpha.shape[-1]
    L = np.linalg.cholesky(alpha)
    out = []
    for k in np.argsort(np.abs(lams.imag) + 1e-300 * np.abs(lams.real)):
        lam = lams[k]
        if lam.imag < -1e-12 * max(1.0, abs(lam)) or (abs(lam.imag) <= 1e-12 and lam.real < 0):
            continue
        phi = np.linalg.solve(L.T, vecs[:m, k])
        phi = phi / phi[np.argmax(np.abs(phi))]
        shape = {system.bodies[i].name: [[float(z.real), float(z.imag)] for z in phi[3 * i:3 * i + 3]]
                 for i in range(system.n)}
        out.append({"lambda": [float(lam.real), float(lam.imag)], "frequency": float(abs(lam.imag)),
                    "shape": shape})
    return out


def analyse(system: System, rotations: np.ndarray, *, modes: bool = False,
            mechanisms: list[Mechanism] | None = None, min_stiffness_joint: int | None = None,
            per_axis: bool = False) -> dict:
    """Everything ``nbody-eq stability`` reports for one equilibrium (JSON-ready)."""
    R = np.asarray(rotations, float)
    alpha, beta, gamma = linearise(system, R)
    verdict = assess(system, R[None], workers=1)[0]
    ev = np.linalg.eigvalsh(gamma)
    lams = pencil_eigenvalues(alpha, beta, gamma)
    lams = lams[np.lexsort((lams.imag, -lams.real))]
    w0 = system.mean_motion
    on_axis = np.abs(lams.real) <= UNSTABLE_RTOL * max(float(np.abs(lams).max()), 1e-300)
    freqs = np.sort(lams.imag[on_axis & (lams.imag > 0)])
    growth = sorted({round(float(x), 12) for x in lams.real[lams.real > 0] if not np.isclose(x, 0.0)},
                    reverse=True)
    pencil = {"eigenvalues": [[float(x.real), float(x.imag)] for x in lams],
              "frequencies": freqs.tolist(), "growth_rates": [g for g in growth if g > 0]}
    if w0:
        pencil["frequencies_hz"] = (freqs * w0 / (2 * math.pi)).tolist()
        pencil["periods_s"] = (2 * math.pi / (freqs * w0)).tolist() if len(freqs) else []
        pencil["orbit_period_s"] = 2 * math.pi / w0
    ok, moments = inertia_criterion(system, R)
    forces = joint_forces(system, R)
    scale_n = w0**2 if w0 else None
    out = {"stability": verdict, "gamma_eigenvalues": ev.tolist(), "pencil": pencil,
           "inertia": {"moments": [float(x) for x in moments], "criterion": bool(ok),
                       "statement": "I22 > I11 > I33 (moments about x1, x2, x3)"},
           "joint_forces": {
               "units": "omega0²·mass·length"
                        + (" (force_n: newtons, for mass in kg and length in m)" if w0 else ""),
               "bodies": [{"body": system.bodies[i].name, "force": forces["bodies"][i].tolist(),
                           **({"force_n": (forces["bodies"][i] * scale_n).tolist()} if w0 else {})}
                          for i in range(system.n)],
               "joints": [{**j, **({"force_n": (np.asarray(j["force"]) * scale_n).tolist()} if w0 else {})}
                          for j in forces["joints"]]}}
    mechs = mechanisms if mechanisms is not None else mechanisms_of(system)
    if any(m.type != "ball" or np.any(m.values("stiffness")) or np.any(m.values("damping")) for m in mechs):
        out["mechanisms"] = {
            "joints": [{"joint": system.joints[a].name, "type": m.type,
                        "axes": [list(map(float, x)) for x in m.axes],
                        "stiffness": m.values("stiffness").tolist(), "damping": m.values("damping").tolist()}
                       for a, m in enumerate(mechs)],
            **analyse_mechanisms(system, R, mechs)}
    if min_stiffness_joint is not None:
        out["min_stiffness"] = min_stiffness(system, R, min_stiffness_joint, per_axis=per_axis,
                                             mechanisms=mechs)
    if modes:
        out["modes"] = _mode_shapes(alpha, beta, gamma, system)
    return out
