"""Benchmark: special-class chains (every body's joint points on its e1 axis).

    python benchmarks/special_chain.py            # the two headline figures, plus the scaling table
    python benchmarks/special_chain.py --quick    # n = 4..7 only
    python benchmarks/special_chain.py --one 11 1 1   # one case: n, restricted (one branch), verdicts

Prints, per run: bodies, branches, equilibria found (classes) per family, wall time, peak memory
(ru_maxrss of this process, so run each case in a fresh process: the script re-invokes itself).
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import time
from collections import Counter


def chain_config(n: int, restricted: bool, seed: int = 1) -> dict:
    """A chain of homogeneous boxes, long along e1, joined at the centres of their end faces (the
    paper's §3.3 pattern): every body's points on its e1 axis (the special class)."""
    import numpy as np

    rng = np.random.default_rng(seed)
    bodies, joints, lengths = [], [], []
    for i in range(n):
        length, width, height = rng.uniform(4.0, 8.0), rng.uniform(1.0, 3.0), rng.uniform(0.5, 1.0)
        body = {"name": f"b{i}", "mass": float(10 ** rng.uniform(0.0, 2.0) * length * width * height),
                "shape": {"box": [float(length), float(width), float(height)]}}
        if restricted:
            body["normal"] = [0, 0, 1]
        bodies.append(body)
        lengths.append(length)
    for i in range(1, n):
        joints.append({"bodies": [f"b{i - 1}", f"b{i}"],
                       "points": [[float(lengths[i - 1] / 2), 0, 0], [float(-lengths[i] / 2), 0, 0]]})
    return {"name": f"special-chain-{n}", "bodies": bodies, "joints": joints}


def run_one(n: int, restricted: bool, verdicts: bool = True) -> dict:
    """One solve in this process; ``ref_ratio`` is its CPU time over that of a reference pass in the same
    process (the verifier — residual of (2.3-1) — over the same number of attitude tuples), so that the
    figure does not depend on how busy the machine is."""
    import numpy as np

    import nbody_eq as nq
    from nbody_eq.config import parse_config
    from nbody_eq.equilibria.residual import relative_residual

    system = nq.System.from_config(parse_config(chain_config(n, restricted)))
    start, cpu = time.perf_counter(), time.process_time()
    result = nq.solve(system, skip=("planar-x2x3", "spatial"), stability=verdicts, max_equilibria=10**8)
    wall, cpu = time.perf_counter() - start, time.process_time() - cpu
    R = np.array([e.rotations for e in result.equilibria]) if result.equilibria else np.zeros((0, n, 3, 3))
    ref = time.process_time()
    for k in range(0, len(R), 8192):
        relative_residual(system, R[k:k + 8192])
    ref = max(time.process_time() - ref, 1e-9)
    counts = Counter(f for e in result.equilibria for f in e.families)
    return {"n": n, "restricted": restricted, "verdicts": verdicts, "equilibria": len(result.equilibria),
            "x1x2": counts["planar-x1x2"], "x1x3": counts["planar-x1x3"], "collinear": counts["collinear"],
            "branches": len({s.branch for s in result.summary if s.family != "collinear"}),
            "complete": result.complete_searched,  # of the searched families (x2x3, spatial skipped)
            "wall_s": round(wall, 2), "cpu_s": round(cpu, 2), "ref_ratio": round(cpu / ref, 1),
            "peak_GB": round(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6, 3)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--one", nargs=3, metavar=("N", "RESTRICTED", "VERDICTS"), help=argparse.SUPPRESS)
    parser.add_argument("--quick", action="store_true")
    args = parser.parse_args()
    if args.one:
        print(json.dumps(run_one(int(args.one[0]), args.one[1] == "1", args.one[2] == "1")))
        return
    parser_n = (4, 5, 6, 7) if args.quick else (4, 5, 6, 7, 8, 9, 10, 11)
    cases = [(n, True, v) for n in parser_n for v in (0, 1)]
    cases += [(n, False, v) for n in ((3, 4) if args.quick else (3, 4, 5, 6)) for v in (0, 1)]
    from tabulate import tabulate

    rows = []
    for n, restricted, verdicts in cases:
        out = subprocess.run([sys.executable, __file__, "--one", str(n), "1" if restricted else "0",
                              str(verdicts)],
                             capture_output=True, text=True, check=True)
        row = json.loads(out.stdout.strip().splitlines()[-1])
        row["us_per_eq"] = round(1e6 * row["wall_s"] / max(row["equilibria"], 1), 1)
        rows.append(row)
        print(tabulate([row.values()], headers=list(row.keys())), flush=True)
    print()
    print(tabulate([r.values() for r in rows], headers=list(rows[0].keys())))


if __name__ == "__main__":
    main()
