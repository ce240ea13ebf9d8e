"""Events of a one-parameter sweep, located between two neighbouring samples to a stated tolerance.

The brackets come from the tracked branches, not from full solves (a continuation step costs
milliseconds, a solve seconds); full solves are spent only on confirming each event at its bracket
ends, each parameter value solved once (the samples' own solves are reused; a tracked sample at the end
of a stability gap is continued to again from the sample its tracking started at, not solved).  Each
full solve is announced before it starts (``Solves``), and every step of a bisection is reported.

- **count events** (folds, pitchforks, other bifurcations): the number of classes (in all or in some
  family) differs between the samples.  The classes solved at each sample are continued towards the
  other; those that cannot be continued to a class solved there end inside the gap.  The parameter
  where they end is bisected by continuation (branches ending at different parameters are bisected
  separately: several events); brackets seen from both sides that overlap are one event.  Both
  bracket ends are then solved from scratch, so each event is confirmed by solves just either side of
  it.  Its kind comes from continuing the classes below across the bracket: a surviving class whose
  Morse index changes makes it a pitchfork.  When continuation explains nothing (the same classes on
  both sides, one changes family) or nothing it finds is confirmed, the gap is bisected by full solves.
- **stability events**: the same counts, but classes change verdict.  The classes solved at the lower
  sample are continued to the upper one; each whose verdict changes is bisected by continuation (Newton
  from the nearer side, verdict as configured).  Classes changing at the same parameter (within the
  tolerance: symmetric images) form one event, confirmed by full solves at its bracket ends.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from nbody_eq.sweep import track
from nbody_eq.sweep.records import Counts, Event, SampleRecord
from nbody_eq.sweep.tasks import Problem, Solution, solve_values
from nbody_eq.sweep.tolerances import BRACKET_SLACK, MAX_HALVINGS

MAX_SPLITS = 6  # nested bisections when a bracket holds several events (full-solve bisection)
MAX_BISECTIONS = 60
MAX_STEPS = 4000  # continuation steps of one gap's bracketing, in all (a safety net, never reached)
AT_SAMPLE_SHARE = 2  # branches ending within tolerance / AT_SAMPLE_SHARE of a sample end at the sample
LOCATE_SHARE = 16  # continuation locates an event to tolerance / LOCATE_SHARE; its bracket is then
#                    widened about that point to the tolerance (the confirming solves as far from it as
#                    allowed: next to a pitchfork or fold two roots nearly coincide)

Report = Callable[[str], None]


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


# ------------------------------------------------------------------------------------------ solves
@dataclass(frozen=True)
class SolveSpent:
    """One full solve the events ran: the parameter value, what it was for, its status and the wall
    seconds from its submission to its result (with one worker: the solve's own time)."""

    value: float
    what: str
    status: str
    seconds: float


class Solves:
    """Full solves of parameter values on the sweep's executor, each value solved once (the samples'
    own solves are known from the start); ``progress`` hears of each solve before it starts and, with
    several workers, of each that finishes; ``spent`` lists every solve run, in order of completion."""

    def __init__(self, problem: Problem, executor, known: Mapping[float, Solution], progress: Report | None):
        self.problem, self.ex, self.progress = problem, executor, progress
        self.known: dict[float, Solution] = dict(known)
        self.spent: list[SolveSpent] = []

    @property
    def count(self) -> int:
        """Solves run for the events."""
        return len(self.spent)

    def get(self, values: Sequence[float], what: str = "confirming events") -> list[Solution]:
        """The solutions at parameter values (solved in parallel where not known yet).

        Parameters
        ----------
        values : sequence of float
            Values of the swept parameter.
        what : str
            What the solves are for (progress messages).

        Returns
        -------
        list of Solution
            One per value.
        """
        todo = sorted({float(v) for v in values if float(v) not in self.known})
        capacity = max(1, int(getattr(self.ex, "capacity", 1)))
        pending: dict = {}
        started, done = 0, 0
        while todo or pending:
            while todo and len(pending) < capacity:  # the serial executor solves in submit: say so first
                v = todo.pop(0)
                started += 1
                self._say(f"sweep: {what}: full solve {started}/{started + len(todo)} at {v:.9g}"
                          + (f" ({done} done)" if pending else ""))
                pending[self.ex.submit(solve_values, self.problem, (v,))] = (v, time.perf_counter())
            for fut in self.ex.wait(list(pending)):
                v, t0 = pending.pop(fut)
                try:
                    self.known[v] = self.ex.result(fut)
                except Exception as exc:  # noqa: BLE001 - a worker that died
                    self.known[v] = Solution((v,), "failed", f"the worker solving this value failed ({exc})")
                self.spent.append(SolveSpent(v, what, self.known[v].status, time.perf_counter() - t0))
                done += 1
                if pending or todo:
                    self._say(f"sweep: {what}: {done} of {started + len(todo)} full solves done")
        return [self.known[float(v)] for v in values]

    def _say(self, message: str) -> None:
        if self.progress:
            self.progress(message)


class _Steps:
    """Progress of one gap's bisection: a message per continuation (or solve) step."""

    def __init__(self, progress: Report | None, label: str, tol: float):
        self.progress, self.label, self.tol = progress, label, tol
        self.done = 0

    def __call__(self, lo: float, hi: float) -> None:
        self.done += 1
        if self.done > MAX_STEPS:
            raise RuntimeError(f"more than {MAX_STEPS} bisection steps")
        if self.progress:
            self.progress(f"sweep: locating events, {self.label}: bisection step {self.done}, bracket "
                          f"[{lo:.6g}, {hi:.6g}] (aiming at a width of {self.tol:.2g})")


def _systems(problem: Problem):
    cache: dict[float, object] = {}

    def build(p: float):
        if p not in cache:
            if len(cache) > 256:
                cache.clear()
            cache[p] = problem.system((p,))
        return cache[p]

    return build


# ------------------------------------------------------------------------------------------ count events
@dataclass
class _Candidate:
    """An event bracketed by continuation, to be confirmed by solves at its ends."""

    gap: Gap
    lo: float
    hi: float
    at_sample: float | None = None  # the branches end exactly at this sample (they coincide there)
    note: str | None = None
    kind: str = "count"
    extra: dict = field(default_factory=dict)  # stability: classes, change, value


def _ending(build, sol: Solution, p0: float, other: Solution, p1: float) -> np.ndarray:
    """Indices of the classes of ``sol`` (at p0) that cannot be continued to a class of ``other`` at p1
    (strict continuation: a change of Morse index or a nearly singular γ ends a branch).  One step
    across the gap first, for all: those it fails are followed on their own with halved steps, so the
    halvings are not paid for every class (hundreds) when a few end."""
    if sol.total == 0:
        return np.zeros(0, dtype=int)
    start = track.Branches.start(build(p0), sol.rotations)
    ends, reached_by = [], []
    _, failure = track.advance(start, p0, p1, build, MAX_HALVINGS, strict=True)
    groups = [np.arange(sol.total)] if failure is None else [
        np.setdiff1d(np.arange(sol.total), failure.lost), np.asarray(failure.lost)]
    for idx in groups:
        if len(idx):
            end, keep = track.follow(start.take(idx), p0, p1, build, strict=True)
            ends.append(end.rotations)
            reached_by.append(idx[keep])
    keep = np.concatenate(reached_by) if reached_by else np.zeros(0, dtype=int)
    reached = np.zeros(sol.total, dtype=bool)
    if len(keep) and other.total:
        system = build(p1)
        rotations = np.concatenate(ends)
        link = track.match(track.features(system, rotations), track.features(system, other.rotations))
        reached[keep[link >= 0]] = True
    return np.flatnonzero(~reached)


def _where(build, R: np.ndarray, alive: float, dead: float, tol: float, step: _Steps) -> list[tuple]:
    """Bisect where the branches ``R`` (alive at ``alive``) end on the way to ``dead``: a list of
    (last parameter reached, first parameter not reached, number of branches).

    A trial's failed step is halved down to about ``tol`` (at most MAX_HALVINGS times): a branch that
    cannot be continued by steps of the width aimed at has ended there.  A trial that fails still
    reached the start of the sub-step its halvings failed on (:class:`track.StepFailure`): the alive end
    moves there, and the next trial is two such sub-steps beyond it (the end is most likely in the
    first) rather than in the middle, when that at least halves the bracket.  Branches that end before
    the others are bisected separately."""
    out = []
    stack = [(track.Branches.start(build(alive), R), alive, dead, None)]
    while stack:
        br, a, d, hint = stack.pop()
        while abs(d - a) > tol:
            x = hint if hint is not None and abs(hint - a) <= 0.5 * abs(d - a) else 0.5 * (a + d)
            hint = None
            step(min(a, d), max(a, d))
            halvings = int(np.clip(np.floor(np.log2(abs(x - a) / tol)), 1, MAX_HALVINGS))
            new, failure = track.advance(br, a, x, build, MAX_HALVINGS - halvings, strict=True)
            if failure is None:
                br, a = new, x
                continue
            lost = np.zeros(len(br), dtype=bool)
            lost[failure.lost] = True
            r = failure.reached
            beyond = r + 2.0 * (failure.failed_at - r)
            if lost.all():
                br, a, d = new, r, x
                hint = beyond if abs(beyond - r) < abs(x - r) else None
            else:  # these end before x; the others go on from r
                stack.append((new.take(np.flatnonzero(lost)), r, x, beyond))
                br, a = new.take(np.flatnonzero(~lost)), r
        out.append((a, d, len(br)))
    return out


def _count_candidates(problem: Problem, gap: Gap, sol_lo: Solution, sol_hi: Solution, progress, label,
                      at_samples: bool = True) -> list[_Candidate] | None:
    """Brackets of the count events of ``gap`` by continuation; None when continuation explains no
    change (then the full-solve bisection is used).  ``at_samples``: the gap's ends are samples (not
    solves inside a gap), so that branches ending there end at a sample."""
    build = _systems(problem)
    step = _Steps(progress, label, gap.tolerance)
    intervals = []  # (lo, hi, sample the branches end at or None)
    for sol, p0, other, p1 in ((sol_lo, gap.lo, sol_hi, gap.hi), (sol_hi, gap.hi, sol_lo, gap.lo)):
        ending = _ending(build, sol, p0, other, p1)
        if len(ending):
            for a, d, _ in _where(build, sol.rotations[ending], p0, p1, gap.tolerance / LOCATE_SHARE, step):
                # ending within tolerance / AT_SAMPLE_SHARE of a sample: at that sample (there classes
                # coincide or degenerate, and continuation fails just before it); the bracket reaches it
                near = gap.tolerance / AT_SAMPLE_SHARE
                at = next((x for x in (p0, p1) if at_samples and max(abs(a - x), abs(d - x)) <= near), None)
                ends = (a, d) if at is None else (a, d, at)
                intervals.append((min(ends), max(ends), at))
    if not intervals:
        return None
    intervals.sort()
    merged: list[list] = []
    for lo, hi, at in intervals:  # brackets that overlap or nearly touch bracket one event: their union
        if merged and lo <= merged[-1][1] + gap.tolerance / 4:
            m = merged[-1]
            m[1] = max(m[1], hi)
            m[2] = m[2] if m[2] is not None else at
        else:
            merged.append([lo, hi, at])
    return [_Candidate(gap, lo, hi, at) for lo, hi, at in _centred(gap, merged)]


def _centred(gap: Gap, brackets: list[list]) -> list[list]:
    """Each bracket [lo, hi, at] (sorted, disjoint) narrower than the tolerance widened to it, within the
    gap and at most halfway to its neighbours: about its middle, or, at a sample, away from the sample
    (all that happens within the tolerance of a special sample is that sample's event)."""
    first, last = sorted((gap.lo, gap.hi))
    out = []
    for k, (lo, hi, at) in enumerate(brackets):
        if hi - lo < gap.tolerance:
            left = 0.5 * (brackets[k - 1][1] + lo) if k else first
            right = 0.5 * (hi + brackets[k + 1][0]) if k + 1 < len(brackets) else last
            if at is None:
                mid = 0.5 * (lo + hi)
                lo, hi = max(left, mid - 0.5 * gap.tolerance), min(right, mid + 0.5 * gap.tolerance)
            elif at <= lo:
                hi = max(hi, min(right, at + gap.tolerance))
            else:
                lo = min(lo, max(left, at - gap.tolerance))
        out.append([lo, hi, at])
    return out


def _count_events(problem: Problem, gap: Gap, cands: list[_Candidate], solves: Solves, progress, label: str,
                  lo: float | None = None, hi: float | None = None, depth: int = 0) -> list[Event]:
    """The count events between ``lo`` and ``hi`` (default: the gap's samples) from the candidates
    bracketed there, confirmed by solves at their ends.  A candidate whose end solves show no change is
    no event (dropped); a change the candidates leave unexplained — between two of them, or between one
    and a sample: classes born and dying inside the gap, invisible from its ends — is looked for again
    in that stretch, from the solves at its ends."""
    lo = gap.lo if lo is None else lo
    hi = gap.hi if hi is None else hi
    (s_first, s_last) = solves.get([lo, hi])
    ends = solves.get([x for c in cands for x in (c.lo, c.hi)])
    chain = [(lo, s_first)] + [(x, s) for x, s in zip([x for c in cands for x in (c.lo, c.hi)], ends,
                                                      strict=True)] + [(hi, s_last)]
    events = []
    for k, c in enumerate(cands):
        s_lo, s_hi = ends[2 * k], ends[2 * k + 1]
        confirmed, note = _confirm(s_lo, s_hi, c.lo, c.hi)
        if not confirmed and s_lo.usable and s_hi.usable:
            continue  # the solves show no change here: not an event
        if confirmed and c.at_sample is None:  # an end with counts its neighbour lacks: widen to tolerance
            inner = []
            for side, (x_out, s_out) in ((1, chain[2 * k + 3]), (-1, chain[2 * k])):
                x_in, s_in = (c.hi, s_hi) if side == 1 else (c.lo, s_lo)
                x = c.lo + gap.tolerance if side == 1 else c.hi - gap.tolerance
                s_other = s_lo if side == 1 else s_hi
                beyond = (x - x_in) * side > gap.tolerance * BRACKET_SLACK  # not already at the width
                if not (s_out.usable and s_in.signature() != s_out.signature() != s_other.signature()
                        and (x - x_out) * side < 0 and beyond):
                    continue
                (s_x,) = solves.get([x], "widening an event to the tolerance")
                if s_x.usable and s_x.signature() == s_out.signature():
                    inner.append(f"{s_in.total} classes at {x_in:.12g}")
                    if side == 1:
                        c.hi, s_hi = x, s_x
                        chain[2 * k + 2] = (x, s_x)
                    else:
                        c.lo, s_lo = x, s_x
                        chain[2 * k + 1] = (x, s_x)
            if inner:
                note = (f"several changes within the tolerance ({', '.join(inner)} in between, "
                        f"{s_lo.total} -> {s_hi.total} across), shown as one")
        if confirmed and c.hi - c.lo > gap.tolerance * (1 + BRACKET_SLACK):  # brackets spread: narrow
            c.lo, c.hi, s_lo, s_hi = _narrow(gap, solves, c.lo, c.hi, s_lo, s_hi)
        kind = "bifurcation"
        if confirmed and c.at_sample is not None and note is None:
            note = (f"the change is at the sample {c.at_sample:.12g} itself (to the tolerance): classes "
                    "distinct beside it coincide or degenerate there (a special configuration, e.g. a "
                    "symmetric one)")
        elif confirmed:
            kind = _kind(problem, s_lo, s_hi, c.lo, c.hi)
        parameter = c.at_sample if c.at_sample is not None else 0.5 * (c.lo + c.hi)
        events.append(Event(kind, parameter, (c.lo, c.hi), gap.tolerance, gap.between, _counts(s_lo),
                            _counts(s_hi), confirmed, note=note))
    for (a, s_a), (b, s_b) in zip(chain[0::2], chain[1::2], strict=True):  # the stretches between
        if b > a and s_a.usable and s_b.usable and s_a.signature() != s_b.signature():
            events += _count_stretch(problem, gap, a, b, s_a, s_b, solves, progress, label, depth + 1)
    return sorted(events, key=lambda e: e.parameter)


def _merge_close(problem: Problem, gap: Gap, events: list[Event], solves: Solves) -> list[Event]:
    """Neighbouring confirmed count events whose brackets together span at most the tolerance, as one
    event (the solves show several changes closer together than asked for, typically beside a
    degenerate configuration); the note gives the counts in between."""
    out: list[Event] = []
    chains: list[list[int]] = []
    for e in events:
        prev = out[-1] if out else None
        if (prev is not None and prev.confirmed and e.confirmed and prev.change is None and e.change is None
                and e.bracket[1] - prev.bracket[0] <= gap.tolerance * (1 + BRACKET_SLACK)
                and prev.below.signature() != e.above.signature()):
            lo, hi = prev.bracket[0], e.bracket[1]
            s_lo, s_hi = solves.get([lo, hi])
            chain = chains[-1] + [e.above.total]
            note = (f"{len(chain) - 1} changes closer together than the tolerance ("
                    f"{' -> '.join(map(str, chain))} classes), shown as one")
            kind = "bifurcation" if prev.note and "at the sample" in prev.note else _kind(problem, s_lo, s_hi,
                                                                                       lo, hi)
            out[-1] = Event(kind, 0.5 * (lo + hi), (lo, hi), gap.tolerance, gap.between, prev.below, e.above,
                            True, note=note)
            chains[-1] = chain
        else:
            out.append(e)
            chains.append([e.below.total, e.above.total])
    return out


def _count_stretch(problem: Problem, gap: Gap, lo: float, hi: float, s_lo: Solution, s_hi: Solution,
                   solves: Solves, progress, label: str, depth: int) -> list[Event]:
    """The count events between two solved values ``lo`` < ``hi`` with different counts."""
    step = _Steps(progress, label, gap.tolerance)
    if hi - lo > gap.tolerance and depth <= MAX_SPLITS:
        sub = Gap(gap.kind, gap.between, lo, hi, _counts(s_lo), _counts(s_hi), gap.tolerance)
        cands = _count_candidates(problem, sub, s_lo, s_hi, progress, label, at_samples=False)
        if cands:
            return _count_events(problem, gap, cands, solves, progress, label, lo, hi, depth)
    return _bisect_counts(problem, gap, solves, step, lo, hi, s_lo, s_hi, 0)


def _narrow(gap: Gap, solves: Solves, lo: float, hi: float, s_lo: Solution, s_hi: Solution
            ) -> tuple[float, float, Solution, Solution]:
    """A confirmed bracket wider than the tolerance, narrowed by full solves at its middle while each
    shows the counts of one end."""
    while hi - lo > gap.tolerance:
        mid = 0.5 * (lo + hi)
        (s,) = solves.get([mid], "narrowing an event")
        if s.usable and s.signature() == s_lo.signature():
            lo, s_lo = mid, s
        elif s.usable and s.signature() == s_hi.signature():
            hi, s_hi = mid, s
        else:
            break
    return lo, hi, s_lo, s_hi


def _confirm(s_lo: Solution, s_hi: Solution, lo: float, hi: float) -> tuple[bool, str | None]:
    """Whether the solves at a bracket's ends show a count change; otherwise a note saying what the
    solves showed and what to do."""
    for s, x in ((s_lo, lo), (s_hi, hi)):
        if not s.usable:
            return False, (f"not confirmed: the solve at {x:.12g} is {s.status}"
                           f"{': ' + s.error if s.error else ''}; solve there with 'nbody-eq solve' "
                           "to see why (e.g. a family that could not be certified)")
    if s_lo.signature() != s_hi.signature():
        return True, None
    return False, (f"not confirmed: the solves at {lo:.12g} and {hi:.12g} give {s_lo.total} and "
                   f"{s_hi.total} classes, not the change between the samples; the change may be "
                   "several events closer than the tolerance (try a smaller --event-tol) or lie at a "
                   "sample itself (solve near it with 'nbody-eq solve')")


def _bisect_counts(problem: Problem, gap: Gap, solves: Solves, step: _Steps, lo: float, hi: float,
                   sol_lo: Solution, sol_hi: Solution, depth: int) -> list[Event]:
    note = None
    sig_lo, sig_hi = sol_lo.signature(), sol_hi.signature()
    for _ in range(MAX_BISECTIONS):
        if abs(hi - lo) <= gap.tolerance:
            break
        mid = 0.5 * (lo + hi)
        step(lo, hi)
        (s,) = solves.get([mid], "locating events")
        if not s.usable:
            note = (f"not confirmed: located only to [{lo:.12g}, {hi:.12g}]: the solve at {mid:.12g} is "
                    f"{s.status}; solve there with 'nbody-eq solve' to see why")
            break
        sig = s.signature()
        if sig == sig_lo:
            lo, sol_lo = mid, s
        elif sig == sig_hi:
            hi, sol_hi = mid, s
        elif depth < MAX_SPLITS:
            return (_bisect_counts(problem, gap, solves, step, lo, mid, sol_lo, s, depth + 1)
                    + _bisect_counts(problem, gap, solves, step, mid, hi, s, sol_hi, depth + 1))
        else:
            note = ("not confirmed: several events closer together than the bisection could separate "
                    "(try a finer --vary grid)")
            break
    confirmed = False
    if note is None:
        confirmed, note = _confirm(sol_lo, sol_hi, lo, hi)
    kind = _kind(problem, sol_lo, sol_hi, lo, hi) if confirmed else "bifurcation"
    return [Event(kind, 0.5 * (lo + hi), (lo, hi), gap.tolerance, gap.between, _counts(sol_lo),
                  _counts(sol_hi), confirmed, note=note)]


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
def _state(build, p: float, R: np.ndarray, p_from: float) -> tuple[np.ndarray, int] | None:
    """The class ``R`` at ``p_from`` continued to ``p`` and its verdict code; None when it cannot be
    continued."""
    start = track.Branches.start(build(p_from), R[None])
    br, failure = track.advance(start, p_from, p, build, strict=False)
    if failure is not None:
        return None
    code = track.verdicts(build(p), br.rotations, br.spectrum)
    return br.rotations[0], int(code[0])


def _stability_candidates(problem: Problem, gap: Gap, sol: Solution, sol_hi: Solution, progress, label
                          ) -> list[_Candidate] | list[Event]:
    """The verdict changes of ``gap`` bisected by continuation (grouped: one candidate per parameter
    and change), or the one unlocated event when the classes do not continue across the gap."""
    if not sol.usable:
        return [_unlocated("stability", gap, f"the solve at the lower sample is {sol.status}")]
    build = _systems(problem)
    step = _Steps(progress, label, gap.tolerance)
    lo_sys = build(gap.lo)
    start = track.Branches.start(lo_sys, sol.rotations)
    v_lo = track.verdicts(lo_sys, start.rotations, start.spectrum)
    end, keep = track.follow(start, gap.lo, gap.hi, build, strict=False)
    link = -np.ones(len(keep), dtype=int)
    if sol_hi.usable and len(keep):
        hi_sys = build(gap.hi)
        link = track.match(track.features(hi_sys, end.rotations), track.features(hi_sys, sol_hi.rotations))
    if not sol_hi.usable or (link < 0).any() or len(keep) != sol.total or sol_hi.total != sol.total:
        lost = sol.total - int((link >= 0).sum())
        return [Event("bifurcation", 0.5 * (gap.lo + gap.hi), (gap.lo, gap.hi), abs(gap.hi - gap.lo),
                      gap.between, gap.below, gap.above, False, classes=lost,
                      note=f"{lost} class(es) below do not continue to classes above (they leave the "
                           "searched families, or others join them, in equal numbers); not narrowed down")]
    v_hi = track.verdicts(build(gap.hi), end.rotations, end.spectrum)
    changed = [(int(j), int(v_lo[j]), int(v)) for j, v in zip(keep, v_hi, strict=True) if v != v_lo[j]]
    coord = problem.coordinate_of(lo_sys)
    located = []
    for j, a, b in changed:
        lo, hi, R_lo, R_hi = gap.lo, gap.hi, start.rotations[j], end.rotations[list(keep).index(j)]
        ok = True
        for _ in range(MAX_BISECTIONS):
            if abs(hi - lo) <= gap.tolerance:
                break
            mid = 0.5 * (lo + hi)
            step(lo, hi)
            st = _state(build, mid, R_lo, lo) or _state(build, mid, R_hi, hi)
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
    groups: list[list] = []
    for item in located:
        if groups and item[3:5] == groups[-1][0][3:5] and item[0] - groups[-1][-1][0] <= gap.tolerance:
            groups[-1].append(item)
        else:
            groups.append([item])
    out = []
    for g in groups:
        note = None if all(x[6] for x in g) else (
            "not confirmed: a class could not be continued across the whole bracket, which is therefore "
            "wider than the tolerance (a finer --vary grid near it may help)")
        out.append(_Candidate(gap, min(x[1] for x in g), max(x[2] for x in g), note=note, kind="stability",
                              extra={"classes": len(g), "change": (g[0][3], g[0][4]), "value": g[0][5]}))
    return out


def _stability_event(c: _Candidate, s_lo: Solution, s_hi: Solution) -> Event:
    """A stability candidate with the solves at its bracket ends."""
    names = track.VERDICTS
    a, b = c.extra["change"]
    k = c.extra["classes"]
    below, above = _counts(s_lo), _counts(s_hi)
    shown = (s_lo.usable and s_hi.usable and below.signature() == above.signature()
             and below.verdict(names[a]) - above.verdict(names[a]) >= k
             and above.verdict(names[b]) - below.verdict(names[b]) >= k)
    note = c.note
    if not (s_lo.usable and s_hi.usable):
        bad, x = (s_lo, c.lo) if not s_lo.usable else (s_hi, c.hi)
        note = (f"not confirmed: the solve at {x:.12g} is {bad.status}; solve there with 'nbody-eq "
                "solve' to see why")
    elif not shown:
        note = (f"not confirmed: the solves at {c.lo:.12g} and {c.hi:.12g} give {below.verdict(names[a])} "
                f"-> {above.verdict(names[a])} {names[a]} and {below.verdict(names[b])} -> "
                f"{above.verdict(names[b])} {names[b]}, not {k} class(es) changing; the verdict is "
                "marginal there (check it with 'nbody-eq stability' near the parameter)")
    confirmed = shown and c.note is None
    return Event("stability", 0.5 * (c.lo + c.hi), (c.lo, c.hi), c.gap.tolerance, c.gap.between, below,
                 above, confirmed, k, (names[a], names[b]), c.extra["value"], note)


# ------------------------------------------------------------------------------------------ tracked ends
def _tracked_ends(problem: Problem, samples: Sequence[SampleRecord], known: Mapping[int, Solution],
                  wanted: Sequence[int]) -> dict[float, Solution]:
    """The classes at tracked samples (``wanted``, by index: ends of stability gaps that have no solve of
    their own), continued again from the solved sample their tracking started at through the same
    samples — milliseconds where a solve takes seconds.  Each is kept only when it reproduces the
    sample's certified counts (in all, per family, per verdict); the others are left to a full solve.

    Parameters
    ----------
    problem : Problem
        The sweep's problem.
    samples : sequence of SampleRecord
        Its samples (one line).
    known : mapping
        The samples' own solves by index.
    wanted : sequence of int
        Indices of the samples to continue to.

    Returns
    -------
    dict
        Parameter value -> Solution (status ``ok``: tracked and certified, docs/sweep.md).
    """
    by_index = {r.index: r for r in samples}
    build = _systems(problem)
    out: dict[float, Solution] = {}
    for i in sorted(set(wanted)):
        rec = by_index.get(i)
        a = rec.certified_by[0] if rec is not None and rec.certified_by else None
        if rec is None or rec.method != "tracked" or a not in known or not known[a].usable:
            continue
        path = [by_index[j].values[0] for j in range(a, i + 1) if j in by_index]
        if len(path) != i - a + 1:
            continue
        start = known[a]
        branches = track.Branches.start(build(path[0]), start.rotations)
        for p0, p1 in zip(path, path[1:], strict=False):
            branches, failure = track.advance(branches, p0, p1, build)
            if failure is not None:
                break
        else:
            system = build(path[-1])
            sol = Solution((path[-1],), "ok", None, True, (), branches.rotations, start.ids, start.families,
                           np.asarray(track.verdicts(system, branches.rotations, branches.spectrum), np.int8),
                           branches.spectrum.negative, problem.coordinate_of(system)(branches.rotations))
            if _counts(sol) == rec.counts:
                out[path[-1]] = sol
    return out


# ------------------------------------------------------------------------------------------ driver
def gaps(samples: Sequence[SampleRecord], tol: float | None, rtol: float) -> list[Gap]:
    """The neighbouring pairs of usable samples between which something changes.

    Parameters
    ----------
    samples : sequence of SampleRecord
        The sweep's samples.
    tol : float or None
        Absolute tolerance of an event's location (None: ``rtol``).
    rtol : float
        Tolerance relative to the sweep's range.

    Returns
    -------
    list of Gap
        In parameter order.
    """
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
    sweep,
    samples: Sequence[SampleRecord],
    executor,
    progress: Report | None = None,
    solutions: Mapping[int, Solution] | None = None,
    spent: list[SolveSpent] | None = None,
) -> tuple[Event, ...]:
    """Every event of a one-parameter sweep, in parameter order.  Brackets come from continuation in this
    process; the confirming solves run on ``executor``, in parallel.

    Parameters
    ----------
    sweep : Sweep
        The sweep.
    samples : sequence of SampleRecord
        Its samples.
    executor : Executor
        Where the confirming solves run.
    progress : callable, optional
        Receives short messages about long work.
    solutions : mapping, optional
        The sweep's own solves by sample index (reused; a gap end without one is solved again).
    spent : list, optional
        Receives a :class:`SolveSpent` for every full solve the events ran.

    Returns
    -------
    tuple of Event
        The events.
    """
    problem = sweep.problem
    todo = gaps(samples, sweep.settings.event_tol, sweep.settings.event_rtol)
    by_index = {s.index: s for s in samples}
    known = {by_index[i].values[0]: sol for i, sol in (solutions or {}).items() if i in by_index}
    solves = Solves(problem, executor, known, progress)
    index_of = {s.values[0]: s.index for s in samples}
    count_ends = {x for g in todo if g.kind == "count" for x in (g.lo, g.hi)}
    tracked = [index_of[x] for g in todo if g.kind == "stability" for x in (g.lo, g.hi)
               if x not in solves.known and x not in count_ends]
    solves.known.update(_tracked_ends(problem, samples, {i: sol for i, sol in (solutions or {}).items()},
                                      tracked))
    solves.get([x for g in todo for x in (g.lo, g.hi)], "locating events")  # ends still without one
    found: dict[int, list[Event]] = {}
    candidates: dict[int, list[_Candidate]] = {}
    for k, g in enumerate(todo):
        label = f"gap {k + 1}/{len(todo)} (samples {g.between[0]}-{g.between[1]})"
        s_lo, s_hi = solves.get([g.lo, g.hi])
        try:
            if g.kind == "count":
                cands = _count_candidates(problem, g, s_lo, s_hi, progress, label)
                if cands is None:  # continuation explains nothing: bisect by full solves
                    bisected = _count_stretch(problem, g, g.lo, g.hi, s_lo, s_hi, solves, progress, label,
                                              MAX_SPLITS + 1)
                    found[k] = _merge_close(problem, g, bisected, solves)
                else:
                    candidates[k] = cands
            else:
                out = _stability_candidates(problem, g, s_lo, s_hi, progress, label)
                if out and isinstance(out[0], Event):
                    found[k] = list(out)
                else:
                    candidates[k] = list(out)
        except Exception as exc:  # noqa: BLE001 - one gap's failure must not lose the sweep
            found[k] = [_unlocated("bifurcation" if g.kind == "count" else "stability", g, exc)]
    solves.get([x for cs in candidates.values() for c in cs for x in (c.lo, c.hi)])  # in parallel
    for k, cands in candidates.items():
        g = todo[k]
        label = f"gap {k + 1}/{len(todo)} (samples {g.between[0]}-{g.between[1]})"
        try:
            if g.kind == "count":
                found[k] = _merge_close(problem, g, _count_events(problem, g, cands, solves, progress, label),
                                        solves)
            else:
                found[k] = [_stability_event(c, *solves.get([c.lo, c.hi])) for c in cands]
        except Exception as exc:  # noqa: BLE001
            found[k] = [_unlocated("bifurcation" if g.kind == "count" else "stability", g, exc)]
    events = [e for k in range(len(todo)) for e in found[k]]
    if spent is not None:
        spent.extend(solves.spent)
    return tuple(
        sorted(
            events, key=lambda e: (e.between, e.parameter if e.bracket[0] <= e.bracket[1] else -e.parameter)
        )
    )
