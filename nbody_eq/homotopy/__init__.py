"""Certified, vectorised homotopy continuation for square systems of quadrics (the planar and the
spatial equilibrium systems share it):

- :mod:`~nbody_eq.homotopy.system`: the targets (forms, sign symmetries) and start systems;
- :mod:`~nbody_eq.homotopy.options`: the one options object, every step-control parameter and
  threshold with its default;
- :mod:`~nbody_eq.homotopy.tracker`: the homotopy and the batched predictor–corrector, nothing else;
- :mod:`~nbody_eq.homotopy.endgame`: what a path's end is (classification, Gauss–Newton at t = 1,
  Cauchy loops);
- :mod:`~nbody_eq.homotopy.orbits`: endpoints up to the sign symmetry (jumps, dedupe, orbits);
- :mod:`~nbody_eq.homotopy.certificate`: the path accounting;
- :mod:`~nbody_eq.homotopy.solver`: the orchestration (runs, re-tracking, restarts, merging);
- :mod:`~nbody_eq.homotopy.threads`: the row-wise work on several threads, with the same answer;
- :mod:`~nbody_eq.homotopy.blas`: single-threaded BLAS while tracking.

The planar adapters (``planar_system``, ``solve_planar_system``, ...) live next to the planar family,
in :mod:`nbody_eq.equilibria.planar_system`; they are re-exported here, on first access (this layer
does not import the equilibria layer).
"""

from importlib import import_module

from nbody_eq.homotopy.certificate import Certificate
from nbody_eq.homotopy.endgame import Endpoint, cauchy_loops, classify, rcond, refine
from nbody_eq.homotopy.options import SolveOptions
from nbody_eq.homotopy.orbits import dedupe, jumped, orbit_pairs, orbits
from nbody_eq.homotopy.solver import ParameterStart, QuadricSolveResult, solve_quadric_system
from nbody_eq.homotopy.system import (
    QuadricSystem,
    SignSymmetry,
    StartSystem,
    product_start,
    total_degree_start,
)
from nbody_eq.homotopy.threads import tracker_threads
from nbody_eq.homotopy.tracker import PathStatus, QuadricHomotopy, TrackResult, solve_batched, track_paths

_PLANAR = ("PlanarSolveResult", "block_system", "planar_residuals", "planar_system", "random_planar_system",
           "solve_planar_system")

__all__ = [
    "Certificate", "Endpoint", "ParameterStart", "PathStatus", "QuadricHomotopy", "QuadricSolveResult",
    "QuadricSystem", "SignSymmetry", "SolveOptions", "StartSystem", "TrackResult", "cauchy_loops",
    "classify", "dedupe", "jumped", "orbit_pairs", "orbits", "product_start", "rcond", "refine",
    "solve_batched", "solve_quadric_system", "total_degree_start", "track_paths", "tracker_threads", *_PLANAR,
]


def __getattr__(name: str):
    """The planar adapters, re-exported from :mod:`nbody_eq.equilibria.planar_system` on first use."""
    if name in _PLANAR:
        value = getattr(import_module("nbody_eq.equilibria.planar_system"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
