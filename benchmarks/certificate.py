"""Benchmark of the α-certificates (issue 25): their cost next to the solve, on the random spatial pair
and the random triple of ``benchmarks/spatial.py`` (the same seeds).

    python benchmarks/certificate.py [--seed 1] [--no-n3]

Per system: the solve's wall seconds without the certificates, the certificates' seconds (every finite
regular solution, real and complex — the complex ones on the realified system), their ratio (target
≤ 10 %), the solutions certified, how many distinct solutions they prove next to the generic root
count, and the proof.  Prints figures; not a timed test.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy as np  # noqa: E402
from common import peak_mb  # noqa: E402  (also puts the checkout and tests/ on sys.path)
from systems import random_system  # noqa: E402

from nbody_eq.equilibria.spatial import family_of, parameter_start, spatial_system, start_data  # noqa: E402
from nbody_eq.homotopy import solve_quadric_system  # noqa: E402


def _progress(msg: str) -> None:
    print(msg, file=sys.stderr, flush=True)


def measure(system) -> dict:
    """Solve the system's spatial family by the parameter homotopy; the certificates' share of it."""
    order, fam = family_of(system)
    qs = spatial_system(fam.A_blocks())
    data = start_data(system.n)
    w = time.perf_counter()
    res = solve_quadric_system(qs, parameter_start(data, fam), progress=_progress)
    wall = time.perf_counter() - w
    c = res.certificate
    solve = wall - res.certify_seconds
    finite = len(res.real_solutions) + len(res.complex_solutions)
    return {"n": system.n, "solve": solve, "cert": res.certify_seconds, "ratio": res.certify_seconds / solve,
            "finite": finite, "real": len(res.real_solutions), "certified": int(res.alpha.certified.sum()),
            "distinct": c.certified_distinct, "count": c.bezout, "proof": c.proof,
            "max_alpha": float(np.max(res.alpha.alpha)) if len(res.alpha) else float("nan")}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seed", type=int, default=1, help="seed of the random systems")
    ap.add_argument("--no-n3", action="store_true", help="skip n = 3")
    args = ap.parse_args(argv)
    systems = [random_system(np.random.default_rng([args.seed, 2]), 2)]
    if not args.no_n3:
        systems.append(random_system(np.random.default_rng([args.seed, 3]), 3))
    hdr = (f"{'n':>2} {'solve [s]':>9} {'cert [s]':>8} {'ratio':>6} {'finite':>6} {'real':>5} "
           f"{'real cert':>9} {'distinct':>8} {'root count':>10} {'proof':>8} {'max α(real)':>11} "
           f"{'RSS MB':>7}")
    rows = [hdr, "-" * len(hdr)]
    for system in systems:
        m = measure(system)
        rows.append(f"{m['n']:>2} {m['solve']:>9.2f} {m['cert']:>8.2f} {m['ratio']:>6.1%} {m['finite']:>6} "
                    f"{m['real']:>5} {m['certified']:>9} {m['distinct']:>8} {m['count']:>10} {m['proof']:>8} "
                    f"{m['max_alpha']:>11.1e} {peak_mb():>7.0f}")
        print(rows[-1], flush=True)
    print("\n" + "\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
