"""Nondimensionalisation: every solver works on the system expressed in units chosen from its data.

Units (docs/physics.md §3: the equilibrium conditions (2.3-1) are homogeneous in A, and A scales as
mass · length², so the solution set does not depend on them):

- mass unit   = the system's total mass M;
- length unit = the system's :attr:`~nbody_eq.model.system.System.length_scale` (the largest of the
  vectors B_ik and of the bodies' radii of gyration);
- inertia unit = mass unit · length unit².

The dimensionless system has total mass 1 and length scale 1; its A, K, B are O(1) whatever units the
configuration was written in (kg and m, t and km, ...), so every tolerance of the solvers, which are all
relative (:mod:`nbody_eq.tolerances`), means the same on every input.  Attitudes are unit-free: an
equilibrium of the dimensionless system is the same attitude tuple of the original one.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from nbody_eq.model.system import Body, Joint, System
from nbody_eq.model.units import Units, units_of  # noqa: F401 - Units: this module's API before the move


def nondimensionalise(system: System) -> System:
    """The same system in the units of :func:`units_of`: masses / M, inertias / (M L²), joint points / L.

    Names, topology, joint types and axes are kept; joint springs and dampers are scaled with the
    inertia unit (they are torques per radian).

    Parameters
    ----------
    system : System
        Any system.

    Returns
    -------
    System
        The dimensionless system; it remembers its units (``units_from_original``) and is its own
        dimensionless form.
    """

    units = units_of(system)
    bodies = [Body(b.name, b.mass / units.mass, np.asarray(b.inertia, float) / units.inertia, b.normal)
              for b in system.bodies]
    joints = [Joint(j.name, j.bodies, tuple(np.asarray(p, float) / units.length for p in j.points),
                    replace(j.mechanism, stiffness=tuple(k / units.inertia for k in j.stiffness),
                            damping=tuple(c / units.inertia for c in j.damping)), j.built, j.rest)
              for j in system.joints]
    return System(system.name, bodies, joints, system.mean_motion, units_from_original=units)


def idealise(system: System) -> System:
    """The system with geometry that is within the structural tolerances of special made exactly special
    (:mod:`nbody_eq.tolerances`), so that the solvers' structural decisions, the verifier and the
    classes all speak of one and the same system:

    - principal moments within DEGENERACY_TOL of each other are made equal (their mean);
    - a body's joint points within SPAN_TOL of a line or a plane through its CM are projected onto it;
    - such a line within PRINCIPAL_AXIS_TOL of a principal axis is turned onto it; a line within
      DIRECTION_TOL of perpendicular to a principal axis is made perpendicular; a plane whose normal is
      within PRINCIPAL_AXIS_TOL of a principal axis is turned onto it.

    The equilibria of the result verify on the original to ~1e-12, far below RESIDUAL_TOL.

    Parameters
    ----------
    system : System
        A dimensionless system (:func:`nondimensionalise`).

    Returns
    -------
    System
        The idealised system (``idealised`` true), every change larger than round-off
        (IDEALISE_NOTE_FLOOR) listed in its ``idealisation_notes``.
    """
    from nbody_eq.tolerances import (
        DEGENERACY_TOL,
        DIRECTION_TOL,
        IDEALISE_NOTE_FLOOR,
        PRINCIPAL_AXIS_TOL,
        SPAN_TOL,
        TINY,
    )

    floor = IDEALISE_NOTE_FLOOR
    notes: list[str] = []
    length = system.length_scale
    inertias, new_points = [], {}
    for i, body in enumerate(system.bodies):
        inertia = np.asarray(body.inertia, float)
        moments, axes = np.linalg.eigh(inertia)
        top = max(float(np.abs(moments).max()), TINY)
        groups, start = [], 0
        for k in (1, 2, 3):
            if k == 3 or moments[k] - moments[k - 1] > DEGENERACY_TOL * top:
                groups.append(list(range(start, k)))
                start = k
        spread = max(float(moments[g[-1]] - moments[g[0]]) for g in groups) / top
        if spread > floor:
            for g in groups:
                moments[g] = moments[g].mean()
            inertia = axes @ np.diag(moments) @ axes.T
            inertia = 0.5 * (inertia + inertia.T)
            notes.append(f"body {body.name}: principal moments {spread:.2g} (relative) apart made equal "
                         f"(DEGENERACY_TOL = {DEGENERACY_TOL:g})")
        inertias.append(inertia)
        spaces = [axes[:, g] for g in groups]  # eigenspaces of the idealised inertia
        joint_ids = system.joints_of[i]
        P = np.array([system.joints[a].point_on(i) for a in joint_ids], float).reshape(-1, 3)
        if len(P) == 0:
            continue
        _, sv, vt = np.linalg.svd(P)
        sv = np.concatenate([sv, np.zeros(3 - len(sv))])
        rank = int(np.sum(sv > SPAN_TOL * length))
        changed = []
        if 0 < rank < 3 and sv[rank] > floor * length:
            basis = vt[:rank]
            P = (P @ basis.T) @ basis
            shape = "on one line" if rank == 1 else "in one plane"
            changed.append(f"{sv[rank] / length:.2g} from lying {shape}")
        if rank == 0 and np.abs(P).max() > 0:
            changed.append(f"{np.abs(P).max() / length:.2g} from its CM")
            P = np.zeros_like(P)
        if rank == 1:
            d = vt[0]
            for space in spaces:
                inside = space @ (space.T @ d)  # projection onto the eigenspace
                off = float(np.linalg.norm(d - inside))
                if 0 < off <= PRINCIPAL_AXIS_TOL and np.linalg.norm(inside) > 0:
                    if off > floor:
                        changed.append(f"its line {off:.2g} from a principal axis")
                    d = inside / np.linalg.norm(inside)
                    P = np.outer(P @ d, d)
                    break
            else:
                for space in spaces:
                    if space.shape[1] != 1:
                        continue
                    v = space[:, 0]
                    cos = float(d @ v)
                    if 0 < abs(cos) <= DIRECTION_TOL:
                        if abs(cos) > floor:
                            changed.append(f"its line {abs(cos):.2g} from perpendicular to a principal axis")
                        d = d - cos * v
                        d /= np.linalg.norm(d)
                        P = np.outer(P @ d, d)
        elif rank == 2:
            normal = vt[2]
            for space in spaces:
                if space.shape[1] != 1:
                    continue
                v = space[:, 0]
                off = float(np.linalg.norm(np.cross(normal, v)))
                if 0 < off <= PRINCIPAL_AXIS_TOL:
                    if off > floor:
                        changed.append(f"its plane's normal {off:.2g} from a principal axis")
                    P = P - np.outer(P @ v, v)
                    break
        if changed:
            notes.append(f"body {body.name}'s joint points: " + "; ".join(changed) + " (relative); treated "
                         "as exactly special (SPAN_TOL, PRINCIPAL_AXIS_TOL, DIRECTION_TOL)")
        for a, p in zip(joint_ids, P, strict=True):
            new_points[(a, i)] = p
    bodies = [Body(b.name, b.mass, inertias[i], b.normal) for i, b in enumerate(system.bodies)]
    joints = [Joint(j.name, j.bodies, tuple(new_points.get((a, k), np.asarray(p, float))
                                           for k, p in zip(j.bodies, j.points, strict=True)),
                    j.mechanism, j.built, j.rest)
              for a, j in enumerate(system.joints)]
    return System(system.name, bodies, joints, system.mean_motion,
                  units_from_original=system.units_from_original, idealised=True, idealisation_notes=notes)


def canonical_form(system: System) -> System:
    """What every solver works on: the nondimensionalised system (:func:`nondimensionalise`), idealised
    (:func:`idealise`).

    Parameters
    ----------
    system : System
        Any system.

    Returns
    -------
    System
        Its canonical form; its equilibria are the attitude tuples of the original system.
    """
    return idealise(system.dimensionless)


def rescaled(system: System, mass: float = 1.0, length: float = 1.0) -> System:
    """The same system in other units (used by the scale-invariance tests).

    Parameters
    ----------
    system : System
        Any system.
    mass : float
        Every mass is multiplied by this.
    length : float
        Every length is multiplied by this (inertias, springs and dampers by mass · length²).

    Returns
    -------
    System
        The rescaled system; its equilibria are the same attitude tuples.
    """

    inertia = mass * length**2
    bodies = [Body(b.name, b.mass * mass, np.asarray(b.inertia, float) * inertia, b.normal)
              for b in system.bodies]
    joints = [Joint(j.name, j.bodies, tuple(np.asarray(p, float) * length for p in j.points),
                    replace(j.mechanism, stiffness=tuple(k * inertia for k in j.stiffness),
                            damping=tuple(c * inertia for c in j.damping)), j.built, j.rest)
              for j in system.joints]
    return System(system.name, bodies, joints, system.mean_motion)
