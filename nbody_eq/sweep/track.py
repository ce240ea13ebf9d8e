"""Parameter continuation of equilibria: follow a set of equilibrium classes from one parameter value
to the next (predictor + Newton corrector on the torque residual of (2.3-1)), with the checks that
let a sweep trust the result, and the class matching between samples.

Coordinates: the residual of body i in orbit axes is g_i = R_i τ_i (τ_i = :func:`torques`, body axes);
with small rotations φ_i about the orbit axes (R_i -> exp(φ̃_i) R_i) its Jacobian at an equilibrium is
γ of (4.1-4) (:func:`~nbody_eq.stability.linearise`; ``tests/test_sweep_track.py`` checks this by
finite differences).  Newton's step is φ = −γ⁺ g, with γ⁺ the pseudo-inverse that leaves out the
structural zero modes (free spins of axisymmetric bodies).

Each step (parameter p -> p') is accepted for a branch only when

- Newton converged: relative residual below ``TRACK_TOL`` (the verifier of ``solve`` accepts at
  RESIDUAL_TOL = 1e-9), with every Newton correction at most half the previous one (inside the region
  of quadratic/linear convergence) and the first correction at most ``MAX_CORRECTION`` rad;
- the branch moved at most ``MAX_STEP`` rad (per body) from its attitude at p;
- γ at the new point is regular: the same number of (structural) zero eigenvalues as at the anchor,
  every other eigenvalue larger than ``SING_RTOL`` times the largest, and the same number of negative
  eigenvalues (Morse index) as at the anchor — a change means a fold or branch point was crossed;
- no two branches have come together (their class invariants differ by more than ``MATCH_TOL``).

A step that fails is halved (up to ``MAX_HALVINGS`` times) before the branch is declared lost.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from nbody_eq.equilibria.residual import relative_residual, torques
from nbody_eq.model import System, so3
from nbody_eq.sweep.tolerances import (
    CHORD_ITERATIONS,
    CONTRACTION,
    MATCH_TOL,
    MAX_CORRECTION,
    MAX_HALVINGS,
    MAX_STEP,
    NEWTON_ITERATIONS,
    ORTHONORMAL_DRIFT,
    SING_RTOL,
    STEP_TOL,
    TRACK_TOL,
    ZERO_RTOL,
)

VERDICTS = ("stable", "gyroscopic", "unstable", "undetermined")
STABLE, GYROSCOPIC, UNSTABLE, UNDETERMINED = range(4)


# ------------------------------------------------------------------------------------------ invariants
def features(system: System, rotations: np.ndarray) -> np.ndarray:
    """Class invariants of attitude tuples: those the enumeration merges classes by
    (:func:`nbody_eq.equilibria.equivalence.features`); equivalent tuples have equal invariants.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (m, F).
    """
    from nbody_eq.equilibria.equivalence import features as class_features

    return class_features(system, rotations)


def match(fa: np.ndarray, fb: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    """For each row of ``fa`` the row of ``fb`` with (nearly) the same invariants.

    Parameters
    ----------
    fa, fb : numpy.ndarray
        Class invariants (:func:`features`).
    tol : float
        Largest distance of the same class (default MATCH_TOL).

    Returns
    -------
    numpy.ndarray
        (len(fa),) indices into ``fb``, −1 for none; a row of ``fb`` claimed twice counts for neither
        (ambiguous).
    """
    from scipy.spatial import cKDTree

    link = -np.ones(len(fa), dtype=int)
    if len(fa) == 0 or len(fb) == 0:
        return link
    dist, idx = cKDTree(fb).query(fa, k=1)
    ok = dist <= tol * np.sqrt(fa.shape[1])
    link[ok] = idx[ok]
    taken, counts = np.unique(link[link >= 0], return_counts=True)
    for t in taken[counts > 1]:
        link[link == t] = -1
    return link


def nearest_gap(f: np.ndarray) -> float:
    """The smallest distance between two rows.

    Parameters
    ----------
    f : numpy.ndarray
        Class invariants (m, F).

    Returns
    -------
    float
        The distance (inf for fewer than two rows).
    """
    from scipy.spatial import cKDTree

    if len(f) < 2:
        return float("inf")
    d, _ = cKDTree(f).query(f, k=2)
    return float(d[:, 1].min())


def merged(f: np.ndarray, tol: float = MATCH_TOL) -> np.ndarray:
    """Rows whose invariants coincide with another row's (two branches became one class).

    Parameters
    ----------
    f : numpy.ndarray
        Class invariants (m, F).
    tol : float
        Largest distance of the same class (default MATCH_TOL).

    Returns
    -------
    numpy.ndarray
        (m,) boolean.
    """
    from scipy.spatial import cKDTree

    bad = np.zeros(len(f), dtype=bool)
    if len(f) < 2:
        return bad
    pairs = cKDTree(f).query_pairs(tol * np.sqrt(f.shape[1]), output_type="ndarray")
    bad[pairs.ravel()] = True
    return bad


# ------------------------------------------------------------------------------------------ coordinates
_COORD = re.compile(r"(?P<kind>tilt|roll|pitch|yaw|R)(:(?P<body>[^:\[\]]+))?(?P<rest>.*)")


@dataclass(frozen=True)
class Coordinate:
    """The scalar drawn against the parameter (``--coordinate``):

    - ``tilt:BODY[:eK]`` — angle (degrees, 0..180) between the body's axis e_K (default e1) and the
      local vertical x3;
    - ``roll:BODY``, ``pitch:BODY``, ``yaw:BODY`` — 3-2-1 Euler angles (degrees) of R_BODY: yaw about x3,
      then pitch about the new x2, then roll about the new x1;
    - ``R:BODY[r][c]`` — an entry of R_BODY (row r, column c, from 0).
    """

    text: str
    kind: str
    body: int
    a: int = 0
    b: int = 0

    @classmethod
    def parse(cls, text: str | None, body_names: list[str]) -> Coordinate:
        """The coordinate a sweep plots.

        Parameters
        ----------
        text : str or None
            ``tilt:BODY[:eK]``, ``roll:BODY``, ``pitch:BODY``, ``yaw:BODY`` or ``R:BODY[r][c]`` (None: the
            tilt of the first body).
        body_names : list of str
            The system's bodies.

        Returns
        -------
        Coordinate
            The coordinate.

        Raises
        ------
        ValueError
            For an unknown coordinate or body.
        """
        text = (text or f"tilt:{body_names[0]}").strip()
        m = _COORD.fullmatch(text)
        if m is None:
            raise ValueError(
                f"unknown coordinate {text!r}; expected tilt:BODY[:eK], roll:BODY, pitch:BODY, "
                "yaw:BODY or R:BODY[r][c]"
            )
        name = m["body"] or body_names[0]
        if name not in body_names:
            raise ValueError(f"coordinate {text!r}: no body named {name!r} (bodies: {', '.join(body_names)})")
        body, rest = body_names.index(name), m["rest"]
        if m["kind"] == "tilt":
            axis = re.fullmatch(r"(:e(?P<k>[123]))?", rest)
            if axis is None:
                raise ValueError(f"coordinate {text!r}: expected tilt:BODY or tilt:BODY:e1|e2|e3")
            return cls(text, "tilt", body, int(axis["k"] or 1) - 1)
        if m["kind"] == "R":
            rc = re.fullmatch(r"\[([012])\]\[([012])\]", rest)
            if rc is None:
                raise ValueError(f"coordinate {text!r}: expected R:BODY[r][c] with r, c in 0..2")
            return cls(text, "R", body, int(rc[1]), int(rc[2]))
        if rest:
            raise ValueError(f"coordinate {text!r}: unexpected {rest!r}")
        return cls(text, m["kind"], body)

    @property
    def unit(self) -> str:
        return "" if self.kind == "R" else "deg"

    def __call__(self, rotations: np.ndarray) -> np.ndarray:
        R = np.asarray(rotations, float).reshape(-1, *np.shape(rotations)[-3:])[:, self.body]
        if self.kind == "tilt":
            return np.degrees(np.arccos(np.clip(R[:, 2, self.a], -1.0, 1.0)))
        if self.kind == "R":
            return R[:, self.a, self.b].copy()
        if self.kind == "yaw":
            return np.degrees(np.arctan2(R[:, 1, 0], R[:, 0, 0]))
        if self.kind == "pitch":
            return np.degrees(np.arcsin(np.clip(-R[:, 2, 0], -1.0, 1.0)))
        return np.degrees(np.arctan2(R[:, 2, 1], R[:, 2, 2]))  # roll


# ------------------------------------------------------------------------------------------ Newton
def gradient(system: System, rotations: np.ndarray) -> np.ndarray:
    """The torque residual in orbit axes, flattened per tuple.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Attitude tuples (m, n, 3, 3).

    Returns
    -------
    numpy.ndarray
        (m, 3n).
    """
    t = torques(system, rotations)
    return np.einsum("mixy,miy->mix", rotations, t).reshape(len(rotations), -1)


def _rotate(rotations: np.ndarray, phi: np.ndarray) -> np.ndarray:
    n = rotations.shape[1]
    return so3.exp(phi.reshape(-1, n, 3)) @ rotations


def _step(w: np.ndarray, V: np.ndarray, g: np.ndarray) -> np.ndarray:
    """−γ⁺ g with γ = V diag(w) Vᵀ, leaving out the (structural) zero modes."""
    scale = np.abs(w).max(axis=-1, keepdims=True)
    inv = np.where(np.abs(w) > ZERO_RTOL * scale, 1.0 / np.where(w == 0, 1.0, w), 0.0)
    return -np.einsum("mab,mb->ma", V, inv * np.einsum("mba,mb->ma", V, g))


@dataclass(frozen=True)
class Spectrum:
    """γ at a set of equilibria, with what the checks need."""

    alpha: np.ndarray
    beta: np.ndarray
    gamma: np.ndarray
    w: np.ndarray  # eigenvalues of γ, ascending (m, 3n)
    V: np.ndarray  # eigenvectors (m, 3n, 3n)

    @classmethod
    def at(cls, system: System, rotations: np.ndarray) -> Spectrum:
        """α, β, γ and γ's eigen-decomposition at attitude tuples.

        Parameters
        ----------
        system : System
            The system.
        rotations : numpy.ndarray
            Attitude tuples (m, n, 3, 3).

        Returns
        -------
        Spectrum
            Batched over the tuples.
        """
        from nbody_eq.stability import linearise

        if len(rotations) == 0:
            m = 3 * system.n
            e = np.zeros((0, m, m))
            return cls(e, e, e, np.zeros((0, m)), e)
        alpha, beta, gamma = linearise(system, rotations)
        w, V = np.linalg.eigh(gamma)
        return cls(alpha, beta, gamma, w, V)

    @property
    def scale(self) -> np.ndarray:
        return np.maximum(np.abs(self.w).max(axis=-1), np.finfo(float).tiny)

    @property
    def zeros(self) -> np.ndarray:
        return (np.abs(self.w) <= ZERO_RTOL * self.scale[:, None]).sum(axis=-1)

    @property
    def negative(self) -> np.ndarray:
        return (self.w < -ZERO_RTOL * self.scale[:, None]).sum(axis=-1)

    @property
    def smallest(self) -> np.ndarray:
        """The smallest |eigenvalue| that is not a structural zero, relative to the largest."""
        a = np.abs(self.w) / self.scale[:, None]
        a = np.where(a <= ZERO_RTOL, np.inf, a)
        return a.min(axis=-1) if a.shape[-1] else np.zeros(len(a))

    def take(self, idx: np.ndarray) -> Spectrum:
        """The spectra of some tuples.

        Parameters
        ----------
        idx : numpy.ndarray
            Indices or a mask.

        Returns
        -------
        Spectrum
            Those rows.
        """
        return Spectrum(self.alpha[idx], self.beta[idx], self.gamma[idx], self.w[idx], self.V[idx])


def correct(
    system: System, start: np.ndarray, chord: Spectrum | None
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton's corrector: chord iterations with ``chord`` (γ at the last accepted points), then full
    Newton for the tuples the chord did not settle.  An iteration ends when its correction is below
    ``STEP_TOL``; a tuple has converged when its relative residual of (2.3-1) is then below ``TRACK_TOL``.

    Parameters
    ----------
    system : System
        The system at the new parameter value.
    start : numpy.ndarray
        Predicted tuples (m, n, 3, 3).
    chord : Spectrum or None
        The spectra the chord iterations use (None: full Newton only).

    Returns
    -------
    tuple of numpy.ndarray
        (rotations, converged mask, first correction in rad).
    """
    R = start.copy()
    m = len(R)
    first = np.zeros(m)
    if m == 0:
        return R, np.zeros(0, dtype=bool), first
    settled = np.zeros(m, dtype=bool)
    bad = np.zeros(m, dtype=bool)
    if chord is not None:
        prev = np.full(m, np.inf)
        for it in range(CHORD_ITERATIONS):
            act = np.flatnonzero(~settled & ~bad)
            if len(act) == 0:
                break
            phi = _step(chord.w[act], chord.V[act], gradient(system, R[act]))
            size = np.linalg.norm(phi.reshape(len(act), -1, 3), axis=-1).max(axis=-1)
            if it == 0:
                first[act] = size
            slow = (size > CONTRACTION * prev[act]) & (size > STEP_TOL)
            bad[act[slow]] = True
            ok = act[~slow]
            R[ok] = _rotate(R[ok], phi[~slow])
            prev[ok] = size[~slow]
            settled[ok[size[~slow] <= STEP_TOL]] = True
    done = np.zeros(m, dtype=bool)
    if settled.any():
        idx = np.flatnonzero(settled)
        done[idx] = relative_residual(system, R[idx]) < TRACK_TOL
    rest = np.flatnonzero(~done)
    if len(rest):  # full Newton from the predictor for what the chord did not settle
        R[rest] = start[rest]
        prev = np.full(len(rest), np.inf)
        alive = np.ones(len(rest), dtype=bool)
        fin = np.zeros(len(rest), dtype=bool)
        for it in range(NEWTON_ITERATIONS):
            act = np.flatnonzero(alive & ~fin)
            if len(act) == 0:
                break
            idx = rest[act]
            spec = Spectrum.at(system, R[idx])
            phi = _step(spec.w, spec.V, gradient(system, R[idx]))
            size = np.linalg.norm(phi.reshape(len(idx), -1, 3), axis=-1).max(axis=-1)
            if it == 0:
                first[idx] = size
            slow = (size > CONTRACTION * prev[act]) & (size > STEP_TOL)
            alive[act[slow]] = False
            ok = ~slow
            R[idx[ok]] = _rotate(R[idx[ok]], phi[ok])
            prev[act[ok]] = size[ok]
            fin[act[ok & (size <= STEP_TOL)]] = True
        idx = rest[fin]
        if len(idx):
            done[idx] = relative_residual(system, R[idx]) < TRACK_TOL
    drift = np.abs(np.einsum("mixy,mixz->miyz", R, R) - np.eye(3)).max(axis=(1, 2, 3))
    fix = done & (drift > ORTHONORMAL_DRIFT)
    if fix.any():  # keep round-off from accumulating over a sweep
        R[fix] = so3.nearest_rotation(R[fix])
    return R, done, first


# ------------------------------------------------------------------------------------------ branches
@dataclass(frozen=True)
class Branches:
    """A set of equilibria being followed, at one parameter value."""

    rotations: np.ndarray  # (m, n, 3, 3)
    spectrum: Spectrum
    zeros0: np.ndarray  # structural zero modes of each branch (from its anchor)
    negative0: np.ndarray  # Morse index of each branch (from its anchor)
    previous: np.ndarray | None = None  # attitudes at the previous accepted value (secant predictor)
    last_step: float = 0.0  # the parameter step that led here
    feats: np.ndarray | None = None  # class invariants at ``rotations``
    moved: np.ndarray | None = None  # how far each branch's invariants moved since the last full check
    gap: float = 0.0  # the smallest distance between two branches' invariants at that check

    @classmethod
    def start(cls, system: System, rotations: np.ndarray) -> Branches:
        """Branches starting at solved equilibria.

        Parameters
        ----------
        system : System
            The system at the start.
        rotations : numpy.ndarray
            Its equilibria (m, n, 3, 3).

        Returns
        -------
        Branches
            With their spectra, Morse data and invariants.
        """
        R = np.asarray(rotations, float).reshape(-1, system.n, 3, 3)
        spec = Spectrum.at(system, R)
        f = features(system, R)
        return cls(R, spec, spec.zeros, spec.negative, feats=f, moved=np.zeros(len(R)), gap=nearest_gap(f))

    def take(self, idx: np.ndarray) -> Branches:
        """Some of the branches.

        Parameters
        ----------
        idx : numpy.ndarray
            Indices or a mask.

        Returns
        -------
        Branches
            Those branches.
        """
        f = None if self.feats is None else self.feats[idx]
        return Branches(
            self.rotations[idx],
            self.spectrum.take(idx),
            self.zeros0[idx],
            self.negative0[idx],
            None if self.previous is None else self.previous[idx],
            self.last_step,
            f,
            None if f is None else np.zeros(len(idx)),
            0.0 if f is None else nearest_gap(f),
        )

    def __len__(self) -> int:
        return len(self.rotations)


@dataclass(frozen=True)
class StepFailure:
    """Why a step could not be accepted, for which branches, and where: its last sub-step (after the
    halvings) ran from ``reached`` — where the branches returned with the failure are — to
    ``failed_at``."""

    lost: np.ndarray  # indices of the branches that failed
    reason: str
    reached: float = float("nan")
    failed_at: float = float("nan")


def _check(
    system: System,
    old: Branches,
    R: np.ndarray,
    conv: np.ndarray,
    first: np.ndarray,
    spec: Spectrum,
    strict: bool = True,
) -> tuple[np.ndarray, list[str], tuple]:
    """Per-branch failure mask of a candidate step and the reasons (one phrase per kind)."""
    reasons = []
    fail = ~conv
    if fail.any():
        reasons.append(f"Newton did not converge for {int(fail.sum())} branch(es)")
    far = conv & (first > MAX_CORRECTION)
    if far.any():
        reasons.append(f"{int(far.sum())} branch(es) needed a Newton correction above {MAX_CORRECTION} rad")
    moved = conv & (so3.angle_between(old.rotations, R).max(axis=-1) > MAX_STEP)
    if moved.any():
        reasons.append(f"{int(moved.sum())} branch(es) turned by more than {MAX_STEP} rad in one step")
    fail |= far | moved
    ok = ~fail
    zeros, neg, small = spec.zeros, spec.negative, spec.smallest
    index = ok & ((zeros != old.zeros0) | (neg != old.negative0))
    near = ok & ~index & (small < SING_RTOL)
    if not strict:  # following a branch through a change of its Morse index on purpose
        index[:] = False
        near[:] = False
    if index.any():
        reasons.append(
            f"the Morse index (negative eigenvalues of γ) changed on {int(index.sum())} "
            "branch(es): a fold or branch point was crossed"
        )
    if near.any():
        reasons.append(
            f"γ is nearly singular on {int(near.sum())} branch(es) (smallest |eigenvalue| "
            f"{float(small[near].min()):.2e} of the largest): close to a fold or branch point"
        )
    fail |= index | near
    f = features(system, R)
    moved = old.moved + np.linalg.norm(f - old.feats, axis=1) if old.feats is not None else None
    tol = MATCH_TOL * np.sqrt(f.shape[1])
    if moved is not None and 2.0 * float(moved.max(initial=0.0)) < old.gap - tol:
        together = np.zeros(len(R), dtype=bool)  # no two branches can have come within tol of each other
        book = (f, moved, old.gap)
    else:
        together = merged(f) & ~fail
        book = (f, np.zeros(len(R)), nearest_gap(f))
    if together.any():
        reasons.append(f"{int(together.sum())} branches ran into one another")
    return fail | together, reasons, book


def advance(
    old: Branches, p_from: float, p_to: float, build, depth: int = 0, *, strict: bool = True
) -> tuple[Branches, StepFailure | None]:
    """Follow every branch from ``p_from`` to ``p_to``, halving the step when it fails.

    Parameters
    ----------
    old : Branches
        The branches at ``p_from``.
    p_from, p_to : float
        The parameter values.
    build : callable
        ``build(p)`` gives the System at p.
    depth : int
        Halvings so far (at most MAX_HALVINGS).
    strict : bool
        False lets a branch change its Morse index or pass close to a singular γ (locating a stability
        change on purpose).

    Returns
    -------
    tuple
        The branches at ``p_to`` and None, or the last accepted branches and the StepFailure.
    """
    system = build(p_to)
    R0 = old.rotations
    if len(old) == 0:
        return old, None
    pred = R0
    if old.previous is not None and old.last_step != 0.0:
        ratio = (p_to - p_from) / old.last_step
        inc = so3.log(R0 @ np.swapaxes(old.previous, -1, -2))  # orbit-frame increment of the last step
        pred = so3.exp(ratio * inc) @ R0
    R, conv, first = correct(system, pred, old.spectrum)
    R = np.where(conv[:, None, None, None], R, R0)
    spec = Spectrum.at(system, R)
    fail, reasons, (f, moved, gap) = _check(system, old, R, conv, first, spec, strict)
    if not fail.any():
        return Branches(R, spec, old.zeros0, old.negative0, R0, p_to - p_from, f, moved, gap), None
    structural = not (~conv).any() and not any(
        "Newton" in r or "turned" in r or "ran into" in r for r in reasons
    )
    if depth >= MAX_HALVINGS or (structural and depth >= 1):  # halving cannot undo a change of index
        return old, StepFailure(np.flatnonzero(fail), "; ".join(reasons), p_from, p_to)
    mid = 0.5 * (p_from + p_to)
    half, failure = advance(old, p_from, mid, build, depth + 1, strict=strict)
    if failure is not None:
        return half, failure
    return advance(half, mid, p_to, build, depth + 1, strict=strict)


def follow(
    old: Branches, p_from: float, p_to: float, build, *, strict: bool = True
) -> tuple[Branches, np.ndarray]:
    """Like :func:`advance`, but for linking two solved samples: branches that fail are dropped instead of
    failing the step (the others go on from the start of the sub-step that failed).

    Parameters
    ----------
    old : Branches
        The branches at ``p_from``.
    p_from, p_to : float
        The parameter values.
    build : callable
        ``build(p)`` gives the System at p.
    strict : bool
        As for :func:`advance`.

    Returns
    -------
    tuple
        The surviving branches and their indices into ``old``.
    """
    keep = np.arange(len(old))
    current, p = old, p_from
    for _ in range(4):
        new, failure = advance(current, p, p_to, build, strict=strict)
        if failure is None:
            return new, keep
        alive = np.setdiff1d(np.arange(len(current)), failure.lost)
        keep = keep[alive]
        current, p = new.take(alive), failure.reached  # the others go on from where the step failed
        if len(current) == 0:
            break
    return old.take(np.zeros(0, dtype=int)), keep[:0]


# ------------------------------------------------------------------------------------------ verdicts
def plain_joints(system: System) -> bool:
    """Ball joints without springs or dampers: the configured verdict is the ball-joint verdict of γ, α, β,
    so the cheap Kelvin–Tait–Chetaev shortcut applies.

    Parameters
    ----------
    system : System
        The system.

    Returns
    -------
    bool
        Whether every joint is such.
    """
    return all(j.type == "ball" and not any(j.stiffness) and not any(j.damping) for j in system.joints)


def verdicts(
    system: System,
    rotations: np.ndarray,
    spec: Spectrum,
    witness: np.ndarray | None = None,
    *,
    with_witness: bool = False,
):
    """Verdict codes (index into VERDICTS) of tracked equilibria, for the system as configured.

    With plain ball joints and a regular γ the cheap criteria decide: γ positive definite -> stable
    (Kelvin–Tait–Chetaev); an odd number of negative eigenvalues -> unstable; an even, non-zero number
    and det(λ²α + λβ + γ) < 0 at some real λ > 0 -> unstable (the determinant is positive at 0 and at
    infinity, so there is a real positive root).  Only the rest need the gyroscopic pencil
    (:func:`nbody_eq.stability.classify`).  Otherwise every equilibrium goes to
    :func:`nbody_eq.stability.assess_as_configured`.

    Parameters
    ----------
    system : System
        The system.
    rotations : numpy.ndarray
        Equilibria (m, n, 3, 3).
    spec : Spectrum
        Their spectra.
    witness : numpy.ndarray, optional
        Each branch's λ from the previous sample, tried first.
    with_witness : bool
        Whether the witnesses are returned too.

    Returns
    -------
    numpy.ndarray or tuple
        The codes; with ``with_witness``, (codes, witness).
    """
    m = len(rotations)
    out = np.full(m, UNDETERMINED, dtype=np.int8)
    wit = np.full(m, np.nan)
    if m == 0:
        return (out, wit) if with_witness else out
    classify = None
    if plain_joints(system):
        try:
            from nbody_eq.stability import classify
        except ImportError:  # pragma: no cover - the stability module changed
            classify = None
    if classify is None or (spec.zeros > 0).any():
        from nbody_eq.stability import assess_as_configured

        out = np.array(
            [VERDICTS.index(str(v.verdict)) for v in assess_as_configured(system, rotations)], dtype=np.int8
        )
        return (out, wit) if with_witness else out
    neg = spec.negative
    out[neg == 0] = STABLE
    out[neg % 2 == 1] = UNSTABLE
    need = np.flatnonzero((neg > 0) & (neg % 2 == 0))
    if len(need):
        a, b, g = spec.alpha[need], spec.beta[need], spec.gamma[need]
        trials = []
        if witness is not None:
            trials.append(witness[need])
        mean = np.trace(a, axis1=-2, axis2=-1) / a.shape[-1]
        w = spec.w[need]
        for f in (0.3, 0.6, 1.0):
            for j in range(min(4, w.shape[1])):
                trials.append(f * np.sqrt(np.maximum(-w[:, j], 0.0) / mean))
        found = np.full(len(need), np.nan)
        for lam in trials:
            open_ = np.isnan(found) & np.isfinite(lam) & (lam > 0)
            if not open_.any():
                continue
            lo = lam[open_][:, None, None]
            sign, _ = np.linalg.slogdet(lo * lo * a[open_] + lo * b[open_] + g[open_])
            hit = np.flatnonzero(open_)[sign < 0]
            found[hit] = lam[hit]
            if not np.isnan(found).any():
                break
        cert = ~np.isnan(found)
        out[need[cert]] = UNSTABLE
        wit[need] = found
        rest = need[~cert]
        if len(rest):
            out[rest] = _pencil_verdicts(spec.alpha[rest], spec.beta[rest], spec.gamma[rest], classify)
    return (out, wit) if with_witness else out


def _pencil_verdicts(alpha: np.ndarray, beta: np.ndarray, gamma: np.ndarray, classify) -> np.ndarray:
    """Gyroscopic / unstable / undetermined from the roots of det(λ²α + λβ + γ) (the last step of
    :func:`nbody_eq.stability.classify`, whose cheaper criteria have already been tried)."""
    try:
        from nbody_eq.stability import axis_test, pencil_eigenvalues
    except ImportError:  # pragma: no cover - the stability module changed
        return np.array([VERDICTS.index(r["verdict"]) for r in classify(alpha, beta, gamma)], dtype=np.int8)
    status, _, _ = axis_test(pencil_eigenvalues(alpha, beta, gamma))
    return np.choose(status, [GYROSCOPIC, UNSTABLE, UNDETERMINED]).astype(np.int8)
