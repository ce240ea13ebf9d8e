"""Benchmark of `nbody-eq sweep`: a 200-sample sweep of the 3-body chain (configs/chain-3.yaml,
1056 equilibrium classes) over the tip box's mass, tracked (solved from scratch every K-th sample and
where tracking cannot be certified, continuation in between) against solving every sample from
scratch.  Prints the wall times, their ratio and checks that both give the same counts per sample.

    python benchmarks/sweep.py [--samples 200] [--anchor-every 8 16]

Events are left out of both runs (--no-events): they are located the same way, by full solves, in
both modes, so they add the same time to each.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from nbody_eq.sweep.run import Settings, make_sweep, run_sweep  # noqa: E402

CONFIG = str(Path(__file__).resolve().parent.parent / "configs" / "chain-3.yaml")


def timed(settings: Settings, vary: str):
    sw = make_sweep(CONFIG, [vary], settings)
    t = time.perf_counter()
    result = run_sweep(sw)
    return time.perf_counter() - t, result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=200)
    ap.add_argument("--anchor-every", type=int, nargs="+", default=[8, 16])
    args = ap.parse_args()
    vary = f"bodies.b3.mass=4:12:{args.samples}"
    print(f"nbody-eq sweep {CONFIG} --vary '{vary}' --no-events  (vs the same with --no-track)")
    t_solved, solved = timed(Settings(track=False, events=False), vary)
    reference = [s.counts for s in solved.samples]
    print(f"  every sample solved from scratch: {t_solved:7.1f} s  ({t_solved / args.samples:.3f} s/sample)")
    for k in args.anchor_every:
        t, tracked = timed(Settings(track=True, anchor_every=k, events=False), vary)
        methods = [s.method for s in tracked.samples]
        same = [s.counts for s in tracked.samples] == reference
        print(f"  tracked, --anchor-every {k:3d}:    {t:7.1f} s  ({methods.count('tracked')} tracked, "
              f"{methods.count('anchor')} anchors, {methods.count('re-solved')} re-solved)  "
              f"ratio {t_solved / t:.2f}x  counts identical: {same}")


if __name__ == "__main__":
    main()
