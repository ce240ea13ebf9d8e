"""Benchmark of the spatial family: n = 2 against ``phc -b`` on the identical system, and
n = 3, on random generic systems (joint points off every principal plane).

    python benchmarks/spatial.py [--seed 1] [--no-phc] [--no-n3] [--total-degree]

Prints one row per solve: wall and CPU seconds, paths tracked, the certificate's accounting, real
solutions (isolated equilibrium attitudes), whether they equal phc's, and the peak RSS of this process
(resource.getrusage).  ``--total-degree`` adds the total-degree homotopy (Bézout accounting) for
n = 2.  Progress of long solves goes to stderr.  Prints figures; not a timed test.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
from common import peak_mb, same_solutions  # noqa: E402  (also puts the checkout and tests/ on sys.path)
from oracles.phc import phc_available  # noqa: E402
from oracles.phc_spatial import solve_spatial_phc  # noqa: E402
from systems import random_system  # noqa: E402

from nbody_eq.equilibria.spatial import family_of, spatial_equilibria, spatial_system, unknowns  # noqa: E402


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _row(n, solver, wall, cpu, c, real, same="", complete="", rss="") -> str:
    """One table row; ``c`` holds paths_tracked, finite_regular, singular, diverging, failed."""
    cells = [f"{n:>2}", f"{solver:<22}", f"{wall:>9.2f}", f"{cpu:>8}", f"{c['paths_tracked']:>6}",
             f"{c['finite_regular']:>6}", f"{c['singular']:>5}", f"{c['diverging']:>6}", f"{c['failed']:>4}",
             f"{real:>5}", f"{same:>5}", f"{complete:>8}", f"{rss:>7}"]
    return " ".join(cells)


def _solve(system, method: str):
    w, c = time.perf_counter(), time.process_time()
    res = spatial_equilibria(system, method=method, progress=_progress)
    return res, time.perf_counter() - w, time.process_time() - c


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=1, help="seed of the random systems")
    ap.add_argument("--no-phc", action="store_true", help="skip phc")
    ap.add_argument("--no-n3", action="store_true", help="skip n = 3")
    ap.add_argument("--total-degree", action="store_true", help="also the total-degree homotopy for n = 2")
    args = ap.parse_args(argv)
    have_phc = phc_available() is not None and not args.no_phc
    hdr = (f"{'n':>2} {'solver':<22} {'wall [s]':>9} {'cpu [s]':>8} {'paths':>6} {'finite':>6} {'sing':>5} "
           f"{'diverg':>6} {'fail':>4} {'real':>5} {'same':>5} {'complete':>8} {'RSS MB':>7}")
    rows = [hdr, "-" * len(hdr)]
    print(hdr, flush=True)
    pair = random_system(np.random.default_rng([args.seed, 2]), 2)
    methods = ["parameter"] + (["total-degree"] if args.total_degree else [])
    ours = {}
    for method in methods:
        res, wall, cpu = _solve(pair, method)
        c = res.summary[0]["certificate"]
        ours[method] = (res, wall)
        line = _row(2, method, wall, f"{cpu:.2f}", c, len(res.rotations), "", str(res.complete),
                    f"{peak_mb():.0f}")
        rows.append(line)
        print(line, flush=True)
    if have_phc:
        _, fam = family_of(pair)
        ph = solve_spatial_phc(spatial_system(fam.A_blocks()))
        x = unknowns(ours["parameter"][0].rotations)
        same = "yes" if same_solutions(x, ph.real) else "NO"
        counts = {"paths_tracked": 4096, "finite_regular": len(ph.finite) - ph.singular,
                  "singular": ph.singular, "diverging": 4096 - len(ph.finite), "failed": "-"}
        line = _row(2, "phc -b", ph.seconds, "-", counts, len(ph.real), same, "-", "-")
        rows.append(line)
        print(line, flush=True)
        ratio = ph.seconds / ours["parameter"][1]
        rows.append(f"   n = 2: ours {ours['parameter'][1]:.2f} s vs phc {ph.seconds:.0f} s: "
                    f"{ratio:.0f}x faster ({ph.version})")
        print(rows[-1], flush=True)
    if not args.no_n3:
        triple = random_system(np.random.default_rng([args.seed, 3]), 3)
        res, wall, cpu = _solve(triple, "auto")
        c = res.summary[0]["certificate"]
        solver = "parameter" if c["bezout"] < 2**18 else "total-degree"
        line = _row(3, solver, wall, f"{cpu:.2f}", c, len(res.rotations), "", str(res.complete),
                    f"{peak_mb():.0f}")
        rows.append(line)
        print(line, flush=True)
    print("\n" + "\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
