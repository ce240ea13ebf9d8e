"""Independent forms for tests: body positions by walking the tree (no barycentres, no B's) and the
effective potential U/ω0² from them (nothing of (2.3-1)).  Test oracles, not production code."""

from __future__ import annotations

import numpy as np

from nbody_eq.model import System


def positions_by_tree_walk(system: System, rotations: np.ndarray) -> np.ndarray:
    """CM positions in orbit axes relative to the system CM, computed by walking the joints from body 0
    (no barycentres, no B's): an independent route to Satz 6.  Shape (..., n, 3)."""
    lead = rotations.shape[:-3]
    pos = np.zeros((*lead, system.n, 3), dtype=np.result_type(rotations, float))  # complex-safe
    done, stack = {0}, [0]
    while stack:
        i = stack.pop()
        for a in system.joints_of[i]:
            joint = system.joints[a]
            k = joint.other(i)
            if k in done:
                continue
            joint_point = pos[..., i, :] + rotations[..., i, :, :] @ joint.point_on(i)
            pos[..., k, :] = joint_point - rotations[..., k, :, :] @ joint.point_on(k)
            done.add(k)
            stack.append(k)
    cm = np.einsum("i,...ix->...x", system.masses, pos) / system.total_mass
    return pos - cm[..., None, :]


def effective_potential(system: System, rotations: np.ndarray) -> np.ndarray:
    """U/ω0² = ½ ∫ [(ρ·x2)² − 3 (ρ·x3)²] dm from body positions (docs/physics.md §3), shape (...).

    Uses the tree walk, each body's second moment J = ½ tr(I) E − I, and nothing of (2.3-1)."""
    rho = positions_by_tree_walk(system, rotations)
    second = 0.5 * np.trace(system.inertias, axis1=1, axis2=2)[:, None, None] * np.eye(3) - system.inertias
    J = np.einsum("...ixa,iab,...iyb->...xy", rotations, second, rotations)
    J = J + np.einsum("i,...ix,...iy->...xy", system.masses, rho, rho)
    return 0.5 * (J[..., 1, 1] - 3.0 * J[..., 2, 2])
