"""Linear stability of the equilibria (Wittenburg §4), one idea per module:

- :mod:`~nbody_eq.stability.linearise` — α, β, γ of (4.1-4);
- :mod:`~nbody_eq.stability.reduction` — the joints' free coordinates (§4.5), free spins of symmetric
  bodies, Routh's reduction;
- :mod:`~nbody_eq.stability.verdict` — verdicts (Kelvin–Tait–Chetaev, gyroscopic pencil, inertia
  criterion) of the system as configured;
- :mod:`~nbody_eq.stability.mechanisms` — hinges, universal joints, springs and dampers (§4.5), the
  smallest stabilising spring;
- :mod:`~nbody_eq.stability.forces` — joint reaction forces (2.2-1);
- :mod:`~nbody_eq.stability.analyse` — the detailed report of one equilibrium;
- :mod:`~nbody_eq.stability.as_built` and :mod:`~nbody_eq.stability.as_built_report` — verdicts, joint
  loads and the detailed report of the mechanism as built (issue 20).
"""

from nbody_eq.stability.analyse import analyse
from nbody_eq.stability.forces import joint_forces
from nbody_eq.stability.linearise import linearise
from nbody_eq.stability.mechanisms import (
    FREE_AXES,
    JointCoordinates,
    Mechanism,
    analyse_mechanisms,
    free_coordinates,
    joint_axes,
    judged_coordinates,
    mechanisms_of,
    min_stiffness,
    reduced_system,
)
from nbody_eq.stability.reduction import FreeSpin, ball_joints, free_spins
from nbody_eq.stability.verdict import (
    VERDICTS,
    Classification,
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
    "FREE_AXES", "VERDICTS", "Classification", "FreeSpin", "JointCoordinates", "Mechanism",
    "StabilityVerdict", "Verdict", "analyse", "analyse_mechanisms", "assess", "assess_as_configured",
    "axis_test", "ball_joints", "classify", "free_coordinates", "free_spins", "hamiltonian_matrix",
    "inertia_criterion", "joint_axes", "joint_forces", "judged_coordinates", "linearise", "mechanisms_of",
    "min_stiffness", "pencil_eigenvalues", "reduced_system",
]
