"""Verdicts and joint loads of the mechanism as built (issue 20, docs/stability.md "As built").

Linearisation.  At an equilibrium (a critical point of V on root attitude × joint coordinates) small
motions of the bodies are φ = N q (:meth:`Mechanism.axes_map`), so the kinetic and gyroscopic terms are
Nᵀ α N and Nᵀ β N with α, β of (4.1-4) (:func:`~nbody_eq.stability.linearise.linearise`) — the
second-order terms of the parametrisation add nothing to them (their velocity term is symmetric) — while
the stiffness is the Hessian of V in q itself: at a loaded joint ∇_φ U ≠ 0 and the Hessian in q carries
the constraint's curvature term that Nᵀ γ N misses.  A joint not built is set where it is (today's
meaning): its free axes only, its springs relaxed there.  The pencil is classified exactly as for the
other models (:func:`~nbody_eq.stability.verdict.classify`), free spins of hinged axisymmetric bodies
removed first.

Joint loads.  With f_i = R_i τ_i (orbit axes) the joint carries onto the bodies beyond it the moment
M = Σ_beyond f_i (their equilibrium: the work of M balances that of gravity for every turn of the group
about the joint point); along a built hinge's axis M is the spring torque −k (θ − rest), across it the
constraint torque the hinge is sized for.  The force is (2.2-1) for the group beyond
(:func:`~nbody_eq.stability.forces.joint_forces`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.as_built import Mechanism, State


def reduced_map(mech: Mechanism, state: State) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(P, k, c, built): q = P r maps the coordinates r the verdict is judged in to the tangent
    coordinates q (N, dim, m) — every coordinate of a built (or ball) joint kept, a joint not built
    restricted to its configured free axes; the springs k/ω0² and dampers c/ω0 per column of r (m,);
    ``built`` (m,) marks the columns whose springs are already in the Hessian of V (built joints)."""
    from nbody_eq.stability.reduction import Mechanism as JointMechanism
    from nbody_eq.stability.reduction import joint_axes, stiffness_scale

    system = mech.system
    R = mech.attitudes(state)
    ks, cs = stiffness_scale(system)
    k_built, _ = mech.spring
    blocks, springs, dampers, in_v = [], [], [], []
    for c in range(3):
        blocks.append(np.broadcast_to(np.eye(mech.dim)[:, c], (len(state), mech.dim)))
        springs.append(0.0)
        dampers.append(0.0)
        in_v.append(False)
    for slot in mech.slots:
        joint = system.joints[slot.joint]
        built = joint.built is not None
        if built or joint.type == "ball":
            for s in range(slot.size):
                blocks.append(np.broadcast_to(np.eye(mech.dim)[:, slot.column + s], (len(state), mech.dim)))
                springs.append(k_built[slot.column + s] if built else
                               (joint.stiffness[s] if joint.stiffness else 0.0) * ks)
                dampers.append((joint.damping[s] if joint.damping else 0.0) * cs)
                in_v.append(built)
            continue
        F = joint_axes(system, R, slot.joint, JointMechanism.of(joint))  # (N, 3, d) orbit axes
        Rs = R[:, joint.bodies[1]]
        sign = 1.0 if mech.beyond[slot.joint, joint.bodies[1]] else -1.0
        T = sign * np.swapaxes(Rs, 1, 2) @ F  # block coordinates of a turn about each free axis
        for s in range(F.shape[-1]):
            col = np.zeros((len(state), mech.dim))
            col[:, slot.column:slot.column + 3] = T[:, :, s]
            blocks.append(col)
            springs.append((joint.stiffness[s] if joint.stiffness else 0.0) * ks)
            dampers.append((joint.damping[s] if joint.damping else 0.0) * cs)
            in_v.append(False)
    return np.stack(blocks, axis=2), np.asarray(springs), np.asarray(dampers), np.asarray(in_v)


@dataclass(frozen=True)
class Linearisation:
    """The linearisation of the mechanism as built at a batch of equilibria, in the coordinates r the
    verdict is judged in (``names``; q = P r): α_r, β_r (skew), γ_r (the Hessian of V, springs
    included), the damping (N, m, m); the springs k/ω0² and dampers c/ω0 per column (m,); ``to_phi``
    = N P (N, 3n, m), the bodies' small rotations about the orbit axes; ``cyclic`` (N, m, c) the free
    spins' directions."""

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    damping: np.ndarray
    springs: np.ndarray
    dampers: np.ndarray
    to_phi: np.ndarray
    cyclic: np.ndarray
    names: tuple[str, ...]


def linearisation(mech: Mechanism, state: State, spins: tuple[int, ...] = (), ball_spins: tuple = ()
                  ) -> Linearisation:
    """The :class:`Linearisation` at ``state`` with the free spins ``spins`` (tangent columns) and
    ``ball_spins`` (:class:`~nbody_eq.model.as_built.BallSpin`: a direction per state, kept where the
    verdict's coordinates hold it)."""
    from nbody_eq.stability.linearise import linearise

    system = mech.system
    alpha, beta, _ = linearise(system, mech.attitudes(state))
    N = mech.axes_map(state)
    H = mech.hessian(state)
    P, springs, dampers, in_v = reduced_map(mech, state)
    M = N @ P
    a_r = np.swapaxes(M, 1, 2) @ alpha @ M
    b_r = np.swapaxes(M, 1, 2) @ beta @ M
    g_r = np.swapaxes(P, 1, 2) @ H @ P + np.diag(np.where(in_v, 0.0, springs))[None]
    damping = np.broadcast_to(np.diag(dampers), g_r.shape).copy()
    cyc = np.zeros((len(state), P.shape[2], len(spins)))
    columns = _column_of_tangent(mech, system)
    for j, c in enumerate(spins):
        cyc[:, columns[c], j] = 1.0
    extra = []
    for spin in ball_spins:
        slot = mech.slots[spin.slot]
        if slot.column not in columns:  # a joint not built restricted to fewer axes: the spin is not in r
            continue
        d = np.zeros((len(state), P.shape[2]))
        d[:, [columns[slot.column + s] for s in range(3)]] = spin.tangent(
            state.relative[:, slot.index], system.joints[slot.joint].built)
        extra.append(d)
    if extra:
        cyc = np.concatenate([cyc, np.stack(extra, axis=2)], axis=2)
    return Linearisation(0.5 * (a_r + np.swapaxes(a_r, 1, 2)), 0.5 * (b_r - np.swapaxes(b_r, 1, 2)), g_r,
                         damping, springs, dampers, M, cyc, reduced_names(mech))


def reduced_linearisation(mech: Mechanism, state: State, spins: tuple[int, ...] = (), ball_spins: tuple = ()
                          ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """α_r, β_r, γ_r (N, m, m) in the coordinates the verdict is judged in, their damping (N, m, m)
    and the cyclic directions (N, m, c) of the free spins ``spins`` (tangent columns) and
    ``ball_spins``."""
    lin = linearisation(mech, state, spins, ball_spins)
    return lin.alpha, lin.beta, lin.gamma, lin.damping, lin.cyclic


def reduced_names(mech: Mechanism) -> tuple[str, ...]:
    """A name per coordinate the verdict is judged in: the reference body's turns about x1, x2, x3
    (``bus.x1``), then each joint's (``sada``; ``gimbal[0]``, ``gimbal[1]`` for two or three)."""
    system = mech.system
    out = [f"{system.bodies[0].name}.x{a + 1}" for a in range(3)]
    for slot in mech.slots:
        joint = system.joints[slot.joint]
        size = slot.size if joint.built is not None or joint.type == "ball" else \
            {"hinge": 1, "universal": 2}[joint.type]
        out += [joint.name] if size == 1 else [f"{joint.name}[{s}]" for s in range(size)]
    return tuple(out)


def _column_of_tangent(mech: Mechanism, system: System) -> dict[int, int]:
    """Reduced column of every tangent column of a built joint (those keep their coordinates)."""
    out, r = {0: 0, 1: 1, 2: 2}, 3
    for slot in mech.slots:
        joint = system.joints[slot.joint]
        if joint.built is not None or joint.type == "ball":
            for s in range(slot.size):
                out[slot.column + s] = r
                r += 1
        else:
            r += {"hinge": 1, "universal": 2}[joint.type]
    return out


def verdicts(system: System, mech: Mechanism, state: State, spins: tuple[int, ...] = (),
             ball_spins: tuple = ()) -> list:
    """The :class:`~nbody_eq.stability.StabilityVerdict` of each equilibrium of the mechanism as built."""
    from nbody_eq.stability.verdict import StabilityVerdict, classify, inertia_criterion

    if len(state) == 0:
        return []
    a_r, b_r, g_r, _, cyc = reduced_linearisation(mech, state, spins, ball_spins)
    found = classify(a_r, b_r, g_r, cyclic=cyc if cyc.shape[2] else None)
    passes, moments = inertia_criterion(system, mech.attitudes(state))
    names = tuple(dict.fromkeys([system.bodies[_spin_body(mech, c)].name for c in spins]
                                + [system.bodies[b.body].name for b in ball_spins]))
    return [StabilityVerdict(c.verdict, c.reason, c.negative_modes, c.min_gamma_eigenvalue, bool(p),
                             tuple(float(x) for x in mo), names)
            for c, p, mo in zip(found, passes, moments, strict=True)]


def _spin_body(mech: Mechanism, column: int) -> int:
    slot = next(s for s in mech.slots if s.column <= column < s.column + s.size)
    return int(np.flatnonzero(mech.beyond[slot.joint])[0])


def joint_loads(system: System, mech: Mechanism, state: State) -> list[list[dict]]:
    """Per equilibrium, per joint: its coordinates (degrees), spring torque, constraint torque and
    force on the bodies beyond it (orbit axes; N·m and N with an orbit, else in units of ω0²·mass·
    length² and ω0²·mass·length)."""
    from nbody_eq.equilibria.residual import torques
    from nbody_eq.stability.forces import joint_forces

    w2 = system.mean_motion**2 if system.mean_motion else 1.0
    R = mech.attitudes(state)
    f = np.einsum("nixy,niy->nix", R, torques(system, R))
    theta = mech.joint_angles(state)
    springs = mech.spring_torques(state)
    out = []
    for e in range(len(state)):
        forces = joint_forces(system, R[e])["joints"]
        rows = []
        for slot in mech.slots:
            joint = system.joints[slot.joint]
            M = f[e][mech.beyond[slot.joint]].sum(axis=0)  # the moment the joint carries onto the group
            cols = slice(slot.column - 3, slot.column - 3 + slot.size)
            row = {"joint": joint.name, "built": joint.built is not None,
                   "angles_deg": np.degrees(theta[e, cols]).tolist() if slot.kind == "angles" else None,
                   "rotation_deg": np.degrees(theta[e, cols]).tolist() if slot.kind == "attitude" else None,
                   "spring_torque": (-springs[e, slot.column:slot.column + slot.size] * w2).tolist()}
            if slot.kind == "angles":  # the part across the free axes is the constraint's
                G = mech.axes_map(state.take([e]))[0].reshape(system.n, 3, mech.dim)
                body = int(np.flatnonzero(mech.beyond[slot.joint])[0])
                axes = G[body][:, slot.column:slot.column + slot.size]
                Qb, _ = np.linalg.qr(axes)
                across = M - Qb @ (Qb.T @ M)
            else:
                across = np.zeros(3)  # a ball joint carries no constraint torque (its spring: the rest of M)
            row["constraint_torque"] = (across * w2).tolist()
            row["constraint_torque_norm"] = float(np.linalg.norm(across) * w2)
            row["force"] = (np.asarray(forces[slot.joint]["force"]) * w2).tolist()
            rows.append(row)
        out.append(rows)
    return out
