"""Certified, vectorised homotopy continuation for square systems of quadrics (the planar and the
spatial equilibrium systems share it): :mod:`system` (forms, sign symmetries, start systems),
:mod:`tracker` (homotopy and batched predictor–corrector), :mod:`solver` (endgame, refinement, path
accounting), :mod:`certificate`, :mod:`blas`."""

from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.solver import (
    Endpoint,
    ParameterStart,
    PlanarSolveResult,
    QuadricSolveResult,
    SolveOptions,
    block_system,
    planar_residuals,
    planar_system,
    random_planar_system,
    solve_planar_system,
    solve_quadric_system,
)
from nbody_eq.homotopy.system import (
    QuadricSystem,
    SignSymmetry,
    StartSystem,
    product_start,
    total_degree_start,
)
from nbody_eq.homotopy.tracker import PathStatus, QuadricHomotopy, TrackResult, track_paths

__all__ = [
    "Certificate", "Endpoint", "ParameterStart", "PathStatus", "PlanarSolveResult", "QuadricHomotopy",
    "QuadricSolveResult", "QuadricSystem", "SignSymmetry", "SolveOptions", "StartSystem", "TrackResult",
    "block_system", "planar_residuals", "planar_system", "product_start", "random_planar_system",
    "solve_planar_system", "solve_quadric_system", "total_degree_start", "track_paths",
]
