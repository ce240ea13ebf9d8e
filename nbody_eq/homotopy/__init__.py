"""Certified, vectorised homotopy continuation for systems of quadrics (the planar and spatial
equilibrium systems): :mod:`tracker` (homotopy and batched predictor–corrector), :mod:`solver`
(endgame, refinement, path accounting), :mod:`certificate`, :mod:`blas`."""

from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.solver import (
    PlanarSolveResult,
    block_system,
    planar_residuals,
    random_planar_system,
    solve_planar_system,
)
from nbody_eq.homotopy.tracker import QuadricHomotopy, TrackResult, track_paths

__all__ = [
    "Certificate", "PlanarSolveResult", "QuadricHomotopy", "TrackResult", "block_system",
    "planar_residuals", "random_planar_system", "solve_planar_system", "track_paths",
]
