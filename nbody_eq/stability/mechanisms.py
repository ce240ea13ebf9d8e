"""Joint mechanisms (Wittenburg §2.3, §4.5): hinges and universal joints with springs and dampers,
relaxed at the equilibrium.  Worked in the joints' free coordinates φ = N q, which keeps the reduced
matrices symmetric/skew so that Kelvin–Tait–Chetaev applies again."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.linearise import linearise
from nbody_eq.stability.verdict import (
    AXIS_RTOL,
    GAMMA_RTOL,
    classify,
    hamiltonian_matrix,
    inertia_criterion,
)

FREE_AXES = {"ball": 3, "hinge": 1, "universal": 2}


@dataclass(frozen=True)
class Mechanism:
    """How a joint is built: ``type`` ball | hinge | universal; ``axes`` as in the config (hinge: its
    axis in the first body's axes; universal: first axis in the first body, second in the second;
    ball: none — its three free axes are the first body's e1, e2, e3); ``stiffness`` and ``damping``
    per free axis, in N·m/rad and N·m·s/rad when the orbit is given, else in units of ω0²·mass·length²
    and ω0·mass·length²."""

    type: str = "ball"
    axes: tuple[np.ndarray, ...] = ()
    stiffness: tuple[float, ...] = ()
    damping: tuple[float, ...] = ()

    @classmethod
    def of(cls, joint) -> Mechanism:
        return cls(joint.type, tuple(joint.axes), tuple(joint.stiffness), tuple(joint.damping))

    @property
    def free(self) -> int:
        return FREE_AXES[self.type]

    def values(self, which: str) -> np.ndarray:
        raw = getattr(self, which)
        return np.zeros(self.free) if len(raw) == 0 else np.broadcast_to(np.asarray(raw, float), (self.free,))


def mechanisms_of(system: System, overrides: dict[int, Mechanism] | None = None) -> list[Mechanism]:
    """The mechanism of every joint: the config's, replaced by ``overrides`` (joint index -> Mechanism)."""
    overrides = overrides or {}
    return [overrides.get(a, Mechanism.of(j)) for a, j in enumerate(system.joints)]


def joint_axes(system: System, rotations: np.ndarray, a: int, mech: Mechanism) -> np.ndarray:
    """The free axes of joint a at the equilibrium, orbit axes, as columns (3, d)."""
    R = np.asarray(rotations, float)
    first, second = system.joints[a].bodies
    if mech.type == "ball":
        return R[first].copy()
    if mech.type == "hinge":
        f = R[first] @ np.asarray(mech.axes[0], float)
        return (f / np.linalg.norm(f))[:, None]
    if mech.type == "universal":
        f1 = R[first] @ np.asarray(mech.axes[0], float)
        f2 = R[second] @ np.asarray(mech.axes[1], float)
        F = np.column_stack([f1 / np.linalg.norm(f1), f2 / np.linalg.norm(f2)])
        if np.linalg.norm(np.cross(F[:, 0], F[:, 1])) < 1e-9:
            raise ValueError(f"joint '{system.joints[a].name}': the two axes of a universal joint must not "
                             "be parallel")
        return F
    raise ValueError(f"joint '{system.joints[a].name}': unknown joint type '{mech.type}'")


def free_coordinates(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]
                     ) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """N (3n x m) with φ = N q: q = the reference body's rotation (3) and, per joint in index order, the
    rotation of the farther body relative to the nearer one about each free axis.  Also the owner of
    every column: (-1, axis) for the reference body, (joint, axis) otherwise."""
    n = system.n
    cols: list[tuple[int, int]] = [(-1, 0), (-1, 1), (-1, 2)]
    axes = []
    for a, mech in enumerate(mechanisms):
        F = joint_axes(system, rotations, a, mech)
        axes.append((len(cols), F))
        cols.extend((a, s) for s in range(F.shape[1]))
    N = np.zeros((3 * n, len(cols)))
    N[0:3, 0:3] = np.eye(3)
    done, stack = {0}, [0]
    while stack:  # from the reference body outwards
        i = stack.pop()
        for a in system.joints_of[i]:
            k = system.joints[a].other(i)
            if k in done:
                continue
            start, F = axes[a]
            N[3 * k:3 * k + 3] = N[3 * i:3 * i + 3]
            N[3 * k:3 * k + 3, start:start + F.shape[1]] += F
            done.add(k)
            stack.append(k)
    return N, cols


def stiffness_scale(system: System) -> tuple[float, float]:
    """Factors turning spring and damper constants into the dimensionless time of the linearisation:
    (1/ω0², 1/ω0) with an orbit, (1, 1) without (constants then read in units of ω0²·mass·length² and
    ω0·mass·length²)."""
    w = system.mean_motion
    return (1.0 / w**2, 1.0 / w) if w else (1.0, 1.0)


def reduced_system(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> dict:
    """α, β, γ, Δ in the free coordinates: Nᵀ α N, Nᵀ β N (still skew), Nᵀ γ N + diag(k/ω0²) (still
    symmetric), diag(c/ω0).  Springs are relaxed at the equilibrium, so it stays one."""
    R = np.asarray(rotations, float)
    alpha, beta, gamma = linearise(system, R)
    N, cols = free_coordinates(system, R, mechanisms)
    ks, cs = stiffness_scale(system)
    k = np.zeros(len(cols))
    c = np.zeros(len(cols))
    for col, (a, s) in enumerate(cols):
        if a >= 0:
            k[col] = mechanisms[a].values("stiffness")[s] * ks
            c[col] = mechanisms[a].values("damping")[s] * cs
    return {"N": N, "columns": cols, "alpha": N.T @ alpha @ N, "beta": N.T @ beta @ N,
            "gamma": N.T @ gamma @ N + np.diag(k), "gamma_joints_free": N.T @ gamma @ N,
            "damping": np.diag(c), "spring": k}


def analyse_mechanisms(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> dict:
    """Stability with the given joint mechanisms (springs relaxed at the equilibrium):

    - ``verdict_complete_damping``: stable iff the reduced stiffness is positive definite
      (Kelvin–Tait–Chetaev), else unstable (undetermined when singular);
    - ``verdict_undamped``: the four-way verdict of the reduced, undamped pencil;
    - ``damped_eigenvalues``: roots with only the given dampers; ``asymptotically_stable`` when every
      real part is negative (possible with joint dampers alone when the damping is pervasive, i.e. no
      mode leaves the damped joints at rest)."""
    red = reduced_system(system, rotations, mechanisms)
    a, b, g, d = red["alpha"], red["beta"], red["gamma"], red["damping"]
    ev = np.linalg.eigvalsh(g)
    scale = max(float(np.abs(ev).max()), np.finfo(float).tiny)
    if np.abs(ev).min() <= GAMMA_RTOL * scale:
        complete = "undetermined"
    else:
        complete = "stable" if ev[0] > 0 else "unstable"
    undamped = classify(a, b, g)[0]
    lams = np.linalg.eigvals(hamiltonian_matrix(a, b + d, g))
    lams = lams[np.lexsort((lams.imag, -lams.real))]
    lam_scale = max(float(np.abs(lams).max()), np.finfo(float).tiny)
    max_re = float(lams.real.max())
    return {"free_coordinates": len(red["columns"]), "reduced_gamma_eigenvalues": ev.tolist(),
            "verdict_complete_damping": complete, "verdict_undamped": undamped["verdict"],
            "reason_undamped": undamped["reason"],
            "damped_eigenvalues": [[float(x.real), float(x.imag)] for x in lams],
            "max_real_part": max_re,
            "asymptotically_stable": bool(max_re < -AXIS_RTOL * lam_scale)}


def min_stiffness(system: System, rotations: np.ndarray, joint: int, *, per_axis: bool = False,
                  mechanisms: list[Mechanism] | None = None, rtol: float = 1e-10) -> dict:
    """The smallest spring stiffness at ``joint`` that makes the equilibrium stable with damping (the
    reduced stiffness positive definite), the same on all its free axes — or, with ``per_axis``, on
    each free axis alone, the others keeping their given springs.  The smallest eigenvalue of
    Γ(k) = Γ0 + k P (P the projector on the joint's columns) is concave and non-decreasing in k and
    tends, as k -> ∞, to the smallest eigenvalue of Γ0 with the joint locked; if that is not positive no
    spring helps.  Otherwise: bracket by doubling, then bisection.

    Stiffness is reported dimensionless (units of ω0²·mass·length²) and, with an orbit, in N·m/rad."""
    mechanisms = mechanisms or mechanisms_of(system)
    mech = mechanisms[joint]
    red = reduced_system(system, rotations, mechanisms)
    cols = red["columns"]
    G0 = red["gamma"]
    own = [c for c, (a, _) in enumerate(cols) if a == joint]
    targets = [[c] for c in own] if per_axis else [own]
    ks, _ = stiffness_scale(system)
    scale = max(float(np.abs(np.linalg.eigvalsh(G0)).max()), np.finfo(float).tiny)
    tol = GAMMA_RTOL * scale
    results = []
    for target in targets:
        base = G0.copy()
        base[target, target] -= red["spring"][target]  # replace, not add to, the given springs there
        P = np.zeros(len(cols))
        P[target] = 1.0

        def smallest(k: float, base=base, P=P) -> float:
            return float(np.linalg.eigvalsh(base + k * np.diag(P))[0])

        keep = [c for c in range(len(cols)) if c not in target]
        locked = float(np.linalg.eigvalsh(base[np.ix_(keep, keep)])[0])
        entry: dict = {"axes": [int(cols[c][1]) for c in target], "locked_min_eigenvalue": locked}
        if smallest(0.0) > tol:
            entry.update(exists=True, stiffness=0.0,
                         reason="already stable with damping without a spring on these axes")
        elif locked <= tol:
            entry.update(exists=False, stiffness=None,
                         reason=("no stiffness suffices: even with the joint locked about these axes the "
                                 f"reduced stiffness has smallest eigenvalue {locked:.6g}"
                                 + (" (the system violates the inertia criterion, 4.3)"
                                    if not bool(inertia_criterion(system, rotations)[0]) else "")))
        else:
            lo, hi = 0.0, scale
            while smallest(hi) <= tol:
                lo, hi = hi, 2.0 * hi
            while hi - lo > rtol * hi:
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if smallest(mid) <= tol else (lo, mid)
            entry.update(exists=True, stiffness=hi, reason=None)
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

