"""Spatial equilibria: every isolated equilibrium attitude, planar or fully 3-D, for n <= 3.

The system (docs/physics.md §3 "spatial", from (2.3-1)).  Unknowns per body i: u_i = x2 and
w_i = x3 (orbit normal and local vertical) in body-i axes; x1 = u_i × w_i and R_i = [x1; x2; x3]
(rows) follow.  Per body

    T_i = u_i × (A u)_i − 3 w_i × (A w)_i = 0        (three quadrics, (2.3-1); (A u)_i = Σ_j A_ij u_j)
    |u_i|² = 1,  |w_i|² = 1,  u_i · w_i = 0,

6n quadrics in 6n unknowns, Bézout number 2^(6n).  Variables x = (u_1, w_1, ..., u_n, w_n).

Symmetry: u -> −u (all bodies; the half-turn of the whole system about x3) and w -> −w (about x2)
map solutions to solutions; every equation is even under both except u_i · w_i, which is odd.  The
start system carries the same characters (a product start whose u_i3 w_i3 − κ u_i1 w_i1 pairs with
u_i · w_i, :func:`~nbody_eq.homotopy.system.product_start`), so a quarter of the paths is tracked.

Method (measured, see :mod:`benchmarks.spatial`): a total-degree homotopy is complete by Bézout
accounting, but three quarters of its paths diverge (n = 2: 960 of 4096 endpoints finite; n = 3:
about 1/6 of 262 144).  A *parameter homotopy* tracks only the finite solutions of a generic complex
member of the system's family, computed once per tree shape (by that total-degree homotopy, with its
certificate, and checked by monodromy loops) and shipped as package data.  The family: every tree
of n <= 3 bodies has, after relabelling (the middle body of three second), A_ii = K_i (any
symmetric matrix) and A_ij = p_ij q_jiᵀ with the vectors of (2.1-4) M^½ B_ij, B_ij shared by the
bodies behind one joint (n = 3: A_01 = p qᵀ, A_02 = p sᵀ, A_12 = r sᵀ).  Every system of that
shape is a member, so the parameter homotopy from the generic member reaches every isolated
solution (coefficient-parameter theorem); its certificate accounts for the generic root count.

Nondimensional: A is divided by its largest entry (the forms are then scaled row by row to
max |entry| = 1 by :class:`~nbody_eq.homotopy.system.QuadricSystem`), the unknowns are unit vectors,
every tolerance is relative: the answer does not change when masses or lengths are rescaled.

Free spins (docs/physics.md §4): a body that can spin freely (axisymmetric with its points on the axis, a
sphere with its points on one line) turns every equilibrium into a circle of attitudes, singular
for the spatial system.  The spin is taken out of the solve: the body's K_i is made triaxial by a
relative SPIN_BREAK (a member of the same family), each nondegenerate circle then breaks into
isolated regular solutions within O(SPIN_BREAK) of it (the critical points of the perturbation on
the circle), and every real one is projected back onto the exact system by Gauss–Newton, its spin
fixed canonically (one equilibrium per class; the class's multiplicity is "continuous").  The
circle is checked nondegenerate there (the Jacobian's kernel is exactly the spins), otherwise the
family is incomplete.  A body attached at its CM (every joint point there) is decoupled exactly and
taken out of the system: its principal attitudes (3.1) combine with every equilibrium of the others.

Singular endpoints, explained:
  * planar structure: the planar and collinear solutions of such systems are singular (or lie on
    positive-dimensional sets) for the spatial system; an endpoint whose bodies' points all lie in
    an orbit-frame plane or on one line is left to the exact planar / collinear enumerators.
  Any other singular endpoint leaves the family incomplete.

Paths to infinity: a member with structure (joint points on principal axes) has fewer finite roots
than the generic one; e.g. for configs/chain-3.yaml 512 of the 38,912 paths go to infinity, the end
bodies' u_i, w_i growing along the isotropic cone (u·u = w·w = u·w = 0, |u| = √3 |w|) while the middle
body's stay finite, x_0 ~ (1 − t)^2.  Their Jacobian degenerates as x_0 -> 0, so the step size dies in
round-off near t = 1; the solver's Cauchy-loop endgame (cycle number and winding of x_0 around t = 1,
:mod:`nbody_eq.homotopy.endgame`) counts them as diverging.

Badly scaled targets (a small body among large ones) can defeat the straight parameter path (path
jumping near t = 1); with ``method="auto"`` a parameter solve that is not clean is redone by the
total-degree homotopy for n = 2 (seconds); for n = 3 the result says it is incomplete.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass
from functools import cache
from importlib import resources

import numpy as np

from nbody_eq.equilibria import FamilyResult
from nbody_eq.equilibria.equivalence import symmetry_order
from nbody_eq.equilibria.residual import relative_residual
from nbody_eq.homotopy import (
    ParameterStart,
    QuadricSolveResult,
    QuadricSystem,
    SignSymmetry,
    SolveOptions,
    StartSystem,
    kernel,
    product_start,
    solve_quadric_system,
)
from nbody_eq.homotopy.alpha import PointCertificates, proof_of
from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces
from nbody_eq.tolerances import (
    SPATIAL_AT_CM_TOL,
    SPATIAL_DECOUPLED_TOL,
    SPATIAL_DEDUPE_TOL,
    SPATIAL_PARALLEL_TOL,
    SPATIAL_SPIN_KERNEL_TOL,
    SPATIAL_START_TOL,
    SPATIAL_STRUCTURE_TOL,
    SPIN_BREAK,
    TINY,
)
from nbody_eq.tolerances import SPATIAL_GEOMETRY_TOL as GEOMETRY_TOL
from nbody_eq.tolerances import SPATIAL_KERNEL_TOL as KERNEL_TOL
from nbody_eq.tolerances import SPATIAL_REAL_TOL as REAL_TOL
from nbody_eq.tolerances import SPATIAL_RESIDUAL_TOL as RESIDUAL_TOL

__all__ = [
    "MAX_SPATIAL_BODIES",
    "SpatialFamily",
    "attached_at_centre",
    "attitudes",
    "explain_singular",
    "family_of",
    "geometric_structure",
    "spatial_equilibria",
    "spatial_forms",
    "spatial_start",
    "spatial_symmetry",
    "spatial_system",
    "spatial_tuple_bound",
    "spin_axes",
    "unknowns",
]

MAX_SPATIAL_BODIES = 3  # 2^(6n) paths: n = 4 would be 1.7e7 for a total-degree start
START_KAPPA = 1.0  # κ of the product start's odd equations (any nonzero value gives regular starts)
FALLBACK_MAX_BODIES = 2  # "auto": a parameter solve that is not clean is redone by total degree up to this n

_EPS = np.zeros((3, 3, 3))
_EPS[0, 1, 2] = _EPS[1, 2, 0] = _EPS[2, 0, 1] = 1.0
_EPS[0, 2, 1] = _EPS[2, 1, 0] = _EPS[1, 0, 2] = -1.0


# ----------------------------------------------------------------------------------------- system
def _u(i: int) -> np.ndarray:
    """Positions of u_i in X = (x0, x)."""
    return 1 + 6 * i + np.arange(3)


def _w(i: int) -> np.ndarray:
    return 4 + 6 * i + np.arange(3)


def torque_forms(A_blocks: np.ndarray) -> np.ndarray:
    """The forms of T_i (rows 6i..6i+2), linear in A (real or complex):
    [u_i × A_ij u_j]_a = Σ ε_abc u_i,b (A_ij)_cd u_j,d, and −3 times the same in w.

    Parameters
    ----------
    A_blocks : numpy.ndarray
        A (n, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (6n, 6n + 1, 6n + 1), the constraint rows zero.
    """
    n = A_blocks.shape[0]
    m = 6 * n + 1
    Q = np.zeros((6 * n, m, m), dtype=np.result_type(A_blocks, float))
    for i in range(n):
        for j in range(n):
            M = np.einsum("abc,cd->abd", _EPS, A_blocks[i, j])
            for a in range(3):
                Q[6 * i + a][np.ix_(_u(i), _u(j))] += M[a]
                Q[6 * i + a][np.ix_(_w(i), _w(j))] -= 3.0 * M[a]
    return Q


def constraint_forms(n: int) -> np.ndarray:
    """|u_i|² − 1, |w_i|² − 1, u_i · w_i in rows 6i+3..6i+5 (the others zero).

    Parameters
    ----------
    n : int
        Number of bodies.

    Returns
    -------
    numpy.ndarray
        (6n, 6n + 1, 6n + 1).
    """
    m = 6 * n + 1
    Q = np.zeros((6 * n, m, m))
    for i in range(n):
        Q[6 * i + 3][_u(i), _u(i)] = 1.0
        Q[6 * i + 4][_w(i), _w(i)] = 1.0
        Q[6 * i + 3][0, 0] = Q[6 * i + 4][0, 0] = -1.0
        Q[6 * i + 5][_u(i), _w(i)] = Q[6 * i + 5][_w(i), _u(i)] = 0.5
    return Q


def spatial_forms(A_blocks: np.ndarray) -> np.ndarray:
    """All 6n forms of the spatial system.

    Parameters
    ----------
    A_blocks : numpy.ndarray
        A (n, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (6n, 6n + 1, 6n + 1): :func:`torque_forms` plus :func:`constraint_forms`.
    """
    return torque_forms(A_blocks) + constraint_forms(A_blocks.shape[0])


@cache
def spatial_symmetry(n: int) -> SignSymmetry:
    """u -> −u and w -> −w (all bodies at once); u_i · w_i is odd under both, the rest even.

    Parameters
    ----------
    n : int
        Number of bodies.

    Returns
    -------
    SignSymmetry
        The group of order 4.
    """
    su = np.tile(np.r_[-np.ones(3), np.ones(3)], n)
    chars = np.tile(np.r_[np.ones(5), -1.0], n)
    return SignSymmetry(np.array([su, -su]), np.array([chars, chars]))


@cache
def spatial_start(n: int) -> StartSystem:
    """The equivariant product start, per body (variables u1 u2 u3 w1 w2 w3 = 6i + 0..5):
    u1² = u2² = w1² = w2² = x0² (equations 6i..6i+3), u3² = w3² (6i+4), u3 w3 = κ u1 w1 (6i+5).

    Parameters
    ----------
    n : int
        Number of bodies.

    Returns
    -------
    StartSystem
        2^(6n) regular start solutions.
    """
    squares, pairs = [], []
    for i in range(n):
        b = 6 * i
        squares += [(b, b), (b + 1, b + 1), (b + 2, b + 3), (b + 3, b + 4)]
        pairs.append((b + 4, b + 5, b + 2, b + 5, b, b + 3))
    return product_start(6 * n, squares, pairs, kappa=START_KAPPA)


def spatial_system(A_blocks: np.ndarray) -> QuadricSystem:
    """The spatial system, made dimensionless (A / max |A|), with its symmetry.

    Parameters
    ----------
    A_blocks : numpy.ndarray
        A (n, n, 3, 3).

    Returns
    -------
    QuadricSystem
        The 6n quadrics.
    """
    A = np.asarray(A_blocks)
    return QuadricSystem.from_forms(spatial_forms(A / np.max(np.abs(A))), spatial_symmetry(A.shape[0]))


def attitudes(x: np.ndarray) -> np.ndarray:
    """Attitudes from solutions of the spatial system: rows x1 = u × w, x2 = u, x3 = w (body axes).

    Parameters
    ----------
    x : numpy.ndarray
        Solutions (k, 6n).

    Returns
    -------
    numpy.ndarray
        R (k, n, 3, 3).
    """
    x = np.asarray(x).reshape(len(x), -1, 6)
    u, w = x[..., :3], x[..., 3:]
    return np.stack([np.cross(u, w), u, w], axis=-2)


def unknowns(rotations: np.ndarray) -> np.ndarray:
    """The unknowns of the spatial system from attitudes: the inverse of :func:`attitudes`.

    Parameters
    ----------
    rotations : numpy.ndarray
        R (k, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        x (k, 6n).
    """
    R = np.asarray(rotations)
    return np.concatenate([R[..., 1, :], R[..., 2, :]], axis=-1).reshape(len(R), -1)


# ----------------------------------------------------------------------------------------- families
@dataclass(frozen=True)
class SpatialFamily:
    """A point of the parameter family of one tree shape (module docstring): the diagonal blocks K
    (n, 3, 3) and the joint vectors V (nv, 3); A_ij = V[left] V[right]ᵀ per :attr:`pairs`."""

    K: np.ndarray
    V: np.ndarray

    @property
    def n(self) -> int:
        return self.K.shape[0]

    @staticmethod
    def pairs(n: int) -> dict[tuple[int, int], tuple[int, int]]:
        """Where each pair's joint vectors sit in V.

        Parameters
        ----------
        n : int
            Number of bodies.

        Returns
        -------
        dict
            (i, j) -> (index of p_ij, index of q_ji) in V, i < j.
        """
        if n == 2:
            return {(0, 1): (0, 1)}
        if n == 3:  # chain 0 - 1 - 2: p = B_01 = B_02, q = B_10, r = B_12, s = B_21 = B_20
            return {(0, 1): (0, 1), (0, 2): (0, 3), (1, 2): (2, 3)}
        raise ValueError(f"no spatial parameter family for n = {n}")

    @staticmethod
    def owners(n: int) -> np.ndarray:
        """The body each vector of V belongs to (p_ij is body i's: B_ij, from its barycentre).

        Parameters
        ----------
        n : int
            Number of bodies.

        Returns
        -------
        numpy.ndarray
            Body indices (nv,).
        """
        return np.array([0, 1]) if n == 2 else np.array([0, 1, 1, 2])

    def sizes(self) -> tuple[np.ndarray, np.ndarray]:
        """The sizes the homotopy's detours scale.

        Returns
        -------
        tuple of numpy.ndarray
            max |entry| of every K_i (n,) and of every joint vector (nv,).
        """
        return np.abs(self.K).max(axis=(1, 2)), np.abs(self.V).max(axis=1)

    def scaled(self, alpha: np.ndarray, beta: np.ndarray) -> SpatialFamily:
        """K_i times α_i, vector v times β_v: A_ij = p qᵀ -> β_p β_q p qᵀ.

        Parameters
        ----------
        alpha : numpy.ndarray
            (n,) factors of the K_i.
        beta : numpy.ndarray
            (nv,) factors of the joint vectors.

        Returns
        -------
        SpatialFamily
            The scaled member.
        """
        return SpatialFamily(self.K * alpha[:, None, None], self.V * beta[:, None])

    def A_blocks(self) -> np.ndarray:
        """The member's A (2.1-4): A_ii = K_i, A_ij = p_ij q_jiᵀ, A_ji = A_ijᵀ.

        Returns
        -------
        numpy.ndarray
            (n, n, 3, 3), real or complex.
        """
        n = self.n
        A = np.zeros((n, n, 3, 3), dtype=np.result_type(self.K, self.V))
        A[np.arange(n), np.arange(n)] = self.K
        for (i, j), (a, b) in self.pairs(n).items():
            A[i, j] = np.outer(self.V[a], self.V[b])
            A[j, i] = A[i, j].T
        return A

    def along(self, other: SpatialFamily, t: float, bend: SpatialFamily | None = None) -> SpatialFamily:
        """The member (1 − t) self + t other (+ t (1 − t) bend).

        Parameters
        ----------
        other : SpatialFamily
            The member at t = 1.
        t : float
            The path parameter.
        bend : SpatialFamily, optional
            A detour (zero at both ends).

        Returns
        -------
        SpatialFamily
            The member at t.
        """
        K = (1 - t) * self.K + t * other.K
        V = (1 - t) * self.V + t * other.V
        if bend is not None:
            K = K + t * (1 - t) * bend.K
            V = V + t * (1 - t) * bend.V
        return SpatialFamily(K, V)

    @classmethod
    def random(cls, n: int, rng: np.random.Generator) -> SpatialFamily:
        """A generic complex member.

        Parameters
        ----------
        n : int
            Number of bodies.
        rng : numpy.random.Generator
            The generator.

        Returns
        -------
        SpatialFamily
            The member.
        """
        nv = 2 if n == 2 else 4
        G = rng.standard_normal((n, 3, 3)) + 1j * rng.standard_normal((n, 3, 3))
        V = rng.standard_normal((nv, 3)) + 1j * rng.standard_normal((nv, 3))
        return cls(0.5 * (G + G.transpose(0, 2, 1)), V)


def family_of(system: System, bodies: list[int] | None = None) -> tuple[np.ndarray, SpatialFamily]:
    """The system's point of its spatial family, dimensionless (A / max |A|).  A_ij = M B_ij B_jiᵀ (2.1-4);
    the A of any two bodies of a tree has this form too.

    Parameters
    ----------
    system : System
        The system.
    bodies : list of int, optional
        A subset of the bodies (default: all).

    Returns
    -------
    tuple
        ``order`` (the bodies in the family's order: the middle body of three second) and the member.
    """
    bodies = list(range(system.n)) if bodies is None else list(bodies)
    n = len(bodies)
    if n == 2:
        order = np.array(bodies)
    elif n == 3 and system.n == 3:
        degree = np.array([len(j) for j in system.joints_of])
        mid = int(np.argmax(degree))
        ends = [k for k in range(3) if k != mid]
        order = np.array([ends[0], mid, ends[1]])
    else:
        raise ValueError(f"no spatial parameter family for {n} of {system.n} bodies")
    B = system.B[np.ix_(order, order)] * np.sqrt(system.total_mass)
    if n == 2:
        V = np.array([B[0, 1], B[1, 0]])
    else:
        V = np.array([B[0, 1], B[1, 0], B[1, 2], B[2, 1]])
    K = system.augmented_inertia[order]
    scale = float(np.max(np.abs(system.A_blocks[np.ix_(order, order)])))
    fam = SpatialFamily(K / scale, V / np.sqrt(scale))
    A = system.A_blocks[np.ix_(order, order)] / scale
    if np.max(np.abs(fam.A_blocks() - A)) > SPATIAL_STRUCTURE_TOL:  # the family's structure is (2.1-4)'s
        raise AssertionError("the system is not a member of its spatial parameter family")
    return order, fam


def family_forms_along(start: SpatialFamily, target: SpatialFamily,
                       bend: SpatialFamily | None = None) -> np.ndarray:
    """The forms of H(X, t) = Σ_j t^j C_j along start -> target: the forms are linear in A, A is quadratic in
    the parameters, which are linear (quadratic when bent) in t; the coefficients are found by
    interpolation at J points (exact for polynomials of degree < J).

    Parameters
    ----------
    start, target : SpatialFamily
        The members at t = 0 and t = 1.
    bend : SpatialFamily, optional
        A detour of the path.

    Returns
    -------
    numpy.ndarray
        (J, 6n, m, m).
    """
    J = 5 if bend is not None else 3
    ts = 0.5 - 0.5 * np.cos(np.pi * (np.arange(J) + 0.5) / J)  # Chebyshev points in (0, 1)
    samples = np.stack([torque_forms(start.along(target, t, bend).A_blocks()) for t in ts])
    V = np.vander(ts, J, increasing=True)
    coef = np.linalg.solve(V, samples.reshape(J, -1)).reshape(samples.shape)
    coef[0] = coef[0] + constraint_forms(start.n)
    return coef


# ----------------------------------------------------------------------------------------- start data
@dataclass(frozen=True, eq=False)
class StartData:
    """Finite solutions of a generic complex member of one tree shape's family (package data)."""

    family: SpatialFamily
    solutions: np.ndarray  # (N / 4, 6n) complex: one per orbit of the symmetry
    count: int  # N, the generic root count
    provenance: str


def start_data_path(n: int):
    """Where the shipped start solutions for n bodies are.

    Parameters
    ----------
    n : int
        Number of bodies.

    Returns
    -------
    importlib.resources.abc.Traversable
        ``nbody_eq/homotopy/data/spatial_n{n}.npz``.
    """
    return resources.files("nbody_eq.homotopy") / "data" / f"spatial_n{n}.npz"


@cache
def start_data(n: int) -> StartData | None:
    """The shipped start solutions for n bodies, refined by Newton on their own system (stored in single
    precision).

    Parameters
    ----------
    n : int
        Number of bodies.

    Returns
    -------
    StartData or None
        The start member and its solutions, or None if there are none for this n.

    Raises
    ------
    RuntimeError
        When the shipped solutions do not refine (damaged data).
    """
    path = start_data_path(n)
    if not path.is_file():
        return None
    with path.open("rb") as fh, np.load(fh) as z:
        fam = SpatialFamily(z["K"], z["V"])
        x = z["solutions"].astype(complex)
        count, provenance = int(z["count"]), str(z["provenance"])
    system = QuadricSystem.from_forms(spatial_forms(fam.A_blocks()), spatial_symmetry(n))
    from nbody_eq.homotopy import refine

    x, _, _ = refine(system, x, iters=4, conditioning=False)
    if not np.all(system.residuals(x).max(axis=1) < SPATIAL_START_TOL):
        raise RuntimeError(f"the shipped spatial start solutions for n = {n} do not refine")
    return StartData(fam, x, count, provenance)


def parameter_start(data: StartData, target: SpatialFamily) -> ParameterStart:
    """The parameter homotopy from the start member to ``target``; restarts bend the path through a random
    complex detour of the target's body sizes.

    Parameters
    ----------
    data : StartData
        The shipped start (:func:`start_data`).
    target : SpatialFamily
        The system's member.

    Returns
    -------
    ParameterStart
        What the solver tracks.
    """
    def path(rng: np.random.Generator | None) -> np.ndarray:
        bend = None
        if rng is not None:
            k, v = target.sizes()
            bend = SpatialFamily.random(target.n, rng).scaled(k, v)
        return family_forms_along(data.family, target, bend)

    X = np.hstack([np.ones((len(data.solutions), 1)), data.solutions])
    return ParameterStart(X, data.count, path, representatives=True, provenance=data.provenance)


# ----------------------------------------------------------------------------------------- free spins
def spin_axes(system: System, i: int) -> np.ndarray:
    """Body axes about which body i turns freely (docs/physics.md §4): one for an axisymmetric body with its
    points on the axis (or a sphere with its points on one line), three for a sphere with every point at
    its centre, none otherwise.

    Parameters
    ----------
    system : System
        The system.
    i : int
        The body.

    Returns
    -------
    numpy.ndarray
        (k, 3), k = 0, 1 or 3.
    """
    body = system.bodies[i]
    if symmetry_order(body.inertia, system.points_of[i], system.length_scale) is not None:
        return np.zeros((0, 3))
    spaces = eigenspaces(body.inertia)
    pts = system.points_of[i][1:]
    off = pts[np.linalg.norm(pts, axis=1) > SPATIAL_AT_CM_TOL * system.length_scale] if len(pts) else pts
    if len(spaces) == 1 and len(off) == 0:
        return np.eye(3)
    if len(off):
        axis = off[0] / np.linalg.norm(off[0])
    else:
        axis = next(s for s in spaces if s.shape[1] == 1)[:, 0]
    return axis[None, :]


def spin_generators(axes: list[np.ndarray], x: np.ndarray) -> np.ndarray:
    """Tangent vectors of the free spins: δu_i = a × u_i, δw_i = a × w_i for every free axis a of every
    body i.

    Parameters
    ----------
    axes : list of numpy.ndarray
        Per body, its free axes (:func:`spin_axes`).
    x : numpy.ndarray
        Points (N, 6n).

    Returns
    -------
    numpy.ndarray
        (N, g, 6n).
    """
    N = len(x)
    xs = x.reshape(N, -1, 6)
    gens = []
    for i, ax in enumerate(axes):
        for a in ax:
            g = np.zeros_like(xs)
            g[:, i, :3] = np.cross(a, xs[:, i, :3])
            g[:, i, 3:] = np.cross(a, xs[:, i, 3:])
            gens.append(g.reshape(N, -1))
    return np.stack(gens, axis=1) if gens else np.zeros((N, 0, x.shape[1]), dtype=x.dtype)


def _fix_spins(axes: list[np.ndarray], x: np.ndarray) -> np.ndarray | None:
    """A real point of the spin orbit of the (complex) point x (6n,), or None when the orbit has none:
    every spin-invariant — the other bodies' u, w; a spinner's axis in orbit axes
    d = (a·(u×w), a·u, a·w) — must be real; the spinner then gets the rotation taking a to d."""
    xs = x.reshape(-1, 6).copy()
    out = np.zeros(xs.shape)
    for i, ax in enumerate(axes):
        u, w = xs[i, :3], xs[i, 3:]
        if len(ax) == 0:
            if np.linalg.norm(xs[i].imag) > REAL_TOL * np.linalg.norm(xs[i]):
                return None
            out[i] = xs[i].real
        elif len(ax) == 3:  # any attitude: the identity
            out[i] = [0, 1, 0, 0, 0, 1]
        else:
            a = ax[0]
            d = np.array([a @ np.cross(u, w), a @ u, a @ w])
            if np.linalg.norm(d.imag) > REAL_TOL * max(np.linalg.norm(d), TINY):
                return None
            d = d.real / np.linalg.norm(d.real)
            R = _rotation_taking(a, d)  # body -> orbit, R a = d
            out[i] = np.r_[R[1], R[2]]
    return out.reshape(-1)


def _rotation_taking(a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """The rotation about a × d taking the unit vector a to the unit vector d."""
    v, c = np.cross(a, d), float(a @ d)
    if np.linalg.norm(v) < SPATIAL_PARALLEL_TOL:
        if c > 0:
            return np.eye(3)
        p = np.eye(3)[int(np.argmin(np.abs(a)))]
        p = p - (p @ a) * a
        p /= np.linalg.norm(p)
        return 2.0 * np.outer(p, p) - np.eye(3)  # half-turn about a line perpendicular to a
    V = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + V + V @ V / (1.0 + c)


# ----------------------------------------------------------------------------------------- explaining
def point_positions(system: System, rotations: np.ndarray) -> np.ndarray:
    """Every CM and joint point relative to the system CM in orbit axes — algebraic in the attitudes, so
    complex attitudes of complex endpoints work too (Satz 6).

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitudes (k, n, 3, 3), possibly complex.

    Returns
    -------
    numpy.ndarray
        (k, p, 3).
    """
    R = np.asarray(rotations)
    cms = np.einsum("mkxy,kiy->mix", R, system.B)
    pts = [cms]
    for i in range(system.n):
        local = system.points_of[i][1:]
        if len(local):
            pts.append(cms[:, i, None, :] + np.einsum("mxa,pa->mpx", R[:, i], local))
    return np.concatenate(pts, axis=1) / system.length_scale


def geometric_structure(system: System, rotations: np.ndarray) -> list[str | None]:
    """Which planar or collinear structure each (possibly complex) attitude tuple has.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitudes (k, n, 3, 3).

    Returns
    -------
    list of str or None
        "planar-x1x2" / "planar-x1x3" / "planar-x2x3" when every point lies in that orbit plane,
        "collinear" when all lie on one line through the CM, else None.
    """
    P = point_positions(system, rotations)
    out: list[str | None] = []
    names = ("planar-x2x3", "planar-x1x3", "planar-x1x2")  # by normal x1, x2, x3
    for Pk in P:
        extent = np.abs(Pk).max(axis=0)
        sv = np.linalg.svd(Pk, compute_uv=False)
        if sv[0] > 0 and sv[1] <= GEOMETRY_TOL * sv[0]:
            out.append("collinear")
        elif extent.min() <= GEOMETRY_TOL:
            out.append(names[int(np.argmin(extent))])
        else:
            out.append(None)
    return out


@dataclass(frozen=True)
class SingularEnd:
    """What a singular endpoint is: ``kind`` "spin" (the kernel is the free spins), "planar-…" or
    "collinear" (left to the exact enumerators), or "unexplained"."""

    kind: str
    kernel: int  # dimension of the Jacobian's kernel
    point: np.ndarray  # (6n,) complex, refined


def explain_singular(system: System, qs: QuadricSystem, order: np.ndarray, axes: list[np.ndarray],
                     x: np.ndarray) -> list[SingularEnd]:
    """Classify singular endpoints: free spins, planar structure (left to the exact enumerators), or
    unexplained.

    Parameters
    ----------
    system : System
        The system.
    qs : QuadricSystem
        The system solved.
    order : numpy.ndarray
        The family order of the bodies.
    axes : list of numpy.ndarray
        Per body (family order), its free axes.
    x : numpy.ndarray
        Singular endpoints (k, 6n).

    Returns
    -------
    list of SingularEnd
        One per endpoint.
    """
    if len(x) == 0:
        return []
    _, J = qs.affine(x)
    rows = np.linalg.norm(J, axis=2, keepdims=True)
    J = J / np.where(rows > 0, rows, 1.0)
    sv = np.linalg.svd(J, compute_uv=False)
    kernel = np.sum(sv <= KERNEL_TOL * sv[:, :1], axis=1)
    G = spin_generators(axes, x)
    nspin = G.shape[1]
    if nspin:
        JG = np.einsum("kab,kgb->kga", J, G)
        bound = SPATIAL_SPIN_KERNEL_TOL * np.linalg.norm(G, axis=2)
        spins_in_kernel = np.all(np.linalg.norm(JG, axis=2) <= bound, axis=1)
    else:
        spins_in_kernel = np.ones(len(x), dtype=bool)
    full = np.tile(np.eye(3, dtype=complex), (len(x), system.n, 1, 1))  # decoupled bodies: any attitude
    full[:, order] = attitudes(x)
    shapes = geometric_structure(system, full)
    out = []
    for k in range(len(x)):
        if nspin and spins_in_kernel[k] and kernel[k] == nspin:
            kind = "spin"
        elif shapes[k] is not None:
            kind = shapes[k]
        else:
            kind = "unexplained"
        out.append(SingularEnd(kind, int(kernel[k]), x[k]))
    return out


# ----------------------------------------------------------------------------------------- driver
METHODS = ("auto", "parameter", "total-degree")


def attached_at_centre(system: System, i: int) -> bool:
    """Every joint point of body i is at its CM: then B_ik = 0, A_ik = 0 (k != i) and K_i = I_i — the
    body's attitude enters no other body's equation, nor theirs its own: it is decoupled exactly.

    Parameters
    ----------
    system : System
        The system.
    i : int
        The body.

    Returns
    -------
    bool
        Whether it is.
    """
    return bool(np.all(np.linalg.norm(system.B[i], axis=1) <= SPATIAL_DECOUPLED_TOL * system.length_scale))


def spatial_tuple_bound(system: System) -> int:
    """The most attitude tuples :func:`spatial_equilibria` can return for ``system``, known before any path
    is tracked: the coupled bodies' generic root count (no member of the family has more isolated finite
    solutions; 2^(6k) for k coupled bodies without start data, 24 for one) times 24 principal attitudes
    per body attached at its CM.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    int
        The bound; 0 when the family is not searched (n = 1 or n > 3).
    """
    n = system.n
    if n == 1 or n > MAX_SPATIAL_BODIES:
        return 0
    loose = sum(attached_at_centre(system, i) for i in range(n))
    live = n - loose
    if live >= 2:
        coupled = generic_root_count(live) or 2 ** (6 * live)
    else:
        coupled = 24 if live else 1
    return int(coupled * 24 ** loose)


@cache
def generic_root_count(n: int) -> int | None:
    """N of the shipped start data for n bodies (read without loading the solutions).

    Parameters
    ----------
    n : int
        Number of bodies.

    Returns
    -------
    int or None
        The count, or None without start data.
    """
    path = start_data_path(n)
    if not path.is_file():
        return None
    with path.open("rb") as fh, np.load(fh) as z:
        return int(z["count"])


def spatial_equilibria(system: System, *, seed: int = 0, method: str = "auto",
                       progress: Callable[[str], None] | None = None,
                       options: SolveOptions | None = None) -> FamilyResult:
    """Every isolated equilibrium of the full problem (planar ones included), for n <= 3.

    Bodies attached at their CM are decoupled (:func:`attached_at_centre`): their equilibria are their
    principal attitudes (3.1), combined with every equilibrium of the others.

    Parameters
    ----------
    system : System
        The system.
    seed : int
        Seed of the homotopy solver.
    method : str
        "parameter" (from the shipped generic member of the tree shape's family), "total-degree" (2^(6n)
        paths, Bézout accounting), or "auto" (parameter when start data exist).
    progress : callable, optional
        Receives one-line reports of long solves (the library never prints).
    options : SolveOptions, optional
        The homotopy's options.

    Returns
    -------
    FamilyResult
        Its summary row carries the certificate; its notes say why the family was or was not searched.
    """
    family = "spatial"
    n = system.n
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if n == 1:
        return FamilyResult.empty(family, n, notes=["spatial: not searched, n = 1 (the single-body family "
                                                    "is exact)"])
    if n > MAX_SPATIAL_BODIES:
        return FamilyResult.empty(family, n, notes=[
            f"spatial: not searched, n = {n} > {MAX_SPATIAL_BODIES} (2^(6n) = {2 ** (6 * n)} paths); only "
            "the planar and collinear families were enumerated"])
    loose = [i for i in range(n) if attached_at_centre(system, i)]
    live = [i for i in range(n) if i not in loose]
    notes = [f"spatial: {system.bodies[i].name} is attached at its CM: decoupled, its principal attitudes "
             "(3.1) combine with every equilibrium of the other bodies" for i in loose]
    from nbody_eq.equilibria.single_body import principal_attitudes

    parts = [(np.array(live, dtype=int), None)]
    certs = None
    if len(live) >= 2:
        part = _solve_coupled(system, live, seed=seed, method=method, progress=progress, options=options)
        parts = [(part.order, part)]
        R_live = part.rotations
        # with a decoupled body the tuples combine the coupled solution with principal attitudes: the
        # α-certificate is the coupled system's only, not the tuple's
        certs = PointCertificates.none(len(R_live)) if loose else part.certificates
    elif len(live) == 1:
        R_live = principal_attitudes(system.augmented_inertia[live[0]])[:, None]
    else:
        R_live = np.zeros((1, 0, 3, 3))
    R = np.zeros((len(R_live), n, 3, 3))
    R[:, parts[0][0]] = R_live
    for i in loose:  # every principal attitude of each decoupled body with every tuple so far
        # (a free sphere: one attitude stands for all)
        P = np.eye(3)[None] if len(spin_axes(system, i)) == 3 else principal_attitudes(system.inertias[i])
        R = np.repeat(R, len(P), axis=0)
        R[:, i] = np.tile(P, (len(R) // len(P), 1, 1))
    diagnostics = []
    if len(R):
        residual = relative_residual(system, R)
        bad = ~(residual < RESIDUAL_TOL)
        if bad.any():
            diagnostics.append(f"spatial: {int(bad.sum())} real solution(s) failed the verifier (worst "
                               f"relative residual {float(np.nanmax(residual)):.2e}); not reported")
            R = R[~bad]
            certs = None if certs is None else certs.take(~bad)
    part = parts[0][1]
    if part is None:
        label = "exact: every body but one decoupled (3.1)"
        summary = [{"family": family, "branch": "-", "tuples": len(R), "method": label,
                    "complete": not diagnostics}]
        notes.append(f"spatial: searched (n = {n} <= {MAX_SPATIAL_BODIES}), {label}")
        return FamilyResult(family, R, ["spatial"] * len(R), [], diagnostics, not diagnostics, summary, notes)
    complete = part.complete and not diagnostics
    notes += part.notes + [f"spatial: searched (n = {n} <= {MAX_SPATIAL_BODIES}), {part.label}"]
    proof = part.proof if complete and not loose else proof_of(complete, 0, 1)
    summary = [{"family": family, "branch": "-", "tuples": len(R), "method": part.label,
                "complete": complete, "certified_distinct": part.certified_distinct, "proof": proof,
                "certificate": part.certificate, "reason": part.reason}]
    return FamilyResult(family, R, ["spatial"] * len(R), [], part.diagnostics + diagnostics, complete,
                        summary, notes, certificates=certs)


@dataclass(frozen=True, eq=False)
class _Coupled:
    """The solve of the coupled bodies ``order`` (family order): their real equilibrium attitudes
    (k, len(order), 3, 3) in that order, the certificate (with the singular endpoints explained)."""

    order: np.ndarray
    rotations: np.ndarray
    complete: bool
    certificate: dict
    reason: str
    label: str
    diagnostics: list[str]
    notes: list[str]
    certificates: PointCertificates  # per tuple of ``rotations``
    certified_distinct: int  # distinct solutions the α-certificates prove (real and complex)
    proof: str  # proven | accounted | none (homotopy/alpha.proof_of)


def spin_breaking(fam: SpatialFamily, axes: list[np.ndarray], size: float = SPIN_BREAK) -> SpatialFamily:
    """The family point with every free spinner's K_i made triaxial: K_i + size |K_i| (e_p e_pᵀ − e_q e_qᵀ),
    e_p, e_q perpendicular to its axis.  Each spin circle of equilibria then breaks into isolated, regular
    solutions within O(size) of it (the critical points of the perturbation on the circle).

    Parameters
    ----------
    fam : SpatialFamily
        The system's member.
    axes : list of numpy.ndarray
        Per body, its free axes.
    size : float
        The relative triaxiality (default SPIN_BREAK).

    Returns
    -------
    SpatialFamily
        The perturbed member.
    """
    K = fam.K.copy()
    for i, ax in enumerate(axes):
        if len(ax) == 1:
            a = ax[0]
            p = np.cross(a, [0.6, -0.48, 0.64])
            p /= np.linalg.norm(p)
            q = np.cross(a, p)
            K[i] = K[i] + size * np.max(np.abs(K[i])) * (np.outer(p, p) - np.outer(q, q))
    return SpatialFamily(K, fam.V)


def _solve_coupled(system: System, bodies: list[int], *, seed: int, method: str,
                   progress: Callable[[str], None] | None, options: SolveOptions | None) -> _Coupled:
    n = len(bodies)
    order, fam = family_of(system, bodies)
    qs = spatial_system(fam.A_blocks())
    axes = [spin_axes(system, i) for i in order]  # family order
    broken = any(len(ax) == 1 for ax in axes)
    solved = spin_breaking(fam, axes) if broken else fam  # the system actually tracked to
    qs_solved = spatial_system(solved.A_blocks()) if broken else qs
    data = start_data(n) if method in ("auto", "parameter") else None
    if method == "parameter" and data is None:
        raise FileNotFoundError(f"no spatial start data for n = {n} ({start_data_path(n)})")
    report = (lambda msg: progress(f"spatial n = {n}: {msg}")) if progress else None
    kernel.prepare(len(data.solutions) if data is not None else 2 ** (6 * n) // 4, 6 * n + 1,
                   options or SolveOptions(), progress)
    if data is not None:
        label = f"parameter homotopy from a generic member ({data.count} start solutions)"
        if report:
            report(f"{label}, {len(data.solutions)} paths tracked")
        res = solve_quadric_system(qs_solved, parameter_start(data, solved), seed=seed, options=options,
                                   progress=report, method="parameter homotopy from a generic member")
        if report:
            report(f"checking the {len(res.real_solutions)} real solutions (spin circles, singular ends)")
        out = _coupled_result(system, qs, qs_solved, order, axes, res, label)
        if out.complete or method == "parameter" or n > FALLBACK_MAX_BODIES:
            return out
        # badly scaled targets (a small body among large ones) can defeat the parameter path; the
        # total-degree homotopy works on the row-scaled target itself
        why = f"the parameter homotopy was not clean ({res.certificate.reason}); total degree instead"
        if report:
            report(why)
    label = f"total-degree homotopy ({2 ** (6 * n)} start solutions)"
    if report:
        report(f"{label}, {2 ** (6 * n) // 4} paths tracked")
    res = solve_quadric_system(qs_solved, spatial_start(n), seed=seed, options=options, progress=report,
                               method="total-degree homotopy")
    if report:
        report(f"checking the {len(res.real_solutions)} real solutions (spin circles, singular ends)")
    out = _coupled_result(system, qs, qs_solved, order, axes, res, label)
    if data is not None:
        out = dataclasses.replace(out, notes=[f"spatial: {why}"] + out.notes)
    return out


def _coupled_result(system: System, qs: QuadricSystem, qs_solved: QuadricSystem, order: np.ndarray,
                    axes: list[np.ndarray], res: QuadricSolveResult, label: str) -> _Coupled:
    """Real equilibria of the coupled bodies from the solve of ``qs_solved`` (``qs`` itself, or its
    spin-broken neighbour: then every real solution is projected onto ``qs`` by Gauss–Newton, its
    spin fixed, and the circle it lies on checked nondegenerate: kernel = the spins)."""
    from nbody_eq.homotopy import dedupe, refine

    n = len(order)
    cert = res.certificate
    spinners = [system.bodies[i].name for i, ax in zip(order, axes, strict=True) if len(ax)]
    broken = qs_solved is not qs
    diagnostics, notes = [], []
    kinds: dict[str, int] = {}
    x = res.real_solutions
    if broken and len(x):
        y, _, _ = refine(qs, x, iters=8, lstsq=True)  # onto the exact spin circles
        ok = qs.residuals(y).max(axis=1) < RESIDUAL_TOL
        fixed = [_fix_spins(axes, v) for v in y[ok]]
        y = np.array([v for v in fixed if v is not None]).reshape(-1, 6 * n)
        lost = len(x) - len(y)
        if lost:
            kinds["unexplained"] = kinds.get("unexplained", 0) + lost
        y = dedupe(y, SignSymmetry.trivial(6 * n), SPATIAL_DEDUPE_TOL)
        y, _, _ = refine(qs, y, iters=4, lstsq=True)
        ends = explain_singular(system, qs, order, axes, y.astype(complex))
        regular_circle = np.array([e.kind == "spin" for e in ends], dtype=bool)
        degenerate = int(np.sum(~regular_circle))
        if degenerate:  # a circle whose kernel is more than the spins: other equilibria may hide there
            kinds["degenerate circle"] = degenerate
        x = y
    R = attitudes(x) if len(x) else np.zeros((0, n, 3, 3))
    # α-certificates hold for the system tracked to: of the exact one only when no spin was broken
    certs = PointCertificates.none(len(R)) if broken else PointCertificates.of_alpha(res.alpha, count=len(R))
    # singular endpoints: free spins (reported once per class, spin fixed), planar structure (left to
    # the exact enumerators), or unexplained
    ends = explain_singular(system, qs_solved, order, axes, res.singular_solutions)
    for e in ends:
        kinds[e.kind] = kinds.get(e.kind, 0) + 1
    spun = [y for y in (_fix_spins(axes, e.point) for e in ends if e.kind == "spin") if y is not None]
    if spun:
        ys = dedupe(np.array(spun), SignSymmetry.trivial(6 * n), SPATIAL_DEDUPE_TOL)
        ys, _, _ = refine(qs, ys, iters=6, lstsq=True)
        R = np.concatenate([R, attitudes(ys)])
        certs = PointCertificates.concat([certs, PointCertificates.none(len(ys))])  # on spin circles
    unexplained = kinds.get("unexplained", 0) + kinds.get("degenerate circle", 0)
    if not cert.complete:
        diagnostics.append(f"spatial: not certified complete: {cert.reason}")
    if kinds.get("unexplained"):
        diagnostics.append(f"spatial: {kinds['unexplained']} singular endpoint(s) neither free spins nor "
                           "planar / collinear: isolated spatial equilibria may be missing (multiple roots "
                           "or a positive-dimensional set)")
    if kinds.get("degenerate circle"):
        diagnostics.append(f"spatial: {kinds['degenerate circle']} spin circle(s) are degenerate (the "
                           "Jacobian's kernel is more than the spins): equilibria may be missing there")
    explained = {k: v for k, v in kinds.items() if k not in ("unexplained", "degenerate circle")}
    if spinners:
        notes.append(f"spatial: {', '.join(spinners)} turn(s) freely about their axis: every equilibrium is "
                     "a continuum of attitudes (the spin), listed once with the spin fixed"
                     + (f"; solved with the spin broken (K_i made triaxial by {SPIN_BREAK:g} relative), "
                        "every solution projected back onto the exact system" if broken else ""))
    planar_ends = sum(v for k, v in explained.items() if k != "spin")
    if planar_ends:
        notes.append(f"spatial: {planar_ends} singular endpoint(s) lie on planar / collinear configurations "
                     "(planar structure); the exact planar and collinear enumerators are the authority "
                     "for those")
    certificate = {k: v for k, v in cert.as_dict().items() if k != "reason"}
    certificate["singular_explained"] = explained
    certificate["singular_unexplained"] = unexplained
    if broken:
        certificate["spin_broken"] = SPIN_BREAK
    complete = bool(cert.complete) and unexplained == 0
    proof = cert.proof if complete and not broken and not spun else proof_of(complete, 0, 1)
    return _Coupled(order, R, complete, certificate, cert.reason, label, diagnostics, notes, certs,
                    cert.certified_distinct, proof)
