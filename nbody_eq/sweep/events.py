"""Events of a one-parameter sweep, located between two neighbouring samples by bisection on the
parameter to a stated tolerance:

- **count events** (folds, pitchforks, other bifurcations): the number of classes (in all or in some
  family) differs between the samples.  Bisection with full solves: the middle of the bracket is
  solved from scratch and replaces the end with the same counts (a third set of counts means several
  events: both halves are bisected).  The final bracket's ends are both solved from scratch, so each
  event is confirmed by solves just either side of it.  Its kind comes from continuing the classes
  below across the bracket: a surviving class whose Morse index changes makes it a pitchfork.
- **stability events**: the same counts, but classes change verdict.  The classes solved at the lower
  sample are continued to the upper one; each whose verdict changes is bisected by continuation (Newton
  from the nearer side, verdict as configured).  Classes changing at the same parameter (within the
  tolerance: symmetric images) form one event, confirmed by full solves at its bracket ends.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from nbody_eq.sweep import track
from nbody_eq.sweep.records import Counts, Event, SampleRecord
from nbody_eq.sweep.tasks import Problem, Solution, solve_values

MAX_SPLITS = 6  # nested bisections when a bracket holds several events
MAX_BISECTIONS = 60


@dataclass(frozen=True)
class Gap:
    """Two neighbouring samples to look between."""

    kind: str  # count | stability
    between: tuple[int, int]
    lo: float
    hi: float
    below: Counts
    above: Counts
    tolerance: float


def _counts(sol: Solution) -> Counts:
    return Counts.of(sol.total, sol.family_counts(), sol.verdict_counts())


def count_events(problem: Problem, gap: Gap) -> tuple[Event, ...]:
    """Bisect a count change with full solves (never raises)."""
    try:
        return tuple(
            _bisect_counts(
                problem, gap, gap.lo, gap.hi, None, None, gap.below.signature(), gap.above.signature(), 0
            )
        )
    except Exception as exc:  # noqa: BLE001
        return (_unlocated("bifurcation", gap, exc),)


def _bisect_counts(
    problem: Problem,
    gap: Gap,
    lo: float,
    hi: float,
    sol_lo: Solution | None,
    sol_hi: Solution | None,
    sig_lo: tuple,
    sig_hi: tuple,
    depth: int,
) -> list[Event]:
    note = None
    for _ in range(MAX_BISECTIONS):
        if abs(hi - lo) <= gap.tolerance:
            break
        mid = 0.5 * (lo + hi)
        s = solve_values(problem, (mid,))
        if not s.usable:
            note = f"bisection stopped: the solve at {mid:.12g} is {s.status}"
            break
        sig = s.signature()
        if sig == sig_lo:
            lo, sol_lo = mid, s
        elif sig == sig_hi:
            hi, sol_hi = mid, s
        elif depth < MAX_SPLITS:
            return _bisect_counts(problem, gap, lo, mid, sol_lo, s, sig_lo, sig, depth + 1) + _bisect_counts(
                problem, gap, mid, hi, s, sol_hi, sig, sig_hi, depth + 1
            )
        else:
            note = "several events closer together than the bisection could separate"
            break
    sol_lo = sol_lo if sol_lo is not None else solve_values(problem, (lo,))
    sol_hi = sol_hi if sol_hi is not None else solve_values(problem, (hi,))
    below, above = _counts(sol_lo), _counts(sol_hi)
    confirmed = (
        sol_lo.usable
        and sol_hi.usable
        and sol_lo.signature() == sig_lo
        and sol_hi.signature() == sig_hi
        and sig_lo != sig_hi
    )
    if not confirmed and note is None:
        note = "the solves at the bracket ends do not show the change of the neighbouring samples"
    kind = _kind(problem, sol_lo, sol_hi, lo, hi) if confirmed else "bifurcation"
    return [
        Event(kind, 0.5 * (lo + hi), (lo, hi), gap.tolerance, gap.between, below, above, confirmed, note=note)
    ]


def _kind(problem: Problem, sol_lo: Solution, sol_hi: Solution, lo: float, hi: float) -> str:
    """fold / pitchfork / bifurcation, from the classes on both sides of a narrow bracket: each side's
    classes are corrected by Newton at the other side's parameter and matched; a matched class whose
    Morse index differs across the bracket makes it a pitchfork."""
    matched = []
    for here, there, p in ((sol_lo, sol_hi, hi), (sol_hi, sol_lo, lo)):
        system = problem.system((p,))
        R, conv, _ = track.correct(system, here.rotations, None)
        link = -np.ones(here.total, dtype=int)
        if conv.any():
            link[conv] = track.match(track.features(system, R[conv]), track.features(system, there.rotations))
        matched.append(link)
    fwd, back = matched
    index_change = any(sol_lo.negative[i] != sol_hi.negative[j] for i, j in enumerate(fwd) if j >= 0)
    lost_lo, lost_hi = int((fwd < 0).sum()), int((back < 0).sum())
    if index_change:
        return "pitchfork"
    if (lost_lo == 0) != (lost_hi == 0) and (lost_lo + lost_hi) % 2 == 0:
        return "fold"
    return "bifurcation"


def _unlocated(kind: str, gap: Gap, why: Exception | str) -> Event:
    """An event known to lie in ``gap`` that could not be located (the reason in its note)."""
    note = f"not located: {why.__class__.__name__}: {why}" if isinstance(why, Exception) else why
    return Event(kind, 0.5 * (gap.lo + gap.hi), (gap.lo, gap.hi), gap.tolerance, gap.between, gap.below,
                 gap.above, False, note=note)


# ------------------------------------------------------------------------------------------ stability
def stability_events(problem: Problem, gap: Gap) -> tuple[Event, ...]:
    """Locate the verdict changes between two samples with the same counts (never raises)."""
    try:
        return tuple(_stability_events(problem, gap))
    except Exception as exc:  # noqa: BLE001
        return (_unlocated("stability", gap, exc),)


def _state(
    problem: Problem, p: float, R: np.ndarray, p_from: float | None = None, R_from: np.ndarray | None = None
) -> tuple[np.ndarray, int] | None:
    """The class continued to ``p`` (from ``R_from`` at ``p_from``, or corrected in place) and its
    verdict code; None when it cannot be continued."""
    build = problem.system
    cache: dict = {}

    def system(x: float):
        if x not in cache:
            cache[x] = build((x,))
        return cache[x]

    if p_from is None:
        br = track.Branches.start(system(p), R[None])
    else:
        start = track.Branches.start(system(p_from), R_from[None])
        br, failure = track.advance(start, p_from, p, system, strict=False)
        if failure is not None:
            return None
    code = track.verdicts(system(p), br.rotations, br.spectrum)
    return br.rotations[0], int(code[0])


def _stability_events(problem: Problem, gap: Gap) -> list[Event]:
    sol = solve_values(problem, (gap.lo,))
    if not sol.usable:
        return [_unlocated("stability", gap, f"the solve at the lower sample is {sol.status}")]
    lo_sys = problem.system((gap.lo,))
    start = track.Branches.start(lo_sys, sol.rotations)
    v_lo = track.verdicts(lo_sys, start.rotations, start.spectrum)
    cache: dict = {}

    def system(x: float):
        if x not in cache:
            cache[x] = problem.system((x,))
        return cache[x]

    end, keep = track.follow(start, gap.lo, gap.hi, system, strict=False)
    sol_hi = solve_values(problem, (gap.hi,))
    link = -np.ones(len(keep), dtype=int)
    if sol_hi.usable and len(keep):
        link = track.match(
            track.features(system(gap.hi), end.rotations), track.features(system(gap.hi), sol_hi.rotations)
        )
    if not sol_hi.usable or (link < 0).any() or len(keep) != sol.total or sol_hi.total != sol.total:
        lost = sol.total - int((link >= 0).sum())
        return [
            Event(
                "bifurcation",
                0.5 * (gap.lo + gap.hi),
                (gap.lo, gap.hi),
                abs(gap.hi - gap.lo),
                gap.between,
                gap.below,
                gap.above,
                False,
                classes=lost,
                note=f"{lost} class(es) below do not continue to classes above (they leave the searched "
                "families, or others join them, in equal numbers); not narrowed down",
            )
        ]
    v_hi = track.verdicts(system(gap.hi), end.rotations, end.spectrum)
    changed = [(int(j), int(v_lo[j]), int(v)) for j, v in zip(keep, v_hi, strict=True) if v != v_lo[j]]
    located = []
    coord = problem.coordinate_of(lo_sys)
    for j, a, b in changed:
        lo, hi, R_lo, R_hi = gap.lo, gap.hi, start.rotations[j], end.rotations[list(keep).index(j)]
        ok = True
        for _ in range(MAX_BISECTIONS):
            if abs(hi - lo) <= gap.tolerance:
                break
            mid = 0.5 * (lo + hi)
            st = _state(problem, mid, R_lo, lo, R_lo)
            if st is None:
                st = _state(problem, mid, R_hi, hi, R_hi)
            if st is None:
                ok = False
                break
            R_mid, v = st
            if v == a:
                lo, R_lo = mid, R_mid
            else:
                hi, R_hi = mid, R_mid
        located.append((0.5 * (lo + hi), lo, hi, a, b, float(coord(R_lo[None])[0]), ok))
    located.sort()
    events: list[Event] = []
    groups: list[list] = []
    for item in located:
        if groups and item[3:5] == groups[-1][0][3:5] and item[0] - groups[-1][-1][0] <= gap.tolerance:
            groups[-1].append(item)
        else:
            groups.append([item])
    for g in groups:
        lo = min(x[1] for x in g)
        hi = max(x[2] for x in g)
        a, b = g[0][3], g[0][4]
        below, above = _counts(solve_values(problem, (lo,))), _counts(solve_values(problem, (hi,)))
        names = track.VERDICTS
        k = len(g)
        confirmed = (
            below.signature() == above.signature()
            and below.verdict(names[a]) - above.verdict(names[a]) >= k
            and above.verdict(names[b]) - below.verdict(names[b]) >= k
        )
        note = None if all(x[6] for x in g) else "a class could not be continued across the whole bracket"
        if not confirmed:
            note = (note + "; " if note else "") + "the solves at the bracket ends do not show the change"
        events.append(
            Event(
                "stability",
                0.5 * (lo + hi),
                (lo, hi),
                gap.tolerance,
                gap.between,
                below,
                above,
                confirmed,
                k,
                (names[a], names[b]),
                g[0][5],
                note,
            )
        )
    return events


# ------------------------------------------------------------------------------------------ driver
def gaps(samples: Sequence[SampleRecord], tol: float | None, rtol: float) -> list[Gap]:
    """The neighbouring pairs of usable samples between which something changes."""
    out = []
    for s, t in zip(samples, samples[1:], strict=False):
        if not (s.ok and t.ok and s.counts is not None and t.counts is not None):
            continue
        lo, hi = s.values[0], t.values[0]
        tolerance = tol if tol is not None else rtol * abs(hi - lo)
        if s.counts.signature() != t.counts.signature():
            out.append(Gap("count", (s.index, t.index), lo, hi, s.counts, t.counts, tolerance))
        elif s.counts.verdicts != t.counts.verdicts or _branch_change(s, t):
            out.append(Gap("stability", (s.index, t.index), lo, hi, s.counts, t.counts, tolerance))
    return out


def _branch_change(s: SampleRecord, t: SampleRecord) -> bool:
    """A branch changes verdict, or the branches are not the same on both sides."""
    if s.points is None or t.points is None:
        return False
    before = {p.branch: p.verdict for p in s.points}
    after = {p.branch: p.verdict for p in t.points}
    return before != after


def locate_events(
    sweep, samples: Sequence[SampleRecord], executor, progress: Callable[[str], None] | None = None
) -> tuple[Event, ...]:
    """Every event of a one-parameter sweep, in parameter order (tasks on ``executor``)."""
    todo = gaps(samples, sweep.settings.event_tol, sweep.settings.event_rtol)
    pending = {}
    for k, g in enumerate(todo):
        fn = count_events if g.kind == "count" else stability_events
        pending[executor.submit(fn, sweep.problem, g)] = k
    found: dict[int, tuple[Event, ...]] = {}
    while pending:
        if progress:
            progress(f"sweep: locating events, {len(found)}/{len(todo)} gaps done")
        for fut in executor.wait(list(pending)):
            k = pending.pop(fut)
            g = todo[k]
            try:
                found[k] = executor.result(fut)
            except Exception as exc:  # noqa: BLE001
                found[k] = (_unlocated("bifurcation" if g.kind == "count" else "stability", g,
                                       f"not located: the worker failed ({exc})"),)
    events = [e for k in range(len(todo)) for e in found[k]]
    return tuple(
        sorted(
            events, key=lambda e: (e.between, e.parameter if e.bracket[0] <= e.bracket[1] else -e.parameter)
        )
    )
