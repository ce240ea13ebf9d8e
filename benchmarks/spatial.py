"""Benchmark of the spatial family: n = 2 against ``phc -b`` on the identical system, and
n = 3, on random generic systems (joint points off every principal plane), measured in one run.

    python benchmarks/spatial.py [--seed 1] [--repeat 3] [--no-phc] [--no-n3] [--total-degree] [--no-numpy]
                                 [--threads N]

Prints one row per solve: wall and CPU seconds (best of ``--repeat`` for n = 2, one run for n = 3),
the tracker (the compiled kernel or numpy; n = 3 by the kernel only), paths tracked, the certificate's
accounting, real solutions (isolated equilibrium attitudes), whether they equal phc's, the kernel's
GFLOP/s, its factorisations per path it tracked (each with an evaluation; the endgame's loops and the
re-tracks included: a measure of the tracker's work that does not depend on how fast the shared machine
is that hour), and the peak RSS of this process (resource.getrusage); then the ratio of phc's CPU time to
ours and a numpy matmul peak measured in the same run.  ``--threads N`` also solves n = 3 on N tracker
threads (``homotopy.tracker_threads``, what ``solve --jobs N`` does for one file): the same answer, the
wall time divided by up to N on an idle machine, the CPU time the same.  ``--total-degree`` adds the
total-degree homotopy (Bézout accounting) for n = 2.  Progress of long solves goes to stderr.  Prints
figures; not a timed test.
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
from vs_phc import children_cpu, matmul_peak  # noqa: E402

from nbody_eq.equilibria.spatial import family_of, spatial_equilibria, spatial_system, unknowns  # noqa: E402
from nbody_eq.homotopy import SolveOptions, kernel, tracker, tracker_threads  # noqa: E402


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def _row(n, solver, wall, cpu, c, real, same="", complete="", gflops="", rss="", work="") -> str:
    """One table row; ``c`` holds paths_tracked, finite_regular, singular, diverging, failed."""
    cells = [f"{n:>2}", f"{solver:<22}", f"{wall:>9.2f}", f"{cpu:>8}", f"{c['paths_tracked']:>6}",
             f"{c['finite_regular']:>6}", f"{c['singular']:>5}", f"{c['diverging']:>6}", f"{c['failed']:>4}",
             f"{real:>5}", f"{same:>5}", f"{complete:>8}", f"{gflops:>7}", f"{work:>7}", f"{rss:>7}"]
    return " ".join(cells)


def _solve(system, method: str, name: str, repeat: int = 1, threads: int = 1):
    """Best of ``repeat`` solves with the tracker ``name`` on ``threads`` tracker threads: result, wall,
    CPU seconds, kernel GFLOP/s, and the kernel's factorisations (each with an evaluation) per path
    tracked, the machine-independent measure of its work."""
    best = (np.inf, np.inf, "", "")
    for _ in range(repeat):
        before = dict(tracker.WORK)
        w, c = time.perf_counter(), time.process_time()
        with tracker_threads(threads):
            res = spatial_equilibria(system, method=method, progress=_progress,
                                     options=SolveOptions(kernel=name))
        wall, cpu = time.perf_counter() - w, time.process_time() - c
        secs = tracker.WORK["seconds"] - before["seconds"]
        gflops = f"{(tracker.WORK['flops'] - before['flops']) / secs / 1e9:.2f}" if secs > 0 else "-"
        paths = tracker.WORK["paths"] - before["paths"]
        work = f"{(tracker.WORK['factorisations'] - before['factorisations']) / paths:.0f}" if paths else "-"
        if cpu < best[1]:
            best = (wall, cpu, gflops, work)
    return (res, *best)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=1, help="seed of the random systems")
    ap.add_argument("--repeat", type=int, default=3, help="solves of n = 2 per figure (the best is reported)")
    ap.add_argument("--no-phc", action="store_true", help="skip phc")
    ap.add_argument("--no-n3", action="store_true", help="skip n = 3")
    ap.add_argument("--no-numpy", action="store_true", help="skip the numpy tracker")
    ap.add_argument("--total-degree", action="store_true", help="also the total-degree homotopy for n = 2")
    ap.add_argument("--threads", type=int, default=1, help="also solve n = 3 on this many tracker threads")
    args = ap.parse_args(argv)
    have_phc = phc_available() is not None and not args.no_phc
    _, info = kernel.load()
    _progress(info.describe())
    peak = matmul_peak()
    hdr = (f"{'n':>2} {'solver':<22} {'wall [s]':>9} {'cpu [s]':>8} {'paths':>6} {'finite':>6} {'sing':>5} "
           f"{'diverg':>6} {'fail':>4} {'real':>5} {'same':>5} {'complete':>8} {'GFLOP/s':>7} {'LU/path':>7} "
           f"{'RSS MB':>7}")
    rows = [hdr, "-" * len(hdr)]
    print(hdr, flush=True)
    pair = random_system(np.random.default_rng([args.seed, 2]), 2)
    methods = ["parameter"] + (["total-degree"] if args.total_degree else [])
    names = ["numba"] + ([] if args.no_numpy else ["numpy"])
    ours = {}
    for method in methods:
        for name in names:
            res, wall, cpu, gflops, work = _solve(pair, method, name, args.repeat)
            c = res.summary[0]["certificate"]
            ours[method, name] = (res, cpu)
            line = _row(2, f"{method} ({name})", wall, f"{cpu:.2f}", c, len(res.rotations), "",
                        str(res.complete), gflops if name == "numba" else "-", f"{peak_mb():.0f}",
                        work if name == "numba" else "-")
            rows.append(line)
            print(line, flush=True)
    if have_phc:
        _, fam = family_of(pair)
        c0 = children_cpu()
        ph = solve_spatial_phc(spatial_system(fam.A_blocks()))
        phc_cpu = children_cpu() - c0
        counts = {"paths_tracked": 4096, "finite_regular": len(ph.finite) - ph.singular,
                  "singular": ph.singular, "diverging": 4096 - len(ph.finite), "failed": "-"}
        for name in names:
            same = "yes" if same_solutions(unknowns(ours["parameter", name][0].rotations), ph.real) else "NO"
            rows.append(f"   n = 2, {name}: real solutions equal phc's: {same}")
        line = _row(2, "phc -b", ph.seconds, f"{phc_cpu:.2f}", counts, len(ph.real), "", "-", "-", "-")
        rows.append(line)
        print(line, flush=True)
        for name in names:
            cpu = ours["parameter", name][1]
            rows.append(f"   n = 2 ({name}): ours {cpu:.2f} s vs phc {phc_cpu:.1f} s CPU: "
                        f"{phc_cpu / cpu:.0f}x faster ({ph.version})")
            print(rows[-1], flush=True)
    if not args.no_n3:
        triple = random_system(np.random.default_rng([args.seed, 3]), 3)
        res, wall, cpu, gflops, work = _solve(triple, "auto", "numba")
        c = res.summary[0]["certificate"]
        solver = "parameter" if c["bezout"] < 2**18 else "total-degree"
        line = _row(3, f"{solver} (numba)", wall, f"{cpu:.2f}", c, len(res.rotations), "", str(res.complete),
                    gflops, f"{peak_mb():.0f}", work)
        rows.append(line)
        print(line, flush=True)
        if args.threads > 1:
            res2, wall2, cpu2, _, work2 = _solve(triple, "auto", "numba", threads=args.threads)
            c2 = res2.summary[0]["certificate"]
            same = "yes" if np.array_equal(unknowns(res2.rotations), unknowns(res.rotations)) else "NO"
            line = _row(3, f"{solver} ({args.threads} threads)", wall2, f"{cpu2:.2f}", c2,
                        len(res2.rotations), same, str(res2.complete), "-", f"{peak_mb():.0f}", work2)
            rows += [line, f"   n = 3 on {args.threads} tracker threads: wall {wall / wall2:.2f}x shorter, "
                           f"CPU {cpu2 / cpu:.2f}x, the same solutions: {same}"]
            print(line, flush=True)
    rows.append(f"numpy matmul peak (float64, one thread, same run): {peak:.1f} GFLOP/s")
    print("\n" + "\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
