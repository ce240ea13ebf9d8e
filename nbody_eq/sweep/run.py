"""The sweep driver: which samples are solved from scratch, which are tracked, how tracking is
certified, the order results come out in, and the events between samples.

Samples lie on lines: a one-parameter sweep is one line; a two-parameter sweep has one line per value
of the second parameter, along which the first varies (sample index = line × count₁ + position).
On each line (docs/sweep.md, "Tracking and its certificate"):

1. the coarse anchors — every ``anchor_every``-th sample and the last — are solved from scratch;
2. the samples between two neighbouring solved samples are tracked from the lower one
   (:func:`tasks.track_interval`) and accepted only when certified against the upper one;
3. where that fails, the samples it names are solved from scratch ("re-solved") and the pieces are
   tracked again, down to neighbouring samples, which are simply both solved.

Every task is a deterministic function of its inputs and every decision depends only on one
interval's results, so the output does not depend on the executor or the order tasks finish in.
Samples are handed to ``on_sample`` in sample order as soon as they are final; then the events of a
one-parameter sweep are located (:mod:`nbody_eq.sweep.events`).
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from nbody_eq.errors import EXIT_GATE, EXIT_INCOMPLETE, EXIT_INVALID, EXIT_OK
from nbody_eq.sweep.executors import Executor
from nbody_eq.sweep.records import SCHEMA, Counts, Event, Point, SampleRecord
from nbody_eq.sweep.tasks import (
    Interval,
    IntervalOutcome,
    Partial,
    Problem,
    Solution,
    certify_partial,
    solve_values,
    track_interval,
)
from nbody_eq.sweep.track import VERDICTS

DEFAULT_ANCHOR_EVERY = 16  # benchmarks/sweep.py: 5.5x faster than solving every sample (8: 3.5x)
DEFAULT_EVENT_RTOL = 1e-3  # events are located to this fraction of the gap between two samples


@dataclass(frozen=True)
class Settings:
    """How a sweep is computed (all of it goes into the output's header)."""

    track: bool = True
    anchor_every: int = DEFAULT_ANCHOR_EVERY
    events: bool = True
    event_tol: float | None = None  # absolute, in the parameter's units; None: event_rtol × the gap
    event_rtol: float = DEFAULT_EVENT_RTOL
    coordinate: str | None = None
    seed: int = 0
    spatial: bool | None = None
    proof_budget: int | None = None  # the as-built proof of completeness (None: its default)

    def as_dict(self) -> dict:
        """The settings as the output's header records them.

        Returns
        -------
        dict
            JSON-ready; ``anchor_every`` is 1 without tracking, ``event_rtol`` None when ``event_tol`` is set.
        """
        return {
            "track": self.track,
            "anchor_every": self.anchor_every if self.track else 1,
            "events": self.events,
            "event_tol": self.event_tol,
            "event_rtol": None if self.event_tol is not None else self.event_rtol,
            "coordinate": self.coordinate,
            "seed": self.seed,
            "spatial": self.spatial,
            "proof_budget": self.proof_budget,
        }


@dataclass(frozen=True)
class Sweep:
    """A sweep to run: the problem (file, parameters, solver options) and the settings."""

    problem: Problem
    settings: Settings
    system: dict  # name, bodies, source, fingerprint of the file's own system

    @property
    def params(self):
        return self.problem.params

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(p.count for p in self.params)

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    @property
    def lines(self) -> int:
        return self.shape[1] if len(self.shape) > 1 else 1

    @property
    def points(self) -> bool:
        """Per-sample points (branch, coordinate, verdict) and curves: one-parameter sweeps."""
        return len(self.params) == 1

    def values(self, index: int) -> tuple[float, ...]:
        """The parameter values of one sample.

        Parameters
        ----------
        index : int
            The sample's index (first parameter fastest).

        Returns
        -------
        tuple of float
            One value per parameter.
        """
        grid = self.grid(index)
        return tuple(float(p.values[g]) for p, g in zip(self.params, grid, strict=True))

    def grid(self, index: int) -> tuple[int, ...]:
        """The grid position of one sample.

        Parameters
        ----------
        index : int
            The sample's index.

        Returns
        -------
        tuple of int
            (i,) on a line, (i, j) on a grid (i along the first parameter).
        """
        n1 = self.shape[0]
        return (index % n1, index // n1) if len(self.shape) > 1 else (index,)

    def header(self) -> dict:
        """The header record of the sweep's outputs (docs/sweep.md).

        Returns
        -------
        dict
            Schema, version, system, parameters, sample count and settings.
        """
        from nbody_eq import __version__

        return {
            "schema": SCHEMA,
            "record": "sweep",
            "version": __version__,
            "system": dict(self.system),
            "parameters": [p.as_dict() for p in self.params],
            "sample_count": self.size,
            "settings": self.settings.as_dict(),
        }


@dataclass(frozen=True)
class SweepResult:
    sweep: Sweep
    samples: tuple[SampleRecord, ...]
    events: tuple[Event, ...] = ()
    notes: tuple[str, ...] = ()
    event_solves: tuple = ()  # events.SolveSpent: the full solves the events ran (not in the outputs)

    @property
    def complete(self) -> bool:
        return all(s.ok for s in self.samples)

    def exit_code(self, gate_failures: Sequence[str] = ()) -> int:
        """The sweep's exit code: the worst of its samples', raised to EXIT_GATE when a gate failed.

        Parameters
        ----------
        gate_failures : sequence of str
            The failed ``--require`` gates.

        Returns
        -------
        int
            One of the codes of :mod:`nbody_eq.errors`.
        """
        code = EXIT_OK
        for s in self.samples:
            code = max(code, {"ok": EXIT_OK, "invalid": EXIT_INVALID}.get(s.status, EXIT_INCOMPLETE))
        return max(code, EXIT_GATE) if gate_failures else code


def make_sweep(config: str, varies: Sequence[str], settings: Settings) -> Sweep:
    """Read the file, parse the ``--vary`` texts, check the coordinate: every mistake is one
    :class:`~nbody_eq.errors.UsageError` or ConfigError for the whole sweep.

    Parameters
    ----------
    config : str
        The configuration file.
    varies : sequence of str
        The ``--vary`` texts (one or two parameters).
    settings : Settings
        How the sweep is computed.

    Returns
    -------
    Sweep
        The sweep, ready for :func:`run_sweep`.
    """
    from nbody_eq.api import load_system
    from nbody_eq.errors import UsageError
    from nbody_eq.render.documents import system_dict
    from nbody_eq.sweep.parameters import MAX_SAMPLES, load_raw, parse_vary
    from nbody_eq.sweep.track import Coordinate

    if not 1 <= len(varies) <= 2:
        raise UsageError(f"give one or two --vary parameters; found {len(varies)}")
    raw, source = load_raw(config)
    params = tuple(parse_vary(v, raw) for v in varies)
    if len(params) == 2 and params[0].path == params[1].path:
        raise UsageError(f"--vary {params[0].address!r} is given twice")
    if int(np.prod([p.count for p in params])) > MAX_SAMPLES:
        raise UsageError(
            f"{int(np.prod([p.count for p in params]))} samples is more than the limit of {MAX_SAMPLES}"
        )
    system = load_system(config)
    try:
        Coordinate.parse(settings.coordinate, [b.name for b in system.bodies])
    except ValueError as exc:
        raise UsageError(f"--coordinate: {exc}") from None
    if settings.anchor_every < 1:
        raise UsageError("--anchor-every must be at least 1")
    problem = Problem(raw, source, params, settings.seed, settings.spatial, settings.coordinate,
                      settings.proof_budget)
    return Sweep(problem, settings, system_dict(system))


# ------------------------------------------------------------------------------------------ resume
def coarse_anchors(sweep: Sweep, count: int) -> list[int]:
    """The positions on a line of ``count`` samples that are solved from scratch first.

    Parameters
    ----------
    sweep : Sweep
        The sweep (its settings' ``anchor_every``).
    count : int
        Samples on the line.

    Returns
    -------
    list of int
        Positions on the line, ascending, the first and the last included.
    """
    k = sweep.settings.anchor_every if sweep.settings.track else 1
    return sorted(set(range(0, count, k)) | {count - 1})


def first_recomputed(sweep: Sweep, done: int) -> int:
    """The first sample a sweep resumed after its samples 0..done−1 computes (again): the coarse anchor
    before the first missing sample, on that sample's line (tracking needs the solve there; the samples
    from it on are recomputed, and replace the file's).

    Parameters
    ----------
    sweep : Sweep
        The sweep.
    done : int
        Samples already in the file.

    Returns
    -------
    int
        The index of the first sample computed.
    """
    if done >= sweep.size:
        return sweep.size
    n1 = sweep.shape[0]
    begin, pos = (done // n1) * n1, done % n1
    if pos == 0:
        return done
    return begin + max(c for c in coarse_anchors(sweep, n1) if c <= pos - 1)


# ------------------------------------------------------------------------------------------ lines
@dataclass
class _Line:
    """The state of one line: its solved samples, intervals and what has been handed out."""

    number: int
    count: int
    start: int  # first position computed (resume: the coarse anchor at or before the first missing one)
    anchors: list[int] = field(default_factory=list)  # sorted positions solved (or being solved)
    solutions: dict[int, Solution] = field(default_factory=dict)
    kind: dict[int, str] = field(default_factory=dict)  # anchor | re-solved | solved
    why: dict[int, str] = field(default_factory=dict)  # re-solved: the tracking failure that asked for it
    outcomes: dict[tuple[int, int], IntervalOutcome] = field(default_factory=dict)
    running: set = field(default_factory=set)  # intervals being tracked
    partials: dict[tuple[int, int], Partial] = field(default_factory=dict)  # accepted, to be certified
    next: int = 0  # next position to hand out
    ids: dict[int, str] = field(default_factory=dict)  # class index at the last anchor -> branch id
    ids_at: int = -1  # which anchor ``ids`` belongs to

    def neighbours(self, pos: int) -> tuple[int | None, int | None]:
        k = bisect.bisect_left(self.anchors, pos)
        lo = self.anchors[k - 1] if k > 0 else None
        hi_k = k + 1 if k < len(self.anchors) and self.anchors[k] == pos else k
        hi = self.anchors[hi_k] if hi_k < len(self.anchors) else None
        return lo, hi


class Driver:
    """Runs one sweep on one executor (see the module docstring)."""

    def __init__(
        self,
        sweep: Sweep,
        executor: Executor,
        *,
        on_sample: Callable[[SampleRecord], None] | None,
        progress: Callable[[str], None] | None,
        kept: Sequence[SampleRecord] = (),
    ):
        self.sweep = sweep
        self.ex = executor
        self.on_sample = on_sample
        self.progress = progress
        self.kept = list(kept)
        self.records: list[SampleRecord | None] = [None] * sweep.size
        for r in self.kept:
            self.records[r.index] = r
        self.pending: dict = {}  # future -> (kind, line, key)
        self.notes: list[str] = []
        self.next_branch = 1 + max(
            (int(p.branch[1:]) for r in self.kept for p in (r.points or ())), default=0
        )
        self.emit_line = 0
        self.counts = {"solved": 0, "tracked": 0}
        self.queue: list = []
        self.seq = 0
        self.capacity = max(1, int(getattr(executor, "capacity", 1)))
        self.solutions: dict[int, Solution] = {}  # the solves by sample index, for locating events
        self.keep_solutions = bool(sweep.points and sweep.settings.events and sweep.lines == 1)

    # -------------------------------------------------------------------------------- set-up
    def _coarse(self, count: int) -> list[int]:
        return coarse_anchors(self.sweep, count)

    def _lines(self) -> list[_Line]:
        n1 = self.sweep.shape[0]
        first_missing = len(self.kept)
        lines = []
        for number in range(self.sweep.lines):
            begin, end = number * n1, (number + 1) * n1
            if end <= first_missing:
                continue  # finished before the resume
            start = max(0, first_recomputed(self.sweep, first_missing) - begin)
            coarse = self._coarse(n1)
            line = _Line(number, n1, start, next=start)
            for c in coarse:
                if c >= start:
                    self._solve(line, c, "anchor" if self.sweep.settings.track else "solved")
            lines.append(line)
        return lines

    # -------------------------------------------------------------------------------- tasks
    def _index(self, line: _Line, pos: int) -> int:
        return line.number * line.count + pos

    def _solve(self, line: _Line, pos: int, kind: str, why: str | None = None) -> None:
        bisect.insort(line.anchors, pos)
        line.kind[pos] = kind
        if why:
            line.why[pos] = why
        self._enqueue(
            self._index(line, pos),
            ("solve", line, pos),
            solve_values,
            self.sweep.problem,
            self.sweep.values(self._index(line, pos)),
        )

    def _maybe_track(self, line: _Line, a: int | None, b: int | None) -> None:
        if a is None or b is None or a not in line.solutions or b not in line.solutions:
            return
        if (a, b) in line.outcomes or (a, b) in line.running:
            return
        values = tuple(self.sweep.values(self._index(line, q)) for q in range(a, b + 1))
        job = Interval(a, b, values, 0, line.solutions[a], line.solutions[b], self.sweep.settings.track)
        line.running.add((a, b))
        partial = line.partials.pop((a, b), None)
        if partial is not None:
            self._enqueue(
                self._index(line, a),
                ("track", line, (a, b)),
                certify_partial,
                self.sweep.problem,
                job,
                partial,
            )
        else:
            self._enqueue(
                self._index(line, a), ("track", line, (a, b)), track_interval, self.sweep.problem, job
            )

    def _enqueue(self, priority: int, what: tuple, fn, *args) -> None:
        """Queue a task; the earliest samples' tasks go to the executor first, at most ``capacity`` at a
        time, so that results come out early in sample order (streaming) whatever the executor."""
        import heapq

        self.seq += 1
        heapq.heappush(self.queue, (priority, self.seq, what, fn, args))

    def _pump(self) -> None:
        import heapq

        while self.queue and len(self.pending) < self.capacity:
            _, _, what, fn, args = heapq.heappop(self.queue)
            self.pending[self.ex.submit(fn, *args)] = what

    def _finished(self, fut) -> None:
        kind, line, key = self.pending.pop(fut)
        if kind == "solve":
            try:
                sol = self.ex.result(fut)
            except Exception as exc:  # noqa: BLE001 - a worker that died, a lost connection
                sol = Solution(
                    self.sweep.values(self._index(line, key)),
                    "failed",
                    f"the worker solving this sample failed ({exc.__class__.__name__}: {exc})",
                )
            line.solutions[key] = sol
            if self.keep_solutions:
                self.solutions[self._index(line, key)] = sol
            self.counts["solved"] += 1
            lo, hi = line.neighbours(key)
            self._maybe_track(line, lo, key)
            self._maybe_track(line, key, hi)
            return
        a, b = key
        line.running.discard(key)
        try:
            out = self.ex.result(fut)
        except Exception as exc:  # noqa: BLE001
            mid = (a + b) // 2
            out = IntervalOutcome(
                a,
                b,
                "failed" if b - a > 1 else "linked",
                tuple([-1] * line.solutions[a].total),
                split=(mid,) if b - a > 1 else (),
                reason=f"the worker tracking this interval failed ({exc})",
            )
        if out.status == "failed":
            why = f"tracking from sample {self._index(line, a)} to {self._index(line, b)}: {out.reason}"
            if out.partial is not None:
                line.partials[(out.partial.a, out.partial.b)] = out.partial
            for pos in out.split:
                if pos not in line.solutions and pos not in line.anchors:
                    self._solve(line, pos, "re-solved", why)
            if not any(a < p < b for p in out.split):  # cannot happen; never loop forever
                self._solve(line, (a + b) // 2, "re-solved", why)
            return
        line.outcomes[key] = out

    # -------------------------------------------------------------------------------- records
    def _new_branch(self) -> str:
        name = f"B{self.next_branch:04d}"
        self.next_branch += 1
        return name

    def _anchor_record(self, line: _Line, pos: int) -> SampleRecord:
        sol = line.solutions[pos]
        index = self._index(line, pos)
        counts = None
        if sol.status in ("ok", "incomplete"):
            counts = Counts.of(sol.total, sol.family_counts(), sol.verdict_counts())
        points = None
        if self.sweep.points:
            ids = self._branch_ids(line, pos, sol)
            points = (
                tuple(
                    sorted(
                        (
                            Point(ids[j], float(sol.coordinate[j]), VERDICTS[sol.verdicts[j]], sol.ids[j])
                            for j in range(sol.total)
                        ),
                        key=lambda p: p.branch,
                    )
                )
                if counts
                else ()
            )
        return SampleRecord(
            index,
            self.sweep.grid(index),
            sol.values,
            sol.status,
            line.kind[pos],
            sol.complete,
            counts,
            sol.error,
            sol.diagnostics,
            None,
            points,
            line.why.get(pos),
        )

    def _branch_ids(self, line: _Line, pos: int, sol: Solution) -> dict[int, str]:
        """Branch ids of the classes solved at ``pos``: carried over from the previous solved sample
        through the interval's link, new ones for the rest (in class order)."""
        ids: dict[int, str] = {}
        if pos == line.start and pos < len(self.kept) - line.number * line.count:
            kept = self.records[self._index(line, pos)]
            by_id = {p.id: p.branch for p in (kept.points or ()) if p.id is not None}
            ids = {j: by_id[c] for j, c in enumerate(sol.ids) if c in by_id}
        elif pos > line.start:
            a, _ = line.neighbours(pos)
            out = line.outcomes.get((a, pos))
            if out is not None and line.ids_at == a:
                for j, target in enumerate(out.link):
                    if target >= 0 and j in line.ids:
                        ids[int(target)] = line.ids[j]
        for j in range(sol.total):
            if j not in ids:
                ids[j] = self._new_branch()
        line.ids, line.ids_at = ids, pos
        return ids

    def _tracked_record(self, line: _Line, pos: int, a: int, b: int) -> SampleRecord:
        out = line.outcomes[(a, b)]
        t = out.interior[pos - a - 1]
        start = line.solutions[a]
        index = self._index(line, pos)
        fams = start.family_counts()
        counts = Counts.of(
            start.total, fams, {v: int((t.verdicts == k).sum()) for k, v in enumerate(VERDICTS)}
        )
        points = None
        if self.sweep.points:
            points = tuple(
                sorted(
                    (
                        Point(line.ids[j], float(t.coordinate[j]), VERDICTS[t.verdicts[j]])
                        for j in range(start.total)
                    ),
                    key=lambda p: p.branch,
                )
            )
        return SampleRecord(
            index,
            self.sweep.grid(index),
            self.sweep.values(index),
            "ok",
            "tracked",
            True,
            counts,
            None,
            (),
            (self._index(line, a), self._index(line, b)),
            points,
        )

    def _hand_out(self, line: _Line) -> bool:
        """Hand out the line's samples that are final, in order; True when the line is done."""
        while line.next < line.count:
            pos = line.next
            if pos in line.anchors:
                if pos not in line.solutions:
                    return False
                if pos > line.start:
                    a, _ = line.neighbours(pos)
                    if (a, pos) not in line.outcomes:
                        return False
                record = self._anchor_record(line, pos)
            else:
                a, b = line.neighbours(pos)
                out = line.outcomes.get((a, b))
                if out is None or out.status != "certified":
                    return False
                record = self._tracked_record(line, pos, a, b)
                self.counts["tracked"] += 1
            self._deliver(record)
            line.next += 1
            if pos in line.anchors:  # what lies before this anchor is no longer needed
                for q in [q for q in line.solutions if q < pos]:
                    del line.solutions[q]
                for key in [k for k in line.outcomes if k[1] <= pos]:
                    del line.outcomes[key]
        return True

    def _deliver(self, record: SampleRecord) -> None:
        """Hand a final record out; one that a resumed file had is computed again and replaces it."""
        if record.index < len(self.kept) and self.records[record.index].as_dict() != record.as_dict():
            self.notes.append(
                f"sample {record.index}: the file being resumed had another result; replaced by the "
                "recomputed one"
            )
        self.records[record.index] = record
        if self.on_sample is not None:
            self.on_sample(record)

    # -------------------------------------------------------------------------------- main loop
    def run(self) -> SweepResult:
        """Compute every sample not kept, in sample order.

        Returns
        -------
        SweepResult
            The samples, the events found between them, and the notes.
        """
        lines = self._lines()
        order = sorted(lines, key=lambda ln: ln.number)
        while True:
            while order and self._hand_out(order[0]):
                order.pop(0)
            if self.progress:
                done = sum(r is not None for r in self.records)
                self.progress(
                    f"sweep: {done}/{self.sweep.size} samples ({self.counts['solved']} solved from "
                    f"scratch, {self.counts['tracked']} tracked)"
                )
            self._pump()
            if not self.pending:
                break
            finished = self.ex.wait(list(self.pending))
            for fut in sorted(finished, key=lambda f: self._order_key(self.pending[f])):
                self._finished(fut)
        if order:  # cannot happen: every interval ends certified, linked or split down to neighbours
            raise RuntimeError("sweep stopped with unfinished samples")
        samples = tuple(r for r in self.records if r is not None)
        events: tuple[Event, ...] = ()
        spent: list = []
        if self.sweep.points and self.sweep.settings.events:
            from nbody_eq.sweep.events import locate_events

            events = locate_events(self.sweep, samples, self.ex, self.progress, self.solutions, spent)
        return SweepResult(self.sweep, samples, events, tuple(self.notes), tuple(spent))

    @staticmethod
    def _order_key(item) -> tuple:
        kind, line, key = item
        return (line.number, key if isinstance(key, tuple) else (key, key), kind)


def run_sweep(
    sweep: Sweep,
    executor: Executor | None = None,
    *,
    on_sample: Callable[[SampleRecord], None] | None = None,
    progress: Callable[[str], None] | None = None,
    kept: Sequence[SampleRecord] = (),
) -> SweepResult:
    """Run a sweep.

    Parameters
    ----------
    sweep : Sweep
        What to compute (:func:`make_sweep`).
    executor : Executor, optional
        Where the solves run (default: in this process).
    on_sample : callable, optional
        Receives every new sample record in sample order as soon as it is final.
    progress : callable, optional
        Receives short messages about long work.
    kept : sequence of SampleRecord
        The records of a previous, interrupted run of the same sweep (a prefix, in order), which are not
        computed again.

    Returns
    -------
    SweepResult
        Every sample, the events and the notes.
    """
    from nbody_eq.sweep.executors import Executor as Serial

    own = executor is None
    ex = Serial() if own else executor
    try:
        return Driver(sweep, ex, on_sample=on_sample, progress=progress, kept=kept).run()
    finally:
        if own:
            ex.close()


def with_samples(result: SweepResult, samples: Sequence[SampleRecord]) -> SweepResult:
    """The same result with other samples (a resumed run's kept records and its new ones).

    Parameters
    ----------
    result : SweepResult
        A sweep's result.
    samples : sequence of SampleRecord
        The samples it should hold.

    Returns
    -------
    SweepResult
        A copy.
    """
    return replace(result, samples=tuple(samples))
