"""Benchmark: our homotopy solver vs ``phc -b`` on identical random planar chain branches, measured in
one run, with both trackers (the compiled kernel and numpy), and the kernel's GFLOP/s against a numpy
matmul peak measured in the same run.

    python benchmarks/vs_phc.py [--n 3 4 5 6] [--n 7] [--repeat 3] [--seed 0] [--no-phc] [--no-numpy]

Every figure is CPU seconds (user + system; of the child process for the fresh process and phc): on
a machine shared with other work, wall time measures the neighbours.  Per n (4^n total-degree paths,
halved by the symmetry), best of ``--repeat`` runs of ours:

- *tracker*: seconds inside the path tracker (the predictor–corrector; endgame and refinement excluded);
- *solve*: the whole ``solve_planar_system`` call;
- *process*: a fresh Python process that imports the package and solves the same system (imports,
  kernel load from its disk cache, the solve), the figure to hold against ``phc -b``, a whole process
  too (one run: phc at n = 6 takes ~1.5 min, at n = 7 ~10 min, so n = 7 is opt-in).

The ratios are phc's CPU time over each of ours; phc's wall time is printed too.  The real solutions
are compared with phc's.  Prints figures; not a timed test.
"""

from __future__ import annotations

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
from common import HERE, peak_mb, same_solutions  # noqa: E402  (also puts the checkout and tests/ on sys.path)
from oracles.phc import phc_available, solve_planar_phc  # noqa: E402

from nbody_eq.homotopy import kernel, random_planar_system, solve_planar_system, solver, tracker  # noqa: E402
from nbody_eq.homotopy.blas import single_threaded_blas  # noqa: E402

_PROCESS = """
import sys, time
t0 = time.perf_counter()
import numpy as np
from nbody_eq.homotopy import solve_planar_system
res = solve_planar_system(np.load(sys.argv[1]), seed=int(sys.argv[2]))
print(len(res.real_solutions), time.perf_counter() - t0)
"""


def matmul_peak(size: int = 1000, repeat: int = 3) -> float:
    """GFLOP/s of a single-threaded float64 matmul (the tracker runs single-threaded BLAS), best of
    ``repeat``."""
    rng = np.random.default_rng(0)
    a, b = rng.standard_normal((size, size)), rng.standard_normal((size, size))
    best = np.inf
    with single_threaded_blas():
        a @ b
        for _ in range(repeat):
            t0 = time.perf_counter()
            a @ b
            best = min(best, time.perf_counter() - t0)
    return 2.0 * size**3 / best / 1e9


class TrackerClock:
    """CPU seconds spent in the solver's calls of track_paths (patched in for the benchmark)."""

    def __init__(self):
        self.seconds = 0.0
        self._inner = solver.track_paths

    def __call__(self, *args, **kwargs):
        t0 = time.process_time()
        try:
            return self._inner(*args, **kwargs)
        finally:
            self.seconds += time.process_time() - t0


def best_of(P: np.ndarray, name: str, method: str, repeat: int, seed: int) -> dict:
    """Best tracker and solve times of ``repeat`` solves with the tracker ``name`` and the homotopy
    ``method``; the last result, and the kernel's flops and seconds of its best run."""
    best = {"tracker": np.inf, "solve": np.inf}
    for _ in range(repeat):
        clock = TrackerClock()
        solver.track_paths = clock
        before = dict(tracker.WORK)
        try:
            t0 = time.process_time()
            res = solve_planar_system(P, seed=seed, options={"kernel": name}, method=method)
            cpu = time.process_time() - t0
        finally:
            solver.track_paths = clock._inner
        if clock.seconds < best["tracker"]:
            best["flops"] = tracker.WORK["flops"] - before["flops"]
            best["kernel_seconds"] = tracker.WORK["seconds"] - before["seconds"]
        best["tracker"] = min(best["tracker"], clock.seconds)
        best["solve"] = min(best["solve"], cpu)
    best["result"] = res
    return best


def children_cpu() -> float:
    """CPU seconds (user + system) of the waited-for child processes so far."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def process_time(P: np.ndarray, seed: int, repeat: int) -> float:
    """Best CPU time of a fresh process importing the package and solving P."""
    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "P.npy")
        np.save(path, P)
        env = dict(os.environ, PYTHONPATH=os.path.join(HERE, ".."))
        best = np.inf
        for _ in range(repeat):
            t0 = children_cpu()
            subprocess.run([sys.executable, "-c", _PROCESS, path, str(seed)], check=True, env=env,
                           capture_output=True)
            best = min(best, children_cpu() - t0)
    return best


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[3, 4, 5, 6], help="branch sizes (7: ~10 min of phc)")
    ap.add_argument("--repeat", type=int, default=3, help="runs of ours per figure (the best is reported)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the random systems and of our solver")
    ap.add_argument("--no-phc", action="store_true", help="skip phc (our timings only)")
    ap.add_argument("--no-numpy", action="store_true", help="skip the numpy tracker")
    args = ap.parse_args(argv)

    have_phc = phc_available() is not None and not args.no_phc
    if not have_phc:
        print("phc not available: timing our solver only", file=sys.stderr)
    _, info = kernel.load()
    print(info.describe(), file=sys.stderr)
    peak = matmul_peak()
    # the default (auto: parameter homotopy from n = 5) with either tracker, and total degree with numba
    names = [("numba", "auto"), ("numba", "total-degree")] + ([] if args.no_numpy else [("numpy", "auto")])
    print("CPU seconds; x = phc's CPU seconds over ours")
    hdr = (f"{'n':>2} {'paths':>6} {'kernel':>12} {'tracker':>8} {'solve':>8} {'process':>8} {'phc':>8} "
           f"{'x track':>8} {'x solve':>8} {'x proc':>7} {'GFLOP/s':>8} {'real':>5} {'phc':>5} {'same':>4} "
           f"{'complete':>8}")
    print(hdr)
    print("-" * len(hdr), flush=True)
    for n in args.n:
        P = random_planar_system(n, np.random.default_rng([args.seed, n]), "chain")
        runs = {key: best_of(P, *key, args.repeat, args.seed) for key in names}
        proc = process_time(P, args.seed, args.repeat)
        c0 = children_cpu()
        ph = solve_planar_phc(P) if have_phc else None
        phc_cpu = children_cpu() - c0
        for key in names:
            r, name = runs[key], key[0]
            res = r["result"]
            default = key == names[0]
            label = f"{name}/{'param' if 'parameter' in res.certificate.method else 'td'}"
            nr = len(res.real_solutions)
            gflops = f"{r['flops'] / r['kernel_seconds'] / 1e9:8.2f}" if name == "numba" else f"{'-':>8}"
            cells = [f"{n:>2} {4**n // 2:>6} {label:>12} {r['tracker']:>8.2f} {r['solve']:>8.2f}",
                     f"{proc:>8.2f}" if default else f"{'-':>8}"]
            if ph is not None:
                same = "yes" if same_solutions(res.real_solutions, ph.real) and nr == len(ph.real) else "NO"
                ratios = [phc_cpu / r["tracker"], phc_cpu / r["solve"]]
                ratios.append(phc_cpu / proc if default else np.nan)
                cells += [f"{phc_cpu:>8.2f}"] + [f"{x:>7.0f}x" if np.isfinite(x) else f"{'-':>8}"
                                                    for x in ratios]
                cells += [gflops, f"{nr:>5}", f"{len(ph.real):>5}", f"{same:>4}"]
            else:
                cells += [f"{'-':>8}"] * 4 + [gflops, f"{nr:>5}", f"{'-':>5}", f"{'-':>4}"]
            cells.append(f"{str(res.certificate.complete):>8}")
            print(" ".join(cells), flush=True)
        if ph is not None:
            print(f"   n = {n}: phc -b wall {ph.seconds:.1f} s", flush=True)
    print(f"\nnumpy matmul peak (float64, one thread, same run): {peak:.1f} GFLOP/s; "
          f"kernel GFLOP/s counts a complex multiply-add as 8 flops (nbody_eq.homotopy.kernel.flops)")
    print(f"peak RSS of this process: {peak_mb():.0f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
