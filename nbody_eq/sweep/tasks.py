"""The units of work a sweep farms out (to this process, local processes or a Dask cluster): a full
solve of one sample, and the tracking of the samples between two solved ones.  Both are plain
functions of frozen, picklable inputs that never raise: every failure is part of their result."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from nbody_eq.sweep import track
from nbody_eq.sweep.parameters import Parameter, sample_system

FAMILY_ORDER = ("single-body", "planar-x1x2", "planar-x1x3", "planar-x2x3", "collinear", "spatial")


@dataclass(frozen=True)
class Problem:
    """What every task needs to build the system of any parameter value."""

    raw: dict  # the parsed YAML mapping of the file
    source: str
    params: tuple[Parameter, ...]
    seed: int = 0
    spatial: bool | None = None
    coordinate: str | None = None  # Coordinate text (None: the default)
    proof_budget: int | None = None  # boxes of the as-built proof of completeness (None: its default)

    def system(self, values: Sequence[float]):
        """The system at one sample.

        Parameters
        ----------
        values : sequence of float
            One value per swept parameter.

        Returns
        -------
        System
            The file's system with those values set.
        """
        return sample_system(self.raw, self.source, self.params, values)

    def coordinate_of(self, system) -> track.Coordinate:
        """The coordinate the sweep plots, resolved against a system's bodies.

        Parameters
        ----------
        system : System
            A system of the sweep.

        Returns
        -------
        Coordinate
            The parsed coordinate (default: the tilt of the first body).
        """
        return track.Coordinate.parse(self.coordinate, [b.name for b in system.bodies])


@dataclass(frozen=True)
class Solution:
    """A full solve of one parameter vector (a sample, or a bisection point)."""

    values: tuple[float, ...]
    status: str  # ok | incomplete | invalid | failed
    error: str | None = None
    complete: bool = False
    diagnostics: tuple[str, ...] = ()
    rotations: np.ndarray = field(default_factory=lambda: np.zeros((0, 1, 3, 3)))
    ids: tuple[str, ...] = ()
    families: tuple[tuple[str, ...], ...] = ()
    verdicts: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int8))
    negative: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=int))
    coordinate: np.ndarray = field(default_factory=lambda: np.zeros(0))  # the chosen coordinate per class

    @property
    def usable(self) -> bool:
        """Solved and certified complete: its classes are the whole solution set."""
        return self.status == "ok"

    @property
    def total(self) -> int:
        return len(self.ids)

    def family_counts(self) -> dict[str, int]:
        """Classes per family.

        Returns
        -------
        dict
            Family name -> count, in FAMILY_ORDER.
        """
        return {f: sum(f in fams for fams in self.families) for f in FAMILY_ORDER}

    def verdict_counts(self) -> dict[str, int]:
        """Classes per verdict.

        Returns
        -------
        dict
            Verdict -> count, in VERDICTS order.
        """
        return verdict_counts(self.verdicts)

    def signature(self) -> tuple[int, ...]:
        """What a count event changes: the number of classes in all and per family.

        Returns
        -------
        tuple of int
            (total, per family in FAMILY_ORDER).
        """
        return (self.total, *self.family_counts().values())


def verdict_counts(codes: np.ndarray) -> dict[str, int]:
    """How many of each verdict a batch of verdict codes holds.

    Parameters
    ----------
    codes : numpy.ndarray
        Verdict codes (indices into VERDICTS).

    Returns
    -------
    dict
        Verdict -> count, every verdict present.
    """
    counts = np.bincount(np.asarray(codes, dtype=int), minlength=len(track.VERDICTS))
    return {v: int(c) for v, c in zip(track.VERDICTS, counts, strict=True)}


def solve_values(problem: Problem, values: Sequence[float]) -> Solution:
    """Solve the system at ``values`` from scratch with :func:`nbody_eq.solve` (never raises).

    Parameters
    ----------
    problem : Problem
        The sweep's problem.
    values : sequence of float
        The sample's parameter values.

    Returns
    -------
    Solution
        The classes, or the failure and why.
    """
    from nbody_eq.equilibria.enumerate import solve
    from nbody_eq.errors import ConfigError, NbodyEqError

    values = tuple(float(v) for v in values)
    try:
        system = problem.system(values)
    except ConfigError as exc:
        return Solution(values, "invalid", str(exc))
    try:
        result = solve(system, seed=problem.seed, spatial=problem.spatial, stability=True,
                       proof_budget=problem.proof_budget)
        R = np.array([e.rotations for e in result.equilibria], float).reshape(-1, system.n, 3, 3)
        coord = problem.coordinate_of(system)
        return Solution(
            values,
            # a sample's `complete` speaks of the families searched at every sample (docs/sweep.md)
            "ok" if result.complete_searched else "incomplete",
            None,
            bool(result.complete_searched),
            tuple(result.diagnostics),
            R,
            tuple(e.id for e in result.equilibria),
            tuple(tuple(e.families) for e in result.equilibria),
            np.array([track.VERDICTS.index(str(e.verdict)) for e in result.equilibria], dtype=np.int8),
            np.array([e.stability.negative_modes for e in result.equilibria], dtype=int),
            coord(R),
        )
    except NbodyEqError as exc:
        return Solution(values, "failed", str(exc))
    except MemoryError:
        return Solution(values, "failed", "out of memory while solving")
    except Exception as exc:  # noqa: BLE001 - one sample's failure must not lose the sweep
        return Solution(
            values, "failed", f"numerical failure while solving ({exc.__class__.__name__}: {exc})"
        )


# ------------------------------------------------------------------------------------------ tracking
@dataclass(frozen=True)
class Tracked:
    """The tracked equilibria at one interior sample, in the order of the start anchor's classes."""

    coordinate: np.ndarray
    verdicts: np.ndarray


@dataclass(frozen=True)
class Interval:
    """The samples ``a`` < ``b`` of one line, both solved: the line's parameter vectors from a to b."""

    a: int
    b: int
    values: tuple[tuple[float, ...], ...]  # parameter vectors of samples a..b
    axis: int  # which parameter varies along the line
    start: Solution
    end: Solution
    certify: bool  # track the interior (False: only link the end classes, e.g. without tracking)


@dataclass(frozen=True)
class Partial:
    """What a forward pass that failed at sample s had accepted up to s−1 (which is then solved from
    scratch): the tracked samples a+1..s−2 and the tracked classes at s−1, to be certified against
    that solve without tracking again."""

    a: int
    b: int  # = s − 1
    interior: tuple[Tracked, ...]
    rotations: np.ndarray
    verdicts: np.ndarray


@dataclass(frozen=True)
class IntervalOutcome:
    """What tracking an interval gave.

    ``status``: ``certified`` — every interior sample tracked and the tracked set at b equals b's
    solution set (``link``: start class -> end class, a bijection); ``linked`` — no interior samples
    (or not tracked); ``link`` maps the start classes that could be continued to b (−1 otherwise);
    ``failed`` — tracking could not be certified; ``split`` lists the samples to solve from scratch."""

    a: int
    b: int
    status: str
    link: tuple[int, ...] = ()
    interior: tuple[Tracked, ...] = ()
    split: tuple[int, ...] = ()
    reason: str | None = None
    partial: Partial | None = None


def track_interval(problem: Problem, job: Interval) -> IntervalOutcome:
    """Track the start anchor's classes through the interior samples and certify them against the end
    anchor (never raises; a failure names the samples to re-solve).

    Certification (docs/sweep.md): both anchors solved and complete; forward continuation accepted at
    every interior sample (:func:`track.advance`); at b the tracked classes equal b's classes one-to-one,
    with the same families and verdicts.  When the forward pass fails at sample s, s−1 and s are
    re-solved; when it reaches b but the sets differ, a backward pass from b looks for the sample where
    b's classes stop continuing (an equilibrium born inside the interval); failing that, the middle
    sample is re-solved.

    Parameters
    ----------
    problem : Problem
        The sweep's problem.
    job : Interval
        The interval between two solved anchors and its interior samples.

    Returns
    -------
    IntervalOutcome
        The tracked samples, or the samples to re-solve.
    """
    try:
        return _track_interval(problem, job)
    except Exception as exc:  # noqa: BLE001 - a failure here must only cost re-solves
        mid = (job.a + job.b) // 2
        split = (mid,) if job.b - job.a > 1 else ()
        return IntervalOutcome(
            job.a,
            job.b,
            "failed" if split else "linked",
            tuple([-1] * job.start.total),
            split=split,
            reason=f"tracking raised {exc.__class__.__name__}: {exc}",
        )


def _builder(problem: Problem, job: Interval, base: tuple[float, ...]):
    cache: dict[float, object] = {}

    def build(p: float):
        if p not in cache:
            values = list(base)
            values[job.axis] = p
            if len(cache) > 64:
                cache.clear()
            cache[p] = problem.system(values)
        return cache[p]

    return build


def _line(job: Interval) -> np.ndarray:
    return np.array([v[job.axis] for v in job.values])


def _link(problem: Problem, job: Interval) -> IntervalOutcome:
    """Continue the start classes to b and match them with b's classes (no certification)."""
    s, e = job.start, job.end
    if not (s.status in ("ok", "incomplete") and e.status in ("ok", "incomplete")) or s.total == 0:
        return IntervalOutcome(job.a, job.b, "linked", tuple([-1] * s.total))
    p = _line(job)
    build = _builder(problem, job, job.values[0])
    start = track.Branches.start(build(p[0]), s.rotations)
    here, keep = start, np.arange(s.total)
    for k in range(1, len(p)):
        here, kept = track.follow(here, p[k - 1], p[k], build, strict=False)
        keep = keep[kept]
    link = -np.ones(s.total, dtype=int)
    sys_b = build(p[-1])
    link[keep] = track.match(track.features(sys_b, here.rotations), track.features(sys_b, e.rotations))
    return IntervalOutcome(job.a, job.b, "linked", tuple(int(x) for x in link))


def _track_interval(problem: Problem, job: Interval) -> IntervalOutcome:
    a, b = job.a, job.b
    if b - a == 1 or not job.certify:
        return _link(problem, job)
    s, e = job.start, job.end
    if not (s.usable and e.usable):
        return IntervalOutcome(
            a,
            b,
            "failed",
            tuple([-1] * s.total),
            split=((a + b) // 2,),
            reason="an end of the interval is not a complete solve",
        )
    p = _line(job)
    build = _builder(problem, job, job.values[0])
    branches = track.Branches.start(build(p[0]), s.rotations)
    interior: list[Tracked] = []
    witness = None
    codes = s.verdicts
    for k in range(1, len(p)):
        before, before_codes = branches, codes
        branches, failure = track.advance(branches, p[k - 1], p[k], build)
        if failure is not None:
            at = a + k
            split = tuple(x for x in (at - 1, at) if a < x < b)
            partial = None
            if at - 1 > a + 1:  # what was accepted up to at-1 is certified later against its solve
                partial = Partial(a, at - 1, tuple(interior[:-1]), before.rotations, before_codes)
            return IntervalOutcome(
                a, b, "failed", split=split, reason=f"sample {at}: {failure.reason}", partial=partial
            )
        system = build(p[k])
        codes, witness = track.verdicts(
            system, branches.rotations, branches.spectrum, witness, with_witness=True
        )
        if k < len(p) - 1:
            interior.append(Tracked(problem.coordinate_of(system)(branches.rotations), codes))
    sys_b = build(p[-1])
    link = track.match(track.features(sys_b, branches.rotations), track.features(sys_b, e.rotations))
    why = _mismatch(s, e, link, codes)
    if why is None:
        return IntervalOutcome(a, b, "certified", tuple(int(x) for x in link), tuple(interior))
    # backward: where do b's classes stop continuing?
    back = track.Branches.start(sys_b, e.rotations)
    for k in range(len(p) - 2, -1, -1):
        back, failure = track.advance(back, p[k + 1], p[k], build)
        if failure is not None:
            at = a + k
            split = tuple(x for x in (at, at + 1) if a < x < b)
            return IntervalOutcome(
                a,
                b,
                "failed",
                split=split,
                reason=f"at b: {why}; backward from b: sample {at}: {failure.reason}",
            )
    return IntervalOutcome(
        a,
        b,
        "failed",
        split=((a + b) // 2,),
        reason=f"at b: {why}; the backward pass found no failure either",
    )


def _mismatch(s: Solution, e: Solution, link: np.ndarray, codes: np.ndarray) -> str | None:
    """Why the tracked classes at b are not exactly b's classes (None: they are)."""
    if s.total != e.total:
        return f"{s.total} classes tracked from a, {e.total} solved at b"
    if (link < 0).any() or len(set(link.tolist())) != len(link):
        return f"{int((link < 0).sum())} tracked class(es) match no class solved at b"
    fam = [s.families[i] != e.families[j] for i, j in enumerate(link)]
    if any(fam):
        return f"{sum(fam)} tracked class(es) changed family"
    diff = codes != e.verdicts[link]
    if diff.any():
        return f"{int(diff.sum())} tracked verdict(s) differ from the solved ones at b"
    return None


def certify_partial(problem: Problem, job: Interval, partial: Partial) -> IntervalOutcome:
    """Certify a failed forward pass's accepted part against the solve at its end (never raises); when
    that fails, track the interval again (which then runs the backward pass).

    Parameters
    ----------
    problem : Problem
        The sweep's problem.
    job : Interval
        The interval.
    partial : Partial
        The forward pass's accepted part.

    Returns
    -------
    IntervalOutcome
        The tracked samples, or the samples to re-solve.
    """
    try:
        e = job.end
        if job.start.usable and e.usable:
            system = problem.system(job.values[-1])
            link = track.match(track.features(system, partial.rotations), track.features(system, e.rotations))
            if _mismatch(job.start, e, link, partial.verdicts) is None:
                return IntervalOutcome(
                    job.a, job.b, "certified", tuple(int(x) for x in link), partial.interior
                )
    except Exception:  # noqa: BLE001 - fall back to tracking again
        pass
    return track_interval(problem, job)
