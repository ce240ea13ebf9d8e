"""Regenerate tests/data/phc_planar_reference.json: PHCpack's (`phc -b`) answers for the planar systems
too large to solve live in the test suite (n >= 5; one phc run takes 15 s to several minutes here).

Each case stores the polynomial system itself (P, shape (n, 2n, 2n)), so the test solves exactly the
system phc solved; plus phc's real regular solutions, its count of finite solutions and its version.

    python scripts/phc_planar_reference.py            # all cases (about 5 minutes)
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT), str(ROOT / "tests")]

from oracles.phc import solve_planar_phc  # noqa: E402
from systems import random_system  # noqa: E402

from nbody_eq.equilibria.planar import branches, polynomial_system  # noqa: E402
from nbody_eq.homotopy import random_planar_system  # noqa: E402

OUT = ROOT / "tests" / "data" / "phc_planar_reference.json"


def branch_system(n: int, seed: int, family: str, **kind) -> np.ndarray:
    """P of one sampled branch of a random system (the enumeration-level cases)."""
    rng = np.random.default_rng(seed)
    system = random_system(rng, n, **kind)
    branch_list, reasons = branches(system, family)
    assert branch_list, reasons
    return polynomial_system(system, branch_list[int(rng.integers(len(branch_list)))])


def cases() -> dict[str, np.ndarray]:
    out = {"special-5-chain-x1x2": branch_system(5, 501, "planar-x1x2", special=True, chain=True),
           "special-5-chain-x1x3": branch_system(5, 502, "planar-x1x3", special=True, chain=True)}
    for k, family in enumerate(("planar-x1x2", "planar-x1x3", "planar-x2x3")):
        out[f"general-5-tree-{family}"] = branch_system(5, 510 + k, family, planar=True, chain=False)
    out["general-6-full-planar-x2x3"] = branch_system(6, 66, "planar-x2x3", planar=True)
    out["random-5-tree"] = random_planar_system(5, 5001, "tree")
    return out


def main() -> None:
    version = subprocess.run(["phc", "--version"], capture_output=True, text=True).stdout.strip()
    data = {"phc_version": version, "generator": "scripts/phc_planar_reference.py", "cases": {}}
    for key, P in cases().items():
        res = solve_planar_phc(P)
        data["cases"][key] = {"P": P.tolist(), "finite": int(len(res.solutions)),
                              "singular": int(res.singular.sum()), "real": res.real.tolist(),
                              "seconds": round(res.seconds, 1)}
        print(f"{key}: {len(res.real)} real of {len(res.solutions)} finite in {res.seconds:.1f} s",
              flush=True)
    for case in data["cases"].values():  # solutions to 12 digits (the test compares to 1e-6)
        case["real"] = [[float(f"{x:.12g}") for x in r] for r in case["real"]]
    OUT.write_text(json.dumps(data, separators=(",", ":")) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
