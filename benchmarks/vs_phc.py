"""Benchmark: our homotopy solver vs ``phc -b`` on identical random chain systems.

    python benchmarks/vs_phc.py [--min-n 3] [--max-n 6] [--n7] [--seed 0]

Prints n, paths (Bezout number), our time, phc time, ratio phc/ours, both real counts.
``--n7`` additionally runs n = 7 with our solver only and reports peak memory
(``resource.getrusage``, max RSS of this process).  Prints figures; not a timed test.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
from common import peak_mb, same_solutions  # noqa: E402  (also puts the checkout and tests/ on sys.path)
from oracles.phc import phc_available, solve_planar_phc  # noqa: E402

from nbody_eq.homotopy import random_planar_system, solve_planar_system  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--min-n", type=int, default=3)
    ap.add_argument("--max-n", type=int, default=6)
    ap.add_argument("--n7", action="store_true", help="also run n = 7 (ours only) with peak memory")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random systems and of our solver")
    ap.add_argument("--no-phc", action="store_true", help="skip phc (our timings only)")
    args = ap.parse_args(argv)

    have_phc = phc_available() is not None and not args.no_phc
    if not have_phc:
        print("phc not available: timing our solver only", file=sys.stderr)
    hdr = (
        f"{'n':>2} {'paths':>6} {'ours [s]':>9} {'phc [s]':>9} {'ratio':>7} {'real ours':>9} {'real phc':>8} "
        f"{'same':>5} {'complete':>8}"
    )
    print(hdr)
    print("-" * len(hdr))
    ns = list(range(args.min_n, args.max_n + 1)) + ([7] if args.n7 else [])
    for n in ns:
        P = random_planar_system(n, np.random.default_rng([args.seed, n]), "chain")
        t0 = time.perf_counter()
        res = solve_planar_system(P, seed=args.seed)
        ours = time.perf_counter() - t0
        nr = len(res.real_solutions)
        if have_phc and n < 7:
            ph = solve_planar_phc(P)
            tp, npr = ph.seconds, len(ph.real)
            same = "yes" if same_solutions(res.real_solutions, ph.real) and nr == npr else "NO"
            line = f"{n:>2} {4**n:>6} {ours:>9.2f} {tp:>9.2f} {tp / ours:>6.1f}x {nr:>9} {npr:>8} {same:>5}"
        else:
            line = f"{n:>2} {4**n:>6} {ours:>9.2f} {'-':>9} {'-':>7} {nr:>9} {'-':>8} {'-':>5}"
        line += f" {str(res.certificate.complete):>8}"
        if n == 7:
            line += f"   peak RSS {peak_mb():.0f} MB"
        print(line, flush=True)
    print(f"\npeak RSS of this process: {peak_mb():.0f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
