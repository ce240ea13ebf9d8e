"""Joint mechanisms (Wittenburg §2.3, §4.5): hinges and universal joints with springs and dampers,
relaxed at the equilibrium, judged in the joints' free coordinates φ = N q (see :mod:`.reduction`);
the smallest stabilising spring."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.linearise import linearise
from nbody_eq.stability.reduction import (
    FREE_AXES,
    Mechanism,
    ReducedPencil,
    all_free_balls,
    complement_basis,
    cyclic_groups,
    free_coordinates,
    free_spins,
    joint_axes,
    mechanisms_of,
    routh_reduce,
    spin_columns,
    spin_directions,
    springs_and_dampers,
    stiffness_scale,
)
from nbody_eq.stability.verdict import (
    AXIS_RTOL,
    CYCLIC_WEIGHT,
    GAMMA_RTOL,
    assess,
    hamiltonian_matrix,
    inertia_criterion,
)

__all__ = ["FREE_AXES", "JointCoordinates", "Mechanism", "analyse_mechanisms", "free_coordinates",
           "joint_axes", "judged_coordinates", "mechanisms_of", "min_stiffness", "reduced_system",
           "stiffness_scale"]


@dataclass(frozen=True)
class JointCoordinates:
    """One equilibrium's linearisation in the joints' free coordinates q (φ = N q): α = Nᵀ α N,
    β = Nᵀ β N (skew), γ = Nᵀ γ N + diag(k/ω0²) (symmetric), ``damping`` diag(c/ω0); ``spring`` k/ω0²
    per column; ``columns`` the owner of each column ((-1, axis) reference body, (joint, axis))."""

    N: np.ndarray
    columns: list[tuple[int, int]]
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    gamma_joints_free: np.ndarray
    damping: np.ndarray
    spring: np.ndarray


def reduced_system(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> JointCoordinates:
    """α, β, γ, Δ of one equilibrium in the joints' free coordinates (springs relaxed there, §4.5).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        The equilibrium (n, 3, 3).
    mechanisms : list of Mechanism
        How every joint is built.

    Returns
    -------
    JointCoordinates
        The matrices in the free coordinates.
    """
    R = np.asarray(rotations, float)
    alpha, beta, gamma = linearise(system, R)
    N, cols = free_coordinates(system, R, mechanisms)
    k, c = springs_and_dampers(system, mechanisms, cols)
    NT = N.T
    free = NT @ gamma @ N
    return JointCoordinates(N, cols, NT @ alpha @ N, NT @ beta @ N, free + np.diag(k), free, np.diag(c), k)


@dataclass(frozen=True)
class JudgedCoordinates:
    """The coordinates a verdict is judged in, for one equilibrium: ``to_phi`` (3n, m) maps them to φ
    (E for spring-free ball joints), α, β, γ, Δ there; ``pencil`` the Routh-reduced pencil with the free
    spins of ``removed_spins`` taken out (its basis T: columns [complement | spins])."""

    to_phi: np.ndarray
    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    damping: np.ndarray
    pencil: ReducedPencil
    removed_spins: tuple[str, ...]


def judged_coordinates(system: System, rotations: np.ndarray,
                       mechanisms: list[Mechanism] | None = None) -> JudgedCoordinates:
    """The verdict's coordinates for one equilibrium (as :func:`~nbody_eq.stability.assess` uses them).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        The equilibrium (n, 3, 3).
    mechanisms : list of Mechanism, optional
        How every joint is built (default: as configured).

    Returns
    -------
    JudgedCoordinates
        The free coordinates with the free spins removed, and the reduced pencil.
    """
    R = np.asarray(rotations, float)
    mechanisms = mechanisms_of(system) if mechanisms is None else list(mechanisms)
    spins = free_spins(system)
    U = spin_directions(system, spins, R[None])
    if all_free_balls(mechanisms):
        alpha, beta, gamma = linearise(system, R)
        to_phi, N, sprung = np.eye(3 * system.n), None, None
        # ball dampers act on the relative rotations q = N⁻¹ φ (N square for ball joints): N⁻ᵀ Δ N⁻¹
        Nq, cols = free_coordinates(system, R, mechanisms)
        Ninv = np.linalg.inv(Nq)
        damping = Ninv.T @ np.diag(springs_and_dampers(system, mechanisms, cols)[1]) @ Ninv
    else:
        red = reduced_system(system, R, mechanisms)
        alpha, beta, gamma, damping, to_phi = red.alpha, red.beta, red.gamma, red.damping, red.N
        N, sprung = red.N[None], red.spring > 0
    group = cyclic_groups(U, N, sprung)[0]
    c = group.basis.shape[-1]
    T = complement_basis(group.basis)[0] if c else None
    names = [system.bodies[b].name for b in spin_columns(spins)]
    removed = tuple(dict.fromkeys(nm for nm, w in zip(names, group.weights[0], strict=True)
                                  if w > CYCLIC_WEIGHT))
    return JudgedCoordinates(to_phi, alpha, beta, gamma, damping, routh_reduce(alpha, beta, gamma, T, c),
                             removed)


def analyse_mechanisms(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> dict:
    """Stability with the given joint mechanisms (springs relaxed at the equilibrium), JSON-ready:

    - ``verdict_complete_damping``: stable iff the stiffness modulo the free spins is positive definite
      (Kelvin–Tait–Chetaev), else unstable (undetermined when singular);
    - ``verdict_undamped``: the four-way verdict of the reduced, undamped pencil (:func:`assess`);
    - ``damped_eigenvalues``: roots with only the given dampers (free spins removed);
      ``asymptotically_stable`` when every real part is negative (possible with joint dampers alone when
      the damping is pervasive, i.e. no mode leaves the damped joints at rest).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        The equilibrium (n, 3, 3).
    mechanisms : list of Mechanism
        One per joint.

    Returns
    -------
    dict
        The entries above.
    """
    R = np.asarray(rotations, float)
    judged = judged_coordinates(system, R, mechanisms)
    p = judged.pencil
    ev = np.linalg.eigvalsh(p.potential)
    scale = max(float(np.abs(ev).max(initial=0.0)), np.finfo(float).tiny)
    if len(ev) == 0 or np.abs(ev).min() <= GAMMA_RTOL * scale:
        complete = "undetermined"
    else:
        complete = "stable" if ev[0] > 0 else "unstable"
    undamped = assess(system, R[None], mechanisms=mechanisms, workers=1)[0]
    return {"free_coordinates": int(judged.alpha.shape[0]), "removed_spins": list(judged.removed_spins),
            "reduced_gamma_eigenvalues": ev.tolist(),
            "verdict_complete_damping": complete, "verdict_undamped": undamped.verdict.value,
            "reason_undamped": undamped.reason, **damped_roots(judged)}


def damped_roots(judged: JudgedCoordinates) -> dict:
    """The roots with only the given dampers (free spins removed), sorted by decreasing real part, the
    largest real part and whether every root lies left of the axis (JSON-ready)."""
    p, damping = judged.pencil, judged.damping
    if p.cyclic:  # the dampers in the complement (a damper on a spin would make it non-cyclic: not here)
        m = damping.shape[0] - p.cyclic
        damping = (p.basis.T @ damping @ p.basis)[:m, :m]
    lams = (np.linalg.eigvals(hamiltonian_matrix(p.alpha, p.beta + damping, p.gamma)) if p.alpha.shape[-1]
            else np.zeros(0, complex))
    lams = lams[np.lexsort((lams.imag, -lams.real))]
    lam_scale = max(float(np.abs(lams).max(initial=0.0)), np.finfo(float).tiny)
    max_re = float(lams.real.max(initial=-np.inf)) if len(lams) else 0.0
    return {"damped_eigenvalues": [[float(x.real), float(x.imag)] for x in lams], "max_real_part": max_re,
            "asymptotically_stable": bool(len(lams) and max_re < -AXIS_RTOL * lam_scale)}


def min_stiffness(system: System, rotations: np.ndarray, joint: int, *, per_axis: bool = False,
                  mechanisms: list[Mechanism] | None = None) -> dict:
    """The smallest spring stiffness at ``joint`` that makes the equilibrium stable with damping (the
    stiffness modulo the free spins positive definite), the same on all its free axes — or, with
    ``per_axis``, on each free axis alone, the others keeping their given springs.

    Exact: with the joint's columns J (spring k on each) and the rest K taken modulo the free spins
    (basis Z), Γ(k) = [[A + kE, BZ], [ZᵀBᵀ, ZᵀCZ]] is positive definite iff the locked part ZᵀCZ is and
    k > k* = −λ_min(A − BZ(ZᵀCZ)⁻¹ZᵀBᵀ) (Schur complement); if the locked part is not positive definite
    no spring helps.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        The equilibrium (n, 3, 3).
    joint : int
        The joint whose spring is sought.
    per_axis : bool
        One free axis at a time.
    mechanisms : list of Mechanism, optional
        One per joint (default: as configured).

    Returns
    -------
    dict
        JSON-ready; stiffness dimensionless (units of ω0²·mass·length²) and, with an orbit, in N·m/rad.
    """
    R = np.asarray(rotations, float)
    mechanisms = mechanisms or mechanisms_of(system)
    mech = mechanisms[joint]
    red = reduced_system(system, R, mechanisms)
    cols = red.columns
    own = [c for c, (a, _) in enumerate(cols) if a == joint]
    targets = [[c] for c in own] if per_axis else [own]
    ks, _ = stiffness_scale(system)
    scale = max(float(np.abs(np.linalg.eigvalsh(red.gamma)).max()), np.finfo(float).tiny)
    tol = GAMMA_RTOL * scale
    U = spin_directions(system, free_spins(system), R[None])
    results = []
    for target in targets:
        base = red.gamma.copy()
        base[target, target] -= red.spring[target]  # replace, not add to, the given springs there
        keep = [c for c in range(len(cols)) if c not in target]
        sprung = red.spring > 0
        sprung[target] = True  # the spring to be found acts there: spins through these axes are not free
        W = cyclic_groups(U, red.N[None], sprung)[0].basis[0][keep]  # zero on the target columns
        Z = complement_basis(W)[:, :len(keep) - W.shape[1]] if W.shape[1] else np.eye(len(keep))
        A, B = base[np.ix_(target, target)], base[np.ix_(target, keep)] @ Z
        C = Z.T @ base[np.ix_(keep, keep)] @ Z
        locked = float(np.linalg.eigvalsh(C)[0]) if len(C) else np.inf
        now = float(np.linalg.eigvalsh(np.block([[A, B], [B.T, C]]))[0])
        entry: dict = {"axes": [int(cols[c][1]) for c in target],
                       "locked_min_eigenvalue": locked if np.isfinite(locked) else None}
        if now > tol:
            entry.update(exists=True, stiffness=0.0,
                         reason="already stable with damping without a spring on these axes")
        elif locked <= tol:
            entry.update(exists=False, stiffness=None,
                         reason=("no stiffness suffices: even with the joint locked about these axes the "
                                 f"reduced stiffness has smallest eigenvalue {locked:.6g}"
                                 + (" (the system violates the inertia criterion, 4.3)"
                                    if not bool(inertia_criterion(system, R)[0]) else "")))
        else:
            schur = A - B @ np.linalg.solve(C, B.T) if len(C) else A
            entry.update(exists=True, stiffness=max(float(-np.linalg.eigvalsh(schur)[0]), 0.0), reason=None)
        if entry["stiffness"] is not None and system.mean_motion:
            entry["stiffness_si"] = entry["stiffness"] / ks
        results.append(entry)
    out = {"joint": system.joints[joint].name, "type": mech.type, "per_axis": per_axis,
           "units": "N·m/rad (stiffness_si); omega0²·mass·length² (stiffness)" if system.mean_motion
           else "omega0²·mass·length² (no orbit given)"}
    if per_axis:
        out["axes"] = results
    else:
        out.update(results[0])
    return out

