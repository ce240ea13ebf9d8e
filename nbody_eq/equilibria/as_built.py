"""Equilibria of the mechanism as built (issue 20): every critical point of V = U + springs over the
reference body's attitude × the joint coordinates (:mod:`nbody_eq.model.as_built`).

Search.  With the joints frozen the system is one rigid body of inertia J(θ) about its CM, and at an
equilibrium its principal axes lie along x1, x2, x3 (SPEC §6): for each sampled joint state the six
assignments of J's eigenvectors to the orbit axes give exact attitudes, and Newton's method on ∇V over
all coordinates (Hessian by differences of the analytic gradient) refines root attitude and joint
coordinates together.  Samples: a grid of the joint angles (multiples of 90°, the rest angles), then
rounds of random states — on the torus without springs, in the box |θ − rest| ≤ max|∂U/∂θ|/k with
springs (no critical point lies outside it) — until QUIET_ROUNDS rounds in a row find nothing new.
The 180° turns of the whole system about x1, x2, x3 map critical
points to critical points and are added.  Every point is verified (relative residual of ∇V).

Completeness.  This search is thorough but it is not a proof: the result says ``complete: false`` with
the reason in its scope, and the exit code is that of an uncertified enumeration.

Continua.  A body axisymmetric about its hinge's axis, with every joint point on that axis and no
spring on the hinge, turns freely: that coordinate is held at 0 during the search and each equilibrium
found stands for a circle of them (multiplicity "continuous", a continuum entry).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, replace

import numpy as np

from nbody_eq.model import System
from nbody_eq.model.as_built import HALF_TURNS, BallSpin, Mechanism, State, wrap
from nbody_eq.tolerances import (
    AS_BUILT_DEDUPE_TOL,
    AS_BUILT_NEWTON_FD_STEP,
    AS_BUILT_NEWTON_RIDGE,
    AS_BUILT_RESIDUAL_TOL,
    AS_BUILT_SINGULAR_RTOL,
    AS_BUILT_SPIN_AXIS_TOL,
    AS_BUILT_SPIN_RTOL,
    TINY,
)

MODEL = "as built"
RESIDUAL_TOL = AS_BUILT_RESIDUAL_TOL  # relative residual of ∇V at a reported equilibrium
NEWTON_ITERS = 40
NEWTON_STEP = 0.6  # largest Newton step (radians, max norm)
DEDUPE_TOL = AS_BUILT_DEDUPE_TOL  # two equilibria closer than this (attitudes, sprung angles) are one
RANDOM_STARTS = 32  # random joint states per round per joint coordinate (each with the six aligned root
# attitudes), between ROUND_MIN and ROUND_MAX
ROUND_MIN, ROUND_MAX = 48, 256
QUIET_ROUNDS = 2  # rounds in a row that find nothing new end the search
MAX_ROUNDS = 60  # at most this many rounds
GRID_MAX = 4096  # grid points at most (joint angles in steps of 90°)
SPIN_RTOL = AS_BUILT_SPIN_RTOL  # moments this close (relative) count as equal for a free spin
CERTIFY_MAX_COORDINATES = 3  # the branch and prune over the whole domain is run up to this many chart
# coordinates (root attitude + joint angles less free spins): beyond, its enclosures are too wide yet
CERTIFY_BOXES = 60_000  # its box budget
OVER_JOINTS = "joint variables x 6 assignments of the principal axes"
REDUCED_BOXES = 150_000  # the box budget of the reduced proof over the joint variables, all six assignments
# of the principal axes together (as_built_reduced; configs/bus-two-arrays.yaml needs 90 000, ~40 s)


@dataclass(frozen=True)
class AsBuiltSearch:
    """What the search found: the equilibria as states, its starts, the free-spin coordinates held."""

    mechanism: Mechanism
    states: State
    starts: int
    spins: tuple[int, ...]  # tangent columns that are free spins (held at 0)
    singular: int  # converged points with an unexplained singular Hessian (a continuum not recognised)
    settled: bool  # the last QUIET_ROUNDS rounds of random starts found nothing new
    ball_spins: tuple[BallSpin, ...] = ()  # ball-type joints whose leaf turns freely about a line


def _leaf_beyond(mech: Mechanism, slot) -> int | None:
    """The one body beyond a joint (seen from body 0), or None when more lie beyond it."""
    body = np.flatnonzero(mech.beyond[slot.joint])
    return int(body[0]) if len(body) == 1 else None


def _axisymmetric_about(inertia: np.ndarray, h: np.ndarray) -> bool:
    """h is a principal axis of ``inertia`` and the two moments across it are equal (relative to the
    largest moment, within SPIN_RTOL)."""
    scale = float(np.max(np.linalg.eigvalsh(inertia)))
    Ih = inertia @ h
    if np.linalg.norm(Ih - (h @ Ih) * h) > SPIN_RTOL * scale:
        return False  # not a principal axis
    moments = np.linalg.eigvalsh(inertia - (h @ Ih) * np.outer(h, h) - 1e3 * scale * np.outer(h, h))
    return abs(moments[-1] - moments[-2]) <= SPIN_RTOL * scale


def _unsprung(mech: Mechanism, slot) -> bool:
    return not np.any(mech.spring[0][slot.column:slot.column + slot.size] > 0.0)


def free_spin_columns(mech: Mechanism) -> tuple[int, ...]:
    """Tangent columns that turn a body freely (held at 0 by the search and the certificate): a built
    hinge (no spring) whose farther body is axisymmetric about the hinge axis, has every joint point on
    that axis, and carries nothing beyond it but that body; and all three of an unsprung ball-type
    joint whose farther body is a leaf with isotropic inertia and its CM at the joint point."""
    system = mech.system
    out = []
    tol = AS_BUILT_SPIN_AXIS_TOL * system.length_scale
    for slot in mech.slots:
        joint = system.joints[slot.joint]
        i = _leaf_beyond(mech, slot)
        if i is None or not _unsprung(mech, slot):
            continue
        inertia = system.bodies[i].inertia
        p0 = joint.point_on(i)
        if slot.kind == "attitude":
            moments = np.linalg.eigvalsh(inertia)
            if np.linalg.norm(p0) <= tol and moments[-1] - moments[0] <= SPIN_RTOL * moments[-1]:
                out += list(range(slot.column, slot.column + 3))
            continue
        if joint.type != "hinge":
            continue
        first, _ = joint.bodies
        h = joint.axes[0] if i == first else joint.built.T @ joint.axes[0]  # the axis in body i's axes
        if not _axisymmetric_about(inertia, h):
            continue
        off = system.points_of[i][1:] - p0
        if np.max(np.linalg.norm(off - np.outer(off @ h, h), axis=1), initial=0.0) > tol:
            continue
        if np.linalg.norm(p0 - (p0 @ h) * h) > tol:
            continue  # the CM must lie on the hinge line too
        out.append(slot.column)
    return tuple(out)


def free_spin_balls(mech: Mechanism, held: tuple[int, ...] = ()) -> tuple[BallSpin, ...]:
    """The unsprung ball-type joints (not ``held`` whole) whose farther body is a leaf axisymmetric about
    the line through the joint point and its CM (any line through the CM for a sphere; the symmetry axis
    when the joint point is the CM): the leaf turns freely about that line (:class:`BallSpin`)."""
    system = mech.system
    tol = AS_BUILT_SPIN_AXIS_TOL * system.length_scale
    out = []
    for index, slot in enumerate(mech.slots):
        i = _leaf_beyond(mech, slot)
        if slot.kind != "attitude" or slot.column in held or i is None or not _unsprung(mech, slot):
            continue
        joint = system.joints[slot.joint]
        inertia = system.bodies[i].inertia
        p0 = joint.point_on(i)
        if np.linalg.norm(p0) > tol:
            line = -p0 / np.linalg.norm(p0)
        else:
            moments, vectors = np.linalg.eigh(inertia)
            odd = 0 if moments[2] - moments[1] <= SPIN_RTOL * moments[2] else 2
            line = vectors[:, odd]
        if not _axisymmetric_about(inertia, line):
            continue
        leaf_first = joint.bodies[0] == i
        built = np.eye(3) if joint.built is None else joint.built
        axis = built.T @ line if leaf_first else line
        out.append(BallSpin(index, axis / np.linalg.norm(axis), leaf_first, i))
    return tuple(out)


def canonical(mech: Mechanism, state: State, ball_spins: tuple[BallSpin, ...]) -> State:
    """Each state with every freely spinning ball turned to the swing of its circle (one representative
    per continuum, so that the search's points on it are one)."""
    if not ball_spins or not len(state):
        return state
    relative = state.relative.copy()
    for spin in ball_spins:
        slot = mech.slots[spin.slot]
        joint = mech.system.joints[slot.joint]
        C = np.eye(3) if joint.built is None else joint.built
        relative[:, slot.index] = C @ spin.canonical(C.T @ relative[:, slot.index])
    return State(state.root, state.angles, relative)


def _spin_directions(mech: Mechanism, state: State, ball_spins: tuple[BallSpin, ...]) -> np.ndarray:
    """(N, dim, s): each freely spinning ball's direction in the tangent coordinates (unit)."""
    out = np.zeros((len(state), mech.dim, len(ball_spins)))
    for c, spin in enumerate(ball_spins):
        slot = mech.slots[spin.slot]
        out[:, slot.column:slot.column + 3, c] = spin.tangent(state.relative[:, slot.index],
                                                              mech.system.joints[slot.joint].built)
    return out


def _without_spins(H: np.ndarray, g: np.ndarray | None, D: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray | None]:
    """H and g with the spin directions D (N, f, s) (orthonormal) projected out, H made regular there:
    Π H Π + D Dᵀ·max|H| and Π g, Π = I − D Dᵀ."""
    if D.shape[2] == 0:
        return H, g
    DD = D @ np.swapaxes(D, 1, 2)
    Pi = np.eye(H.shape[1]) - DD
    scale = np.max(np.abs(H), axis=(1, 2))[:, None, None]
    return Pi @ H @ Pi + DD * scale, None if g is None else (Pi @ g[:, :, None])[:, :, 0]


def angle_box(mech: Mechanism) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) per tangent column of the joint coordinates: where a critical point can lie.  A
    sprung coordinate s satisfies k_s |θ_s − rest_s| = |∂U/∂θ_s| ≤ ½ Σ_ij |A_ij| (2 + 6) (and
    |θ_s − rest_s| ≤ π); an unsprung one lives on the circle (−π, π]."""
    k, rest = mech.spring
    bound = 8.0 * float(np.abs(mech.system.A).sum())  # |∂U/∂θ| ≤ ½ Σ|A|·(2 + 6) for unit u, w
    low, high = np.full(mech.dim, -math.pi), np.full(mech.dim, math.pi)
    sprung = k > 0
    reach = np.minimum(math.pi, bound / np.where(sprung, k, 1.0))
    low[sprung] = rest[sprung] - reach[sprung]
    high[sprung] = rest[sprung] + reach[sprung]
    return low, high


def _aligned_roots(mech: Mechanism, state: State) -> State:
    """For each state, the six root attitudes that put J's principal axes along x1, x2, x3."""
    level = State(np.broadcast_to(np.eye(3), state.root.shape).copy(), state.angles, state.relative)
    R = mech.attitudes(level)
    J = mech.system.system_inertia(R)  # reference-body axes
    _, V = np.linalg.eigh(J)
    roots = []
    for perm in itertools.permutations(range(3)):
        Rr = np.swapaxes(V[:, :, list(perm)], 1, 2)  # rows: eigenvectors
        det = np.linalg.det(Rr)
        Rr[:, 2] *= np.sign(det)[:, None]
        roots.append(Rr)
    return State(np.concatenate(roots), np.tile(state.angles, (6, 1)), np.tile(state.relative, (6, 1, 1, 1)))


def _starts(mech: Mechanism, rng: np.random.Generator, spins: tuple[int, ...], grid: bool = True) -> State:
    """Joint states to start from: the grid of angles in steps of 90° (and the rest angles), random ones."""
    from scipy.spatial.transform import Rotation

    low, high = angle_box(mech)
    k, rest = mech.spring
    grid_axes = []
    for c in range(3, mech.dim):
        values = {0.0, math.pi / 2, math.pi, -math.pi / 2, float(rest[c])}
        values = {v for v in values if low[c] <= v <= high[c]}
        grid_axes.append(sorted(values))
    angle_cols = [s for s in mech.slots if s.kind == "angles"]
    cols = [c for s in angle_cols for c in range(s.column, s.column + s.size)]
    grids = [grid_axes[c - 3] for c in cols]
    count = int(np.prod([len(g) for g in grids])) if grids else 1
    if grid and count <= GRID_MAX:
        grid = np.array(list(itertools.product(*grids))) if grids else np.zeros((1, 0))
    else:
        grid = np.zeros((0, len(cols)))
    per_round = int(np.clip(RANDOM_STARTS * (mech.dim - 3), ROUND_MIN, ROUND_MAX))
    rand = rng.uniform(low[cols], high[cols], (per_round, len(cols)))
    angles = np.vstack([grid, rand])
    for c in spins:
        if c in cols:
            angles[:, cols.index(c)] = 0.0
    m = len(angles)
    relative = np.zeros((m, mech.n_balls, 3, 3))
    for slot in mech.slots:
        if slot.kind == "attitude":
            joint = mech.system.joints[slot.joint]
            base = np.eye(3) if joint.built is None else joint.built
            Q = Rotation.random(m, random_state=rng).as_matrix()
            Q[:len(grid)] = np.eye(3)
            if slot.column in spins:  # a ball held whole (a free spin about every axis)
                Q[:] = np.eye(3)
            relative[:, slot.index] = base[None] @ Q
    return State(np.broadcast_to(np.eye(3), (m, 3, 3)).copy(), angles, relative)


def newton(mech: Mechanism, state: State, *, frozen: tuple[int, ...] = (), iters: int = NEWTON_ITERS,
           ball_spins: tuple[BallSpin, ...] = ()) -> tuple[State, np.ndarray]:
    """Newton's method on ∇V = 0 from every state (coordinates ``frozen`` held, no step along the
    ``ball_spins``); returns the final states and their relative residuals."""
    free = np.array([c for c in range(mech.dim) if c not in frozen])
    residual = mech.residual(state)
    for _ in range(iters):
        todo = residual > RESIDUAL_TOL * 1e-2
        if not todo.any():
            break
        sub = state.take(todo)
        g_all = mech.gradient(sub)
        g = g_all[:, free]
        H = mech.hessian(sub, AS_BUILT_NEWTON_FD_STEP, central=False, gradient=g_all)[:, free][:, :, free]
        H, g = _without_spins(H, g, _spin_directions(mech, sub, ball_spins)[:, free])
        step = -_newton_steps(H, g)
        size = np.max(np.abs(step), axis=1)
        step *= np.minimum(1.0, NEWTON_STEP / np.maximum(size, TINY))[:, None]
        dq = np.zeros((len(sub), mech.dim))
        dq[:, free] = step
        moved = mech.retract(sub, dq)
        idx = np.nonzero(todo)[0]
        state = State(state.root.copy(), state.angles.copy(), state.relative.copy())
        state.root[idx], state.angles[idx], state.relative[idx] = moved.root, moved.angles, moved.relative
        residual = residual.copy()
        residual[idx] = mech.residual(moved)
    return state, residual


def _newton_steps(H: np.ndarray, g: np.ndarray) -> np.ndarray:
    """(H + ridge)⁻¹ g per row; a row whose matrix is singular takes the least-squares step of H (each
    row's step depends on that row alone: the answer does not depend on how starts are batched)."""
    ridged = H + AS_BUILT_NEWTON_RIDGE * np.eye(H.shape[1])
    try:
        return np.linalg.solve(ridged, g[:, :, None])[:, :, 0]
    except np.linalg.LinAlgError:
        out = np.zeros_like(g)
        for k, (a, h, v) in enumerate(zip(ridged, H, g, strict=True)):
            try:
                out[k] = np.linalg.solve(a, v)
            except np.linalg.LinAlgError:
                out[k] = np.linalg.lstsq(h, v, rcond=None)[0]
        return out


# ------------------------------------------------------------------ spreading the work (an executor)
WORK_CHUNK = 256  # states per task when the search's Newton rounds and the proofs go to an executor


def _gather(executor, fn: Callable, system: System, chunks: list[tuple]) -> list:
    """``fn(system, *chunk)`` for every chunk — in this process without an ``executor``, else through it
    (:mod:`nbody_eq.sweep.executors`: processes or a Dask cluster) — the results in the chunks' order."""
    if executor is None:
        return [fn(system, *c) for c in chunks]
    futures = [executor.submit(fn, system, *c) for c in chunks]
    pending = set(range(len(futures)))
    while pending:
        done = executor.wait([futures[k] for k in pending])
        pending -= {k for k in pending if futures[k] in done}
    return [executor.result(f) for f in futures]


def _chunks(count: int) -> list[slice]:
    """Slices of ``count`` rows, WORK_CHUNK each — with or without an executor, so that every chunk is
    computed alike wherever it runs (numpy's batched arithmetic is not bitwise independent of the batch
    size, and forward differences magnify that): the answer is the same to the last bit."""
    return [slice(a, a + WORK_CHUNK) for a in range(0, count, WORK_CHUNK)] or [slice(0, 0)]


def _newton_task(system: System, root, angles, relative, frozen, iters, ball_spins):
    """One chunk of :func:`newton` (a task: plain arrays in and out)."""
    state, residual = newton(Mechanism(system), State(root, angles, relative), frozen=frozen, iters=iters,
                             ball_spins=ball_spins)
    return state.root, state.angles, state.relative, residual


def spread_newton(mech: Mechanism, state: State, executor=None, *, frozen: tuple[int, ...] = (),
                  iters: int = NEWTON_ITERS, ball_spins: tuple[BallSpin, ...] = ()
                  ) -> tuple[State, np.ndarray]:
    """:func:`newton` on every state, in chunks of WORK_CHUNK, through ``executor`` when given (the same
    answer: the same chunks, each computed alike)."""
    parts = _gather(executor, _newton_task, mech.system,
                    [(state.root[c], state.angles[c], state.relative[c], frozen, iters, ball_spins)
                     for c in _chunks(len(state))])
    return (State(*(np.concatenate([p[i] for p in parts]) for i in range(3))),
            np.concatenate([p[3] for p in parts]))


def sign_images(state: State) -> State:
    """The 180° turns of the whole system about x1, x2, x3 (and the identity)."""
    return State.concat([State(D @ state.root, state.angles, state.relative) for D in HALF_TURNS])


def keys(mech: Mechanism, state: State) -> np.ndarray:
    """What tells equilibria apart: every body's attitude (the joint angles follow, modulo 2π)."""
    return mech.attitudes(state).reshape(len(state), -1)


def dedupe(mech: Mechanism, state: State, tol: float = DEDUPE_TOL) -> State:
    """One state per equilibrium: the first of every group of states whose keys lie within ``tol``
    (max norm) of one another, in order (a k-d tree: fast for thousands)."""
    from scipy.spatial import cKDTree

    if len(state) == 0:
        return state
    K = keys(mech, state)
    pairs = cKDTree(K).query_pairs(tol, p=np.inf, output_type="ndarray")
    first = np.arange(len(K))
    for a, b in sorted(map(tuple, pairs.tolist()), key=lambda ab: ab[1]):  # b > a: b joins a's group
        first[b] = min(first[b], first[a])
    return state.take(np.flatnonzero(first == np.arange(len(K))))


def _wrap(state: State) -> State:
    """Joint angles into (−π, π]."""
    return State(state.root, wrap(state.angles), state.relative)


def search(system: System, *, seed: int = 0, executor=None) -> AsBuiltSearch:
    """Every critical point of V the multi-start search finds (module docstring), verified; each
    round's Newton starts in chunks through ``executor`` when given (the same answer)."""
    mech = Mechanism(system)
    rng = np.random.default_rng(seed)
    spins = free_spin_columns(mech)
    balls = free_spin_balls(mech, spins)
    found, starts, quiet = None, 0, 0
    for round_ in range(MAX_ROUNDS):
        batch = _aligned_roots(mech, _starts(mech, rng, spins, grid=round_ == 0))
        starts += len(batch)
        state, residual = spread_newton(mech, batch, executor, frozen=spins, ball_spins=balls)
        new = canonical(mech, _wrap(state.take(residual < RESIDUAL_TOL)), balls)
        before = 0 if found is None else len(found)
        merged = new if found is None else State.concat([found, new])
        found = dedupe(mech, sign_images(dedupe(mech, merged))) if len(merged) else merged
        quiet = quiet + 1 if len(found) == before else 0
        if quiet >= QUIET_ROUNDS:
            break
    # polish once more (the images are exact, the wrap too) and verify
    found, residual = spread_newton(mech, found, executor, frozen=spins, iters=3, ball_spins=balls)
    found = canonical(mech, found.take(residual < RESIDUAL_TOL), balls)
    found = found.take(mech.residual(found) < RESIDUAL_TOL)
    singular = 0
    if len(found):
        free = [c for c in range(mech.dim) if c not in spins]
        H, _ = _without_spins(mech.hessian(found)[:, free][:, :, free], None,
                              _spin_directions(mech, found, balls)[:, free])
        ev = np.linalg.eigvalsh(H)
        scale = np.maximum(np.max(np.abs(ev), axis=1), TINY)
        singular = int(np.sum(np.min(np.abs(ev), axis=1) < AS_BUILT_SINGULAR_RTOL * scale))
    return AsBuiltSearch(mech, found, starts, spins, singular, quiet >= QUIET_ROUNDS, balls)


# ----------------------------------------------------------------------------------------- the solve
def solve_as_built(system: System, *, seed: int = 0, stability: bool = True,
                   progress: Callable[[str], None] | None = None, executor=None,
                   proof_budget: int | None = None):
    """The :class:`~nbody_eq.equilibria.enumerate.SolveResult` of a system with built joints: one
    equilibrium per class (bodies' inertia tensors and joint points in orbit axes, and the springs'
    strains, all alike), families by geometry, ids in the canonical order of the other models.
    ``executor`` (:mod:`nbody_eq.sweep.executors`): where the search's Newton rounds and the proofs of
    its points run, in chunks (the answer does not depend on it)."""
    from nbody_eq.equilibria import FAMILIES, GEOMETRIC_FAMILIES
    from nbody_eq.equilibria.enumerate import (
        BranchSummary,
        Equilibrium,
        FamilyScope,
        SolveResult,
        canonical_id,
        canonical_order,
        geometric_families,
    )
    from nbody_eq.equilibria.equivalence import cluster, features
    from nbody_eq.equilibria.residual import inertia_off_diagonality

    canon = Mechanism(system.canonical)
    spins = free_spin_columns(canon)
    balls = free_spin_balls(canon, spins)
    reduced = reduced_certificate(canon, spins, balls, progress, proof_budget)
    if reduced is not None and reduced.complete:  # the proof is the enumeration: no search needed
        proof = proven_by_reduction(reduced)
        polished, _ = spread_newton(canon, proof.states, None, frozen=spins, iters=2, ball_spins=balls)
        better = canon.residual(polished) < canon.residual(proof.states)  # the same zeros, to round-off
        states = State(*(np.where(better.reshape((-1,) + (1,) * (a.ndim - 1)), a, b) for a, b in zip(
            (polished.root, polished.angles, polished.relative),
            (proof.states.root, proof.states.angles, proof.states.relative), strict=True)))
        proof = replace(proof, states=states)
        found = AsBuiltSearch(canon, states, 0, spins, 0, True, balls)
    else:
        if progress:
            progress(f"{MODEL}: multi-start Newton search")
        found = search(system.canonical, seed=seed, executor=executor)
        if progress:
            progress(f"{MODEL}: Krawczyk proofs of {len(found.states)} critical points")
        proof = prove_all(found, progress, executor, proof_budget, reduced)
    mech = Mechanism(system)  # the same coordinates in the file's units: loads, verdicts
    states, records, distinct = proof.states, proof.records, proof.distinct
    R = mech.attitudes(states)
    residual = found.mechanism.residual(states)
    k, _ = mech.spring
    strain = mech.spring_strain(states)[:, k[3:] > 0]
    feats = np.hstack([features(system.canonical, R), strain]) if len(states) else np.zeros((0, 1))
    labels = cluster(feats) if len(states) else np.zeros(0, dtype=int)
    count = int(labels.max()) + 1 if len(labels) else 0
    member = geometric_families(system, R) if len(states) else np.zeros((0, len(GEOMETRIC_FAMILIES)), bool)
    union = np.zeros((count, len(FAMILIES)), dtype=bool)
    for c in range(len(GEOMETRIC_FAMILIES)):
        union[:, c] = np.bincount(labels, weights=member[:, c], minlength=count) > 0
    union[:, -1] = ~union[:, :-1].any(axis=1)
    sizes = np.bincount(labels, minlength=count)
    order = canonical_order(labels, feats, np.argmax(union, axis=1))  # ids as in every other solve
    first = np.array([np.flatnonzero(labels == c)[0] for c in range(count)], dtype=int)
    reps = states.take(first) if count else states
    from nbody_eq.stability.as_built import joint_loads, verdicts

    loads = joint_loads(system, mech, reps) if count else []
    judged = verdicts(system, mech, reps, found.spins, found.ball_spins) if (stability and count) \
        else [None] * count
    off = inertia_off_diagonality(system, R) if len(states) else np.zeros(0)
    equilibria = []
    for rank, c in enumerate(order):
        idx = first[c]
        Rk = R[idx].copy()
        Rk.setflags(write=False)
        equilibria.append(Equilibrium(
            id=canonical_id(rank), rotations=Rk,
            families=tuple(f for f, m in zip(FAMILIES, union[c], strict=True) if m),
            multiplicity="continuous" if found.spins or found.ball_spins else int(sizes[c]),
            residual=float(residual[idx]), off_diagonality=float(off[idx]), branch=MODEL,
            stability=judged[c], joints=tuple(loads[c]), certificate=records[idx]))
    settled = "until rounds of new starts found nothing new" if found.settled else \
        f"stopped after {MAX_ROUNDS} rounds still finding new ones"
    searched = (f"multi-start Newton on grad V over root attitude x joint coordinates ({mech.dim} "
                f"coordinates, {found.starts} starts, {settled})")
    reason = None if proof.complete else (f"not certified complete: {searched}; a thorough search, not a "
                                          f"proof that nothing else exists ({proof.account})")
    continua = _continua(system, mech, found)
    diagnostics = [f"{MODEL}: {reason}"] if reason else []
    if found.singular:
        diagnostics.append(f"{MODEL}: {found.singular} equilibrium point(s) with a singular Hessian that is "
                           "not a recognised free spin (a continuum or a bifurcation)")
    method = (f"Krawczyk branch and prune ({proof.formulation_size} {proof.over}, {proof.boxes} boxes)"
              if proof.complete else f"multi-start Newton on grad V ({mech.dim} coordinates), Krawczyk "
                                     "proof of each point")
    verdict = "proven" if proof.complete else "none"
    summary = (BranchSummary(family=MODEL, branch="all", solutions=len(states), method=method,
                             complete=proof.complete, continua=len(continua), certified_distinct=distinct,
                             proof=verdict),)
    scope = (FamilyScope(MODEL, True, reason, verdict, distinct),)
    return SolveResult(system, tuple(equilibria), continua, summary, proof.complete, tuple(diagnostics),
                       (f"the mechanism as built is the model of this solve (joints with 'built': "
                        f"{', '.join(j.name for j in system.joints if j.built is not None)})",),
                       scope, seed)


@dataclass(frozen=True)
class Recheck:
    """Saved attitude tuples of a mechanism as built, checked again (:func:`recheck`): per tuple an
    :class:`~nbody_eq.equilibria.enumerate.Equilibrium` (no id, no families) with its residual, its
    certificate, verdict and joint loads recomputed; ``unreachable`` the first tuple the built joints
    cannot take, and by how much (max |ΔR|)."""

    equilibria: tuple
    tolerance: float
    unreachable: tuple[int, float] | None


def recheck(system: System, rotations: np.ndarray, *, stability: bool = True) -> Recheck:
    """The attitude tuples ``rotations`` (m, n, 3, 3) — a saved solve's representatives — as states of the
    mechanism as built, each proven again by the Krawczyk test (:func:`prove`), with its verdict and
    joint loads (what ``--from`` verifies a saved document with)."""
    from nbody_eq.equilibria.enumerate import Equilibrium
    from nbody_eq.equilibria.residual import inertia_off_diagonality
    from nbody_eq.stability.as_built import joint_loads, verdicts
    from nbody_eq.tolerances import AS_BUILT_REACH_TOL

    R = np.asarray(rotations, float)
    mech, canon = Mechanism(system), Mechanism(system.canonical)
    states, error = mech.state_and_reach(R)
    far = np.flatnonzero(~(error <= AS_BUILT_REACH_TOL))
    if len(far):
        return Recheck((), RESIDUAL_TOL, (int(far[0]), float(error[far[0]])))
    spins = free_spin_columns(canon)
    balls = free_spin_balls(canon, spins)
    states = canonical(canon, states, balls)
    residual = canon.residual(states)
    records, _, _ = prove(AsBuiltSearch(canon, states, 0, spins, 0, True, balls))
    judged = verdicts(system, mech, states, spins, balls) if stability else [None] * len(states)
    loads = joint_loads(system, mech, states)
    off = inertia_off_diagonality(system, R)
    multiplicity = "continuous" if spins or balls else 1
    out = []
    for k in range(len(states)):
        Rk = R[k].copy()
        Rk.setflags(write=False)
        out.append(Equilibrium(id="", rotations=Rk, families=(), multiplicity=multiplicity,
                               residual=float(residual[k]), off_diagonality=float(off[k]), branch=MODEL,
                               stability=judged[k], joints=tuple(loads[k]), certificate=records[k]))
    return Recheck(tuple(out), RESIDUAL_TOL, None)


@dataclass(frozen=True)
class Proof:
    """The equilibria a solve lists and what is proven about them: ``states`` with their certificate
    ``records``, how many are proven pairwise distinct, whether the list is proven complete (branch and
    prune over the whole domain), and an account in words."""

    states: State
    records: list[dict]
    distinct: int
    complete: bool
    account: str
    boxes: int = 0
    formulation_size: int = 0
    over: str = "chart coordinates"  # what the branch and prune ran over


def _not_among(mech: Mechanism, found: State, proven: State) -> np.ndarray:
    """Indices of the states ``found`` that are none of the states ``proven`` (within DEDUPE_TOL)."""
    if not (len(found) and len(proven)):
        return np.arange(len(found))
    mine, theirs = keys(mech, proven), keys(mech, found)
    gap = np.max(np.abs(theirs[:, None] - mine[None]), axis=2).min(axis=1)
    return np.flatnonzero(gap > DEDUPE_TOL)


def prove_all(found: AsBuiltSearch, progress: Callable[[str], None] | None = None, executor=None,
              proof_budget: int | None = None, reduced=None) -> Proof:
    """Krawczyk proofs of the search's points (:func:`prove`), with the reduced proof of completeness
    (``reduced``, a :class:`~nbody_eq.equilibria.as_built_reduced.ReducedCertificate` already computed,
    or computed here) and, for mechanisms of at most CERTIFY_MAX_COORDINATES chart coordinates, the
    branch and prune over the whole fundamental domain (``as_built_certificate.certify``, CERTIFY_BOXES
    boxes at most): when one is complete and holds every point of the search, its set is the answer,
    proven complete."""
    from nbody_eq.equilibria.as_built_certificate import NotCertifiable, certify

    records, distinct, why_not = prove(found, executor)
    proven = sum(r["method"] == "krawczyk" for r in records)
    account = (f"each listed equilibrium is proven by the Krawczyk test: {proven} of {len(records)} attitude "
               f"tuples, {distinct} proven distinct" + (f"; {why_not}" if why_not else ""))
    size = found.mechanism.dim - len(found.spins) - len(found.ball_spins)
    if why_not is not None:
        return Proof(found.states, records, distinct, False, account)
    reduced = prove_reduced(found, records, distinct, account, progress, proof_budget, reduced)
    if reduced is not None and (reduced.complete or size > CERTIFY_MAX_COORDINATES):
        return reduced
    if size > CERTIFY_MAX_COORDINATES:
        return Proof(found.states, records, distinct, False, account + (
            f"; the branch and prune that would prove completeness is not run beyond "
            f"{CERTIFY_MAX_COORDINATES} chart coordinates ({size} here)"))
    if progress:
        progress(f"{MODEL}: Krawczyk branch and prune over {size} chart coordinates")
    try:
        cert = certify(found.mechanism.system, frozen=found.spins, max_boxes=CERTIFY_BOXES,
                       ball_spins=found.ball_spins)
    except NotCertifiable as exc:  # pragma: no cover - prove() said it is covered
        return Proof(found.states, records, distinct, False, f"{account}; {exc}")
    boxes = cert.outcome.processed
    if not cert.complete:
        return Proof(found.states, records, distinct, False,
                     f"{account}; branch and prune over {size} chart coordinates, {boxes} boxes: "
                     f"{cert.reason()}", boxes, size)
    mech = found.mechanism
    missing = _not_among(mech, found.states, cert.states)
    certificate = [{"method": "krawczyk", "alpha": None, "beta": None, "gamma": None, "radius": float(r),
                    "real": "proven"} for r in cert.radius]
    if len(missing):  # the search found a point the proof says cannot exist: never drop it
        return Proof(State.concat([cert.states, found.states.take(missing)]),
                     certificate + [records[i] for i in missing], len(cert.states), False,
                     f"{account}; branch and prune ({boxes} boxes) complete, yet {len(missing)} point(s) of "
                     f"the search are not among its {len(cert.states)}: a contradiction, so nothing is "
                     f"claimed", boxes, size)
    return Proof(cert.states, certificate, len(cert.states), True,
                 f"proven complete: Krawczyk branch and prune over {size} chart coordinates, {boxes} boxes, "
                 f"{len(cert.states)} critical points each proven and pairwise distinct", boxes, size)


def reduced_certificate(mech: Mechanism, spins: tuple[int, ...], balls: tuple[BallSpin, ...],
                        progress: Callable[[str], None] | None = None, budget: int | None = None):
    """The reduced proof of completeness (``as_built_reduced.certify_reduced``: branch and prune over the
    joint variables, ``budget`` — default REDUCED_BOXES — boxes at most for the six assignments of the
    principal axes together) of the nondimensional ``mech`` with its free spins held, for mechanisms
    whose joint variables are all hinge and universal angles (None otherwise)."""
    from nbody_eq.equilibria.as_built_certificate import Formulation, NotCertifiable
    from nbody_eq.equilibria.as_built_reduced import certify_reduced

    try:
        form = Formulation.of(mech, spins, balls)
    except NotCertifiable:
        return None
    if form.trigonometric is None:
        return None
    if progress:
        progress(f"{MODEL}: proof of completeness, branch and prune over {form.n - 3} joint variable(s) "
                 "x 6 assignments of the principal axes")
    return certify_reduced(form, max_boxes=REDUCED_BOXES if budget is None else budget)


def proven_by_reduction(cert) -> Proof:
    """The :class:`Proof` of a complete reduced certificate: its states, each proven, the list complete."""
    from nbody_eq.equilibria.as_built_certificate import certificate_records

    m, count = cert.formulation.n - 3, len(cert.states)
    return Proof(cert.states, certificate_records(cert.points), count, True,
                 f"proven complete: branch and prune over the {m} joint variable(s) for each of the 6 "
                 f"assignments of the frozen system's principal axes to the orbit axes, {cert.processed} "
                 f"boxes: {count} critical points, each proven by the Krawczyk test in the full coordinates "
                 "and pairwise distinct", cert.processed, m, OVER_JOINTS)


def prove_reduced(found: AsBuiltSearch, records: list[dict], distinct: int, account: str,
                  progress: Callable[[str], None] | None = None, budget: int | None = None,
                  cert=None) -> Proof | None:
    """The reduced proof of completeness (:func:`reduced_certificate`, or ``cert`` when already computed)
    set against the search: when it is complete and holds every point of the search, its set is the
    answer, proven complete; otherwise the search's points with their own proofs (``records``,
    ``account``) and why completeness is not proven; None where it does not apply."""
    mech = found.mechanism
    if cert is None:
        cert = reduced_certificate(mech, found.spins, found.ball_spins, progress, budget)
    if cert is None:
        return None
    budget = REDUCED_BOXES if budget is None else budget
    m = cert.formulation.n - 3
    boxes = cert.processed
    if not cert.complete:
        return Proof(found.states, records, distinct, False,
                     f"{account}; branch and prune over the {m} joint variable(s), {boxes} boxes: "
                     f"{cert.reason()}" + (f" (--proof-budget {budget} boxes; more may "
                                           "finish the proof)" if cert.budget_spent else ""),
                     boxes, m, OVER_JOINTS)
    missing = _not_among(mech, found.states, cert.states)
    if len(missing):  # the search found a point the proof says cannot exist: never drop it
        from nbody_eq.equilibria.as_built_certificate import certificate_records

        count = len(cert.states)
        return Proof(State.concat([cert.states, found.states.take(missing)]),
                     certificate_records(cert.points) + [records[i] for i in missing], count, False,
                     f"{account}; branch and prune over the joint variables ({boxes} boxes) complete, yet "
                     f"{len(missing)} point(s) of the search are not among its {count}: a contradiction, "
                     "so nothing is claimed", boxes, m, OVER_JOINTS)
    return proven_by_reduction(cert)


def _prove_task(system: System, frozen, ball_spins, x, turn):
    """One chunk of the per-point proofs (a task)."""
    from nbody_eq.equilibria.as_built_certificate import Formulation, prove_points

    return prove_points(Formulation.of(Mechanism(system), frozen, ball_spins), x, turn)


def prove(found: AsBuiltSearch, executor=None) -> tuple[list[dict], int, str | None]:
    """The certificate record of every state the search found (docs/schema.md: method "krawczyk", the
    half-width of a box of chart coordinates holding exactly that critical point), how many are proven
    pairwise distinct, and why none could be proven (the formulation does not cover the mechanism)."""
    from nbody_eq.equilibria.as_built_certificate import (
        Formulation,
        NotCertifiable,
        PointProofs,
        certificate_records,
        proven_distinct,
    )

    none = {"method": "none", "alpha": None, "beta": None, "gamma": None, "radius": None, "real": "numerical"}
    try:
        form = Formulation.of(found.mechanism, found.spins, found.ball_spins)
    except NotCertifiable as exc:
        return [dict(none) for _ in range(len(found.states))], 0, str(exc)
    if len(found.states) == 0:
        return [], 0, None
    x, turn = form.chart(found.states)
    parts = _gather(executor, _prove_task, found.mechanism.system,
                    [(found.spins, found.ball_spins, x[c], turn[c]) for c in _chunks(len(x))])
    proofs = PointProofs(*(np.concatenate([getattr(p, f) for p in parts])
                           for f in PointProofs.__dataclass_fields__))
    return certificate_records(proofs), proven_distinct(form, proofs), None


def _continua(system: System, mech: Mechanism, found: AsBuiltSearch) -> tuple:
    """The continuum entries of the free spins: one per hinge spin, per ball held whole, per ball
    spinning about its joint line."""
    from nbody_eq.equilibria.enumerate import Continuum

    def entry(what: str, body: int, details: dict) -> Continuum:
        return Continuum(family=MODEL, branch=MODEL, kind="free spin",
                         description=f"{MODEL}: every equilibrium listed stands for {what} — body "
                                     f"'{system.bodies[body].name}' turns freely about "
                                     f"{details.pop('_about')}", details=details)

    out, held = [], set()
    for c in found.spins:
        slot = next(s for s in mech.slots if s.column <= c < s.column + s.size)
        name = system.joints[slot.joint].name
        if slot.kind == "angles":
            out.append(entry("a circle of them", _body(mech, c),
                             {"_about": "its hinge axis", "joint_coordinate": mech.names[c]}))
        elif slot.joint not in held:
            held.add(slot.joint)
            out.append(entry("a 3-dimensional set of them", _body(mech, c),
                             {"_about": f"every axis through its centre of mass, the point of joint "
                                        f"'{name}'", "joint": name}))
    for b in found.ball_spins:
        name = system.joints[mech.slots[b.slot].joint].name
        out.append(entry("a circle of them", b.body,
                         {"_about": f"the line through its joint '{name}' and its centre of mass",
                          "joint": name}))
    return tuple(out)


def _body(mech: Mechanism, column: int) -> int:
    slot = next(s for s in mech.slots if s.column <= column < s.column + s.size)
    return int(np.flatnonzero(mech.beyond[slot.joint])[0])
