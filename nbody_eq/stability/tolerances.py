"""Every numerical threshold of the stability layer (:mod:`nbody_eq.stability`), each with its meaning;
listed in :mod:`nbody_eq.tolerances`.  All are relative: they compare like quantities (an eigenvalue with
the largest one, a length with the system's length scale, unit vectors).

The documentation quotes this module; change a value here and only here.
"""

from __future__ import annotations

from nbody_eq.tolerances import GIMBAL_LOCK_RTOL, NEAR_TOL

# ------------------------------------------------------------------ verdicts (verdict.py)
GAMMA_RTOL = 1e-8
"""|eigenvalue of γ| below this times max |eigenvalue|: γ may be singular (the screen)."""

MODE_RTOL = 1e-8
"""|μ| (a mode's stiffness, ω0²) below this times max |μ|: a zero mode — γ is singular."""

AXIS_RTOL = 1e-9
"""|Re λ| below this times max |λ|: the root lies on the imaginary axis."""

UNSTABLE_RTOL = 1e-6
"""Re λ above this times max |λ|: off the axis for sure (a growth rate > 0)."""

CRITERION_RTOL = 1e-9
"""Strictness of the inertia criterion I22 > I11 > I33, relative to the largest moment."""

CYCLIC_WEIGHT = 1e-6
"""A spin direction with at least this weight in the cyclic basis counts as removed."""

SCREEN_MARGIN = 2.0
"""The fast path leaves a row to the general one when an eigenvalue of γ lies within this factor of the
GAMMA_RTOL threshold: only there can the two constructions' round-off disagree."""

AXIS_MARGIN = 10.0
"""... or when a root's |Re λ| lies within this factor of UNSTABLE_RTOL·max|λ|."""

# ------------------------------------------------------------------ coordinates (reduction.py)
SPIN_SYMMETRY_RTOL = NEAR_TOL
"""Principal moments within this times the body's largest are equal for a free spin
(:func:`nbody_eq.stability.reduction.free_spins`, through the one grouping
:func:`nbody_eq.model.inertia.eigenspaces`): the tolerance at which the enumeration merges a body's roll
variants into one class, so that a body the classes treat as symmetric is one whose spin the verdict
removes (a box boom 1e-10 off axisymmetric is judged as the cylinder is)."""

SPIN_LINE_RTOL = 1e-9
"""A joint point this close (times the system's length scale) to a line lies on it (a free spin's axis)."""

CYCLIC_RTOL = 1e-9
"""A singular value (of unit spin directions) below this: the joints allow the spin."""

PARALLEL_RTOL = GIMBAL_LOCK_RTOL
"""|f1 × f2| of a universal joint's unit axes below this: gimbal lock."""

CONTAINED_RTOL = 1e-9
"""1 − |projection|² below this: a unit direction lies in a subspace."""

# ------------------------------------------------------------------ the report (analyse.py)
ZERO_ROOT_RTOL = 1e-7
"""|λ| below this times max |λ|: a numerically zero root, not a mode or a growth rate."""

SHAPE_ZERO = 1e-12
"""|Im λ| below this times max(1, |λ|): a real root (one mode per conjugate pair)."""
