"""Benchmark of `nbody-eq sweep`.

1. Tracking: a 200-sample sweep of the 3-body chain (configs/chain-3.yaml, 1056 equilibrium classes)
   over the tip box's mass, tracked (solved from scratch every K-th sample and where tracking cannot
   be certified, continuation in between) against solving every sample from scratch, both without
   events.  Prints the wall times, their ratio and checks that both give the same counts per sample.
2. Events: design maps of two-body files over a joint point (the count change of paper-3.3 at its
   symmetric configuration, the fold of paper-3.6), with events against --no-events, measured in the
   same run.  Events are bracketed by continuation and confirmed by full solves at the bracket ends;
   the target is a ratio of at most 2.  Lists the events' full solves, slowest first (next to a
   pitchfork a solve is several times slower than at a sample), and the ratio without them.

    python benchmarks/sweep.py [--part tracking|events|all] [--maps FILE ...] [--repeat 3]
                               [--samples 200] [--anchor-every 8 16]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from nbody_eq.sweep.run import Settings, make_sweep, run_sweep  # noqa: E402

CONFIGS = Path(__file__).resolve().parent.parent / "configs"
CONFIG = str(CONFIGS / "chain-3.yaml")
EVENT_MAPS = (
    ("paper-3.3.yaml", "joints.j1.points[0][1]=0:0.6:13"),
    ("paper-3.6-all-branches.yaml", "joints.j1.points[0][1]=0.6:2:8"),
)


def timed(settings: Settings, vary: str, config: str = CONFIG):
    """(wall seconds, result) of one sweep, run in this process."""
    (wall, _), result = clocked(settings, vary, config)
    return wall, result


def clocked(settings: Settings, vary: str, config: str = CONFIG):
    """((wall seconds, CPU seconds of this process), result) of one sweep run in this process: on a
    shared machine the CPU time is the steadier measure of the work (the wall time depends on the
    load)."""
    sw = make_sweep(config, [vary], settings)
    t, c = time.perf_counter(), time.process_time()
    result = run_sweep(sw)
    return (time.perf_counter() - t, time.process_time() - c), result


def tracking(samples: int, anchor_every: list[int]) -> None:
    vary = f"bodies.b3.mass=4:12:{samples}"
    print(f"nbody-eq sweep {CONFIG} --vary '{vary}' --no-events  (vs the same with --no-track)")
    t_solved, solved = timed(Settings(track=False, events=False), vary)
    reference = [s.counts for s in solved.samples]
    print(f"  every sample solved from scratch: {t_solved:7.1f} s  ({t_solved / samples:.3f} s/sample)")
    for k in anchor_every:
        t, tracked = timed(Settings(track=True, anchor_every=k, events=False), vary)
        methods = [s.method for s in tracked.samples]
        same = [s.counts for s in tracked.samples] == reference
        print(f"  tracked, --anchor-every {k:3d}:    {t:7.1f} s  ({methods.count('tracked')} tracked, "
              f"{methods.count('anchor')} anchors, {methods.count('re-solved')} re-solved)  "
              f"ratio {t_solved / t:.2f}x  counts identical: {same}")


def best_of(repeat: int, settings: Settings, vary: str, config: str):
    """((least wall seconds, least CPU seconds), the result of the fastest run) of ``repeat`` runs: on a
    shared machine the least time is the one least disturbed by other work."""
    runs = [clocked(settings, vary, config) for _ in range(repeat)]
    wall = min(w for (w, _), _ in runs)
    cpu = min(c for (_, c), _ in runs)
    return (wall, cpu), min(runs, key=lambda r: r[0][0])[1]


def events(maps: list[str], repeat: int) -> None:
    for name, vary in EVENT_MAPS:
        if maps and name not in maps:
            continue
        config = str(CONFIGS / name)
        print(f"nbody-eq sweep configs/{name} --vary '{vary}'  (vs the same with --no-events; "
              f"the least of {repeat} runs each)")
        timed(Settings(events=False), vary.rsplit(":", 1)[0] + ":1", config)  # warm-up: caches, imports
        (t_plain, c_plain), plain = best_of(repeat, Settings(events=False), vary, config)
        (t_events, c_events), result = best_of(repeat, Settings(events=True), vary, config)
        same = [s.counts for s in result.samples] == [s.counts for s in plain.samples]
        print(f"  --no-events: {t_plain:7.1f} s   with events: {t_events:7.1f} s   "
              f"ratio {t_events / t_plain:.2f}  (target <= 2)  samples identical: {same}")
        print(f"  CPU time: --no-events {c_plain:7.1f} s   with events {c_events:7.1f} s   "
              f"ratio {c_events / c_plain:.2f}")
        for e in result.events:
            print(f"    {e.kind} at {e.parameter:.6g} in [{e.bracket[0]:.6g}, {e.bracket[1]:.6g}], "
                  f"{e.below.total} -> {e.above.total} classes, confirmed: {'yes' if e.confirmed else 'no'}")
        spent = result.event_solves
        solving = sum(s.seconds for s in spent)
        print(f"  the events' full solves: {len(spent)}, {solving:.1f} s of the {t_events - t_plain:.1f} s "
              f"the events added (each value solved once: {len({s.value for s in spent}) == len(spent)}); "
              f"without them the ratio would be {(t_events - solving) / t_plain:.2f}")
        for s in sorted(spent, key=lambda s: -s.seconds):
            print(f"    {s.seconds:6.2f} s  at {s.value:.9g}  ({s.what}, {s.status})")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("tracking", "events", "all"), default="all")
    ap.add_argument("--maps", nargs="+", default=[], metavar="FILE",
                    help="the event maps to run, by config file name (default: all)")
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--anchor-every", type=int, nargs="+", default=[8, 16])
    ap.add_argument("--repeat", type=int, default=3, help="runs of each event map; the least time counts")
    args = ap.parse_args()
    if args.part in ("events", "all"):
        events(args.maps, args.repeat)
    if args.part in ("tracking", "all"):
        tracking(args.samples, args.anchor_every)


if __name__ == "__main__":
    main()
