"""Linear stability of the equilibria (Wittenburg §4), one idea per module:

- :mod:`~nbody_eq.stability.linearise` — α, β, γ of (4.1-4);
- :mod:`~nbody_eq.stability.verdict` — verdicts (Kelvin–Tait–Chetaev, gyroscopic pencil, inertia criterion);
- :mod:`~nbody_eq.stability.mechanisms` — hinges, universal joints, springs and dampers (§4.5);
- :mod:`~nbody_eq.stability.forces` — joint reaction forces (2.2-1);
- :mod:`~nbody_eq.stability.analyse` — the detailed report of one equilibrium.
"""

from nbody_eq.stability.analyse import analyse
from nbody_eq.stability.forces import joint_forces
from nbody_eq.stability.linearise import linearise
from nbody_eq.stability.mechanisms import (
    FREE_AXES,
    Mechanism,
    analyse_mechanisms,
    free_coordinates,
    joint_axes,
    mechanisms_of,
    min_stiffness,
    reduced_system,
)
from nbody_eq.stability.verdict import (
    VERDICTS,
    StabilityVerdict,
    Verdict,
    assess,
    assess_as_configured,
    axis_test,
    classify,
    hamiltonian_matrix,
    inertia_criterion,
    pencil_eigenvalues,
)

__all__ = [
    "FREE_AXES", "VERDICTS", "Mechanism", "analyse", "analyse_mechanisms", "assess", "axis_test", "classify",
    "free_coordinates", "hamiltonian_matrix", "inertia_criterion", "joint_axes", "joint_forces",
    "linearise", "mechanisms_of", "min_stiffness", "pencil_eigenvalues", "reduced_system",
    "StabilityVerdict", "Verdict", "assess_as_configured",
]
