"""Every numerical threshold of the sweep layer (:mod:`nbody_eq.sweep`: continuation of equilibria
along a parameter, :mod:`~nbody_eq.sweep.track`; events, :mod:`~nbody_eq.sweep.events`; parameter grids,
:mod:`~nbody_eq.sweep.parameters`), each with its meaning; listed in :mod:`nbody_eq.tolerances`.

The documentation quotes this module; change a value here and only here.
"""

from __future__ import annotations

# ------------------------------------------------------------------ tracking (track.py)
TRACK_TOL = 1e-11
"""Relative residual of (2.3-1) a tracked equilibrium must reach (the verifier of ``solve`` accepts at
RESIDUAL_TOL = 1e-9, :mod:`nbody_eq.tolerances`)."""

ZERO_RTOL = 1e-8
"""|eigenvalue of γ| below this times the largest: a (structural) zero mode."""

SING_RTOL = 1e-7
"""Every other eigenvalue of γ must exceed this times the largest (else: near a fold)."""

MAX_STEP = 0.35
"""rad: the largest rotation of any body in one accepted step."""

MAX_CORRECTION = 0.15
"""rad: the largest first Newton correction (the predictor lies in the basin)."""

CONTRACTION = 0.5
"""Every Newton correction is at most this times the previous one."""

STEP_TOL = 1e-11
"""rad: a Newton correction this small ends the iteration (then the residual is checked)."""

MATCH_TOL = 1e-6
"""Class invariants closer than this: the same class (two branches have come together)."""

MAX_HALVINGS = 5
"""A failed step is halved at most this many times (32 sub-steps) before the branch is lost."""

CHORD_ITERATIONS = 30
"""Chord (frozen-Jacobian) Newton iterations at most per step."""

NEWTON_ITERATIONS = 10
"""Full Newton iterations at most per step."""

ORTHONORMAL_DRIFT = 1e-13
"""A tracked attitude whose |RᵀR − E| exceeds this is replaced by the nearest rotation (round-off must
not accumulate over a sweep)."""

# ------------------------------------------------------------------ events and grids
BRACKET_SLACK = 1e-9
"""Relative slack when a bracket's width is compared with the sweep's tolerance (a bracket narrowed to
the tolerance by bisection is not "wider" by round-off)."""

FILE_VALUE_RTOL = 1e-12
"""A grid value within this (relative, at least absolute 1e-12 · 1) of the file's value is the file's
value: that sample is the file itself."""
