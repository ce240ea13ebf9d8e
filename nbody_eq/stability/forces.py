"""Joint reaction forces at an equilibrium (2.2-1)."""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System
from nbody_eq.stability.linearise import D


def joint_forces(system: System, rotations: np.ndarray) -> dict:
    """Joint reaction forces at an equilibrium (2.2-1), orbit axes, in units of ω0²·mass·length:

    - ``bodies``: N(i) = m_i diag(0, 1, −3) R(i), the resultant joint force on body i;
    - ``joints``: per joint, the force it exerts on the group of bodies beyond it (away from the
      reference body 0): M_G diag(0, 1, −3) R_G with the group's mass and CM."""
    R = np.asarray(rotations, float)
    rho = system.cm_positions(R)
    m = system.masses
    bodies = m[:, None] * (rho @ D)
    joints = []
    for a, joint in enumerate(system.joints):
        i, k = joint.bodies
        near = k if i != 0 and system.via_joint[i, 0] == a else i  # the body nearer to the reference
        far = joint.other(near)
        group = np.flatnonzero(system.via_joint[near] == a)
        mass = float(m[group].sum())
        cm = (m[group, None] * rho[group]).sum(axis=0) / mass
        joints.append({"joint": joint.name, "on": system.bodies[far].name, "from": system.bodies[near].name,
                       "group": [system.bodies[g].name for g in group], "group_mass": mass,
                       "force": (mass * (D @ cm)).tolist()})
    return {"bodies": bodies, "joints": joints}

