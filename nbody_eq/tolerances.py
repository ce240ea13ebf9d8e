"""Every numerical tolerance of the configuration checks and the equilibrium enumeration, in one place.

Every tolerance here is *relative*: it compares like quantities (a residual with the size of the terms
it is made of, a singular value with the largest one, a length with the system's length scale, two
unit vectors), and the solvers apply them to the nondimensionalised system (mass unit = total mass,
length unit = :attr:`System.length_scale`, see :mod:`nbody_eq.model.scaling`).  So none of them, and
no answer, depends on the units the configuration is written in.

Two kinds, kept three orders of magnitude apart:

- *structural* decisions (points on a line, an axis principal, two moments equal, two directions the
  same) are made at round-off level (1e-12): geometry that close to special is treated as special, and
  the tuples computed for the idealised geometry then have residuals ~1e-12;
- the *verifier* accepts a tuple at RESIDUAL_TOL = 1e-9.

A structural tolerance as loose as the verifier's would let near-special input produce quasi-equilibria
(residual ~ the distance from special) that pass verification and are merged with, or counted instead
of, the true ones.

The homotopy layer keeps its own, each with its meaning, in :mod:`nbody_eq.homotopy.options`: the fields
of the one options object ``SolveOptions`` (step control, the tracker's, the endgame's and the solver's
thresholds; the planar enumerator sets its ``rcond_tol`` to SINGULAR_RCOND) and ``STRUCTURE_TOL`` (the
exact checks when a system is built).

One tolerances module per layer, each with every threshold of its layer and its meaning:

- :mod:`nbody_eq.homotopy.options` — the homotopy core (above);
- :mod:`nbody_eq.stability.tolerances` — verdicts, free coordinates and free spins, the report;
- :mod:`nbody_eq.sweep.tolerances` — continuation along a parameter, events, grids;
- :mod:`nbody_eq.shell.constants` — the shell calculator (physics, numerics, output digits).

Limits (counts, memory) are in :mod:`nbody_eq.equilibria.budget`; input ranges in
:mod:`nbody_eq.config`.  A test (``tests/test_house_layout.py``) fails on a bare float literal below
1e-3 anywhere else in the package.

The documentation quotes this module; change a value here and only here.
"""

from __future__ import annotations

# ------------------------------------------------------------------ round-off
EPS = 2.220446049250313e-16
"""Machine epsilon of float64 (the unit of the round-off floors below)."""

TINY = 1e-300
"""Floor of a denominator that is a largest magnitude (a moment, a singular value, a length): an all-zero
set then divides to 0 instead of NaN.  Far below any physical value, so never a decision on data."""

# ------------------------------------------------------------------ inertia and geometry of one body
DEGENERACY_TOL = 1e-12
"""Two principal moments are one repeated moment when they differ by at most this times the largest
moment (:func:`nbody_eq.model.inertia.eigenspaces`)."""

PRINCIPAL_AXIS_TOL = 1e-12
"""A unit vector v is a principal axis of I when |I v − (vᵀ I v) v| <= this · max|I_ab| (decides the
special class and the admissible plane normals).  Round-off level on purpose: geometry 1e-9 off special
has distinct equilibria 1e-9 apart, which the verifier resolves; snapping it to special would merge
them."""

NORMAL_AXIS_TOL = 1e-6
"""Config check: a user's ``normal`` must be a principal axis within this (looser than
PRINCIPAL_AXIS_TOL: it is typed in decimal digits); it is then replaced by that principal axis."""

INERTIA_REL_TOL = 1e-9
"""Config check: an inertia matrix is symmetric, and positive definite, to this relative to its largest
entry; the triangle inequality I1 + I2 >= I3 may fail by this fraction of I3."""

SPAN_TOL = 1e-12
"""A body's joint points (from its CM) span a lower-dimensional set (a line, a plane) when the
singular values dropped are at most this times the system's length scale.  Geometry within this (or
PRINCIPAL_AXIS_TOL) of special is treated as special — the tuples computed for the idealised geometry
then have residuals ~1e-12, far below RESIDUAL_TOL — and the enumeration reports a note naming the
bodies whose points were off by more than round-off (1e3·EPS)."""

DIRECTION_TOL = 1e-12
"""Two unit vectors derived from the input (plane normals, line directions, orbit-axis images of body
axes) are parallel, or perpendicular, when the sine, or cosine, of their angle is at most this.
Directions computed from eigenvectors get in addition what the eigen-decomposition can resolve
(EIGENVECTOR_NOISE / relative gap of the moments)."""

EIGENVECTOR_NOISE = 16 * EPS
"""Round-off of a computed eigenvector: this divided by the relative gap to the nearest other moment."""

LABEL_TOL = 1e-9
"""Cosmetic only: a unit vector within this of a body axis is labelled '+e3' etc."""

SPINNER_TOL = 1e-12
"""A body with all its points at its CM is symmetric about a plane normal (its angle is cyclic) when its
two in-plane moments differ by at most this times its largest inertia entry."""

# ------------------------------------------------------------------ rotations (nbody_eq.model.so3)
SO3_SERIES_CUTOFF = 1e-8
"""Below this rotation angle (radians) the coefficients of Rodrigues' formula, sin θ/θ and
2 sin²(θ/2)/θ², are their two-term Taylor series (exact to round-off there: the next terms are θ⁴/120
and θ⁴/720 < 1e-34)."""

ROTATION_TOL = 1e-9
"""A matrix is a rotation when the entries of RᵀR − I and det R − 1 are at most this (``so3.is_rotation``):
loose enough for rotations that went through many products, far tighter than any attitude that matters.
The same test accepts a rotation read back from a saved document (``--from``; the documents keep 12
significant digits, so a genuine one is off by ~1e-12, and its equilibrium is then re-verified at
RESIDUAL_TOL) and a joint's ``built`` matrix in a config (then made exactly orthonormal)."""

ROTATION_SERIES_CUTOFF = 1e-12
"""Below this rotation angle (radians) ``rotations.exp_rotation`` is E + φ̃ (first order; the error,
θ²/2 < 1e-24, is far below round-off)."""

PERPENDICULAR_TOL = 1e-9
"""Config check: a universal joint's two unit axes as built are perpendicular when |a · C b| is at most
this (:mod:`nbody_eq.config_as_built`)."""

# ------------------------------------------------------------------ the verifier
RESIDUAL_TOL = 1e-9
"""An attitude tuple is an equilibrium when the residual of (2.3-1) is at most this times the size of
the terms it is made of (|Σ A Θ2| + 3 |Σ A Θ3| per body) and the system inertia tensor's off-diagonal
part is at most this times its diagonal (4.3-5)."""


# ------------------------------------------------------------------ spatial family
SPATIAL_RESIDUAL_TOL = 1e-10
"""Stricter than RESIDUAL_TOL: a spatial endpoint (refined by Newton on the 6n quadrics, unknowns unit
vectors, rows scaled to max |coefficient| = 1) is kept only when every equation's residual is at most
this; the reported equilibria then also pass the verifier."""

SPATIAL_REAL_TOL = 1e-8
"""A spatial endpoint is real when |Im x| <= this times |x| (before its real Newton polish)."""

SPATIAL_GEOMETRY_TOL = 1e-7
"""Relative to the length scale: a joint point on an orbit-frame plane or line, when a singular spatial
endpoint is explained by planar structure."""

SPATIAL_STRUCTURE_TOL = 1e-12
"""The spatial parameter family built from a system reproduces its blocks of A (2.1-4) to this (max
entry, A scaled to max 1): both come from the same numbers, so only round-off may differ."""

SPATIAL_START_TOL = 1e-12
"""The shipped start solutions of the spatial family refine (4 Newton steps) to residuals below this, or
the shipped data is refused as damaged."""

SPATIAL_AT_CM_TOL = 1e-9
"""A joint point within this times the length scale of its body's CM is at the CM (it does not fix a
free spin's axis)."""

SPATIAL_PARALLEL_TOL = 1e-12
"""|a × d| of two unit vectors below this: parallel (the rotation taking one to the other is E or a
half-turn)."""

SPATIAL_SPIN_KERNEL_TOL = 1e-6
"""A free spin's generator lies in the kernel of the spatial Jacobian when |J g| is at most this times
|g| (a singular endpoint is then a spin circle, not an unexplained one)."""

SPATIAL_DECOUPLED_TOL = 1e-12
"""A body whose every B_ik is within this times the length scale of zero (all its joint points at its
CM) is decoupled exactly: its attitude enters no other body's equation."""

SPATIAL_DEDUPE_TOL = 1e-7
"""Spatial endpoints closer than this (max coordinate, unit vectors) after the spins are fixed are one."""

SPATIAL_KERNEL_TOL = 1e-7
"""A singular value of the spatial Jacobian at most this times the largest is in its kernel (the free
spins' directions, checked to be exactly the kernel)."""

SPIN_BREAK = 1e-3
"""Relative triaxiality given to a free spinner's augmented inertia for the spatial solve: each circle of
equilibria breaks into isolated points within O(SPIN_BREAK), projected back onto the exact system."""

# ------------------------------------------------------------------ families and classes (enumerate.py)
GEOMETRY_TOL = 1e-7
"""Relative to the system's length scale: a class's CMs "in the plane", "on the line" (family labels)."""

KEY_DECIMALS = 8
"""Class keys (the canonical order of ids) are rounded to this many decimals before they are compared."""

# ------------------------------------------------------------------ interference (interference.py)
INTERFERENCE_RTOL = 1e-9
"""Overlap depth below this times the sum of the two bounding radii: touching, not overlap."""

PARALLEL_EDGES = 1e-9
"""|e_a × e_b| below this (unit edges): parallel, no separating axis from the pair."""

# ------------------------------------------------------------------ idealisation (model/scaling.py)
IDEALISE_NOTE_FLOOR = 1e3 * EPS
"""An idealisation that changes the geometry by less than this (relative) is round-off and gets no note
in ``idealisation_notes``."""

# ------------------------------------------------------------------ outputs (render/)
AXIS_LABEL_TOL = 1e-9
"""Cosmetic only: a column of a rotation within this of ±1 in one entry is labelled by that body axis
(``render.tables``)."""

FIGURE_EXTENT_FLOOR = 1e-9
"""The smallest half-width of a drawn system (a system of points only still gets axes)."""

# ------------------------------------------------------------------ planar: special class (3.3-2..4)
SINE_TOL = 1e-12
"""A computed sine with |s| <= 1 + SINE_TOL is real (clipped to [−1, 1]); one with |s| >= 1 − SINE_TOL
belongs to the subset where that cosine is zero (counted there, not twice)."""

RANK_TOL = 1e-10
"""A linear system of the special class is rank-deficient (its solutions form a continuum) when its
smallest singular value is at most this times the largest (of H_FF and of H)."""

CONSISTENCY_TOL = 1e-9
"""A rank-deficient special-class system H_FF s = r has solutions (a continuum) when the least-squares
residual |H_FF s0 − r| is at most this times |H_FF|·|s0| + |r|."""

NULL_COMPONENT_TOL = 64 * EPS
"""A component of a unit null vector of H_FF at most this is zero (that sine does not move along the
continuum)."""

SINGULAR_RCOND = 1e-9
"""One rule for every planar solver: a solution of the planar polynomial system (rows equilibrated,
see ``planar.equilibrate``) whose affine Jacobian has σ_min/σ_max <= SINGULAR_RCOND is a *singular*
point — a point on a positive-dimensional component or a multiple root — reported as a continuum,
never as an isolated equilibrium.  Passed to the homotopy solver as its ``rcond_tol`` and applied to the
exact special-class solutions."""

# ------------------------------------------------------------------ dynamical equivalence (classes)
MERGE_FLOOR = 64 * EPS
"""Two attitude tuples whose class features (dimensionless: body inertia tensors / largest moment,
joint points in orbit axes / body size) differ by at most this (max norm) are the same equilibrium:
a round-off floor, far below any distance the verifier can resolve."""

MERGE_FACTOR = 10.0
"""Beyond the floor, two tuples are compared after Newton refinement in extended precision
(``equivalence.refine_tuples``) and merged only when their refined features differ by at most this
times the sum of their attitude accuracies (the size of the next Newton correction ‖J⁺ τ‖, plus the
round-off of τ over σ_min(J), plus the rounding to double; radians — features change by at most 2 per
radian)."""

NEAR_TOL = 1e-7
"""Tuples whose features differ by more than the merge bound but at most this are distinct equilibria
close together (near-special geometry); the enumeration reports a note."""

RESOLUTION_TOL = 1e-8
"""A pair within the merge bound whose accuracy is worse than this cannot be resolved (the verifier
is not accurate enough to tell one equilibrium from two): both are kept and a diagnostic makes the
enumeration incomplete, rather than a silent merge."""

SYMMETRY_RANK_TOL = 1e-10
"""In the accuracy estimate, singular values of the torque Jacobian at most this times the largest
belong to exact symmetries (a body spinning about its symmetry axis) and are left out."""

SYMMETRY_POINT_TOL = 1e-12
"""A body's symmetry group (multiplicity of a class): a rotation fixes a joint point when it moves it by
at most this times the system's length scale."""

GIMBAL_LOCK_RTOL = 1e-9
"""A universal joint is in gimbal lock where |f1 × f2| of its two unit axes (the first fixed in the first
body, the second in the second, both in orbit axes) is below this: its free rotations are then not
independent and the joints as built have no verdict there ('undetermined').  ``validate`` warns when
the two axes have the same components in their bodies' axes (locked wherever the bodies are aligned)."""

INTERVAL_RADIUS_MARGIN = 4
"""Interval arithmetic (``nbody_eq.intervals``): every radius computed in a few floating-point
operations is multiplied by (1 + this·u), u = 2⁻⁵³, so that the rounding of the radius itself is
covered (an upward rounding without switching the FPU's rounding mode)."""

LIBM_ULPS = 2
"""Interval arithmetic: numpy's sin, cos, sqrt and arctan are assumed within this many ulp of the exact
value (glibc's are correctly rounded or within 1 ulp); their enclosures are widened by it."""

# ------------------------------------------------------------------ reports for people
OUTPUT_UNDERFLOW = 1e-150
"""A number of smaller magnitude is written 0 in the JSON documents: the left-over of an iteration that
converged quadratically on an exact zero (1e-16, 1e-32, … 1e-256), whose digits depend on the batch's
arithmetic (and so on ``--jobs``), never a quantity of the model (a file's inputs are refused below
1e-30)."""

MATRIX_SHOW_RTOL = 1e-9
"""In the ``stability`` table of the mechanism as built, a matrix entry at most this times the matrix's
largest, a root's part at most this times the largest |λ|, and a joint load at most this times the
system's natural scale (ω0²·M·L² for torques, ω0²·M·L for forces) are printed as 0: round-off of the
linearisation (its Hessian is taken by central differences, accurate to ~1e-10 relative) and of
loads that vanish by symmetry, not a coupling or a load.  The JSON keeps every digit."""

# ------------------------------------------------------------------ the certificate of the mechanism as built
CHART_MARGIN = 0.0625
"""The as-built certificate searches the root quaternions' vector parts v in |v_k| ≤ 1/√2 + this (the
fundamental domain "q_0 the largest component" has |v_k| ≤ 1/√2; widened, so that equilibria on its faces
— turns by 90° or 120°, common — lie strictly inside the box; their copies are identified rigorously)."""

ANGLE_MARGIN = 0.0625
"""An unsprung joint angle is searched over [−π − this, π + this] (radians): a solution at the seam ±π
lies strictly inside; copies 2π apart are identified rigorously."""

KRAWCZYK_MIN_WIDTH = 1e-9
"""Branch and prune (:mod:`nbody_eq.krawczyk`) stops splitting a box whose sides are all below this
fraction of the domain's: such a box, neither excluded nor certified, is left over (a singular zero, a
continuum, or a zero on the domain's boundary) and the enumeration is not complete."""

ROUNDING_SLACK = 1e-12
"""A bound computed in a few floating-point operations outside ``nbody_eq.intervals`` (the reduced
proof's eigenvalue isolation, the springs' angle bounds) is multiplied by (1 ± this): far above the
rounding of those operations (~10⁻¹⁵ relative), far below anything that decides a box."""

REDUCED_MIN_WIDTH = 1e-6
"""The reduced proof of completeness (``as_built_reduced``) leaves over a box of joint angles whose sides
are all below this fraction of the domain's: at an eigenvalue crossing of the frozen system no width
isolates the frames, and a regular zero is certified long before."""

KRAWCZYK_INFLATE_BELOW = 1e-6
"""Left-over boxes of a branch and prune with every side below this (× the domain's) are retried
ε-inflated (Rump): a zero on a face of the splitting is then certified in one box across the face."""

KRAWCZYK_INFLATE_BY = 1e-7
"""The ε of that inflation: each side grows by this × the domain's side on both ends."""

KRAWCZYK_POINT_RADII = (1e-3, 1e-5, 1e-7, 1e-9)
"""The as-built certificate of one computed equilibrium: the Krawczyk test is tried on the boxes of these
half-widths (chart coordinates: the root quaternion's vector part v, radians) around it, widest first;
the widest that passes holds exactly one critical point (its radius is reported)."""

CHART_REGION_MARGIN = 0.1
"""The as-built certificate searches the root quaternions' vector parts v with vᵀv ≤ 3/4 + this (the
fundamental domain "q_0 the largest component" has vᵀv ≤ 3/4; the margin keeps its edges inside, and q_0
≥ √(1/4 − this) there)."""

# ------------------------------------------------------------------ the mechanism as built (search)
AS_BUILT_RESIDUAL_TOL = 1e-9
"""A state of the mechanism as built is an equilibrium when ‖∇V‖ is at most this relative to the
gradient's natural scale (``Mechanism.residual``)."""

AS_BUILT_DEDUPE_TOL = 1e-6
"""Two equilibria of the search closer than this (attitudes and sprung angles, radians) are one."""

AS_BUILT_SPIN_RTOL = 1e-7
"""Principal moments this close (relative) make a body axisymmetric about its hinge: a free spin."""

AS_BUILT_SPIN_AXIS_TOL = 1e-9
"""A free spin also needs every joint point of the body on the hinge line, to this times the system's
length scale."""

AS_BUILT_NEWTON_FD_STEP = 1e-7
"""The search's Newton steps take the Hessian by forward differences of the analytic gradient with this
step (radians); the reported verdicts use central differences (:data:`AS_BUILT_HESSIAN_STEP`)."""

AS_BUILT_HESSIAN_STEP = 1e-5
"""Central-difference step (radians) of the mechanism's Hessian from its analytic gradient."""

AS_BUILT_NEWTON_RIDGE = 1e-14
"""Tikhonov shift of the Newton matrix (in ω0² energy units) so that an exactly singular Hessian (a
symmetric start) still gives a step."""

AS_BUILT_SINGULAR_RTOL = 1e-7
"""An equilibrium of the search is counted singular when its Hessian's smallest |eigenvalue| is at most
this times the largest (a reason the certificate may leave boxes)."""

AS_BUILT_REACH_TOL = 1e-8
"""Attitudes given to the mechanism as built must be reachable through its joints to this (|ΔR|)."""

LOG_SERIES_BELOW = 1e-4
"""Below this rotation angle (radians) the inverse right Jacobian of SO(3) is taken from its series."""

NORMAL_SNAP_TOL = 1e-15
"""A config's ``normal`` already principal to this (componentwise) is kept as typed, not snapped."""

BALL_CHART_MARGIN = 0.0625
"""The as-built certificate searches a ball joint's Cayley vector g (chart k: Cᵀ Q = D_k · Cay(g), D_k the
180° turn about e_k, D_0 = I) in |g_i| ≤ 1 + this: the chart "q_k the largest component" of Cᵀ Q's
quaternion is exactly |g_i| ≤ 1, widened so that equilibria on its faces lie strictly inside; their
copies in the neighbouring charts are identified rigorously."""
