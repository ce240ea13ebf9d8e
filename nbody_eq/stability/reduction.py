"""The coordinates a verdict is judged in: the joints' free coordinates (Wittenburg §4.5) with the
free spins of symmetric bodies removed (docs/physics.md §4 "Symmetric bodies"), batched over equilibria.

**Joint mechanisms (§4.5).** A hinge (1 free axis) or universal joint (2) replaces a ball joint in the
configuration of a ball-joint equilibrium, its springs relaxed there, so the equilibrium stays one.
Small motions are φ = N q: q = the reference body's rotation (3) and, per joint, the rotation of the
farther body relative to the nearer one about each free axis.  Nᵀ α N, Nᵀ β N, Nᵀ γ N + diag(k/ω0²)
stay symmetric / skew / symmetric (the constraint torques P* of (4.5-3) do no work on φ = N q), so
Kelvin–Tait–Chetaev applies again — unlike (4.5-6), whose coefficient matrix is not symmetric.

**Free spins.** A body whose inertia is axisymmetric about a line through its CM and all its joint
points (or isotropic, with its points on one line through the CM — or all at its CM: three spins)
can turn about that line without moving anything else.  The turn angle ψ is a cyclic coordinate:
γ u = 0 for its direction u, and its momentum p = uᵀ(α φ̇ + β φ) is conserved.  Routh's reduction
with p at its equilibrium value (a different p is a neighbouring steady spin) leaves, in coordinates
q_Q of a complement of the spins,

    α_r = α_QQ − α_QU α_UU⁻¹ α_UQ,   G_r = β_QQ + α_QU α_UU⁻¹ β_QUᵀ − β_QU α_UU⁻¹ α_QUᵀ,
    Γ_r = γ_QQ + β_QU α_UU⁻¹ β_QUᵀ,

whose pencil det(λ²α_r + λG_r + Γ_r) has the roots of the full pencil less the 2c zero roots of the
c spins (the spins' block of the first-order system is triangular with zero diagonal).  With damping
that may also act on the spins, stability needs γ_QQ (the potential modulo the spins) positive
definite; Γ_r ≥ γ_QQ decides the undamped motion (verdict.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.inertia import eigenspaces
from nbody_eq.model.joints import FREE_AXES, Mechanism  # noqa: F401 - FREE_AXES: the stability API's
from nbody_eq.stability.tolerances import (
    CONTAINED_RTOL,
    CYCLIC_RTOL,
    PARALLEL_RTOL,
    SPIN_LINE_RTOL,
    SPIN_SYMMETRY_RTOL,
)


def mechanisms_of(system: System, overrides: dict[int, Mechanism] | None = None) -> list[Mechanism]:
    """The mechanism of every joint: the config's, replaced by ``overrides``.

    Parameters
    ----------
    system : System
        The system.
    overrides : dict, optional
        Joint index -> Mechanism.

    Returns
    -------
    list of Mechanism
        One per joint.
    """
    overrides = overrides or {}
    return [overrides.get(a, Mechanism.of(j)) for a, j in enumerate(system.joints)]


def ball_joints(system: System) -> list[Mechanism]:
    """Frictionless ball joints everywhere: the model the equilibria are found with.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    list of Mechanism
        One free ball joint per joint.
    """
    return [Mechanism() for _ in system.joints]


def all_free_balls(mechanisms: list[Mechanism]) -> bool:
    """Whether every joint is a ball joint without springs (then φ itself is the coordinate).

    Parameters
    ----------
    mechanisms : list of Mechanism
        One per joint.

    Returns
    -------
    bool
        Whether all are.
    """
    return all(m.is_free_ball for m in mechanisms)


def gimbal_locks(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]) -> list[tuple[str, ...]]:
    """The universal joints in gimbal lock at each equilibrium of a batch: their two axes (the first fixed
    in the first body, the second in the second) parallel in that attitude, |R_a f1 × R_b f2| <
    PARALLEL_RTOL.  The joint's two free coordinates are then not independent, and no verdict of the
    joints as built exists there (it is 'undetermined').

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (N, n, 3, 3).
    mechanisms : list of Mechanism
        One per joint.

    Returns
    -------
    list of tuple of str
        Per equilibrium, the names of the locked joints (empty: none).
    """
    R = np.asarray(rotations, float).reshape(-1, system.n, 3, 3)
    locked = np.zeros((len(R), len(mechanisms)), dtype=bool)
    for a, mech in enumerate(mechanisms):
        if mech.type == "universal":
            first, second = system.joints[a].bodies
            f1, f2 = (np.asarray(x, float) / np.linalg.norm(x) for x in mech.axes[:2])
            cross = np.cross(R[:, first] @ f1, R[:, second] @ f2)
            locked[:, a] = np.linalg.norm(cross, axis=-1) < PARALLEL_RTOL
    return [tuple(system.joints[a].name for a in np.flatnonzero(row)) for row in locked]


def gimbal_lock_reason(joints: tuple[str, ...]) -> str:
    """The verdict's reason for an equilibrium where these universal joints are in gimbal lock.

    Parameters
    ----------
    joints : tuple of str
        The locked joints' names (:func:`gimbal_locks`).

    Returns
    -------
    str
        One sentence.
    """
    names = ", ".join(f"'{j}'" for j in joints)
    return (f"universal joint {names} in gimbal lock here (its two axes are parallel in this attitude: "
            "its free rotations are not independent), so the joints as built have no linearisation to "
            "judge; the verdict with frictionless ball joints is given beside it where it differs")


def joint_axes(system: System, rotations: np.ndarray, a: int, mech: Mechanism) -> np.ndarray:
    """The free axes of one joint at the equilibrium, in orbit axes; batched.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (..., n, 3, 3).
    a : int
        The joint.
    mech : Mechanism
        How it is built.

    Returns
    -------
    numpy.ndarray
        (..., 3, d), one column per free axis.

    Raises
    ------
    ValueError
        For a universal joint whose axes are parallel there, or an unknown type.
    """
    R = np.asarray(rotations, float)
    first, second = system.joints[a].bodies
    if mech.type == "ball":
        return R[..., first, :, :].copy()
    if mech.type == "hinge":
        f = np.asarray(mech.axes[0], float)
        return (R[..., first, :, :] @ (f / np.linalg.norm(f)))[..., None]
    if mech.type == "universal":
        f1, f2 = (np.asarray(x, float) / np.linalg.norm(x) for x in mech.axes[:2])
        F = np.stack([R[..., first, :, :] @ f1, R[..., second, :, :] @ f2], axis=-1)
        if np.any(np.linalg.norm(np.cross(F[..., 0], F[..., 1]), axis=-1) < PARALLEL_RTOL):
            raise ValueError(f"joint '{system.joints[a].name}': the two axes of a universal joint must not "
                             "be parallel")
        return F
    raise ValueError(f"joint '{system.joints[a].name}': unknown joint type '{mech.type}'")


def free_columns(mechanisms: list[Mechanism]) -> list[tuple[int, int]]:
    """The owner of every free coordinate.

    Parameters
    ----------
    mechanisms : list of Mechanism
        One per joint.

    Returns
    -------
    list of tuple of (int, int)
        (-1, axis) for the reference body, (joint, axis) otherwise.
    """
    return [(-1, 0), (-1, 1), (-1, 2)] + [(a, s) for a, m in enumerate(mechanisms) for s in range(m.free)]


def free_coordinates(system: System, rotations: np.ndarray, mechanisms: list[Mechanism]
                     ) -> tuple[np.ndarray, list[tuple[int, int]]]:
    """The joints' free coordinates: φ = N q, q = the reference body's rotation (3) and, per joint in
    index order, the rotation of the farther body relative to the nearer one about each free axis.
    Batched.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (..., n, 3, 3).
    mechanisms : list of Mechanism
        One per joint.

    Returns
    -------
    tuple
        N (..., 3n, m), and the owner of every column (:func:`free_columns`).
    """
    R = np.asarray(rotations, float)
    lead = R.shape[:-3]
    n = system.n
    cols: list[tuple[int, int]] = [(-1, 0), (-1, 1), (-1, 2)]
    axes = []
    for a, mech in enumerate(mechanisms):
        F = joint_axes(system, R, a, mech)
        axes.append((len(cols), F))
        cols.extend((a, s) for s in range(F.shape[-1]))
    N = np.zeros((*lead, 3 * n, len(cols)))
    N[..., 0:3, 0:3] = np.eye(3)
    done, stack = {0}, [0]
    while stack:  # from the reference body outwards
        i = stack.pop()
        for a in system.joints_of[i]:
            k = system.joints[a].other(i)
            if k in done:
                continue
            start, F = axes[a]
            N[..., 3 * k:3 * k + 3, :] = N[..., 3 * i:3 * i + 3, :]
            N[..., 3 * k:3 * k + 3, start:start + F.shape[-1]] += F
            done.add(k)
            stack.append(k)
    return N, cols


def stiffness_scale(system: System) -> tuple[float, float]:
    """Factors turning spring and damper constants into the dimensionless time of the linearisation.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    tuple of float
        (1/ω0², 1/ω0) with an orbit; (1, 1) without (constants then read in units of ω0²·mass·length² and
        ω0·mass·length²).
    """
    w = system.mean_motion
    return (1.0 / w**2, 1.0 / w) if w else (1.0, 1.0)


def springs_and_dampers(system: System, mechanisms: list[Mechanism], columns: list[tuple[int, int]]
                        ) -> tuple[np.ndarray, np.ndarray]:
    """Spring and damper constants per free coordinate, dimensionless.

    Parameters
    ----------
    system : System
        The system.
    mechanisms : list of Mechanism
        One per joint.
    columns : list of tuple of (int, int)
        The owners of the free coordinates (:func:`free_columns`).

    Returns
    -------
    tuple of numpy.ndarray
        Stiffness and damping per column (units of ω0²·mass·length² and ω0·mass·length²; 0 for the
        reference body's columns).
    """
    ks, cs = stiffness_scale(system)
    k, c = np.zeros(len(columns)), np.zeros(len(columns))
    for col, (a, s) in enumerate(columns):
        if a >= 0:
            k[col] = mechanisms[a].values("stiffness")[s] * ks
            c[col] = mechanisms[a].values("damping")[s] * cs
    return k, c


# ------------------------------------------------------------------------------------------- free spins
@dataclass(frozen=True)
class FreeSpin:
    """Body ``body`` may turn about ``axes`` (body axes, orthonormal columns (3, d)) without moving any
    other body or changing its own inertia in orbit axes: d = 1 for a line of symmetry through all its
    joint points, d = 3 for an isotropic body whose joint points are all at its CM."""

    body: int
    axes: np.ndarray


def free_spins(system: System) -> tuple[FreeSpin, ...]:
    """The free spins of the system's bodies (docs/physics.md §4), decided in body axes: inertia symmetry
    by :func:`nbody_eq.model.inertia.eigenspaces` (the one grouping of repeated moments) at
    SPIN_SYMMETRY_RTOL, points on the line by :data:`SPIN_LINE_RTOL`.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    tuple of FreeSpin
        One per body that turns freely.
    """
    tol = SPIN_LINE_RTOL * system.length_scale
    out = []
    for i in range(system.n):
        points = system.points_of[i][1:]  # joint points (the CM is the origin)
        spaces = eigenspaces(system.inertias[i], SPIN_SYMMETRY_RTOL)
        if len(spaces) == 1:  # isotropic: any line through the CM is a symmetry line
            far = points[np.argmax(np.linalg.norm(points, axis=1))] if len(points) else np.zeros(3)
            if np.linalg.norm(far) <= tol:
                out.append(FreeSpin(i, np.eye(3)))
                continue
            axis = far / np.linalg.norm(far)
        elif len(spaces) == 2:  # axisymmetric: the axis is the eigenvector of the distinct moment
            axis = next(s for s in spaces if s.shape[1] == 1)[:, 0]
        else:
            continue
        if np.all(np.linalg.norm(np.cross(points, axis), axis=-1) <= tol):
            out.append(FreeSpin(i, axis[:, None] / np.linalg.norm(axis)))
    return tuple(out)


def spin_columns(spins: tuple[FreeSpin, ...]) -> np.ndarray:
    """The body of every spin direction (one per axis of every free spin).

    Parameters
    ----------
    spins : tuple of FreeSpin
        The free spins.

    Returns
    -------
    numpy.ndarray
        Body indices (s,).
    """
    return np.array([s.body for s in spins for _ in range(s.axes.shape[1])], dtype=int)


def spin_directions(system: System, spins: tuple[FreeSpin, ...], rotations: np.ndarray) -> np.ndarray:
    """Unit spin directions in φ-space (orbit axes, body by body), orthonormal.

    Parameters
    ----------
    system : System
        The system.
    spins : tuple of FreeSpin
        The free spins.
    rotations : numpy.ndarray
        Equilibria (..., n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (..., 3n, s).
    """
    R = np.asarray(rotations, float)
    s = sum(sp.axes.shape[1] for sp in spins)
    U = np.zeros((*R.shape[:-3], 3 * system.n, s))
    col = 0
    for sp in spins:
        d = sp.axes.shape[1]
        U[..., 3 * sp.body:3 * sp.body + 3, col:col + d] = R[..., sp.body, :, :] @ sp.axes
        col += d
    return U


@dataclass(frozen=True)
class CyclicGroup:
    """Rows of a batch sharing the number of cyclic coordinates: ``rows`` (indices into the batch),
    ``basis`` (r, m, c) orthonormal cyclic directions in the working coordinates, ``weights`` (r, s)
    how much of each spin direction they hold (0 = that spin is locked by a joint or a spring)."""

    rows: np.ndarray
    basis: np.ndarray
    weights: np.ndarray


def cyclic_groups(U: np.ndarray, N: np.ndarray | None, sprung: np.ndarray | None) -> list[CyclicGroup]:
    """The cyclic directions in the working coordinates q (φ = N q; N None: q = φ), per row.

    A combination U c of spin directions is cyclic when the joints allow it (U c = N w for some w) and
    no spring acts on it (w zero on every sprung column).  With w = N⁺ U c this is the null space of
    [(N N⁺ − E) U; (N⁺ U)_sprung]; its basis C gives w = N⁺ U C, orthonormalised.

    Parameters
    ----------
    U : numpy.ndarray
        Spin directions (..., 3n, s) (:func:`spin_directions`).
    N : numpy.ndarray or None
        The free coordinates' matrix (:func:`free_coordinates`).
    sprung : numpy.ndarray or None
        Boolean per column of N: a spring acts there.

    Returns
    -------
    list of CyclicGroup
        The rows grouped by their cyclic basis.
    """
    k, _, s = U.shape
    if s == 0:
        return [CyclicGroup(np.arange(k), np.zeros((k, U.shape[1] if N is None else N.shape[-1], 0)),
                            np.zeros((k, 0)))]
    if N is None:
        return [CyclicGroup(np.arange(k), U, np.ones((k, s)))]
    NT = np.swapaxes(N, -1, -2)
    M = np.linalg.solve(NT @ N, NT @ U)  # N⁺ U, (k, m, s)
    blocks = [N @ M - U]
    if sprung is not None and sprung.any():
        blocks.append(M[:, sprung, :])
    _, sigma, Vt = np.linalg.svd(np.concatenate(blocks, axis=1))
    count = (sigma <= CYCLIC_RTOL).sum(axis=-1)
    groups = []
    for c in np.unique(count):
        rows = np.flatnonzero(count == c)
        C = np.swapaxes(Vt[rows, s - c:, :], -1, -2)  # (r, s, c): the null space
        W = np.linalg.qr(M[rows] @ C)[0] if c else np.zeros((len(rows), N.shape[-1], 0))
        groups.append(CyclicGroup(rows, W, np.linalg.norm(C, axis=-1)))
    return groups


def rigid_rotation_is_cyclic(W: np.ndarray, n: int, *, in_phi: bool) -> np.ndarray:
    """Whether the rigid rotation of the whole system about x1, x2, x3 lies in the span of the orthonormal
    cyclic directions W.  In φ (``in_phi``) it is φ(i) = e_k for every body; in the joints' free
    coordinates q, the reference body's rotation (the first three columns).

    Parameters
    ----------
    W : numpy.ndarray
        Cyclic directions (..., m, c).
    n : int
        Number of bodies.
    in_phi : bool
        Whether W is in φ (else in q).

    Returns
    -------
    numpy.ndarray
        (..., 3) boolean.
    """
    m = W.shape[-2]
    rigid = np.tile(np.eye(3), (n, 1)) / np.sqrt(n) if in_phi else np.eye(m, 3)  # unit columns
    proj = np.swapaxes(W, -1, -2) @ rigid  # (..., c, 3)
    return 1.0 - (proj * proj).sum(axis=-2) <= CONTAINED_RTOL


# ------------------------------------------------------------------------------------------- Routh
@dataclass(frozen=True)
class ReducedPencil:
    """α_r q̈ + G_r q̇ + Γ_r q = 0 in the complement of the cyclic coordinates (Routh, spin momenta at
    their equilibrium values), batched (..., m − c, m − c):

    - ``alpha``, ``beta``, ``gamma``: α_r, G_r (skew), Γ_r — the undamped pencil;
    - ``potential``: γ_QQ, the stiffness modulo the spins — Kelvin–Tait–Chetaev;
    - ``basis``: T (..., m, m) orthogonal, columns [complement Q | cyclic W] in the working coordinates;
    - ``cyclic``: c, the number of cyclic coordinates removed;
    - ``commuting`` (...,): W ᵀβ W = 0, the spins' momenta are conserved and Routh's reduction is exact.
      Where not (several turning axes of one isotropic body coupled through joints), the spin angles
      still drop out (γ W = 0) but their rates η keep a dynamics: ``first_order`` (..., 2(m − c) + c, …)
      is then the system d/dt (q, q̇, η) = A (q, q̇, η), whose roots are those of the full pencil less c
      zeros."""

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    potential: np.ndarray
    basis: np.ndarray | None
    cyclic: int
    commuting: np.ndarray
    first_order: np.ndarray | None = None


def complement_basis(W: np.ndarray) -> np.ndarray:
    """An orthonormal complement of orthonormal columns, then the columns themselves.

    Parameters
    ----------
    W : numpy.ndarray
        Orthonormal columns (..., m, c).

    Returns
    -------
    numpy.ndarray
        T (..., m, m) orthogonal, W its last c columns.
    """
    c = W.shape[-1]
    Q = np.linalg.qr(W, mode="complete")[0]
    return np.concatenate([Q[..., :, c:], W], axis=-1)


def _congruent(T: np.ndarray, X: np.ndarray) -> np.ndarray:
    return np.swapaxes(T, -1, -2) @ X @ T


def potential_modulo(gamma: np.ndarray, T: np.ndarray | None, c: int) -> np.ndarray:
    """γ_QQ: the stiffness in the complement of the c cyclic coordinates.

    Parameters
    ----------
    gamma : numpy.ndarray
        γ (..., m, m).
    T : numpy.ndarray or None
        The basis of :func:`complement_basis` (None: no cyclic coordinate).
    c : int
        Number of cyclic coordinates.

    Returns
    -------
    numpy.ndarray
        (..., m − c, m − c).
    """
    if T is None or c == 0:
        return gamma
    m = gamma.shape[-1] - c
    return _congruent(T, gamma)[..., :m, :m]


def velocity_reduced(a: np.ndarray, b: np.ndarray, gQQ: np.ndarray, c: int) -> np.ndarray:
    """The first-order system without the spin angles: d/dt (q, x) = A (q, x), x = (q̇, η), from α, β in the
    basis T and γ_QQ: q̇ = [E 0] x, α ẋ = −β x − [γ_QQ; 0] q.

    Parameters
    ----------
    a, b : numpy.ndarray
        α and β in the basis T (..., m, m).
    gQQ : numpy.ndarray
        γ_QQ (:func:`potential_modulo`).
    c : int
        Number of cyclic coordinates.

    Returns
    -------
    numpy.ndarray
        A (..., 2m − c, 2m − c).
    """
    m = a.shape[-1]
    r = m - c
    A = np.zeros((*a.shape[:-2], r + m, r + m))
    A[..., :r, r:2 * r] = np.eye(r)
    rhs = np.concatenate([np.concatenate([gQQ, np.zeros((*a.shape[:-2], c, r))], axis=-2), b], axis=-1)
    A[..., r:, :] = -np.linalg.solve(a, rhs)
    return A


def routh_reduce(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, T: np.ndarray | None,
                 c: int) -> ReducedPencil:
    """Routh's reduction of α q̈ + β q̇ + γ q = 0 by the last c columns of T (cyclic: γ T_U = 0).

    Parameters
    ----------
    alpha, beta, gamma : numpy.ndarray
        The linearisation (..., m, m).
    T : numpy.ndarray or None
        The basis of :func:`complement_basis`.
    c : int
        Number of cyclic coordinates.

    Returns
    -------
    ReducedPencil
        α_r, G_r, Γ_r and γ_QQ (module docstring).
    """
    if T is None or c == 0:
        return ReducedPencil(alpha, beta, gamma, gamma, T, 0, np.ones(alpha.shape[:-2], bool))
    m = alpha.shape[-1] - c
    a, b, g = _congruent(T, alpha), _congruent(T, beta), _congruent(T, gamma)
    aQQ, aQU, aUU = a[..., :m, :m], a[..., :m, m:], a[..., m:, m:]
    bQQ, bQU = b[..., :m, :m], b[..., :m, m:]
    X = np.linalg.solve(aUU, np.swapaxes(aQU, -1, -2))  # α_UU⁻¹ α_UQ
    Y = np.linalg.solve(aUU, np.swapaxes(bQU, -1, -2))  # α_UU⁻¹ β_QUᵀ
    a_r = aQQ - aQU @ X
    aY = aQU @ Y
    b_r = bQQ + aY - np.swapaxes(aY, -1, -2)
    g_r = g[..., :m, :m] + bQU @ Y
    sym = lambda x: 0.5 * (x + np.swapaxes(x, -1, -2))  # noqa: E731
    gQQ = sym(g[..., :m, :m])
    big = np.maximum(np.abs(b).max(axis=(-2, -1)), np.finfo(float).tiny)
    commuting = np.abs(b[..., m:, m:]).max(axis=(-2, -1)) <= CYCLIC_RTOL * big
    first = None if commuting.all() else velocity_reduced(a, b, gQQ, c)
    return ReducedPencil(sym(a_r), 0.5 * (b_r - np.swapaxes(b_r, -1, -2)), sym(g_r), gQQ, T, c, commuting,
                         first)
