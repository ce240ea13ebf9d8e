"""Compute the start solutions of the planar parameter homotopies (package data).

    python scripts/planar_start_solutions.py [--n 5 6 7] [--seed 20261222]

For each n a generic complex member of the planar family (block form: every body coupled with every
other, :func:`~nbody_eq.equilibria.planar_system.random_planar_system` with complex blocks) is drawn
from ``--seed`` and solved by the total-degree homotopy (4^n paths, half tracked by the symmetry
x -> −x).  Its certificate must be clean with every one of the 4^n paths ending at a finite regular
solution: 4^n is Bézout's bound, so the set is then complete by Bézout's theorem, and the family's
generic root count is 4^n.  The solutions (one per ± pair, complex64; refined on loading) go to
``nbody_eq/homotopy/data/planar_n{n}.npz`` with the member, the count and the provenance.

Takes seconds for n = 5, 6 and about a minute for n = 7 with the compiled kernel; progress on stderr.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402

from nbody_eq.equilibria.planar_system import planar_system, random_planar_system, start_data_path  # noqa: E402
from nbody_eq.homotopy import dedupe, solve_quadric_system  # noqa: E402


def log(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--n", type=int, nargs="+", default=[5, 6, 7])
    ap.add_argument("--seed", type=int, default=20261222)
    args = ap.parse_args(argv)
    for n in args.n:
        rng = np.random.default_rng([args.seed, n])
        P = random_planar_system(n, rng) + 1j * random_planar_system(n, rng)
        system = planar_system(P)
        t0 = time.perf_counter()
        res = solve_quadric_system(system, seed=args.seed, progress=log)
        c = res.certificate
        log(f"n = {n}: total degree in {time.perf_counter() - t0:.0f} s: {c}")
        if not c.complete or c.finite_regular != 4**n:
            log("not every path ended at a finite regular solution: draw another member (--seed)")
            return 1
        x = dedupe(res.finite_solutions, system.symmetry, 1e-7)
        assert len(x) * 2 == 4**n
        provenance = (f"generic complex member (seed {args.seed}), all {4**n} solutions finite and regular "
                      f"by total degree ({4**n // 2} paths tracked): Bezout's bound attained, the set is "
                      "complete")
        path = str(start_data_path(n))
        np.savez_compressed(path, P_re=P.real, P_im=P.imag, solutions=x.astype(np.complex64),
                            count=np.int64(4**n), provenance=provenance)
        log(f"n = {n}: wrote {path} ({os.path.getsize(path) / 1e6:.2f} MB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
