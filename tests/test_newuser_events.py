"""Issue 23, items 1 and 5: design maps whose events cost little more than their samples, with honest
event rows and progress per bisection step; progress lines that stay away from quick work and say
what a long solve is doing."""

import re
import subprocess
import sys
from functools import partial
from pathlib import Path

import pytest
import yaml
from click.testing import CliRunner

import nbody_eq as nq
from nbody_eq.cli import main
from nbody_eq.cli.options import PROGRESS_DELAY_ENV, Progress
from nbody_eq.config import parse_config
from nbody_eq.render import documents
from nbody_eq.sweep import events as ev
from nbody_eq.sweep.run import Settings, make_sweep, run_sweep
from nbody_eq.sweep.tasks import Solution, solve_values

ROOT = Path(__file__).parent.parent
P33 = str(ROOT / "configs" / "paper-3.3.yaml")
PITCHFORK = "bodies.box2.mass=10.5:11:2"  # paper-3.3 without the spatial family: 40 -> 48 classes near 10.67


def solve_mass(mass: float):
    """An independent solve of paper-3.3 with box2's mass changed, through the config layer."""
    raw = yaml.safe_load(Path(P33).read_text())
    raw["bodies"][1]["mass"] = mass
    return nq.solve(nq.System.from_config(parse_config(raw, "test")), spatial=False, stability=False)


def sweep(monkeypatch, inside=None):
    """The pitchfork sweep through the API; ``inside(values) -> Solution | None`` replaces the events'
    full solves at parameter values other than the samples.  Returns (result, progress messages, the
    values the events solved from scratch, the last progress message before each of those solves)."""
    solved, announced = [], []

    def counting(problem, values):
        solved.append(float(values[0]))
        announced.append(messages[-1] if messages else None)
        fake = inside(values) if inside is not None and float(values[0]) not in (10.5, 11.0) else None
        return fake if fake is not None else solve_values(problem, values)

    monkeypatch.setattr(ev, "solve_values", counting)
    messages = []
    result = run_sweep(make_sweep(P33, [PITCHFORK], Settings(spatial=False)), progress=messages.append)
    return result, messages, solved, announced


@pytest.fixture(scope="module")
def pitchfork():
    with pytest.MonkeyPatch.context() as mp:
        return sweep(mp)


# ------------------------------------------------------------------------------------------ item 1
def test_item1_events_spend_full_solves_only_on_confirming_them(pitchfork):
    """The bracket comes from continuation: the events solve only at the bracket ends (not ~10 full
    solves of a bisection), and the solves either side, made independently here, show the change."""
    result, _, solved, _ = pitchfork
    (e,) = result.events
    assert e.kind == "pitchfork" and e.confirmed and e.note is None
    lo, hi = e.bracket
    assert 10.5 < lo < hi < 11.0 and hi - lo <= e.tolerance * (1 + 1e-9)
    assert len(solved) <= 4, solved  # two confirmations (+ at most two to narrow a spread bracket)
    assert set(solved) >= {lo, hi}
    assert (len(solve_mass(lo).equilibria), len(solve_mass(hi).equilibria)) == (40, 48)


def test_item1_confirming_solves_are_as_far_from_the_event_as_the_tolerance_allows(pitchfork):
    """Continuation locates the event to a sixteenth of the tolerance; the confirming solves are at the
    ends of a bracket of the tolerance's full width about it (next to a pitchfork a full solve is many
    times slower than at 1e-4 of it), and still show the change either side."""
    result, messages, _, _ = pitchfork
    (e,) = result.events
    lo, hi = e.bracket
    assert hi - lo == pytest.approx(e.tolerance, rel=1e-9)  # not the continuation's tolerance / 16
    widths = [float(b) - float(a) for a, b in (re.search(r"bracket \[([^,]+), ([^\]]+)\]", m).groups()
                                               for m in messages if "bisection step" in m)]
    assert min(widths) <= e.tolerance / 8  # the continuation went finer than the bracket
    assert (len(solve_mass(lo).equilibria), len(solve_mass(hi).equilibria)) == (40, 48)


def test_item1_progress_reports_every_bisection_step(pitchfork):
    _, messages, _, _ = pitchfork
    steps = [m for m in messages if "bisection step" in m]
    assert len(steps) >= 8  # 0.5 down to 5e-4 is ten halvings per side
    numbers = [int(m.split("bisection step ")[1].split(",")[0]) for m in steps]
    assert numbers == list(range(1, len(steps) + 1))
    brackets = [re.search(r"bracket \[([^,]+), ([^\]]+)\]", m).groups() for m in steps]
    widths = [float(b) - float(a) for a, b in brackets]
    assert min(widths) < 0.01 < max(widths)
    assert any("confirming events" in m for m in messages)


@pytest.mark.slow
@pytest.mark.parametrize("config, vary, events, most", [
    ("paper-3.3.yaml", "joints.j1.points[0][1]=0:0.05:2", [("bifurcation", 0.0, 48, 144)], 45),
    ("paper-3.6-all-branches.yaml", "joints.j1.points[0][1]=0.6:2:8",
     [("fold", 0.669671630859375, 400, 408), ("pitchfork", 1.8208679199218747, 408, 392)], 100),
])
def test_item1_bisection_trials_spend_few_newton_corrections(monkeypatch, config, vary, events, most):
    """Counted, not timed.  At paper-3.3's symmetric configuration (branches running into one another at
    the sample) a trial as narrow as the width aimed at is no longer split into 32 sub-steps: 28 Newton
    corrections instead of 89.  At paper-3.6's fold and pitchfork a failed trial's halvings also move
    the live end and place the next trial: 74 instead of 155.  The same events either way."""
    from nbody_eq.sweep import track

    corrections = [0]
    inside = [False]
    plain_correct, plain_where = track.correct, ev._where

    def correct(*args, **kwargs):
        corrections[0] += inside[0]
        return plain_correct(*args, **kwargs)

    def where(*args, **kwargs):
        inside[0] = True
        try:
            return plain_where(*args, **kwargs)
        finally:
            inside[0] = False

    monkeypatch.setattr(track, "correct", correct)
    monkeypatch.setattr(ev, "_where", where)
    result = run_sweep(make_sweep(str(ROOT / "configs" / config), [vary], Settings()))
    assert [(e.kind, e.below.total, e.above.total) for e in result.events] == [(k, a, b) for k, _, a, b in events]
    for e, (_, at, _, _) in zip(result.events, events, strict=True):
        assert e.confirmed and e.parameter == pytest.approx(at, abs=e.tolerance)
    assert 0 < corrections[0] <= most


@pytest.mark.slow
def test_item1_no_event_is_confirmed_by_an_incomplete_solve(monkeypatch):
    """Every solve inside the gap is incomplete: the event is found but cannot be confirmed, and its
    note says why and what to do (on main: 'confirmed yes' next to 'bisection stopped … incomplete')."""
    result, _, _, _ = sweep(monkeypatch, lambda v: Solution(tuple(v), "incomplete", "test: a family not certified"))
    assert result.events
    for e in result.events:
        assert not e.confirmed
        assert "incomplete" in e.note and "nbody-eq solve" in e.note


def test_item1_an_unconfirmed_event_says_what_to_do():
    """Bracket ends whose solves show no change: the note gives the counts found and the two things a
    user can try, never the old 'the solves at the bracket ends do not show the change'."""
    same = solve_values(make_sweep(P33, [PITCHFORK], Settings(spatial=False)).problem, (10.5,))
    confirmed, note = ev._confirm(same, same, 10.6, 10.7)
    assert not confirmed
    assert "do not show the change" not in note
    assert f"give {same.total} and {same.total} classes" in note
    assert "--event-tol" in note and "nbody-eq solve" in note


def test_item1_changes_closer_than_the_tolerance_are_one_event():
    """Beside a degenerate configuration the solves may show several count changes within the
    tolerance (400 -> 416 -> 412 -> 408 for paper-3.6 with the spatial family): one event, its note
    giving the counts in between; changes further apart stay separate."""
    from dataclasses import replace

    problem = make_sweep(P33, [PITCHFORK], Settings(spatial=False)).problem
    below, above = solve_values(problem, (10.5,)), solve_values(problem, (11.0,))
    assert (below.total, above.total) == (40, 48)
    c40, c48 = ev._counts(below), ev._counts(above)
    c44 = replace(c48, total=44)
    for width, merged in ((1e-4, True), (3e-3, False)):
        lo, mid, hi = 10.66, 10.66 + width / 2, 10.66 + width
        gap = ev.Gap("count", (0, 1), 10.5, 11.0, c40, c48, 1e-3)
        solves = ev.Solves(problem, None, {lo: below, hi: above}, None)
        events = [ev.Event("fold", 0.5 * (lo + mid), (lo, mid), 1e-3, (0, 1), c40, c44, True),
                  ev.Event("fold", 0.5 * (mid + hi), (mid, hi), 1e-3, (0, 1), c44, c48, True)]
        out = ev._merge_close(problem, gap, events, solves)
        if merged:
            (e,) = out
            assert e.confirmed and e.bracket == (lo, hi) and (e.below.total, e.above.total) == (40, 48)
            assert "40 -> 44 -> 48 classes" in e.note
        else:
            assert out == events


def test_item1_each_full_solve_is_announced_before_it_runs_and_accounted(pitchfork):
    """With one worker a solve runs inside ``submit``: the line naming it must come first (on main the
    line for 'full solve 1/2' came after both had run); every solve the events ran is in
    ``event_solves``, each value once, the bracket ends among them."""
    result, _, solved, announced = pitchfork
    (e,) = result.events
    assert solved and set(solved) >= set(e.bracket)
    for v, line in zip(solved, announced, strict=True):
        assert "full solve" in line and f"at {v:.9g}" in line, line
    spent = result.event_solves
    assert [s.value for s in spent] == solved and len(set(solved)) == len(solved)  # each value once
    assert all(s.status == "ok" and s.seconds > 0 for s in spent)


def test_item1_a_tracked_sample_at_a_stability_gap_is_continued_to_not_solved_again(monkeypatch):
    """A stability gap whose ends were tracked (no solve of their own): their classes come from
    continuing the solved sample their tracking started at (what tracking certified), not from a full
    solve; the event is the one the full solves give."""
    debra = str(ROOT / "configs" / "single-debra-delp.yaml")
    make = partial(make_sweep, debra, ["bodies.body.inertia[1]=0.5:0.8:13"], Settings())
    result = run_sweep(make())
    samples = {s.values[0]: s for s in result.samples}
    (e,) = result.events
    assert e.kind == "stability" and e.confirmed
    assert samples[result.samples[e.between[0]].values[0]].method == "tracked"  # the gap's lower end
    assert not {s.value for s in result.event_solves} & set(samples)  # no sample solved again
    monkeypatch.setattr(ev, "_tracked_ends", lambda *args: {})
    solved = run_sweep(make())
    assert {s.value for s in solved.event_solves} & set(samples)  # the old way: the end solved again
    assert solved.events == result.events


class OneAtATime:
    """An executor with two workers whose tasks finish one per ``wait``, in submission order."""

    name, capacity = "fake", 2

    def __init__(self):
        self.queue = []

    def submit(self, fn, *args):
        from concurrent.futures import Future

        fut = Future()
        self.queue.append((fut, fn, args))
        return fut

    def wait(self, futures):
        fut, fn, args = self.queue.pop(0)
        fut.set_result(fn(*args))
        return [fut]

    def result(self, fut):
        return fut.result()


def test_item1_parallel_solves_are_submitted_to_capacity_and_reported_as_they_finish():
    problem = make_sweep(P33, [PITCHFORK], Settings(spatial=False)).problem
    messages = []
    pool = OneAtATime()
    solves = ev.Solves(problem, pool, {}, messages.append)
    values = [10.5, 10.6, 10.7]
    out = solves.get(values + [10.6])
    assert [s.values[0] for s in out] == values + [10.6] and all(s.usable for s in out)
    assert out[1] is out[3] and len({s.total for s in out}) > 1  # different values, different counts
    assert [s.value for s in solves.spent] == values  # 10.6 asked twice, solved once
    starts = [m for m in messages if "full solve " in m]
    assert [m.split("full solve ")[1].split(" at")[0] for m in starts] == ["1/3", "2/3", "3/3"]
    assert messages.index(starts[2]) > messages.index(next(m for m in messages if "1 of 3" in m))  # to capacity
    assert solves.get([10.7]) == [out[2]] and len(solves.spent) == 3  # known: not solved again


def test_item1_an_event_cannot_be_confirmed_beside_a_note_saying_it_is_not():
    from nbody_eq.sweep.records import Event

    c = ev._counts(Solution((0.0,), "ok"))
    with pytest.raises(ValueError, match="confirmed event"):
        Event("fold", 0.5, (0.0, 1.0), 1e-3, (0, 1), c, c, True, note="not confirmed: the solve at 1 is incomplete")
    assert not Event("fold", 0.5, (0.0, 1.0), 1e-3, (0, 1), c, c, False, note="not confirmed: …").confirmed


@pytest.mark.slow
@pytest.mark.parametrize("stop", [0.1, 0.05])  # 0.05: continuation fails a third of the tolerance from 0
def test_item1_a_change_at_a_symmetric_sample_is_named_so(stop):
    """paper-3.3's joint point leaving the symmetry plane (y = 0 -> 0.1) splits spatial classes that
    coincide at y = 0 (48 -> 144): the event sits at the sample itself, confirmed, and is not called a
    fold (on main: a 'fold' at 5e-05)."""
    s = make_sweep(P33, [f"joints.j1.points[0][1]=0:{stop}:2"], Settings(spatial=True))
    result = run_sweep(s)
    (e,) = result.events
    assert e.parameter == 0.0 and e.bracket[0] == 0.0 and e.confirmed
    assert e.kind == "bifurcation" and "at the sample 0 itself" in e.note
    assert e.below.total < e.above.total


@pytest.mark.slow
def test_item1_benchmark_reports_the_events_ratio():
    """benchmarks/sweep.py measures a design map with and without events in one run (target <= 2)."""
    r = subprocess.run([sys.executable, str(ROOT / "benchmarks" / "sweep.py"), "--part", "events",
                        "--maps", "paper-3.3.yaml"], capture_output=True, text=True, timeout=900)
    assert r.returncode == 0, r.stderr
    line = next(x for x in r.stdout.splitlines() if "ratio" in x)
    assert float(line.split("ratio ")[1].split()[0]) <= 2.0
    assert "samples identical: True" in line


# ------------------------------------------------------------------------------------------ item 5
class Clock:
    def __init__(self):
        self.now = 100.0

    def __call__(self) -> float:
        return self.now


@pytest.mark.parametrize("tty", [False, True])
def test_item5_no_progress_line_during_the_delay(capsys, tty):
    clock = Clock()
    p = Progress(delay=5.0, clock=clock)
    p.tty = tty
    for t in (0.0, 1.0, 4.99):
        clock.now = 100.0 + t
        p(f"planar-x1x2: attempt 0: regular={int(t)}")
    assert capsys.readouterr().err == ""
    clock.now = 105.0
    p("spatial n = 3: attempt 0: 9728/9728 paths tracked")
    assert "9728/9728 paths tracked" in capsys.readouterr().err


def test_item5_a_new_stage_is_shown_at_once_repeats_are_thinned(capsys):
    clock = Clock()
    p = Progress(delay=0.0, clock=clock, min_interval=2.0)
    p.tty = False
    p("spatial n = 3: attempt 0: 9216/9728 paths tracked (144.3 s, about 8 s left)")
    clock.now += 0.5
    p("spatial n = 3: attempt 0: 9472/9728 paths tracked (144.8 s, about 7 s left)")  # same kind: thinned
    clock.now += 0.1
    p("spatial n = 3: attempt 0: classifying the 9728 path ends")  # a new stage: at once
    lines = capsys.readouterr().err.splitlines()
    assert [x.split(": ", 1)[1] for x in lines] == [
        "spatial n = 3: attempt 0: 9216/9728 paths tracked (144.3 s, about 8 s left)",
        "spatial n = 3: attempt 0: classifying the 9728 path ends"]


def test_item5_the_delay_comes_from_the_environment(monkeypatch, tmp_path):
    monkeypatch.delenv(PROGRESS_DELAY_ENV, raising=False)
    assert Progress().delay == 5.0
    config = ROOT / "configs" / "single-box.yaml"
    out = tmp_path / "r.json"
    runs = {}
    for value in ("0", "1e9", "soon"):
        monkeypatch.setenv(PROGRESS_DELAY_ENV, value)
        runs[value] = CliRunner().invoke(main, ["solve", str(config), "--format", "json", "-o", str(out)])
    assert runs["0"].exit_code == 0 and "nbody-eq: stability: verdicts for" in runs["0"].stderr
    assert runs["1e9"].exit_code == 0 and runs["1e9"].stderr == ""
    assert documents.loads(out.read_text())["equilibria"]
    bad = runs["soon"]
    assert bad.exit_code == 2 and bad.stderr.strip().splitlines() == [
        f"nbody-eq: error: {PROGRESS_DELAY_ENV}: expected a number of seconds >= 0, found 'soon'"]


def test_item5_a_solve_says_what_it_does_after_the_last_path_batch():
    messages = []
    result = nq.solve(nq.load_system(P33), spatial=False, progress=messages.append)
    n = len(result.equilibria)
    assert n == 48
    last_paths = max(i for i, m in enumerate(messages) if "attempt 0: regular=" in m)
    after = messages[last_paths + 1:]
    assert any(m.startswith("verifying ") and "attitude tuples" in m for m in after)
    assert f"stability: verdicts for {n} classes" in after
    classify = [i for i, m in enumerate(messages) if "classifying the" in m and "path ends" in m]
    assert classify and all(messages[i + 1].split(": attempt")[0] == messages[i].split(": attempt")[0]
                            for i in classify)
