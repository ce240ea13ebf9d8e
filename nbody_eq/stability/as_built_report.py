"""The detailed stability report of one equilibrium of the mechanism as built (issue 20; docs/stability.md
"As built"), in the mechanism's own coordinates r: the reference body's turns about x1, x2, x3, then
every joint's coordinates (a built hinge's angle, a universal joint's two, a ball's three; a joint not
built its configured free axes).

The linearisation about the equilibrium is α_r r̈ + (β_r + Δ) ṙ + γ_r r = 0 (time in units of 1/ω0):
α_r = (NP)ᵀ α (NP) and β_r = (NP)ᵀ β (NP) carry (4.1-4) over by φ = N P r, γ_r is the Hessian of
V = U + springs in r itself, Δ the dampers (:func:`~nbody_eq.stability.as_built.linearisation`).  The
verdict is that of ``solve`` (:func:`~nbody_eq.stability.as_built.verdicts`), free spins removed by
Routh's reduction.  The joint reactions are those a joint is sized for: the moment M the joint carries
onto the bodies beyond it (about the joint point), along a built hinge's axis the spring torque
−k (θ − rest), across it the constraint torque of the bearings, and the force (2.2-1); N·m and N with
an orbit (for a file in kg and m), else units of ω0²·mass·length² and ω0²·mass·length.
"""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.as_built import Mechanism, State
from nbody_eq.stability.analyse import inertia_dict, joint_forces_dict, mode_shapes, pencil_dict
from nbody_eq.stability.as_built import joint_loads, linearisation, verdicts
from nbody_eq.stability.mechanisms import JudgedCoordinates, damped_roots
from nbody_eq.stability.reduction import complement_basis, routh_reduce


def state_of(system: System, rotations: np.ndarray) -> State:
    """The mechanism's state with the body attitudes ``rotations`` (n, 3, 3); a
    :class:`~nbody_eq.errors.UsageError` when the built joints cannot take them."""
    from nbody_eq.errors import UsageError

    try:
        return Mechanism(system).state_from_attitudes(np.asarray(rotations, float)[None])
    except ValueError as exc:
        raise UsageError(f"not a configuration of the mechanism as built: {exc}") from None


def analyse_as_built(system: System, rotations: np.ndarray, *, modes: bool = False) -> dict:
    """Everything ``nbody-eq stability`` reports for one equilibrium of the mechanism as built
    (JSON-ready): the keys of the ball-joint report (``stability``, ``coordinates``,
    ``gamma_eigenvalues``, ``pencil``, ``inertia``, ``joint_forces``, on request ``modes``) in the
    mechanism's coordinates, and ``as_built``: the coordinates' names, α_r, β_r, γ_r, the springs and
    dampers, the roots with the dampers, ∇V's residual and the joint reactions (docs/schema.md)."""
    from nbody_eq.equilibria.as_built import free_spin_balls, free_spin_columns

    R = np.asarray(rotations, float)
    state = state_of(system, R)
    mech = Mechanism(system)
    spins = free_spin_columns(mech)
    balls = free_spin_balls(mech, spins)
    lin = linearisation(mech, state, spins, balls)
    verdict = verdicts(system, mech, state, spins, balls)[0]
    alpha, beta, gamma, damping = lin.alpha[0], lin.beta[0], lin.gamma[0], lin.damping[0]
    c = lin.cyclic.shape[2]
    basis = complement_basis(lin.cyclic)[0] if c else None
    judged = JudgedCoordinates(lin.to_phi[0], alpha, beta, gamma, damping,
                               routh_reduce(alpha, beta, gamma, basis, c), verdict.removed_spins)
    potential = judged.pencil.potential
    ev = np.linalg.eigvalsh(potential) if potential.shape[-1] else np.zeros(0)
    w0 = system.mean_motion
    out = {"stability": verdict.as_dict(),
           "coordinates": {"free": int(alpha.shape[0]) - c, "removed_spins": list(verdict.removed_spins),
                           "joints": "as built"},
           "gamma_eigenvalues": ev.tolist(), "pencil": pencil_dict(judged, w0),
           "inertia": inertia_dict(verdict), "joint_forces": joint_forces_dict(system, R),
           "as_built": {"coordinates": list(lin.names), "units": _units(w0),
                        "residual": float(mech.residual(state)[0]), "scales": _scales(system),
                        "mass_matrix": alpha.tolist(), "gyroscopic": beta.tolist(), "hessian": gamma.tolist(),
                        "springs": lin.springs.tolist(), "dampers": lin.dampers.tolist(),
                        **({"hessian_si": (gamma * w0**2).tolist(), "gyroscopic_si": (beta * w0).tolist(),
                            "springs_si": (lin.springs * w0**2).tolist(),
                            "dampers_si": (lin.dampers * w0).tolist()} if w0 else {}),
                        **damped_roots(judged),
                        "joints": joint_reactions(system, mech, state)}}
    if modes:
        out["modes"] = mode_shapes(judged, system)
    return out


def _scales(system: System) -> dict:
    """The system's natural load scales, in the units of the loads: ω0²·M·L² (torque) and ω0²·M·L
    (force), M the total mass, L :attr:`~nbody_eq.model.System.length_scale` — a load far below them is
    round-off (the table prints it as 0)."""
    w2 = system.mean_motion**2 if system.mean_motion else 1.0
    M, L = system.total_mass, system.length_scale
    return {"torque": w2 * M * L * L, "force": w2 * M * L}


def _units(w0: float | None) -> dict:
    """What the numbers of the ``as_built`` part are measured in."""
    si = bool(w0)
    return {"mass_matrix": "mass·length²", "gyroscopic": "omega0·mass·length²",
            "hessian": "omega0²·mass·length² (per rad²)", "springs": "omega0²·mass·length² (per rad)",
            "dampers": "omega0·mass·length² (per rad)",
            **({"hessian_si": "N·m/rad", "gyroscopic_si": "N·m·s/rad", "springs_si": "N·m/rad",
                "dampers_si": "N·m·s/rad"} if si else {}),
            "damped_eigenvalues": "omega0",
            "torque": "N·m" if si else "omega0²·mass·length²", "force": "N" if si else "omega0²·mass·length"}


def joint_reactions(system: System, mech: Mechanism, state: State) -> list[dict]:
    """Per joint of the one equilibrium ``state``: the loads of ``solve``'s ``joints``
    (:func:`~nbody_eq.stability.as_built.joint_loads`) with the joint's type, rest angles and springs,
    its free axes and the whole moment M it carries onto the bodies beyond it (orbit axes), the
    constraint torque in the first body's axes (the bearing's frame) and the force's size."""
    from nbody_eq.equilibria.residual import torques

    w2 = system.mean_motion**2 if system.mean_motion else 1.0
    R = mech.attitudes(state)[0]
    f = np.einsum("ixy,iy->ix", R, torques(system, R[None])[0])
    G = mech.axes_map(state)[0].reshape(system.n, 3, mech.dim)
    _, rest = mech.spring
    out = []
    for slot, row in zip(mech.slots, joint_loads(system, mech, state)[0], strict=True):
        joint = system.joints[slot.joint]
        body = int(np.flatnonzero(mech.beyond[slot.joint])[0])
        cols = slice(slot.column, slot.column + slot.size)
        across = np.asarray(row["constraint_torque"])
        out.append({**row, "type": joint.type,
                    "rest_deg": np.degrees(rest[cols]).tolist() if joint.built is not None else None,
                    "stiffness": list(joint.stiffness), "damping": list(joint.damping),
                    "axes": G[body][:, cols].T.tolist(),
                    "moment": (f[mech.beyond[slot.joint]].sum(axis=0) * w2).tolist(),
                    "constraint_torque_first_body": (R[joint.bodies[0]].T @ across).tolist(),
                    "force_norm": float(np.linalg.norm(row["force"]))})
    return out
