"""The one options object of the homotopy solver: every step-control parameter and every threshold of
the tracker, the endgame and the orchestration, each defined once here with its meaning, and passed down
(:func:`~nbody_eq.homotopy.solver.solve_quadric_system` → :func:`~nbody_eq.homotopy.tracker.track_paths`,
:func:`~nbody_eq.homotopy.endgame.classify`, :func:`~nbody_eq.homotopy.endgame.cauchy_loops`).

Every tolerance is relative: the forms are scaled to max |entry| = 1 and the callers' unknowns are O(1)
(unit vectors, points on circles), so no answer depends on the units of the data.  Listed in
:mod:`nbody_eq.tolerances`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

TINY = 1e-300
"""Not a threshold: the floor of a denominator (a norm, a largest singular value) that may be zero."""

STRUCTURE_TOL = 1e-12
"""Round-off level, for the exact algebraic checks made when a system is built (not options of a solve):
a declared sign symmetry maps the scaled forms to ± themselves to this (relative to their largest
entry), and a start value is real ±1 to this."""

RCOND_BOUND_MARGIN = 2.0
"""Not a tolerance of the answer: the compiled endgame decides rcond > rcond_tol from cheap bounds
e <= rcond <= m e (kernel.rcond_bounds) only where they clear the threshold by this factor (their round-off
is cond · eps · m, below 1e-5 relative at rcond_tol); in between it takes the SVD, so the decision is the
SVD's."""


@dataclass(frozen=True)
class SolveOptions:
    """Step control and tolerances of one homotopy solve, every one relative.

    Examples
    --------
    >>> from nbody_eq.homotopy import SolveOptions
    >>> opts = SolveOptions()
    >>> opts.h0, opts.rcond_tol
    (0.05, 1e-09)
    >>> opts.replace(max_restarts=0).max_restarts
    0
    """

    # ------------------------------------------------------------------ tracker: step control
    h0: float = 0.05
    """First step in t."""
    h_max: float = 0.2
    """Largest step in t."""
    h_min: float = 1e-13
    """A step below this ends a path (STALLED inside ``stall_zone`` of t = 1, else FAILED)."""
    newton_tol: float = 1e-6
    """Corrector: a step is accepted when the last Newton update is below this relative to |X|."""
    max_newton: int = 3
    """Corrector iterations per step."""
    contraction: float = 0.5
    """Corrector: each Newton update must shrink by this factor until converged."""
    max_steps: int = 5000
    """Accepted plus refused steps of one tracking run before its still active paths count as FAILED."""
    chart_drift: float = 10.0
    """The affine chart of a path is re-chosen when |X| leaves [1/chart_drift, chart_drift]."""
    kernel: str = "auto"
    """The tracker: ``"numba"`` (the compiled kernel, :mod:`nbody_eq.homotopy.kernel`), ``"numpy"``, or
    ``"auto"``: numba when it imports and the work is at least ``kernel_min_work`` (or the kernel is
    already loaded in this process); the environment variable ``NBODY_EQ_KERNEL`` overrides it."""
    kernel_min_work: int = 30000
    """``kernel="auto"``: paths × m² (m = unknowns + 1, the size of a Newton system) below this are
    tracked by numpy unless the compiled kernel is already loaded: loading it (import numba, the disk
    cache) costs 0.4–0.8 CPU s, more than numpy takes for a planar branch of up to 4 bodies (128 paths,
    m = 9: 10 368); a spatial pair (240 paths, m = 13: 40 560) and a planar branch of 5 bodies (512
    paths, m = 11: 61 952) gain more than that."""

    # ------------------------------------------------------------------ tracker: the endgame zone
    endgame_start: float = 0.1
    """Accepted points with 1 − t below this are recorded in the path's endgame history."""
    history: int = 8
    """Points kept in the endgame history (the last ones)."""
    history_ratio: float = 2.0
    """Only points whose 1 − t fell by this factor since the last kept one are recorded: a geometric
    sequence that the round-off steps of a path dying near a singular end do not overwrite."""
    stall_zone: float = 1e-6
    """A path whose step collapsed within this of t = 1 is STALLED (an endgame candidate), else FAILED."""
    endgame_stop: float = 1e-6
    """A path within this of t = 1 whose step is refused, that is clearly finite (``finite_x0``) and has
    settled (``settled_tol``) is STALLED at once: the endgame's Gauss–Newton at t = 1 takes over."""
    settled_tol: float = 1e-2
    """A path has settled when its last accepted step moved it by less than this relative to |X|."""
    finite_x0: float = 0.1
    """|x_0| / |X| above this: a path that is not (yet) heading to infinity."""

    # ------------------------------------------------------------------ paths to infinity
    inf_tol: float = 1e-8
    """|x_0| / |X| below which a regular endpoint at t = 1 is at infinity."""
    inf_tol_rate: float = 1e-3
    """|x_0| / |X| below this: numerically at infinity (|x| > 1e3; the callers' unknowns are O(1), so no
    real solution lives there).  The tracker stops a path there once x_0 falls as a steady power of
    (1 − t) (below); the endgame counts a stalled end there, and a failed one within ``loop_zone`` of
    t = 1 still receding (endgame.py, rules 2 and 4), as *diverging* — which may include complex
    finite solutions of huge norm in nearly degenerate systems."""
    stop_at_infinity: bool = True
    """Whether the tracker applies the power-law test below and stops such paths as AT_INFINITY."""
    power_min: float = 0.05
    """Power-law test: x_0 ~ C (1 − t)^w with w at least this ..."""
    power_spread: float = 0.02
    """... the slope d log|x_0| / d log(1 − t) steady to this (relative) ..."""
    power_points: int = 4
    """... over this many consecutive recorded points ..."""
    power_span: float = 8.0
    """... spanning this factor in (1 − t)."""
    distinct_log_step: float = 1e-3
    """Endgame: consecutive history points whose log(1 − t) differ by less than this are one point."""

    # ------------------------------------------------------------------ endgame: classification
    rcond_tol: float = 1e-9
    """Reciprocal condition number (rows scaled to unit norm) below which an endpoint is singular."""
    endpoint_newton_tol: float = 1e-10
    """Newton at t = 1 on a path that reached it converged when its last update is below this (relative)."""
    pinv_cut: float = 1e-10
    """Gauss–Newton: singular values at most this times the largest are dropped from the pseudo-inverse."""

    # ------------------------------------------------------------------ endgame: Cauchy loops
    loop_radii: int = 4
    """Cauchy-loop endgame for unclassified paths: at most this many radii (0: off)."""
    loop_zone: float = 1e-3
    """Only paths that got this close to t = 1 are looped (their trouble is the endgame)."""
    loop_min_ratio: float = 2.0
    """Loops only at recorded points with 1 − t at least this times the last one reached."""
    loop_x0_mean: float = 1e-2
    """The Cauchy integral of x_0 at t = 1 below this relative to |x_0| on the loop: x_0(1) = 0."""
    loop_steps: int = 64
    """Steps per turn of a loop when none is refused (2π/64 in arg(1 − t))."""
    loop_max_steps: int = 400
    """Accepted plus refused steps per turn before a loop counts as failed."""
    loop_max_cycle: int = 8
    """Turns tried before a path's cycle number counts as unknown."""
    loop_h_min: float = 1e-9
    """A loop whose step (in turns) falls below this has failed."""
    loop_close: float = 1e-6
    """Relative distance (fixed chart) at which a loop is back at its start."""
    loop_arg_step: float = 1.5
    """Largest |Δ arg x_0| (radians) between recorded points of a loop for its winding count."""
    loop_whole: float = 0.1
    """The winding of x_0 over the c turns is a whole number when within this of one."""

    # ------------------------------------------------------------------ solutions
    refine_tol: float = 1e-10
    """Relative residual every reported solution meets."""
    dedupe_tol: float = 1e-7
    """Relative distance below which two endpoints are the same point."""
    real_tol: float = 1e-8
    """|Im x| <= real_tol |x|: a real solution."""
    near_real_tol: float = 1e-6
    """A singular endpoint with |Im x| <= this |x| also gives its real part as a candidate real point."""
    symmetry_tol: float = 1e-9
    """A parameter homotopy carries the target's sign symmetry when its forms are invariant to this."""

    # ------------------------------------------------------------------ orchestration
    max_restarts: int = 2
    """Whole new runs (new γ / parameter path) when paths stay unaccounted."""
    retrack_rounds: int = 2
    """Rounds of re-tracking failed and jumped paths with tighter steps."""
    retrack_shrink: float = 10.0
    """Re-tracking round k divides h0 and h_max by retrack_shrink**k."""
    retrack_newton_tol: float = 1e-8
    """The corrector's ``newton_tol`` when re-tracking."""
    chunk: int = 512
    """Paths tracked together: small enough for the work arrays to stay in cache."""
    progress_every: float = 10.0
    """Seconds between progress reports of a long tracking run."""

    def replace(self, **changes) -> SolveOptions:
        """A copy with ``changes`` (field names) applied."""
        return dataclasses.replace(self, **changes)
